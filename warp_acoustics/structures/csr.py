"""Compressed-row neighbour lists with stored pair weights, for any particle set in 1, 2, 3 dimensions.

Built once (particles do not move) by a search over the particles in float64:

* ``hashgrid`` — ``wp.HashGrid`` cell lists: count the neighbours of each
  particle, ``wp.utils.array_scan`` the counts into row offsets, fill the rows;
* ``allpairs`` — the same count and fill testing every particle, O(N^2): the
  small-N reference the hash grid is tested against.

Pairs are taken with the minimum image on periodic axes. The grid knows no
periodicity: a particle within one support of a periodic face also queries at
its image across the box (x_i ± L), and a candidate found there counts only if
its unwrapped distance to that image is below the support, so that no pair is
found twice (a periodic axis must be longer than two supports). Each row is
then sorted by j and its weights

    w_ij = m_j ∇_i W_ij = m_j dW/dr(r_ij) r_ij / |r_ij|,   r_ij = x_i - x_j (minimum image)

computed from the sorted indices, so both searches give bit-identical lists.
Weights are computed in float64 and stored in the run's precision.

The loop (:meth:`CSR.loop`) reads row i: Σ_{k in row i} summand(i, nbr[k], w[k], a, b).
"""



from typing import Any

import numpy as np
import warp as wp

from warp_acoustics.errors import ConfigError
from warp_acoustics.physics.kernels import dshape_dq

SEARCHES = ("hashgrid", "allpairs")

_BUILD = {}
_LOOPS = {}
_STRUCTS = {}


@wp.func
def sort_row(nbr: wp.array(dtype=wp.int32), start: int, end: int):
    """Sort the row nbr[start:end] of neighbour indices ascending (insertion sort: rows hold a handful)."""
    for a in range(start + 1, end):
        v = nbr[a]
        b = a - 1
        while b >= start and nbr[b] > v:
            nbr[b + 1] = nbr[b]
            b -= 1
        nbr[b + 1] = v


def arrays_type(dim: int, scalar, ncomp: int = None):
    """The ``wp.struct`` the CSR loop reads, for weights of ``ncomp`` (default ``dim``) components of ``scalar``."""
    ncomp = dim if ncomp is None else int(ncomp)
    key = (dim, scalar, ncomp)
    if key not in _STRUCTS:
        vec = wp.types.vector(ncomp, scalar)

        @wp.struct
        class CSRArrays:
            offsets: wp.array(dtype=wp.int32)
            nbr: wp.array(dtype=wp.int32)
            w: wp.array(dtype=vec)

        _STRUCTS[key] = CSRArrays
    return _STRUCTS[key]


@wp.func
def minimum_image(xi: wp.vec3d, xj: wp.vec3d, period: wp.vec3d):
    """x_i - x_j wrapped to the nearest image on axes with period > 0."""
    d = xi - xj
    for a in range(3):
        if period[a] > wp.float64(0.0):
            d[a] = d[a] - period[a] * wp.round(d[a] / period[a])
    return d


