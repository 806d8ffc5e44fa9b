"""Reflection from an absorbing layer at normal incidence (1D).

A right-going tone burst, p = A exp(-((x - x_c)/s)^2) sin(k (x - x_c)) with an
envelope s = 0.75 wavelengths (u = p/(rho0 c0)), starts in the middle x_c = D/2
of the physical domain 0 <= x <= D and runs into an absorbing layer
(model/boundaries.py) ``thickness`` wavelengths thick beyond x = D. The wavelength is
``ppw`` particle spacings, lambda = ppw dx, so the run is set by dx and ppw.
At t_end = D / c0 the burst would be a domain length further on: whatever the
layer sent back is then in the middle of the domain.

``reflection_coefficient``: max |p - p_ref| over the domain at t_end divided by A,
with p_ref the same burst run with the same method in a tube long enough that
nothing comes back (no layer): the difference is the layer's reflection alone,
free of the scheme's dispersion and of the small left-going part of the discrete
start, which both runs share. ``rms_error_rel``: against the exact solution,
which is silence in the domain at t_end.

In 2D (``--dim 2 --angle A``, degrees) the burst is a plane-wave packet,
p = A exp(-((x - x_c)/w)^2) sin(k (cos A (x - x_c) + sin A y)) with w = 0.75
wavelengths / cos A (0.75 wavelengths across its fronts), u = p/(rho0 c0) (cos A,
sin A), on the lattice 0 <= x <= D + d, periodic in y over L_y = n_y dx with one
wavelength across it, sin A = lambda / L_y: the wavelength is adjusted to
lambda = n_y dx sin A, n_y = round(ppw / sin A), so that the angle is exact
(metrics.json ``ppw_actual``); at normal incidence L_y = 10 dx. The layer
(solver/boundary_kernels.py) ends the domain at x = D; the run lasts D / (c0 cos A), the
time the packet's reflection needs to come back to the middle of the domain.
``reflection_coefficient`` is max |p - p_ref| / A over 0 <= x <= D, p_ref the same
packet run without a layer on a lattice 2 D + d long; ``rms_error_rel`` is against
the packet carried at c0 cos A along x (the plane-wave packet's group velocity).

    python -m scenarios.absorbing_layer --ppw 20 --thickness 1 --out results/absorbing_layer
    python -m scenarios.absorbing_layer --dim 2 --angle 45 --out results/absorbing_layer_45
"""

from __future__ import annotations

import math
import sys

import numpy as np

from warp_acoustics import ConfigError, Medium, Scene, cli, run_scene, validation

from warp_acoustics.model import presets
from warp_acoustics.scenes.plane_wave import split_run_keywords
from warp_acoustics.model.boundaries import (DEFAULT_ORDER, DEFAULT_STRENGTH, DEFAULT_THICKNESS_WAVELENGTHS, Boundaries,
                                       Layer, Profile)

NAME = "absorbing_layer"
ENVELOPE_WAVELENGTHS = 0.75
DEFAULTS = dict(ppw=20.0, thickness=DEFAULT_THICKNESS_WAVELENGTHS, order=DEFAULT_ORDER, strength=DEFAULT_STRENGTH,
                domain=12.0, amplitude=1.0, c0=340.0, rho0=1.0)
MAX_ANGLE = 80.0
#: the 2D scene's method over SolverConfig's defaults: the CSR structure (the 1D scene: SolverConfig's own)
METHOD_DEFAULTS_2D = dict(structure="csr")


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


