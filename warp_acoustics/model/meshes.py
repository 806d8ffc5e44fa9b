"""A 3D fluid domain bounded by a closed triangle mesh: the model/shapes.py questions answered exactly.

The mesh (vertices (V, 3) m, faces (F, 3) vertex indices) is read by trimesh (STL, OBJ, PLY) and must
be closed: watertight (every edge shared by exactly two faces) with a consistent winding, enclosing a
positive volume (a mesh wound inwards is turned outwards). An open or inconsistent mesh, an unreadable
file, and (``check_thickness``) a domain thinner than a kernel support are refused in one line naming
the file.

* **distance**: d(x) = min_t |x - c_t(x)|, c_t the closest point of triangle t (Ericson, Real-Time
  Collision Detection, 5.1.5: the Voronoi regions of the vertices, edges and face). Candidate triangles
  are pruned by a k-d tree over the triangles' centroids g_t with radii ρ_t = max |v - g_t|:
  |x - c_t| >= |x - g_t| - ρ_t and min_t |x - g_t| >= d(x), so only the triangles with
  |x - g_t| <= min_s |x - g_s| + max ρ can be nearest;
* **sign**: x is inside where a ray from x along +z crosses the surface an odd number of times; the ray
  starts at x + ε (√2, √3, 0), ε = 1e-9 of the mesh size, so that it misses every edge and vertex of a
  mesh whose vertices lie on a lattice (the answer changes only within ε of the surface, where
  |sd| <= ε). Triangles are binned by their xy bounding boxes on a grid of about 2 F cells;
* ``signed_distance_within(x, band)``: the exact sd where |sd| < band, elsewhere ±inf (the sign
  exact): what filling.fill asks of a whole lattice;
* ``kinks(c)``: the outward normals of the distinct faces (normals more than CORNER_ANGLE_DEG apart)
  within 1e-9 of the mesh size of each surface point c: one on a face, two on an edge, three or more
  at a vertex.
"""

from __future__ import annotations

import math
import os

import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.model.shapes import CORNER_ANGLE_DEG, Domain, _points

#: below this many triangles every query tests every triangle (no k-d tree)
BRUTE_FACES = 64
#: query points per vectorised block
BLOCK = 1 << 16


