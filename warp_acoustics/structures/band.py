"""The 1D band as a structure of the d-dimensional solver (d = 1): the 1D fast path in Simulation.

Particles sorted by x (ascending, float64) have the neighbours of i at contiguous
indices: row i of the band is the run of ``width`` = 2 half + 1 indices

    open axis:      j = first_i + k,  first_i = clamp(i - half, 0, N - width)   (structures/band_rows.py)
    periodic axis:  j = (i - half + k) mod N                                      (k = 0 .. width - 1)

with the weights stored, w[i, k] = m_j ∂W_ij/∂x_i (kg/m^2), and no index array;
entries that are not neighbours (i itself among them) hold 0 and add nothing. The
weights are those of the 1D fast path, bit for bit: :func:`band_setup.build_band_rows`
computes them once in float64 (a periodic axis: over the set with its periodic images
appended at both ends, whose rows of the real particles are the wrapped band), stored in
the run's precision. The loop is Σ_{k < width} summand(i, j_k, w[i, k], a, b): the
1D BandRows's loop, with each weight a vector of d = 1 component (the d-dimensional
summands' type; a vec1 is one scalar in memory and in the arithmetic). A periodic
row at least ``half`` from both ends takes the open row's path (no wrapping).

Walls' ghosts (d = 1, ``n_all`` > N; ``lead`` of them below the particles): the band is built
over the sorted union [ghosts of a low wall, particles, ghosts of a high wall] (u-indices
0 .. M - 1, M = N + G), whose rows of the particles are stored (row i of the band is union
row i + lead). The solver keeps the ghosts after the particles, the high wall's first, the
low wall's last (both ascending in x): its order is the union's rotated by ``lead``, so
union index u is the solver's index s = (u - lead) mod M, and the loop is

    walls:          j = first_{i+lead} - lead + k,  plus M where negative

(first as on an open axis, over M). Only the rows within ``half`` of the low wall wrap;
every other row takes the open row's path (contiguous j, no index array, no wrapping).

The pairs (i, j) of the neighbours, in the loop's order, are the per-pair order of
:meth:`Band.host_lists`, :meth:`Band.set_weights` and :meth:`Band.table` (the
gradient correction and the density diffusion, as on the CSR structure).
``column_major`` stores entry k of row i at [k, i] (GPUs), else [i, k].
"""

from typing import Any

import numpy as np
import warp as wp

from warp_acoustics.errors import ConfigError
from warp_acoustics.structures.band_setup import build_band_rows, points_from_x
from warp_acoustics.structures.band_rows import band_start, band_weight, open_band_loop

_STRUCTS = {}
_LOOPS = {}


def arrays_type(dim: int, scalar, ncomp: int = None):
    """The ``wp.struct`` the band loop reads: a (N, width) or (width, N) table of ``ncomp``-vectors, the
    size M of the index space (N, or N + G with walls' ghosts) and ``lead`` (the low wall's ghosts)."""
    ncomp = dim if ncomp is None else int(ncomp)
    key = (scalar, ncomp)
    if key not in _STRUCTS:
        vec = wp.types.vector(ncomp, scalar)

        @wp.struct
        class BandNDArrays:
            w: wp.array2d(dtype=vec)
            n: int
            lead: int

        _STRUCTS[key] = BandNDArrays
    return _STRUCTS[key]


