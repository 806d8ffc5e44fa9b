"""Rooms whose modes are the measurement: a shaped 2D room closed by interpolated ghosts, and the run that measures.

:func:`shaped_room_scene` fills a domain (model/shapes.py) at the run's spacing and kernel (model/filling.py: the
square lattice clipped to the shape, wall ghosts within one kernel support of the surface) and closes it by a
``rigid`` or ``release`` wall of interpolated ghosts (2D or 3D: a polygon or a closed mesh) (``mirror`` model: first-order MLS at each ghost's mirror
point across the local surface, Marrone et al. 2011; solver/ghost_walls.py). Its initial state: Gaussian pressure
pulses p0 = Σ A exp(-|x - c|^2 / (2 σ^2)) (Pa) at rest. Its probes (SPH-interpolated, every step) are the given
positions, or, where none are given, :data:`N_PROBES` points of the Halton sequence (bases 2, 3) over the domain's
bounding box that lie deeper in the fluid than one kernel support.

:func:`run_with_modes` runs a scene and adds its measured modes to metrics.json: ``modes`` (the rows of the
scene's ``mode_metrics(result)``) and ``worst_mode_error_rel``, the largest |f_measured / f_exact - 1| of the rows
whose exact frequency is known (absent where none is). :func:`polygon_mode_metrics` is a shaped room's: the lowest
``n_modes`` distinct lines of its probes' records (analysis/mode_lines.py), the tabulated or exact lines of the
room (``params["exact_modes"]``, physics/modes.py) matched by the nearest peak, the lines above them counted from
below.

Exact lines known for a polygon (:func:`known_lines`): an axis-aligned rectangle (cosines or sines,
physics/modes.rectangle_mode_frequencies: rows {m, n, ...}) and an L-shaped room, the square of side L less one
quadrant, in any of its four orientations (physics/modes.l_shape_mode_frequencies: rows {n, ...}, n the index of
the eigenvalue; five tabulated eigenvalues per wall); in 3D a mesh that is an axis-aligned box (its volume that of
its bounding box: rows {m, n, q, ...}). The line search's upper end in 3D is twice Weyl's c0 (3 N / (4 π V))^(1/3).
"""

from __future__ import annotations

import math

import numpy as np

from warp_acoustics.analysis import mode_lines
from warp_acoustics.errors import ConfigError
from warp_acoustics.model import filling, meshes, shapes
from warp_acoustics.model.config import Medium
from warp_acoustics.model.domain import FieldScene
from warp_acoustics.model.geometry import Box, ParticleSet
from warp_acoustics.physics import modes
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.scenes import field_scene

#: probes placed where the scene gives none
N_PROBES = 24
#: the method of a shaped room (that of scenarios/disc_room.py, docs/shaped_domains.md): cubic spline, h = 1.3 dx,
#: gradient correction, linear rates, Antuono's density diffusion δ = 0.1 (the interpolated ghosts let grid-scale
#: modes grow without it) and CFL 1.4
METHOD_DEFAULTS = dict(h_ratio=1.3, correction="kgc", formulation="linear", diffusion=0.1, diffusion_form="antuono",
                       cfl=1.4)
#: two geometries whose symmetric difference is below this fraction of their area are the same room
SAME_SHAPE_REL = 1e-9


def run_with_modes(sc: FieldScene, config, mode_metrics):
    """Run ``sc`` (field_scene.run_field_scene) and add ``modes`` = ``mode_metrics(result)`` (rows with
    ``rel_error`` where the exact frequency is known) and ``worst_mode_error_rel`` to its metrics."""
    result = field_scene.run_field_scene(sc, config)
    rows = mode_metrics(result)
    result.metrics["modes"] = rows
    known = [abs(r["rel_error"]) for r in rows if "rel_error" in r]
    if known:
        result.metrics["worst_mode_error_rel"] = max(known)
    return result


def mode_rows(exact, measured, labels) -> list:
    """The rows of metrics.json's ``modes`` for tabulated exact modes (physics/modes.py rows) and their measured
    frequencies (Hz, NaN where no line): the mode's ``labels`` (e.g. ("m", "n"), ("l", "n")), its multiplicity,
    ``f_exact_hz``, ``f_measured_hz`` and ``rel_error`` = measured / exact - 1."""
    return [dict({k: mode[k] for k in labels}, multiplicity=mode["multiplicity"], f_exact_hz=mode["f_hz"],
                 f_measured_hz=fm, rel_error=fm / mode["f_hz"] - 1.0) for mode, fm in zip(exact, measured)]


