"""State in and out of a run: snapshots, the initial state's checks, a checkpoint's checks.

What :class:`warp_acoustics.solver.simulation.Simulation` hands out and takes back: a
:class:`Snapshot` of the fields on the host, the initial state (δρ0, u0) checked
(:func:`initial_state`), and a checkpoint (``Simulation.checkpoint_state``) checked
against the run it resumes (:func:`check_resume_state`) before anything is put back
on the device. Checkpoints are plain NumPy arrays (io/files.py writes them as .npz, no pickle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from warp_acoustics.errors import ConfigError


@dataclass
class Snapshot:
    """The state at one time level, on the host in float64.

    Attributes:
        step: step index n.   t: time t^n, s.
        x: positions, m, (N, d) (the particle set's own array: do not modify).
        drho: δρ, kg/m^3, (N,).   p: pressure, Pa, (N,).   u: velocity at t^n, m/s, (N, d).
    """

    step: int
    t: float
    x: np.ndarray
    drho: np.ndarray
    p: np.ndarray
    u: np.ndarray


def initial_state(initial, n: int, dim: int, rho0: np.ndarray) -> tuple:
    """``initial`` = (δρ0 (n,) kg/m^3, u0 (n, dim) m/s) checked and as float64 copies, or None: rest.

    ConfigError where a shape is wrong, a value not finite, or ρ0 + δρ0 <= 0 somewhere
    (``rho0``: (n,) or a scalar, kg/m^3).
    """
    if initial is None:
        return np.zeros(n), np.zeros((n, dim))
    try:
        drho0, u0 = initial
    except (TypeError, ValueError):
        raise ConfigError("initial", "must be a pair (drho0, u0) of arrays of shapes (N,) and (N, d)") from None
    out = []
    for name, a, shape in (("drho0", drho0, (n,)), ("u0", u0, (n, dim))):
        try:
            a = np.array(a, dtype=np.float64).reshape(shape)
        except (TypeError, ValueError):
            raise ConfigError(f"initial {name}", f"must be an array of shape {shape}") from None
        if not np.all(np.isfinite(a)):
            raise ConfigError(f"initial {name}", "must be finite")
        out.append(a)
    if np.any(rho0 + out[0] <= 0.0):
        raise ConfigError("initial drho0", f"must keep rho0 + drho0 > 0 (rho0 = {np.min(rho0)})")
    return out[0], out[1]


def check_resume_state(state, arrays: dict, dt: float, n_steps: int, interval: int, chunk: int) -> dict:
    """``state`` (a checkpoint: Simulation.checkpoint_state) checked against the run it resumes: ``arrays`` the
    run's device arrays a checkpoint holds, by name (their shapes and types), and its schedule. ConfigError
    naming ``resume`` where it is not a state of this run; ``state`` otherwise."""
    if not isinstance(state, dict):
        raise ConfigError("resume", f"must be a dict from Simulation.checkpoint_state, got {type(state).__name__}")
    missing = [k for k in (*arrays, "cur", "step", "n_steps", "dt", "interval", "chunk_steps", "e0")
               if k not in state]
    if missing:
        raise ConfigError("resume", f"the state lacks {', '.join(missing)} (not a state of this run)")
    for key, value in {"n_steps": n_steps, "dt": dt, "interval": interval, "chunk_steps": chunk}.items():
        got = np.asarray(state[key]).item()
        if got != value:
            raise ConfigError("resume", f"the state was saved with {key} = {got!r}, this run has {value!r} "
                              "(not the same run)")
    for key, target in arrays.items():
        a, like = np.asarray(state[key]), target.numpy()
        if a.shape != like.shape or a.dtype != like.dtype:
            raise ConfigError("resume", f"{key} has shape {a.shape} and type {a.dtype}, this run needs "
                              f"{like.shape} of {like.dtype} (not the same run or precision)")
    step, cur = int(np.asarray(state["step"])), int(np.asarray(state["cur"]))
    if not (0 < step < n_steps) or cur not in (0, 1) or int(np.asarray(state["clock"])[0]) != step:
        raise ConfigError("resume", f"inconsistent state: step {step} of {n_steps}, buffer {cur}")
    if not math.isfinite(float(np.asarray(state["e0"]))):
        raise ConfigError("resume", "the guard's reference energy e0 is not finite")
    return state
