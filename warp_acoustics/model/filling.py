"""Filling a shaped domain with particles, and its curved walls as interpolated ghost particles.

**Filling** (:func:`fill`). The square (cubic) lattice x = origin + dx k, k ∈ Z^d, is split by the
domain's signed distance sd (model/shapes.py; negative in the fluid) and a kernel support
``radius`` = support h:

* fluid particles: sd(x) <= tol (tol = 1e-7 radius, so that a particle on the surface is fluid,
  as the box's mirror walls keep it), volume dx^d;
* wall ghosts: tol < sd(x) < radius, the lattice points outside the fluid within one support of
  the surface, less those farther than one support from every fluid particle (they would take no
  part). Every lattice point within one support of a fluid particle is therefore fluid or ghost:
  no fluid particle sees a gap in its support, at corners included.

Each ghost g has its closest surface point c_g, its outward normal n_g and a mirror point x_m
inside the fluid with an isometry L_g (x_m - c_g = L_g (x_g - c_g)), Marrone et al. (2011):

* on a face: x_m = x_g - 2 sd(x_g) n_g, L_g = I - 2 n_g n_g^T (the reflection in the local tangent);
* at a convex corner (c_g one of the domain's ``corners``, where no tangent plane is defined; on a
  face's normal line through the corner the face's rule, which gives the same point, where that
  point is in the fluid):
  the point reflection x_m = 2 c_g - x_g, L_g = -I, exact for a right angle (it is the two walls'
  mirrors in turn); where the corner is sharper than a right angle and 2 c_g - x_g falls outside
  the fluid, x_m = c_g + |x_g - c_g| b_c on the corner's interior bisector b_c, L_g = -I kept;
* near a sharp corner a face ghost's mirror may leave the fluid (the fluid there is thinner than
  sd(x_g)): x_m is then the deepest point (most negative sd) of the chord from c_g to the mirror,
  sampled at 64 points, L_g kept: inside the fluid, and no farther from c_g than x_g is.

* on an edge or a vertex of a 3D mesh (the domain's ``kinks``: the normals n_f of the faces meeting at
  c_g), where the ghost lies beyond two or more of them ((x_g - c_g) · n_f > 0): L_g = I - 2 P_g with
  P_g the projector onto the span of those normals, x_m = c_g + L_g (x_g - c_g): on a right-angled edge the two faces' mirrors in turn, at a
  vertex of three the point reflection (the 2D corner's rule, in the normals' span);

Every step above is the same for d = 2 and d = 3: the lattice, the split by sd, the mirror in the
local tangent line (2D) or plane (3D). Re-entrant corners need no rule of their own: a ghost there is nearer one face than the other,
and its mirror in that face lies in the fluid. A ghost whose mirror point is not in the fluid
(a domain thinner than a support) is refused (ConfigError naming ``dx``).

**Walls as data** (:func:`ghost_wall`). A ghost's state is a linear combination of fluid states,
stored as a CSR A (G x N: rows of (fluid index, weight)), a sign s_g and a map T_g:

    δρ_g = s_g Σ_j A_gj δρ_j,     u_g = T_g Σ_j A_gj u_j

with, for the wall kinds (det L = -1 on a face, +1 at a 2D corner),

    rigid   (u·n = 0):  s_g = 1,         T_g = L_g        (normal component of u odd, p even)
    release (p = 0):    s_g = det L_g,   T_g = det L_g L_g (p odd, tangential u odd, normal u even)

which on a box is the product of the mirror walls' signs (solver/reference.py wall_images), at
edges and corners too. Two ways to fill A:

* ``model="mirror"`` (Marrone 2011): A_g· interpolates at the mirror point x_m by first-order
  moving least squares over the fluid neighbours j of x_m (|x_j - x_m| < radius), W_j = V_j W(|x_m - x_j|, h):
      A_gj = e_0^T M^{-1} P_j W_j,  P_j = (1, x_j - x_m),  M = Σ_j W_j P_j P_j^T,
  exact for every linear field; where M is singular (fewer than d + 1 neighbours off a line),
  the zeroth-order Shepard weights W_j / Σ_k W_k. Where x_m is a fluid particle (within 1e-9 dx),
  A_g· is that particle alone with weight 1: on a straight wall on or half-way between lattice
  lines the model is exactly the box's mirror wall. ``order=2`` (:func:`ghost_wall`): the quadratic basis
  P_j = (1, x_j - x_m, the d (d + 1) / 2 products (x_j - x_m)_a (x_j - x_m)_b), exact for every quadratic field;
  where its M is singular, the first-order weights.
* **Release ghosts at the wall** (``near``, the mirror model): a release ghost closer than ``near`` dx to the
  surface may have its mirror point about one spacing beyond the last fluid row (a straight wall just beyond a
  lattice line), where the MLS extrapolates with large weights. Such a ghost whose row has Σ_j |A_gj| >
  ``NEAR_GAIN`` (the extrapolation's gain) on a face instead interpolates at x' = c_g - a dx n_g
  (a = ``NEAR_DEPTH``) and takes the odd parts through the wall's zero, the normal velocity even (p = 0 on the
  wall makes ∂u_n/∂n = 0 there):
      s_g = -q,   T_g = n_g n_g^T - q (I - n_g n_g^T),   q = sd(x_g) / (a dx)
  (exact for p and tangential u linear along the normal); at a corner or an edge, where every component is odd
  across some face, s_g = 0 and T_g = 0.
* ``model="dummy"`` (Adami et al. 2012): the fluid state extrapolated to the ghost's own position
  by Shepard weights A_gj = W_j / Σ_k W_k over the fluid within one support of x_g (zeroth order),
  with the same s_g and T_g.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.physics.kernels import SmoothingKernel, get_kernel
from warp_acoustics.validation import choice, positive

WALL_KINDS = ("rigid", "release")
MODELS = ("mirror", "dummy")
NEAR_DEPTH = 0.5        # a in x' = c_g - a dx n_g, the point a release ghost at the wall interpolates at
NEAR_RELEASE = 0.1      # release ghosts closer than this fraction of dx ... (ghost_wall)
NEAR_GAIN = 2.5         # ... whose MLS row's sum of |weights| exceeds this take the wall's values


@dataclass
class Filling:
    """Fluid particles and wall ghosts of a domain (module doc). Positions m, volumes m^d.

    Attributes: ``x`` (N, d), ``volume`` (N,), ``ghost_x`` (G, d), ``ghost_volume`` (G,),
    ``ghost_sd`` (G,) their distance to the surface, ``closest`` (G, d), ``normal`` (G, d) outward,
    ``mirror`` (G, d) the mirror points, ``maps`` (G, d, d) L_g, ``at_corner`` (G,) bool,
    ``dx``, ``radius``, ``domain``.
    """

    x: np.ndarray
    volume: np.ndarray
    ghost_x: np.ndarray
    ghost_volume: np.ndarray
    ghost_sd: np.ndarray
    closest: np.ndarray
    normal: np.ndarray
    mirror: np.ndarray
    maps: np.ndarray
    at_corner: np.ndarray
    dx: float
    radius: float
    domain: object


def lattice(lo, hi, dx, origin=None) -> np.ndarray:
    """The lattice points origin + dx k inside the box [lo, hi] (m), (M, d), x fastest."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    d = lo.size
    origin = np.zeros(d) if origin is None else np.asarray(origin, dtype=np.float64).reshape(d)
    axes = [origin[a] + dx * np.arange(np.floor((lo[a] - origin[a]) / dx), np.ceil((hi[a] - origin[a]) / dx) + 1)
            for a in range(d)]
    grids = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.transpose(tuple(range(d))[::-1]).reshape(-1) for g in grids], axis=-1)


