"""A room bounded by a ball — the disc (d = 2) and the sphere (d = 3) — closed by interpolated ghosts, its modes measured.

One code path for both dimensions (scenarios/disc_room.py and scenarios/sphere_room.py are its thin
modules): the ball of radius R is filled by model/filling.py (the lattice clipped to it, wall ghosts
within one kernel support of the surface) and closed by the ``mirror`` ghost model (MLS at each
ghost's mirror point across the local surface; solver/ghost_walls.py). At t = 0 a Gaussian pressure
pulse of width 0.12 R sits at 0.68 R in a direction the scene module chooses, the air at rest; shells
of probes record p(t) every step. The exact frequencies (physics/modes.py): c0 z / (2 π R) with z the
zeros of J'_m / J_m (disc) or j'_l / j_l (sphere), rigid / release.

A mode is measured on the projections of each shell's record on the angular eigenfunctions of its
order (the disc's cos m θ and sin m θ, the sphere's real spherical harmonics of degree l), which keep
modes of other orders out (:func:`measured_frequencies`); the peak nearest the exact frequency among
those above 1 % of the strongest, from the shell and projection where it is strongest
(analysis/mode_lines.nearest_lines). The field at t_end has no closed form: the error region is empty.
"""

from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from warp_acoustics import validation
from warp_acoustics.errors import ConfigError
from warp_acoustics.analysis import mode_lines
from warp_acoustics.model import filling, shapes
from warp_acoustics.model.config import Medium
from warp_acoustics.model.domain import FieldScene
from warp_acoustics.model.geometry import Box, ParticleSet
from warp_acoustics.physics import modes
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.scenes import field_scene
from warp_acoustics.scenes.field_scene import add_float

N_MODES = 10
WALLS = ("rigid", "release")
#: the method: cubic spline, h = 1.3 dx, gradient correction, linear rates, Antuono's density diffusion δ = 0.1
#: (the interpolated ghosts let grid-scale modes grow without it) and CFL 1.4 (docs/shaped_domains.md)
METHOD_DEFAULTS = dict(h_ratio=1.3, correction="kgc", formulation="linear", diffusion=0.1, diffusion_form="antuono",
                       cfl=1.4)
DX_HELP = "c0 / (f_10 ppw): --ppw points per wavelength of the tenth mode"


def mode_frequencies(dim: int, radius: float, c0: float, wall: str, n: int = N_MODES) -> list:
    """The ``n`` lowest distinct modes of the ball room in ``dim`` = 2 (disc) or 3 (sphere) (physics/modes.py rows)."""
    if dim == 2:
        return modes.disc_mode_frequencies(radius, n, c0=c0, wall=wall)
    return modes.sphere_mode_frequencies(radius, n, c0=c0, wall=wall)


def ball_dx(dim: int, radius: float, c0: float, wall: str, ppw: float) -> float:
    """dx = c0 / (f_10 ppw), m: ``ppw`` points per wavelength of the tenth lowest mode."""
    f10 = mode_frequencies(dim, radius, c0, wall)[-1]["f_hz"]
    return c0 / f10 / validation.positive("ppw", ppw)


def ball_scene(name: str, dim: int, config, radius: float, c0: float, rho0: float, wall: str, ppw: float,
               t_end: float, amplitude: float, direction, probes: np.ndarray, figure: Callable,
               ghost_order: Optional[int] = None) -> FieldScene:
    """The ball room at the spacing and kernel of ``config`` (lengths m, c0 m/s, t_end s): the pulse at 0.68 R along
    the unit vector ``direction``, the probes at ``probes`` (P, dim) m; ``figure(result, path, fill)`` draws it;
    ``ghost_order``: the wall's MLS order (1 or 2), None where the scene has no such parameter (first order)."""
    for key, value in (("radius", radius), ("c0", c0), ("rho0", rho0), ("ppw", ppw), ("t-end", t_end),
                       ("amplitude", amplitude)):
        validation.positive(key, value)
    validation.choice("wall", wall, WALLS)
    kern = get_kernel(config.kernel)
    h = config.h_ratio * config.dx
    dom = shapes.disc((0.0, 0.0), radius) if dim == 2 else shapes.sphere((0.0, 0.0, 0.0), radius)
    fill = filling.fill(dom, config.dx, kern.radius(h))
    gw = filling.ghost_wall(fill, wall, kern, h, model="mirror", order=1 if ghost_order is None else ghost_order)
    box = Box((-radius,) * dim, (radius,) * dim, (False,) * dim)
    particles = ParticleSet(fill.x, fill.volume, box, None, config.dx)
    exact_modes = mode_frequencies(dim, radius, c0, wall)
    centre = 0.68 * radius * np.asarray(direction, dtype=np.float64)
    sigma = 0.12 * radius
    if sigma < config.dx:
        raise ConfigError("ppw", f"the pulse (width {sigma:.4g} m) needs dx <= {sigma:.4g} m; raise ppw")

    def initial(x):
        p = amplitude * np.exp(-np.sum((x - centre) ** 2, axis=1) / (2 * sigma**2))
        return p, np.zeros_like(x)

    def exact(x, t, sim):  # no closed form for the field at t: the modes are the measurement
        return np.full(x.shape[0], np.nan), None

    params = dict(radius=radius, c0=c0, rho0=rho0, wall=wall, ppw=ppw, t_end=t_end, amplitude=amplitude,
                  dx=config.dx, centre=centre.tolist(), sigma=sigma, n_fluid=int(fill.x.shape[0]),
                  n_ghosts=int(gw.x.shape[0]), **({} if ghost_order is None else {"ghost_order": ghost_order}),
                  f_exact_hz=[m["f_hz"] for m in exact_modes])
    return FieldScene(name=name, box=box, medium=Medium(c0, rho0), t_end=t_end, p_ref=amplitude, exact=exact,
                      initial=initial, region=lambda x: np.zeros(x.shape[0], dtype=bool),
                      region_name="none (the modes are measured)", params=params,
                      figure=lambda result, path: figure(result, path, fill), walls=[gw], probes=probes,
                      probe_interval=1, probe_method="sph", particles=particles)


