"""Interference of two counter-propagating sound waves in a pipe (the paper's Figs. 3 and 4).

A wave pL sin(omega t - k x) is prescribed on the particles of the source zone
x < 0 and a wave pR sin(omega t - k (L - x)), with u = -p / (rho0 c0), on those of
the source zone x > L, at every time level; the particles 0 <= x <= L start at
rest. Each wave reaches only as far as its own front (c0 t from its entry
point), so at t the exact pressure is the superposition of the two, and for
t > L / (2 c0) they overlap in the interference zone L - c0 t < x < c0 t.
Defaults are the paper's: pL = 40 Pa, pR = 60 Pa, omega = 50 rad/s for both,
c0 = 340 m/s, rho0 = 1 kg/m^3, L = 150 m, compared at t = 0.3 s, when the waves
interfere in 48 m < x < 102 m. Errors are relative to p_ref = pL + pR, over
0 <= x <= L and (``*_overlap``) over the interference zone.

Source zones (``zones``): ``"transparent"`` (default) — each zone drives its wave
and absorbs the other's as it arrives (a relaxation zone, model/boundaries.py), one
wavelength wide unless ``zone_width`` says otherwise: any t_end is exact, and for
t > L / c0 the interference pattern fills the whole domain. ``"driven"`` — the
paper's zones, 10 m wide, which prescribe their wave and reflect the other's:
exact up to t = L / c0 only.

``dim`` 2 / 3 (``--dim``): the same scene in a duct / a pipe, periodic across, on the
d-dimensional solver with the 2D/3D method where the run does not say (one_way.py's
module doc); transparent zones are zone_kernels.TransparentZone there.

    python -m scenarios.counter_propagating --out results/counter_propagating
    python -m scenarios.counter_propagating --dim 2 --out results/counter_propagating_2d
    result = counter_propagating.run(dx=0.05)   # from Python: arrays and metrics back
"""

from __future__ import annotations

import math
import sys

import numpy as np

from warp_acoustics import ConfigError, Medium, Scene, cli, left_zone, right_zone, run_scene, validation
from warp_acoustics.model.boundaries import ZONE_WIDTH_WAVELENGTHS, Boundaries, zone_profile
from warp_acoustics.scenes.plane_wave import check_dim, run_config, scene_defaults, split_run_keywords

NAME = "counter_propagating"
ZONES = ("transparent", "driven")
DRIVEN_ZONE_WIDTH = 10.0  # m, the paper's


def zone_width_for(zones: str, omega: float, c0: float, zone_width=None) -> float:
    """``zone_width`` if given, else 10 m for driven zones and one wavelength for transparent ones, m."""
    if zone_width is not None:
        return zone_width
    return DRIVEN_ZONE_WIDTH if zones == "driven" else ZONE_WIDTH_WAVELENGTHS * 2 * math.pi * c0 / omega


def check(values: dict, spell=lambda name: name) -> None:
    """Raise ConfigError naming the first bad parameter (spelt by ``spell``) in ``values``."""
    validation.non_negative(spell("amplitude"), values["amplitude"])
    validation.non_negative(spell("amplitude_right"), values["amplitude_right"])
    if values["amplitude"] == 0 and values["amplitude_right"] == 0:
        raise ConfigError(spell("amplitude"), f"{spell('amplitude')} and {spell('amplitude_right')} are both 0: "
                          "there is no wave, and no p_ref to measure errors against; make at least one > 0")
    validation.choice(spell("zones"), values.get("zones", "transparent"), ZONES)
    for name in ("omega", "c0", "rho0", "t_end", "length"):
        validation.positive(spell(name), values[name])
    if values["zone_width"] is not None:
        validation.positive(spell("zone_width"), values["zone_width"])
    check_dim(values.get("dim", 1), values.get("across"))
    # driven zones past length / c0: refused by run_scene (Scene.t_valid) unless allow_long_run


def overlap_zone(length: float, c0: float, t: float):
    """(lo, hi) of the interference zone L - c0 t <= x <= c0 t within [0, L], m; None before the waves meet."""
    lo, hi = max(length - c0 * t, 0.0), min(c0 * t, length)
    return (lo, hi) if hi > lo else None


def _extremum(x: np.ndarray, p: np.ndarray, sign: int) -> float:
    """Position of the largest interior local maximum of ``sign * p`` (of the global one if there is none)."""
    q = sign * p
    interior = np.flatnonzero((q[1:-1] > q[:-2]) & (q[1:-1] >= q[2:])) + 1
    i = interior[np.argmax(q[interior])] if interior.size else int(np.argmax(q))
    return float(x[i])


