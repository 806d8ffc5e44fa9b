"""The walls' and layers' share of a leapfrog step (solver/stepper.py calls it after each half step).

:class:`BoundaryStep` owns the device side of a boundary_kernels.PreparedBoundaries: the ghosts'
partners and signs, the damped particles and their decay factors, the PML's per-axis parts of
δρ, and the kernels of solver/boundary_kernels.py that use them. After a drift it damps the
layer particles' δρ^{n+1} (graded damping or the split-field PML), hands the halo its share,
then copies δρ to the ghosts; after a kick it damps the layer particles' u and copies u to
the ghosts. Several media: each particle's density is stored with its own ρ0_i, c0_i (the
state's per-particle arrays), the PML's continuity summand reads what the interface form
reads of j.

Arrays (device): ``partner`` (G,) int32 the real particle each ghost copies, ``drho_sign`` (G,)
and ``u_sign`` (G,) vec(d) the wall's signs, ``relax`` (R,) int32 the damped particles,
``split`` (R,) vec(d) the PML's parts δρ_a (kg/m^3; PML only), and per half step the factors
e^{-σ τ}, e^{-σ τ/2} ((R,) scalar, or (R,) vec(d) per axis for the PML).
"""

from __future__ import annotations

import numpy as np
import warp as wp

from warp_acoustics.solver import boundary_kernels as bnd
from warp_acoustics.solver import step_kernels as eqn
from warp_acoustics.solver.ghost_walls import GhostRefresh
from warp_acoustics.solver import impedance_walls
from warp_acoustics.solver.characteristic_walls import CharacteristicGhosts
from warp_acoustics.solver.impedance_walls import ImpedanceStep
from warp_acoustics.solver.state_arrays import StateArrays


