"""The 1D leapfrog on the device: the state arrays, the two halves of a step and their graphs.

Per step n -> n+1, with δρ held at whole steps and u at half steps (solver.py):

    drift:  δρ^{n+1}  = δρ^n + dt · eq. (4)(u^{n+1/2}, δρ^n)   then the walls', layers' and zones' share
    kick:   u^{n+3/2} = u^{n+1/2} + dt · eq. (5)(δρ^{n+1})      then the walls', layers' and zones' share

:class:`Stepper` holds δρ and 1/ρ in two buffers each (the drift reads the
neighbours' old values while writing new ones; ``cur`` says which is current),
p/ρ², u at the half step, du/dt and the device step clock
(equations.drift_clock). Its kernels are those of the run's structure and
options (equations.make_step_kernels), typed for the run's precision, all
loaded before anything is captured. It captures a chunk of steps, or each half,
into graphs (``wp.ScopedCapture``, CPU and CUDA), which removes the per-launch
overhead on small problems.
"""

import time

import numpy as np
import warp as wp

from . import boundaries as bd
from . import equations as eq


class Stepper:
    """The state and the step of a run over a particle_setup.ParticleSetup (see the module docstring).

    Public state (device arrays, run precision; ``cur`` indexes the current buffer):
    ``drho[2]``, ``inv_rho[2]``, ``pr`` (p/ρ²), ``u`` (u^{n+1/2}), ``du_dt``, ``u_sync``
    (u^n after :meth:`synchronise`), ``clock`` (int32 (2,): the step n).
    """

    def __init__(self, setup, medium):
        self.setup, self.medium = setup, medium
        s, dev, n = setup.scalar, setup.device, setup.particles.n
        self.scalar, self.device, self.n = s, dev, n
        self.drho = [wp.zeros(n, dtype=s, device=dev), wp.zeros(n, dtype=s, device=dev)]
        self.inv_rho = [wp.zeros(n, dtype=s, device=dev), wp.zeros(n, dtype=s, device=dev)]
        self.pr = wp.zeros(n, dtype=s, device=dev)
        self.u = wp.zeros(n, dtype=s, device=dev)
        self.du_dt = wp.zeros(n, dtype=s, device=dev)
        self.u_sync = wp.zeros(n, dtype=s, device=dev)
        self.clock = wp.zeros(2, dtype=wp.int32, device=dev)  # see equations.drift_clock
        self.cur = 0
        self._energy = wp.zeros(1, dtype=wp.float64, device=dev)
        self._n_bad = wp.zeros(1, dtype=wp.int32, device=dev)
        self.after_step = None  # called (dt, step, chunk) after each step (probes)

        o = setup.options
        flags = o.flags() if o is not None else ()
        self.continuity_kernel, self.momentum_kernel = eq.make_step_kernels(setup.structure, *flags)
        self.aux = eq.make_aux_kernels(s)
        self.nb = setup.structure.arrays
        # the drift kernel always takes the diffusion's tables; without them, the structure's
        # own (unread) and a one-word gradient
        self.diffusion_args = o.tables() if o is not None else (self.nb, self.nb, wp.zeros(1, dtype=s, device=dev))
        self.boundary_kernels = {k.key: eq.typed(k, s) for k in bd.KERNELS}
        self._upload_boundary()
        self.factor = self.half_factor = None
        kernels = [self.continuity_kernel, self.momentum_kernel, *self.aux.values()]
        if setup.boundary is not None:
            kernels += list(self.boundary_kernels.values())
        if o is not None:
            kernels += list(o.kernels())
        # load every kernel the loop launches before anything is captured: a module
        # loaded mid-capture would break the capture
        t0 = time.perf_counter()
        wp.force_load(device=dev, modules=list({k.module.name: k.module for k in kernels}.values()))
        self.load_time_s = time.perf_counter() - t0

    # -- the current buffers ----------------------------------------------------

    @property
    def drho_now(self):
        """δρ of the current buffer (device array)."""
        return self.drho[self.cur]

    @property
    def inv_rho_now(self):
        """1/ρ of the current buffer (device array)."""
        return self.inv_rho[self.cur]

    def nbytes(self) -> int:
        """Device memory of the state, the boundary arrays and the placeholders, bytes."""
        arrays = [*self.drho, *self.inv_rho, self.pr, self.u, self.du_dt, self.u_sync, self.clock, self._energy,
                  self._n_bad, *(self.factor or []), *(self.half_factor or [])]
        if self.setup.options is None:
            arrays.append(self.diffusion_args[2])
        if self.setup.boundary is not None:
            arrays += [self._ghost, self._partner, self._drho_sign, self._u_sign, self._relax, self._target]
        return sum(a.capacity for a in arrays)

    # -- walls, layers, transparent zones (boundaries.py) ------------------------

    def _upload_boundary(self):
        b, s, dev = self.setup.boundary, self.scalar, self.device
        if b is None:
            return
        i32 = lambda a: wp.array(np.asarray(a, dtype=np.int32), dtype=wp.int32, device=dev)  # noqa: E731
        self._ghost, self._partner = i32(b.ghost), i32(b.partner)
        self._drho_sign = wp.array(b.drho_sign, dtype=s, device=dev)
        self._u_sign = wp.array(b.u_sign, dtype=s, device=dev)
        self._relax, self._target = i32(b.relax), i32(b.target)
        # the damping factors are set by set_factors once dt is known

    def set_factors(self, dt) -> None:
        """The layers' and zones' damping factors for the time step ``dt``."""
        b = self.setup.boundary
        if b is not None:
            s, dev, sig = self.scalar, self.device, b.sigma
            # (e^{-σ τ}, e^{-σ τ/2}) for the steps (τ = dt) and the opening half-kick (τ = dt/2)
            self.factor = [wp.array(np.exp(-f * sig * dt), dtype=s, device=dev) for f in (1.0, 0.5)]
            self.half_factor = [wp.array(np.exp(-f * sig * dt), dtype=s, device=dev) for f in (0.5, 0.25)]

    def _bk(self, kernel):
        return self.boundary_kernels[kernel.key]

    def _mirror_density(self, c):
        b, s, m = self.setup.boundary, self.scalar, self.medium
        if b is not None and b.ghost.size:
            wp.launch(self._bk(bd.mirror_density), b.ghost.size,
                      inputs=[self._ghost, self._partner, self._drho_sign, s(m.rho0), s(m.c0), self.setup.linear],
                      outputs=[self.drho[c], self.inv_rho[c], self.pr], device=self.device)

    def _after_drift(self, dt):
        """Relax the layer and zone particles' δρ^{n+1}, then copy it to the ghosts."""
        b = self.setup.boundary
        if b is None:
            return
        s, m, c, st = self.scalar, self.medium, self.cur, self.setup
        if b.relax.size:
            wp.launch(self._bk(bd.relax_density), b.relax.size,
                      inputs=[self._relax, *self.factor, self._target, st.x_phase, st.zones, self.clock,
                              wp.float64(dt), self.drho[1 - c], s(m.rho0), s(m.c0), st.linear],
                      outputs=[self.drho[c], self.inv_rho[c], self.pr], device=self.device)
        self._mirror_density(c)

    def _after_kick(self, dt, kick, factors):
        """Damp the layer and zone particles' kick of length ``kick``, then copy u to the ghosts."""
        b, st = self.setup.boundary, self.setup
        if b is None:
            return
        if b.relax.size:
            wp.launch(self._bk(bd.relax_velocity), b.relax.size,
                      inputs=[self._relax, *factors, self._target, st.x_phase, st.zones, self.clock,
                              wp.float64(dt), wp.float64(kick), self.scalar(kick)], outputs=[self.u, self.du_dt],
                      device=self.device)
        if b.ghost.size:
            wp.launch(self._bk(bd.mirror_velocity), b.ghost.size, inputs=[self._ghost, self._partner, self._u_sign],
                      outputs=[self.u, self.du_dt], device=self.device)

    # -- the two halves of a step -------------------------------------------------

    def continuity(self, dt) -> None:
        """The drift's launch of eq. (4) (after the options' gradient, if on): δρ into the other buffer."""
        s, m, st = self.scalar, self.medium, self.setup
        src, dst = self.cur, 1 - self.cur
        if st.options is not None:
            st.options.before_drift(self.drho[src])
        wp.launch(self.continuity_kernel, self.n,
                  inputs=[self.nb, *self.diffusion_args, self.drho[src], self.inv_rho[src], self.u, st.x_phase,
                          st.zone_of, st.zones, self.clock, wp.float64(dt), s(m.rho0), s(m.c0), s(dt)],
                  outputs=[self.drho[dst], self.inv_rho[dst], self.pr], device=self.device)
        self.cur = dst

    def momentum(self, dt, kick) -> None:
        """The kick's launch of eq. (5): u += ``kick`` a (dt, or dt/2 at the start)."""
        st = self.setup
        wp.launch(self.momentum_kernel, self.n,
                  inputs=[self.nb, self.pr, st.x_phase, st.zone_of, st.zones, self.clock, wp.float64(dt),
                          self.scalar(kick)], outputs=[self.u, self.du_dt], device=self.device)

    def drift(self, dt) -> None:
        """The first half of a step: δρ^{n+1} (eq. (4)) and the walls', layers' and zones' share of it."""
        self.continuity(dt)
        self._after_drift(dt)

    def kick(self, dt) -> None:
        """The second half of a step: u^{n+3/2} (eq. (5)) and the walls', layers' and zones' share of it."""
        self.momentum(dt, dt)
        self._after_kick(dt, dt, self.factor)

    def step(self, dt) -> None:
        self.drift(dt)
        self.kick(dt)

    def start(self, dt, drho0: np.ndarray, u0: np.ndarray) -> None:
        """t = 0 from host δρ0 and u0 (N,): 1/ρ and p/ρ², the ghosts, then the opening half-kick to u^{1/2}."""
        s, m, dev = self.scalar, self.medium, self.device
        self.cur = 0
        self.drho[0].assign(wp.array(drho0, dtype=s, device=dev))
        wp.launch(self.aux["derive"], self.n, inputs=[self.drho[0], s(m.rho0), s(m.c0), self.setup.linear],
                  outputs=[self.inv_rho[0], self.pr], device=dev)
        self._mirror_density(0)
        self.u.assign(wp.array(u0, dtype=s, device=dev))
        self.clock.zero_()
        self.momentum(dt, 0.5 * dt)
        self._after_kick(dt, 0.5 * dt, self.half_factor)

    def synchronise(self, dt) -> None:
        """u^n into ``u_sync`` from the u^{n+1/2} the loop keeps (see equations.make_aux_kernels)."""
        st = self.setup
        wp.launch(self.aux["synchronise"], self.n,
                  inputs=[self.u, self.du_dt, st.x_phase, st.zone_of, st.zones, self.clock, wp.float64(dt),
                          self.scalar(0.5 * dt)], outputs=[self.u_sync], device=self.device)

    def energy(self, dt, owned=None) -> tuple:
        """(acoustic energy of the free particles in J/m^2, number of non-finite values); ``owned`` =
        (lo, hi): over those particles only (a slab's own, not its halo)."""
        self._energy.zero_()
        self._n_bad.zero_()
        s, m = self.scalar, self.medium
        self.synchronise(dt)
        arrays = [self.drho[self.cur], self.u_sync, self.setup.volume, self.setup.zone_of]
        if owned is not None:
            lo, hi = owned
            arrays = [a[lo:hi] for a in arrays]
        chunks = (arrays[0].shape[0] + eq.ENERGY_CHUNK - 1) // eq.ENERGY_CHUNK
        wp.launch(self.aux["energy"], chunks, inputs=arrays + [s(m.rho0), s(m.c0)],
                  outputs=[self._energy, self._n_bad], device=self.device)
        return float(self._energy.numpy()[0]), int(self._n_bad.numpy()[0])

    # -- graphs ---------------------------------------------------------------------

    def _sampled_step(self, dt, step, chunk=None):
        self.step(dt)
        if self.after_step is not None:
            self.after_step(dt, step, chunk)

    def run_steps(self, dt, first: int, count: int) -> None:
        """Steps first+1 .. first+count launched one by one (``after_step`` after each)."""
        for j in range(count):
            self._sampled_step(dt, first + j + 1)

    def capture(self, dt, steps: int):
        """A graph of ``steps`` steps (an even number: the δρ buffers are back in place after it),
        with ``after_step`` after each."""
        with wp.ScopedCapture(device=self.device, force_module_load=True) as cap:
            for j in range(steps):
                self._sampled_step(dt, j + 1, steps)
        return cap.graph

    def halves(self, dt, graph: bool) -> tuple:
        """(drift, kick) callables, each half captured once (the drift for either δρ buffer) with ``graph``."""
        if not graph:
            return (lambda: self.drift(dt)), (lambda: self.kick(dt))
        graphs = {}
        for name, half in (("drift0", self.drift), ("drift1", self.drift), ("kick", self.kick)):
            with wp.ScopedCapture(device=self.device, force_module_load=True) as cap:
                half(dt)
            graphs[name] = cap.graph

        def drift():
            wp.capture_launch(graphs[f"drift{self.cur}"])
            self.cur = 1 - self.cur

        return drift, (lambda: wp.capture_launch(graphs["kick"]))

    def halo_fields(self, after: str) -> list:
        """The device arrays the next half step reads from neighbours: ``after`` = ``drift``
        (δρ, 1/ρ, p/ρ² of the current buffer) or ``kick`` (u at the half step, du/dt)."""
        if after == "drift":
            return [self.drho[self.cur], self.inv_rho[self.cur], self.pr]
        return [self.u, self.du_dt]
