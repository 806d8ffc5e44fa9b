"""The leapfrog step of solver/simulation.py: the two half steps, what follows each, and their graph.

:class:`Stepper` owns the step's kernels (solver/step_kernels.py) and the order of the
launches on the run's device state (solver/state_arrays.py). One step of dt, kick-drift-kick
with δρ at whole steps and u at half steps:

* drift: δρ^{n+1} = δρ^n + dt D(u^{n+1/2}) (eq. (4), with the density diffusion's share where
  it is on), then the point sources' injection at t^n + dt/2, the zones' prescribed or relaxed
  δρ (solver/zone_kernels.py), the layers' damping and the walls' ghosts
  (solver/boundary_step.py) — the halo's share (``share``) after the particles' own updates and
  before the ghosts copy them; the buffers then swap;
* kick: u^{n+3/2} = u^{n+1/2} + dt a(δρ^{n+1}) (eq. (5)), then the zones', the layers' and the
  ghosts' share likewise, and the probes' record (solver/probe_recorder.py).

:meth:`Stepper.start` sets t = 0 and the opening half-kick u^{1/2} = u^0 + dt/2 a^0 (at order 4 with
the next terms of the scheme's own start: :meth:`Stepper.start`);
:meth:`Stepper.capture` records a chunk of steps as one CUDA graph (the run loop replays it).
Every launch passes what its kernel reads: the drift's and the kick's arrays of the medium
follow the interface form (:meth:`Stepper.drift_arrays`, :meth:`Stepper.kick_arrays`).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import warp as wp

from warp_acoustics.model.point_sources import source_table
from warp_acoustics.solver import step_kernels as eqn
from warp_acoustics.solver.state_arrays import StateArrays


#: fold the driven zones into the drift and the kick: None (default) on a GPU only (a step there at small N costs
#: its launches; on the CPU each particle's map read costs more than two launches save); True or False: on
#: every device or on none (the tests compare the two paths)
FOLD_ZONES = None


class Stepper:
    """The leapfrog step on ``state`` over ``structure``.

    Args:
        state: the run's StateArrays.   structure: its neighbour structure (structures/).
        n_real: N, the real particles (the rate launches run over them; the ghosts follow their partners).
        medium: the one medium (model.config.Medium).   form: -1 (one medium) or the interface form.
        linear: the linearised rates (physics/accuracy.py).
        sources: point_sources.PointSource list;  source_weights: per source (indices int32, ŵ float64).
        zones: zone_kernels.Zones or None.   boundary: a BoundaryStep or None.
        probes: a ProbeRecorder or None.
        moving: the moving sources (solver/moving_sources.MovingSources) or None; ``sources`` are the fixed.
        share: ``share(*arrays)`` hands a half step's arrays to the halo (parallel/ranks.py).
        diffusion: physics/diffusion.Diffusion around each drift, or None.
        walls_moving: the moving walls (solver/moving_walls.MovingWalls) or None: their share of δρ after each
            drift (and at t = 0) and of u after each kick, last before the probes.
        image: order 4 across an interface, the image correction after the drift's and the kick's own launches
            (solver/high_order_interface.ImageCorrection), or None.
    With one medium, no point source and no diffusion, the driven zones' particles get their wave in the
    drift and the kick themselves (step_kernels.make_step_kernels(driven=True), Zones.fold_driven).
    """

    def __init__(self, state: StateArrays, structure, n_real: int, medium, form: int, linear: bool, *,
                 sources: Sequence = (), source_weights: Sequence = (), zones=None, boundary=None, probes=None,
                 share=None, diffusion=None, moving=None, walls_moving=None, image=None):
        s, dev = state.scalar, state.device
        self.state, self.structure, self.n_real = state, structure, int(n_real)
        self.medium, self.form, self.linear = medium, int(form), bool(linear)
        self.zones, self.boundary, self.probes, self.moving = zones, boundary, probes, moving
        self.share = share if share is not None else (lambda *arrays: None)
        self.diffusion = diffusion  # physics/diffusion.Diffusion around each drift, or None
        self.walls_moving = walls_moving
        self.image = image  # order 4's interface correction, or None
        # one medium, nothing changing δρ after the drift (point sources, diffusion): the driven zones' particles
        # get their wave inside the drift and the kick (two launches a step fewer; the same values)
        self.zone_arrays = None
        if (zones is not None and zones.driven_count and self.form < 0 and not len(sources) and diffusion is None
                and moving is None
                and (wp.get_device(state.device).is_cuda if FOLD_ZONES is None else FOLD_ZONES)):
            self.zone_arrays = zones.fold_driven(self.n_real)
        self.drift_kernel, self.kick_kernel = eqn.make_step_kernels(structure, self.linear, self.form,
                                                                    driven=self.zone_arrays is not None)
        self.derive_kernel, self.sync_kernel, _ = eqn.make_aux_kernels(state.dim, s, self.form)
        self.sources = []  # (indices, ŵ) on the device, per source
        self.inject_kernel = self.table = None
        if len(sources):
            self.inject_kernel = eqn.make_inject_kernel(s, self.form)
            self.table = wp.array(source_table(sources), dtype=wp.float64, device=dev)
            self.sources = [(wp.array(i, dtype=wp.int32, device=dev), wp.array(w, dtype=s, device=dev))
                            for i, w in source_weights]

    def kernel_list(self) -> list:
        """Every kernel the step and its parts launch (to load them before the run)."""
        kernels = [self.drift_kernel, self.kick_kernel, self.derive_kernel, self.sync_kernel]
        kernels += [self.inject_kernel] if self.inject_kernel is not None else []
        kernels += self.moving.kernel_list() if self.moving is not None else []
        kernels += list(self.zones.kernels.values()) if self.zones is not None else []
        kernels += self.diffusion.kernels() if self.diffusion is not None else []
        kernels += self.boundary.kernel_list() if self.boundary is not None else []
        kernels += [self.probes.kernel] if self.probes is not None else []
        kernels += self.walls_moving.kernel_list() if self.walls_moving is not None else []
        kernels += self.image.kernel_list() if self.image is not None else []
        return kernels

    def device_arrays(self) -> list:
        """The device arrays the step holds besides the state's (sources', zones', boundaries', probes')."""
        arrays = ([self.table] if self.table is not None else []) + [a for pair in self.sources for a in pair]
        arrays += self.moving.device_arrays() if self.moving is not None else []
        arrays += self.zones.device_arrays() if self.zones is not None else []
        arrays += self.boundary.device_arrays() if self.boundary is not None else []
        arrays += self.probes.device_arrays() if self.probes is not None else []
        arrays += self.walls_moving.device_arrays() if self.walls_moving is not None else []
        arrays += self.image.device_arrays() if self.image is not None else []
        return arrays

    def named(self) -> dict:
        """The arrays besides the state's that a checkpoint holds, by name (the PML's parts, the probes')."""
        out = self.boundary.named() if self.boundary is not None else {}
        if self.probes is not None:
            out.update(self.probes.named())
        if self.walls_moving is not None:
            out.update(self.walls_moving.named())
        return out

    def set_time_step(self, dt: float, n_steps: int) -> None:
        """The layers' and zones' factors for ``dt``, the probes' record sized for ``n_steps``."""
        if self.boundary is not None:
            self.boundary.set_time_step(dt)
        if self.zones is not None:
            self.zones.set_time_step(dt)
        if self.probes is not None:
            self.probes.size(n_steps)
        if self.moving is not None:
            self.moving.set_time_step(dt, n_steps)
        if self.walls_moving is not None:
            self.walls_moving.set_time_step(dt, n_steps)

    # -- the medium's arrays each launch reads (step_kernels.make_step_kernels) -------

    def drift_arrays(self, src: int) -> list:
        """What the drift reads of the medium after u and the clock: one medium ρ0, c0 (numbers), and before
        them the array the continuity summand reads of j where it reads one (1/ρ: the paper's rates;
        several media: ρ0/ρ for paper, Z for riemann, none for colagrossi and hu_adams)."""
        st = self.state
        if self.form < 0:
            return [*([] if self.linear else [st.inv_rho[src]]), st.u, st.clock, *st.media]
        of_j = {eqn.PAPER: [st.inv_rho[src]], eqn.RIEMANN: [st.z]}.get(self.form, [])
        return [*of_j, st.u, st.clock, *st.media]

    def kick_arrays(self) -> list:
        """What the kick reads besides p and the clock with several media: ρ0 (paper's masses), else 1/ρ
        (the kick's factor, and hu_adams' summand), and Z for riemann; nothing with one medium."""
        st = self.state
        if self.form < 0:
            return []
        if self.form == eqn.PAPER:
            return [st.rho0]
        return [st.current_inv_rho, *([st.z] if self.form == eqn.RIEMANN else [])]

    # -- the half steps ---------------------------------------------------------

    def drift(self, dt: float) -> None:
        """δρ^{n+1} from δρ^n (eq. (4)) and what follows it (module doc); the buffers swap."""
        st, s, m, dev = self.state, self.state.scalar, self.medium, self.state.device
        src, dst = st.cur, 1 - st.cur
        if self.diffusion is not None:
            self.diffusion.before_drift(st.drho[src])
        folded = [] if self.zone_arrays is None else [*self.zone_arrays, wp.float64(dt)]
        wp.launch(self.drift_kernel, self.n_real, inputs=[self.structure.arrays, st.drho[src],
                                                          *self.drift_arrays(src), s(dt), *folded],
                  outputs=[st.drho[dst], st.inv_rho[dst], st.pr], device=dev)
        if self.image is not None:
            self.image.after_drift(st, dst, dt)
        if self.diffusion is not None:
            self.diffusion.after_drift(st.drho[src], st.drho[dst], st.inv_rho[dst], st.pr, s(m.rho0), s(m.c0),
                                       s(dt))
        for k, (idx, wts) in enumerate(self.sources):
            wp.launch(self.inject_kernel, idx.shape[0],
                      inputs=[idx, wts, self.table, k, st.clock, wp.float64(dt), *st.media, s(dt), int(self.linear),
                              st.volume],
                      outputs=[st.drho[dst], st.inv_rho[dst], st.pr, st.work], device=dev)
        if self.moving is not None:  # their weights at X(t^n + dt/2), then their injection
            self.moving.inject(st, dst, dt, self.linear)
        if self.zones is not None:
            self.zones.after_drift(dt, st.clock, st.drho[src], st.drho[dst], st.inv_rho[dst], st.pr)
        if self.boundary is not None:
            self.boundary.after_drift(src, dst, dt)
        else:
            self.share(st.drho[dst], st.inv_rho[dst], st.pr)
        if self.walls_moving is not None:
            self.walls_moving.density(st, dst, dt)
        st.cur = dst

    def kick(self, kick: float, dt: float, opening: bool = False) -> None:
        """u += ``kick`` a(δρ) (eq. (5)) and what follows it (module doc); ``opening``: the half-kick at t = 0."""
        st = self.state
        folded = [] if self.zone_arrays is None else [*self.zone_arrays, self.zones.e_axis, wp.float64(dt),
                                                          st.scalar(2.0 / dt)]
        wp.launch(self.kick_kernel, self.n_real,
                  inputs=[self.structure.arrays, st.pr, st.clock, st.scalar(kick), *self.kick_arrays(), *folded],
                  outputs=[st.u, st.du_dt], device=st.device)
        if self.image is not None:
            self.image.after_kick(st, kick)
        if self.zones is not None:
            self.zones.after_kick(dt, kick, st.clock, st.u, st.du_dt)
        if self.boundary is not None:
            self.boundary.after_kick(kick, opening)
        else:
            self.share(st.u, st.du_dt)
        if self.walls_moving is not None:
            self.walls_moving.velocity(st)
        if self.probes is not None:
            self.probes.record(dt)

    def step(self, dt: float) -> None:
        """One leapfrog step of ``dt``: the drift, then the kick."""
        self.drift(dt)
        self.kick(dt, dt)

    def capture(self, dt: float, steps: int):
        """``steps`` steps of ``dt`` recorded as one CUDA graph (wp.capture_launch replays it)."""
        with wp.ScopedCapture(device=self.state.device, force_module_load=True) as cap:
            for _ in range(steps):
                self.step(dt)
        return cap.graph

    # -- t = 0, and u at the whole step ---------------------------------------------

    def start(self, dt: float, drho0: np.ndarray, u0: np.ndarray, consistent: bool = False) -> None:
        """t = 0: δρ^0 (N,) kg/m^3 and u^0 (N, d) m/s of the real particles (the zones' on their wave), the
        ghosts' from their partners; then the opening half-kick u^{1/2} = u^0 + dt/2 a^0.

        ``consistent`` (order 4): the half-kick that starts the scheme's own wave. With the scheme's rates a
        (eq. (5)) and D (eq. (4)) and Y = (dt^2/4) a∘D (linear: (c0 dt/2)^2 ∇(∇·)), a mode of the scheme of
        leapfrog frequency ω̃ has Y = -X^2, X = sin(ω̃ dt/2), and its exact discrete start is
        u^{1/2} = sqrt(1 + Y) u^0 + dt/2 a^0 (the δρ^0 part is the plain half-kick's, exactly: a Taylor term in
        δρ^0 alone, dt^3/48 a(D(a^0)), would add an error, not remove one). The series' first two terms:
        u^{1/2} = u^0 + dt/2 a(δρ^0 + dt/4 D(v)), v = u^0 - dt/4 a(dt/4 D(u^0))
                = u^0 + dt/2 a^0 + (dt^2/8) a(D(u^0)) - (dt^4/128) a(D(a(D(u^0)))) (:meth:`opening_rates`: two
        drifts' and a kick's launches more, at t = 0 only). The plain half-kick's error on such a mode is
        X^2/2 of u^0 (a wave of X^2/4 of its amplitude each way), this one's X^6/16. A start at rest
        (u^0 = 0) is the plain start, bit for bit. du/dt is then a(δρ^0 + dt/4 D(v)), so u at t = 0
        (:meth:`synchronise`) is u^0; p is c0^2 δρ^0 again."""
        st = self.state
        if self.zones is not None:  # the zones' particles start on their wave
            drho0, u0 = self.zones.start_fields(drho0, u0)
        extra = st.n_all - self.n_real
        if extra:  # the ghosts' state is copied from their partners below
            drho0 = np.concatenate([drho0, np.zeros(extra)])
            u0 = np.concatenate([u0, np.zeros((extra, st.dim))])
        st.set_fields(drho0, u0)
        wp.launch(self.derive_kernel, st.n_all, inputs=[st.drho[0], *st.media, int(self.linear)],
                  outputs=[st.inv_rho[0], st.pr], device=st.device)
        if self.boundary is not None:
            self.boundary.start(drho0)
        if self.walls_moving is not None:
            self.walls_moving.density(st, 0, dt)
        # (order 4 takes no zones: their folded drift is not the plain rate)
        moving = bool(consistent) and self.zone_arrays is None and bool(np.any(u0[:self.n_real] != 0.0))
        if moving:
            self.opening_rates(dt)
        self.kick(0.5 * dt, dt, opening=True)
        if moving:  # p (and 1/ρ) of δρ^0 again: the opening drifts left those of δρ^0 + dt/4 D(v)
            wp.launch(self.derive_kernel, st.n_all, inputs=[st.drho[0], *st.media, int(self.linear)],
                      outputs=[st.inv_rho[0], st.pr], device=st.device)

    def opening_rates(self, dt: float) -> None:
        """What the consistent opening half-kick reads (:meth:`start`): δρ^0 + dt/4 D(v) in the other buffer
        and its p, with v = u^0 - dt/4 a(dt/4 D(u^0)); u is u^0 again after, the current buffer unchanged, the
        clock at t = 0. The drift's and the kick's own kernels, with the interface's image correction and the
        walls' ghosts; no source, zone, layer or diffusion acts (no part of the rates' Taylor terms; order 4
        takes no zones or layers). u_sync holds u^0 meanwhile."""
        st, s, quarter = self.state, self.state.scalar, 0.25 * dt
        self._opening_drift(wp.zeros_like(st.drho[0]), quarter)  # dt/4 D(u^0), from rest
        wp.copy(st.u_sync, st.u)
        wp.launch(self.kick_kernel, self.n_real,
                  inputs=[self.structure.arrays, st.pr, st.clock, s(-quarter), *self.kick_arrays()],
                  outputs=[st.u, st.du_dt], device=st.device)  # v
        if self.image is not None:
            self.image.after_kick(st, -quarter)
        if self.boundary is not None:
            self.boundary.mirror_velocity()
        else:
            self.share(st.u, st.du_dt)
        self._opening_drift(st.drho[0], quarter)  # δρ^0 + dt/4 D(v)
        wp.copy(st.u, st.u_sync)

    def _opening_drift(self, drho_in, tau: float) -> None:
        """``drho_in`` + ``tau`` D(u) (1/ρ_j of δρ^0) into buffer 1 and p from it, the image correction's share
        and the ghosts'; the clock set back to t = 0."""
        st = self.state
        wp.launch(self.drift_kernel, self.n_real, inputs=[self.structure.arrays, drho_in, *self.drift_arrays(0),
                                                          st.scalar(tau)],
                  outputs=[st.drho[1], st.inv_rho[1], st.pr], device=st.device)
        st.clock.zero_()  # the drift set clock[1] = 1
        if self.image is not None:
            self.image.after_drift(st, 1, tau)
        if self.boundary is not None:
            self.boundary.mirror_density(1)
        else:
            self.share(st.drho[1], st.inv_rho[1], st.pr)

    def synchronise(self, dt: float) -> None:
        """u_sync = u^{n+1/2} - dt/2 a^n: u at δρ's time level, for the real particles."""
        st = self.state
        wp.launch(self.sync_kernel, self.n_real, inputs=[st.u, st.du_dt, st.scalar(0.5 * dt)],
                  outputs=[st.u_sync], device=st.device)