def _halton(n: int, base: int) -> np.ndarray:
    out = np.zeros(n)
    for i in range(n):
        f, k, x = 1.0, i + 1, 0.0
        while k:
            f /= base
            x += f * (k % base)
            k //= base
        out[i] = x
    return out


def default_probes(domain, depth: float, n: int = N_PROBES) -> np.ndarray:
    """``n`` points (n, d), m, of the Halton sequence (bases 2, 3 and in 3D 5) over ``domain``'s bounding box with
    sd < -``depth`` (m)."""
    lo, hi = (np.asarray(v, dtype=np.float64) for v in domain.bounds())
    k = 4 * n
    while True:
        pts = lo + (hi - lo) * np.stack([_halton(k, b) for b in (2, 3, 5)[:lo.size]], axis=1)
        inside = pts[domain.signed_distance(pts) < -depth]
        if inside.shape[0] >= n or k > 4096 * n:
            break
        k *= 4
    if inside.shape[0] == 0:
        raise ConfigError("dx", f"no point of the domain lies deeper than the kernel support ({depth:.4g} m); refine dx")
    return inside[:n]


def _same(a, b) -> bool:
    return a.symmetric_difference(b).area < SAME_SHAPE_REL * max(a.area, b.area)


def known_lines(domain, wall: str, c0: float, n_modes: int = 10):
    """(rows, what) of the exact or tabulated lines of ``domain`` (a shapes.PolygonDomain) for ``wall``, lowest first:
    an axis-aligned rectangle's (at most ``n_modes``) or an L-shaped room's (module doc); ([], None) for any other."""
    import shapely
    from shapely import affinity

    if isinstance(domain, meshes.MeshDomain):              # a mesh that is an axis-aligned box: the box's lines
        lo, hi = domain.bounds()
        size = hi - lo
        if abs(domain.volume / float(np.prod(size)) - 1.0) < SAME_SHAPE_REL:
            return modes.rectangle_mode_frequencies(tuple(size), n_modes, c0=c0, wall=wall), \
                f"box {size[0]:g} m x {size[1]:g} m x {size[2]:g} m"
        return [], None
    if not isinstance(domain, shapes.PolygonDomain) or domain.geometry.geom_type != "Polygon":
        return [], None
    g = domain.geometry
    lo, hi = domain.bounds()
    size = hi - lo
    if _same(g, shapely.box(*lo, *hi)):
        return modes.rectangle_mode_frequencies(tuple(size), n_modes, c0=c0, wall=wall), \
            f"rectangle {size[0]:g} m x {size[1]:g} m"
    if abs(size[0] - size[1]) < 1e-12 * size.max():
        side = float(size[0])
        centre = 0.5 * (lo + hi)
        canon = shapely.Polygon(np.asarray(modes.L_SHAPE_VERTICES) * side / 2.0 + centre)
        for quarter in range(4):
            if _same(g, affinity.rotate(canon, 90.0 * quarter, origin=tuple(centre))):
                return modes.l_shape_mode_frequencies(side, c0=c0, wall=wall), f"L-shaped room of side {side:g} m"
    return [], None


