"""A Ricker pulse from a monopole in 3D against p = rho0 Q'(t - r/c0) / (4 pi r): spherical spreading.

A point source at the centre of a periodic cubic box emits the volume velocity
Q(t) = Q0 (1 - 2a) exp(-a), a = pi^2 f0^2 (t - t0)^2. The exact field is the
monopole's p = rho0 Q'(t - r/c0) / (4 pi r), summed over the particles the
solver injects the source through (its smoothing weights, so that it is the
exact field of the very distribution the scheme is driven by) and over the
periodic images whose signal has arrived (analytic.superpose). Errors are
measured outside the source core, on every particle of the three axes through
the source and on a fixed random sample of the others (the exact field costs one
evaluation per injecting particle and image), named in metrics.json.

Defaults: f0 = 150 Hz, t0 = 1.2 / f0, Q0 = 1e-3 m^3/s, box 4 m, t_end = t0 + 1.5 m / c0,
c0 = 340 m/s, rho0 = 1 kg/m^3.

    python -m scenarios.point_source_3d --out results/point_source_3d
"""

from __future__ import annotations

import math
import sys

import numpy as np

from warp_acoustics import validation

from warp_acoustics.physics import analytic

from warp_acoustics import cli
from warp_acoustics.scenes import field_scene
from warp_acoustics.scenes.field_scene import FieldScene, add_float
from warp_acoustics.model.geometry import cube
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.model.config import Medium
from scenarios.two_sources import virtual_sources

NAME = "point_source_3d"
DEFAULTS = dict(frequency=150.0, amplitude=1e-3, c0=340.0, rho0=1.0, box=4.0, travel=1.5, sample=4000)
METHOD_DEFAULTS = dict(field_scene.METHOD_DEFAULTS, dx=0.05)
SOURCE_H_RATIO = 2.0


def scene(dx: float = 0.05, frequency=150.0, amplitude=1e-3, c0=340.0, rho0=1.0, box=4.0, travel=1.5,
          sample=4000) -> FieldScene:
    """The scene; frequency Hz, amplitude m^3/s, c0 m/s, rho0 kg/m^3, lengths m; ``travel``: c0 (t_end - t0)."""
    for name, value in (("frequency", frequency), ("amplitude", amplitude), ("c0", c0), ("rho0", rho0),
                        ("box", box), ("travel", travel), ("dx", dx)):
        validation.positive(name, value)
    sample = validation.integer("sample", sample, 1)
    t0 = 1.2 / frequency
    t_end = t0 + travel / c0
    domain = cube(3, box, periodic=True)
    source = PointSource((0.0, 0.0, 0.0), amplitude, "ricker", frequency, t0)
    core = 4.0 * SOURCE_H_RATIO * dx

    def region(x):
        r = np.linalg.norm(x, axis=1)
        on_axis = np.sum(np.abs(x) < 0.5 * dx, axis=1) >= 2
        rng = np.random.default_rng(7)
        chosen = np.zeros(x.shape[0], dtype=bool)
        chosen[rng.choice(x.shape[0], size=min(sample, x.shape[0]), replace=False)] = True
        return (r > core) & (on_axis | chosen)

    def exact(x, t, sim):
        virt = virtual_sources([source], sim.source_weights(), sim.particles.x, sim.particles.volume)
        mask = region(x)
        p = np.full(x.shape[0], np.nan)
        p[mask] = analytic.superpose(x[mask], virt, t, rho0, c0, 3, box=domain.period())
        return p, None

    # p_ref: the peak of the exact field at r = 1 m, max |rho0 Q'| / (4 pi)
    tt = np.linspace(t0 - 2.0 / frequency, t0 + 2.0 / frequency, 4001)
    p_ref = rho0 * float(np.abs(source.dq(tt)).max()) / (4.0 * math.pi * 1.0)
    params = dict(frequency=frequency, amplitude=amplitude, c0=c0, rho0=rho0, box=box, travel=travel, t0=t0,
                  sample=sample)
    return FieldScene(name=NAME, box=domain, medium=Medium(c0, rho0), t_end=t_end, p_ref=p_ref, exact=exact,
                      sources=[source], region=region, source_h_ratio=SOURCE_H_RATIO,
                      region_name=f"r > {core:g} m: the axes through the source and {sample} random particles",
                      params=params, figure=figure)