def _build_kernels(dim: int, search: str, scalar):
    key = (dim, search, scalar)
    if key in _BUILD:
        return _BUILD[key]
    GRID = search == "hashgrid"
    D = dim
    vec = wp.types.vector(dim, scalar)

    @wp.func
    def shift_needed(s: int, x: wp.float64, lo: wp.float64, hi: wp.float64, period: wp.float64,
                     radius: wp.float64):
        # image shift s * period of the query point: +L near lo, -L near hi, 0 always
        if s == 0:
            return True
        if period <= wp.float64(0.0):
            return False
        if s > 0:
            return x - lo < radius
        return hi - x < radius

    @wp.func
    def visit(i: int, points: wp.array(dtype=wp.vec3d), grid: wp.uint64, q: wp.vec3d, radius: wp.float64,
              self_ok: int, count_only: int, k: int, nbr: wp.array(dtype=wp.int32)):
        # candidates of the query at q: keep j with |q - x_j| < radius (j != i at the unshifted query)
        r2 = radius * radius
        if wp.static(GRID):
            for j in wp.hash_grid_query(grid, q, radius):
                d = q - points[j]
                if wp.dot(d, d) < r2 and (j != i or self_ok != 0):
                    if count_only == 0:
                        nbr[k] = j
                    k += 1
        else:
            for j in range(points.shape[0]):
                d = q - points[j]
                if wp.dot(d, d) < r2 and (j != i or self_ok != 0):
                    if count_only == 0:
                        nbr[k] = j
                    k += 1
        return k

    @wp.func
    def search_row(i: int, points: wp.array(dtype=wp.vec3d), grid: wp.uint64, radius: wp.float64,
                   lo: wp.vec3d, hi: wp.vec3d, period: wp.vec3d, count_only: int, start: int,
                   nbr: wp.array(dtype=wp.int32)):
        p = points[i]
        k = start
        for sx in range(-1, 2):
            if shift_needed(sx, p[0], lo[0], hi[0], period[0], radius):
                for sy in range(-1, 2):
                    if shift_needed(sy, p[1], lo[1], hi[1], period[1], radius):
                        for sz in range(-1, 2):
                            if shift_needed(sz, p[2], lo[2], hi[2], period[2], radius):
                                shift = wp.vec3d(wp.float64(sx) * period[0], wp.float64(sy) * period[1],
                                                 wp.float64(sz) * period[2])
                                moved = int(0)
                                if sx != 0 or sy != 0 or sz != 0:
                                    moved = 1
                                k = visit(i, points, grid, p + shift, radius, moved, count_only, k, nbr)
        return k

    @wp.kernel(module="unique")
    def count(points: wp.array(dtype=wp.vec3d), grid: wp.uint64, radius: wp.float64, lo: wp.vec3d, hi: wp.vec3d,
              period: wp.vec3d, nbr: wp.array(dtype=wp.int32), counts: wp.array(dtype=wp.int32)):
        i = wp.tid()
        counts[i] = search_row(i, points, grid, radius, lo, hi, period, 1, 0, nbr)

    @wp.kernel(module="unique")
    def fill(points: wp.array(dtype=wp.vec3d), grid: wp.uint64, radius: wp.float64, lo: wp.vec3d, hi: wp.vec3d,
             period: wp.vec3d, offsets: wp.array(dtype=wp.int32), mass: wp.array(dtype=wp.float64),
             kind: int, inv_h: wp.float64, grad_scale: wp.float64,
             nbr: wp.array(dtype=wp.int32), w: wp.array(dtype=vec)):
        i = wp.tid()
        start = offsets[i]
        end = search_row(i, points, grid, radius, lo, hi, period, 0, start, nbr)
        sort_row(nbr, start, end)  # by j: both searches then store identical rows
        for k in range(start, end):
            j = nbr[k]
            d = minimum_image(points[i], points[j], period)
            r = wp.length(d)
            f = mass[j] * grad_scale * dshape_dq(kind, D, r * inv_h) / r
            wv = vec()
            for c in range(D):
                wv[c] = scalar(f * d[c])
            w[k] = wv

    _BUILD[key] = (count, fill)
    return _BUILD[key]


class CSR:
    """Compressed rows of neighbours with stored weights (see the module docstring).

    Attributes:
        arrays: the ``wp.struct`` value (offsets int32 (N+1,), nbr int32 (nnz,),
            w vec of d run-precision components (nnz,), kg/m^(d+1)).
        counts: neighbours per particle, host int array (N,).
        search: ``hashgrid`` or ``allpairs``.
        key: ("csr", d, precision) for kernel caching.
    """

    kind = "csr"

    def __init__(self, arrays, counts: np.ndarray, search: str, dim: int, scalar):
        self.arrays = arrays
        self.counts = counts
        self.search = search
        self.dim = dim
        self.scalar = scalar
        self.key = ("csr", dim, scalar)
        self.arrays_type = arrays_type(dim, scalar)

    def loop(self, summand, ncomp: int = None):
        """``wp.func (i, nb, a, b, zero)``: Σ over row i of summand(i, j, w_ij, a, b), from ``zero``.

        ``ncomp``: the components of the weights ``nb`` holds (default d; a :meth:`table`'s own).
        """
        key = (self.key, summand, ncomp)
        if key not in _LOOPS:
            Arrays = arrays_type(self.dim, self.scalar, ncomp)

            @wp.func
            def csr_loop(i: int, nb: Arrays, a: wp.array(dtype=Any), b: wp.array(dtype=Any), zero: Any):
                s = zero
                for k in range(nb.offsets[i], nb.offsets[i + 1]):
                    s += summand(i, nb.nbr[k], nb.w[k], a, b)
                return s

            _LOOPS[key] = csr_loop
        return _LOOPS[key]

    def host_lists(self):
        """(offsets, nbr, w) as NumPy arrays (w float64, shape (nnz, d))."""
        a = self.arrays
        return a.offsets.numpy(), a.nbr.numpy(), a.w.numpy().astype(np.float64).reshape(-1, self.dim)

    def set_weights(self, w: np.ndarray) -> None:
        """Replace the stored weights (NumPy (nnz, d), e.g. corrected ones), in the run's precision."""
        vec = wp.types.vector(self.dim, self.scalar)
        self.arrays.w = wp.array(np.ascontiguousarray(w), dtype=vec, device=self.arrays.w.device)

    def nbytes(self) -> int:
        a = self.arrays
        return a.offsets.capacity + a.nbr.capacity + a.w.capacity

    def table(self, values: np.ndarray):
        """The loop's ``nb`` with the same rows and per-pair weights ``values`` (nnz, c) in place of w_ij
        (for :meth:`loop` with ``ncomp=c``): what another equation sums with its own pair weights."""
        a = self.arrays
        values = np.ascontiguousarray(values, dtype=np.float64).reshape(a.w.shape[0], -1)
        out = arrays_type(self.dim, self.scalar, values.shape[1])()
        out.offsets, out.nbr = a.offsets, a.nbr
        out.w = wp.array(values, dtype=wp.types.vector(values.shape[1], self.scalar), device=a.w.device)
        return out


