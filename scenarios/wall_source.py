"""A harmonic monopole near a rigid wall (2D) against the image-source exact solution.

A source of volume velocity Q(t) = Q0 R(t) sin(2 pi f t) (R a smooth start over
``ramp`` periods) sits at (0, d) above a rigid wall y = 0 (mirror particles,
solver/boundary_kernels.py). By the image principle the field above the wall is that of
the source and of its mirror image at (0, -d) in free space: the exact solution
is analytic.superpose of the causal 2D Green's function over the solver's
injected distribution (sim.source_weights(), one virtual source per injecting
particle, as scenarios/two_sources.py does) and over its mirror image.
Above the wall the direct and reflected waves interfere: along the normal
x = 0 the amplitude has maxima and minima a half wavelength apart.

The image problem is then run as it stands: no wall, the particle set mirrored
below y = 0, the source and an image source at (0, -d) in free space, compared
with the same exact field over the same region. A wall that adds no error gives
the same error: metrics.json ``ratio_to_free_field`` = the wall run's rms error /
the image pair's (and ``free_field_rms_error_rel`` the latter). The error
itself is the scheme's dispersion over the paths travelled (the reflected wave's
is longer than the direct one's).

Errors are measured on every third particle per axis within ``--valid-radius``
of the source, above the wall, outside a core of 0.3 wavelengths around the
source, which the defaults keep free of waves reflected by the open faces of
the particle set. Defaults: f = 340 Hz (lambda = 1 m at c0 = 340 m/s), d = 1 m,
Q0 = 1e-3 m^2/s, a particle set 18 m wide and 12 m high, t_end = 0.022 s.

    python -m scenarios.wall_source --out results/wall_source
"""

import dataclasses
import math
import sys

import numpy as np

from warp_acoustics import validation

from warp_acoustics.physics import analytic

from warp_acoustics import cli
from warp_acoustics.scenes import field_scene
from warp_acoustics.model.boundaries import Wall
from warp_acoustics.errors import ConfigError
from warp_acoustics.scenes.field_scene import FieldScene, add_float
from warp_acoustics.model.geometry import Box
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.model.config import Medium

from scenarios.two_sources import virtual_sources

NAME = "wall_source"
DEFAULTS = dict(frequency=340.0, distance=1.0, amplitude=1e-3, ramp=2.0, c0=340.0, rho0=1.0, width=18.0,
                height=12.0, t_end=0.022, valid_radius=4.5)
METHOD_DEFAULTS = dict(field_scene.METHOD_DEFAULTS, dx=0.05)


def mirrored(sources, axis=1, position=0.0):
    """The mirror images of point sources in the plane x[axis] = position (same strength: a rigid wall)."""
    out = []
    for s in sources:
        pos = list(s.position)
        pos[axis] = 2.0 * position - pos[axis]
        out.append(dataclasses.replace(s, position=tuple(pos)))
    return out


def scene(dx: float = 0.05, frequency=340.0, distance=1.0, amplitude=1e-3, ramp=2.0, c0=340.0, rho0=1.0, width=18.0,
          height=12.0, t_end=0.022, valid_radius=4.5, wall=True) -> FieldScene:
    """The scene; ``wall=False`` gives the image problem in free space (the set mirrored below y = 0, no wall,
    the source and its image)."""
    for name, value in (("frequency", frequency), ("distance", distance), ("amplitude", amplitude), ("c0", c0),
                        ("rho0", rho0), ("width", width), ("height", height), ("t-end", t_end),
                        ("valid-radius", valid_radius), ("dx", dx)):
        validation.positive(name, value)
    validation.non_negative("ramp", ramp)
    if distance >= height:
        raise ConfigError("distance", f"the source ({distance:g} m above the wall) must lie inside the "
                          f"{height:g} m high particle set")
    lam = c0 / frequency
    core = 0.3 * lam
    src = PointSource((0.0, distance), amplitude, "harmonic", frequency, ramp=ramp)
    box = Box((-width / 2, 0.0 if wall else -height), (width / 2, height), (False, False))
    walls = [Wall("rigid", 0.0, "low", 1)] if wall else []
    sources = [src] if wall else [src] + mirrored([src])

    def region(x):
        k = np.round(x / dx).astype(np.int64)
        sample = np.all(k % 3 == 0, axis=1)
        r = np.linalg.norm(x - np.asarray(src.position), axis=1)
        return (r < valid_radius) & (r > core) & (x[:, 1] >= 0.0) & (sample | (np.abs(x[:, 0]) < 0.5 * dx))

    def exact(x, t, sim):
        virt = virtual_sources(sources, sim.source_weights(), sim.particles.x, sim.particles.volume)
        if wall:
            virt = virt + mirrored(virt)
        mask = region(x)
        p = np.full(x.shape[0], np.nan)
        p[mask] = analytic.superpose(x[mask], virt, t, rho0, c0, 2)
        return p, None

    params = dict(frequency=frequency, distance=distance, amplitude=amplitude, ramp=ramp, c0=c0, rho0=rho0,
                  width=width, height=height, t_end=t_end, valid_radius=valid_radius, wall=wall)
    p_ref = rho0 * amplitude * math.sqrt(2 * math.pi * frequency * c0 / (8 * math.pi * 1.0))
    return FieldScene(name=NAME, box=box, medium=Medium(c0, rho0), t_end=t_end, p_ref=p_ref, exact=exact,
                      sources=sources, region=region,
                      region_name=f"r < {valid_radius:g} m of the source, above the wall, outside {core:g} m of it: "
                                  f"every third particle per axis and the normal x = 0",
                      params=params, figure=figure if wall else None, walls=walls)


