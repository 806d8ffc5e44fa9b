"""The modes of a spherical room (3D) with a curved rigid or release wall: measured against f_ln = c0 x_ln / (2 π R).

The sphere of radius R is filled by model/filling.py (the cubic lattice clipped to the sphere, wall
ghosts within one kernel support of the surface) and closed by interpolated ghosts (``mirror`` model:
first-order MLS at each ghost's mirror point across the local tangent plane, Marrone et al. 2011; the
Warp solver's walls=[GhostWall], solver/ghost_walls.py). Exact: x_ln the zeros of j_l' (rigid, the
constant mode left out; l = 0's first is tan x = x) or of j_l (release), each of multiplicity 2 l + 1
(physics/modes.py).

At t = 0 a Gaussian pressure pulse (width 0.12 R) sits at r0 = 0.68 R in a direction of no symmetry
(no one of the ten lowest rigid or release modes has a node there), the air at rest. Three shells of
64 probes (r = 0.45, 0.65, 0.85 R, Fibonacci points on each, SPH-interpolated) record p(t) every step.
On each shell the projections Σ_k p_k(t) Y_lm(θ_k, φ_k) on the real spherical harmonics of degree l
(the 2 l + 1 of them) keep the modes of degree l, as the disc's cos m θ keep order m, so that the
rigid l = 0 and l = 3 lines, half a percent apart, are measured apart; each projection's spectrum peaks
come from analysis/mode_lines.py, and mode (l, n) is the peak nearest f_ln among those of degree l
above 1 % of its largest, from the shell and harmonic where it is strongest. The ten lowest distinct
frequencies are measured; ``--ppw`` is the points per wavelength of the tenth (dx = c0 / (f_10 ppw)).

metrics.json: ``modes`` (the ten lowest as {l, n, multiplicity, f_measured_hz, f_exact_hz, rel_error})
and ``worst_mode_error_rel``. The field at t_end has no closed form here: ``rms_error_rel`` is NaN.
The figure: the filling's equatorial slab (fluid, ghosts, surface) and each mode's error.

The method: the disc room's (scenarios/disc_room.py, docs/shaped_domains.md).

    python -m scenarios.sphere_room --radius 1 --c0 340 --wall rigid --ppw 10 --out results/sphere_room
"""

import math
import sys

import numpy as np

from warp_acoustics import cli
from warp_acoustics.scenes import ball_room, modal
from warp_acoustics.scenes.field_scene import FieldScene

NAME = "sphere_room"
N_MODES = ball_room.N_MODES
SHELLS = (0.45, 0.65, 0.85)
N_PROBES = 64
WALLS = ball_room.WALLS
DEFAULTS = dict(radius=1.0, c0=340.0, rho0=1.2, wall="rigid", ppw=10.0, t_end=0.2, amplitude=1.0)
#: the method (the disc room's)
METHOD_DEFAULTS = ball_room.METHOD_DEFAULTS
DX_HELP = ball_room.DX_HELP
#: the pulse's direction (unit vector of no symmetry of the lattice)
PULSE_DIRECTION = (0.62, 0.35, 0.70)


def sphere_dx(radius: float, c0: float, wall: str, ppw: float) -> float:
    """dx = c0 / (f_10 ppw), m: ``ppw`` points per wavelength of the tenth lowest mode."""
    return ball_room.ball_dx(3, radius, c0, wall, ppw)


