"""Neighbours and pair weights found in every call, in 1, 2, 3 dimensions: what moving particles need.

The structure stores no neighbour list and no weight. Its loop visits, in every
call, the candidates j of particle i — those a ``wp.HashGrid`` over the
positions (vec3, unused coordinates 0) returns around x_i (``hashgrid``), or
every particle (``allpairs``, O(N^2): the paper's search) — keeps j != i with

    r_ij = |x_i - x_j| < support   (x_i - x_j the minimum image on periodic axes)

and evaluates the weight from the positions, in the run's precision (float32
geometry in float32 runs, as the 1D solver's ``every_step`` update does):

    w_ij = m_j ∇_i W_ij = m_j σ_d / h^(d+1) F'(r_ij / h) (x_i - x_j) / r_ij     (kg/m^(d+1); V_j in
                                                                                 place of m_j: m^(d-1))

then adds summand(i, j, w_ij, a, b). Periodic axes as in structures/csr.py: the
grid knows no periodicity, so a particle within one support of a periodic face
also queries at its image x_i ± L, and a candidate found there counts if its
distance to that image is below the support (q - x_j with q = x_i ± L is then
the minimum image); a periodic axis longer than two supports finds no pair
twice. The image queries are compiled in only for the periodic axes.

The positions live in a device array of the structure (``arrays.points``): a
solver that moves the particles writes them there and calls :meth:`Search.refresh`,
which rebuilds the grid on the device. The neighbours per particle
(``counts``) are counted once at set-up, by the same loop.
"""

from typing import Any

import numpy as np
import warp as wp

from warp_acoustics.errors import ConfigError
from warp_acoustics.physics.kernels import dshape_dq
from warp_acoustics.structures.csr import SEARCHES, grid_dims

_STRUCTS = {}
_LOOPS = {}
_COUNT = {}


def search_radius(kernel, h: float, scalar) -> float:
    """The kernel support shrunk by the geometry precision's margin, m (particle_setup.search_radius's rule).

    Pairs at the support add F'(support) = 0: the margin drops those that round-off of the
    positions would add, and what it drops is below the precision's round-off (F' vanishes at
    least quadratically there).
    """
    return kernel.radius(h) * (1.0 - (1e-9 if scalar == wp.float64 else 1e-4))


def arrays_type(scalar):
    """The ``wp.struct`` the search loop reads: the grid, the positions, masses, support and kernel in ``scalar``."""
    if scalar not in _STRUCTS:
        vec3 = wp.types.vector(3, scalar)

        @wp.struct
        class SearchNDArrays:
            grid: wp.uint64
            points: wp.array(dtype=vec3)
            mass: wp.array(dtype=scalar)
            radius: scalar
            kind: int
            inv_h: scalar
            grad_scale: scalar
            lo: vec3
            hi: vec3
            period: vec3

        _STRUCTS[scalar] = SearchNDArrays
    return _STRUCTS[scalar]


@wp.func
def image_needed(s: int, x: Any, lo: Any, hi: Any, radius: Any):
    """Whether the query at x + s L is needed on a periodic axis: s = 0 always, +1 near lo, -1 near hi."""
    if s == 0:
        return True
    if s > 0:
        return x - lo < radius
    return hi - x < radius


@wp.func
def _count_pair(i: int, j: int, w: Any, a: wp.array(dtype=Any), b: wp.array(dtype=Any)):
    return int(1)


