"""How many particles per wavelength a method needs: one point of the resolution study, and its threshold.

A point runs a 1D travelling-wave scene (``scenarios.one_way``) at spacing ``dx``
with the frequency set so that a wavelength spans ``ppw`` spacings
(omega = 2 pi c0 / (ppw dx)); the wave enters through a source zone one
wavelength (at least 8 dx) wide and travels ``wavelengths`` wavelengths (t_end =
that many periods, the domain just long enough). Everything in 1D then scales
with ppw, the CFL and the travelled distance alone, so dx does not matter.
The threshold of a method is the smallest ppw from which on every point's rms
error stays at or below a tolerance of the amplitude;
``scene.MIN_POINTS_PER_WAVELENGTH`` is the one measured this way
(``python -m benchmarks.resolution_limit``).

    from scenarios import one_way
    resolution_point(one_way, "accurate", 16.0, 0.05, 4.0)["rms_error_rel"]
"""

from __future__ import annotations

import math
from typing import Optional

from warp_acoustics import validation
from warp_acoustics.errors import SimulationDiverged

KEYS = ("rms_error_rel", "max_error_rel", "rms_error_rel_smooth", "phase_error_rad", "amplitude_error_rel",
        "n_particles", "n_steps")


def resolution_point(scene_module, preset: Optional[str], ppw: float, dx: float, wavelengths: float,
                     c0: float = 340.0) -> dict:
    """Run ``scene_module`` (whose ``run`` takes omega, t_end, length, x_min) at ``ppw`` points per wavelength.

    ``preset`` None is the default method. A run the energy guard stops is a row with
    status ``"diverged"`` (and the partial run's metrics where there are any).
    """
    ppw = validation.positive("ppw", ppw)
    dx = validation.positive("dx", dx)
    wavelengths = validation.positive("wavelengths", wavelengths)
    lam = ppw * dx
    omega = 2.0 * math.pi * c0 / lam
    t_end = wavelengths * lam / c0
    try:
        m = scene_module.run(dx=dx, preset=preset, omega=omega, t_end=t_end, length=wavelengths * lam,
                             x_min=-max(lam, 8 * dx), allow_under_resolved=True).metrics
        status = m["status"]
    except SimulationDiverged as e:
        m, status = (e.partial.metrics if e.partial is not None else {}), "diverged"
    return dict(method=preset or "default", points_per_wavelength=ppw, omega=omega, t_end=t_end, status=status,
                **{k: m.get(k) for k in KEYS})


def threshold(rows, tolerance: float) -> float:
    """Smallest ppw from which on every row is ok with rms_error_rel <= tolerance (nan if none)."""
    good = None
    for r in sorted(rows, key=lambda r: -r["points_per_wavelength"]):
        ok = r["status"] == "ok" and r["rms_error_rel"] is not None and r["rms_error_rel"] <= tolerance
        if not ok:
            break
        good = r["points_per_wavelength"]
    return good if good is not None else float("nan")


def threshold_text(method: str, limit: float, rows, tolerance: float) -> str:
    """The printed threshold of ``method``; where there is none (``limit`` NaN: even the finest point's rms
    error is above ``tolerance``, or it did not end ok), what the finest point measured and where it held."""
    if limit == limit:
        return f"threshold ({method}): rms error <= {tolerance:g} pA from {limit:g} points per wavelength on"
    finest = max(rows, key=lambda r: r["points_per_wavelength"])
    err, ppw = finest["rms_error_rel"], f"{finest['points_per_wavelength']:g}"
    held = [f"{r['points_per_wavelength']:g}" for r in rows
            if r["status"] == "ok" and r["rms_error_rel"] is not None and r["rms_error_rel"] <= tolerance]
    line = f"threshold ({method}): none: "
    line += (f"at the finest {ppw} points per wavelength the rms error is {err:.3g} pA (> {tolerance:g})"
             if finest["status"] == "ok" and err is not None else
             f"the finest {ppw} points per wavelength ended {finest['status']}")
    return line + (f"; at or below {tolerance:g} pA only at {', '.join(held)}" if held else "")