def shell_directions(n: int = N_PROBES) -> np.ndarray:
    """(n, 3) unit vectors: the Fibonacci points (golden-angle spiral, equal areas) on the sphere."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    phi = math.pi * (3.0 - math.sqrt(5.0)) * k
    s = np.sqrt(1.0 - z * z)
    return np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=1)


def probe_positions(radius: float) -> tuple:
    """(positions (3 * 64, 3) m, their directions (64, 3)): the shells of probes."""
    u = shell_directions()
    return np.concatenate([r * radius * u for r in SHELLS]), u


def real_harmonics(l: int, u) -> np.ndarray:
    """The 2 l + 1 real spherical harmonics of degree ``l`` at unit vectors ``u`` (P, 3): (2 l + 1, P),
    N_lm P_l^m(cos θ) with cos(m φ) and sin(m φ) (m = 1..l; m = 0 alone), N_lm^2 = (2 l + 1) (l - m)! / (4 π (l + m)!),
    P_l^m the associated Legendre function (scipy.special.lpmv)."""
    from scipy.special import lpmv

    u = np.asarray(u, dtype=np.float64)
    ct = np.clip(u[:, 2], -1.0, 1.0)
    phi = np.arctan2(u[:, 1], u[:, 0])
    out = []
    for m in range(l + 1):
        norm = math.sqrt((2 * l + 1) / (4.0 * math.pi) * math.factorial(l - m) / math.factorial(l + m))
        pl = norm * lpmv(m, l, ct)
        out += [pl] if m == 0 else [math.sqrt(2.0) * pl * np.cos(m * phi), math.sqrt(2.0) * pl * np.sin(m * phi)]
    return np.asarray(out)


def scene(config, radius=1.0, c0=340.0, rho0=1.2, wall="rigid", ppw=10.0, t_end=0.2, amplitude=1.0) -> FieldScene:
    """The spherical room at the spacing and kernel of ``config`` (a SolverConfig); lengths m, c0 m/s, t_end s."""
    direction = np.asarray(PULSE_DIRECTION) / np.linalg.norm(PULSE_DIRECTION)
    return ball_room.ball_scene(NAME, 3, config, radius, c0, rho0, wall, ppw, t_end, amplitude, direction,
                                probe_positions(radius)[0], figure)


def measured_frequencies(t, p, u, exact) -> list:
    """The measured frequency (Hz; NaN where no peak) of each mode of ``exact``: ball_room.measured_frequencies on
    the probe shells' projections on the real spherical harmonics of its degree l (the probes in directions
    ``u``)."""
    return ball_room.measured_frequencies(t, p, u.shape[0], exact, lambda mode: real_harmonics(mode["l"], u))


def mode_metrics(result) -> list:
    """The ten lowest modes: exact and measured (module doc), each {l, n, multiplicity, f_exact_hz, f_measured_hz,
    rel_error}."""
    prm, rec = result.scene.params, result.probes
    exact = ball_room.mode_frequencies(3, prm["radius"], prm["c0"], prm["wall"])
    _, u = probe_positions(prm["radius"])
    return modal.mode_rows(exact, measured_frequencies(rec.t, rec.p, u, exact), ("l", "n"))


def run_with_modes(sc: FieldScene, config):
    return modal.run_with_modes(sc, config, mode_metrics)


def method_defaults_of(kw: dict) -> dict:
    return ball_room.method_defaults_of(3, DEFAULTS, kw)


def run(preset: str = None, **kwargs):
    """Run from Python (scene parameters or SolverConfig fields as keywords); dx from ppw as on the command line."""
    return ball_room.run(NAME, 3, DEFAULTS, scene, run_with_modes, preset, **kwargs)


def add_arguments(parser):
    ball_room.add_arguments(parser, DEFAULTS)


def build(args, config) -> FieldScene:
    return scene(config, args.radius, args.c0, args.rho0, args.wall, args.ppw, args.t_end, args.amplitude)


def method_defaults(args) -> dict:
    return method_defaults_of(vars(args))


def figure(result, path, fill=None) -> None:
    """(a) the filling's slab |z| < dx / 2: fluid particles, wall ghosts, the surface's equator, the probes in it;
    (b) measured and exact mode frequencies; (c) each mode's relative error. ``fill``: the scene's filling.Filling."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm, rows = result.scene.params, result.metrics.get("modes", [])
    fig, ax = plt.subplots(1, 3, figsize=(17, 5.6))
    if fill is not None:
        slab = np.abs(fill.x[:, 2]) < 0.5 * prm["dx"] + 1e-12
        gslab = np.abs(fill.ghost_x[:, 2]) < 0.5 * prm["dx"] + 1e-12
        ax[0].scatter(fill.x[slab, 0], fill.x[slab, 1], s=3, color="tab:blue",
                      label=f"fluid (slab of {fill.x.shape[0]})")
        ax[0].scatter(fill.ghost_x[gslab, 0], fill.ghost_x[gslab, 1], s=5, marker="x", color="tab:red",
                      label=f"wall ghosts (slab of {fill.ghost_x.shape[0]})")
    th = np.linspace(0, 2 * np.pi, 400)
    ax[0].plot(prm["radius"] * np.cos(th), prm["radius"] * np.sin(th), color="k", lw=1.2, label="wall (equator)")
    probes, _ = probe_positions(prm["radius"])
    ax[0].scatter(probes[:, 0], probes[:, 1], s=10, facecolors="none", edgecolors="tab:green",
                  label="probes (projected)")
    ax[0].plot(*prm["centre"][:2], "k*", ms=9, label="pulse centre (projected)")
    ax[0].set_aspect("equal")
    ax[0].set_title(f"(a) filling, |z| < dx/2: dx = {prm['dx']:.4g} m ({prm['ppw']:g} points per wavelength of the "
                    "10th mode)", fontsize=9)
    ax[0].legend(fontsize=7, loc="upper right")
    ball_room.mode_panels(ax[1], ax[2], rows, result.metrics.get("worst_mode_error_rel"), ("l", "n"),
                          "exact c0 x_ln / (2 π R)")
    cfg = result.config
    fig.suptitle(f"Spherical room R = {prm['radius']:g} m, {prm['wall']} interpolated-ghost wall, {cfg.kernel} "
                 f"h = {cfg.h_ratio:g} dx, {cfg.correction}, δ = {cfg.diffusion:g}, CFL {cfg.cfl:g}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def method_table() -> dict:
    return {"3D": dict(METHOD_DEFAULTS, dx=DX_HELP)}


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field",
                    method_defaults=method_defaults, runner=run_with_modes, method_table=method_table(), **kw)


if __name__ == "__main__":
    sys.exit(main())
