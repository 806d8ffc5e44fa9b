"""Shaped fluid domains: what a wall model asks of a surface, in a form that does not depend on d.

A domain Ω ⊂ R^d is known through five questions on points x (an (N, d) float64 array, m):

* ``contains(x)``: (N,) bool, x ∈ Ω (the surface included within ``tol`` m);
* ``signed_distance(x)``: (N,) sd(x) = ± dist(x, ∂Ω), negative inside the fluid, m;
* ``closest_point(x)``: (N, d) the point c(x) of ∂Ω nearest to x, m;
* ``normal(x)``: (N, d) the outward unit normal n(x) = sign(sd) (x - c) / |x - c| (the gradient of
  sd; on the surface itself, the normal of the nearest face), dimensionless;
* ``corners()``: the convex corners of ∂Ω (where the surface turns by more than
  CORNER_ANGLE_DEG): their positions (K, d), unit interior bisectors (K, d) and the outward unit
  normals of the faces that meet there (K, 2, d). A point whose closest point is a convex corner,
  off the faces' normal lines, has no single mirror plane: the filling mirrors it through the
  corner (model/filling.py).

plus ``bounds()`` ((d,), (d,) corners of a box holding Ω, m), ``dim`` and ``check_thickness(radius)``.

2D domains (this module): :class:`Disc`, exact (sd = |x - c| - R), and :class:`PolygonDomain`,
any shapely (Multi)Polygon — polygons with holes (:func:`polygon`), boxes (:func:`box`), unions
and differences of boxes and discs (:func:`union`, :func:`difference`; a disc inside a union is
the polygon of ``segments`` chords, whose sagitta R (1 - cos(π / segments)) bounds its distance
error, and π / segments its normal's angle). 3D domains answer the same questions: :class:`Sphere`,
exact (the d = 3 :class:`Ball`, of which :class:`Disc` is d = 2), and closed triangle meshes
(model/meshes.py: ``meshes.mesh(path)``, a MeshDomain from STL, OBJ or PLY files).

``signed_distance_within(x, band)`` is sd where |sd| < band (elsewhere only its sign is sure). A domain may
also answer ``kinks(c)`` (meshes do): at surface points c (G, d), the outward unit
normals of the distinct faces that meet there ((G, K, d), NaN-padded; one row where c lies inside
a face). model/filling.py mirrors a ghost whose closest point is an edge or a vertex through it.

Bad geometry is refused in one line (ConfigError naming the parameter): a self-intersecting
polygon, an empty one, and (``check_thickness``) a domain or a passage narrower than a kernel
support, where the erosion of Ω by half the support is empty or splits into more parts than Ω.
"""

from __future__ import annotations

import math

import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.validation import positive

#: a polygon vertex where the surface turns by more than this (degrees) is a corner, not a chord of a curve
CORNER_ANGLE_DEG = 5.0
#: chords of a disc inside a union or difference
DISC_SEGMENTS = 4096


def _points(x, dim) -> np.ndarray:
    try:
        x = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError("x", f"must be an (N, {dim}) array of finite positions in m") from None
    if x.ndim == 1 and x.size == dim:
        x = x[None, :]
    if x.ndim != 2 or x.shape[1] != dim or not np.all(np.isfinite(x)):
        raise ConfigError("x", f"must be an (N, {dim}) array of finite positions in m; got shape {x.shape}")
    return x


class Domain:
    """The interface of the module doc; subclasses implement ``signed_distance`` and ``closest_point``."""

    dim = 2
    tol = 1e-12

    def signed_distance(self, x) -> np.ndarray:
        raise NotImplementedError

    def closest_point(self, x) -> np.ndarray:
        raise NotImplementedError

    def contains(self, x) -> np.ndarray:
        return self.signed_distance(x) <= self.tol

    def signed_distance_within(self, x, band: float) -> np.ndarray:
        """sd(x), exact where |sd| < ``band`` (m); elsewhere any value of sd's sign with |value| >= band (a mesh
        answers ±inf there without its distance: what filling.fill asks of a whole lattice). Here: sd itself."""
        return self.signed_distance(x)

    def normal(self, x) -> np.ndarray:
        x = _points(x, self.dim)
        sd = self.signed_distance(x)
        c = self.closest_point(x)
        v = x - c
        r = np.sqrt(np.sum(v * v, axis=1))
        n = np.zeros_like(x)
        off = r > 1e-9 * self.scale()
        n[off] = np.sign(sd[off])[:, None] * v[off] / r[off, None]
        if np.any(~off):
            n[~off] = self._face_normal(x[~off])
        return n

    def _face_normal(self, x) -> np.ndarray:
        """Outward normal at points on the surface: the gradient of sd by central differences."""
        e = 1e-7 * self.scale()
        g = np.zeros_like(x)
        for a in range(self.dim):
            d = np.zeros(self.dim)
            d[a] = e
            g[:, a] = (self.signed_distance(x + d) - self.signed_distance(x - d)) / (2 * e)
        return g / np.linalg.norm(g, axis=1)[:, None]

    def scale(self) -> float:
        lo, hi = self.bounds()
        return float(np.max(np.asarray(hi) - np.asarray(lo)))

    def corners(self):
        return np.zeros((0, self.dim)), np.zeros((0, self.dim)), np.zeros((0, 2, self.dim))

    def check_thickness(self, radius: float, name: str = "dx") -> None:
        raise NotImplementedError


