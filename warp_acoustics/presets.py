"""Named method configurations, chosen from the accuracy sweep (docs/accuracy.md).

A preset fills SolverConfig fields; anything given explicitly — a command-line
flag or a keyword of ``run()`` — overrides it:

    one_way.run(preset="accurate")                  # the preset as it is
    one_way.run(preset="accurate", dx=0.05)         # the preset with another spacing
    python -m scenarios.one_way --preset fast --precision float32

=============  ================================================================
``accurate``   the sweep's Pareto point that meets the targets on both scenes
               (rms <= 1e-3 pA, front overshoot <= 1 % pA, stepping <= 1 s on the
               CPU device) with the lowest error within half that budget
``fast``       the cheapest point of the sweep with rms error <= 1e-2 pA on both
               scenes
               (both among h >= 1.2 dx: h = dx, the nearest-neighbour stencil, is
               more accurate still on the exact lattice but breaks down on the
               slightest disorder; see docs/accuracy.md)
``paper``      the paper's "standard SPH": cubic spline, h = 1.3 dx, all-pair
               search evaluated in every step, eqs. (4)-(5) as printed
=============  ================================================================

The numbers behind each choice, and the commands that reproduce them, are in
docs/accuracy.md; ``python -m benchmarks.accuracy_sweep`` prints the rules'
choice again on the machine at hand.
"""

from __future__ import annotations

from typing import Optional

from .errors import ConfigError
from .solver import SolverConfig

# From `python -m benchmarks.accuracy_sweep` (docs/data/accuracy_sweep.json), Warp 1.19, CPU device
# (numbers: one_way / counter_propagating):
# accurate: family "c12_kgc_lin_lim" (cubic spline, h = 1.2 dx, gradient correction, linearised
#   rates, CFL 0.98 of its lattice limit 1.934) at dx = 0.025 m: rms 3.37e-4 / 2.15e-4 pA,
#   front overshoot 5.6e-3 / 3.9e-3 pA, stepping 0.12 / 0.31 s;
# fast: family "c13_kgc_lin_lim" (cubic, h = 1.3 dx, correction, linearised rates, CFL 1.91)
#   at dx = 0.4 m: rms 7.5e-3 / 4.6e-3 pA, stepping 3.3 / 5.3 ms (at these few milliseconds the
#   h = 1.2 dx family at dx 0.4 m is within the run-to-run noise: 3.6 / 6.8 ms).
PRESETS = {
    "accurate": dict(kernel="cubic", h_ratio=1.2, correction="kgc", formulation="linear", cfl=1.895, dx=0.025),
    "fast": dict(kernel="cubic", h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.91, dx=0.4),
    "paper": dict(kernel="cubic", h_ratio=1.3, neighbours="allpairs", update="every_step", cfl=1.0, dx=0.05),
}


def preset_fields(name: Optional[str]) -> dict:
    """The SolverConfig fields of preset ``name`` (empty for None); ConfigError naming ``preset`` otherwise."""
    if name is None:
        return {}
    if name not in PRESETS:
        raise ConfigError("preset", f"must be one of {', '.join(PRESETS)}; got {name!r}")
    return dict(PRESETS[name])


def solver_config(preset: Optional[str] = None, **overrides) -> SolverConfig:
    """SolverConfig from ``preset`` with ``overrides`` on top; an override of None means "not given"."""
    fields = preset_fields(preset)
    fields.update({k: v for k, v in overrides.items() if v is not None})
    try:
        return SolverConfig(**fields)
    except TypeError as e:  # an unknown keyword
        raise ConfigError("config", str(e)) from None
