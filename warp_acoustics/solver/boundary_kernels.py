"""Walls, absorbing layers and probes of the d-dimensional solver (solver/simulation.py), on (N, d) particle sets.

Walls: mirror particles, as in 1D (model/boundaries.py)
-------------------------------------------------
A :class:`warp_acoustics.model.boundaries.Wall` is a plane normal to an axis. The
particles beyond it are cut away; for every remaining particle within one
kernel support of the wall a ghost sits at its mirror image (with its volume)
and, after every drift and every kick, a launch over the ghosts alone copies
the partner's state with the wall's signs:

* rigid (u·n = 0, ∂p/∂n = 0): δρ_g = δρ_m, u_g = u_m with the normal component flipped;
* pressure-release (p = 0): δρ_g = -δρ_m, u_g = -u_m with the normal component kept,
  i.e. the tangential components flip. The mirror image of a field with odd p
  (p(2 x_w - x) = -p(x)) has, by ρ0 ∂u/∂t = -∇p, an even normal velocity and odd
  tangential ones: keeping the tangential components would make the image's
  velocity inconsistent with its pressure (a wave at oblique incidence would see
  a wrong tangential shear across the wall).

Where two walls meet (the edges and corners of a room) the ghosts of one wall
are themselves mirrored by the other — ghosts of ghosts — so that a particle in
a corner sees the full image lattice. Walls are processed in turn, the
candidates of each being the particles and the ghosts made so far; a ghost of
a ghost copies directly from the original fluid particle with the product of
the two walls' signs, so the copy launch reads fluid particles only.

The ghosts are appended after the real particles (indices n .. n + G - 1), the
neighbour lists (CSR) are built once over both, the step's rate launches run
over the real particles only, and the energy guard sums the real particles
only. A box face with a wall must not be periodic.

A wall of any shape (a shaped domain's, model/filling.py's GhostWall) is given in ``walls`` too: its
ghosts are interpolated from many fluid particles rather than copied from one (solver/ghost_walls.py).

A wall lies within one spacing beyond the particles it closes (on a particle,
which then is its own mirror and gets no ghost, or between two lattice planes;
the image lattice is uniform when the wall is on a lattice plane or half-way
between two).

Absorbing layers: split-field PML (default) or the graded damping of model/boundaries.py
---------------------------------------------------------------------------------
A :class:`warp_acoustics.model.boundaries.Layer` on an axis grades a rate σ(ξ) (ξ the
depth into the layer along its axis). With ``absorber="damping"`` δρ and every
component of u are damped at that rate, integrated exactly over each half of
the leapfrog step as in 1D; with several layers (a corner) the rates add. That
changes the layer's impedance for oblique fronts, so it reflects more as the
angle grows. The split-field PML (:func:`make_pml_kernels`, the solver's
default) damps only the progress into the layer and is matched at every angle
in the continuum. Its split of eq. (4) by axis holds with the gradient
correction as without: the corrected weight w_ij = L_i ∇W_ij is a vector, and
the part of axis a is (u_i - u_j)_a w_ij,a (the a-th component of the corrected
gradient of u_a), the parts summing to the corrected divergence.

On the outermost plane of particles of each layer (within half a spacing of
its deepest particle) the PML damps every component, as the graded layer
does. There the particle set ends and the neighbourhoods are one-sided; with
the gradient correction (whose L_i grows where the neighbourhood is cut) the
discrete operator there is not the free one, and left undamped in its
tangential parts — the split PML's σ of the other axes is 0 — that plane grew
without bound near the stability limit (a box closed by layers, h = 1.3 dx,
CFL 1.8: diverged within 100 steps; tests/test_boundaries_nd.py). What reaches
that plane has crossed the layer and is attenuated already.

Several media
-------------
With ``regions`` a ghost is its partner's mirror image, medium included: the
per-particle ρ0, c0 and Z = ρ0 c0 arrays are extended to the ghosts with their
partners' entries (:func:`extend_to_ghosts`), and the density kernels of the
ghosts and the layers (:func:`make_media_kernels`, :func:`make_pml_media_kernels`)
store each particle's δρ with its own ρ0_i, c0_i and the quantities its interface
form reads (step_kernels.store_density_media). The structure's weights are the
geometric V_j ∇W of several media, the ghosts' volumes their partners'. A layer's
rate σ is graded with the c0 of the medium each of its particles is in, so that its
attenuation exponent ∫σ dξ / c0 is the profile's in either medium (a layer may
cross an interface). The velocity kernels do not depend on the medium.

Probes
------
A probe records p and u (synchronised to the whole step) every ``probe_interval``
steps: a launch over the probes after each kick, inside the captured graph, writes
row n / k of the record from the device's step clock n. By ``sph`` (the solver's
default) the values are the Shepard-normalised SPH interpolation at the probe's
position over the particles and ghosts within the kernel support, weights found
once on the host (probes.weights, :func:`interpolation_table`); the pressure is
interpolated as p_j = c0_j^2 δρ_j (continuous at an interface, where δρ jumps).
By ``nearest`` they are the values of the particle nearest to the probe (which
thus moves there: the solver's record says how far).
"""


