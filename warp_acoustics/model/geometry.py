"""Particle sets in 1, 2 and 3 dimensions: boxes, lattices, jitter, volumes.

A :class:`Box` is an axis-aligned domain, each axis periodic or not. A
:class:`ParticleSet` holds positions of shape (N, d) in float64 with one volume
per particle (length, area or volume in d = 1, 2, 3). :func:`box_lattice`
fills a box with a square (2D) or cubic (3D) lattice of spacing dx:

* a periodic axis of length L holds n = L / dx particles (L must be a whole
  number of spacings) at lo + i dx, i = 0 .. n - 1;
* an open axis holds the particles at j dx for every integer j with
  lo <= j dx <= hi — anchored at 0, as the 1D lattice of particles.py is.

Particles are numbered with axis 0 fastest: i = ix + nx (iy + ny iz). On an
exact lattice (no jitter) the set keeps its ``shape`` (nx, ny, nz), which the
lattice neighbour structure (structures/lattice.py) needs to find neighbours
at fixed index offsets. ``jitter`` moves each particle by a uniform random
fraction of dx in [-jitter, jitter] per axis and the lattice shape is dropped; volumes
stay dx^d in 2D/3D (the sum is the box's measure) and in 1D become the particles'
Voronoi lengths (:func:`voronoi_lengths`: half the gaps to both neighbours, an open
end's particle the half gap inside twice), so that the masses follow the spacing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple

import numpy as np

from warp_acoustics import validation
from warp_acoustics.errors import ConfigError

MAX_PARTICLES = 2**31 - 1


@dataclass(frozen=True)
class Box:
    """An axis-aligned domain.

    Attributes:
        lo: lower corner, m, one float per axis.
        hi: upper corner, m, one float per axis (hi > lo).
        periodic: per axis, True where the domain wraps around.
    """

    lo: Tuple[float, ...]
    hi: Tuple[float, ...]
    periodic: Tuple[bool, ...]

    def __post_init__(self):
        if not (len(self.lo) == len(self.hi) == len(self.periodic)) or len(self.lo) not in (1, 2, 3):
            raise ConfigError("dim", f"must be 1, 2 or 3 (lo, hi and periodic of one length), got "
                              f"{len(self.lo)}, {len(self.hi)}, {len(self.periodic)}")
        for a, (lo, hi) in enumerate(zip(self.lo, self.hi)):
            validation.finite(f"box lo[{a}]", lo)
            validation.finite(f"box hi[{a}]", hi)
            if not hi > lo:
                raise ConfigError("box", f"axis {a}: hi ({hi} m) must exceed lo ({lo} m)")

    @property
    def dim(self) -> int:
        """Number of dimensions d."""
        return len(self.lo)

    @property
    def lengths(self) -> np.ndarray:
        """hi - lo per axis, m."""
        return np.asarray(self.hi, dtype=np.float64) - np.asarray(self.lo, dtype=np.float64)

    def period(self) -> np.ndarray:
        """Box length on periodic axes and 0 on open ones, m (what minimum-image code takes)."""
        return np.where(np.asarray(self.periodic, dtype=bool), self.lengths, 0.0)

    def minimum_image(self, dvec: np.ndarray) -> np.ndarray:
        """Displacements ``dvec`` (..., d) wrapped to the nearest periodic image."""
        period = self.period()
        out = np.array(dvec, dtype=np.float64, copy=True)
        for a in range(self.dim):
            if period[a] > 0.0:
                out[..., a] -= period[a] * np.round(out[..., a] / period[a])
        return out


def cube(dim: int, length: float, periodic: bool = True, origin: Optional[Sequence[float]] = None) -> Box:
    """The box [origin, origin + length]^dim (origin defaults to -length/2: centred on 0)."""
    dim = validation.integer("dim", dim, 1)
    if dim > 3:
        raise ConfigError("dim", f"must be 1, 2 or 3, got {dim}")
    length = validation.positive("box", length)
    lo = tuple(float(v) for v in (origin if origin is not None else [-0.5 * length] * dim))
    return Box(lo, tuple(v + length for v in lo), (bool(periodic),) * dim)


@dataclass
class ParticleSet:
    """Particles in d dimensions, on the host in float64.

    Attributes:
        x: positions, m, float64, shape (N, d).
        volume: particle volumes, m^d, float64, shape (N,).
        box: the domain; its periodic axes wrap neighbour pairs.
        shape: lattice shape (nx, ny, nz) padded with 1s, or None when the set
            is not an exact lattice (jittered or irregular).
        dx: nominal spacing, m.
    """

    x: np.ndarray
    volume: np.ndarray
    box: Box
    shape: Optional[Tuple[int, int, int]]
    dx: float

    @property
    def n(self) -> int:
        """Number of particles N."""
        return int(self.x.shape[0])

    @property
    def dim(self) -> int:
        """Number of dimensions d."""
        return int(self.x.shape[1])

    def mass(self, rho0: float) -> np.ndarray:
        """m_i = rho0 V_i, kg (per unit length in 2D, per unit area in 1D)."""
        return rho0 * self.volume

    def validate(self) -> "ParticleSet":
        x, v = np.asarray(self.x), np.asarray(self.volume)
        if x.ndim != 2 or x.shape[1] != self.box.dim:
            raise ConfigError("x", f"must have shape (N, {self.box.dim}), got {x.shape}")
        if x.shape[0] < 2:
            raise ConfigError("dx", f"leaves {x.shape[0]} particle(s); need at least 2")
        if not np.all(np.isfinite(x)):
            raise ConfigError("x", "particle positions must be finite")
        if v.shape != (x.shape[0],) or not np.all(np.isfinite(v) & (v > 0.0)):
            raise ConfigError("volume", f"must be {x.shape[0]} finite volumes > 0 (one per particle)")
        if self.shape is not None:  # an exact lattice: every position its own by construction
            return self
        rows = x[np.lexsort(x.T[::-1])]
        same = np.flatnonzero(np.all(rows[1:] == rows[:-1], axis=1))
        if same.size:  # the pair's distance is 0: its kernel gradient x_ij / r_ij W' is 0 / 0
            raise ConfigError("x", f"two particles stand at one position {tuple(float(c) for c in rows[same[0]])} "
                              "m; every particle needs its own position")
        return self


def _axis_positions(lo: float, hi: float, dx: float, periodic: bool, axis: int) -> np.ndarray:
    if periodic:
        n = (hi - lo) / dx
        if abs(n - round(n)) > 1e-9 * max(1.0, n):
            raise ConfigError("dx", f"a periodic axis must hold a whole number of spacings: axis {axis} is "
                              f"{hi - lo:g} m long, {n:.6g} spacings of {dx:g} m")
        return lo + np.arange(int(round(n)), dtype=np.float64) * dx
    j0 = math.ceil(lo / dx - 1e-9)
    j1 = math.floor(hi / dx + 1e-9)
    if j1 - j0 + 1 > MAX_PARTICLES:  # refused before an array of that length is allocated
        raise ConfigError("dx", f"gives {j1 - j0 + 1} particles along axis {axis}, more than the 2^31-1 this "
                          "solver indexes")
    return (j0 + np.arange(max(j1 - j0 + 1, 0), dtype=np.float64)) * dx


def box_lattice(box: Box, dx: float, jitter: float = 0.0, seed: int = 0) -> ParticleSet:
    """The square/cubic lattice of spacing ``dx`` (m) filling ``box`` (see the module docstring)."""
    validation.instance("box", box, Box)
    dx = validation.positive("dx", dx)
    jitter = validation.non_negative("jitter", jitter)
    seed = validation.integer("seed", seed, 0)
    if jitter >= 0.5:
        raise ConfigError("jitter", f"must be in [0, 0.5) of dx, got {jitter}")
    axes = [_axis_positions(lo, hi, dx, per, a) for a, (lo, hi, per) in
            enumerate(zip(box.lo, box.hi, box.periodic))]
    counts = [a.size for a in axes]
    n = int(np.prod(counts, dtype=np.int64))
    if min(counts) < 2:
        raise ConfigError("dx", f"leaves {min(counts)} particle(s) along an axis of the box; need at least 2")
    if n > MAX_PARTICLES:
        raise ConfigError("dx", f"gives {n} particles, more than the 2^31-1 this solver indexes")
    grids = np.meshgrid(*axes, indexing="ij")
    # axis 0 fastest: transpose so that C order runs over the last index first
    x = np.stack([g.transpose(tuple(range(box.dim))[::-1]).reshape(-1) for g in grids], axis=1)
    shape = tuple(counts) + (1,) * (3 - box.dim)
    if jitter > 0.0:
        rng = np.random.default_rng(seed)
        x = x + rng.uniform(-jitter, jitter, size=x.shape) * dx
        shape = None
        period = box.period()
        for a in range(box.dim):  # keep jittered particles inside a periodic box
            if period[a] > 0.0:
                x[:, a] = box.lo[a] + np.mod(x[:, a] - box.lo[a], period[a])
    volume = np.full(n, dx**box.dim)
    if jitter > 0.0 and box.dim == 1:
        volume = voronoi_lengths(x[:, 0], float(box.period()[0]))
    return ParticleSet(x, volume, box, shape, dx).validate()


def tube(x_min: float, x_max: float, dx: float, jitter: float = 0.0, seed: int = 0,
         periodic: bool = False) -> ParticleSet:
    """The 1D particle set of a tube [x_min, x_max] (m): :func:`box_lattice` of the box along x, open
    (particles at j dx, anchored at 0) or ``periodic``."""
    x_min = validation.finite("x_min", x_min)
    x_max = validation.finite("x_max", x_max)
    if not x_max > x_min:
        raise ConfigError("x_max", f"must exceed x_min ({x_min} m), got {x_max} m")
    return box_lattice(Box((x_min,), (x_max,), (bool(periodic),)), dx, jitter=jitter, seed=seed)


def voronoi_lengths(x: np.ndarray, period: float = 0.0) -> np.ndarray:
    """The 1D Voronoi length of each particle at ``x`` (m, any order): the distance between the midpoints to its
    neighbours along the axis; on an open axis (``period`` 0) an end particle's outer midpoint lies
    half its inner gap outside, on a periodic one (``period`` > 0, m) the gaps wrap and the lengths
    sum to the period."""
    x = np.asarray(x, dtype=np.float64)
    order = np.argsort(x, kind="stable")
    xs = x[order]
    if period > 0.0:
        xs = np.concatenate(([xs[-1] - period], xs, [xs[0] + period]))
        edges = 0.5 * (xs[1:] + xs[:-1])
    else:
        edges = np.concatenate(([xs[0] - 0.5 * (xs[1] - xs[0])], 0.5 * (xs[1:] + xs[:-1]),
                                [xs[-1] + 0.5 * (xs[-1] - xs[-2])]))
    out = np.empty_like(x)
    out[order] = np.diff(edges)
    return out