def run(preset: str = None, **kwargs):
    """Run from Python (scene parameters or SolverConfig fields as keywords)."""
    return field_scene.run_scene_module(NAME, lambda config, **kw: scene(config.dx, **kw), tuple(DEFAULTS),
                                        METHOD_DEFAULTS, preset, dim=3, **kwargs)


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    add_float(g, "--frequency", DEFAULTS["frequency"], "Ricker peak frequency f0, Hz")
    add_float(g, "--amplitude", DEFAULTS["amplitude"], "volume velocity amplitude Q0, m^3/s")
    add_float(g, "--c0", DEFAULTS["c0"], "sound speed, m/s")
    add_float(g, "--rho0", DEFAULTS["rho0"], "density, kg/m^3")
    add_float(g, "--box", DEFAULTS["box"], "edge of the periodic box centred on the source, m")
    add_float(g, "--travel", DEFAULTS["travel"], "distance the pulse's centre travels by the end, m")
    g.add_argument("--sample", type=int, default=DEFAULTS["sample"],
                   help="random particles where the exact field is evaluated (default %(default)s)")


def build(args, config) -> FieldScene:
    return scene(config.dx, args.frequency, args.amplitude, args.c0, args.rho0, args.box, args.travel, args.sample)


def figure(result, path) -> None:
    """p against r with the exact curve; r p against r, which 1/r spreading makes one curve."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm = result.scene.params
    x, p, pe, m = result.positions, result.p, result.p_exact, result.mask
    r = np.linalg.norm(x, axis=1)
    src = result.scene.sources[0]
    rr = np.linspace(max(r[m].min(), 1e-3), r[m].max(), 800)
    point = prm["rho0"] * src.dq(result.t - rr / prm["c0"]) / (4.0 * math.pi * rr)
    fig, ax = plt.subplots(1, 2, figsize=(13, 4.8))
    ax[0].plot(rr, point, "--", color="grey", lw=1.5, label="one point monopole (no images)", zorder=1)
    ax[0].plot(r[m], pe[m], "o", ms=3.5, mfc="none", color="k", label="exact: injected distribution + images",
               zorder=2)
    ax[0].plot(r[m], p[m], ".", ms=2.0, color="tab:red", label="SPH (sampled particles)", zorder=3)
    ax[0].set_xlabel("r (m)")
    ax[0].set_ylabel("p (Pa)")
    ax[0].set_title(f"(a) t = {result.t:.4g} s: rms error {result.metrics['rms_error_rel']:.2e} of p(1 m)")
    ax[0].legend()
    ax[1].plot(rr, rr * point, "--", color="grey", lw=1.5, label="r p of one point monopole", zorder=1)
    ax[1].plot(r[m], r[m] * pe[m], "o", ms=3.5, mfc="none", color="k", label="r p, exact", zorder=2)
    ax[1].plot(r[m], r[m] * p[m], ".", ms=2.0, color="tab:red", label="r p, SPH", zorder=3)
    ax[1].set_xlabel("r (m)")
    ax[1].set_ylabel("r p (Pa m)")
    ax[1].set_title("(b) r p: 1/r spreading keeps the pulse's shape (until the images arrive)")
    ax[1].legend()
    fig.suptitle(f"Ricker monopole in 3D, f0 = {prm['frequency']:g} Hz, dx = {result.config.dx:g} m, "
                 f"h = {result.config.h_ratio:g} dx, correction {result.config.correction}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field",
                    method_defaults=lambda args: dict(METHOD_DEFAULTS), method_table={"3D": METHOD_DEFAULTS},
                    **kw)


if __name__ == "__main__":
    sys.exit(main())