import functools
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import warp as wp

from warp_acoustics import validation
from warp_acoustics.model.boundaries import Layer, Wall
from warp_acoustics.physics.equations import store_density
from warp_acoustics.solver.step_kernels import PAPER, RIEMANN, store_density_media
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.probes import weights
from warp_acoustics.solver.ghost_walls import check_ghost_wall, is_ghost_wall
from warp_acoustics.solver.impedance_walls import WallColumns, is_characteristic


# the PML's outer end damped in every component: a layer's particles within this many spacings of its deepest
END_SPACINGS = 0.5


@dataclass
class PreparedBoundaries:
    """A d-dimensional particle set's boundary treatment, on the host.

    Attributes:
        keep: mask of the input particles that stay (on the fluid side of every wall).
        ghost_x: ghost positions (G, d); ghosts are particles n .. n + G - 1.
        partner: the fluid particle (index among the kept ones) each ghost copies, (G,).
        drho_sign: (G,) +1 / -1;  u_sign: (G, d) +1 / -1 per component.
        ghost_volume: (G,).
        relax: indices of the damped particles;  sigma: their rates, 1/s (summed over the layers);
        sigma_axes: (R, d) the rates per axis (a layer on axis a adds to column a; on its
            outermost plane of particles to every column), for the PML.
    """

    keep: np.ndarray
    ghost_x: np.ndarray
    partner: np.ndarray
    drho_sign: np.ndarray
    u_sign: np.ndarray
    ghost_volume: np.ndarray
    relax: np.ndarray
    sigma: np.ndarray
    sigma_axes: np.ndarray
    interpolated: Any = None  # a ghost wall's solver/ghost_walls.InterpolatedGhosts (then no partners), or None
    impedance: Any = None  # impedance walls' solver/impedance_walls.WallColumns (their ghosts' columns), or None

    def with_ghost_order(self, order: np.ndarray) -> "PreparedBoundaries":
        """The same treatment with the ghosts renumbered: ghost e of the result is ghost ``order[e]`` of this
        one (positions, partners, signs and volumes alike; the particles' arrays unchanged)."""
        if self.interpolated is not None:
            raise ConfigError("walls", "an interpolated-ghost wall takes the CSR structure, not the band")
        order = np.asarray(order, dtype=np.int64)
        return PreparedBoundaries(self.keep, self.ghost_x[order], self.partner[order], self.drho_sign[order],
                          self.u_sign[order], self.ghost_volume[order], self.relax, self.sigma, self.sigma_axes,
                          impedance=None if self.impedance is None else self.impedance.reordered(order))


def _wall_signs(wall: Wall, d: int):
    u = np.ones(d)
    if wall.kind == "impedance":  # (1 - β) the rigid mirror + β the release mirror (impedance_walls.py)
        b = wall.release_share
        u[:] = 1.0 - 2.0 * b
        u[wall.axis] = 2.0 * b - 1.0
        return 1.0 - 2.0 * b, u
    if wall.mirror_kind == "rigid":
        u[wall.axis] = -1.0
        return 1.0, u
    u[:] = -1.0
    u[wall.axis] = 1.0
    return -1.0, u


#: how far (in spacings) a mirror wall may lie from half a spacing beyond the last particle it closes:
#: farther, its mirror particles do not continue the particle set (docs/boundaries.md, "Where a wall may lie")
MIRROR_GAP_TOL = 0.02


