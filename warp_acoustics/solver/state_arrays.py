"""The run's device state: the arrays a leapfrog run of solver/simulation.py reads and writes.

:class:`StateArrays` owns them — their allocation, what each holds, the current buffer of the
double-buffered density, the last state that passed the guard (solver/guard.py), and their
way to and from NumPy (snapshots, checkpoints). The step (solver/stepper.py) launches its
kernels on them; the Simulation reads them through the names below. Particles are numbered
as the structure numbers them: the N real particles, then the G walls' ghosts (N + G = ``n_all``).

=============  ================  ==========  =====================================================
name           shape             dtype       holds
=============  ================  ==========  =====================================================
``drho``       2 × (N + G,)      scalar      δρ, kg/m^3, at the whole step: ``drho[cur]`` current
``inv_rho``    2 × (N + G,)      scalar      what the rates read of δρ (step_kernels), per buffer: 1/ρ,
                                             m^3/kg (several media: ρ0/ρ, 1, for paper)
``pr``         (N + G,)          scalar      of the current δρ: p/ρ^2, Pa m^6/kg^2 (one medium; several:
                                             paper) or p, Pa (the other interface forms)
``u``          (N + G,)          vec(d)      u at the half step, m/s
``du_dt``      (N + G,)          vec(d)      the last kick's acceleration a = du/dt, m/s^2
``u_sync``     (N + G,)          vec(d)      u at the whole step, u^{n+1/2} - dt/2 a^n (outputs)
``clock``      (2,)              int32       the step n (clock[0]); clock[1] the drift's n + 1
``work``       (1,)              float64     the point sources' (and moving walls') work on the field since t = 0, J
``volume``     (N,)              scalar      V_i, m^d (the real particles')
``energy_sum`` (1,)              float64     the guard's energy sum, J;  ``n_bad`` (1,) int32:
                                             its count of non-finite values
``rho0``,      (N + G,)          scalar      several media only: ρ0_i kg/m^3, c0_i m/s, Z_i = ρ0_i
``c0``, ``z``                                c0_i kg/(m^2 s) (ghosts: their partners'); None else
=============  ================  ==========  =====================================================

``media`` is what the step's kernels take for the medium: [ρ0, c0] as two numbers (one medium)
or as the two arrays (several). ``kept`` (guard.KeptState) holds device copies of δρ, u, du/dt
and the clock.
"""

from __future__ import annotations

import numpy as np
import warp as wp

from warp_acoustics.solver.guard import KeptState


