"""Neighbours of an exact square or cubic lattice at fixed index offsets: no index array, one weight per offset.

On the lattice x_i = lo + (ix, iy, iz) dx (particle index i = ix + nx (iy + ny iz),
geometry.box_lattice), the neighbours of every particle sit at the same integer
offsets o = (ox, oy, oz) with 0 < |o| dx < support, and, all volumes being equal,
the pair weight depends on the offset alone:

    w_o = m ∇_i W(x_i - x_j) = m dW/dr(|o| dx) (-o dx) / (|o| dx),    x_j = x_i + o dx.

So the structure stores K offsets and K weights — a few kB whatever N — and the
loop computes j from i: on a periodic axis the index wraps, on an open axis an
offset that leaves the lattice is skipped (the particle near an open face has
a truncated support, exactly as the CSR list would store it). A particle at
least one support from every face — most of them — takes the short way,
j = i + ox + nx (oy + ny oz), with no wrapping or test per neighbour. Offsets are
sorted by (oz, oy, ox), so an interior row is summed in ascending j, the order
of the CSR rows. The compile-time K lets the compiler unroll the loop.

The gradient correction on a fully periodic lattice scales every weight by
the same L = M^-1 (the lattice moment is the same on every particle); on a
lattice with open axes it varies near the faces, and the CSR list is used.
"""

from typing import Any

import numpy as np
import warp as wp

_STRUCTS = {}
_LOOPS = {}


def arrays_type(dim: int, scalar, ncomp: int = None):
    """The ``wp.struct`` the lattice loop reads; its weights have ``ncomp`` components (default ``dim``)."""
    ncomp = dim if ncomp is None else int(ncomp)
    key = (dim, scalar, ncomp)
    if key not in _STRUCTS:
        vec = wp.types.vector(ncomp, scalar)

        @wp.struct
        class LatticeArrays:
            shape: wp.vec3i
            periodic: wp.vec3i
            reach: wp.vec3i
            offsets: wp.array(dtype=wp.vec3i)
            linear: wp.array(dtype=wp.int32)
            w: wp.array(dtype=vec)

        _STRUCTS[key] = LatticeArrays
    return _STRUCTS[key]


def lattice_offsets(kernel, h: float, dx: float, dim: int) -> np.ndarray:
    """Integer offsets o (K, 3) with 0 < |o| dx < support, sorted by (oz, oy, ox)."""
    radius = kernel.radius(h) * (1.0 - 1e-9)
    m = int(np.ceil(radius / dx))
    rng = np.arange(-m, m + 1)
    axes = [rng if a < dim else np.zeros(1, dtype=np.int64) for a in range(3)]
    oz, oy, ox = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
    o = np.stack([ox.ravel(), oy.ravel(), oz.ravel()], axis=1)
    r = np.sqrt((o.astype(np.float64) ** 2).sum(axis=1)) * dx
    keep = (r > 0.0) & (r < radius)
    return o[keep].astype(np.int32)


def offset_weights(offsets: np.ndarray, kernel, h: float, dx: float, dim: int, mass: float) -> np.ndarray:
    """w_o = m dW/dr(|o| dx) (-o dx)/|o dx| in float64, shape (K, dim)."""
    d = -offsets[:, :dim].astype(np.float64) * dx
    r = np.sqrt((d**2).sum(axis=1))
    return mass * (kernel.dw_dr(r, h, dim=dim) / r)[:, None] * d