def prepare_boundaries(x: np.ndarray, volume: np.ndarray, box, dx: float, walls: Sequence[Wall], layers: Sequence[Layer],
               radius: float, c0, source_supports=()) -> PreparedBoundaries:
    """Cut the particles at the walls, add the ghosts (of ghosts at edges and corners), grade the layers.

    ``c0``: the sound speed, m/s, that grades the layers' rate σ: one number (one medium) or
    one per input particle (N,) (several media: each layer particle's own medium, so that the
    attenuation exponent ∫σ dξ / c0 is the profile's in whichever medium the layer lies,
    one crossing an interface included).
    ``source_supports``: (position (d,), radius) of each point source's distribution: a
    wall may not cross one (the wall would lie inside the source's zone).
    ``walls`` may instead hold one interpolated-ghost wall (model.filling.GhostWall, a shaped
    domain's: solver/ghost_walls.py): nothing is cut, its ghosts follow the particles, and the
    result's ``interpolated`` holds its CSR, signs and maps (no partners); one medium only.
    """
    x = np.asarray(x, dtype=np.float64)
    n, d = x.shape
    tol = 1e-6 * dx
    walls, layers = tuple(walls), tuple(layers)
    shaped = [w for w in walls if is_ghost_wall(w)]
    interpolated = None
    if shaped:  # a shaped domain's wall (solver/ghost_walls.py): its ghosts, no cut, no partners
        if len(shaped) != len(walls) or len(shaped) > 1:
            raise ConfigError("walls", "one wall model at a time: one interpolated-ghost wall (filling.GhostWall) "
                              "or plane walls (boundaries.Wall), not both")
        if np.ndim(c0):
            raise ConfigError("regions", "an interpolated-ghost wall takes one medium (its ghosts carry none of "
                              "their own); leave regions out")
        interpolated = check_ghost_wall(shaped[0], n, d)
        walls = ()
    keep = np.ones(n, dtype=bool)
    for k, w in enumerate(walls):
        validation.instance("walls", w, Wall)
        if w.axis >= d:
            raise ConfigError("wall axis", f"wall {k}: axis {w.axis} does not exist in {d} dimensions")
        if box.periodic[w.axis]:
            raise ConfigError("walls", f"wall {k} closes axis {w.axis}, which is periodic; a face with a wall "
                              f"must be open")
        keep &= w.fluid(x, tol)
    for k, w in enumerate(walls):
        fluid = x[keep, w.axis]
        if fluid.size == 0:
            raise ConfigError("wall position", "the walls leave no particle")
        edge = fluid.max() if w.side == "high" else fluid.min()
        gap = w.outward * (w.position - edge)
        if not (-tol <= gap <= dx + tol):
            raise ConfigError("wall position", f"wall {k} at {w.position} m (axis {w.axis}) must lie within one "
                              f"spacing ({dx:.4g} m) beyond the particles it closes (the last at {edge:.6g} m)")
        near = fluid[np.abs(fluid - edge) < radius]
        planes = np.abs((near - edge) / dx - np.round((near - edge) / dx)).max() < 1e-3  # lattice planes, not jitter
        if planes and gap > tol and abs(gap - 0.5 * dx) > MIRROR_GAP_TOL * dx:
            # the mirror particles 2X - x continue the particle set only from half a spacing (or from a particle
            # on the wall): elsewhere they leave a hole or a pile-up at the wall, and the wall reflects wrongly
            # (benchmarks/wall_offset.py: R = 0.82 a quarter spacing off, -0.08 half a spacing off; exact 1)
            half = edge + w.outward * 0.5 * dx
            raise ConfigError("wall position", f"wall {k} at {w.position:.6g} m (axis {w.axis}) is {gap / dx:.3g} "
                              f"spacings beyond the last particle it closes ({edge:.6g} m); a mirror wall must lie "
                              f"half a spacing beyond it (within {MIRROR_GAP_TOL:g} dx: {half:.6g} m) or on it "
                              f"({edge:.6g} m)")
        for s, (pos, rs) in enumerate(source_supports):
            if abs(pos[w.axis] - w.position) < rs or not w.fluid(np.asarray(pos, dtype=np.float64)[None, :])[0]:
                raise ConfigError("wall position", f"wall {k} at {w.position} m lies inside point source {s}'s "
                                  f"distribution (radius {rs:.4g} m around {tuple(pos)}); move the wall or the "
                                  f"source")
    for a in range(d):
        closers = [w for w in walls if w.axis == a]
        if len(closers) == 2 and {w.side for w in closers} == {"low", "high"}:
            span = abs(closers[0].position - closers[1].position)
            if span <= radius:
                raise ConfigError("walls", f"the walls on axis {a} are {span:.4g} m apart, not more than the "
                                  f"kernel support {radius:.4g} m; enlarge the room or refine dx")
    xf, vf = x[keep], np.asarray(volume, dtype=np.float64)[keep]
    nf = xf.shape[0]
    if np.ndim(c0):  # one per particle: the kept ones'
        c0 = np.asarray(c0, dtype=np.float64).reshape(n)[keep]
    # candidates: every particle and every ghost so far, as (position, fluid partner, signs)
    pos, part, ds, us = xf, np.arange(nf), np.ones(nf), np.ones((nf, d))
    columns = WallColumns.collect(walls, d) if any(w.kind == "impedance" for w in walls) else None
    # impedance walls last, the characteristic ones after the moving mirrors: a ghost of a ghost made by a
    # characteristic wall takes that wall's rule from the ghost it images (solver/characteristic_walls.py)
    for k in sorted(range(len(walls)), key=lambda k: (walls[k].kind == "impedance",
                                                      walls[k].kind == "impedance" and is_characteristic(walls[k], d))):
        w = walls[k]
        dist = w.outward * (w.position - pos[:, w.axis])
        sel = (dist > tol) & (dist < radius)
        gx = pos[sel].copy()
        gx[:, w.axis] = 2.0 * w.position - gx[:, w.axis]
        sd, su = _wall_signs(w, d)
        if columns is not None:
            columns.add(k, w, np.flatnonzero(sel), pos, nf, dx)
        pos = np.concatenate([pos, gx])
        part = np.concatenate([part, part[sel]])
        ds = np.concatenate([ds, ds[sel] * sd])
        us = np.concatenate([us, us[sel] * su])
    gx, partner, drho_sign, u_sign = pos[nf:], part[nf:], ds[nf:], us[nf:]
    sigma = np.zeros(nf)
    sigma_axes = np.zeros((nf, d))
    for k, layer in enumerate(layers):
        validation.instance("layers", layer, Layer)
        a = layer.axis
        if a >= d:
            raise ConfigError("layer axis", f"layer {k}: axis {a} does not exist in {d} dimensions")
        if box.periodic[a]:
            raise ConfigError("layers", f"layer {k} is on axis {a}, which is periodic; a layer ends an open axis")
        span = float(box.lengths[a])
        if layer.thickness > span:
            raise ConfigError("thickness", f"layer {k} is {layer.thickness:.4g} m thick, thicker than the domain "
                              f"({span:.4g} m along axis {a}); allowed: 0 < thickness <= {span:.4g} m")
        depth = layer.depth(xf)
        inside = (depth >= -tol) & (depth <= layer.thickness + tol)
        if not np.any(inside):
            raise ConfigError("thickness", f"layer {k} from {layer.start} m holds no particle")
        for s, (p, rs) in enumerate(source_supports):
            q = (1 if layer.side == "high" else -1) * (p[a] - layer.start)
            if q > -rs:
                raise ConfigError("thickness", f"layer {k} from {layer.start} m overlaps point source {s}'s "
                                  f"distribution (radius {rs:.4g} m around {tuple(p)})")
        rate = layer.profile.rate(depth, layer.thickness, c0)
        sigma += rate
        sigma_axes[:, a] += rate
        # the PML's outermost plane: every component is damped there (module doc)
        end = inside & (depth >= depth[inside].max() - END_SPACINGS * dx)
        for b in range(d):
            if b != a:
                sigma_axes[end, b] += rate[end]
    relax = np.flatnonzero(sigma > 0.0)
    if interpolated is not None:
        return PreparedBoundaries(keep, interpolated.x, np.zeros(0, dtype=np.int32), np.zeros(0), np.zeros((0, d)),
                                  interpolated.volume, relax.astype(np.int32), sigma[relax], sigma_axes[relax],
                                  interpolated)
    if columns is not None and np.ndim(c0):
        raise ConfigError("regions", "an impedance wall takes one medium (its Z is in units of the fluid's rho0 c0); "
                          "leave regions out")
    return PreparedBoundaries(keep, gx, partner.astype(np.int32), drho_sign, u_sign, vf[partner], relax.astype(np.int32),
                      sigma[relax], sigma_axes[relax], impedance=None if columns is None else columns.finish(nf))