def grid_dims(span: np.ndarray, radius: float, n: int) -> tuple:
    """HashGrid dims: about one cell per support along each axis of the span, capped near 4 N cells in all.

    Cells wrap modulo the dims, so a grid smaller than the domain aliases
    distant cells onto near ones and multiplies the candidates (correct, since
    every candidate's distance is tested, but slow).
    """
    dims = np.maximum(np.floor(np.asarray(span, dtype=np.float64) / radius).astype(np.int64) + 1, 1)
    dims = np.concatenate([dims, np.ones(3 - dims.size, dtype=np.int64)])
    cap = max(4 * n, 64)
    while int(np.prod(dims)) > cap:
        a = int(np.argmax(dims))
        dims[a] = max(1, dims[a] // 2)
    return tuple(int(v) for v in dims)


def build_csr(x: np.ndarray, mass: np.ndarray, period: np.ndarray, lo, hi, kernel, h: float, scalar, device,
              search: str = "hashgrid") -> CSR:
    """Search once and return the :class:`CSR` of particles ``x`` (N, d), m, with masses ``mass`` (kg).

    ``period`` (d,): box length on periodic axes, 0 on open ones; ``lo``/``hi``
    the box corners (m); ``kernel`` a kernels.SmoothingKernel; ``h`` in m.
    """
    if search not in SEARCHES:
        raise ConfigError("neighbours", f"must be one of {', '.join(SEARCHES)}; got {search!r}")
    x = np.asarray(x, dtype=np.float64)
    n, dim = x.shape
    # pairs at exactly the support add F'(support) = 0: drop them, or round-off adds useless neighbours
    radius = kernel.radius(h) * (1.0 - 1e-9)
    period = np.asarray(period, dtype=np.float64)
    if np.any((period > 0.0) & (period <= 2.0 * radius)):
        raise ConfigError("box", f"a periodic axis must be longer than two kernel supports ({2 * radius:.4g} m)")
    pad = lambda v, fill: np.concatenate([np.asarray(v, dtype=np.float64), np.full(3 - dim, fill)])  # noqa: E731
    pts_h = np.zeros((n, 3))
    pts_h[:, :dim] = x
    points = wp.array(pts_h, dtype=wp.vec3d, device=device)
    grid, grid_id = None, wp.uint64(0)
    if search == "hashgrid":
        dims = grid_dims(x.max(axis=0) - x.min(axis=0) + 2.0 * radius, radius, n)
        grid = wp.HashGrid(*dims, device=device, dtype=wp.float64)
        grid.build(points, wp.float64(radius))
        grid_id = wp.uint64(grid.id)
    count, fill = _build_kernels(dim, search, scalar)
    head = [points, grid_id, wp.float64(radius), wp.vec3d(*pad(lo, 0.0)), wp.vec3d(*pad(hi, 0.0)),
            wp.vec3d(*pad(period, 0.0))]
    counts = wp.zeros(n, dtype=wp.int32, device=device)
    dummy = wp.zeros(1, dtype=wp.int32, device=device)
    wp.launch(count, n, inputs=head + [dummy], outputs=[counts], device=device)
    offsets = wp.zeros(n + 1, dtype=wp.int32, device=device)
    wp.utils.array_scan(counts, offsets[1:], inclusive=True)
    nnz = int(offsets.numpy()[-1])
    if nnz >= 2**31 - 1:
        raise ConfigError("dx", f"gives {nnz} neighbour pairs, more than the 2^31-1 a CSR list indexes")
    vec = wp.types.vector(dim, scalar)
    nbr = wp.zeros(max(nnz, 1), dtype=wp.int32, device=device)
    w = wp.zeros(max(nnz, 1), dtype=vec, device=device)
    mass_d = wp.array(np.asarray(mass, dtype=np.float64), dtype=wp.float64, device=device)
    wp.launch(fill, n, inputs=head + [offsets, mass_d, kernel.kind, wp.float64(1.0 / h),
                                      wp.float64(kernel.norm(dim) / h ** (dim + 1))],
              outputs=[nbr, w], device=device)
    wp.synchronize_device(device)  # the kernels have run before the grid is dropped
    arrays = arrays_type(dim, scalar)()
    arrays.offsets, arrays.nbr, arrays.w = offsets, nbr, w
    return CSR(arrays, counts.numpy().astype(np.int64), search, dim, scalar)