class BoundaryStep:
    """Walls' ghosts and absorbing layers on the device, for the run's ``state``.

    Args:
        boundary: the host's boundary_kernels.PreparedBoundaries (ghosts after the ``n_real`` real particles).
        state: the run's StateArrays.   structure: its neighbour structure (the PML's loop).
        n_real: N, the real particles (ghost g is particle N + g).
        pml: the layers are the split-field PML (else graded damping).
        medium: the one medium (model.config.Medium: its ρ0 and c0 the density kernels' numbers).
        form: -1 (one medium) or the interface form (step_kernels.INTERFACE_FORMS).
        linear: the linearised rates.
        share: ``share(*arrays)`` hands a half step's arrays to the halo (before the ghosts copy them).
    """

    def __init__(self, boundary, state: StateArrays, structure, n_real: int, pml: bool, medium, form: int,
                 linear: bool, share):
        s, dev, vec = state.scalar, state.device, state.vec
        self.boundary, self.state, self.structure = boundary, state, structure
        self.n_real, self.form, self.linear, self.share = int(n_real), int(form), bool(linear), share
        self.pml = bool(pml) and boundary.relax.size > 0
        self.multi = self.form >= 0
        self.medium = (s(medium.rho0), s(medium.c0))
        i32 = lambda a: wp.array(np.asarray(a, dtype=np.int32), dtype=wp.int32, device=dev)  # noqa: E731
        self.partner, self.relax = i32(boundary.partner), i32(boundary.relax)
        self.drho_sign = wp.array(boundary.drho_sign, dtype=s, device=dev)
        self.u_sign = wp.array(np.ascontiguousarray(boundary.u_sign), dtype=vec, device=dev)
        self.split = wp.zeros(boundary.relax.size, dtype=vec, device=dev) if self.pml else None
        self.ghosts = None  # an interpolated-ghost wall's refresh (solver/ghost_walls.py), or None
        if getattr(boundary, "interpolated", None) is not None:
            self.ghosts = GhostRefresh(boundary.interpolated, state, n_real, medium.rho0, medium.c0, linear)
        self.factor = self.half_factor = None  # set_time_step
        self.impedance = None  # impedance walls' correction after each drift (solver/impedance_walls.py), or None
        self.characteristic = None  # impedance walls' characteristic ghosts (solver/characteristic_walls.py), or None
        if getattr(boundary, "impedance", None) is not None:
            char = impedance_walls.characteristic_columns(boundary.impedance, state.dim)
            if np.any(char):
                self.characteristic = CharacteristicGhosts(boundary.impedance, structure, n_real, state, medium,
                                                           linear, boundary,
                                                           impedance_walls.CHARACTERISTIC_UP_TO[state.dim])
            if not np.all(char):
                self.impedance = ImpedanceStep(boundary.impedance, structure, n_real, state, medium, linear,
                                               boundary, char)
        self.kernels = bnd.make_kernels(state.dim, s)
        if self.pml:
            self.kernels = dict(self.kernels, **bnd.make_pml_kernels(structure, self.linear))
        if self.multi:  # several media: the densities with each one's own
            media = bnd.make_media_kernels(state.dim, s, self.form)
            self.kernels.update({f"media_{k}": v for k, v in media.items()})
            if self.pml:
                self.kernels["media_pml_density"] = bnd.make_pml_media_kernels(structure, self.linear,
                                                                               self.form)["pml_density"]

    def kernel_list(self) -> list:
        """The kernels this part launches (to load them before the run)."""
        return list(self.kernels.values()) + (self.ghosts.kernel_list() if self.ghosts is not None else []) + (
            self.impedance.kernel_list() if self.impedance is not None else []) + (
            self.characteristic.kernel_list() if self.characteristic is not None else [])

    def device_arrays(self) -> list:
        """The device arrays held here that a run's memory counts (the factors aside, as they are per dt)."""
        return [a for a in (self.partner, self.relax, self.drho_sign, self.u_sign, self.split) if a is not None] + (
            self.ghosts.device_arrays() if self.ghosts is not None else []) + (
            self.impedance.device_arrays() if self.impedance is not None else []) + (
            self.characteristic.device_arrays() if self.characteristic is not None else [])

    def named(self) -> dict:
        """What a checkpoint holds of this part: the PML's parts of δρ (``pml_split``), the impedance walls'
        previous wall values (solver/impedance_walls.ImpedanceStep.named) and the characteristic ghosts' histories
        (solver/characteristic_walls.CharacteristicGhosts.named), nothing else."""
        out = {"pml_split": self.split} if self.pml else {}
        if self.impedance is not None:
            out.update(self.impedance.named())
        if self.characteristic is not None:
            out.update(self.characteristic.named())
        return out

    def set_time_step(self, dt: float) -> None:
        """(e^{-σ τ}, e^{-σ τ/2}) for the steps (τ = dt) and the opening half-kick (τ = dt/2)."""
        dev, sig, dtype = self.state.device, self.boundary.sigma, self.state.scalar
        if self.ghosts is not None:
            self.ghosts.set_time_step(dt)
        if self.impedance is not None:
            self.impedance.set_time_step(dt)
        if self.characteristic is not None:
            self.characteristic.set_time_step(dt)
        if self.pml:  # one rate per axis
            sig, dtype = self.boundary.sigma_axes, self.state.vec
        self.factor = [wp.array(np.exp(-f * sig * dt), dtype=dtype, device=dev) for f in (1.0, 0.5)]
        self.half_factor = [wp.array(np.exp(-f * sig * dt), dtype=dtype, device=dev) for f in (0.5, 0.25)]

    def start(self, drho0: np.ndarray) -> None:
        """t = 0: the ghosts' δρ and u from their partners; the PML's parts δρ_a = δρ^0 / d each."""
        self.mirror_density(0)
        self.mirror_velocity()
        if self.impedance is not None:
            self.impedance.start(drho0)
        if self.characteristic is not None:  # histories full of the start, then the ghosts
            self.characteristic.start(drho0)
            self.characteristic.density(0)
            self.characteristic.velocity()
        if self.pml:
            d = self.state.dim
            part = np.repeat(drho0[self.boundary.relax][:, None] / d, d, axis=1)
            self.split.assign(wp.array(part, dtype=self.state.vec, device=self.state.device))

    def after_drift(self, src: int, dst: int, dt: float) -> None:
        """Damp the layer particles' δρ^{n+1} (buffer ``dst``, from ``src``), share it, copy δρ to the ghosts."""
        st, s, k, dev = self.state, self.state.scalar, self.kernels, self.state.device
        relax = self.boundary.relax.size
        out = [st.drho[dst], st.inv_rho[dst], st.pr]
        if self.multi and relax:  # several media: each layer particle with its own ρ0, c0
            if self.pml:
                of_j = [st.inv_rho[src]] if self.form == eqn.PAPER else [st.z] if self.form == eqn.RIEMANN else []
                wp.launch(k["media_pml_density"], relax,
                          inputs=[self.structure.arrays, self.relax, *self.factor, st.drho[src], *of_j, st.u,
                                  st.rho0, st.c0, s(dt), self.split], outputs=out, device=dev)
            else:
                wp.launch(k["media_damp_density"], relax,
                          inputs=[self.relax, *self.factor, st.drho[src], st.rho0, st.c0, int(self.linear)],
                          outputs=out, device=dev)
        elif self.pml:
            wp.launch(k["pml_density"], relax,
                      inputs=[self.structure.arrays, self.relax, *self.factor, st.drho[src], st.inv_rho[src], st.u,
                              *self.medium, s(dt), self.split], outputs=out, device=dev)
        elif relax:
            wp.launch(k["damp_density"], relax,
                      inputs=[self.relax, *self.factor, st.drho[src], *self.medium, int(self.linear)],
                      outputs=out, device=dev)
        if self.impedance is not None:  # the impedance walls' motion, before the halo and the ghosts read δρ
            self.impedance.after_drift(src, dst, dt)
        self.share(st.drho[dst], st.inv_rho[dst], st.pr)
        self.mirror_density(dst)
        if self.characteristic is not None:
            self.characteristic.density(dst)

    def mirror_density(self, buf: int) -> None:
        """δρ of the ghosts (buffer ``buf``) from their partners, with the walls' signs."""
        st = self.state
        if self.ghosts is not None:
            self.ghosts.density(buf)
        if not self.boundary.partner.size:
            return
        kernel, media = self.kernels["mirror_density"], list(self.medium)
        if self.multi:  # several media: the ghost's own (its partner's) ρ0, c0
            kernel, media = self.kernels["media_mirror_density"], [st.rho0, st.c0]
        wp.launch(kernel, self.boundary.partner.size,
                  inputs=[self.n_real, self.partner, self.drho_sign, *media, int(self.linear)],
                  outputs=[st.drho[buf], st.inv_rho[buf], st.pr], device=st.device)

    def after_kick(self, kick: float, opening: bool = False) -> None:
        """Damp the layer particles' kick of length ``kick`` (``opening``: the half-kick at t = 0, whose
        factors are those of dt/2), share it, copy u to the ghosts."""
        st, k = self.state, self.kernels
        factors = self.half_factor if opening else self.factor
        relax = self.boundary.relax.size
        if self.pml:
            wp.launch(k["pml_velocity"], relax, inputs=[self.relax, *factors, st.scalar(kick)],
                      outputs=[st.u, st.du_dt], device=st.device)
        elif relax:
            wp.launch(k["damp_velocity"], relax, inputs=[self.relax, *factors, st.scalar(kick)],
                      outputs=[st.u, st.du_dt], device=st.device)
        if self.impedance is not None:  # the impedance walls' pressure, before the halo and the ghosts read u
            self.impedance.after_kick(kick, opening)
        self.share(st.u, st.du_dt)
        self.mirror_velocity()
        if self.characteristic is not None:
            self.characteristic.velocity()

    def mirror_velocity(self) -> None:
        """u and du/dt of the ghosts from their partners, with the walls' signs."""
        st = self.state
        if self.ghosts is not None:
            self.ghosts.velocity()
        if self.boundary.partner.size:
            wp.launch(self.kernels["mirror_velocity"], self.boundary.partner.size,
                      inputs=[self.n_real, self.partner, self.u_sign], outputs=[st.u, st.du_dt], device=st.device)

    def supplied(self, t: float) -> float:
        """Most energy a driven ghost wall (model/incidence.py) can have fed in by ``t`` (s), J; 0 otherwise."""
        return self.ghosts.supplied(t) if self.ghosts is not None else 0.0

    def gradient_ghosts(self):
        """What the density diffusion mirrors its gradient G with (physics/diffusion.Diffusion's ``ghosts``): the
        mirror walls' (partner, u_sign) device arrays, or an interpolated wall's refresh ``refresh(G)``."""
        return self.ghosts.vector if self.ghosts is not None else (self.partner, self.u_sign)
