"""Order of convergence: fit the slope of error against dx on log-log axes.

    from scenarios import one_way
    study = convergence_study(one_way, [0.2, 0.1, 0.05], formulation="linear")
    study["slopes"]["rms_error_rel"], study["slopes"]["rms_error_rel_smooth"]

A slope s means error ~ dx^s at fixed h/dx, CFL and the other options (h, dt
and dx all shrink together).
"""

from __future__ import annotations

from typing import Iterable, Sequence

import numpy as np

from warp_acoustics.errors import ConfigError

DEFAULT_KEYS = ("rms_error_rel", "rms_error_rel_smooth", "front_overshoot_rel", "phase_error_rad")


def fit_order(dx: Sequence[float], error: Sequence[float]) -> dict:
    """Least-squares line through (log dx, log error): ``slope`` (the order) and ``prefactor`` C of C dx^slope.

    Needs at least two distinct spacings and positive finite errors.
    """
    dx = np.asarray(dx, dtype=np.float64)
    error = np.asarray(error, dtype=np.float64)
    if dx.shape != error.shape or dx.size < 2 or np.unique(dx).size < 2:
        raise ConfigError("dx", f"need errors at two or more distinct spacings, got dx = {dx.tolist()}")
    if not (np.all(np.isfinite(error)) and np.all(error > 0) and np.all(dx > 0)):
        raise ConfigError("error", f"need positive finite errors and spacings, got {error.tolist()}")
    slope, intercept = np.polyfit(np.log(dx), np.log(error), 1)
    fitted = intercept + slope * np.log(dx)
    return {"slope": float(slope), "prefactor": float(np.exp(intercept)),
            "max_log_residual": float(np.max(np.abs(np.log(error) - fitted)))}


def convergence_study(scene_module, dxs: Iterable[float], keys: Sequence[str] = DEFAULT_KEYS, **kwargs) -> dict:
    """Run ``scene_module.run(dx=dx, **kwargs)`` for every dx and fit the order of each metric in ``keys``.

    Returns ``rows`` (dx, the metrics in ``keys``, wall_time_s, n_particles,
    n_steps per run) and ``slopes`` / ``fits`` per key (see :func:`fit_order`; a
    signed metric such as ``phase_error_rad`` is fitted by its magnitude).
    """
    rows = []
    for dx in dxs:
        m = scene_module.run(dx=dx, **kwargs).metrics
        rows.append(dict(dx=float(dx), **{k: m[k] for k in keys}, wall_time_s=m["wall_time_s"],
                         n_particles=m["n_particles"], n_steps=m["n_steps"]))
    # signed metrics (the phase error) are fitted by magnitude
    fits = {k: fit_order([r["dx"] for r in rows], [abs(r[k]) for r in rows]) for k in keys}
    return {"rows": rows, "fits": fits, "slopes": {k: f["slope"] for k, f in fits.items()}, "config": dict(kwargs)}
