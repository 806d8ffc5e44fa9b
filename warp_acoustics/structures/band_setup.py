"""Neighbour search: which particles j lie within the kernel support of particle i.

Two searches give the same sets:

* ``hashgrid`` — ``wp.HashGrid`` cell lists, O(N) (Warp's grid returns candidates
  from nearby cells, and cell indices wrap modulo the grid dims, so every
  candidate's distance is tested);
* ``allpairs`` — every pair tested, O(N^2), the search the paper used.

Each search owns one candidate loop (structures/band_search.py); the set-up
kernels here are that loop with a visitor each — the row's extent, put a weight
into the band — so none repeats the loop.

Because particles do not move in linear acoustics, the band searches once:
:func:`build_band_rows` stores the weights of particles sorted by x (d = 1) as a band
(structures/band_rows.py), which the band structure of the solver
(structures/band.py) streams through.
"""

from typing import Any

import numpy as np
import warp as wp

from warp_acoustics.structures.band_rows import BandRows, band_start
from warp_acoustics.structures.band_search import SEARCH_TYPES, BandSearch, pair_weight


# -- the set-up's visitors: what each set-up kernel does with a neighbour j of i --


@wp.func
def _extent(i: int, j: int, nb: Any, e: wp.vec3i, unused: Any, unused2: Any):
    # (lowest j, highest j, how many)
    return wp.vec3i(wp.min(e[0], j), wp.max(e[1], j), e[2] + 1)


_SETUP = {}


def _setup_kernels(search: BandSearch, band_scalar=None, column_major: bool = False) -> dict:
    """The set-up kernels of ``search``: its one candidate loop with the visitors above.

    ``band_extent`` (each row's lowest and highest j, and whether the row is a
    contiguous run) and, given the band's precision and layout, ``fill_band`` (the weights
    m_j ∂W_ij/∂x_i of the band). Typed for the search's precision, cached.
    """
    key = (search.key, band_scalar, bool(column_major))
    if key in _SETUP:
        return _SETUP[key]
    Arrays = search.arrays_type
    extent_loop = search.candidates(_extent)

    @wp.kernel(module="unique")
    def band_extent(nb: Arrays, lo: wp.array(dtype=wp.int32), span: wp.array(dtype=wp.int32),
                    gaps: wp.array(dtype=wp.int32)):
        i = wp.tid()
        e = extent_loop(i, nb, wp.vec3i(i, i, 0), lo, lo)
        lo[i] = e[0]
        span[i] = e[1] - e[0] + 1
        if e[2] != e[1] - e[0]:  # a contiguous run a..b holds b - a indices besides i
            wp.atomic_add(gaps, 0, 1)

    kernels = dict(band_extent=band_extent)
    if band_scalar is not None:
        bs = band_scalar
        CM = bool(column_major)

        @wp.func
        def put(i: int, j: int, nb: Arrays, f: int, band: wp.array2d(dtype=bs), unused: wp.array2d(dtype=bs)):
            w = bs(pair_weight(i, j, nb))  # geometry may be float64 and the band float32
            if wp.static(CM):
                band[j - f, i] = w
            else:
                band[i, j - f] = w
            return f

        put_loop = search.candidates(put)

        @wp.kernel(module="unique")
        def fill_band(nb: Arrays, half: int, width: int, band: wp.array2d(dtype=bs)):
            i = wp.tid()
            f = band_start(i, nb.x.shape[0], half, width)
            for k in range(width):
                if wp.static(CM):
                    band[k, i] = bs(0.0)
                else:
                    band[i, k] = bs(0.0)
            put_loop(i, nb, f, band, band)

        kernels["fill_band"] = fill_band
    _SETUP[key] = kernels
    return kernels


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


def make_search(search: str, x: wp.array, points: wp.array, radius: float, kind: int, h: float,
                grad_scale: float, mass, scalar, device, grid=None) -> BandSearch:
    """The :class:`structures.band_search.BandSearch` ``search`` over ``x`` (and ``points``, its vec3 form),
    building the hash grid unless one is given; ``mass`` None: unit masses are not needed (lists)."""
    if search == "hashgrid" and grid is None:
        grid = make_hash_grid(points, radius, scalar, device)
    if mass is None:
        mass = wp.zeros(1, dtype=scalar, device=device)
    return SEARCH_TYPES[search](x, points, radius, kind, h, grad_scale, mass, scalar,
                                grid=grid if search == "hashgrid" else None)


def build_band_rows(x: wp.array, points: wp.array, radius: float, kind: int, h: float, grad_scale: float,
               mass: wp.array, search: str, geometry_scalar, band_scalar, device, column_major: bool,
               grid=None) -> BandRows:
    """Search once and store the neighbours of particles sorted by x as a :class:`structures.band_rows.BandRows`.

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
    nb = make_search(search, x, points, radius, kind, h, grad_scale, mass, geometry_scalar, device, grid)
    k = _setup_kernels(nb, band_scalar, column_major)
    lo = wp.empty(n, dtype=wp.int32, device=device)
    span = wp.empty(n, dtype=wp.int32, device=device)
    gaps = wp.zeros(1, dtype=wp.int32, device=device)
    wp.launch(k["band_extent"], n, inputs=[nb.arrays], outputs=[lo, span, gaps], device=device)
    if int(gaps.numpy()[0]):
        raise ValueError("neighbour sets are not contiguous runs of indices: particles must be sorted by x")
    lo_h, span_h = lo.numpy(), span.numpy()
    counts = span_h - 1
    idx = np.arange(n)
    half = int(max(np.max(idx - lo_h, initial=0), np.max(lo_h + span_h - 1 - idx, initial=0)))
    width = min(2 * half + 1, n)
    shape = (width, n) if column_major else (n, width)
    band = wp.empty(shape, dtype=band_scalar, device=device)
    wp.launch(k["fill_band"], n, inputs=[nb.arrays, half, width], outputs=[band], device=device)
    wp.synchronize_device(device)  # the kernels have run before a grid made here is dropped
    return BandRows(band, half, width, column_major, counts)
