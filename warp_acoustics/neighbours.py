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

from .equations import kernel_dwdx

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

    @property
    def n_pairs(self) -> int:
        """Number of stored (i, j) pairs."""
        return self.nbr.shape[0]

    def counts(self) -> np.ndarray:
        """Neighbours per particle, as a NumPy int array."""
        return np.diff(self.offsets.numpy())


@wp.kernel
def _count_grid(grid: wp.uint64, points: wp.array(dtype=Any), x: wp.array(dtype=Any), radius: Any,
                counts: wp.array(dtype=wp.int32)):
    i = wp.tid()
    n = int(0)
    for j in wp.hash_grid_query(grid, points[i], radius):
        if j != i and wp.abs(x[j] - x[i]) < radius:
            n += 1
    counts[i] = n


@wp.kernel
def _count_allpairs(x: wp.array(dtype=Any), radius: Any, counts: wp.array(dtype=wp.int32)):
    i = wp.tid()
    n = int(0)
    for j in range(x.shape[0]):
        if j != i and wp.abs(x[j] - x[i]) < radius:
            n += 1
    counts[i] = n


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


@wp.kernel
def _fill_grid(grid: wp.uint64, points: wp.array(dtype=Any), x: wp.array(dtype=Any), radius: Any,
               offsets: wp.array(dtype=wp.int32), kind: int, inv_h: Any, grad_scale: Any,
               nbr: wp.array(dtype=wp.int32), dwdx: wp.array(dtype=Any)):
    i = wp.tid()
    k = offsets[i]
    for j in wp.hash_grid_query(grid, points[i], radius):
        if j != i and wp.abs(x[j] - x[i]) < radius:
            nbr[k] = j
            k += 1
    _fill_gradients(i, offsets[i], k, nbr, x, kind, inv_h, grad_scale, dwdx)


@wp.kernel
def _fill_allpairs(x: wp.array(dtype=Any), radius: Any, offsets: wp.array(dtype=wp.int32),
                   kind: int, inv_h: Any, grad_scale: Any,
                   nbr: wp.array(dtype=wp.int32), dwdx: wp.array(dtype=Any)):
    i = wp.tid()
    k = offsets[i]
    for j in range(x.shape[0]):
        if j != i and wp.abs(x[j] - x[i]) < radius:
            nbr[k] = j
            k += 1
    _fill_gradients(i, offsets[i], k, nbr, x, kind, inv_h, grad_scale, dwdx)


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
    counts = wp.zeros(n, dtype=wp.int32, device=device)
    r = scalar(radius)
    if search == "hashgrid":
        if grid is None:
            grid = make_hash_grid(points, radius, scalar, device)
        wp.launch(_count_grid, n, inputs=[wp.uint64(grid.id), points, x, r], outputs=[counts], device=device)
    else:
        wp.launch(_count_allpairs, n, inputs=[x, r], outputs=[counts], device=device)
    offsets = wp.zeros(n + 1, dtype=wp.int32, device=device)
    wp.utils.array_scan(counts, offsets[1:], inclusive=True)
    nnz = int(offsets.numpy()[-1])
    nbr = wp.zeros(max(nnz, 1), dtype=wp.int32, device=device)
    dwdx = wp.zeros(max(nnz, 1), dtype=scalar, device=device)
    if search == "hashgrid":
        wp.launch(_fill_grid, n, inputs=[wp.uint64(grid.id), points, x, r, offsets, kind, scalar(1.0 / h),
                                         scalar(grad_scale)], outputs=[nbr, dwdx], device=device)
    else:
        wp.launch(_fill_allpairs, n, inputs=[x, r, offsets, kind, scalar(1.0 / h), scalar(grad_scale)],
                  outputs=[nbr, dwdx], device=device)
    return NeighbourList(offsets, nbr[:nnz] if nnz else nbr[:0], dwdx[:nnz] if nnz else dwdx[:0], search)


@dataclass
class NeighbourTable:
    """Fixed-width neighbour table with the pair weights m_j ∂W_ij/∂x_i.

    Rows shorter than ``width`` are padded with the particle itself and weight 0,
    which adds nothing to either rate.

    Attributes:
        nbr: int32, shape (N, width), or (width, N) when ``column_major``.
        m_dwdx: run precision, same shape: m_j ∂W_ij/∂x_i, kg/m^2 per unit area (1D).
        width: entries per particle (the largest neighbour count).
        column_major: layout flag (see equations.make_ell_kernels).
    """

    nbr: wp.array
    m_dwdx: wp.array
    width: int
    column_major: bool

    def nbytes(self) -> int:
        """Device memory held by the table, bytes."""
        return self.nbr.capacity + self.m_dwdx.capacity


@wp.kernel
def _fill_table(offsets: wp.array(dtype=wp.int32), nbr: wp.array(dtype=wp.int32), dwdx: wp.array(dtype=Any),
                mass: wp.array(dtype=Any), width: int, column_major: int,
                table_nbr: wp.array2d(dtype=wp.int32), table_w: wp.array2d(dtype=Any)):
    i = wp.tid()
    start = offsets[i]
    count = offsets[i + 1] - start
    for k in range(width):
        j = i
        w = type(table_w[0, 0])(0.0)
        if k < count:
            j = nbr[start + k]
            w = mass[j] * dwdx[start + k]
        if column_major != 0:
            table_nbr[k, i] = j
            table_w[k, i] = w
        else:
            table_nbr[i, k] = j
            table_w[i, k] = w


def build_table(nl: NeighbourList, mass: wp.array, scalar, device, column_major: bool) -> NeighbourTable:
    """Pack a :class:`NeighbourList` into a :class:`NeighbourTable` with weights m_j ∂W_ij/∂x_i."""
    n = nl.offsets.shape[0] - 1
    width = max(1, int(nl.counts().max(initial=0)))
    shape = (width, n) if column_major else (n, width)
    t_nbr = wp.empty(shape, dtype=wp.int32, device=device)
    t_w = wp.empty(shape, dtype=scalar, device=device)
    wp.launch(_fill_table, n, inputs=[nl.offsets, nl.nbr, nl.dwdx, mass, width, int(column_major)],
              outputs=[t_nbr, t_w], device=device)
    return NeighbourTable(t_nbr, t_w, width, column_major)