class Band:
    """Neighbours of sorted 1D particles as index bands, for the d-dimensional solver (module docstring).

    Attributes:
        arrays: the loop's argument (weights m_j ∂W_ij/∂x_i as vec1, the run's precision).
        half, width, column_major, periodic: the band's geometry and layout.
        n: rows (the particles); n_all: the index space M (the particles, then the walls' ghosts);
        lead: the low wall's ghosts (union rows before the particles; 0 without).
        counts: neighbours per particle, host int array (N,).
        mask: host bool (N, width): entry k of row i is a neighbour.
        key: ("band", 1, precision, width, half, column_major, periodic, walled) for kernel caching
            (walled: ``lead`` > 0, the loop that wraps the rows next to the low wall).
    """

    kind = "band"
    dim = 1

    def __init__(self, w: wp.array, half: int, width: int, column_major: bool, periodic: bool, mask: np.ndarray,
                 scalar, n_all: int = None, lead: int = 0):
        self.half, self.width = int(half), int(width)
        self.column_major, self.periodic = bool(column_major), bool(periodic)
        self.mask = mask
        self.counts = mask.sum(axis=1).astype(np.int64)
        self.scalar = scalar
        self.n = int(mask.shape[0])
        self.n_all = self.n if n_all is None else int(n_all)
        self.lead = int(lead)
        self.walled = self.lead > 0
        self.key = ("band", 1, scalar, self.width, self.half, self.column_major, self.periodic, self.walled)
        self.arrays_type = arrays_type(1, scalar)
        self.arrays = self._struct(w)

    def _struct(self, w):
        a = arrays_type(1, self.scalar, w.dtype._length_)()
        a.w = w
        a.n = self.n_all
        a.lead = self.lead
        return a

    def columns(self) -> np.ndarray:
        """j of every entry (host int array (N, width)), as the loop computes it."""
        i = np.arange(self.n)[:, None]
        k = np.arange(self.width)[None, :]
        if self.periodic:
            return (i - self.half + k) % self.n
        m, lead = self.n_all, self.lead
        return (np.clip(i + lead - self.half, 0, m - self.width) + k - lead) % m

    def loop(self, summand, ncomp: int = None):
        """``wp.func (i, nb, a, b, zero)``: Σ over row i of summand(i, j, w_ij, a, b), from ``zero``.

        ``ncomp``: the components of the weights ``nb`` holds (default 1; a :meth:`table`'s own).
        """
        key = (self.key, summand, ncomp)
        if key not in _LOOPS:
            Arrays = arrays_type(1, self.scalar, ncomp)
            W, H = self.width, self.half
            weight = band_weight(self.column_major)

            if self.periodic:
                @wp.func
                def band_loop(i: int, nb: Arrays, a: wp.array(dtype=Any), b: wp.array(dtype=Any), zero: Any):
                    s = zero
                    n = nb.n
                    j0 = i - wp.static(H)
                    if j0 >= 0 and j0 + wp.static(W) <= n:
                        for k in range(wp.static(W)):
                            s += summand(i, j0 + k, weight(nb.w, i, k), a, b)
                    else:
                        for k in range(wp.static(W)):
                            j = j0 + k
                            if j < 0:
                                j += n
                            elif j >= n:
                                j -= n
                            s += summand(i, j, weight(nb.w, i, k), a, b)
                    return s
            elif self.walled:
                @wp.func
                def band_loop(i: int, nb: Arrays, a: wp.array(dtype=Any), b: wp.array(dtype=Any), zero: Any):
                    s = zero
                    lead = nb.lead
                    j0 = band_start(i + lead, nb.n, wp.static(H), wp.static(W)) - lead
                    if j0 >= 0:  # the open row's path (the high wall's ghosts follow the particles)
                        for k in range(wp.static(W)):
                            s += summand(i, j0 + k, weight(nb.w, i, k), a, b)
                    else:  # next to the low wall: its ghosts are the last lead indices
                        n = nb.n
                        for k in range(wp.static(W)):
                            j = j0 + k
                            if j < 0:
                                j += n
                            s += summand(i, j, weight(nb.w, i, k), a, b)
                    return s
            else:
                band_loop = open_band_loop(summand, Arrays, H, W, self.column_major)

            _LOOPS[key] = band_loop
        return _LOOPS[key]

    def _dense(self, values: np.ndarray, c: int) -> np.ndarray:
        # per-pair values (P, c) in host_lists order -> the band's table (N, width, c) in its layout
        dense = np.zeros((self.n, self.width, c))
        dense[self.mask] = values
        return np.ascontiguousarray(dense.transpose(1, 0, 2)) if self.column_major else dense

    def _device_array(self, values: np.ndarray):
        values = np.asarray(values, dtype=np.float64).reshape(int(self.counts.sum()), -1)
        c = values.shape[1]
        return wp.array(self._dense(values, c), dtype=wp.types.vector(c, self.scalar), device=self.arrays.w.device)

    def host_lists(self):
        """(offsets (N+1,), nbr (P,), w (P, 1) float64): the neighbours' rows in the loop's order (as the CSR's)."""
        w = self.arrays.w.numpy().astype(np.float64).reshape(self.arrays.w.shape + (1,))
        if self.column_major:
            w = w.transpose(1, 0, 2)
        offsets = np.concatenate([[0], np.cumsum(self.counts)]).astype(np.int32)
        return offsets, self.columns()[self.mask].astype(np.int32), w[self.mask]

    def set_weights(self, w: np.ndarray) -> None:
        """Replace the stored weights (NumPy (P, 1) in :meth:`host_lists` order, e.g. corrected ones)."""
        self.arrays = self._struct(self._device_array(w))

    def table(self, values: np.ndarray):
        """The loop's ``nb`` with the same rows and per-pair weights ``values`` (P, c) in place of w_ij
        (for :meth:`loop` with ``ncomp=c``); the entries that are not neighbours hold 0."""
        return self._struct(self._device_array(values))

    def nbytes(self) -> int:
        return self.arrays.w.capacity


