"""Named method configurations, chosen from the accuracy sweep (docs/accuracy.md), valid in every dimension.

A preset is a method: kernel, h/dx, the accuracy options, the neighbour search and a
CFL number chosen as a fraction of the stability limit of the run's own dimension
and options (the von Neumann analysis, physics/stability.py), so that it holds in 1D, 2D and
3D alike. Its spacing ``dx`` is the sweep's, and serves the scenes that have no
spacing of their own (the 1D tubes); a scene whose spacing follows from its
wavelength or its lengths (every 2D/3D scene, the interface) keeps its own.
Anything given explicitly — a command-line flag or a keyword of ``run()`` —
overrides the preset:

    one_way.run(preset="accurate")                  # the preset as it is
    one_way.run(preset="accurate", dx=0.05)         # the preset with another spacing
    python -m scenarios.one_way --preset fast --precision float32
    python -m scenarios.periodic_pulse --dim 3 --preset accurate

=============  ================================================================
``accurate``   the sweep's Pareto point that meets the targets on both scenes
               (rms <= 1e-3 pA, front overshoot <= 1 % pA, stepping <= 1 s on the
               CPU device) with the lowest error within half that budget
``fast``       the cheapest point of the sweep with rms error <= 1e-2 pA on both
               scenes
               (both among h >= 1.2 dx: h = dx, the nearest-neighbour stencil, is
               more accurate still on the exact lattice but breaks down on the
               slightest disorder; see docs/accuracy.md)
``paper``      the paper's "standard SPH": cubic spline, h = 1.3 dx, eqs. (4)-(5)
               as printed, CFL 1; in 1D all pairs searched in every step (the
               search structure), in 2D/3D every pair's weight stored once in the
               CSR, found through the hash grid (the particles are fixed: the same
               pairs and weights; all pairs would cost N^2 on 2D/3D sets)
``fourth-order``  order 4 (physics/high_order.py: the fitted fourth-order
               derivative with its time correction) on the ``fast`` method
               (cubic, h = 1.3 dx, correction, linear rates), CFL_OF_LIMIT of
               order 4's limit: the cheapest configuration at every accuracy
               measured on the 2D pulse against order 2 (docs/high_order.md). Only
               for the scenes order 4 runs (every face of the box periodic or a
               plane mirror wall, one sound speed: periodic_pulse, room_modes,
               point_source_3d, interface); elsewhere the run is refused by order
               4's own check, which the command line words as the preset's
               (:func:`preset_refusal`)
=============  ================================================================

CFL of ``accurate`` and ``fast``: CFL_OF_LIMIT of the leapfrog limit of the run
(kernel, h/dx, correction, diffusion, dimension), rounded to 3 digits; an explicit
``cfl`` replaces it. The numbers behind each choice, and the commands that reproduce
them, are in docs/accuracy.md; ``python -m benchmarks.accuracy_sweep`` prints the
rules' choice again on the machine at hand.
"""

from __future__ import annotations

from dataclasses import fields as _fields
from typing import Optional

from warp_acoustics.errors import ConfigError
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.model.config import RENAMED, SolverConfig
from warp_acoustics.physics import high_order

# From `python -m benchmarks.accuracy_sweep` (docs/data/accuracy_sweep.json), Warp 1.19, CPU device
# (numbers: one_way / counter_propagating):
# accurate: family "c12_kgc_lin_lim" (cubic spline, h = 1.2 dx, gradient correction, linearised
#   rates, CFL 0.98 of its lattice limit 1.934) at dx = 0.025 m: rms 3.37e-4 / 2.15e-4 pA,
#   front overshoot 5.6e-3 / 3.9e-3 pA, stepping 0.12 / 0.31 s;
# fast: family "c13_kgc_lin_lim" (cubic, h = 1.3 dx, correction, linearised rates, CFL 0.98 of the
#   limit: 1.91) at dx = 0.4 m: rms 7.5e-3 / 4.6e-3 pA, stepping 3.3 / 5.3 ms (at these few
#   milliseconds the h = 1.2 dx family at dx 0.4 m is within the run-to-run noise: 3.6 / 6.8 ms).
CFL_OF_LIMIT = 0.98
_PLAIN = dict(correction="none", formulation="paper", diffusion=0.0)
#: name -> (method fields, the sweep's dx; cfl None: CFL_OF_LIMIT of the run's limit)
PRESETS = {
    "accurate": (dict(kernel="cubic", h_ratio=1.2, correction="kgc", formulation="linear", diffusion=0.0, cfl=None),
                 0.025),
    "fast": (dict(kernel="cubic", h_ratio=1.3, correction="kgc", formulation="linear", diffusion=0.0, cfl=None), 0.4),
    "paper": (dict(kernel="cubic", h_ratio=1.3, cfl=1.0, **_PLAIN), 0.05),
    # From `python -m benchmarks.high_order_devito` (docs/data/high_order_devito.json): on the 2D periodic pulse
    # order 4 of the fast method reaches rms 1e-3 (r < 4 m) at about 14 times less CPU time than order 2, and at
    # the same dx costs about 1.2 times order 2's run for some 40 times less error; dx 0.125 m is that run's
    # (it serves a scene without a spacing of its own: none of today's that takes order 4)
    "fourth-order": (dict(kernel="cubic", h_ratio=1.3, correction="kgc", formulation="linear", diffusion=0.0, order=4,
                          cfl=None), 0.125),
}
#: the presets that apply to some scenes only, and which: the others run on every scene
SCENE_LIMITED = {"fourth-order": "the scenes order 4 runs: every face of the box periodic or closed by a plane mirror "
                                 "wall, one sound speed, no layers or zones"}