class StateArrays:
    """The device arrays of a run (module doc) for ``n_all`` particles, ``n_real`` of them real.

    Args:
        n_all: N + G, the particles the state holds (the real ones, then the walls' ghosts).
        volume: the real particles' volumes, m^d, (N,).
        dim, scalar, device: vectors of ``dim`` components of ``scalar`` (wp.float32 / wp.float64) on ``device``.
        rho0, c0: one medium: the two numbers (kg/m^3, m/s); several media: per-particle arrays (N + G,)
            (the ghosts' entries their partners').
        multi: several media (``rho0``, ``c0`` per particle; Z = ρ0 c0 stored too).
    """

    def __init__(self, n_all: int, volume: np.ndarray, dim: int, scalar, device, rho0, c0, multi: bool):
        s, dev = scalar, device
        self.n_all, self.dim, self.scalar, self.device = int(n_all), dim, scalar, device
        self.vec = wp.types.vector(dim, s)
        n = self.n_all
        self.volume = wp.array(volume, dtype=s, device=dev)
        self.drho = [wp.zeros(n, dtype=s, device=dev), wp.zeros(n, dtype=s, device=dev)]
        self.inv_rho = [wp.zeros(n, dtype=s, device=dev), wp.zeros(n, dtype=s, device=dev)]
        self.pr = wp.zeros(n, dtype=s, device=dev)
        self.u = wp.zeros(n, dtype=self.vec, device=dev)
        self.du_dt = wp.zeros(n, dtype=self.vec, device=dev)
        self.u_sync = wp.zeros(n, dtype=self.vec, device=dev)
        self.clock = wp.zeros(2, dtype=wp.int32, device=dev)
        self.work = wp.zeros(1, dtype=wp.float64, device=dev)
        self.kept = KeptState(self.drho[0], self.u, self.du_dt, self.clock)  # see solver/guard.py
        self.energy_sum = wp.zeros(1, dtype=wp.float64, device=dev)
        self.n_bad = wp.zeros(1, dtype=wp.int32, device=dev)
        self.multi = bool(multi)
        self.rho0 = self.c0 = self.z = None
        if self.multi:  # several: ρ0, c0 per particle, and Z
            rho0, c0 = np.asarray(rho0), np.asarray(c0)
            self.rho0 = wp.array(rho0, dtype=s, device=dev)
            self.c0 = wp.array(c0, dtype=s, device=dev)
            self.z = wp.array(rho0 * c0, dtype=s, device=dev)
            self.media = [self.rho0, self.c0]
        else:  # one medium: ρ0, c0 as numbers
            self.media = [s(rho0), s(c0)]
        self.cur = 0

    # -- the double buffer ----------------------------------------------------

    @property
    def current_drho(self) -> wp.array:
        """δρ of the current buffer, ``drho[cur]``."""
        return self.drho[self.cur]

    @property
    def current_inv_rho(self) -> wp.array:
        """What the rates read of the current δρ, ``inv_rho[cur]``."""
        return self.inv_rho[self.cur]

    # -- state in and out -----------------------------------------------------

    def set_fields(self, drho0: np.ndarray, u0: np.ndarray) -> None:
        """δρ (N + G,) kg/m^3 into buffer 0 (made current) and u (N + G, d) m/s; the clock and work zeroed."""
        s, dev = self.scalar, self.device
        self.cur = 0
        self.drho[0].assign(wp.array(drho0, dtype=s, device=dev))
        self.u.assign(wp.array(u0, dtype=self.vec, device=dev))
        self.clock.zero_()
        self.work.zero_()

    def named(self) -> dict:
        """The arrays the rest of a run depends on, by name (what a checkpoint holds of this state)."""
        return {"drho": self.current_drho, "inv_rho": self.current_inv_rho, "pr": self.pr, "u": self.u,
                "du_dt": self.du_dt, "clock": self.clock, "work": self.work}

    def host_fields(self, n: int) -> tuple:
        """(step, δρ (n,) float64, u_sync (n, d) float64) of the first ``n`` particles, on the host."""
        step = int(self.clock.numpy()[0])
        drho = self.current_drho.numpy()[:n].astype(np.float64)
        u = self.u_sync.numpy()[:n].astype(np.float64).reshape(-1, self.dim)
        return step, drho, u

    def load(self, values: dict, others: dict = None) -> None:
        """Put a checkpoint back: the buffer ``values["cur"]`` made current, then ``values[name]`` (NumPy) copied
        into each array of :meth:`named` and of ``others`` (another part's arrays, by name)."""
        self.cur = int(np.asarray(values["cur"]))
        for key, target in {**self.named(), **(others or {})}.items():
            target.assign(wp.array(np.ascontiguousarray(values[key]), dtype=target.dtype, device=self.device))

    def keep_good(self) -> None:
        """Keep the current state on the device as the last that passed the guard."""
        self.kept.keep(self.current_drho, self.u, self.du_dt, self.clock)

    def restore_good(self) -> None:
        """Make the state kept by :meth:`keep_good` current again."""
        self.kept.restore(self.current_drho, self.u, self.du_dt, self.clock)

    def total(self) -> tuple:
        """(energy_sum[0] J, n_bad[0]) on the host: what the guard's energy launch summed."""
        return float(self.energy_sum.numpy()[0]), int(self.n_bad.numpy()[0])

    def device_arrays(self) -> list:
        """Every device array held here (the medium's included), each once."""
        arrays = [self.volume, *self.drho, *self.inv_rho, self.pr, self.u, self.du_dt, self.u_sync, self.clock,
                  self.work, self.energy_sum, self.n_bad, *self.kept.values()]
        arrays += [a for a in (self.rho0, self.c0, self.z) if a is not None]
        return arrays
