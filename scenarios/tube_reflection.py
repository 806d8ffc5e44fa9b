"""A pulse or a harmonic wave reflected from a rigid or pressure-release end of a tube (1D).

The physical domain is 0 <= x <= L with a wall at x = L (model/boundaries.py, mirror
particles): ``end="rigid"`` (u = 0, reflection coefficient R = +1) or
``end="release"`` (p = 0, R = -1). By the image principle the exact field is the
incident wave plus R times its mirror image about the wall:

    p(x, t) = f(x, t) + R f(2L - x, t),   u(x, t) = [f(x, t) - R f(2L - x, t)] / (rho0 c0),

with f the incident right-going wave in an unbounded tube:

* ``signal="pulse"`` (default): f = A exp(-((x - c0 t - L/2)/w)^2), a Gaussian
  pulse that starts in the middle of the tube moving right (u = p/(rho0 c0) at
  t = 0); an absorbing layer (default thickness, in wavelengths 2 pi c0/omega) beyond x = 0
  lets the reflected pulse leave. By default t_end = L / c0: the reflected pulse
  is back in the middle, the incident one entirely behind the wall.
* ``signal="harmonic"``: f = A sin(omega t - k x) for x <= c0 t, driven by a
  transparent source zone one wavelength wide at x < 0, which also absorbs the
  reflected wave; by default t_end = 3 L / c0, when the reflected front has left
  and a standing wave fills the tube.

Metrics (of A): ``reflection_coefficient`` — the least-squares amplitude of the
reflected part against the exact reflected shape f(2L - x, t) (signed; for the
harmonic wave over the points the reflected wave has reached, a quarter
wavelength behind its front). The reflected part is p less the incident wave as
the same method carries it (the free-field run below): at a fixed time a
left- and a right-going sinusoid of one wavelength cannot be told apart, so the
incident wave's own error would otherwise enter R. ``reflection_phase_rad``
(harmonic, > 0: the reflection leads); ``rms_error_rel``
against the exact field; ``free_field_rms_error_rel`` — the same incident wave run
without the wall in a tube twice as long, its error e(x) folded about the wall as
the image principle folds the field, e(x) + R e(2L - x) on 0 <= x <= L: the error
a perfect wall would leave at the same dx; and ``error_ratio_to_free_field``.

    python -m scenarios.tube_reflection --end release --signal harmonic --out results/tube_reflection
"""

from __future__ import annotations

import math
import sys

import numpy as np

from warp_acoustics import ConfigError, Medium, Scene, cli, left_zone, run_scene, validation

from warp_acoustics.model import presets
from warp_acoustics.physics.analytic import incoming_wave
from warp_acoustics.scenes.plane_wave import split_run_keywords
from warp_acoustics.model.boundaries import (DEFAULT_THICKNESS_WAVELENGTHS, ZONE_WIDTH_WAVELENGTHS, Boundaries, Layer, Profile,
                                       Wall, zone_profile)

NAME = "tube_reflection"
ENDS = ("rigid", "release")
SIGNALS = ("pulse", "harmonic")
R_EXACT = {"rigid": 1.0, "release": -1.0}
DEFAULTS = dict(end="rigid", signal="pulse", amplitude=50.0, omega=50.0, width=2.0, c0=340.0, rho0=1.0,
                length=100.0, t_end=None)


def incident(x, t, signal, amplitude, omega, width, c0, length):
    """f(x, t): the incident wave of an unbounded tube, Pa (module doc)."""
    x = np.asarray(x, dtype=np.float64)
    if signal == "pulse":
        return amplitude * np.exp(-(((x - c0 * t - 0.5 * length) / width) ** 2))
    return incoming_wave(x, t, amplitude, omega, c0, 0.0, +1)


def scene(end="rigid", signal="pulse", amplitude=50.0, omega=50.0, width=2.0, c0=340.0, rho0=1.0, length=100.0,
          t_end=None, wall=True) -> Scene:
    """The scene; amplitude in Pa, omega in rad/s, width (of the pulse) and length in m, c0 in m/s, t_end in s.

    ``t_end`` None: L / c0 for the pulse, 3 L / c0 for the harmonic wave.
    ``wall=False`` gives the free-field companion: no wall, the tube twice as
    long (and a layer beyond it), errors over 0 <= x <= 2L.
    """
    validation.choice("end", end, ENDS)
    validation.choice("signal", signal, SIGNALS)
    for name, value in (("amplitude", amplitude), ("omega", omega), ("width", width), ("c0", c0), ("rho0", rho0),
                        ("length", length)):
        validation.positive(name, value)
    t_end = validation.positive("t_end", t_end) if t_end is not None else (1.0 if signal == "pulse" else 3.0) * length / c0
    lam = 2 * math.pi * c0 / omega
    d = (DEFAULT_THICKNESS_WAVELENGTHS if signal == "pulse" else ZONE_WIDTH_WAVELENGTHS) * lam
    if signal == "pulse" and 0.5 * length < 4.0 * width:
        raise ConfigError("width", f"{width} m: the pulse must start at least 4 widths from both ends of the tube "
                          f"(length/2 = {0.5 * length:g} m); allowed: width <= length/8 = {length / 8:g} m")
    R = R_EXACT[end]
    params = dict(end=end, signal=signal, amplitude=amplitude, omega=omega, width=width, c0=c0, rho0=rho0,
                  length=length, t_end=t_end, wavelength=lam, wall=wall)
    f = lambda x, t: incident(x, t, signal, amplitude, omega, width, c0, length)  # noqa: E731

    if wall:
        def exact(x, t):
            inc, img = f(x, t), f(2 * length - x, t)
            return inc + R * img, (inc - R * img) / (rho0 * c0)
        hi, walls = length, (Wall(end, length, "high"),)
        physical = (0.0, length)
    else:
        def exact(x, t):
            inc = f(x, t)
            return inc, inc / (rho0 * c0)
        hi, walls = 2 * length + d, ()
        physical = (0.0, 2 * length)
    zones = [left_zone(-d, 0.0, amplitude, omega)] if signal == "harmonic" else []
    layers = [Layer(0.0, d, "low")] if signal == "pulse" else []
    if not wall:  # the mirror image of the left end (for the harmonic wave, the zone acts as a layer on
        # what the wall sends back)
        layers.append(Layer(2 * length, d, "high", zone_profile() if zones else Profile()))
    bnd = Boundaries(walls=walls, layers=tuple(layers), transparent=zone_profile() if zones else None)

    def initial(x):
        if signal != "pulse":
            return np.zeros_like(x), np.zeros_like(x)
        p0 = f(x, 0.0)
        return p0 / c0**2, p0 / (rho0 * c0)

    x_refl = 2 * length - c0 * t_end - 0.5 * length  # the reflected pulse's centre
    details = ([("reflected pulse", (x_refl - 4 * width, x_refl + 4 * width))] if signal == "pulse" else
               [("next to the wall", (length - 0.3 * lam, length))])
    sc = Scene(name=NAME, medium=Medium(c0, rho0), x_min=-d, x_max=hi, physical=physical, zones=zones, t_end=t_end,
               p_ref=amplitude, params=params, details=details if wall else (), boundaries=bnd,
               initial=initial if signal == "pulse" else None, exact=exact)
    if wall:
        sc.post = lambda result: reflection_metrics(result, f, R)
    return sc


