"""Image sources of a shoebox room (Allen & Berkley 1979): the exact field of a monopole between plane walls.

The room is [0, L_x] x [0, L_y] x [0, L_z] (d = 1, 2 or 3 axes). Mirroring the source x_s in its walls gives,
per axis a, the image coordinates

    x'_a = (1 - 2 q) x_s,a + 2 n L_a,   q in {0, 1}, n integer,

whose path to a receiver meets the low wall (x_a = 0) |n - q| times and the high wall (x_a = L_a) |n| times.
With a reflection coefficient R per wall, the image's amplitude is the product over the axes of
R_low^|n - q| R_high^|n|; its pressure at the receiver is the free field of the source from the image's
position (physics/analytic.monopole_pressure, 3D: rho0 Q'(t - r/c0) / (4 pi r)). For rigid walls (R = +1)
and pressure-release walls (R = -1) the sum is exact: it is the image principle the mirror walls of
model/boundaries.py discretise. A wall given as a callable R(cos θ) (θ the angle of incidence of the image's
path on that wall, cos θ = |x'_a - x_r,a| / r, the same at every reflection off the walls of axis a) gives the
plane-wave approximation of a locally reacting wall; constants are angle-independent.

``walls``: {(axis, side): R} with side "low" or "high"; walls left out are rigid (R = 1).
"""

from __future__ import annotations

import math
from typing import Callable, Mapping, Optional, Union

import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.physics import analytic

Reflection = Union[float, Callable[[np.ndarray], np.ndarray]]


def _coefficient(walls: Optional[Mapping], axis: int, side: str, cos_theta: np.ndarray) -> np.ndarray:
    r = 1.0 if walls is None else walls.get((axis, side), 1.0)
    return np.asarray(r(cos_theta) if callable(r) else np.full_like(cos_theta, float(r)), dtype=np.float64)


def image_sources(lengths, position, receiver, r_max: float, walls: Optional[Mapping] = None) -> tuple:
    """(positions (I, d) m, amplitudes (I,), distances (I,) m) of the images within ``r_max`` (m) of ``receiver``.

    lengths (d,) m: the room; position, receiver (d,) m inside it; walls: see the module doc.
    """
    lengths = np.asarray(lengths, dtype=np.float64)
    xs = np.asarray(position, dtype=np.float64)
    xr = np.asarray(receiver, dtype=np.float64)
    dim = lengths.size
    if xs.shape != (dim,) or xr.shape != (dim,) or np.any(lengths <= 0):
        raise ConfigError("lengths", f"must be {dim} lengths > 0 with a source and a receiver of {dim} coordinates")
    for name, x in (("position", xs), ("receiver", xr)):
        if np.any(x < 0) or np.any(x > lengths):
            raise ConfigError(name, f"{tuple(x)} lies outside the room {tuple(lengths)}")
    axes = []  # per axis: coordinates (K,), low counts (K,), high counts (K,)
    for a in range(dim):
        n_max = int(math.ceil((r_max + lengths[a]) / (2.0 * lengths[a]))) + 1
        coord, low, high = [], [], []
        for n in range(-n_max, n_max + 1):
            for q in (0, 1):
                coord.append((1 - 2 * q) * xs[a] + 2 * n * lengths[a])
                low.append(abs(n - q))
                high.append(abs(n))
        c = np.array(coord)
        keep = np.abs(c - xr[a]) <= r_max
        axes.append((c[keep], np.array(low)[keep], np.array(high)[keep]))
    grids = np.meshgrid(*[np.arange(ax[0].size) for ax in axes], indexing="ij")
    idx = [g.ravel() for g in grids]
    pos = np.stack([axes[a][0][idx[a]] for a in range(dim)], axis=1)
    dist = np.linalg.norm(pos - xr, axis=1)
    inside = dist <= r_max
    pos, dist, idx = pos[inside], dist[inside], [i[inside] for i in idx]
    amp = np.ones(dist.size)
    for a in range(dim):
        cos_t = np.abs(pos[:, a] - xr[a]) / np.maximum(dist, 1e-300)
        amp *= (_coefficient(walls, a, "low", cos_t) ** axes[a][1][idx[a]]
                * _coefficient(walls, a, "high", cos_t) ** axes[a][2][idx[a]])
    return pos, amp, dist


def image_pressure(receivers, t, source, lengths, rho0: float, c0: float, walls: Optional[Mapping] = None) -> np.ndarray:
    """p (T, M) Pa at ``receivers`` (M, d) m and times ``t`` (T,) s: Σ over the images of ``source``
    (a fixed model/point_sources.PointSource) of the free field from each (analytic.monopole_pressure)."""
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    receivers = np.atleast_2d(np.asarray(receivers, dtype=np.float64))
    dim = receivers.shape[1]
    out = np.zeros((t.size, receivers.shape[0]))
    r_max = c0 * float(t.max()) + _reach(source, c0)
    for m, xr in enumerate(receivers):
        _, amp, dist = image_sources(lengths, source.position, xr, r_max, walls)
        for k in range(0, dist.size, 512):
            d, a = dist[k:k + 512], amp[k:k + 512]
            out[:, m] += np.array([np.sum(a * analytic.monopole_pressure(d, ti, source, rho0, c0, dim)) for ti in t])
    return out


def _reach(source, c0: float) -> float:
    """How far, m, beyond c0 t an image still contributes: the pulse's duration (a Gaussian's 6 widths) times c0."""
    return c0 * (source.delay + 6.0 / (math.pi * source.frequency))


__all__ = ["image_sources", "image_pressure"]