def sorted_along_x(x: np.ndarray) -> bool:
    """Whether positions ``x`` (N, d) are a set the band takes: d = 1, strictly ascending in x."""
    x = np.asarray(x)
    return x.ndim == 2 and x.shape[1] == 1 and bool(np.all(np.diff(x[:, 0]) > 0.0))


def ghost_order(x: np.ndarray, ghost_x: np.ndarray) -> np.ndarray:
    """The order of walls' ghosts (G,) after 1D particles ``x`` (N,) that the band indexes: the high wall's
    ghosts (beyond the particles' largest x), then the low wall's (below their smallest), each ascending in x;
    the particles then the ghosts so ordered are the sorted set rotated (module docstring)."""
    g = np.asarray(ghost_x, dtype=np.float64).reshape(-1)
    low = g < np.min(x)
    return np.lexsort((g, low))


def search_radius(kernel, h: float) -> float:
    """The band's neighbour radius, m: the kernel support shrunk by 1e-9 (particle_setup.search_radius of the fast
    path), so that a pair at exactly the support is no neighbour."""
    return kernel.radius(h) * (1.0 - 1e-9)


def sorted_points(x: np.ndarray, mass: np.ndarray, period: float, radius: float, n_real: int = None) -> tuple:
    """The sorted set a band is built over: (xe (M',) m, me (M',) kg, src (M',) int64, lead).

    ``x`` (M,), ``mass`` (M,) and ``n_real`` as :func:`build_band`'s. ``src``: the index into ``x`` of each
    point, ``lead``: the points before the particles (xe[lead + i] = x[i]). Walls' ghosts (``n_real`` < M):
    the union [low wall's ghosts, particles, high wall's] (the solver's order rotated by ``lead``). A periodic
    axis (``period`` > 0): the particles with their images within two ``radius`` of each end appended in
    order, x_j - period below and x_j + period above (a row of a particle then reaches across the wrap
    through contiguous indices). Otherwise the particles. ConfigError where the particles are not strictly
    ascending.
    """
    x = np.asarray(x, dtype=np.float64).reshape(-1)
    mass = np.asarray(mass, dtype=np.float64).reshape(-1)
    m_all = x.size
    n = m_all if n_real is None else int(n_real)
    if not np.all(np.diff(x[:n]) > 0.0):
        raise ConfigError("structure", "band needs the particles sorted by x (strictly ascending); use csr")
    src = np.arange(m_all, dtype=np.int64)
    if n < m_all:  # walls' ghosts: the sorted set [low wall's, particles, high wall's] is the solver's rotated
        if period > 0.0:
            raise ValueError("walls' ghosts on a periodic axis")
        lead = int(np.sum(x[n:] < x[0]))
        src = np.roll(src, lead)
        if not np.all(np.diff(x[src]) > 0.0):
            raise ValueError("walls' ghosts not in band order (band.ghost_order)")  # the solver's, not the user's
        return x[src], mass[src], src, lead
    if period > 0.0:  # the periodic images within two supports of each end, appended in order
        left = np.nonzero(x > x[-1] - 2.0 * radius)[0]
        right = np.nonzero(x < x[0] + 2.0 * radius)[0]
        xe = np.concatenate([x[left] - period, x, x[right] + period])
        src = np.concatenate([left, src, right])
        return xe, mass[src], src, int(left.size)
    return x, mass, src, 0