class Search:
    """The per-call search over particles in d dimensions (see the module docstring).

    Attributes:
        arrays: the ``wp.struct`` value the loop reads (points (N, vec3) m and mass (N,) kg or m^d
            in the run's precision, the grid's id, support, kernel, box).
        grid: the ``wp.HashGrid`` (hashgrid), else None.
        counts: neighbours per particle, host int array (N,), counted at set-up.
        search: ``hashgrid`` or ``allpairs``.  periodic: per axis of the d.
        key: ("search", search, d, precision, periodic) for kernel caching.
    """

    kind = "search"

    def __init__(self, x: np.ndarray, mass: np.ndarray, period, lo, hi, kernel, h: float, scalar, device,
                 search: str = "hashgrid"):
        if search not in SEARCHES:
            raise ConfigError("search", f"must be one of {', '.join(SEARCHES)}; got {search!r}")
        x = np.asarray(x, dtype=np.float64)
        n, dim = x.shape
        self.dim, self.scalar, self.search, self.device = dim, scalar, search, device
        period = np.asarray(period, dtype=np.float64).reshape(dim)
        self.periodic = tuple(bool(p > 0.0) for p in period)
        self.radius = search_radius(kernel, h, scalar)
        if np.any((period > 0.0) & (period <= 2.0 * self.radius)):
            raise ConfigError("box", f"a periodic axis must be longer than two kernel supports "
                              f"({2 * self.radius:.4g} m)")
        self.key = ("search", search, dim, scalar, self.periodic)
        self.arrays_type = arrays_type(scalar)
        pad = lambda v: np.concatenate([np.asarray(v, dtype=np.float64).reshape(-1), np.zeros(3 - dim)])  # noqa: E731
        vec3 = wp.types.vector(3, scalar)
        pts = np.zeros((n, 3))
        pts[:, :dim] = x
        a = self.arrays_type()
        a.points = wp.array(pts, dtype=vec3, device=device)  # rounded to the run's precision
        a.mass = wp.array(np.asarray(mass, dtype=np.float64).reshape(n), dtype=scalar, device=device)
        a.radius, a.kind, a.inv_h = scalar(self.radius), int(kernel.kind), scalar(1.0 / h)
        a.grad_scale = scalar(kernel.norm(dim) / h ** (dim + 1))
        a.lo, a.hi, a.period = vec3(*pad(lo)), vec3(*pad(hi)), vec3(*pad(period))
        a.grid = wp.uint64(0)  # all pairs read no grid
        self.grid = None
        if search == "hashgrid":
            dims = grid_dims(x.max(axis=0) - x.min(axis=0) + 2.0 * self.radius, self.radius, n)
            self.grid = wp.HashGrid(*dims, device=device, dtype=scalar)
            a.grid = wp.uint64(self.grid.id)
        self.arrays = a
        self.refresh()
        self.counts = self.count_neighbours()

    def refresh(self) -> None:
        """Rebuild the hash grid from the device positions ``arrays.points`` (after they moved); on the device."""
        if self.grid is not None:
            self.grid.build(self.arrays.points, self.scalar(self.radius))

    def loop(self, summand):
        """``wp.func (i, nb, a, b, zero)``: Σ over the neighbours j of i of summand(i, j, w_ij, a, b), from
        ``zero``, with the neighbours searched and w_ij evaluated in the call (module docstring)."""
        key = (self.key, summand)
        if key in _LOOPS:
            return _LOOPS[key]
        Arrays, D, s, GRID = self.arrays_type, self.dim, self.scalar, self.search == "hashgrid"
        vec = wp.types.vector(D, s)
        # image shifts -P..P per axis: -1, 0, 1 on a periodic axis, 0 on an open one (compiled in)
        P0, P1, P2 = (int(p) for p in self.periodic + (False,) * (3 - D))

        @wp.func
        def add_candidate(i: int, j: int, q: Any, moved: int, nb: Arrays, acc: Any, a: Any, b: Any):
            # j within the support of the query point q = x_i (+ an image shift): add its pair
            d = q - nb.points[j]
            r2 = wp.dot(d, d)
            out = acc
            if r2 < nb.radius * nb.radius and (j != i or moved != 0):
                r = wp.sqrt(r2)
                f = nb.mass[j] * nb.grad_scale * dshape_dq(nb.kind, D, r * nb.inv_h) / r
                w = vec()
                for c in range(D):
                    w[c] = f * d[c]
                out = acc + summand(i, j, w, a, b)
            return out

        @wp.func
        def search_loop(i: int, nb: Arrays, a: wp.array(dtype=Any), b: wp.array(dtype=Any), zero: Any):
            acc = zero
            p = nb.points[i]
            for sx in range(-wp.static(P0), wp.static(P0) + 1):
                if image_needed(sx, p[0], nb.lo[0], nb.hi[0], nb.radius):
                    for sy in range(-wp.static(P1), wp.static(P1) + 1):
                        if image_needed(sy, p[1], nb.lo[1], nb.hi[1], nb.radius):
                            for sz in range(-wp.static(P2), wp.static(P2) + 1):
                                if image_needed(sz, p[2], nb.lo[2], nb.hi[2], nb.radius):
                                    q = p + wp.cw_mul(type(p)(s(sx), s(sy), s(sz)), nb.period)
                                    moved = int(0)
                                    if sx != 0 or sy != 0 or sz != 0:
                                        moved = 1
                                    if wp.static(GRID):
                                        for j in wp.hash_grid_query(nb.grid, q, nb.radius):
                                            acc = add_candidate(i, j, q, moved, nb, acc, a, b)
                                    else:
                                        for j in range(nb.points.shape[0]):
                                            acc = add_candidate(i, j, q, moved, nb, acc, a, b)
            return acc

        _LOOPS[key] = search_loop
        return search_loop

    def count_neighbours(self) -> np.ndarray:
        """Neighbours per particle of the current device positions (host int array (N,)), by the loop itself."""
        if self.key not in _COUNT:
            Arrays, L = self.arrays_type, self.loop(_count_pair)

            @wp.kernel(module="unique")
            def count(nb: Arrays, counts: wp.array(dtype=wp.int32)):
                i = wp.tid()
                counts[i] = L(i, nb, counts, counts, int(0))

            _COUNT[self.key] = count
        n = self.arrays.points.shape[0]
        counts = wp.zeros(n, dtype=wp.int32, device=self.device)
        wp.launch(_COUNT[self.key], n, inputs=[self.arrays], outputs=[counts], device=self.device)
        return counts.numpy().astype(np.int64)

    def nbytes(self) -> int:
        """Device memory of the positions and masses, bytes (the grid's cells not counted)."""
        a = self.arrays
        return a.points.capacity + a.mass.capacity


def build_search(x: np.ndarray, mass: np.ndarray, period, lo, hi, kernel, h: float, scalar, device,
                    search: str = "hashgrid") -> Search:
    """The :class:`Search` of particles ``x`` (N, d) m with masses ``mass`` (N,) kg (or volumes: geometric
    weights); ``period`` (d,) the box length on periodic axes, 0 on open ones; ``lo``/``hi`` the box corners, m;
    ``kernel`` a kernels.SmoothingKernel, ``h`` m; ``scalar`` the run's precision (that of the geometry too)."""
    return Search(x, mass, period, lo, hi, kernel, h, scalar, device, search=search)