def fill(domain, dx, radius, origin=None) -> Filling:
    """The fluid particles and wall ghosts of ``domain`` on the lattice of spacing ``dx`` (m), ghosts within
    ``radius`` (m, the kernel support) of the surface; ``origin`` (d,) a lattice point (default 0)."""
    dx = positive("dx", dx)
    radius = positive("radius", radius)
    domain.check_thickness(radius, "dx")
    d = domain.dim
    lo, hi = domain.bounds()
    pts = lattice(np.asarray(lo) - radius - dx, np.asarray(hi) + radius + dx, dx, origin)
    sd = domain.signed_distance_within(pts, radius)
    tol = 1e-7 * radius
    fluid = sd <= tol
    if not np.any(fluid):
        raise ConfigError("dx", f"no lattice point of spacing {dx:g} m lies in the domain; refine dx")
    ghost = (sd > tol) & (sd < radius)
    if np.any(ghost):                      # only those within one support of a fluid particle take part
        from scipy.spatial import cKDTree

        dist, _ = cKDTree(pts[fluid]).query(pts[ghost], distance_upper_bound=radius)
        sel = np.nonzero(ghost)[0]
        ghost[sel[~(dist < radius)]] = False
    gx, gsd = pts[ghost], sd[ghost]
    c = domain.closest_point(gx)
    n = domain.normal(gx)
    g = gx.shape[0]
    mirror = gx - 2.0 * gsd[:, None] * n
    maps = np.eye(d)[None, :, :] - 2.0 * n[:, :, None] * n[:, None, :]
    at_corner = np.zeros(g, dtype=bool)
    cpos, cbis, cnrm = domain.corners()
    if cpos.shape[0]:
        dist = np.sqrt(np.sum((c[:, None, :] - cpos[None, :, :]) ** 2, axis=2))
        k = np.argmin(dist, axis=1)
        near = dist[np.arange(g), k] < 1e-9 * domain.scale()
        on_face_line = np.any(np.sum(n[:, None, :] * cnrm[k], axis=2) > 1.0 - 1e-12, axis=1)
        v = cpos[k[near]]
        xm = 2.0 * v - gx[near]
        out = domain.signed_distance(xm) > tol
        r = np.sqrt(np.sum((gx[near] - v) ** 2, axis=1))
        xm[out] = v[out] + r[out, None] * cbis[k[near]][out]
        at_corner = near.copy()
        at_corner[near] = out | ~on_face_line[near]    # on a face's normal line: that face's mirror, if inside
        mirror[near] = xm
        maps[at_corner] = -np.eye(d)
    kinks = getattr(domain, "kinks", None)
    if kinks is not None and g:
        edge = _mirror_through_kinks(kinks(c), gx, c, n, mirror, maps)
        at_corner |= edge
    out = domain.signed_distance(mirror) > tol if g else np.zeros(0, dtype=bool)
    if np.any(out):                       # near a sharp corner: the deepest point of the chord c_g -> x_m
        s = np.linspace(0.0, 1.0, 65)[1:]
        cand = c[out][:, None, :] + s[None, :, None] * (mirror[out] - c[out])[:, None, :]
        depth = domain.signed_distance(cand.reshape(-1, d)).reshape(cand.shape[:2])
        best = np.argmin(depth, axis=1)
        mirror[out] = cand[np.arange(best.size), best]
    bad = domain.signed_distance(mirror) > tol if g else np.zeros(0, dtype=bool)
    if np.any(bad):
        k = int(np.nonzero(bad)[0][0])
        raise ConfigError("dx", f"the wall ghost at {gx[k].tolist()} has its mirror point {mirror[k].tolist()} outside "
                          f"the fluid: the domain is thinner than a kernel support ({radius:.4g} m) there; refine dx")
    x = pts[fluid]
    return Filling(x=x, volume=np.full(x.shape[0], dx**d), ghost_x=gx, ghost_volume=np.full(g, dx**d), ghost_sd=gsd,
                   closest=c, normal=n, mirror=mirror, maps=maps, at_corner=at_corner, dx=dx, radius=radius,
                   domain=domain)


