"""Moving rigid walls: a plane wall normal to an axis whose position follows a prescribed motion.

A :class:`MovingWall` is a rigid plane x[axis] = X(t) closing the fluid on ``side`` (as a
model/boundaries.Wall: ``"low"`` — the fluid lies above, x[axis] > X(t), as in front of a
piston at the tube's low end; ``"high"`` — below it). ``position`` is X(0); its motion gives the
displacement X(t) - X(0), m, the velocity V(t) = dX/dt, m/s, and the acceleration
A(t) = d²X/dt², m/s², each in closed form (arrays of times in, arrays out):

* :class:`LineMotion` — V(t) = V r(t), a constant velocity reached through the raised-cosine start
  r(t) = sin²(π t / (2 T_r)) over ``ramp`` s (0: from t = 0 at V):
  X = V (t/2 - T_r/(2π) sin(π t/T_r)) for t < T_r, V (T_r/2 + t - T_r) after;
* :class:`PulseMotion` — one velocity pulse V(t) = V0 sin²(π t / T) on 0 <= t <= T, 0 after: the
  wall moves on by V0 T / 2 and stops (X = V0 (t/2 - T/(4π) sin(2π t/T)));
* :class:`HarmonicMotion` — V(t) = V0 e(t) sin(ω t), ω = 2π f, started by e(t) = sin²(π t/(2 T_r))
  over T_r = ``ramp`` periods (1 after): with s(t) = sin(ω t)/2 - [sin((ω + 2a) t)/(ω + 2a)... see
  :meth:`HarmonicMotion.displacement`, a = π/(2 T_r).

The wall's Mach number is max |V| / c0; the linear-acoustics solution with the boundary at its true
position X(t) exists for |M| < 1 (the emission time of every point is unique), so a motion at
|M| >= 1 is refused (:func:`check_wall_mach`). The solver's part is solver/moving_walls.py.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from warp_acoustics import validation
from warp_acoustics.errors import ConfigError

WALL_SIDES = ("low", "high")


def _ramp(t, tr):
    """(r, r', ∫r) of r(t) = sin²(π t/(2 T_r)) for t < T_r, 1 after (T_r = 0: 1 from t = 0)."""
    t = np.asarray(t, dtype=np.float64)
    if tr <= 0.0:
        return np.ones_like(t), np.zeros_like(t), t.copy()
    inside = t < tr
    r = np.where(inside, np.sin(0.5 * math.pi * t / tr) ** 2, 1.0)
    dr = np.where(inside, 0.5 * math.pi / tr * np.sin(math.pi * t / tr), 0.0)
    integral = np.where(inside, 0.5 * t - tr / (2.0 * math.pi) * np.sin(math.pi * t / tr), 0.5 * tr + (t - tr))
    return r, dr, integral


@dataclass(frozen=True)
class LineMotion:
    """Constant velocity ``velocity`` (m/s, along the wall's axis) after a raised-cosine start of ``ramp`` s."""

    velocity: float
    ramp: float = 0.0

    def __post_init__(self):
        validation.finite("velocity", self.velocity)
        validation.non_negative("ramp", self.ramp)

    def displacement(self, t):
        return self.velocity * _ramp(t, self.ramp)[2]

    def velocity_at(self, t):
        return self.velocity * _ramp(t, self.ramp)[0]

    def acceleration_at(self, t):
        return self.velocity * _ramp(t, self.ramp)[1]

    @property
    def peak_speed(self) -> float:
        return abs(self.velocity)


@dataclass(frozen=True)
class PulseMotion:
    """One velocity pulse V0 sin²(π t/T) over ``duration`` T s: the wall moves V0 T/2 and stops."""

    peak_velocity: float
    duration: float

    def __post_init__(self):
        validation.finite("peak_velocity", self.peak_velocity)
        validation.positive("duration", self.duration)

    def displacement(self, t):
        t = np.clip(np.asarray(t, dtype=np.float64), 0.0, self.duration)
        T = self.duration
        return self.peak_velocity * (0.5 * t - T / (4.0 * math.pi) * np.sin(2.0 * math.pi * t / T))

    def velocity_at(self, t):
        t = np.asarray(t, dtype=np.float64)
        v = self.peak_velocity * np.sin(math.pi * t / self.duration) ** 2
        return np.where((t >= 0.0) & (t <= self.duration), v, 0.0)

    def acceleration_at(self, t):
        t = np.asarray(t, dtype=np.float64)
        a = self.peak_velocity * math.pi / self.duration * np.sin(2.0 * math.pi * t / self.duration)
        return np.where((t >= 0.0) & (t <= self.duration), a, 0.0)

    @property
    def peak_speed(self) -> float:
        return abs(self.peak_velocity)


@dataclass(frozen=True)
class HarmonicMotion:
    """V(t) = V0 e(t) sin(2π f t), e the raised-cosine start over ``ramp`` periods (module doc)."""

    peak_velocity: float
    frequency: float
    ramp: float = 1.0

    def __post_init__(self):
        validation.finite("peak_velocity", self.peak_velocity)
        validation.positive("frequency", self.frequency)
        validation.non_negative("ramp", self.ramp)

    @property
    def _tr(self) -> float:
        return self.ramp / self.frequency

    def velocity_at(self, t):
        t = np.asarray(t, dtype=np.float64)
        return self.peak_velocity * _ramp(t, self._tr)[0] * np.sin(2.0 * math.pi * self.frequency * t)

    def acceleration_at(self, t):
        t = np.asarray(t, dtype=np.float64)
        w = 2.0 * math.pi * self.frequency
        r, dr, _ = _ramp(t, self._tr)
        return self.peak_velocity * (dr * np.sin(w * t) + r * w * np.cos(w * t))

    def displacement(self, t):
        """X - X(0) = V0 ∫_0^t e sin(ω s) ds: during the start, with e = (1 - cos(2 a s))/2, a = π/(2 T_r),
        (1 - cos ω t)/(2ω) - [(1 - cos (ω+2a)t)/(ω+2a) + (1 - cos (ω-2a)t)/(ω-2a)]/4; after it, the value at
        T_r plus (cos ω T_r - cos ω t)/ω."""
        t = np.asarray(t, dtype=np.float64)
        w, tr = 2.0 * math.pi * self.frequency, self._tr
        if tr <= 0.0:
            return self.peak_velocity * (1.0 - np.cos(w * t)) / w

        def start(s):
            a2 = math.pi / tr
            out = (1.0 - np.cos(w * s)) / (2.0 * w) - 0.25 * (1.0 - np.cos((w + a2) * s)) / (w + a2)
            if abs(w - a2) > 1e-12 * w:
                out = out - 0.25 * (1.0 - np.cos((w - a2) * s)) / (w - a2)
            return out

        after = start(tr) + (math.cos(w * tr) - np.cos(w * t)) / w
        return self.peak_velocity * np.where(t < tr, start(np.minimum(t, tr)), after)

    @property
    def peak_speed(self) -> float:
        return abs(self.peak_velocity)


MOTIONS = (LineMotion, PulseMotion, HarmonicMotion)


@dataclass(frozen=True)
class MovingWall:
    """A rigid plane wall x[axis] = X(t) = ``position`` + motion.displacement(t) closing the fluid on ``side``.

    Attributes:
        position: X(0), m.   side: ``"low"`` (fluid at x[axis] > X) or ``"high"`` (fluid below).
        motion: a :class:`LineMotion`, :class:`PulseMotion` or :class:`HarmonicMotion`.
        axis: the wall's normal axis (0: x).
        kind: ``"rigid"`` (u·n = V(t) at the wall); the only kind a moving wall has here.
        gradient: continue δρ across the wall with its normal gradient G = -(ρ0/c0²)(A - V ∂u_n/∂n)
            (solver/moving_walls.py); False: evenly, as a fixed wall's mirror does (∂p/∂n = 0, wrong
            where the wall accelerates or moves through a wave: kept to measure what G is worth).
    """

    position: float
    side: str
    motion: object
    axis: int = 0
    kind: str = "rigid"
    gradient: bool = True

    def __post_init__(self):
        validation.finite("wall position", self.position)
        validation.choice("wall side", self.side, WALL_SIDES)
        validation.integer("wall axis", self.axis, 0)
        if self.kind != "rigid":
            raise ConfigError("kind", f"a moving wall is rigid (u·n = V(t)); got {self.kind!r}")
        if not isinstance(self.motion, MOTIONS):
            raise ConfigError("motion", f"must be a LineMotion, PulseMotion or HarmonicMotion, got {self.motion!r}")

    @property
    def into_fluid(self) -> int:
        """+1 where the fluid lies at larger x[axis] (side low), -1 otherwise."""
        return 1 if self.side == "low" else -1

    def position_at(self, t):
        """X(t), m, at times ``t`` (array)."""
        return self.position + self.motion.displacement(t)

    def velocity_at(self, t):
        return self.motion.velocity_at(t)

    def acceleration_at(self, t):
        return self.motion.acceleration_at(t)


def check_wall_mach(wall: MovingWall, c0: float) -> float:
    """The wall's Mach number max |V| / c0; ConfigError naming ``motion`` at |M| >= 1."""
    mach = wall.motion.peak_speed / c0
    if mach >= 1.0:
        raise ConfigError("motion", f"the wall moves at Mach {mach:g}: at |M| >= 1 it outruns its own sound (no "
                          f"emission time solves t - τ = (x - X(τ))/c0); allowed: |M| < 1")
    return mach