def run(dx: float = None, preset: str = None, dim: int = 1, angle: float = 0.0, absorber: str = None,
        closed: bool = False, **kwargs):
    """Run the scene from Python and return a :class:`warp_acoustics.Result` (see one_way.run);
    ``dim=2`` with ``angle`` (degrees) runs the 2D scene, its Result the same type
    (``closed``: see :func:`scene_2d`)."""
    scene_kw, kwargs = split_run_keywords(NAME, DEFAULTS, kwargs)  # a typo is a ConfigError naming it
    config = presets.solver_config(preset, dim=2 if dim == 2 else 1, defaults=METHOD_DEFAULTS_2D if dim == 2 else None,
                                   dx=dx, **kwargs)
    absorber = _absorber(dim, absorber)
    if dim == 2:
        return run_2d(scene_2d(config.dx, angle=angle, absorber=absorber, closed=closed, **scene_kw), config)
    _check_dim(dim, angle, absorber, closed)
    return run_scene(scene(config.dx, **scene_kw), config)


def _absorber(dim, absorber):
    """The absorber asked for, or the dimension's default: the graded layer in 1D (it is the PML there), the
    split-field PML in 2D (matched at oblique incidence, docs/boundaries.md)."""
    if absorber is None:
        return "pml" if dim == 2 else "damping"
    return absorber


def _check_dim(dim, angle, absorber="damping", closed=False):
    if isinstance(dim, (bool, np.bool_)) or dim not in (1, 2):
        raise ConfigError("dim", f"must be 1 or 2, got {dim!r}")
    validation.choice("absorber", absorber, ("damping", "pml"))
    if dim == 1 and validation.finite("angle", angle) != 0.0:
        raise ConfigError("angle", f"oblique incidence needs --dim 2 (got {angle:g} degrees in 1D)")
    if dim == 1 and absorber != "damping":
        raise ConfigError("absorber", "in 1D the damping layer is the PML already: use --absorber damping")
    if dim == 1 and closed:
        raise ConfigError("closed", "closes the 2D scene's tube; the 1D scene has no open end to close")


# -- 2D: oblique incidence -----------------------------------------------------------------------


def packet(x, t, amplitude, wavelength, centre, c0, rho0, angle_rad):
    """The plane-wave packet (module doc) carried at c0 cos A along x: p (N,), Pa, and u (N, 2), m/s."""
    ca, sa = math.cos(angle_rad), math.sin(angle_rad)
    s = x[:, 0] - centre - c0 * ca * t
    k = 2 * math.pi / wavelength
    p = amplitude * np.exp(-((s * ca / (ENVELOPE_WAVELENGTHS * wavelength)) ** 2)) * np.sin(k * (ca * s + sa * x[:, 1]))
    return p, p[:, None] / (rho0 * c0) * np.array([ca, sa])[None, :]