def shaped_room_scene(name: str, domain, wall: str, medium: Medium, t_end: float, config, pulses=(), sources=(),
                      probes=None, probe_interval: int = 1, n_modes=None, p_ref: float = 1.0,
                      params=None) -> FieldScene:
    """The room ``domain`` closed by a ``wall`` (rigid or release) of interpolated ghosts, at the spacing and kernel
    of ``config`` (module doc); ``pulses`` [(centre (2,) m, sigma m, amplitude Pa)], ``probes`` (P, 2) m or None
    (the default probes), ``n_modes``: how many of its lowest lines :func:`polygon_mode_metrics` measures (None:
    none; its params then record the known lines)."""
    kern = get_kernel(config.kernel)
    h = config.h_ratio * config.dx
    radius = kern.radius(h)
    fill = filling.fill(domain, config.dx, radius)
    gw = filling.ghost_wall(fill, wall, kern, h, model="mirror")
    lo, hi = domain.bounds()
    d = domain.dim
    box = Box(tuple(float(v) for v in lo), tuple(float(v) for v in hi), (False,) * d)
    particles = ParticleSet(fill.x, fill.volume, box, None, config.dx)
    if probes is None or len(probes) == 0:
        probes = default_probes(domain, radius) if n_modes else np.zeros((0, d))
    probes = np.asarray(probes, dtype=np.float64).reshape(-1, d)
    pulses = [(np.asarray(c, dtype=np.float64), float(s), float(a)) for c, s, a in pulses]
    if n_modes and not pulses and not sources:
        raise ConfigError("modes", "the room needs an initial pulse or a source to sound its modes")
    exact_rows, what = known_lines(domain, wall, medium.c0, n_modes or 10)

    def initial(x):
        p0 = np.zeros(x.shape[0])
        for centre, sigma, amplitude in pulses:
            p0 += amplitude * np.exp(-np.sum((x - centre) ** 2, axis=1) / (2.0 * sigma**2))
        return p0, np.zeros_like(x)

    def exact(x, t, sim):  # no closed form for the field at t: the modes are the measurement
        return np.full(x.shape[0], np.nan), None

    prm = dict(params or {}, wall=wall, dx=config.dx, n_fluid=int(fill.x.shape[0]), n_ghosts=int(gw.x.shape[0]),
               area=float(domain.geometry.area) if hasattr(domain, "geometry") else None, n_modes=n_modes,
               exact_modes=exact_rows, exact_modes_of=what,
               pulses=[dict(center=c.tolist(), sigma=s, amplitude=a) for c, s, a in pulses])
    if d == 3:
        prm["volume"] = float(domain.volume) if hasattr(domain, "volume") else None
    return FieldScene(name=name, box=box, medium=medium, t_end=t_end, p_ref=p_ref, exact=exact,
                      initial=initial if pulses else None, sources=tuple(sources),
                      region=lambda x: np.zeros(x.shape[0], dtype=bool), region_name="none (the modes are measured)",
                      params=prm, figure=lambda result, path: figure(result, path, fill), walls=[gw], probes=probes,
                      probe_interval=probe_interval, probe_method="sph", particles=particles)


def polygon_mode_metrics(result) -> list:
    """The lowest ``params["n_modes"]`` distinct lines of a shaped room's probes (module doc): rows {(m, n or n),
    multiplicity, f_exact_hz, f_measured_hz, rel_error} for the known lines, {f_measured_hz} above them. A known
    line whose nearest measured line is nearer another known line has no line of its own: its row then says
    ``line_of``, that line's n (or [m, n]), and its rel_error is that of the other mode's line.

    The lines are found without the exact values (mode_lines.lowest_lines over every probe, above
    c0 / (8 diagonal) and below twice Weyl's estimate c0 sqrt(N / (π A)) of the N-th line, N = n_modes + 1, or
    1.25 times the highest known line); each known line takes the measured line nearest it, and the lines above
    the highest so taken are counted from below. A probe does not separate modes by symmetry as the disc's ring
    projections do: the nearest peak of each probe, taken from the probe where it is strongest
    (mode_lines.nearest_lines), would take a neighbouring mode's line where a probe lies near the mode's nodal line.
    """
    prm, rec, c0 = result.scene.params, result.probes, result.scene.medium.c0
    n = int(prm["n_modes"])
    known = prm["exact_modes"][:n]
    t, p = rec.t, rec.p
    lo, hi = result.scene.box.lo, result.scene.box.hi
    diag = float(np.linalg.norm(np.asarray(hi) - np.asarray(lo)))
    if prm.get("volume"):   # 3D Weyl: N(f) = 4 π V f^3 / (3 c0^3)
        f_top = 2.0 * c0 * (3.0 * (n + 1) / (4.0 * math.pi * prm["volume"])) ** (1.0 / 3.0)
    else:
        f_top = 2.0 * c0 * math.sqrt((n + 1) / (math.pi * prm["area"]))
    if known:
        f_top = max(f_top, 1.25 * known[-1]["f_hz"])
    lines = np.asarray(mode_lines.lowest_lines(t, p, 10 * n + 10, c0 / (8.0 * diag), f_top,
                                               floor=1e-12 * np.abs(p).max()), dtype=np.float64)
    rows, top, taken = [], -1, []
    for r in known:
        k = int(np.argmin(np.abs(lines - r["f_hz"]))) if lines.size else -1
        fm = float(lines[k]) if k >= 0 else float("nan")
        top = max(top, k)
        taken.append(k)
        row = {key: r[key] for key in ("m", "n", "q") if key in r}
        row.update(multiplicity=r["multiplicity"], f_exact_hz=float(r["f_hz"]), f_measured_hz=fm,
                   rel_error=fm / r["f_hz"] - 1.0)
        rows.append(row)
    for i, k in enumerate(taken):   # one measured line nearest two known ones: the farther has no line of its own
        for j, other in enumerate(taken):
            if j != i and other == k >= 0 and abs(rows[j]["rel_error"]) < abs(rows[i]["rel_error"]):
                rows[i]["line_of"] = known[j].get("n", j + 1) if "m" not in known[j] else [known[j]["m"],
                                                                                          known[j]["n"]]
    rows += [dict(f_measured_hz=float(f)) for f in lines[top + 1:top + 1 + n - len(rows)]]
    return rows