def probe_positions(dim: int, box, probes) -> np.ndarray:
    """The probe positions as (P, d) float64, each finite and in the box; ConfigError naming ``probes``."""
    try:
        pts = np.array(probes, dtype=np.float64).reshape(-1, dim)
    except (TypeError, ValueError):
        raise ConfigError("probes", f"must be positions of {dim} coordinates each, m") from None
    lo, hi = np.asarray(box.lo), np.asarray(box.hi)
    for k, p in enumerate(pts):
        if not np.all(np.isfinite(p)) or np.any(p < lo) or np.any(p > hi):
            at = ", ".join(f"{float(c):g}" for c in p)
            raise ConfigError("probes", f"probe {k + 1} at ({at}) m lies outside the domain [{box.lo}, {box.hi}] m")
    return pts


def nearest_particles(x: np.ndarray, box, probes) -> tuple:
    """(indices (P,), requested positions (P, d)) of the particles nearest each probe position; in the box."""
    pts = probe_positions(x.shape[1], box, probes)
    idx = np.empty(pts.shape[0], dtype=np.int32)
    for k, p in enumerate(pts):
        idx[k] = int(np.argmin(np.linalg.norm(box.minimum_image(x - p), axis=1)))
    return idx, pts


def interpolation_table(x_all: np.ndarray, volume_all: np.ndarray, box, probes, kernel, h: float,
                        walls: Sequence[Wall] = ()) -> tuple:
    """SPH probes: (index (P, K) int32, weight (P, K) float64, requested positions (P, d)).

    The Shepard-normalised weights V_j W(|x_a - x_j|, h) / Σ_k V_k W(|x_a - x_k|, h) of
    probes.weights over the real particles and the walls' ghosts (``x_all`` (N + G, d),
    ``volume_all``), periodic axes by their minimum image; unused slots weigh 0. A probe
    beyond a wall (in the cut-away part of the box) is refused naming ``probes``.
    """
    pts = probe_positions(x_all.shape[1], box, probes)
    for k, w in enumerate(walls):
        if is_ghost_wall(w):  # a shaped domain: its filling knows its inside, the run only its particles
            continue
        outside = ~w.fluid(pts)
        if np.any(outside):
            a = int(np.flatnonzero(outside)[0])
            at = ", ".join(f"{float(c):g}" for c in pts[a])
            raise ConfigError("probes", f"probe {a + 1} at ({at}) m lies beyond wall {k} (x[{w.axis}] = "
                              f"{w.position:g} m): put it in the fluid")
    index, weight = weights(x_all, volume_all, pts, kernel, h, "sph", minimum_image=box.minimum_image)
    return index, weight, pts


