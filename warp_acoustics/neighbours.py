"""Neighbour search: which particles j lie within the kernel support of particle i.

Two searches give the same sets:

* ``hashgrid`` — ``wp.HashGrid`` cell lists, O(N) (Warp's grid returns candidates
  from nearby cells, and cell indices wrap modulo the grid dims, so every
  candidate's distance is tested);
* ``allpairs`` — every pair tested, O(N^2), the search the paper used.

Because particles do not move in linear acoustics, :func:`build_neighbour_list`
runs a search once and stores the result in compressed-row form, each row sorted
by j so that both searches produce bit-identical lists, together with ∂W_ij/∂x_i.
The rate kernels then only stream through these arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import warp as wp

from .equations import band_start, kernel_dwdx

SEARCHES = ("hashgrid", "allpairs")


@dataclass
class NeighbourList:
    """Neighbours in compressed-row form (self excluded).

    Attributes:
        offsets: int32, shape (N+1,): row i spans ``offsets[i]:offsets[i+1]``.
        nbr: int32, shape (nnz,): neighbour indices j, ascending within a row.
        dwdx: float32/float64, shape (nnz,): ∂W_ij/∂x_i, 1/m^2 (1D).
        search: which search built it.
    """

    offsets: wp.array
    nbr: wp.array
    dwdx: wp.array
    search: str

    def counts(self) -> np.ndarray:
        """Neighbours per particle, as a NumPy int array."""
        return np.diff(self.offsets.numpy())


@wp.func
def _sort_row(nbr: wp.array(dtype=wp.int32), start: int, end: int):
    # insertion sort: rows hold a handful of entries
    for a in range(start + 1, end):
        v = nbr[a]
        b = a - 1
        while b >= start and nbr[b] > v:
            nbr[b + 1] = nbr[b]
            b -= 1
        nbr[b + 1] = v


@wp.func
def _fill_gradients(i: int, start: int, end: int, nbr: wp.array(dtype=wp.int32), x: wp.array(dtype=Any),
                    kind: int, inv_h: Any, grad_scale: Any, dwdx: wp.array(dtype=Any)):
    _sort_row(nbr, start, end)
    for k in range(start, end):
        dwdx[k] = kernel_dwdx(x[i], x[nbr[k]], kind, inv_h, grad_scale)


_SEARCH_KERNELS = {}


def _search_kernels(search: str) -> dict:
    """The set-up kernels of one search, ``hashgrid`` or ``allpairs`` (which ignores grid and points).

    Each visits the candidates j of particle i — the grid's nearby cells, or all
    particles — and keeps those with j != i within ``radius`` (the grid's
    candidates must be tested: cells are coarse and their indices wrap).
    """
    if search in _SEARCH_KERNELS:
        return _SEARCH_KERNELS[search]
    GRID = search == "hashgrid"

    @wp.func
    def near(i: int, j: int, x: wp.array(dtype=Any), radius: Any):
        return j != i and wp.abs(x[j] - x[i]) < radius

    @wp.kernel(module="unique")
    def count(grid: wp.uint64, points: wp.array(dtype=Any), x: wp.array(dtype=Any), radius: Any,
              counts: wp.array(dtype=wp.int32)):
        i = wp.tid()
        n = int(0)
        if wp.static(GRID):
            for j in wp.hash_grid_query(grid, points[i], radius):
                if near(i, j, x, radius):
                    n += 1
        else:
            for j in range(x.shape[0]):
                if near(i, j, x, radius):
                    n += 1
        counts[i] = n

    @wp.kernel(module="unique")
    def fill_list(grid: wp.uint64, points: wp.array(dtype=Any), x: wp.array(dtype=Any), radius: Any,
                  offsets: wp.array(dtype=wp.int32), kind: int, inv_h: Any, grad_scale: Any,
                  nbr: wp.array(dtype=wp.int32), dwdx: wp.array(dtype=Any)):
        i = wp.tid()
        k = offsets[i]
        if wp.static(GRID):
            for j in wp.hash_grid_query(grid, points[i], radius):
                if near(i, j, x, radius):
                    nbr[k] = j
                    k += 1
        else:
            for j in range(x.shape[0]):
                if near(i, j, x, radius):
                    nbr[k] = j
                    k += 1
        _fill_gradients(i, offsets[i], k, nbr, x, kind, inv_h, grad_scale, dwdx)

    @wp.kernel(module="unique")
    def band_extent(grid: wp.uint64, points: wp.array(dtype=Any), x: wp.array(dtype=Any), radius: Any,
                    lo: wp.array(dtype=wp.int32), span: wp.array(dtype=wp.int32), gaps: wp.array(dtype=wp.int32)):
        i = wp.tid()
        a = int(i)
        b = int(i)
        n = int(0)
        if wp.static(GRID):
            for j in wp.hash_grid_query(grid, points[i], radius):
                if near(i, j, x, radius):
                    a = wp.min(a, j)
                    b = wp.max(b, j)
                    n += 1
        else:
            for j in range(x.shape[0]):
                if near(i, j, x, radius):
                    a = wp.min(a, j)
                    b = wp.max(b, j)
                    n += 1
        lo[i] = a
        span[i] = b - a + 1
        if n != b - a:  # a contiguous run a..b holds b - a indices besides i
            wp.atomic_add(gaps, 0, 1)

    @wp.kernel(module="unique")
    def fill_band(grid: wp.uint64, points: wp.array(dtype=Any), x: wp.array(dtype=Any), radius: Any,
                  kind: int, inv_h: Any, grad_scale: Any, mass: wp.array(dtype=Any),
                  half: int, width: int, column_major: int, zero: Any, band: wp.array2d(dtype=Any)):
        i = wp.tid()
        f = _band_clear(i, half, width, x.shape[0], column_major, zero, band)
        if wp.static(GRID):
            for j in wp.hash_grid_query(grid, points[i], radius):
                if near(i, j, x, radius):
                    _band_put(i, j, f, _pair_weight(i, j, x, kind, inv_h, grad_scale, mass, zero), column_major, band)
        else:
            for j in range(x.shape[0]):
                if near(i, j, x, radius):
                    _band_put(i, j, f, _pair_weight(i, j, x, kind, inv_h, grad_scale, mass, zero), column_major, band)

    _SEARCH_KERNELS[search] = dict(count=count, fill_list=fill_list, band_extent=band_extent, fill_band=fill_band)
    return _SEARCH_KERNELS[search]


@wp.kernel
def _to_points(x: wp.array(dtype=Any), points: wp.array(dtype=Any)):
    i = wp.tid()
    points[i] = type(points[0])(x[i], type(x[i])(0.0), type(x[i])(0.0))


def points_from_x(x: wp.array, scalar, device) -> wp.array:
    """The 1D positions ``x`` as vec3 points (y = z = 0) for the hash grid, made on the device."""
    points = wp.empty(x.shape[0], dtype=wp.types.vector(3, scalar), device=device)
    wp.launch(_to_points, x.shape[0], inputs=[x], outputs=[points], device=device)
    return points


def make_hash_grid(points: wp.array, radius: float, scalar, device) -> wp.HashGrid:
    """A HashGrid over ``points`` (vec3 of the run's precision) with cells of size ``radius``.

    The grid has as many cells along x as fit the particle span (capped), so that
    cell wrapping never folds distant particles onto the same cell in 1D runs of
    moderate size; the distance test makes it correct in any case.
    """
    x = points.numpy()[:, 0]
    span = float(x.max() - x.min()) if x.size else 0.0
    dim_x = int(min(max(span / radius, 1.0) + 1, 1 << 20))
    grid = wp.HashGrid(dim_x, 1, 1, device=device, dtype=scalar)
    grid.build(points, scalar(radius))
    return grid


def _search_head(search, x, points, radius, scalar, device, grid):
    """(the arguments every search kernel starts with: grid id, points, x, radius; the grid).

    The caller must hold on to the returned grid while the kernels run: the id
    alone does not keep a HashGrid alive.
    """
    grid_id = 0
    if search == "hashgrid":
        if grid is None:
            grid = make_hash_grid(points, radius, scalar, device)
        grid_id = grid.id
    return [wp.uint64(grid_id), points, x, scalar(radius)], grid


def build_neighbour_list(x: wp.array, points: wp.array, radius: float, kind: int, h: float,
                         grad_scale: float, search: str, scalar, device, grid=None) -> NeighbourList:
    """Search once and return the :class:`NeighbourList` with ∂W_ij/∂x_i.

    Args:
        x: particle positions along x, m, shape (N,), run precision.
        points: the same positions as vec3 (y = z = 0), for the hash grid.
        radius: kernel support, m.
        kind: kernel id (see kernels.py).
        h: smoothing length, m.
        grad_scale: sigma_1 / h^2, 1/m^2.
        search: ``"hashgrid"`` or ``"allpairs"``.
        scalar: ``wp.float32`` or ``wp.float64``.
        grid: an already built hash grid to reuse (optional).
    """
    n = x.shape[0]
    k = _search_kernels(search)
    head, grid = _search_head(search, x, points, radius, scalar, device, grid)
    counts = wp.zeros(n, dtype=wp.int32, device=device)
    wp.launch(k["count"], n, inputs=head, outputs=[counts], device=device)
    offsets = wp.zeros(n + 1, dtype=wp.int32, device=device)
    wp.utils.array_scan(counts, offsets[1:], inclusive=True)
    nnz = int(offsets.numpy()[-1])
    nbr = wp.zeros(max(nnz, 1), dtype=wp.int32, device=device)
    dwdx = wp.zeros(max(nnz, 1), dtype=scalar, device=device)
    wp.launch(k["fill_list"], n, inputs=head + [offsets, kind, scalar(1.0 / h), scalar(grad_scale)],
              outputs=[nbr, dwdx], device=device)
    wp.synchronize_device(device)  # the kernels have run before a grid made here is dropped
    return NeighbourList(offsets, nbr[:nnz] if nnz else nbr[:0], dwdx[:nnz] if nnz else dwdx[:0], search)


@dataclass
class NeighbourBand:
    """Neighbours of sorted 1D particles as index bands, with pair weights m_j ∂W_ij/∂x_i.

    In 1D the particles within a distance of x_i are a contiguous run of indices
    once the particles are sorted by x. Row i is the run of ``width`` indices
    centred on i, j = first_i + k with first_i = clamp(i - half, 0, N - width)
    (equations.band_start), which holds all of i's neighbours: no index is
    stored, only the weights. Band entries that are not neighbours (i itself
    among them) carry weight 0 and add nothing to either rate.

    Attributes:
        m_dwdx: run precision, shape (N, width), or (width, N) when
            ``column_major``: m_j ∂W_ij/∂x_i for j = first_i + k, kg/m^2 (1D).
        half: the largest |j - i| of any neighbour pair.
        width: band width, 2 half + 1 (or N if fewer particles).
        column_major: layout flag (see equations.make_band_kernels).
        counts: neighbours of each particle (host int array, shape (N,)); since
            a particle's neighbours fill its run, this is the run length - 1.
    """

    m_dwdx: wp.array
    half: int
    width: int
    column_major: bool
    counts: np.ndarray

    def first(self) -> np.ndarray:
        """first_i of every row (host int array), as the kernels compute it."""
        n = self.counts.shape[0]
        return np.clip(np.arange(n) - self.half, 0, n - self.width)

    def nbytes(self) -> int:
        """Device memory held by the band, bytes."""
        return self.m_dwdx.capacity


@wp.func
def _band_clear(i: int, half: int, width: int, n: int, column_major: int, zero: Any, band: wp.array2d(dtype=Any)):
    f = band_start(i, n, half, width)
    for k in range(width):
        if column_major != 0:
            band[k, i] = zero
        else:
            band[i, k] = zero
    return f


@wp.func
def _band_put(i: int, j: int, f: int, w: Any, column_major: int, band: wp.array2d(dtype=Any)):
    if column_major != 0:
        band[j - f, i] = w
    else:
        band[i, j - f] = w


@wp.func
def _pair_weight(i: int, j: int, x: wp.array(dtype=Any), kind: int, inv_h: Any, grad_scale: Any,
                 mass: wp.array(dtype=Any), zero: Any):
    # geometry may be float64 and the band float32
    return type(zero)(mass[j] * kernel_dwdx(x[i], x[j], kind, inv_h, grad_scale))


def build_band(x: wp.array, points: wp.array, radius: float, kind: int, h: float, grad_scale: float,
               mass: wp.array, search: str, geometry_scalar, band_scalar, device, column_major: bool,
               grid=None) -> NeighbourBand:
    """Search once and store the neighbours of particles sorted by x as a :class:`NeighbourBand`.

    Args:
        x, points: positions as scalars and as vec3 (y = z = 0), m, in ``geometry_scalar``.
        radius: kernel support, m.  kind: kernel id.  h: smoothing length, m.
        grad_scale: sigma_1 / h^2, 1/m^2.  mass: m_j, kg, in ``geometry_scalar``.
        search: ``"hashgrid"`` or ``"allpairs"``.
        band_scalar: precision of the stored weights (the run's).
        grid: an already built hash grid to reuse (optional).

    Raises ValueError if a neighbour set is not a contiguous run of indices
    (the particles were not sorted by x).
    """
    n = x.shape[0]
    g = geometry_scalar
    k = _search_kernels(search)
    head, grid = _search_head(search, x, points, radius, g, device, grid)
    lo = wp.empty(n, dtype=wp.int32, device=device)
    span = wp.empty(n, dtype=wp.int32, device=device)
    gaps = wp.zeros(1, dtype=wp.int32, device=device)
    wp.launch(k["band_extent"], n, inputs=head, outputs=[lo, span, gaps], device=device)
    if int(gaps.numpy()[0]):
        raise ValueError("neighbour sets are not contiguous runs of indices: particles must be sorted by x")
    lo_h, span_h = lo.numpy(), span.numpy()
    counts = span_h - 1
    idx = np.arange(n)
    half = int(max(np.max(idx - lo_h, initial=0), np.max(lo_h + span_h - 1 - idx, initial=0)))
    width = min(2 * half + 1, n)
    shape = (width, n) if column_major else (n, width)
    band = wp.empty(shape, dtype=band_scalar, device=device)
    wp.launch(k["fill_band"], n, inputs=head + [kind, g(1.0 / h), g(grad_scale), mass, half, width, int(column_major),
                                        band_scalar(0.0)], outputs=[band], device=device)
    wp.synchronize_device(device)  # the kernels have run before a grid made here is dropped
    return NeighbourBand(band, half, width, column_major, counts)
