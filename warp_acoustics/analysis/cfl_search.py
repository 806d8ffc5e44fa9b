"""The CFL at which runs actually blow up, found by bisection — the measured counterpart of physics/stability.py.

physics/stability.py predicts the largest stable CFL from the von Neumann symbol (or the
operator assembled on the particles). :func:`find_limit` measures it: it bisects
the CFL between a run that stays bounded and one that the energy guard stops,
without looking at the prediction, so the search cannot be steered towards it.

A run is any callable ``run(cfl=..., **kwargs)`` returning an object with
``diverged`` (None, or the :class:`~warp_acoustics.errors.SimulationDiverged`
the guard raised, with its ``step``) and ``cfl`` (the CFL actually run, which
rounding dt to whole steps may move off the one asked for), e.g. the closed
tube of ``scenarios/closed_tube.py``:

    from scenarios import closed_tube
    find_limit(closed_tube.run, kernel="cubic", h_ratio=2.0, n=200, n_steps=4000, record=False)
"""

from __future__ import annotations

from typing import Callable

from warp_acoustics import validation
from warp_acoustics.errors import ConfigError


def diverges(run: Callable, cfl: float, **kwargs) -> tuple:
    """(diverged?, the CFL actually run, the step at which the guard fired or None) of ``run(cfl=cfl, **kwargs)``."""
    r = run(cfl=cfl, **kwargs)
    return r.diverged is not None, r.cfl, (r.diverged.step if r.diverged is not None else None)


def find_limit(run: Callable, rel_tol: float = 1e-4, lo: float = 1.0, hi: float = 3.0, **kwargs) -> dict:
    """Bisect the CFL of ``run(cfl=..., **kwargs)`` between a bounded run and a diverging one to ``rel_tol``.

    The bracket starts at [lo, hi]; it is halved downwards while ``lo`` diverges and
    doubled upwards while ``hi`` stays bounded. Returns ``found_lo`` (the largest CFL
    run that stayed bounded), ``found_hi`` (the smallest that diverged), ``found``
    (their mean), ``runs`` and ``step_detected_at_found_hi``.
    """
    rel_tol = validation.positive("rel_tol", rel_tol)
    lo = validation.positive("lo", lo)
    hi = validation.positive("hi", hi)
    if not hi > lo:
        raise ConfigError("hi", f"must exceed lo = {lo:g}, got {hi:g}")
    runs = 0
    while True:
        d, lo_run, _ = diverges(run, lo, **kwargs)
        runs += 1
        if not d:
            break
        hi, lo = lo, lo / 2
    while True:
        d, hi_run, hi_step = diverges(run, hi, **kwargs)
        runs += 1
        if d:
            break
        lo_run, hi = hi_run, hi * 2
    lo, hi = lo_run, hi_run
    while hi - lo > rel_tol * lo:
        mid = 0.5 * (lo + hi)
        d, run_cfl, step = diverges(run, mid, **kwargs)
        runs += 1
        if d:
            hi, hi_step = run_cfl, step
        else:
            lo = run_cfl
    return dict(found_lo=lo, found_hi=hi, found=0.5 * (lo + hi), runs=runs, step_detected_at_found_hi=hi_step)