def extend_to_ghosts(values: np.ndarray, partner: np.ndarray) -> np.ndarray:
    """A per-particle array (N, ...) followed by its walls' ghosts' entries, each its partner's: (N + G, ...).

    Several media: a ghost is its partner's mirror image, medium included (ρ0, c0, Z = ρ0 c0).
    """
    values = np.asarray(values)
    return np.concatenate([values, values[np.asarray(partner, dtype=np.int64)]])


# ---------------------------------------------------------------------------
# Device kernels (any d, float32 / float64): ghosts, damping, probes
# ---------------------------------------------------------------------------

@functools.cache  # one build per (dim, scalar)
def make_kernels(dim: int, scalar) -> dict:
    """The boundary and probe kernels for vectors of ``dim`` components of ``scalar``, cached by (dim, scalar)."""
    s = scalar
    vec = wp.types.vector(dim, s)

    mirror_density, damp_density = _density_kernels(dim, scalar, -1)

    @wp.kernel(module="unique")
    def mirror_velocity(ghost0: int, partner: wp.array(dtype=wp.int32), sign: wp.array(dtype=vec),
                        u: wp.array(dtype=vec), du_dt: wp.array(dtype=vec)):
        """u_g = sign ⊙ u_m per component, and its rate (for the synchronised output velocity)."""
        e = wp.tid()
        g = ghost0 + e
        m = partner[e]
        u[g] = wp.cw_mul(sign[e], u[m])
        du_dt[g] = wp.cw_mul(sign[e], du_dt[m])

    @wp.kernel(module="unique")
    def damp_velocity(index: wp.array(dtype=wp.int32), decay: wp.array(dtype=s), half_decay: wp.array(dtype=s),
                      kick: s, u: wp.array(dtype=vec), du_dt: wp.array(dtype=vec)):
        """u = e^{-σ τ} u_old + e^{-σ τ/2} τ a over a kick of length τ (the kick wrote u_old + τ a)."""
        e = wp.tid()
        i = index[e]
        step = kick * du_dt[i]
        u[i] = decay[e] * (u[i] - step) + half_decay[e] * step

    @wp.kernel(module="unique")
    def record_probes(index: wp.array(dtype=wp.int32), clock: wp.array(dtype=wp.int32), every: int, c0: s,
                      half_dt: s, drho: wp.array(dtype=s), u: wp.array(dtype=vec), du_dt: wp.array(dtype=vec),
                      p_out: wp.array2d(dtype=s), u_out: wp.array2d(dtype=vec)):
        """Row n / every at step n = clock[0] (after the kick): p = c0^2 δρ^n, u^n = u^{n+1/2} - dt/2 a^n."""
        k = wp.tid()
        n = clock[0]
        if n % every == 0:
            row = n / every
            if row < p_out.shape[0]:
                i = index[k]
                p_out[row, k] = c0 * c0 * drho[i]
                u_out[row, k] = u[i] - half_dt * du_dt[i]

    return dict(mirror_density=mirror_density, mirror_velocity=mirror_velocity, damp_density=damp_density,
                         damp_velocity=damp_velocity, record_probes=record_probes)


_DENSITY = {}
_STORE = {}