def scene_2d(dx, ppw=20.0, thickness=DEFAULT_THICKNESS_WAVELENGTHS, order=DEFAULT_ORDER, strength=DEFAULT_STRENGTH,
             domain=12.0, amplitude=1.0, c0=340.0, rho0=1.0, angle=0.0, layer=True, absorber="pml",
             closed=False):
    """The 2D scene at spacing ``dx`` (m) and incidence ``angle`` (degrees); ``absorber`` ``pml`` (the
    split-field PML, solver/boundary_kernels.py; default) or ``damping`` (the graded layer); other arguments as
    :func:`scene`. ``closed``: a rigid wall half a spacing before x = 0 (and, in the layer-free
    reference, half a spacing beyond its last particles), so that no end of the particle set is cut
    open outside a layer — what the gradient correction needs to stay stable near its CFL limit."""
    from warp_acoustics.model.boundaries import Layer as _Layer, Wall
    from warp_acoustics.scenes.field_scene import FieldScene
    from warp_acoustics.model.geometry import Box

    scene(dx, ppw, thickness, order, strength, domain, amplitude, c0, rho0)  # the 1D checks of every value
    angle = validation.finite("angle", angle)
    if not 0.0 <= angle <= MAX_ANGLE:
        raise ConfigError("angle", f"must be in [0, {MAX_ANGLE:g}] degrees, got {angle:g}")
    a = math.radians(angle)
    if angle > 0.0:
        n_y = max(int(round(ppw / math.sin(a))), 10)
        lam = n_y * dx * math.sin(a)
    else:
        n_y, lam = 10, ppw * dx
    big_d, d = domain * lam, thickness * lam
    x_max = big_d + d if layer else 2 * big_d + d
    box = Box((0.0, 0.0), (x_max, n_y * dx), (False, True))
    t_end = big_d / (c0 * math.cos(a))
    centre = 0.5 * big_d
    layers = [_Layer(big_d, d, "high", Profile(order, strength), axis=0)] if layer else []
    walls = []
    if closed:
        walls.append(Wall("rigid", -0.5 * dx, "low", axis=0))
        if not layer:
            walls.append(Wall("rigid", (math.floor(x_max / dx + 1e-9) + 0.5) * dx, "high", axis=0))

    def initial(x):
        return packet(x, 0.0, amplitude, lam, centre, c0, rho0, a)

    def exact(x, t, sim):
        return packet(x, t, amplitude, lam, centre, c0, rho0, a)

    params = dict(ppw=ppw, ppw_actual=lam / dx, thickness=thickness, order=order, strength=strength, domain=domain,
                  amplitude=amplitude, c0=c0, rho0=rho0, angle=angle, wavelength=lam, dx=dx, layer=layer, n_y=n_y,
                  absorber=absorber, closed=bool(closed))
    return FieldScene(name=NAME, box=box, medium=Medium(c0, rho0), t_end=t_end, p_ref=amplitude, exact=exact,
                      initial=initial, region=lambda x: x[:, 0] <= big_d + 1e-9 * lam,
                      region_name="the domain 0 <= x <= D", params=params, figure=figure_2d if layer else None,
                      layers=layers, absorber=absorber, walls=walls)


def run_2d(sc, config):
    """The 2D run and its reflection coefficient against the layer-free long run (module doc)."""
    from warp_acoustics.scenes import field_scene

    result = field_scene.run_field_scene(sc, config)
    prm = sc.params
    kw = {k: prm[k] for k in DEFAULTS}
    ref = field_scene.run_field_scene(scene_2d(prm["dx"], angle=prm["angle"], **kw, layer=False,
                                               closed=prm["closed"]), config)
    key = lambda x: [tuple(v) for v in np.rint(x / prm["dx"]).astype(np.int64)]  # noqa: E731
    where = {k: i for i, k in enumerate(key(ref.positions))}
    inside = result.mask
    p_ref = ref.p[[where[k] for k in key(result.positions[inside])]]
    diff = result.p[inside] - p_ref
    result.metrics.update(reflection_coefficient=float(np.max(np.abs(diff)) / prm["amplitude"]),
                          reflection_rms_rel=float(np.sqrt(np.mean(diff**2)) / prm["amplitude"]),
                          reference_max_rel=float(np.max(np.abs(p_ref)) / prm["amplitude"]))
    result.reflected = diff
    return result


