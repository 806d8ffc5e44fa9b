"""The band's 1D set-up searches: the neighbours j of each particle i of a sorted 1D set, found once.

Two searches visit the candidates j of particle i and keep those with j != i
within the kernel support (the hash grid's candidates must be tested: cells are
coarse and their indices wrap):

* ``hashgrid`` — a ``wp.HashGrid`` over the positions as vec3 (y = z = 0);
* ``allpairs`` — every particle, O(N^2), the paper's search.

Each search (a :class:`BandSearch` subclass) owns ONE candidate loop,
:meth:`BandSearch.candidates`, which hands every kept j to a visitor
``wp.func (i, j, nb, state, a, b) -> state``; the set-up kernels of structures/band_setup.py
(the rows' extent, the band's weights m_j ∂W_ij/∂x_i of :func:`pair_weight`) are
that loop with their own visitors. The solver's per-call search in any d is
structures/search.py.
"""

from typing import Any

import warp as wp

from warp_acoustics.physics.kernels import dshape_dq


_STRUCTS = {}
_CANDIDATES = {}


@wp.func
def kernel_dwdx(xi: Any, xj: Any, kind: int, inv_h: Any, grad_scale: Any):
    """∂W_ij/∂x_i = dW/dr (x_i - x_j)/r in 1D; ``grad_scale`` = sigma_1 / h^2."""
    dx = xi - xj
    r = wp.abs(dx)
    if r == type(r)(0.0):
        return type(r)(0.0)
    return grad_scale * dshape_dq(kind, 1, r * inv_h) * dx / r


def arrays_type(scalar):
    """The ``wp.struct`` a search reads: the grid, positions, support, kernel and masses in ``scalar``."""
    if scalar not in _STRUCTS:

        @wp.struct
        class SearchArrays:
            grid: wp.uint64
            points: wp.array(dtype=wp.types.vector(3, scalar))
            x: wp.array(dtype=scalar)
            radius: scalar
            kind: int
            inv_h: scalar
            grad_scale: scalar
            mass: wp.array(dtype=scalar)

        _STRUCTS[scalar] = SearchArrays
    return _STRUCTS[scalar]


@wp.func
def pair_weight(i: int, j: int, nb: Any):
    """m_j ∂W_ij/∂x_i from the positions."""
    return nb.mass[j] * kernel_dwdx(nb.x[i], nb.x[j], nb.kind, nb.inv_h, nb.grad_scale)


class BandSearch:
    """A 1D search over particles ``x`` (see the module docstring): a subclass gives its candidate loop.

    Attributes:
        search: ``hashgrid`` or ``allpairs``.
        arrays: the ``wp.struct`` value the loops read.
        grid: the ``wp.HashGrid`` (hashgrid; kept alive with the structure), else None.
        key: (search, precision), what compiled kernels depend on.
    """

    search = None  # the subclass's name

    def __init__(self, x: wp.array, points: wp.array, radius: float, kernel_kind: int, h: float,
                 grad_scale: float, mass: wp.array, scalar, grid=None):
        self.scalar = scalar
        self.grid = grid
        self.key = (self.search, scalar)
        self.arrays_type = arrays_type(scalar)
        a = self.arrays_type()
        a.grid = wp.uint64(grid.id if grid is not None else 0)  # all-pairs ignores the grid
        a.points, a.x, a.mass = points, x, mass
        a.radius, a.kind, a.inv_h, a.grad_scale = scalar(radius), int(kernel_kind), scalar(1.0 / h), scalar(grad_scale)
        self.arrays = a

    def candidates(self, visit):
        """``wp.func (i, nb, state, a, b)``: state = visit(i, j, nb, state, a, b) for every j != i within the
        support, in the search's order (ascending j for sorted positions), returning the last state."""
        key = (self.key, visit)
        if key not in _CANDIDATES:
            _CANDIDATES[key] = self._candidate_loop(visit)
        return _CANDIDATES[key]

    def _candidate_loop(self, visit):
        raise NotImplementedError

    def nbytes(self) -> int:
        """Device memory held besides the positions ``x`` (the particle set's): the vec3 points and the
        masses (the grid's cells not counted), bytes."""
        a = self.arrays
        return a.points.capacity + a.mass.capacity


class HashGridSearch(BandSearch):
    """Candidates from the ``wp.HashGrid`` cells around x_i, each tested."""

    search = "hashgrid"

    def _candidate_loop(self, visit):
        Arrays = self.arrays_type

        @wp.func
        def grid_candidates(i: int, nb: Arrays, state: Any, a: Any, b: Any):
            xi = nb.x[i]
            st = state
            for j in wp.hash_grid_query(nb.grid, nb.points[i], nb.radius):
                if j != i and wp.abs(nb.x[j] - xi) < nb.radius:
                    st = visit(i, j, nb, st, a, b)
            return st

        return grid_candidates


class AllPairsSearch(BandSearch):
    """Every particle a candidate, each tested: O(N^2), the paper's search and the reference."""

    search = "allpairs"

    def _candidate_loop(self, visit):
        Arrays = self.arrays_type

        @wp.func
        def all_candidates(i: int, nb: Arrays, state: Any, a: Any, b: Any):
            xi = nb.x[i]
            st = state
            for j in range(nb.x.shape[0]):
                if j != i and wp.abs(nb.x[j] - xi) < nb.radius:
                    st = visit(i, j, nb, st, a, b)
            return st

        return all_candidates


SEARCH_TYPES = {c.search: c for c in (HashGridSearch, AllPairsSearch)}
SEARCHES = tuple(SEARCH_TYPES)
