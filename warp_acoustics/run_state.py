"""State in and out of a 1D run: the initial field, snapshots, the guard's kept state, checkpoints.

* in: :func:`initial_state` checks a user's (δρ0, u0); :func:`start_fields` puts the
  driven and transparent zones on their wave at t = 0; :meth:`RunState.load` puts a
  checkpoint back on the device, after :func:`check_resume_state` has compared it
  with the run;
* out: :meth:`RunState.snapshot` (the state as a host :class:`Snapshot`, u
  synchronised to δρ's time), :meth:`RunState.checkpoint` (everything the rest of
  the run depends on, as plain NumPy arrays);
* the energy guard's memory: :meth:`RunState.keep_good` keeps the state that passed
  a check on the device (guard.py), :meth:`RunState.good_snapshot` brings it back
  when a later check fails.
"""

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from .errors import ConfigError
from .guard import KeptState

STATE_ARRAYS = ("drho", "inv_rho", "pr", "u", "du_dt", "clock")


@dataclass
class Snapshot:
    """The state at one time level, on the host in float64.

    Attributes:
        step: step index n.
        t: time t^n, s.
        x: positions, m, shape (N,) (the particle set's own array: do not modify).
        drho: δρ, kg/m^3, shape (N,).
        p: pressure, Pa, shape (N,).
        u: velocity at t^n, m/s, shape (N,).
    """

    step: int
    t: float
    x: np.ndarray
    drho: np.ndarray
    p: np.ndarray
    u: np.ndarray


def initial_state(initial, n: int, rho0: float) -> tuple:
    """Validate ``initial`` = (δρ0, u0), each of shape (n,) and finite, or None (rest)."""
    if initial is None:
        return np.zeros(n), np.zeros(n)
    try:
        drho0, u0 = initial
    except (TypeError, ValueError):
        raise ConfigError("initial", "must be a pair (drho0, u0) of arrays of shape (N,)") from None
    out = []
    for name, a in (("drho0", drho0), ("u0", u0)):
        try:
            a = np.array(a, dtype=np.float64)
        except (TypeError, ValueError):
            a = None
        if a is None or a.shape != (n,):
            raise ConfigError(f"initial {name}", f"must be an array of {n} numbers (one per particle)")
        if not np.all(np.isfinite(a)):
            raise ConfigError(f"initial {name}", "must be finite")
        out.append(a)
    if np.any(rho0 + out[0] <= 0.0):
        raise ConfigError("initial drho0", f"must keep rho0 + drho0 > 0 (rho0 = {rho0})")
    return out[0], out[1]


def start_fields(particles, boundary, medium, initial) -> tuple:
    """(δρ0, u0) at t = 0 on the host: free particles at ``initial`` (checked), driven ones on their
    zone's wave, and the transparent zones' relaxed particles on their wave too."""
    p, m = particles, medium
    drho0, u0 = initial
    drho0 = drho0.copy()
    for i, z in enumerate(p.zones):
        sel = p.zone_of == i
        drho0[sel] = z.pressure(p.x[sel], 0.0, m.c0) / m.c0**2
    if boundary is not None:  # transparent zones start on their wave, as driven ones do
        u0 = u0.copy()
        for i, z in enumerate(p.zones):
            sel = boundary.relax[boundary.target == i]
            drho0[sel] = z.pressure(p.x[sel], 0.0, m.c0) / m.c0**2
            u0[sel] = z.velocity(p.x[sel], 0.0, m.c0, m.rho0)
    return drho0, u0