def _mirror_through_kinks(normals, gx, c, n, mirror, maps) -> np.ndarray:
    """Ghosts whose closest point c lies on an edge or a vertex: ``normals`` (G, K, d) the outward normals of the
    distinct faces meeting at c, NaN-padded. The faces the ghost lies beyond, (x_g - c) · n_f > 0, are those whose
    mirrors take part; where two or more do, L_g = I - 2 P_g, P_g the projector onto the span of their normals
    (a right-angled edge's two mirrors in turn; -I at a vertex whose normals span R^d, as at a 2D corner), and
    x_m = c + L_g (x_g - c). ``mirror`` and ``maps`` are updated in place; returns the (G,) mask of those ghosts."""
    valid = ~np.isnan(normals[:, :, 0])
    nz = np.where(valid[:, :, None], normals, 0.0)
    v = gx - c
    r = np.sqrt(np.sum(v * v, axis=1))
    beyond = valid & (np.sum(v[:, None, :] * nz, axis=2) > 1e-9 * r[:, None])
    edge = beyond.sum(axis=1) > 1
    d = gx.shape[1]
    for k in np.nonzero(edge)[0]:
        u, sv, _ = np.linalg.svd(nz[k][beyond[k]].T, full_matrices=False)
        basis = u[:, sv > 1e-6]
        maps[k] = np.eye(d) - 2.0 * basis @ basis.T
        mirror[k] = c[k] + maps[k] @ (gx[k] - c[k])
    return edge


# ---- interpolation -------------------------------------------------------------------------------

def _neighbours(points, x, radius):
    from scipy.spatial import cKDTree

    tree = cKDTree(x)
    lists = tree.query_ball_point(points, radius * (1.0 - 1e-12))
    counts = np.array([len(a) for a in lists], dtype=np.int64)
    idx = np.concatenate([np.sort(np.asarray(a, dtype=np.int64)) for a in lists]) if counts.sum() else \
        np.zeros(0, dtype=np.int64)
    return counts, idx