class Ball(Domain):
    """The ball |x - centre| <= radius (m) in d = len(centre) dimensions, exact: sd = |x - c| - R,
    c(x) = centre + R (x - centre) / |x - centre|, n(x) = (x - centre) / |x - centre|."""

    dims = (2, 3)

    def __init__(self, centre, radius):
        try:
            d = int(np.asarray(centre, dtype=np.float64).size)
        except (TypeError, ValueError):
            d = 0
        if d not in self.dims:
            raise ConfigError("centre", f"must be {' or '.join(map(str, self.dims))} coordinates in m, got {centre!r}")
        self.dim = d
        self.centre = _points(centre, d)[0]
        self.radius = positive("radius", radius)
        self.tol = 1e-12 * self.radius

    def bounds(self):
        return self.centre - self.radius, self.centre + self.radius

    def signed_distance(self, x):
        x = _points(x, self.dim)
        return np.sqrt(np.sum((x - self.centre) ** 2, axis=1)) - self.radius

    def closest_point(self, x):
        x = _points(x, self.dim)
        v = x - self.centre
        r = np.sqrt(np.sum(v * v, axis=1))
        if np.any(r == 0.0):
            raise ConfigError("x", f"the centre of a {type(self).__name__.lower()} has no closest surface point")
        return self.centre + self.radius * v / r[:, None]

    def normal(self, x):
        x = _points(x, self.dim)
        v = x - self.centre
        return v / np.sqrt(np.sum(v * v, axis=1))[:, None]

    def check_thickness(self, radius: float, name: str = "dx") -> None:
        if 2.0 * self.radius <= radius:
            raise ConfigError(name, f"the {type(self).__name__.lower()}'s diameter ({2 * self.radius:g} m) is not wider "
                              f"than the kernel support ({radius:.4g} m); refine dx")