class LatticeStructure:
    """Fixed-offset neighbours of an exact lattice (see the module docstring).

    Attributes:
        arrays: the ``wp.struct`` value (shape, periodic flags, offsets (K,), weights (K,)).
        offsets: host int array (K, 3).  weights: host float64 (K, d), kg/m^(d+1).
        counts: neighbours per particle, host int array (N,).
        key: ("lattice", d, precision, K) for kernel caching.
    """

    kind = "lattice"

    def __init__(self, arrays, offsets, weights, counts, dim, scalar):
        self.arrays = arrays
        self.offsets = offsets
        self.weights = weights
        self.counts = counts
        self.dim = dim
        self.scalar = scalar
        self.key = ("lattice", dim, scalar, int(offsets.shape[0]))
        self.arrays_type = arrays_type(dim, scalar)

    def loop(self, summand, ncomp: int = None):
        """``wp.func (i, nb, a, b, zero)``: Σ over the K offsets of summand(i, j, w_o, a, b), from ``zero``.

        ``ncomp``: the components of the weights ``nb`` holds (default d; a :meth:`table`'s own).
        """
        key = (self.key, summand, ncomp)
        if key not in _LOOPS:
            Arrays = arrays_type(self.dim, self.scalar, ncomp)
            K = int(self.offsets.shape[0])

            @wp.func
            def wrap(j: int, n: int, periodic: int):
                # -1 marks an index that leaves an open axis
                if j < 0 or j >= n:
                    if periodic != 0:
                        return (j + n) % n
                    return -1
                return j

            @wp.func
            def lattice_loop(i: int, nb: Arrays, a: wp.array(dtype=Any), b: wp.array(dtype=Any), zero: Any):
                nx = nb.shape[0]
                ny = nb.shape[1]
                nz = nb.shape[2]
                ix = i % nx
                iy = (i // nx) % ny
                iz = i // (nx * ny)
                m = nb.reach
                s = zero
                if (ix >= m[0] and ix < nx - m[0] and iy >= m[1] and iy < ny - m[1] and iz >= m[2]
                        and iz < nz - m[2]):
                    # every neighbour is on the lattice, unwrapped: j = i + the offset's linear index
                    for k in range(wp.static(K)):
                        s += summand(i, i + nb.linear[k], nb.w[k], a, b)
                else:
                    for k in range(wp.static(K)):
                        o = nb.offsets[k]
                        jx = wrap(ix + o[0], nx, nb.periodic[0])
                        jy = wrap(iy + o[1], ny, nb.periodic[1])
                        jz = wrap(iz + o[2], nz, nb.periodic[2])
                        if jx >= 0 and jy >= 0 and jz >= 0:
                            s += summand(i, jx + nx * (jy + ny * jz), nb.w[k], a, b)
                return s

            _LOOPS[key] = lattice_loop
        return _LOOPS[key]

    def scale_weights(self, matrix: np.ndarray) -> None:
        """Replace every weight w_o by matrix @ w_o (the gradient correction of a periodic lattice)."""
        self.weights = self.weights @ np.asarray(matrix, dtype=np.float64).T
        vec = wp.types.vector(self.dim, self.scalar)
        self.arrays.w = wp.array(self.weights, dtype=vec, device=self.arrays.w.device)

    def set_weights(self, weights: np.ndarray) -> None:
        """Replace the per-offset weights by ``weights`` (K, d) float64 (e.g. physics/high_order.py's fitted ones)."""
        self.weights = np.ascontiguousarray(weights, dtype=np.float64).reshape(self.offsets.shape[0], self.dim)
        vec = wp.types.vector(self.dim, self.scalar)
        self.arrays.w = wp.array(self.weights, dtype=vec, device=self.arrays.w.device)

    def nbytes(self) -> int:
        return self.arrays.offsets.capacity + self.arrays.linear.capacity + self.arrays.w.capacity

    def table(self, values: np.ndarray):
        """The loop's ``nb`` with the same neighbours and per-offset weights ``values`` (K, c) in place of w_o
        (for :meth:`loop` with ``ncomp=c``): what another equation sums with its own pair weights."""
        values = np.ascontiguousarray(values, dtype=np.float64).reshape(self.offsets.shape[0], -1)
        a = self.arrays
        out = arrays_type(self.dim, self.scalar, values.shape[1])()
        out.shape, out.periodic, out.reach, out.offsets, out.linear = a.shape, a.periodic, a.reach, a.offsets, a.linear
        out.w = wp.array(values, dtype=wp.types.vector(values.shape[1], self.scalar), device=a.w.device)
        return out


def _counts(shape, periodic, offsets) -> np.ndarray:
    # neighbours per particle: offsets that stay on the lattice along every open axis
    idx = np.indices(shape[::-1]).reshape(3, -1)[::-1]          # (3, N): ix, iy, iz with ix fastest
    ok = np.ones((offsets.shape[0], idx.shape[1]), dtype=bool)
    for a in range(3):
        if not periodic[a]:
            j = idx[a][None, :] + offsets[:, a][:, None]
            ok &= (j >= 0) & (j < shape[a])
    return ok.sum(axis=0).astype(np.int64)


def build_lattice(shape, periodic, dim: int, dx: float, volume: float, rho0: float, kernel, h: float, scalar,
                  device) -> LatticeStructure:
    """The :class:`LatticeStructure` of a ``dim``-dimensional lattice ``shape`` (nx, ny, nz), ``periodic`` per axis."""
    shape = tuple(int(v) for v in shape) + (1,) * (3 - len(shape))
    periodic = tuple(bool(p) for p in periodic) + (False,) * (3 - len(periodic))
    offsets = lattice_offsets(kernel, h, dx, dim)
    weights = offset_weights(offsets, kernel, h, dx, dim, rho0 * volume)
    arrays = arrays_type(dim, scalar)()
    arrays.shape = wp.vec3i(*shape)
    arrays.periodic = wp.vec3i(*[int(p) for p in periodic])
    arrays.offsets = wp.array(offsets, dtype=wp.vec3i, device=device)
    reach = np.abs(offsets).max(axis=0) if offsets.size else np.zeros(3, dtype=np.int32)
    arrays.reach = wp.vec3i(*[int(v) for v in reach])
    linear = offsets[:, 0] + shape[0] * (offsets[:, 1] + shape[1] * offsets[:, 2])
    arrays.linear = wp.array(linear.astype(np.int32), dtype=wp.int32, device=device)
    arrays.w = wp.array(weights, dtype=wp.types.vector(dim, scalar), device=device)
    return LatticeStructure(arrays, offsets, weights, _counts(shape, periodic, offsets), dim, scalar)