def run_polygon_modes(sc: FieldScene, config):
    """A shaped room's run with its modes measured (:func:`run_with_modes`, :func:`polygon_mode_metrics`)."""
    return run_with_modes(sc, config, polygon_mode_metrics)


def figure(result, path, fill=None) -> None:
    """(a) the filling: fluid particles, wall ghosts, the surface, the probes; (b) each known mode's relative
    error (where the room has known lines and its modes were measured)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm, rows = result.scene.params, result.metrics.get("modes", [])
    known = [r for r in rows if "rel_error" in r]
    fig, ax = plt.subplots(1, 2 if known else 1, figsize=(13 if known else 6.5, 5.6), squeeze=False)
    ax = ax[0]
    if fill is not None:     # in 3D the slab of the lattice plane nearest the domain's middle height
        fx, gx = fill.x, fill.ghost_x
        if fx.shape[1] == 3:
            zc = fx[np.argmin(np.abs(fx[:, 2] - np.median(fx[:, 2]))), 2]
            fx, gx = fx[np.abs(fx[:, 2] - zc) < 0.5 * fill.dx], gx[np.abs(gx[:, 2] - zc) < 0.5 * fill.dx]
        ax[0].scatter(fx[:, 0], fx[:, 1], s=2, color="tab:blue", label=f"fluid ({fill.x.shape[0]})")
        ax[0].scatter(gx[:, 0], gx[:, 1], s=4, marker="x", color="tab:red",
                      label=f"wall ghosts ({fill.ghost_x.shape[0]})")
        geom = getattr(fill.domain, "geometry", None)
        if geom is not None:
            parts = list(getattr(geom, "geoms", [geom]))
            for k, part in enumerate(parts):
                for ring in [part.exterior, *part.interiors]:
                    xy = np.asarray(ring.coords)
                    ax[0].plot(xy[:, 0], xy[:, 1], color="k", lw=1.2, label="wall" if k == 0 and ring is
                               part.exterior else None)
    probes = np.asarray(result.scene.probes).reshape(-1, result.scene.box.dim)
    if probes.size:
        ax[0].scatter(probes[:, 0], probes[:, 1], s=14, facecolors="none", edgecolors="tab:green", label="probes")
    for pu in prm.get("pulses", []):
        ax[0].plot(*pu["center"][:2], "k*", ms=9)
    ax[0].set_aspect("equal")
    ax[0].set_title(f"(a) filling: dx = {prm['dx']:.4g} m, {prm['wall']} wall", fontsize=10)
    ax[0].legend(fontsize=7, loc="upper right")
    if known:
        k = np.arange(len(known))
        ax[1].bar(k, [100 * r["rel_error"] for r in known], width=0.6, color="tab:blue")
        ax[1].axhline(0.0, color="k", lw=0.7)
        ax[1].set_xticks(k)
        ax[1].set_xticklabels([f"{r['f_exact_hz']:.4g} Hz" for r in known], fontsize=8)
        ax[1].set_ylabel("measured / exact - 1 (%)")
        ax[1].set_title(f"(b) {prm.get('exact_modes_of')}: worst {100 * result.metrics['worst_mode_error_rel']:.3f} %",
                        fontsize=10)
        ax[1].grid(alpha=0.3)
    cfg = result.config
    fig.suptitle(f"{result.scene.name}: {cfg.kernel} h = {cfg.h_ratio:g} dx, {cfg.correction}, "
                 f"δ = {cfg.diffusion:g}, CFL {cfg.cfl:g}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
