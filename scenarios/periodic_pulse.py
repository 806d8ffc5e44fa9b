"""A Gaussian pressure pulse in a periodic box, 2D or 3D, against the exact spectral solution.

At t = 0 the pressure is amplitude × the periodised Gaussian exp(-|x - c|^2 / (2 sigma^2))
centred in the box and the fluid is at rest; the pulse spreads as a ring (2D) or
a spherical shell (3D) and wraps through the periodic faces. The exact solution
of the continuous linear acoustic equations on the same periodic box is the
Fourier series of the initial field with each mode times cos(c0 |k| t)
(:func:`warp_acoustics.physics.analytic.periodic_gaussian`), evaluated at the lattice
points: exact to round-off when the pulse is at least ~2.5 spacings wide (a
narrower one is refused: the lattice cannot carry it).

Defaults: box 10 m (2D) / 6 m (3D), sigma 0.5 m / 0.6 m, amplitude 1 Pa,
c0 340 m/s, rho0 1 kg/m^3, t_end 0.01 s.

    python -m scenarios.periodic_pulse --dim 2 --out results/periodic_pulse_2d
    result = periodic_pulse.run(dim=2, dx=0.1)          # from Python
"""

from __future__ import annotations

import sys

import numpy as np

from warp_acoustics import validation

from warp_acoustics.physics import analytic

from warp_acoustics import cli
from warp_acoustics.scenes import field_scene
from warp_acoustics.errors import ConfigError
from warp_acoustics.scenes.field_scene import FieldScene, add_float
from warp_acoustics.model.geometry import cube
from warp_acoustics.model.config import Medium

NAME = "periodic_pulse"
SCENE_DEFAULTS = {2: dict(box=10.0, sigma=0.5), 3: dict(box=6.0, sigma=0.6)}
COMMON = dict(amplitude=1.0, c0=340.0, rho0=1.0, t_end=0.01)
#: the method this scene runs by default (SolverConfig fields), per dimension: see docs/multidimensional.md
METHOD_DEFAULTS = {2: dict(field_scene.METHOD_DEFAULTS, dx=0.0625), 3: dict(field_scene.METHOD_DEFAULTS, dx=0.1)}


def scene(dim: int = 2, dx: float = 0.1, box: float = None, sigma: float = None, amplitude: float = 1.0,
          c0: float = 340.0, rho0: float = 1.0, t_end: float = 0.01) -> FieldScene:
    """The scene on a lattice of spacing ``dx``; lengths m, amplitude Pa, c0 m/s, rho0 kg/m^3, t_end s."""
    if isinstance(dim, (bool, np.bool_)) or dim not in (2, 3):
        raise ConfigError("dim", f"must be 2 or 3, got {dim!r}")
    box = SCENE_DEFAULTS[dim]["box"] if box is None else box
    sigma = SCENE_DEFAULTS[dim]["sigma"] if sigma is None else sigma
    for name, value in (("box", box), ("sigma", sigma), ("amplitude", amplitude), ("c0", c0), ("rho0", rho0),
                        ("t-end", t_end), ("dx", dx)):
        validation.positive(name, value)
    narrowest = analytic.min_sigma(dx)
    if sigma < narrowest:
        raise ConfigError("sigma", f"{sigma:g} m is narrower than the {narrowest:.4g} m (about 2.5 spacings) a "
                          f"lattice of dx = {dx:g} m carries; widen the pulse or refine dx")
    if sigma > box / 6.0:
        raise ConfigError("sigma", f"{sigma:g} m is too wide for the {box:g} m box: need sigma <= box / 6")
    domain = cube(dim, box, periodic=True)
    center = tuple(0.5 * (lo + hi) for lo, hi in zip(domain.lo, domain.hi))

    def exact(x, t, sim):
        ps = sim.particles
        if ps.shape is None:
            raise ConfigError("jitter", "the spectral exact solution needs the exact lattice")
        return analytic.periodic_gaussian(ps.shape[:dim], domain.lo, ps.dx, center, sigma, amplitude, c0, rho0, t)

    def initial(x):
        n = int(round(box / dx))
        p0, _ = analytic.periodic_gaussian((n,) * dim, domain.lo, dx, center, sigma, amplitude, c0, rho0, 0.0)
        return p0, np.zeros((x.shape[0], dim))

    params = dict(dim=dim, box=box, sigma=sigma, amplitude=amplitude, c0=c0, rho0=rho0, t_end=t_end)
    return FieldScene(name=NAME, box=domain, medium=Medium(c0, rho0), t_end=t_end, p_ref=amplitude, exact=exact,
                      initial=initial, params=params, figure=figure)