class Disc(Ball):
    """The disc |x - centre| <= radius (m), centre (2,): :class:`Ball` in 2D."""

    dims = (2,)

    def geometry(self, segments: int = DISC_SEGMENTS):
        """The disc as a shapely polygon of ``segments`` chords (for unions, differences and figures)."""
        import shapely

        return shapely.Point(*self.centre).buffer(self.radius, quad_segs=max(1, segments // 4))


class Sphere(Ball):
    """The sphere (solid ball) |x - centre| <= radius (m), centre (3,): :class:`Ball` in 3D."""

    dims = (3,)


class PolygonDomain(Domain):
    """Any valid shapely Polygon or MultiPolygon (holes allowed): sd, c(x) through GEOS, exact for straight edges."""

    def __init__(self, geometry, name: str = "polygon"):
        import shapely
        from shapely.geometry.polygon import orient
        from shapely.validation import explain_validity

        if geometry is None or geometry.is_empty or geometry.geom_type not in ("Polygon", "MultiPolygon"):
            raise ConfigError(name, "must be a non-empty polygon (a closed ring of at least three points)")
        if not geometry.is_valid:
            raise ConfigError(name, f"is not a valid polygon ({explain_validity(geometry)}): "
                              "a ring must not cross itself and holes must lie inside it")
        if geometry.area <= 0.0:
            raise ConfigError(name, "has zero area")
        parts = list(geometry.geoms) if geometry.geom_type == "MultiPolygon" else [geometry]
        self.geometry = shapely.MultiPolygon([orient(p, 1.0) for p in parts]) if len(parts) > 1 else orient(parts[0], 1.0)
        self.name = name
        self._boundary = self.geometry.boundary
        shapely.prepare(self.geometry)
        shapely.prepare(self._boundary)
        lo, hi = self.bounds()
        self.tol = 1e-12 * float(np.max(hi - lo))

    def bounds(self):
        b = self.geometry.bounds
        return np.array(b[:2]), np.array(b[2:])

    def _rings(self):
        parts = list(self.geometry.geoms) if self.geometry.geom_type == "MultiPolygon" else [self.geometry]
        for p in parts:
            yield np.asarray(p.exterior.coords)[:-1]
            for hole in p.interiors:
                yield np.asarray(hole.coords)[:-1]

    def signed_distance(self, x):
        import shapely

        x = _points(x, 2)
        d = shapely.distance(self._boundary, shapely.points(x))
        inside = shapely.contains_xy(self.geometry, x[:, 0], x[:, 1])
        return np.where(inside, -d, d)

    def contains(self, x):
        return self.signed_distance(x) <= self.tol

    def closest_point(self, x):
        import shapely

        x = _points(x, 2)
        lines = shapely.shortest_line(self._boundary, shapely.points(x))
        return shapely.get_coordinates(lines).reshape(-1, 2, 2)[:, 0, :]

    def corners(self):
        """Convex corners: vertices where the boundary (fluid on its left) turns left by more than CORNER_ANGLE_DEG."""
        pos, bis, nrm = [], [], []
        lim = math.sin(math.radians(CORNER_ANGLE_DEG))
        for ring in self._rings():
            e_in = ring - np.roll(ring, 1, axis=0)
            e_out = np.roll(ring, -1, axis=0) - ring
            e_in /= np.linalg.norm(e_in, axis=1)[:, None]
            e_out /= np.linalg.norm(e_out, axis=1)[:, None]
            cross = e_in[:, 0] * e_out[:, 1] - e_in[:, 1] * e_out[:, 0]
            dot = np.sum(e_in * e_out, axis=1)
            sharp = (cross > 0) & ((cross > lim) | (dot < 0))
            b = e_out[sharp] - e_in[sharp]
            pos.append(ring[sharp])
            bis.append(b / np.linalg.norm(b, axis=1)[:, None])
            right = lambda e: np.stack([e[:, 1], -e[:, 0]], axis=1)  # noqa: E731  (fluid on the left: outward)
            nrm.append(np.stack([right(e_in[sharp]), right(e_out[sharp])], axis=1))
        return (np.concatenate(pos).reshape(-1, 2), np.concatenate(bis).reshape(-1, 2),
                np.concatenate(nrm).reshape(-1, 2, 2))

    def check_thickness(self, radius: float, name: str = "dx") -> None:
        eroded = self.geometry.buffer(-0.5 * radius)
        n_parts = len(getattr(self.geometry, "geoms", [self.geometry]))
        if eroded.is_empty:
            raise ConfigError(name, f"the {self.name} is nowhere wider than the kernel support ({radius:.4g} m); "
                              "refine dx")
        if len(getattr(eroded, "geoms", [eroded])) > n_parts:
            raise ConfigError(name, f"the {self.name} has a passage narrower than the kernel support ({radius:.4g} m); "
                              "refine dx or widen it")


def _ring(points, name):
    try:
        p = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(name, "must be a list of [x, y] points in m") from None
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 3 or not np.all(np.isfinite(p)):
        raise ConfigError(name, f"must be a list of at least three finite [x, y] points in m; got shape {p.shape}")
    return p


def polygon(exterior, holes=()) -> PolygonDomain:
    """The polygon with vertices ``exterior`` ((K, 2), m, either orientation) less the ``holes`` (each (K, 2))."""
    import shapely

    ext = _ring(exterior, "polygon")
    hs = [_ring(h, "holes") for h in holes]
    return PolygonDomain(shapely.Polygon(ext, hs), "polygon")


def box(lo, hi) -> PolygonDomain:
    """The rectangle [lo_0, hi_0] x [lo_1, hi_1] (m) as a polygon."""
    lo, hi = np.asarray(lo, dtype=np.float64), np.asarray(hi, dtype=np.float64)
    if lo.shape != (2,) or hi.shape != (2,) or not np.all(hi > lo):
        raise ConfigError("box", f"needs lo < hi on both axes, got lo {lo.tolist()}, hi {hi.tolist()}")
    return polygon([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])


def disc(centre, radius) -> Disc:
    """The exact disc of ``radius`` (m) about ``centre`` ((2,), m)."""
    return Disc(centre, radius)


def sphere(centre, radius) -> Sphere:
    """The exact sphere (solid ball) of ``radius`` (m) about ``centre`` ((3,), m)."""
    return Sphere(centre, radius)


def _geometry(shape, segments):
    if isinstance(shape, Disc):
        return shape.geometry(segments)
    if isinstance(shape, PolygonDomain):
        return shape.geometry
    raise ConfigError("shapes", f"must be discs or polygons (model.shapes), got {type(shape).__name__}")


def union(*shapes, segments: int = DISC_SEGMENTS) -> PolygonDomain:
    """Ω_1 ∪ Ω_2 ∪ ... of discs and polygons (a disc as ``segments`` chords)."""
    import shapely

    if not shapes:
        raise ConfigError("shapes", "a union needs at least one shape")
    return PolygonDomain(shapely.union_all([_geometry(s, segments) for s in shapes]), "union")


def difference(base, *cut, segments: int = DISC_SEGMENTS) -> PolygonDomain:
    """Ω_base less Ω_1, Ω_2, ... (obstacles, holes), discs as ``segments`` chords."""
    g = _geometry(base, segments)
    for s in cut:
        g = g.difference(_geometry(s, segments))
    return PolygonDomain(g, "difference")