def interpolation_weights(points, x, volume, kernel, h, order=1, snap=None):
    """Weights that interpolate a field known on particles ``x`` (N, d) with ``volume`` at ``points`` (P, d).

    ``order`` 1: first-order MLS (module doc; Shepard where the moments are singular), 0: Shepard, 2: quadratic
    MLS (first order where its moments are singular).
    ``snap`` (m): a point within it of a particle takes that particle alone (weight 1).

    Returns:
        (indptr (P + 1,), indices, weights): a CSR whose row p gives Σ_j w_pj f_j ≈ f(points_p);
        every row sums to 1. ConfigError naming ``dx`` if a point has no particle within support h.
    """
    kern = kernel if isinstance(kernel, SmoothingKernel) else get_kernel(kernel)
    h = positive("h", h)
    points = np.asarray(points, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    p, d = points.shape
    radius = kern.radius(h)
    counts, idx = _neighbours(points, x, radius)
    if np.any(counts == 0):
        k = int(np.nonzero(counts == 0)[0][0])
        raise ConfigError("dx", f"the point {points[k].tolist()} has no fluid particle within the kernel support "
                          f"({radius:.4g} m); refine dx")
    row = np.repeat(np.arange(p), counts)
    rel = x[idx] - points[row]
    r = np.sqrt(np.sum(rel * rel, axis=1))
    wk = np.asarray(volume, dtype=np.float64)[idx] * kern.w(r, h, dim=d)
    shep = wk / np.bincount(row, weights=wk, minlength=p)[row]
    w = shep
    if order >= 1:
        basis = np.concatenate([np.ones((row.size, 1)), rel / h], axis=1)           # scaled for conditioning
        m = np.zeros((p, d + 1, d + 1))
        for a in range(d + 1):
            for b in range(d + 1):
                m[:, a, b] = np.bincount(row, weights=wk * basis[:, a] * basis[:, b], minlength=p)
        scale = np.max(np.abs(m), axis=(1, 2))
        ok = np.abs(np.linalg.det(m)) > 1e-8 * scale ** (d + 1)
        e0 = np.zeros((p, d + 1))
        e0[:, 0] = 1.0
        coef = np.zeros((p, d + 1))
        coef[ok] = np.linalg.solve(m[ok], e0[ok][:, :, None])[:, :, 0]
        mls = np.sum(coef[row] * basis, axis=1) * wk
        w = np.where(ok[row], mls, shep)
    if order == 2:
        quad = [rel[:, a] * rel[:, b] / h**2 for a in range(d) for b in range(a, d)]
        basis = np.concatenate([basis, np.stack(quad, axis=1)], axis=1)
        nb = basis.shape[1]
        m = np.zeros((p, nb, nb))
        for a in range(nb):
            for b in range(a, nb):
                m[:, a, b] = m[:, b, a] = np.bincount(row, weights=wk * basis[:, a] * basis[:, b], minlength=p)
        scale = np.max(np.abs(m), axis=(1, 2))
        ok2 = np.abs(np.linalg.det(m)) > 1e-10 * scale ** nb
        e0 = np.zeros((p, nb))
        e0[:, 0] = 1.0
        coef = np.zeros((p, nb))
        coef[ok2] = np.linalg.solve(m[ok2], e0[ok2][:, :, None])[:, :, 0]
        w = np.where(ok2[row], np.sum(coef[row] * basis, axis=1) * wk, w)
    if snap is not None:
        near = r < snap
        hit = np.bincount(row, weights=near.astype(float), minlength=p) > 0
        w = np.where(hit[row], near.astype(float), w)
        keep = ~hit[row] | near
        row, idx, w = row[keep], idx[keep], w[keep]
        counts = np.bincount(row, minlength=p)
    indptr = np.concatenate([[0], np.cumsum(counts)])
    return indptr, idx, w


@dataclass
class GhostWall:
    """A wall as interpolated ghosts (module doc): what a solver needs to refresh its ghosts from its fluid.

    Attributes: ``x`` (G, d) ghost positions m, ``volume`` (G,) m^d, ``indptr`` (G + 1,), ``indices``,
    ``weights`` the CSR A over the fluid particles, ``drho_sign`` (G,) s_g, ``u_map`` (G, d, d) T_g,
    ``normal`` (G, d), ``mirror`` (G, d) the points interpolated at, ``kind``, ``model``; ``drive``: None, or an
    incident wave's share of the ghosts (model/incidence.GhostDrive: the scattered-field formulation).
    """

    x: np.ndarray
    volume: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    weights: np.ndarray
    drho_sign: np.ndarray
    u_map: np.ndarray
    normal: np.ndarray
    mirror: np.ndarray
    kind: str
    model: str
    drive: object = None

    @property
    def n_fluid(self) -> int:
        return int(self.indices.max()) + 1 if self.indices.size else 0

    def matrix(self, n_fluid: int):
        """A as a scipy.sparse CSR matrix (G x n_fluid)."""
        from scipy.sparse import csr_matrix

        return csr_matrix((self.weights, self.indices, self.indptr), shape=(self.x.shape[0], n_fluid))

    def scalar(self, a, values) -> np.ndarray:
        """δρ_g = s_g (A values)_g for a fluid field ``values`` (N,); ``a`` the matrix of :meth:`matrix`."""
        return self.drho_sign * (a @ values)

    def vector(self, a, values) -> np.ndarray:
        """u_g = T_g (A values)_g for a fluid field ``values`` (N, d)."""
        return np.einsum("gab,gb->ga", self.u_map, a @ values)


def ghost_wall(filling: Filling, kind: str, kernel, h, model: str = "mirror", order: int = 1,
               near: float = NEAR_RELEASE) -> GhostWall:
    """The wall of ``filling`` as interpolated ghosts of ``kind`` rigid or release, with the run's ``kernel`` and
    ``h`` (m), ``model`` mirror (Marrone 2011) or dummy (Adami 2012); the mirror model's MLS ``order`` 1 or 2: see
    the module doc. ``near`` (a fraction of dx, in [0, 1)): release ghosts of the mirror model closer than
    ``near`` dx to the surface take the wall's own values (module doc, "Release ghosts at the wall"); 0: none."""
    choice("kind", kind, WALL_KINDS)
    choice("model", model, MODELS)
    if order not in (1, 2) or (order == 2 and model != "mirror"):
        raise ConfigError("order", f"the mirror model's MLS order is 1 or 2 (the dummy model's is 0), got {order!r}")
    if not 0.0 <= near < 1.0:
        raise ConfigError("near", f"the release wall's near-ghost distance is a fraction of dx in [0, 1), got {near!r}")
    at_wall = np.zeros(filling.ghost_x.shape[0], dtype=bool)
    if model == "mirror":
        at, snap = filling.mirror, 1e-9 * filling.dx
    else:
        at, order, snap = filling.ghost_x, 0, None
    indptr, indices, weights = interpolation_weights(at, filling.x, filling.volume, kernel, h, order=order, snap=snap)
    if model == "mirror" and kind == "release" and near > 0.0:
        gain = np.add.reduceat(np.abs(weights), indptr[:-1]) if weights.size else np.zeros(0)
        at_wall = (filling.ghost_sd < near * filling.dx) & (gain > NEAR_GAIN)
    if np.any(at_wall):                   # release ghosts at the wall: interpolated at x' on a face (module doc)
        at = at.copy()
        deep = filling.closest - NEAR_DEPTH * filling.dx * filling.normal
        face = at_wall & ~filling.at_corner
        face[face] = filling.domain.signed_distance(deep[face]) <= 1e-7 * filling.radius
        at[face] = deep[face]
        indptr, indices, weights = interpolation_weights(at, filling.x, filling.volume, kernel, h, order=order,
                                                         snap=snap)
    det = np.linalg.det(filling.maps) if filling.maps.shape[0] else np.zeros(0)
    det = np.rint(det)
    if kind == "rigid":
        sign, umap = np.ones(det.size), filling.maps.copy()
    else:
        sign, umap = det, det[:, None, None] * filling.maps
        if np.any(at_wall):       # the odd parts through the wall's zero, the normal u even (module doc)
            sign[at_wall] = 0.0
            umap[at_wall] = 0.0
            q = filling.ghost_sd[face] / (NEAR_DEPTH * filling.dx)
            nn = filling.normal[face][:, :, None] * filling.normal[face][:, None, :]
            sign[face] = -q
            umap[face] = nn - q[:, None, None] * (np.eye(filling.x.shape[1])[None] - nn)
    return GhostWall(x=filling.ghost_x.copy(), volume=filling.ghost_volume.copy(), indptr=indptr, indices=indices,
                     weights=weights, drho_sign=sign, u_map=umap, normal=filling.normal.copy(),
                     mirror=at.copy(), kind=kind, model=model)
