"""The 1D band: neighbours of particles sorted by x at contiguous indices, pair weights stored.

In 1D the particles within a distance of x_i are a contiguous run of indices
once the particles are sorted by x. Row i of the band is the run of ``width``
indices centred on i, j = first_i + k with first_i = clamp(i - half, 0, N - width)
(:func:`band_start`), which holds all of i's neighbours: no index is stored,
only the weights. Entries that are not neighbours (i itself among them) carry
weight 0 and add nothing to any sum. The compile-time width lets the compiler
unroll the loop; ``column_major`` stores weight k of particle i at [k, i]
(adjacent GPU threads then read adjacent words; the CPU, one thread streaming a
whole row, prefers [i, k]).

The loop (:func:`open_band_loop`) is Σ_{k < width} summand(i, first_i + k, w[i, k], a, b).
The band is built by band_setup.build_band_rows (a :class:`BandRows` of the weights) and run
as the solver's band structure (structures/band.py).
"""

from typing import Any

import numpy as np
import warp as wp

_WEIGHT_FUNCS = {}


@wp.func
def band_start(i: int, n: int, half: int, width: int):
    """First index of particle i's neighbour band: the ``width`` indices centred on i, clamped to [0, n)."""
    return wp.max(0, wp.min(i - half, n - width))


def band_weight(column_major: bool):
    """The device function ``weight(table, i, k)``: band entry k of particle i in either layout."""
    CM = bool(column_major)
    if CM not in _WEIGHT_FUNCS:

        @wp.func
        def weight(table: wp.array2d(dtype=Any), i: int, k: int):
            if wp.static(CM):
                return table[k, i]
            return table[i, k]

        _WEIGHT_FUNCS[CM] = weight
    return _WEIGHT_FUNCS[CM]


def open_band_loop(summand, arrays, half: int, width: int, column_major: bool):
    """The band's loop over row i of an open set, Σ_{k < width} summand(i, first_i + k, w[i, k], a, b) with
    first_i = :func:`band_start`: a ``wp.func (i, nb, a, b, zero)`` reading ``nb`` of the struct type
    ``arrays`` (its ``w`` table in either layout and ``n``): structures/band.py's loop on an open axis."""
    W, H = int(width), int(half)
    weight = band_weight(column_major)

    @wp.func
    def band_loop(i: int, nb: arrays, a: wp.array(dtype=Any), b: wp.array(dtype=Any), zero: Any):
        s = zero
        j0 = band_start(i, nb.n, wp.static(H), wp.static(W))
        for k in range(wp.static(W)):
            s += summand(i, j0 + k, weight(nb.w, i, k), a, b)
        return s

    return band_loop

class BandRows:
    """Neighbours of sorted 1D particles as index bands, with pair weights m_j ∂W_ij/∂x_i.

    Attributes:
        m_dwdx: run precision, shape (N, width), or (width, N) when ``column_major``:
            m_j ∂W_ij/∂x_i for j = first_i + k, kg/m^2 (1D).
        half: the largest |j - i| of any neighbour pair.
        width: band width, 2 half + 1 (or N if fewer particles).
        column_major: layout flag.
        counts: neighbours of each particle (host int array, shape (N,)); since
            a particle's neighbours fill its run, this is the run length - 1.
        key: ("band", width, half, column_major, precision).
    """

    kind = "band"

    def __init__(self, m_dwdx: wp.array, half: int, width: int, column_major: bool, counts: np.ndarray):
        self.m_dwdx = m_dwdx
        self.half = int(half)
        self.width = int(width)
        self.column_major = bool(column_major)
        self.counts = counts
        self.scalar = m_dwdx.dtype
        self.key = ("band", self.width, self.half, self.column_major, self.scalar)

    def arrays(self):
        """The loop's argument for the pair weights m_j ∂W_ij/∂x_i."""
        return self.table(self.m_dwdx)

    def first(self) -> np.ndarray:
        """first_i of every row (host int array), as the loop computes it."""
        n = self.counts.shape[0]
        return np.clip(np.arange(n) - self.half, 0, n - self.width)

    def nbytes(self) -> int:
        """Device memory held by the band, bytes."""
        return self.m_dwdx.capacity