#: how the paper preset evaluates the pairs in 1D and in 2D/3D
_PAPER_UPDATE = {1: dict(search="allpairs", update="every_step", structure="auto"),
                 2: dict(search="hashgrid", update="once", structure="csr")}


def preset_refusal(name: Optional[str], order_given, error: ConfigError) -> ConfigError:
    """``error`` as the preset's: where preset ``name`` set the order (``order_given`` None: no ``order`` of the
    run's own) and the scene refused it (a ConfigError naming ``order``), one line naming ``preset``, what it set
    and the scene's reason; any other error as it is."""
    if (name not in PRESETS or order_given is not None or error.parameter != "order"
            or PRESETS[name][0].get("order", 2) == 2):
        return error
    others = ", ".join(n for n in PRESETS if n not in SCENE_LIMITED)
    return ConfigError("preset", f"{name} sets order {PRESETS[name][0]['order']}, which this scene does not take: "
                                 f"order {error.message.rstrip('.')}; here use {others}")


def cfl_limit(config: SolverConfig, dim: int) -> float:
    """The leapfrog CFL limit the solvers check ``config`` against in ``dim`` dimensions
    (stability.max_stable_cfl: the kernel, h, the correction and the diffusion; high_order's at order 4)."""
    kernel = get_kernel(config.kernel)
    return high_order.cfl_limit(kernel, config.h_ratio, dim, config.correction, config.diffusion, config.diffusion_form,
                     config.order, config.time_correction)


def _check(name: Optional[str], dim: int) -> None:
    if name is not None and name not in PRESETS:
        raise ConfigError("preset", f"must be one of {', '.join(PRESETS)}; got {name!r}")
    if isinstance(dim, bool) or dim not in (1, 2, 3):
        raise ConfigError("dim", f"must be 1, 2 or 3, got {dim!r}")


def _method(name: str, dim: int) -> dict:
    fields = dict(PRESETS[name][0])
    if name == "paper":
        fields.update(_PAPER_UPDATE[min(dim, 2)])
    return fields


def preset_fields(name: Optional[str], dim: int = 1) -> dict:
    """The SolverConfig fields preset ``name`` gives in ``dim`` dimensions — its method, its CFL there and
    its dx — or {} for None; ConfigError naming ``preset`` for an unknown name."""
    _check(name, dim)
    if name is None:
        return {}
    config = solver_config(name, dim=dim)
    return {k: getattr(config, k) for k in (*_method(name, dim), "dx")}


def solver_config(preset: Optional[str] = None, *, dim: int = 1, defaults: Optional[dict] = None,
                  **overrides) -> SolverConfig:
    """The run's SolverConfig (not validated): SolverConfig's defaults < the preset's dx < the scene's
    ``defaults`` < the preset's method < ``overrides`` (an override of None means "not given").

    The preset's CFL, unless ``cfl`` is given, is CFL_OF_LIMIT of :func:`cfl_limit` of the result in
    ``dim`` dimensions; so is that of ``order=4`` without a ``cfl`` given (the scenes' CFLs are order 2's).
    A renamed or unknown field is a ConfigError naming it.
    """
    _check(preset, dim)
    given = {k: v for k, v in overrides.items() if v is not None}
    known = {f.name for f in _fields(SolverConfig)}
    for key in list(given) + list(defaults or {}):
        if key in RENAMED:
            raise ConfigError(key, RENAMED[key])
        if key not in known:
            raise ConfigError(key, f"is no SolverConfig field; fields: {', '.join(sorted(known))}")
    fields = {}
    if preset is not None:
        fields["dx"] = PRESETS[preset][1]
    fields.update(defaults or {})
    method = _method(preset, dim) if preset is not None else {}
    cfl_rule = "cfl" in method and method["cfl"] is None and "cfl" not in given
    fields.update({k: v for k, v in method.items() if v is not None})
    fields.update(given)
    config = SolverConfig(**fields)
    # order 4 without a cfl of its own runs at CFL_OF_LIMIT of its limit (the scenes' defaults are order 2's)
    cfl_rule = cfl_rule or (fields.get("order", 2) != 2 and "cfl" not in given)
    if cfl_rule:
        try:
            config.cfl = round(CFL_OF_LIMIT * cfl_limit(config, dim), 3)
        except (ConfigError, KeyError, TypeError, ValueError):
            pass  # a bad kernel or h_ratio: the validation names it
    return config
