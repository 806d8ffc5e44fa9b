"""Monopole point sources: a volume velocity Q(t) injected at a point.

A monopole of volume velocity Q(t) (m^3/s in 3D, m^2/s in 2D, m/s in 1D) adds
the mass source rho0 Q(t) delta(x - x_s) to the continuity equation,

    dδρ/dt + rho0 div u = rho0 Q(t) delta(x - x_s),

so that p_tt - c0^2 lap p = c0^2 rho0 Q'(t) delta(x - x_s): the radiated
pressure follows the source's dQ/dt (3D: p = rho0 Q'(t - r/c0) / (4 pi r),
:func:`warp_acoustics.physics.analytic.monopole_pressure`).

Waveforms, with a = pi^2 f0^2 (t - t0)^2 (f0 = ``frequency``, t0 = ``delay``):

=============  ===============================================================
``ricker``     Q = Q0 (1 - 2 a) exp(-a): the Ricker wavelet, spectrum
               proportional to (f/f0)^2 exp(-(f/f0)^2), peak at f0, zero mean
``gaussian``   Q = Q0 exp(-a): spectrum proportional to exp(-(f/f0)^2)
``harmonic``   Q = Q0 R(t) sin(2 pi f0 t + phase) for t >= 0, 0 before; R is
               the raised-cosine ramp 0.5 (1 - cos(pi t / T_r)) on
               0 <= t < T_r = ramp / f0 and 1 after (ramp = 0: R = 1)
=============  ===============================================================

:func:`source_table` packs sources into rows [kind, Q0, f0, t0, phase, T_r]
(kind = ``WAVEFORMS.index(waveform)``) that the Warp function
:func:`source_strength` evaluates inside a kernel with the same formulas in
float64.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import warp as wp

from warp_acoustics.errors import ConfigError
from warp_acoustics.model.source_paths import PATHS
from warp_acoustics.validation import finite

WAVEFORMS = ("ricker", "gaussian", "harmonic")
RICKER, GAUSSIAN, HARMONIC = 0, 1, 2

#: spectral level, relative to the spectrum's peak, above which content counts (bandwidth_hz)
SPECTRAL_FLOOR = 1e-3
#: the level, relative to the amplitude spectrum's peak, down to which a source's content must be resolved
#: (resolution_frequency_hz): half the peak (-6 dB). The 20 points per wavelength the method needs were
#: measured on tones (benchmarks/resolution_limit.py); a pulse's content below half its peak is carried
#: with that accuracy's error on a fraction of the signal, so it is not held to it.
RESOLUTION_LEVEL = 0.5


@dataclass(frozen=True)
class PointSource:
    """A monopole at ``position`` with volume velocity Q(t) (see the module doc).

    Attributes:
        position: (d,) coordinates, m.
        amplitude: Q0, peak volume velocity: m^3/s in 3D, m^2/s in 2D, m/s in 1D.
        waveform: one of :data:`WAVEFORMS`.
        frequency: f0, Hz (ricker: peak frequency; gaussian: envelope
            exp(-pi^2 f0^2 (t - t0)^2); harmonic: the tone's frequency).
        delay: t0, s: centre of the ricker and gaussian pulses (harmonic:
            ignored, the tone starts at t = 0).
        phase: rad, harmonic only.
        ramp: harmonic only: length of the raised-cosine start in periods
            (T_r = ramp / f0); 0 starts the tone abruptly.
        path: None (the source stays at ``position``) or a model.source_paths path
            (line, circle, function): the source moves along it, ``position`` being X(0).
    """

    position: tuple
    amplitude: float
    waveform: str = "ricker"
    frequency: float = 100.0
    delay: float = 0.0
    phase: float = 0.0
    ramp: float = 2.0
    path: object = None

    def __post_init__(self):
        bad = ConfigError("position", f"must be 1 to 3 finite coordinates in m, got {self.position!r}")
        if isinstance(self.position, (str, bytes)):
            raise bad
        try:
            pos = np.atleast_1d(np.asarray(self.position, dtype=np.float64))
        except (TypeError, ValueError):
            raise bad from None
        if pos.ndim != 1 or not 1 <= pos.size <= 3 or not np.all(np.isfinite(pos)):
            raise bad
        pos = tuple(float(v) for v in pos)
        object.__setattr__(self, "position", pos)
        object.__setattr__(self, "amplitude", finite("amplitude", self.amplitude))
        if not isinstance(self.waveform, str) or self.waveform not in WAVEFORMS:
            raise ConfigError("waveform", f"must be one of {', '.join(WAVEFORMS)}; got {self.waveform!r}")
        f0 = finite("frequency", self.frequency)
        if f0 <= 0.0:
            raise ConfigError("frequency", f"must be a finite number > 0 (Hz), got {self.frequency!r}")
        object.__setattr__(self, "frequency", f0)
        t0 = finite("delay", self.delay)
        if t0 < 0.0:
            raise ConfigError("delay", f"must be a finite number >= 0 (s), got {self.delay!r}")
        object.__setattr__(self, "delay", t0)
        object.__setattr__(self, "phase", finite("phase", self.phase))
        ramp = finite("ramp", self.ramp)
        if ramp < 0.0:
            raise ConfigError("ramp", f"must be a finite number >= 0 (periods), got {self.ramp!r}")
        object.__setattr__(self, "ramp", ramp)
        if self.path is not None:
            if not isinstance(self.path, PATHS):
                raise ConfigError("path", f"must be None or a LinePath, CirclePath or FunctionPath, got {self.path!r}")
            dim = getattr(self.path, "dim", None)
            if dim is not None and dim != len(pos):
                raise ConfigError("path", f"has {dim} coordinates, the source's position {len(pos)}")
            self.path.check_start(np.asarray(pos))

    @property
    def moves(self) -> bool:
        """True where the source has a path along which it moves (a line of velocity 0 does not)."""
        return self.path is not None and self.path.moves

    def position_at(self, t) -> np.ndarray:
        """X(t) (T, d) m at times ``t`` (T,) s: the path's, or ``position`` repeated for a fixed source."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        if self.path is None:
            return np.repeat(np.asarray(self.position)[None, :], t.size, axis=0)
        return self.path.positions(t, np.asarray(self.position))

    @property
    def dim(self) -> int:
        """Number of coordinates of ``position``."""
        return len(self.position)

    @property
    def kind(self) -> int:
        """Index of the waveform in :data:`WAVEFORMS`."""
        return WAVEFORMS.index(self.waveform)

    @property
    def ramp_time(self) -> float:
        """T_r = ramp / f0, s (harmonic only)."""
        return self.ramp / self.frequency

    def q(self, t) -> np.ndarray:
        """Q(t), volume velocity (m^3/s in 3D), float64, vectorised over ``t`` (s)."""
        t = np.asarray(t, dtype=np.float64)
        q0, f0 = self.amplitude, self.frequency
        if self.waveform == "harmonic":
            theta = 2.0 * math.pi * f0 * t + self.phase
            return np.where(t >= 0.0, q0 * _ramp(t, self.ramp_time) * np.sin(theta), 0.0)
        a = (math.pi * f0 * (t - self.delay)) ** 2
        if self.waveform == "ricker":
            return q0 * (1.0 - 2.0 * a) * np.exp(-a)
        return q0 * np.exp(-a)

    def dq(self, t) -> np.ndarray:
        """dQ/dt (m^3/s^2 in 3D), analytic, float64, vectorised over ``t`` (s)."""
        t = np.asarray(t, dtype=np.float64)
        q0, f0 = self.amplitude, self.frequency
        if self.waveform == "harmonic":
            omega = 2.0 * math.pi * f0
            theta = omega * t + self.phase
            tr = self.ramp_time
            r = _ramp(t, tr)
            if tr > 0.0:
                dr = np.where(t < tr, 0.5 * math.pi / tr * np.sin(math.pi * np.clip(t, 0.0, tr) / tr), 0.0)
            else:
                dr = np.zeros_like(t)
            return np.where(t >= 0.0, q0 * (dr * np.sin(theta) + r * omega * np.cos(theta)), 0.0)
        tau = t - self.delay
        a = (math.pi * f0 * tau) ** 2
        da = 2.0 * (math.pi * f0) ** 2 * tau
        if self.waveform == "ricker":
            return q0 * da * (2.0 * a - 3.0) * np.exp(-a)
        return -q0 * da * np.exp(-a)


def _ramp(t, tr: float) -> np.ndarray:
    """Raised-cosine ramp R(t): 0.5 (1 - cos(pi t / T_r)) on [0, T_r), 1 after (and for T_r = 0)."""
    if tr <= 0.0:
        return np.ones_like(t)
    return np.where(t < tr, 0.5 * (1.0 - np.cos(math.pi * np.clip(t, 0.0, tr) / tr)), 1.0)


def source_table(sources) -> np.ndarray:
    """float64 (S, 6) rows [kind, Q0, f0, t0, phase, T_r]; one row of zeros if there is no source.

    A zero row is a ricker of amplitude 0: :func:`source_strength` returns 0 for it,
    so a kernel may be launched with the table of an empty source list.
    """
    rows = [[s.kind, s.amplitude, s.frequency, s.delay, s.phase, s.ramp_time] for s in sources]
    if not rows:
        return np.zeros((1, 6), dtype=np.float64)
    return np.asarray(rows, dtype=np.float64)


@wp.func
def source_strength(table: wp.array2d(dtype=wp.float64), s: int, t: wp.float64) -> wp.float64:
    """Q(t) of row ``s`` of a :func:`source_table`, in float64 (same formulas as PointSource.q)."""
    pi = wp.float64(3.141592653589793)
    zero = wp.float64(0.0)
    one = wp.float64(1.0)
    two = wp.float64(2.0)
    kind = int(table[s, 0])
    q0 = table[s, 1]
    f0 = table[s, 2]
    if kind == 2:  # harmonic
        if t < zero:
            return zero
        tr = table[s, 5]
        r = one
        if tr > zero and t < tr:
            r = wp.float64(0.5) * (one - wp.cos(pi * t / tr))
        return q0 * r * wp.sin(two * pi * f0 * t + table[s, 4])
    b = pi * f0 * (t - table[s, 3])
    a = b * b
    if kind == 0:  # ricker
        return q0 * (one - two * a) * wp.exp(-a)
    return q0 * wp.exp(-a)  # gaussian


def bandwidth_hz(source: PointSource) -> float:
    """The highest frequency with significant content, Hz: where the spectrum falls below 1e-3 of its peak.

    ricker: |Q^(f)| ∝ x^2 exp(-x^2), x = f / f0, peak e^-1 at x = 1; the root x > 1
    of x^2 exp(-x^2) = 1e-3 e^-1 (x = 3.26). gaussian: |Q^(f)| ∝ exp(-x^2):
    x = sqrt(ln 1e3) (2.63). harmonic: the tone at f0; over a run of many periods
    its line dwarfs the sidebands of a smooth start (ramp > 0), so f0; an abrupt
    start (ramp = 0) has a spectrum that decays only algebraically: inf.
    """
    if source.waveform == "harmonic" and source.ramp <= 0.0:
        return math.inf
    return resolution_frequency_hz(source, SPECTRAL_FLOOR)


def resolution_frequency_hz(source: PointSource, level: float = RESOLUTION_LEVEL) -> float:
    """The highest frequency at which ``source``'s amplitude spectrum is at least ``level`` of its peak, Hz:
    the frequency the resolution check holds to its points per wavelength.

    ricker: |Q^(f)| ∝ x^2 exp(-x^2), x = f / f0, peak e^-1 at x = 1: the root x > 1 of
    x^2 exp(-x^2) = level e^-1 (level 1/2: x = 1.64). gaussian: exp(-x^2) = level, x = sqrt(ln(1/level))
    (1/2: 0.833). harmonic: the tone, f0 (an abrupt start's broadband click is not held to it).
    """
    f0 = source.frequency
    if source.waveform == "gaussian":
        return f0 * math.sqrt(math.log(1.0 / level))
    if source.waveform == "harmonic":
        return f0
    # ricker: Newton on g(y) = y - ln y - (1 + ln(1/level)), y = x^2 > 1 (g is increasing there)
    target = 1.0 + math.log(1.0 / level)
    y = target + math.log(target)
    for _ in range(50):
        step = (y - math.log(y) - target) / (1.0 - 1.0 / y)
        y -= step
        if abs(step) < 1e-15 * y:
            break
    return f0 * math.sqrt(y)