def figure_2d(result, path) -> None:
    """The field at t_end and what the layer sent back (the run less the layer-free one)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm, x = result.scene.params, result.positions
    lam = prm["wavelength"]
    fig, ax = plt.subplots(2, 1, figsize=(12, 5.5), sharex=True)
    vmax = prm["amplitude"]
    ax[0].scatter(x[:, 0] / lam, x[:, 1] / lam, c=result.p, s=4, cmap="RdBu_r", vmin=-vmax, vmax=vmax, marker="s")
    ax[0].axvline(prm["domain"], color="k", lw=1)
    ax[0].set_ylabel("y / wavelength")
    ax[0].set_title(f"(a) p at t_end = {result.t:.4g} s; the layer starts at x = {prm['domain']:g} wavelengths")
    if hasattr(result, "reflected"):
        inside = result.mask
        r = result.reflected
        scale = max(np.abs(r).max(), 1e-30)
        sc = ax[1].scatter(x[inside, 0] / lam, x[inside, 1] / lam, c=r, s=4, cmap="RdBu_r", vmin=-scale,
                           vmax=scale, marker="s")
        fig.colorbar(sc, ax=ax[1], label="p - p_ref (Pa)")
        ax[1].set_title(f"(b) reflected: max |p - p_ref| / A = {result.metrics['reflection_coefficient']:.2e}")
    ax[1].set_xlabel("x / wavelength")
    ax[1].set_ylabel("y / wavelength")
    fig.suptitle(f"absorbing layer at {prm['angle']:g} degrees: {prm['ppw_actual']:.3g} points per wavelength, "
                 f"{prm['thickness']:g} wavelength(s), order {prm['order']:g}, strength {prm['strength']:g}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _scene_args(args) -> dict:
    """The scene's parameters from the flags (the profile's order is --profile-order: --order is the method's)."""
    return {k: getattr(args, "profile_order" if k == "order" else k) for k in DEFAULTS}


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    g.add_argument("--ppw", type=float, default=DEFAULTS["ppw"],
                   help="points (spacings) per wavelength: the wavelength is ppw dx (default %(default)s)")
    g.add_argument("--thickness", type=float, default=DEFAULTS["thickness"],
                   help="layer thickness, wavelengths (default %(default)s)")
    g.add_argument("--profile-order", dest="profile_order", type=float, default=DEFAULTS["order"],
                   help="polynomial order of the damping profile (default %(default)s; --order is the method's)")
    g.add_argument("--strength", type=float, default=DEFAULTS["strength"],
                   help="one-way attenuation exponent of the layer (default %(default)s)")
    g.add_argument("--domain", type=float, default=DEFAULTS["domain"],
                   help="length of the physical domain, wavelengths (default %(default)s)")
    g.add_argument("--amplitude", type=float, default=DEFAULTS["amplitude"], help="A, Pa (default %(default)s)")
    g.add_argument("--c0", type=float, default=DEFAULTS["c0"], help="sound speed, m/s (default %(default)s)")
    g.add_argument("--rho0", type=float, default=DEFAULTS["rho0"], help="density, kg/m^3 (default %(default)s)")
    g.add_argument("--dim", type=int, default=1, help="1 (a tube) or 2 (oblique incidence) (default %(default)s)")
    g.add_argument("--angle", type=float, default=0.0,
                   help=f"incidence angle in 2D, degrees, 0 .. {MAX_ANGLE:g} (default %(default)s)")
    g.add_argument("--absorber", default=None,
                   help="pml (split-field PML; the 2D default) or damping (the graded layer; the 1D default, "
                        "where it is the PML already)")
    g.add_argument("--closed", action="store_true",
                   help="2D: rigid walls close the tube's ends outside the layer (needed by the gradient "
                        "correction near its CFL limit)")


def build(args, config) -> Scene:
    _check_dim(args.dim, args.angle, _absorber(args.dim, args.absorber), args.closed)
    if args.dim != 1:
        raise ConfigError("dim", "the 2D scene runs from main() (python -m scenarios.absorbing_layer --dim 2)")
    return scene(config.dx, **_scene_args(args))


def build_2d(args, config):
    return scene_2d(config.dx, angle=args.angle, absorber=_absorber(2, args.absorber), closed=args.closed,
                    **_scene_args(args))


def main(argv=None, **kw):
    """The command line: the 1D scene, or with ``--dim 2`` the 2D one (d-dimensional solver);
    ``setup_only=True``: the scene and config it would run (cli.main)."""
    import argparse

    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--dim", default="1")
    known, _ = pre.parse_known_args(argv)
    table = {"1D": {}, "2D": METHOD_DEFAULTS_2D}
    if known.dim == "2":
        return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build_2d, argv, kind="field", runner=run_2d,
                        method_defaults=lambda args: dict(METHOD_DEFAULTS_2D), method_table=table, **kw)
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, method_table=table, **kw)


if __name__ == "__main__":
    sys.exit(main())