def reflection_metrics(result, f, r_exact) -> dict:
    """R and the reflection's errors from a finished run (module doc); runs the free-field companion."""
    p = result.scene.params
    L, c0, t = p["length"], p["c0"], result.t
    x = result.x
    inside = (x >= 0.0) & (x <= L)
    free = run_scene(scene(**{k: p[k] for k in DEFAULTS}, wall=False), result.config)
    # the reflected part: the field less the incident wave as the same method carries it (the free run)
    refl = result.p - np.interp(x, free.x, free.p)
    shape = f(2 * L - x, t)
    out = {"reflection_coefficient_exact": r_exact}
    if p["signal"] == "pulse":
        sel = inside
        out["reflection_coefficient"] = float(np.sum(refl[sel] * shape[sel]) / np.sum(shape[sel] ** 2))
    else:
        k = p["omega"] / c0
        reached = (2 * L - x) <= c0 * t - 0.25 * p["wavelength"]
        sel = inside & reached & (x >= 0.125 * p["wavelength"])
        psi = p["omega"] * t - k * (2 * L - x[sel])
        cols = np.stack([np.sin(psi), np.cos(psi)], axis=1)
        (a, b), *_ = np.linalg.lstsq(cols, refl[sel] / p["amplitude"], rcond=None)
        out["reflection_coefficient"] = float(a)
        out["reflection_phase_rad"] = float(np.arctan2(b, a)) if a >= 0 else float(np.arctan2(-b, -a))
    out["n_points_reflection"] = int(sel.sum())
    # the free run's error folded about the wall as the image principle folds the field
    err = free.p - free.p_exact
    xs = x[inside]
    folded = np.interp(xs, free.x, err) + r_exact * np.interp(2 * L - xs, free.x, err)
    out["free_field_rms_error_rel"] = float(np.sqrt(np.mean(folded**2)) / p["amplitude"])
    out["error_ratio_to_free_field"] = result.metrics["rms_error_rel"] / out["free_field_rms_error_rel"]
    return out


def run(dx: float = None, preset: str = None, **kwargs):
    """Run the scene from Python and return a :class:`warp_acoustics.Result` (see one_way.run)."""
    scene_kw, kwargs = split_run_keywords(NAME, DEFAULTS, kwargs)  # a typo is a ConfigError naming it
    return run_scene(scene(**scene_kw), presets.solver_config(preset, dx=dx, **kwargs))


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    g.add_argument("--end", default=DEFAULTS["end"], help="the wall at x = length: rigid or release (default rigid)")
    g.add_argument("--signal", default=DEFAULTS["signal"], help="pulse or harmonic (default pulse)")
    g.add_argument("--amplitude", type=float, default=DEFAULTS["amplitude"], help="A, Pa (default %(default)s)")
    g.add_argument("--omega", type=float, default=DEFAULTS["omega"],
                   help="of the harmonic wave, rad/s; also sets the wavelength of the layer and zone "
                        "(default %(default)s)")
    g.add_argument("--width", type=float, default=DEFAULTS["width"], help="pulse width w, m (default %(default)s)")
    g.add_argument("--c0", type=float, default=DEFAULTS["c0"], help="sound speed, m/s (default %(default)s)")
    g.add_argument("--rho0", type=float, default=DEFAULTS["rho0"], help="density, kg/m^3 (default %(default)s)")
    g.add_argument("--length", type=float, default=DEFAULTS["length"],
                   help="L: the wall's position, m (default %(default)s)")
    g.add_argument("--t-end", type=float, default=DEFAULTS["t_end"],
                   help="end time, s (default L/c0 for the pulse, 3 L/c0 for the harmonic wave)")


def build(args, config) -> Scene:
    values = {k: getattr(args, k) for k in DEFAULTS}
    try:
        return scene(**values)
    except ConfigError as e:  # spell the parameter as the flag
        raise ConfigError(e.parameter.replace("_", "-"), str(e)[len(e.parameter) + 2:]) from None


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, **kw)


if __name__ == "__main__":
    sys.exit(main())