def check_resume_state(state, n: int, scalar, dt, n_steps, interval, chunk_steps) -> dict:
    """A :meth:`Simulation.checkpoint_state` checked against a run of ``n`` particles in ``scalar``
    precision with this schedule: ConfigError naming ``resume`` and what differs; returns ``state``."""
    if not isinstance(state, dict):
        raise ConfigError("resume", f"must be a dict from Simulation.checkpoint_state, got {type(state).__name__}")
    missing = [k for k in STATE_ARRAYS + ("cur", "step", "n_steps", "dt", "interval", "chunk_steps", "e0")
               if k not in state]
    if missing:
        raise ConfigError("resume", f"the state lacks {', '.join(missing)}")
    want = {"n_steps": n_steps, "dt": dt, "interval": interval, "chunk_steps": chunk_steps}
    for key, value in want.items():
        got = np.asarray(state[key]).item()
        if got != value:
            raise ConfigError("resume", f"the state was saved with {key} = {got!r}, this run has {value!r} "
                              "(not the same run)")
    dtype = np.dtype(np.float64 if scalar == wp.float64 else np.float32)
    for key in STATE_ARRAYS:
        a = np.asarray(state[key])
        shape, dt_ = ((2,), np.dtype(np.int32)) if key == "clock" else ((n,), dtype)
        if a.shape != shape or a.dtype != dt_:
            raise ConfigError("resume", f"{key} has shape {a.shape} and type {a.dtype}, this run needs "
                              f"{shape} of {dt_} (not the same run or precision)")
    step, cur = int(np.asarray(state["step"])), int(np.asarray(state["cur"]))
    if not (0 < step < n_steps) or cur not in (0, 1) or int(state["clock"][0]) != step:
        raise ConfigError("resume", f"inconsistent state: step {step} of {n_steps}, buffer {cur}, "
                          f"clock {state['clock'].tolist()}")
    if not math.isfinite(float(state["e0"])):
        raise ConfigError("resume", "the guard's reference energy e0 is not finite")
    return state


class RunState:
    """State in and out of a stepper.Stepper over its particle set (see the module docstring)."""

    def __init__(self, stepper, particles, medium):
        self.stepper, self.particles, self.medium = stepper, particles, medium
        st = stepper
        self.good = KeptState(st.drho[0], st.u, st.du_dt, st.clock)  # see guard.py

    def _fields(self):
        st = self.stepper
        return st.drho[st.cur], st.u, st.du_dt, st.clock

    def snapshot(self, dt) -> Snapshot:
        """The current state as a host :class:`Snapshot` (u synchronised to δρ's time)."""
        st = self.stepper
        st.synchronise(dt)
        step = int(st.clock.numpy()[0])
        drho = st.drho[st.cur].numpy().astype(np.float64)
        return Snapshot(step, step * dt, self.particles.x, drho, self.medium.c0**2 * drho,
                        st.u_sync.numpy().astype(np.float64))

    def keep_good(self) -> None:
        """Keep the current state on the device as the last that passed the guard."""
        self.good.keep(*self._fields())

    def good_snapshot(self, dt) -> Snapshot:
        """The state kept by :meth:`keep_good`, made current, as a host :class:`Snapshot`."""
        self.good.restore(*self._fields())
        return self.snapshot(dt)

    def arrays(self) -> dict:
        """The loop's per-particle state (:data:`STATE_ARRAYS`), host copies of the current buffers, and ``cur``."""
        st = self.stepper
        cur = st.cur
        arrays = {"drho": st.drho[cur], "inv_rho": st.inv_rho[cur], "pr": st.pr, "u": st.u, "du_dt": st.du_dt,
                  "clock": st.clock}
        out = {k: a.numpy().copy() for k, a in arrays.items()}
        out["cur"] = np.int64(cur)
        return out

    def checkpoint(self, info: dict, probes=None) -> dict:
        """:meth:`arrays`, the probes' samples, and the schedule ``info`` (done, n_steps, dt, interval,
        chunk_steps) and the guard's e0 that the rest of the run depends on."""
        out = self.arrays()
        if probes is not None:
            out.update(probes.state())
        out.update(step=np.int64(info["done"]), n_steps=np.int64(info["n_steps"]), dt=np.float64(info["dt"]),
                   interval=np.int64(info["interval"]), chunk_steps=np.int64(info["chunk_steps"]),
                   e0=np.float64(info["e0"]), n_particles=np.int64(self.particles.n))
        return out

    def load(self, state, probes=None) -> tuple:
        """Put a checkpoint back on the device; return (step, e0)."""
        st = self.stepper
        cur = int(np.asarray(state["cur"]))
        st.cur = cur
        dev = st.device
        targets = {"drho": st.drho[cur], "inv_rho": st.inv_rho[cur], "pr": st.pr, "u": st.u, "du_dt": st.du_dt,
                   "clock": st.clock}
        for key, target in targets.items():
            target.assign(wp.array(np.ascontiguousarray(state[key]), dtype=target.dtype, device=dev))
        if probes is not None:
            probes.load_state(state, dev)
        return int(np.asarray(state["step"])), float(np.asarray(state["e0"]))

    def nbytes(self) -> int:
        """Device memory of the kept state, bytes."""
        return sum(a.capacity for a in self.good.values())