def run(dim: int = 2, preset: str = None, **kwargs):
    """Run from Python; keywords name scene parameters or SolverConfig fields (on the scene's defaults)."""
    if isinstance(dim, (bool, np.bool_)) or dim not in (2, 3):
        raise ConfigError("dim", f"must be 2 or 3, got {dim!r}")
    return field_scene.run_scene_module(NAME, lambda config, **kw: scene(dim, config.dx, **kw),
                                        ("box", "sigma", "amplitude", "c0", "rho0", "t_end"), METHOD_DEFAULTS[dim],
                                        preset, dim=dim, **kwargs)


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    g.add_argument("--dim", type=int, default=2, help="2 or 3 (default %(default)s)")
    g.add_argument("--box", type=float, default=None, help="box edge, m (default 10 in 2D, 6 in 3D)")
    g.add_argument("--sigma", type=float, default=None, help="pulse width (standard deviation), m "
                                                              "(default 0.5 in 2D, 0.6 in 3D)")
    add_float(g, "--amplitude", COMMON["amplitude"], "peak pressure, Pa")
    add_float(g, "--c0", COMMON["c0"], "sound speed, m/s")
    add_float(g, "--rho0", COMMON["rho0"], "density, kg/m^3")
    add_float(g, "--t-end", COMMON["t_end"], "end time, s")


def method_defaults(args) -> dict:
    if args.dim not in (2, 3):
        raise ConfigError("dim", f"must be 2 or 3, got {args.dim}")
    return dict(METHOD_DEFAULTS[args.dim])


def build(args, config) -> FieldScene:
    return scene(args.dim, config.dx, args.box, args.sigma, args.amplitude, args.c0, args.rho0, args.t_end)


def figure(result, path) -> None:
    """Field map (2D; the central slice in 3D), a cut through the centre against the exact solution, and the
    error against direction."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x, p, pe = result.positions, result.p, result.p_exact
    dim = x.shape[1]
    prm = result.scene.params
    c = np.zeros(dim)
    dx = result.config.dx
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6))
    on_slice = np.ones(x.shape[0], dtype=bool) if dim == 2 else np.abs(x[:, 2] - c[2]) < 0.5 * dx
    sc = ax[0].scatter(x[on_slice, 0], x[on_slice, 1], c=p[on_slice], s=4, cmap="RdBu_r", marker="s",
                       vmin=-np.abs(pe).max(), vmax=np.abs(pe).max())
    fig.colorbar(sc, ax=ax[0], label="p (Pa)")
    ax[0].set_aspect("equal")
    ax[0].set_title(f"(a) SPH pressure at t = {result.t:.4g} s" + (" (slice z = 0)" if dim == 3 else ""))
    ax[0].set_xlabel("x (m)")
    ax[0].set_ylabel("y (m)")
    cut = on_slice & (np.abs(x[:, 1] - c[1]) < 0.5 * dx)
    order = np.argsort(x[cut, 0])
    ax[1].plot(x[cut, 0][order], pe[cut][order], "k-", lw=2.5, label="exact (spectral)", zorder=1)
    ax[1].plot(x[cut, 0][order], p[cut][order], "o", ms=3, color="tab:red", label="SPH", zorder=2)
    ax[1].set_xlabel("x (m), through the centre")
    ax[1].set_ylabel("p (Pa)")
    ax[1].set_title(f"(b) cut: rms error {result.metrics['rms_error_rel']:.2e} of the amplitude")
    ax[1].legend()
    # isotropy: rms error against the direction of x - c, over the particles near the wave front
    r = np.linalg.norm(x - c, axis=1)
    front = np.abs(r - prm["c0"] * result.t) < 3.0 * prm["sigma"]
    ang = np.degrees(np.arctan2(x[:, 1] - c[1], x[:, 0] - c[0])) % 90.0  # the lattice's symmetry: 0..90 deg
    bins = np.linspace(0.0, 90.0, 19)
    k = np.digitize(ang, bins) - 1
    err = (p - pe) / prm["amplitude"]
    rms = [np.sqrt(np.mean(err[front & (k == b)] ** 2)) if np.any(front & (k == b)) else np.nan
           for b in range(bins.size - 1)]
    ax[2].plot(0.5 * (bins[1:] + bins[:-1]), rms, "o-")
    ax[2].set_xlabel("direction from the centre, degrees from the x axis (mod 90)")
    ax[2].set_ylabel("rms error / amplitude near the front")
    ax[2].set_title("(c) error against direction (isotropy)")
    ax[2].set_ylim(bottom=0.0)
    fig.suptitle(f"Periodic Gaussian pulse, {dim}D: dx = {dx:g} m, h = {result.config.h_ratio:g} dx, "
                 f"{result.config.kernel}, correction {result.config.correction}, CFL {result.config.cfl:g}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field", method_defaults=method_defaults,
                    method_table={"2D": METHOD_DEFAULTS[2], "3D": METHOD_DEFAULTS[3]}, **kw)


if __name__ == "__main__":
    sys.exit(main())
