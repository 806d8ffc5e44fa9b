"""Source zones: particles whose state is prescribed by an incoming plane wave.

The paper drives the wave by prescribing, at every time level, the exact incoming
wave on the particles of a zone outside the physical domain. A zone carries a
plane wave travelling in ``direction`` (+1: towards +x, -1: towards -x):

    p(x, t)  = A sin(omega t - direction k (x - x_ref)),   k = omega / c0   [Pa]
    δρ(x, t) = p / c0^2                                                  [kg/m^3]
    u(x, t)  = direction p / (rho0 c0)                                   [m/s]

``x_ref`` is where the wave enters the physical domain: its phase there is zero at
t = 0, so the incoming wave front leaves ``x_ref`` at t = 0.

In d dimensions (solver.Simulation, solver/zone_kernels.py) a zone is the same wave in a
slab across the box: x above is the coordinate along the zone's ``axis``, the wave
travels along ±e_axis and u = direction p / (rho0 c0) e_axis (a plane wave entering a
2D duct or a 3D pipe). The 1D solver reads axis 0 only.
"""

from __future__ import annotations

from dataclasses import dataclass
import numpy as np

from warp_acoustics import validation
from warp_acoustics.errors import ConfigError


@dataclass(frozen=True)
class SourceZone:
    """A driven zone between ``x_min`` and ``x_max`` carrying an incoming plane wave.

    The zone's end facing the physical domain is open, so a particle sitting on
    the entry point ``x_ref`` is free: a right-going zone holds
    ``x_min <= x < x_max``, a left-going zone ``x_min < x <= x_max``.

    Attributes:
        x_min: lower end of the zone, m.
        x_max: upper end of the zone, m (exclusive).
        amplitude: pressure amplitude A, Pa (0 switches the zone's wave off but
            keeps its particles fixed at rest, like a closed end).
        omega: angular frequency, rad/s.
        direction: +1 for a wave travelling towards +x, -1 towards -x.
        x_ref: position where the wave's phase is zero at t = 0, m.
        axis: the axis the wave travels along (0: x; 1, 2: y, z in the d-dimensional
            solver); the zone is the slab x_min <= x[axis] < x_max across the box.
    """

    x_min: float
    x_max: float
    amplitude: float
    omega: float
    direction: int
    x_ref: float
    axis: int = 0

    def __post_init__(self):
        validation.finite("zone x_min", self.x_min)
        validation.finite("zone x_max", self.x_max)
        if not self.x_max > self.x_min:
            raise ConfigError("zone", f"x_max ({self.x_max}) must exceed x_min ({self.x_min})")
        validation.non_negative("amplitude", self.amplitude)
        validation.positive("omega", self.omega)
        if isinstance(self.direction, (bool, np.bool_)) or self.direction not in (1, -1):
            raise ConfigError("direction", f"must be +1 or -1, got {self.direction!r}")
        validation.finite("zone x_ref", self.x_ref)
        validation.integer("zone axis", self.axis, 0)

    @property
    def width(self) -> float:
        """Zone width, m."""
        return self.x_max - self.x_min

    def contains(self, x: np.ndarray) -> np.ndarray:
        """Boolean mask of the positions ``x`` (m) inside the zone."""
        x = np.asarray(x)
        if self.direction > 0:
            return (x >= self.x_min) & (x < self.x_max)
        return (x > self.x_min) & (x <= self.x_max)

    def contains_points(self, x: np.ndarray) -> np.ndarray:
        """Boolean mask of the positions ``x`` (N, d), m, inside the zone's slab along ``axis``."""
        return self.contains(np.asarray(x)[:, self.axis])

    def pressure(self, x, t: float, c0: float) -> np.ndarray:
        """Prescribed p(x, t) in Pa (NumPy, float64)."""
        k = self.omega / c0
        return self.amplitude * np.sin(self.omega * t - self.direction * k * (np.asarray(x) - self.x_ref))

    def velocity(self, x, t: float, c0: float, rho0: float) -> np.ndarray:
        """Prescribed u(x, t) in m/s (NumPy, float64)."""
        return self.direction * self.pressure(x, t, c0) / (rho0 * c0)


def left_zone(x_min: float, x_ref: float, amplitude: float, omega: float, axis: int = 0) -> SourceZone:
    """Zone ``x_min <= x < x_ref`` (x along ``axis``) sending a wave towards +x that enters at ``x_ref``."""
    return SourceZone(x_min, x_ref, amplitude, omega, +1, x_ref, axis)


def right_zone(x_ref: float, x_max: float, amplitude: float, omega: float, axis: int = 0) -> SourceZone:
    """Zone ``x_ref < x <= x_max`` (x along ``axis``) sending a wave towards -x that enters at ``x_ref``."""
    return SourceZone(x_ref, x_max, amplitude, omega, -1, x_ref, axis)


def zone_table(zones, c0: float, rho0: float) -> np.ndarray:
    """Zone parameters packed as rows [A, omega, direction*k, x_ref, direction/(rho0 c0)]."""
    rows = [[z.amplitude, z.omega, z.direction * z.omega / c0, z.x_ref, z.direction / (rho0 * c0)] for z in zones]
    return np.asarray(rows if rows else np.zeros((0, 5)), dtype=np.float64).reshape(-1, 5)