def closest_on_triangles(p, a, b, c) -> np.ndarray:
    """The closest points (N, 3) of triangles (a, b, c) (each (N, 3), m) to points p (N, 3): Ericson's regions."""
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = np.einsum("ij,ij->i", ab, ap), np.einsum("ij,ij->i", ac, ap)
    bp = p - b
    d3, d4 = np.einsum("ij,ij->i", ab, bp), np.einsum("ij,ij->i", ac, bp)
    cp = p - c
    d5, d6 = np.einsum("ij,ij->i", ab, cp), np.einsum("ij,ij->i", ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    den = va + vb + vc
    den = np.where(den == 0.0, 1.0, den)
    v, w = vb / den, vc / den
    out = a + ab * v[:, None] + ac * w[:, None]                       # the face
    with np.errstate(divide="ignore", invalid="ignore"):
        # edges (bc first, so that the vertex and ab/ac regions below overwrite it where they apply)
        m = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        out = np.where(m[:, None], b + (c - b) * t[:, None], out)
        m = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
        t = d2 / (d2 - d6)
        out = np.where(m[:, None], a + ac * t[:, None], out)
        m = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
        t = d1 / (d1 - d3)
        out = np.where(m[:, None], a + ab * t[:, None], out)
    out = np.where(((d6 >= 0) & (d5 <= d6))[:, None], c, out)       # vertices
    out = np.where(((d3 >= 0) & (d4 <= d3))[:, None], b, out)
    out = np.where(((d1 <= 0) & (d2 <= 0))[:, None], a, out)
    return out


def _group_rows(counts):
    """(row, position in row) of a CSR with ``counts`` entries per row."""
    row = np.repeat(np.arange(counts.size), counts)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    return row, np.arange(row.size) - start[row]


class MeshDomain(Domain):
    """The fluid inside a closed triangle mesh (module doc). ``vertices`` (V, 3) m, ``faces`` (F, 3) int."""

    dim = 3

    def __init__(self, vertices, faces, name: str = "mesh"):
        import trimesh

        self.name = name
        v = np.asarray(vertices, dtype=np.float64)
        f = np.asarray(faces, dtype=np.int64)
        if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3 or f.shape[0] < 4 \
                or not np.all(np.isfinite(v)):
            raise ConfigError(name, "must be a triangle mesh of at least four faces with finite vertices (m)")
        tm = trimesh.Trimesh(v, f, process=True)
        if not tm.is_watertight:
            raise ConfigError(name, "is not a closed mesh (some edge is not shared by exactly two faces): "
                              "a room's surface must be watertight")
        if not tm.is_winding_consistent:
            raise ConfigError(name, "has faces wound inconsistently: a closed surface needs one orientation")
        if tm.volume < 0:
            tm.invert()
        if not tm.volume > 0:
            raise ConfigError(name, "encloses no volume")
        self.vertices = np.asarray(tm.vertices, dtype=np.float64)
        self.faces = np.asarray(tm.faces, dtype=np.int64)
        self.volume = float(tm.volume)
        tri = self.vertices[self.faces]                                  # (F, 3, 3)
        self._a, self._b, self._c = tri[:, 0], tri[:, 1], tri[:, 2]
        nrm = np.cross(self._b - self._a, self._c - self._a)
        self.face_normals = nrm / np.linalg.norm(nrm, axis=1)[:, None]
        self._centroid = tri.mean(axis=1)
        self._rho = np.max(np.linalg.norm(tri - self._centroid[:, None, :], axis=2), axis=1)
        self._rho_max = float(self._rho.max())
        self._lo, self._hi = self.vertices.min(axis=0), self.vertices.max(axis=0)
        self.tol = 1e-12 * self.scale()
        self._eps = 1e-9 * self.scale()
        self._tree = None
        if self.faces.shape[0] > BRUTE_FACES:
            from scipy.spatial import cKDTree

            self._tree = cKDTree(self._centroid)
        self._bin_faces()

    @classmethod
    def from_file(cls, path, name: str = None):
        """The mesh in ``path`` (STL, OBJ, PLY, m); ConfigError naming the file where it is unreadable or open."""
        import trimesh

        label = name or os.fspath(path)
        if not os.path.isfile(path):
            raise ConfigError(label, "no such mesh file")
        try:
            tm = trimesh.load(path, force="mesh", process=False)
        except Exception as e:  # noqa: BLE001  (trimesh raises many kinds on a bad file)
            raise ConfigError(label, f"is not a readable triangle mesh (STL, OBJ, PLY): {type(e).__name__}: "
                              f"{str(e).splitlines()[0] if str(e) else ''}") from None
        faces = getattr(tm, "faces", None)
        if faces is None or len(faces) == 0:
            raise ConfigError(label, "is not a readable triangle mesh (STL, OBJ, PLY): it holds no triangles")
        return cls(tm.vertices, faces, label)

    # ---- geometry -----------------------------------------------------------------------------------------------

    def bounds(self):
        return self._lo.copy(), self._hi.copy()

    def _candidates(self, x, reach):
        """(row, tri) pairs: for each point of x the triangles that can lie within ``reach`` (N,) or be nearest."""
        n, f = x.shape[0], self.faces.shape[0]
        if self._tree is None:
            row = np.repeat(np.arange(n), f)
            return row, np.tile(np.arange(f), n)
        d0, _ = self._tree.query(x)
        r = np.minimum(d0, reach) + self._rho_max
        lists = self._tree.query_ball_point(x, r, return_sorted=False)
        counts = np.fromiter((len(a) for a in lists), dtype=np.int64, count=n)
        tri = np.fromiter((i for a in lists for i in a), dtype=np.int64, count=int(counts.sum()))
        return np.repeat(np.arange(n), counts), tri

    def _nearest(self, x, band=np.inf):
        """(distance (N,), closest point (N, 3), triangle (N,)) for points x; inf and -1 beyond ``band``."""
        n = x.shape[0]
        dist = np.full(n, np.inf)
        cp = np.full((n, 3), np.nan)
        tri_of = np.full(n, -1, dtype=np.int64)
        step = max(1, (BLOCK // 4) if self._tree is not None else BLOCK // self.faces.shape[0])
        for s in range(0, n, step):
            xs = x[s:s + step]
            if self._tree is not None and np.isfinite(band):
                d0, _ = self._tree.query(xs)
                live = np.nonzero(d0 - self._rho_max < band)[0]
            else:
                live = np.arange(xs.shape[0])
            if live.size == 0:
                continue
            xl = xs[live]
            row, tri = self._candidates(xl, np.full(live.size, np.inf))
            p = xl[row]
            q = closest_on_triangles(p, self._a[tri], self._b[tri], self._c[tri])
            dd = np.sqrt(np.sum((q - p) ** 2, axis=1))
            start = np.concatenate([[0], np.nonzero(row[1:] != row[:-1])[0] + 1])   # rows come grouped
            gmin = np.minimum.reduceat(dd, start)
            rows = row[start]
            hit = np.nonzero(dd <= np.repeat(gmin, np.diff(np.append(start, row.size))))[0]
            _, first = np.unique(row[hit], return_index=True)
            first = hit[first]
            k = s + live[rows]
            dist[k], cp[k], tri_of[k] = dd[first], q[first], tri[first]
        far = dist >= band
        dist[far], tri_of[far] = np.inf, -1
        return dist, cp, tri_of

    def _bin_faces(self):
        lo, hi = self._lo[:2], self._hi[:2]
        span = np.maximum(hi - lo, 1e-300)
        nb = max(1, int(math.ceil(math.sqrt(2.0 * self.faces.shape[0]))))
        self._bin_lo, self._bin_size, self._nb = lo, span / nb, nb
        tri = np.stack([self._a, self._b, self._c], axis=1)[:, :, :2]
        e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
        area2 = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        keep = np.nonzero(np.abs(area2) > 1e-14 * float(np.max(span)) ** 2)[0]   # vertical faces: no ray crosses
        i0 = np.clip(((tri[keep].min(axis=1) - lo) / self._bin_size).astype(np.int64), 0, nb - 1)
        i1 = np.clip(((tri[keep].max(axis=1) - lo) / self._bin_size).astype(np.int64), 0, nb - 1)
        cells, faces = [], []
        for t, a, b in zip(keep, i0, i1):
            gx, gy = np.meshgrid(np.arange(a[0], b[0] + 1), np.arange(a[1], b[1] + 1), indexing="ij")
            cells.append((gx * nb + gy).reshape(-1))
            faces.append(np.full(gx.size, t))
        cells = np.concatenate(cells) if cells else np.zeros(0, dtype=np.int64)
        faces = np.concatenate(faces) if faces else np.zeros(0, dtype=np.int64)
        order = np.argsort(cells, kind="stable")
        self._bin_faces_idx = faces[order]
        self._bin_ptr = np.concatenate([[0], np.cumsum(np.bincount(cells, minlength=nb * nb))])

    def _inside(self, x):
        """x strictly inside (ray parity, module doc), (N,) bool."""
        n = x.shape[0]
        out = np.zeros(n, dtype=bool)
        shift = self._eps * np.array([math.sqrt(2.0), math.sqrt(3.0)])
        for s in range(0, n, BLOCK):
            xs = x[s:s + BLOCK]
            q = xs[:, :2] + shift
            ij = np.floor((q - self._bin_lo) / self._bin_size).astype(np.int64)
            ok = np.all((ij >= 0) & (ij < self._nb), axis=1) & (xs[:, 2] <= self._hi[2])
            cell = ij[:, 0] * self._nb + ij[:, 1]
            pts = np.nonzero(ok)[0]
            counts = self._bin_ptr[cell[pts] + 1] - self._bin_ptr[cell[pts]]
            row, pos = _group_rows(counts)
            tri = self._bin_faces_idx[self._bin_ptr[cell[pts]][row] + pos]
            p = q[pts][row]
            a, b, c = self._a[tri], self._b[tri], self._c[tri]

            def edge(u, v):
                return (v[:, 0] - u[:, 0]) * (p[:, 1] - u[:, 1]) - (v[:, 1] - u[:, 1]) * (p[:, 0] - u[:, 0])

            e0, e1, e2 = edge(a, b), edge(b, c), edge(c, a)
            hit = ((e0 > 0) & (e1 > 0) & (e2 > 0)) | ((e0 < 0) & (e1 < 0) & (e2 < 0))
            area = e0 + e1 + e2
            area = np.where(area == 0.0, 1.0, area)
            z = (e1 * a[:, 2] + e2 * b[:, 2] + e0 * c[:, 2]) / area      # barycentric z of the crossing
            cross = hit & (z > xs[pts][row, 2])
            parity = np.bincount(row, weights=cross.astype(np.float64), minlength=pts.size)
            out[s + pts] = (np.rint(parity).astype(np.int64) % 2) == 1
        return out

    def signed_distance_within(self, x, band):
        x = _points(x, 3)
        dist, _, _ = self._nearest(x, band)
        sign = np.where(self._inside(x), -1.0, 1.0)
        return sign * dist

    def signed_distance(self, x):
        return self.signed_distance_within(x, np.inf)

    def closest_point(self, x):
        x = _points(x, 3)
        return self._nearest(x)[1]

    def _face_normal(self, x):
        return self.face_normals[self._nearest(x)[2]]

    def kinks(self, c):
        """The outward normals of the distinct faces meeting at surface points ``c`` (G, 3): (G, K, 3), NaN-padded."""
        c = _points(c, 3)
        g = c.shape[0]
        if g == 0:
            return np.zeros((0, 1, 3))
        row, tri = self._candidates(c, np.zeros(g))
        q = closest_on_triangles(c[row], self._a[tri], self._b[tri], self._c[tri])
        near = np.sum((q - c[row]) ** 2, axis=1) < self._eps**2
        row, tri = row[near], tri[near]
        cos_lim = math.cos(math.radians(CORNER_ANGLE_DEG))
        lists = [[] for _ in range(g)]
        for r, t in zip(row.tolist(), tri.tolist()):
            nv = self.face_normals[t]
            if all(float(nv @ m) < cos_lim for m in lists[r]):
                lists[r].append(nv)
        k = max(1, max(len(a) for a in lists))
        out = np.full((g, k, 3), np.nan)
        for r, a in enumerate(lists):
            if a:
                out[r, :len(a)] = a
        return out

    def check_thickness(self, radius: float, name: str = "dx") -> None:
        """Refused where no point inside lies deeper than radius / 2: sought on lattices of spacing
        max(radius / 4, the mesh size / 32), then (only where none was found) radius / 4."""
        def deep(step):
            axes = [np.arange(self._lo[a] + 0.5 * step, self._hi[a], step) for a in range(3)]
            if min(a.size for a in axes) == 0:
                return False
            pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)
            return bool(np.any(self.signed_distance_within(pts, 0.5 * radius) < -0.5 * radius))

        fine = 0.25 * radius
        coarse = max(fine, self.scale() / 32.0)
        if deep(coarse) or (coarse > fine and np.prod((self._hi - self._lo) / fine) <= 4e6 and deep(fine)):
            return
        raise ConfigError(name, f"the mesh {self.name} is nowhere thicker than the kernel support "
                          f"({radius:.4g} m); refine dx")


def mesh(path) -> MeshDomain:
    """The closed triangle mesh in the file ``path`` (STL, OBJ or PLY; m) as a 3D domain (module doc)."""
    return MeshDomain.from_file(path)
