"""The modes of a circular room (2D) with a curved rigid or release wall: measured against f_mn = c0 z_mn / (2 π R).

The disc of radius R is filled by model/filling.py (the square lattice clipped to the disc, wall ghosts
within one kernel support of the surface) and closed by interpolated ghosts (``mirror`` model:
first-order MLS at each ghost's mirror point across the local surface, Marrone et al. 2011; the Warp
solver's walls=[GhostWall], solver/ghost_walls.py). Exact: z_mn the zeros of J'_m (rigid, the
constant mode left out) or of J_m (release), physics/modes.py.

At t = 0 a Gaussian pressure pulse (width 0.12 R) sits at r0 = 0.68 R, 25 degrees (no one of the
ten lowest rigid or release modes has a node there), the air at rest. Three rings of 16 probes
(r = 0.45, 0.65, 0.85 R, SPH-interpolated) record p(t) every step. On each ring the azimuthal
projections Σ_k p_k(t) cos(m θ_k) and Σ_k p_k(t) sin(m θ_k) keep the modes of angular order m, so
that modes of different m a fraction of a percent apart are measured apart; each projection's
spectrum peaks come from analysis/mode_lines.py, and mode (m, n) is the peak nearest
f_mn among those of channel m above 1 % of its largest, from the ring and projection where it is
strongest. The ten lowest distinct frequencies are measured; ``--ppw`` is the points per wavelength
of the tenth (dx = c0 / (f_10 ppw)).

metrics.json: ``modes`` (the ten lowest as {m, n, multiplicity, f_measured_hz, f_exact_hz, rel_error})
and ``worst_mode_error_rel``. The field at t_end has no closed form here: ``rms_error_rel`` is NaN
(an empty error region). The figure: the filling (fluid, ghosts, surface) and each mode's error.

The method's defaults: cubic spline, h = 1.3 dx, gradient correction, linear rates, Antuono's
density diffusion δ = 0.1 (the interpolated ghosts let grid-scale modes grow without it) and
CFL 1.4 (docs/shaped_domains.md measures both).

    python -m scenarios.disc_room --radius 1 --c0 340 --wall rigid --ppw 20 --out results/disc_room
"""

import math
import sys

import numpy as np

from warp_acoustics import cli
from warp_acoustics.scenes import ball_room, modal
from warp_acoustics.scenes.field_scene import FieldScene

NAME = "disc_room"
N_MODES = ball_room.N_MODES
RINGS = (0.45, 0.65, 0.85)
N_PROBES = 16
WALLS = ball_room.WALLS
DEFAULTS = dict(radius=1.0, c0=340.0, rho0=1.2, wall="rigid", ppw=20.0, t_end=1.0, amplitude=1.0, ghost_order=1)
#: the method (module doc)
METHOD_DEFAULTS = ball_room.METHOD_DEFAULTS
DX_HELP = ball_room.DX_HELP
#: the pulse's direction: 25 degrees (no one of the ten lowest rigid or release modes has a node there)
PULSE_DIRECTION = (math.cos(math.radians(25.0)), math.sin(math.radians(25.0)))


def disc_dx(radius: float, c0: float, wall: str, ppw: float) -> float:
    """dx = c0 / (f_10 ppw), m: ``ppw`` points per wavelength of the tenth lowest mode."""
    return ball_room.ball_dx(2, radius, c0, wall, ppw)


def probe_positions(radius: float) -> tuple:
    """(positions (3 * 16, 2) m, their angles (16,)): the rings of probes."""
    theta = 2.0 * np.pi * np.arange(N_PROBES) / N_PROBES
    ring = np.stack([np.cos(theta), np.sin(theta)], 1)
    return np.concatenate([r * radius * ring for r in RINGS]), theta


def scene(config, radius=1.0, c0=340.0, rho0=1.2, wall="rigid", ppw=20.0, t_end=1.0, amplitude=1.0,
          ghost_order=1) -> FieldScene:
    """The disc room at the spacing and kernel of ``config`` (a SolverConfig); lengths m, c0 m/s, t_end s;
    ``ghost_order`` the wall's MLS order (1 or 2, model/filling.py)."""
    return ball_room.ball_scene(NAME, 2, config, radius, c0, rho0, wall, ppw, t_end, amplitude, PULSE_DIRECTION,
                                probe_positions(radius)[0], figure, ghost_order=ghost_order)