def scene(amplitude=40.0, amplitude_right=60.0, omega=50.0, c0=340.0, rho0=1.0, t_end=0.3, length=150.0,
          zone_width=None, zones="transparent", dim=1, across=None) -> Scene:
    """The scene; amplitudes in Pa, omega in rad/s, c0 in m/s, rho0 in kg/m^3, t_end in s, lengths in m.

    ``amplitude`` is the left (right-going) wave's, ``amplitude_right`` the right
    (left-going) wave's; either may be 0 (that zone then holds its particles at
    rest), not both. ``zone_width`` is the width of each source zone (None: see
    :func:`zone_width_for`); ``zones`` ``"transparent"`` or ``"driven"`` (module doc); ``dim`` 1, 2, 3 and
    ``across`` as in one_way.scene.
    """
    params = dict(amplitude=amplitude, amplitude_right=amplitude_right, omega=omega, c0=c0, rho0=rho0, t_end=t_end,
                  length=length, zone_width=zone_width, zones=zones)  # the keys of DEFAULTS (dim, across below)
    check(dict(params, dim=dim, across=across))
    if dim != 1:
        params.update(dim=dim, across=across)
    zone_width = params["zone_width"] = zone_width_for(zones, omega, c0, zone_width)
    zones_kind = zones
    zones = [left_zone(-zone_width, 0.0, amplitude, omega), right_zone(length, length + zone_width, amplitude_right,
                                                                        omega)]
    overlap = overlap_zone(length, c0, t_end)
    sc = Scene(
        name=NAME,
        medium=Medium(c0, rho0),
        x_min=-zone_width,
        x_max=length + zone_width,
        physical=(0.0, length),
        zones=zones,
        t_end=t_end,
        p_ref=amplitude + amplitude_right,
        regions={"overlap": overlap} if overlap else {},
        params=params,
        boundaries=Boundaries(transparent=zone_profile()) if zones_kind == "transparent" else None,
        # A driven zone prescribes only its own wave, so once a wave reaches the other
        # end it is reflected there and the superposition is no longer exact.
        t_valid=length / c0 if zones_kind == "driven" else None,
        t_valid_reason="when each wave reaches the other's driven source zone (length / c0), which reflects it "
                       "(zones transparent runs to any t_end)",
        dim=dim,
        across=across,
    )
    # detail windows as in Fig. 4: a peak and a valley of the exact interference pattern
    lo, hi = overlap if overlap else (0.0, length)
    where = "interference zone" if overlap else "no interference yet"
    xs = np.linspace(lo, hi, 4001)
    ps = sc.exact_pressure(xs, t_end)
    half = 0.08 * 2 * math.pi * c0 / omega
    x_peak, x_valley = _extremum(xs, ps, +1), _extremum(xs, ps, -1)
    sc.details = [(f"detail of a peak ({where})", (x_peak - half, x_peak + half)),
                  (f"detail of a valley ({where})", (x_valley - half, x_valley + half))]
    sc.params.update(t_meet=length / (2 * c0), overlap_lo=overlap[0] if overlap else None,
                     overlap_hi=overlap[1] if overlap else None, x_peak=x_peak, x_valley=x_valley)
    return sc


DEFAULTS = scene_defaults(scene)  # the scene's parameters and their defaults, as scene() declares them


def run(dx: float = None, preset: str = None, **kwargs):
    """Run the scene from Python and return a :class:`warp_acoustics.Result`.

    Keyword arguments go to :func:`scene` if they name a scene parameter and to
    :class:`warp_acoustics.SolverConfig` otherwise, on top of ``preset`` (see
    warp_acoustics.model.presets; dx None: the preset's, else SolverConfig's), e.g.
    ``run(dx=0.1, amplitude_right=0.0, h_ratio=1.3)``; ``dim=2`` or ``3``: the duct / pipe (one_way.run).
    """
    scene_kw, method_kw = split_run_keywords(NAME, DEFAULTS, kwargs)
    sc = scene(**scene_kw)
    return run_scene(sc, run_config(sc, preset, dx=dx, **method_kw))


def add_arguments(parser):
    g = parser.add_argument_group("scene (defaults: the paper's)")
    g.add_argument("--amplitude", type=float, default=DEFAULTS["amplitude"],
                   help="pL, amplitude of the wave entering from the left, Pa (default %(default)s)")
    g.add_argument("--amplitude-right", type=float, default=DEFAULTS["amplitude_right"],
                   help="pR, amplitude of the wave entering from the right, Pa; 0 switches it off "
                        "(default %(default)s)")
    g.add_argument("--omega", type=float, default=DEFAULTS["omega"], help="of both waves, rad/s (default %(default)s)")
    g.add_argument("--c0", type=float, default=DEFAULTS["c0"], help="sound speed, m/s (default %(default)s)")
    g.add_argument("--rho0", type=float, default=DEFAULTS["rho0"], help="density, kg/m^3 (default %(default)s)")
    g.add_argument("--t-end", type=float, default=DEFAULTS["t_end"],
                   help="end time, s; with --zones driven at most length/c0 unless --allow-long-run "
                        "(default %(default)s)")
    g.add_argument("--length", type=float, default=DEFAULTS["length"],
                   help="length L of the physical domain 0 <= x <= L, m (default %(default)s)")
    g.add_argument("--zone-width", type=float, default=DEFAULTS["zone_width"],
                   help="width of each source zone beyond the ends, m (default: one wavelength for transparent "
                        f"zones, {DRIVEN_ZONE_WIDTH:g} m for driven ones)")
    g.add_argument("--zones", default=DEFAULTS["zones"],
                   help="transparent: drive the incoming wave and absorb the outgoing one (any t-end); driven: "
                        "the paper's prescribed zones, which reflect (t-end <= length/c0) (default %(default)s)")
    cli.add_dim_flags(g, DEFAULTS["dim"])


def build(args, config) -> Scene:
    values = {name: getattr(args, name) for name in DEFAULTS}
    check(values)
    sc = scene(**values)
    if "overlap" not in sc.regions and not args.quiet:
        print(f"note: the waves meet at t = {sc.params['t_meet']:.4g} s, after --t-end (t_end) = {args.t_end:g} s: "
              "no interference zone, so no overlap errors are reported")
    return sc


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, method_defaults=cli.dim_method_defaults,
                    method_table=cli.DIM_METHOD_TABLE, **kw)


if __name__ == "__main__":
    sys.exit(main())