def medium_store(scalar, form: int):
    """``wp.func store(i, δρ_i, rho0, c0, linear, drho, inv_rho, pr)``: δρ_i stored with what the step reads of it.

    ``form`` -1: one medium, ``rho0``, ``c0`` the numbers (equations.store_density: 1/ρ_i and
    p_i/ρ_i^2); ``form`` >= 0: several media, ``rho0``, ``c0`` per-particle arrays read at i
    (step_kernels.store_density_media with the interface form's quantities). Cached.
    """
    key = (scalar, int(form))
    if key not in _STORE:
        MULTI = int(form >= 0)
        FORM = int(form)
        MEDIUM = wp.array(dtype=scalar) if MULTI else scalar

        @wp.func
        def store(i: int, d: Any, rho0: MEDIUM, c0: MEDIUM, linear: int, drho: wp.array(dtype=Any),
                  inv_rho: wp.array(dtype=Any), pr: wp.array(dtype=Any)):
            if wp.static(MULTI):
                store_density_media(i, d, rho0[i], c0[i], linear, FORM, drho, inv_rho, pr)
            else:
                store_density(i, d, rho0, c0, linear, drho, inv_rho, pr)

        _STORE[key] = (MEDIUM, store)
    return _STORE[key]


def _density_kernels(dim: int, scalar, form: int) -> tuple:
    """(mirror_density, damp_density) of one medium (``form`` -1) or several (:func:`medium_store`), cached."""
    key = (dim, scalar, int(form))
    if key in _DENSITY:
        return _DENSITY[key]
    s = scalar
    MEDIUM, store = medium_store(scalar, form)

    @wp.kernel(module="unique")
    def mirror_density(ghost0: int, partner: wp.array(dtype=wp.int32), sign: wp.array(dtype=s), rho0: MEDIUM,
                       c0: MEDIUM, linear: int, drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s),
                       pr: wp.array(dtype=s)):
        """δρ_g = sign δρ_m for ghost g = ghost0 + e of partner m, stored with the ghost's ρ0_g, c0_g (m's)."""
        e = wp.tid()
        store(ghost0 + e, sign[e] * drho[partner[e]], rho0, c0, linear, drho, inv_rho, pr)

    @wp.kernel(module="unique")
    def damp_density(index: wp.array(dtype=wp.int32), decay: wp.array(dtype=s), half_decay: wp.array(dtype=s),
                     drho_old: wp.array(dtype=s), rho0: MEDIUM, c0: MEDIUM, linear: int, drho: wp.array(dtype=s),
                     inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
        """δρ^{n+1} = e^{-σ dt} δρ^n + e^{-σ dt/2} dt D on the layer particles (the drift wrote δρ^n + dt D),
        each with its medium's ρ0_i, c0_i."""
        e = wp.tid()
        i = index[e]
        old = drho_old[i]
        store(i, decay[e] * old + half_decay[e] * (drho[i] - old), rho0, c0, linear, drho, inv_rho, pr)

    _DENSITY[key] = (mirror_density, damp_density)
    return _DENSITY[key]


def make_media_kernels(dim: int, scalar, form: int) -> dict:
    """The ghosts' and the graded layer's density kernels with several media, cached by (dim, scalar, form).

    As :func:`make_kernels`' mirror_density and damp_density, but each particle (ghost or
    layer particle) stores δρ with its own ρ0_i and c0_i (per-particle arrays, the ghosts'
    entries their partners', :func:`extend_to_ghosts`) and what the interface form
    ``form`` (step_kernels.INTERFACE_FORMS) reads of it (step_kernels.store_density_media).
    The velocity kernels do not depend on the medium: they are make_kernels'.
    """
    mirror_density, damp_density = _density_kernels(dim, scalar, form)
    return dict(mirror_density=mirror_density, damp_density=damp_density)


_GATHER = {}


def make_probe_kernel(dim: int, scalar, multi: bool):
    """The probes' gather kernel (SPH-interpolated probes, and nearest ones with several media), cached.

    Row n / every at step n = clock[0] (after the kick) of probe a:
    p_a = Σ_k w_ak p_j(k), u_a = Σ_k w_ak (u_j^{n+1/2} - dt/2 a_j^n), j(k) = index[a, k], with
    p_j = c0_j^2 δρ_j of each particle's own medium (``multi``: the per-particle c0 array;
    else c0^2 Σ_k w_ak δρ_j). The pressure is interpolated, not δρ: p is continuous across an
    interface, δρ jumps with 1/c0^2. Nearest: one slot of weight 1 (the particle's own values).
    """
    key = (dim, scalar, bool(multi))
    if key in _GATHER:
        return _GATHER[key]
    s = scalar
    vec = wp.types.vector(dim, s)
    MULTI = int(bool(multi))
    C0 = wp.array(dtype=s) if multi else s  # several media: each particle's c0; one medium: the number

    @wp.kernel(module="unique")
    def gather(index: wp.array2d(dtype=wp.int32), weight: wp.array2d(dtype=s), clock: wp.array(dtype=wp.int32),
               every: int, c0: C0, half_dt: s, drho: wp.array(dtype=s), u: wp.array(dtype=vec),
               du_dt: wp.array(dtype=vec), p_out: wp.array2d(dtype=s), u_out: wp.array2d(dtype=vec)):
        """Row clock[0] / every: p = Σ w c0_j^2 δρ_j (several media) or c0^2 Σ w δρ_j (one medium), and
        u = Σ w u_j^n at each probe."""
        a = wp.tid()
        n = clock[0]
        if n % every == 0:
            row = n / every
            if row < p_out.shape[0]:
                d = s(0.0)  # Σ w c0_j^2 δρ_j (several media) or Σ w δρ_j (one medium)
                v = vec()
                for k in range(index.shape[1]):
                    j = index[a, k]
                    w = weight[a, k]
                    if wp.static(MULTI):
                        c = c0[j]
                        d = d + w * (c * c * drho[j])
                    else:
                        d = d + w * drho[j]
                    v = v + w * (u[j] - half_dt * du_dt[j])
                if wp.static(MULTI):
                    p_out[row, a] = d
                else:
                    p_out[row, a] = c0 * c0 * d
                u_out[row, a] = v

    _GATHER[key] = gather
    return gather


# ---------------------------------------------------------------------------
# The split-field perfectly matched layer (``absorber="pml"``)
# ---------------------------------------------------------------------------


@wp.func
def pair_continuity_split(i: int, j: int, w: Any, u: wp.array(dtype=Any), inv_rho: wp.array(dtype=Any)):
    """Eq. (4)'s summand split by axis: (1/ρ_j) (u_i - u_j) ⊙ w_ij (its components sum to the summand)."""
    return inv_rho[j] * wp.cw_mul(u[i] - u[j], w)


_PML = {}


def make_pml_kernels(structure, linear: bool) -> dict:
    """(density, velocity) kernels of the split-field PML for ``structure``, cached.

    On the layer particles δρ is split into one part per axis, δρ = Σ_a δρ_a,
    each driven by its own part of eq. (4) and damped at the axis's rate σ_a:
    ∂δρ_a/∂t = -σ_a δρ_a + ρ Σ_j (1/ρ_j) (u_i - u_j)_a w_ij,a; and each velocity
    component by its own, ∂u_a/∂t = -σ_a u_a + a_a (Berenger's split PML). A
    wave's dependence along the layer is then not damped, only its progress
    into it: the layer is matched at every angle in the continuum. The damping
    is integrated over each half step as in the graded layer.
    """
    key = (structure.key, bool(linear))
    if key in _PML:
        return _PML[key]
    s = structure.scalar
    vec = wp.types.vector(structure.dim, s)
    pml_density = _pml_density(structure, linear, -1)

    @wp.kernel(module="unique")
    def pml_velocity(index: wp.array(dtype=wp.int32), decay: wp.array(dtype=vec), half_decay: wp.array(dtype=vec),
                     kick: s, u: wp.array(dtype=vec), du_dt: wp.array(dtype=vec)):
        """u_a = e^{-σ_a τ} u_old,a + e^{-σ_a τ/2} τ a_a over a kick of length τ (the kick wrote u_old + τ a)."""
        e = wp.tid()
        i = index[e]
        step = kick * du_dt[i]
        u[i] = wp.cw_mul(decay[e], u[i] - step) + wp.cw_mul(half_decay[e], step)

    _PML[key] = dict(pml_density=pml_density, pml_velocity=pml_velocity)
    return _PML[key]


@wp.func
def pair_continuity_split_volume(i: int, j: int, w: Any, u: wp.array(dtype=Any), unused: wp.array(dtype=Any)):
    """The colagrossi / hu_adams continuity summand split by axis: (u_i - u_j) ⊙ V_j ∇_i W_ij."""
    return wp.cw_mul(u[i] - u[j], w)


@wp.func
def pair_continuity_split_riemann(i: int, j: int, w: Any, u: wp.array(dtype=Any), z: wp.array(dtype=Any)):
    """The riemann continuity summand split by axis: 2 Z_j/(Z_i + Z_j) (u_i - u_j) ⊙ V_j ∇_i W_ij."""
    zi = z[i]
    zj = z[j]
    return (zj + zj) / (zi + zj) * wp.cw_mul(u[i] - u[j], w)


_PML_DENSITY = {}


def make_pml_media_kernels(structure, linear: bool, form: int) -> dict:
    """The split-field PML's density kernel with several media (``form`` of step_kernels.INTERFACE_FORMS), cached.

    As :func:`make_pml_kernels`' pml_density, with the interface form's continuity summand
    split by axis (paper: (ρ0_j/ρ_j) (u_i - u_j) ⊙ V_j ∇W; colagrossi, hu_adams: (u_i - u_j) ⊙
    V_j ∇W; riemann: 2 Z_j/(Z_i + Z_j) (u_i - u_j) ⊙ V_j ∇W), the parts summing to the drift's
    rate; ∂δρ_a/∂t = -σ_a δρ_a + ρ_i R_a with the particle's own ρ0_i (ρ_i = ρ0_i + δρ_i, or ρ0_i
    linear), and δρ = Σ_a δρ_a stored with its own ρ0_i, c0_i. ``of_j``: what the summand reads
    of j (1/ρ as stored for paper, Z for riemann; colagrossi and hu_adams read nothing of j but u,
    and their kernel takes no such array). The velocity kernel is
    make_pml_kernels' (it does not depend on the medium).
    """
    return dict(pml_density=_pml_density(structure, linear, form))


def _pml_density(structure, linear: bool, form: int):
    """The split-field PML's density kernel of one medium (``form`` -1: ρ0, c0 the numbers, the
    continuity summand eq. (4)'s) or several (``form`` >= 0: per-particle arrays, the interface
    form's summand), cached."""
    key = (structure.key, bool(linear), int(form))
    if key in _PML_DENSITY:
        return _PML_DENSITY[key]
    Arrays = structure.arrays_type
    s = structure.scalar
    vec = wp.types.vector(structure.dim, s)
    MULTI = int(form >= 0)
    summand = pair_continuity_split
    if MULTI:
        summand = {PAPER: pair_continuity_split, RIEMANN: pair_continuity_split_riemann}.get(
            int(form), pair_continuity_split_volume)
    LS = structure.loop(summand)
    LIN = int(bool(linear))
    D = structure.dim
    MEDIUM, store = medium_store(s, form)

    @wp.func
    def pml_update(e: int, nb: Arrays, index: wp.array(dtype=wp.int32), decay: wp.array(dtype=vec),
                   half_decay: wp.array(dtype=vec), drho_old: wp.array(dtype=s), of_j: wp.array(dtype=s),
                   u: wp.array(dtype=vec), rho0: MEDIUM, c0: MEDIUM, dt: s, split: wp.array(dtype=vec),
                   drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
        """δρ_a^{n+1} = e^{-σ_a dt} δρ_a^n + e^{-σ_a dt/2} dt ρ_i R_a on layer particle e; δρ = Σ_a δρ_a.

        ``of_j``: what the summand reads of j (1/ρ as stored for eq. (4) and paper, Z for riemann)."""
        i = index[e]
        r = LS(i, nb, u, of_j, vec())
        if wp.static(MULTI):
            r0 = rho0[i]
        else:
            r0 = rho0
        rho_i = r0 + drho_old[i]
        if wp.static(LIN):
            rho_i = r0
        new = wp.cw_mul(decay[e], split[e]) + (dt * rho_i) * wp.cw_mul(half_decay[e], r)
        split[e] = new
        total = s(0.0)
        for c in range(wp.static(D)):
            total += new[c]
        store(i, total, rho0, c0, LIN, drho, inv_rho, pr)

    if MULTI and summand is pair_continuity_split_volume:  # colagrossi, hu_adams: nothing of j but u
        @wp.kernel(module="unique")
        def pml_density(nb: Arrays, index: wp.array(dtype=wp.int32), decay: wp.array(dtype=vec),
                        half_decay: wp.array(dtype=vec), drho_old: wp.array(dtype=s), u: wp.array(dtype=vec),
                        rho0: MEDIUM, c0: MEDIUM, dt: s, split: wp.array(dtype=vec), drho: wp.array(dtype=s),
                        inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
            """pml_update with the volume forms' summand (its unused slot given δρ^n)."""
            pml_update(wp.tid(), nb, index, decay, half_decay, drho_old, drho_old, u, rho0, c0, dt, split, drho,
                       inv_rho, pr)
    else:
        @wp.kernel(module="unique")
        def pml_density(nb: Arrays, index: wp.array(dtype=wp.int32), decay: wp.array(dtype=vec),
                        half_decay: wp.array(dtype=vec), drho_old: wp.array(dtype=s), of_j: wp.array(dtype=s),
                        u: wp.array(dtype=vec), rho0: MEDIUM, c0: MEDIUM, dt: s, split: wp.array(dtype=vec),
                        drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
            """pml_update, ``of_j`` 1/ρ as stored (one medium, paper) or Z (riemann)."""
            pml_update(wp.tid(), nb, index, decay, half_decay, drho_old, of_j, u, rho0, c0, dt, split, drho,
                       inv_rho, pr)

    _PML_DENSITY[key] = pml_density
    return pml_density