def measured_frequencies(t, p, n_probes: int, exact, basis: Callable) -> list:
    """The measured frequency (Hz; NaN where no peak) of each mode of ``exact`` (physics/modes.py rows): the
    spectrum peak nearest its exact frequency among those above 1e-2 of the strongest, of each shell's
    projections on ``basis(mode)`` ((K, n_probes): the angular eigenfunctions of the mode's order at the
    shell's probes), from the shell and projection where that peak is strongest. ``p`` (T, shells x n_probes)
    Pa at times ``t`` s."""

    def channels(k):
        ys = basis(exact[k])
        for shell in range(p.shape[1] // n_probes):
            rec = p[:, shell * n_probes:(shell + 1) * n_probes]
            for y in ys:
                yield rec @ y

    return mode_lines.nearest_lines(t, channels, [mode["f_hz"] for mode in exact], 0.5 * exact[0]["f_hz"],
                                    1.25 * exact[-1]["f_hz"], floor=1e-12 * np.abs(p).max())


def mode_panels(ax_f, ax_err, rows: list, worst: Optional[float], index: tuple, exact_label: str) -> None:
    """The figure's panels (b) measured against exact mode frequencies and (c) each mode's relative error, in %,
    of the rows of metrics['modes'] (``index``: the two keys naming a mode, e.g. ("m", "n")); nothing without rows."""
    if not rows:
        return
    k = np.arange(len(rows))
    labels = [f"{r[index[0]]},{r[index[1]]}" for r in rows]
    ax_f.plot(k, [r["f_exact_hz"] for r in rows], "ks", mfc="none", ms=9, label=exact_label)
    ax_f.plot(k, [r["f_measured_hz"] for r in rows], "o", color="tab:red", ms=4, label="measured")
    ax_f.set_ylabel("f (Hz)")
    ax_f.set_title("(b) mode frequencies", fontsize=10)
    ax_f.legend(loc="upper left", fontsize=8)
    ax_err.bar(k, [100 * r["rel_error"] for r in rows], width=0.6, color="tab:blue")
    ax_err.axhline(0.0, color="k", lw=0.7)
    ax_err.set_ylabel("measured / exact - 1 (%)")
    ax_err.set_title(f"(c) relative error: worst {100 * worst:.3f} %", fontsize=10)
    ax_err.grid(alpha=0.3)
    for a in (ax_f, ax_err):
        a.set_xticks(k)
        a.set_xticklabels(labels, fontsize=8)
        a.set_xlabel(f"mode ({index[0]}, {index[1]})")


def method_defaults_of(dim: int, defaults: dict, kw: dict) -> dict:
    """The method of a ball room run with the scene keywords ``kw`` (over ``defaults``): dx from its ppw."""
    kw = dict(defaults, **kw)
    validation.choice("wall", kw["wall"], WALLS)
    dx = ball_dx(dim, validation.positive("radius", kw["radius"]), validation.positive("c0", kw["c0"]), kw["wall"],
                 kw["ppw"])
    return dict(METHOD_DEFAULTS, dx=dx)


def add_arguments(parser, defaults: dict):
    """The ball room's scene flags (its ``defaults``); returns the argument group for a module's own flags."""
    g = parser.add_argument_group("scene")
    add_float(g, "--radius", defaults["radius"], "radius of the room, m")
    add_float(g, "--c0", defaults["c0"], "sound speed, m/s")
    add_float(g, "--rho0", defaults["rho0"], "density, kg/m^3")
    g.add_argument("--wall", default=defaults["wall"], choices=WALLS, help="the wall (default %(default)s)")
    add_float(g, "--ppw", defaults["ppw"], "points per wavelength of the tenth mode (sets dx)")
    add_float(g, "--t-end", defaults["t_end"], "record length, s")
    add_float(g, "--amplitude", defaults["amplitude"], "pulse amplitude, Pa")
    return g


def run(name: str, dim: int, defaults: dict, make_scene: Callable, run_with_modes: Callable, preset=None, **kwargs):
    """What a ball room module's ``run(preset, **kwargs)`` does: the config (dx from ppw as on the command line),
    ``make_scene(config, **scene keywords)`` run and its modes measured by ``run_with_modes``."""
    scene_kw, config = field_scene.run_config(name, defaults, kwargs, lambda kw: method_defaults_of(dim, defaults, kw),
                                              preset, dim)
    kw = dict(defaults, **scene_kw)
    return run_with_modes(make_scene(config, **{k: kw[k] for k in defaults}), config)