def measured_frequencies(t, p, theta, exact) -> list:
    """The measured frequency (Hz; NaN where no peak) of each mode of ``exact``: ball_room.measured_frequencies on
    the probe rings' cos(m θ) and sin(m θ) projections (the probes at angles ``theta``)."""
    return ball_room.measured_frequencies(t, p, len(theta), exact,
                                          lambda mode: (np.cos(mode["m"] * theta), np.sin(mode["m"] * theta)))


def mode_metrics(result) -> list:
    """The ten lowest modes: exact and measured (module doc), each {m, n, multiplicity, f_exact_hz, f_measured_hz,
    rel_error}."""
    prm, rec = result.scene.params, result.probes
    exact = ball_room.mode_frequencies(2, prm["radius"], prm["c0"], prm["wall"])
    _, theta = probe_positions(prm["radius"])
    return modal.mode_rows(exact, measured_frequencies(rec.t, rec.p, theta, exact), ("m", "n"))


def run_with_modes(sc: FieldScene, config):
    return modal.run_with_modes(sc, config, mode_metrics)


def method_defaults_of(kw: dict) -> dict:
    return ball_room.method_defaults_of(2, DEFAULTS, kw)


def run(preset: str = None, **kwargs):
    """Run from Python (scene parameters or SolverConfig fields as keywords); dx from ppw as on the command line."""
    return ball_room.run(NAME, 2, DEFAULTS, scene, run_with_modes, preset, **kwargs)


def add_arguments(parser):
    g = ball_room.add_arguments(parser, DEFAULTS)
    g.add_argument("--ghost-order", type=int, choices=(1, 2), default=DEFAULTS["ghost_order"],
                   help="MLS order of the wall's ghosts at their mirror points (default %(default)s)")


def build(args, config) -> FieldScene:
    return scene(config, args.radius, args.c0, args.rho0, args.wall, args.ppw, args.t_end, args.amplitude,
                 args.ghost_order)


def method_defaults(args) -> dict:
    return method_defaults_of(vars(args))


def figure(result, path, fill=None) -> None:
    """(a) the filling: fluid particles, wall ghosts, the surface, the probes; (b) measured and exact mode
    frequencies; (c) each mode's relative error. ``fill``: the scene's filling.Filling."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm, rows = result.scene.params, result.metrics.get("modes", [])
    fig, ax = plt.subplots(1, 3, figsize=(17, 5.6))
    if fill is not None:
        ax[0].scatter(fill.x[:, 0], fill.x[:, 1], s=2, color="tab:blue", label=f"fluid ({fill.x.shape[0]})")
        ax[0].scatter(fill.ghost_x[:, 0], fill.ghost_x[:, 1], s=4, marker="x", color="tab:red",
                      label=f"wall ghosts ({fill.ghost_x.shape[0]})")
    th = np.linspace(0, 2 * np.pi, 400)
    ax[0].plot(prm["radius"] * np.cos(th), prm["radius"] * np.sin(th), color="k", lw=1.2, label="wall")
    probes, _ = probe_positions(prm["radius"])
    ax[0].scatter(probes[:, 0], probes[:, 1], s=14, facecolors="none", edgecolors="tab:green", label="probes")
    ax[0].plot(*prm["centre"], "k*", ms=9, label="pulse centre")
    ax[0].set_aspect("equal")
    ax[0].set_title(f"(a) filling: dx = {prm['dx']:.4g} m ({prm['ppw']:g} points per wavelength of the 10th mode)",
                    fontsize=10)
    ax[0].legend(fontsize=7, loc="upper right")
    ball_room.mode_panels(ax[1], ax[2], rows, result.metrics.get("worst_mode_error_rel"), ("m", "n"),
                          "exact c0 z_mn / (2 π R)")
    cfg = result.config
    fig.suptitle(f"Disc room R = {prm['radius']:g} m, {prm['wall']} interpolated-ghost wall, {cfg.kernel} "
                 f"h = {cfg.h_ratio:g} dx, {cfg.correction}, δ = {cfg.diffusion:g}, CFL {cfg.cfl:g}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def method_table() -> dict:
    return {"2D": dict(METHOD_DEFAULTS, dx=DX_HELP)}


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field", method_defaults=method_defaults,
                            runner=run_with_modes, method_table=method_table(), **kw)


if __name__ == "__main__":
    sys.exit(main())
