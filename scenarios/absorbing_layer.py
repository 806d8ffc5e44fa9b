"""Reflection from an absorbing layer at normal incidence (1D).

A right-going tone burst, p = A exp(-((x - x_c)/s)^2) sin(k (x - x_c)) with an
envelope s = 0.75 wavelengths (u = p/(rho0 c0)), starts in the middle x_c = D/2
of the physical domain 0 <= x <= D and runs into an absorbing layer
(boundaries.py) ``thickness`` wavelengths thick beyond x = D. The wavelength is
``ppw`` particle spacings, lambda = ppw dx, so the run is set by dx and ppw.
At t_end = D / c0 the burst would be a domain length further on: whatever the
layer sent back is then in the middle of the domain.

``reflection_coefficient``: max |p - p_ref| over the domain at t_end divided by A,
with p_ref the same burst run with the same method in a tube long enough that
nothing comes back (no layer): the difference is the layer's reflection alone,
free of the scheme's dispersion and of the small left-going part of the discrete
start, which both runs share. ``rms_error_rel``: against the exact solution,
which is silence in the domain at t_end.

    python -m scenarios.absorbing_layer --ppw 20 --thickness 1 --out results/absorbing_layer
"""

from __future__ import annotations

import math
import sys

import numpy as np

from warp_acoustics import ConfigError, Medium, Scene, cli, presets, run_scene, validation
from warp_acoustics.scene import split_run_kwargs
from warp_acoustics.boundaries import (DEFAULT_ORDER, DEFAULT_STRENGTH, DEFAULT_THICKNESS_WAVELENGTHS, Boundaries,
                                       Layer, Profile)

NAME = "absorbing_layer"
ENVELOPE_WAVELENGTHS = 0.75
DEFAULTS = dict(ppw=20.0, thickness=DEFAULT_THICKNESS_WAVELENGTHS, order=DEFAULT_ORDER, strength=DEFAULT_STRENGTH,
                domain=12.0, amplitude=1.0, c0=340.0, rho0=1.0)


def burst(x, t, amplitude, wavelength, centre, c0):
    """The right-going tone burst at time t in an unbounded tube, Pa."""
    s = np.asarray(x, dtype=np.float64) - c0 * t - centre
    return amplitude * np.exp(-((s / (ENVELOPE_WAVELENGTHS * wavelength)) ** 2)) * np.sin(2 * math.pi * s / wavelength)


def scene(dx, ppw=20.0, thickness=DEFAULT_THICKNESS_WAVELENGTHS, order=DEFAULT_ORDER, strength=DEFAULT_STRENGTH,
          domain=12.0, amplitude=1.0, c0=340.0, rho0=1.0, layer=True) -> Scene:
    """The scene at spacing ``dx`` (m); ``thickness`` and ``domain`` in wavelengths, amplitude in Pa.

    ``layer=False`` gives the reference: no layer, the tube long enough that
    nothing returns into 0 <= x <= D before t_end.
    """
    dx = validation.positive("dx", dx)
    for name, value in (("ppw", ppw), ("thickness", thickness), ("strength", strength), ("domain", domain),
                        ("amplitude", amplitude), ("c0", c0), ("rho0", rho0)):
        validation.positive(name, value)
    validation.non_negative("order", order)
    if ppw < 4:
        raise ConfigError("ppw", f"must be >= 4 points per wavelength, got {ppw}")
    if domain < 6:
        raise ConfigError("domain", f"must be >= 6 wavelengths (the burst and what comes back), got {domain}")
    if thickness > domain:
        raise ConfigError("thickness", f"{thickness} wavelengths is thicker than the domain ({domain} wavelengths); "
                          f"allowed: 0 < thickness <= {domain}")
    lam = ppw * dx
    big_d, d = domain * lam, thickness * lam
    t_end = big_d / c0
    omega = 2 * math.pi * c0 / lam
    params = dict(ppw=ppw, thickness=thickness, order=order, strength=strength, domain=domain, amplitude=amplitude,
                  c0=c0, rho0=rho0, wavelength=lam, omega=omega, dx=dx, layer=layer)
    centre = 0.5 * big_d
    f = lambda x, t: burst(x, t, amplitude, lam, centre, c0)  # noqa: E731

    def exact(x, t):
        p = f(x, t)
        return p, p / (rho0 * c0)

    def initial(x):
        p0 = f(x, 0.0)
        return p0 / c0**2, p0 / (rho0 * c0)

    if layer:
        bnd = Boundaries(layers=(Layer(big_d, d, "high", Profile(order, strength)),))
        x_max = big_d + d
    else:
        bnd, x_max = None, 2 * big_d + d
    sc = Scene(name=NAME, medium=Medium(c0, rho0), x_min=0.0, x_max=x_max, physical=(0.0, big_d), zones=[],
               t_end=t_end, p_ref=amplitude, params=params, boundaries=bnd, initial=initial, exact=exact,
               details=[("the domain at t_end", (0.0, big_d))] if layer else ())
    if layer:
        sc.post = reflection_metrics
    return sc


def reflection_metrics(result) -> dict:
    """The layer's reflection coefficient against the long-tube reference run (module doc)."""
    p = result.scene.params
    kw = {k: p[k] for k in DEFAULTS}
    ref = run_scene(scene(p["dx"], **kw, layer=False), result.config)
    inside = (result.x >= 0.0) & (result.x <= p["domain"] * p["wavelength"])
    p_ref = np.interp(result.x[inside], ref.x, ref.p)
    diff = result.p[inside] - p_ref
    return {"reflection_coefficient": float(np.max(np.abs(diff)) / p["amplitude"]),
            "reflection_rms_rel": float(np.sqrt(np.mean(diff**2)) / p["amplitude"]),
            "reference_max_rel": float(np.max(np.abs(p_ref)) / p["amplitude"])}


def run(dx: float = None, preset: str = None, **kwargs):
    """Run the scene from Python and return a :class:`warp_acoustics.Result` (see one_way.run)."""
    scene_kw, kwargs = split_run_kwargs(NAME, DEFAULTS, kwargs)  # a typo is a ConfigError naming it
    config = presets.solver_config(preset, dx=dx, **kwargs)
    return run_scene(scene(config.dx, **scene_kw), config)


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    g.add_argument("--ppw", type=float, default=DEFAULTS["ppw"],
                   help="points (spacings) per wavelength: the wavelength is ppw dx (default %(default)s)")
    g.add_argument("--thickness", type=float, default=DEFAULTS["thickness"],
                   help="layer thickness, wavelengths (default %(default)s)")
    g.add_argument("--order", type=float, default=DEFAULTS["order"],
                   help="polynomial order of the damping profile (default %(default)s)")
    g.add_argument("--strength", type=float, default=DEFAULTS["strength"],
                   help="one-way attenuation exponent of the layer (default %(default)s)")
    g.add_argument("--domain", type=float, default=DEFAULTS["domain"],
                   help="length of the physical domain, wavelengths (default %(default)s)")
    g.add_argument("--amplitude", type=float, default=DEFAULTS["amplitude"], help="A, Pa (default %(default)s)")
    g.add_argument("--c0", type=float, default=DEFAULTS["c0"], help="sound speed, m/s (default %(default)s)")
    g.add_argument("--rho0", type=float, default=DEFAULTS["rho0"], help="density, kg/m^3 (default %(default)s)")


def build(args) -> Scene:
    dx = cli.config_from_args(args).dx
    return scene(dx, **{k: getattr(args, k) for k in DEFAULTS})


if __name__ == "__main__":
    sys.exit(cli.main(NAME, __doc__.splitlines()[0], add_arguments, build))