def check_periodic_rows(half: int, n: int, lead: int, tail: int) -> None:
    """ConfigError unless a periodic band of ``half`` over ``n`` particles with ``lead`` images below and ``tail``
    above (:func:`sorted_points`) has every particle's row i - half .. i + half within the images: a row
    that would wrap onto itself (the axis too short for the band)."""
    if 2 * half + 1 > n or half > lead or half > tail:
        raise ConfigError("box", "the periodic axis is too short for the band (its rows wrap onto themselves); "
                          "use csr")


def build_band(x: np.ndarray, mass: np.ndarray, period: float, kernel, h: float, scalar, device,
                  search: str = "hashgrid", n_real: int = None) -> Band:
    """The :class:`Band` of 1D particles ``x`` (M,) m, sorted ascending, with masses ``mass`` (M,) kg.

    ``n_real``: the particles (default M); entries n_real .. M - 1 are walls' ghosts in
    :func:`ghost_order` (the band's rows are the particles', its columns index all M).
    ``period``: the box length on a periodic axis, 0 on an open one. The weights are
    :func:`band_setup.build_band_rows`'s (float64 geometry and search ``search``) over the sorted
    set (:func:`sorted_points`: ghosts included, a periodic axis's images appended), stored in ``scalar``.
    ConfigError where the particles are not strictly ascending.
    """
    m_all = np.asarray(x).size
    n = m_all if n_real is None else int(n_real)
    radius = search_radius(kernel, h)
    xe, me, src, lead = sorted_points(x, mass, period, radius, n_real)
    grad_scale = kernel.norm(1) / h**2
    x64 = wp.array(xe, dtype=wp.float64, device=device)
    band = build_band_rows(x64, points_from_x(x64, wp.float64, device), radius, kernel.kind, h, grad_scale,
                      wp.array(me, dtype=wp.float64, device=device), search, wp.float64, scalar, device,
                      column_major=device.is_cuda)
    half, width = band.half, band.width
    w = band.m_dwdx.numpy()
    if band.column_major:
        w = w.T
    first = band.first()
    rows = np.arange(lead, lead + n)
    if period > 0.0:
        check_periodic_rows(half, n, lead, xe.size - lead - n)  # then first[rows] = rows - half
        cols = rows[:, None] - half + np.arange(width)[None, :]
    else:
        cols = first[rows][:, None] + np.arange(width)[None, :]
    w = w[rows]
    r = np.abs(xe[rows[:, None]] - xe[cols])
    mask = (r < radius) & (r > 0.0)
    counts = band.counts[rows]
    if not np.array_equal(mask.sum(axis=1), counts) or np.any(w[~mask] != 0.0):
        raise ValueError("band rows and neighbour sets disagree")  # a broken search: not the user's input
    w = np.ascontiguousarray(w.T) if band.column_major else np.ascontiguousarray(w)
    vec1 = wp.types.vector(1, scalar)
    return Band(wp.array(w[..., None], dtype=vec1, device=device), half, width, band.column_major,
                  period > 0.0, mask, scalar, n_all=m_all, lead=lead if n < m_all else 0)