def run_with_free_field(sc: FieldScene, config):
    """run_field_scene, then the image pair in free space over the same region for the error ratio."""
    result = field_scene.run_field_scene(sc, config)
    prm = {k: v for k, v in sc.params.items() if k in DEFAULTS}
    free = field_scene.run_field_scene(scene(config.dx, **prm, wall=False), config)
    result.metrics["free_field_rms_error_rel"] = free.metrics["rms_error_rel"]
    result.metrics["ratio_to_free_field"] = result.metrics["rms_error_rel"] / free.metrics["rms_error_rel"]
    return result


def run(preset: str = None, **kwargs):
    """Run from Python (scene parameters or SolverConfig fields as keywords) with the free-field comparison."""
    scene_kw, config = field_scene.run_config(NAME, DEFAULTS, kwargs, METHOD_DEFAULTS, preset)
    return run_with_free_field(scene(config.dx, **scene_kw), config)


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    add_float(g, "--frequency", DEFAULTS["frequency"], "source frequency, Hz")
    add_float(g, "--distance", DEFAULTS["distance"], "height of the source above the wall y = 0, m")
    add_float(g, "--amplitude", DEFAULTS["amplitude"], "volume velocity amplitude Q0, m^2/s")
    add_float(g, "--ramp", DEFAULTS["ramp"], "smooth start, periods")
    add_float(g, "--c0", DEFAULTS["c0"], "sound speed, m/s")
    add_float(g, "--rho0", DEFAULTS["rho0"], "density, kg/m^3")
    add_float(g, "--width", DEFAULTS["width"], "width of the particle set along the wall (centred on x = 0), m")
    add_float(g, "--height", DEFAULTS["height"], "height of the particle set above the wall, m")
    add_float(g, "--t-end", DEFAULTS["t_end"], "end time, s")
    add_float(g, "--valid-radius", DEFAULTS["valid_radius"], "radius around the source where errors are measured, m")


def build(args, config) -> FieldScene:
    return scene(config.dx, args.frequency, args.distance, args.amplitude, args.ramp, args.c0, args.rho0, args.width,
                 args.height, args.t_end, args.valid_radius)


def figure(result, path) -> None:
    """(a) the pressure above the wall; (b) p along the normal x = 0 through the source against the exact field."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm = result.scene.params
    x, p = result.positions, result.p
    fig, ax = plt.subplots(1, 2, figsize=(14, 5.6))
    lim = prm["valid_radius"]
    y0 = prm["distance"]
    show = (np.abs(x[:, 0]) < lim + 0.5) & (x[:, 1] < y0 + lim + 0.5)
    vmax = np.nanmax(np.abs(result.p_exact[result.mask]))
    sc = ax[0].scatter(x[show, 0], x[show, 1], c=p[show], s=2, cmap="RdBu_r", vmin=-vmax, vmax=vmax, marker="s")
    fig.colorbar(sc, ax=ax[0], label="p (Pa)")
    ax[0].axhline(0.0, color="k", lw=3, label="rigid wall")
    ax[0].plot([0.0], [y0], "k*", ms=10, label="source")
    ax[0].set_xlim(-lim, lim)
    ax[0].set_ylim(-0.3, y0 + lim)
    ax[0].set_aspect("equal")
    ax[0].set_xlabel("x (m)")
    ax[0].set_ylabel("y (m)")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[0].set_title(f"(a) SPH pressure at t = {result.t:.4g} s")
    line = (np.abs(x[:, 0]) < 0.5 * result.config.dx) & result.mask
    order = np.argsort(x[line, 1])
    yl = x[line, 1][order]
    ax[1].plot(yl, result.p_exact[line][order], "k-", lw=2.5, label="exact: source + image", zorder=1)
    ax[1].plot(yl, p[line][order], "o", ms=3, color="tab:red", label="SPH with the mirror wall", zorder=2)
    ax[1].axvline(y0, color="grey", ls=":", lw=1)
    ax[1].set_xlabel("y along x = 0 (m)")
    ax[1].set_ylabel("p (Pa)")
    ax[1].legend()
    m = result.metrics
    ratio = m.get("ratio_to_free_field", float("nan"))
    ax[1].set_title(f"(b) along the normal x = 0; rms error {m['rms_error_rel']:.2e}\n"
                    f"= {ratio:.4f} x that of the image pair in free space")
    fig.suptitle(f"Monopole {prm['frequency']:g} Hz, {prm['distance']:g} m above a rigid wall, dx = "
                 f"{result.config.dx:g} m")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field",
                    method_defaults=lambda args: dict(METHOD_DEFAULTS), runner=run_with_free_field,
                    method_table={"2D": METHOD_DEFAULTS}, **kw)


if __name__ == "__main__":
    sys.exit(main())
