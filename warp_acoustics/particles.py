"""Particle sets: positions, volumes and masses, and which source zone drives each particle."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from . import validation
from .errors import ConfigError
from .sources import SourceZone


@dataclass
class Particles:
    """A 1D particle set on the host (float64), before it is copied to a device.

    Attributes:
        x: positions, m, shape (N,), ascending.
        volume: particle volumes (lengths in 1D), m, shape (N,).
        zone_of: index into ``zones`` of the zone driving each particle, -1 if
            free, -2 for a wall's ghost (boundaries.py), int32, shape (N,).
        zones: the source zones.
    """

    x: np.ndarray
    volume: np.ndarray
    zone_of: np.ndarray
    zones: Sequence[SourceZone] = field(default_factory=tuple)

    @property
    def n(self) -> int:
        """Number of particles."""
        return int(self.x.shape[0])

    @property
    def free(self) -> np.ndarray:
        """Mask of the particles that the equations evolve (neither driven nor a wall's ghost)."""
        return self.zone_of == -1

    def mass(self, rho0: float) -> np.ndarray:
        """m_i = rho0 V_i, kg per unit cross-section."""
        return rho0 * self.volume


def lattice(x_min: float, x_max: float, dx: float, zones: Sequence[SourceZone] = (),
            jitter: float = 0.0, seed: int = 0) -> Particles:
    """Particles at x = j dx for every integer j with x_min <= j dx <= x_max.

    Anchoring the lattice at x = 0 puts a free particle exactly where a wave
    enters at x = 0. ``jitter`` displaces each particle by a uniform random
    fraction of dx in [-jitter, jitter] (for disorder studies); volumes then
    follow the Voronoi lengths so that the masses still sum to rho0 * length.
    """
    dx = validation.positive("dx", dx)
    x_min = validation.finite("x_min", x_min)
    x_max = validation.finite("x_max", x_max)
    if not x_max > x_min:
        raise ConfigError("x_max", f"must exceed x_min ({x_min} m), got {x_max} m")
    jitter = validation.non_negative("jitter", jitter)
    seed = validation.integer("seed", seed, 0)
    for zone in zones:
        validation.instance("zones", zone, SourceZone)
    if jitter >= 0.5:
        raise ConfigError("jitter", f"must be in [0, 0.5) of dx so particles keep their order, got {jitter}")
    j0 = math.ceil(x_min / dx - 1e-9)
    j1 = math.floor(x_max / dx + 1e-9)
    n = j1 - j0 + 1
    if n < 2:
        raise ConfigError("dx", f"leaves {n} particle(s) in [{x_min}, {x_max}] m; need at least 2")
    if n > 2**31 - 1:
        raise ConfigError("dx", f"gives {n} particles, more than the 2^31-1 this solver indexes")
    x = (j0 + np.arange(n, dtype=np.float64)) * dx
    if jitter > 0.0:
        rng = np.random.default_rng(seed)
        x = x + rng.uniform(-jitter, jitter, size=n) * dx
    edges = np.concatenate(([x[0] - 0.5 * (x[1] - x[0])], 0.5 * (x[1:] + x[:-1]), [x[-1] + 0.5 * (x[-1] - x[-2])]))
    volume = np.diff(edges)
    zone_of = np.full(n, -1, dtype=np.int32)
    for z_index, zone in enumerate(zones):
        inside = zone.contains(x)
        if np.any(zone_of[inside] >= 0):
            raise ConfigError("zones", "source zones overlap")
        zone_of[inside] = z_index
    return Particles(x, volume, zone_of, tuple(zones))
