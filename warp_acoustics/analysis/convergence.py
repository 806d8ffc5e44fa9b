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


def loglog_crossing(x_a: Sequence[float], y_a: Sequence[float], x_b: Sequence[float], y_b: Sequence[float]) -> list:
    """Where two lines y(x) cross on log-log axes: each piecewise linear in (log x, log y) through its points
    (x increasing after sorting; positive finite values), compared over the x range both cover.

    Returns a list of {``x``, ``y``, ``below_after``} (``below_after``: "a" or "b", the line that is lower just
    past the crossing), in increasing x; empty where one line stays below the other over the common range (or the
    ranges do not overlap).
    """
    def prep(x, y):
        x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
        if x.shape != y.shape or x.size < 2 or not (np.all(x > 0) and np.all(y > 0) and np.all(np.isfinite(x))
                                                     and np.all(np.isfinite(y))):
            raise ConfigError("error", f"need two or more positive finite points, got x = {x.tolist()}, "
                                       f"y = {y.tolist()}")
        order = np.argsort(x)
        return np.log(x[order]), np.log(y[order])

    la, lya = prep(x_a, y_a)
    lb, lyb = prep(x_b, y_b)
    lo, hi = max(la[0], lb[0]), min(la[-1], lb[-1])
    if lo >= hi:
        return []
    knots = np.unique(np.concatenate([[lo, hi], la[(la > lo) & (la < hi)], lb[(lb > lo) & (lb < hi)]]))
    d = np.interp(knots, la, lya) - np.interp(knots, lb, lyb)
    out = []
    for k in range(knots.size - 1):
        if d[k] == 0.0 or d[k] * d[k + 1] >= 0.0:
            continue
        f = d[k] / (d[k] - d[k + 1])
        lx = knots[k] + f * (knots[k + 1] - knots[k])
        out.append({"x": float(np.exp(lx)), "y": float(np.exp(np.interp(lx, la, lya))),
                    "below_after": "a" if d[k + 1] < 0.0 else "b"})
    return out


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
