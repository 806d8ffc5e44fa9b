"""Two media meeting at a plane: the exact reflected and transmitted waves, and their measurement.

At normal incidence on the plane x = x_I between medium 1 (x < x_I, impedance
Z1 = ρ1 c1) and medium 2 (x > x_I, Z2 = ρ2 c2), a right-going wave
p_i = g(x - c1 t) in medium 1 gives, by continuity of p and of u = p/Z across
the plane (p_i + p_r = p_t, (p_i - p_r)/Z1 = p_t/Z2),

    reflected    p_r(x, t) = R g(2 x_I - x - c1 t),                     x < x_I,
    transmitted  p_t(x, t) = T g(x_I + (c1/c2)(x - x_I) - c1 t),       x > x_I,

    R = (Z2 - Z1)/(Z2 + Z1),   T = 1 + R = 2 Z2/(Z1 + Z2),

for any waveform g (the transmitted one is g compressed or stretched by c2/c1,
the wavelength changing with the speed); the velocities are u_i = p_i/Z1,
u_r = -p_r/Z1, u_t = p_t/Z2.

Oblique incidence at θ1 from the normal: the trace wavenumber k sin θ is the
same on both sides, so sin θ2 / sin θ1 = c2 / c1 (Snell); past the critical
angle θc = asin(c1/c2) (c2 > c1) no wave is transmitted: the reflection is total.

Waveforms (``packet``): ``harmonic`` — a tone burst A exp(-s^2/(2 σ^2)) sin(k s),
k = 2π/λ, and ``pulse`` — a Gaussian A exp(-s^2/(2 σ^2)), s the distance from
the packet's centre; both negligible (< 4e-4 A) beyond 4 σ, the zone where the
wave starts (:data:`ZONE_SIGMAS`).

Measurement (``fit_amplitude``): the least-squares amplitude of the exact
waveform in the field. A scheme with numerical dispersion carries the packet
slightly slower or faster and turns its carrier's phase; R and T are amplitudes,
so the fit leaves the packet's delay and (for the tone burst) the carrier's
phase free and reports them — their size is the scheme's propagation error, not
the interface's.
"""

from __future__ import annotations

import math

import numpy as np

from warp_acoustics import validation
from warp_acoustics.errors import ConfigError

WAVES = ("harmonic", "pulse")
#: half-width of the zone where a packet starts, in sigmas
ZONE_SIGMAS = 4.0


def coefficients(z1: float, z2: float) -> tuple:
    """(R, T) of the pressure at normal incidence from impedance z1 onto z2 (kg/(m^2 s))."""
    z1 = validation.positive("Z1", z1)
    z2 = validation.positive("Z2", z2)
    return (z2 - z1) / (z2 + z1), 2.0 * z2 / (z1 + z2)


def packet(kind: str, s, sigma: float, wavelength: float, amplitude: float = 1.0):
    """The waveform g at distances ``s`` (m) from the packet's centre (Pa)."""
    s = np.asarray(s, dtype=np.float64)
    env = amplitude * np.exp(-0.5 * (s / sigma) ** 2)
    if kind == "pulse":
        return env
    if kind == "harmonic":
        return env * np.sin(2.0 * math.pi * s / wavelength)
    raise ConfigError("wave", f"must be one of {', '.join(WAVES)}; got {kind!r}")


def quadrature(kind: str, s, sigma: float, wavelength: float, amplitude: float = 1.0):
    """The tone burst's quadrature partner (carrier turned by 90 degrees); None for the pulse."""
    if kind != "harmonic":
        return None
    s = np.asarray(s, dtype=np.float64)
    return amplitude * np.exp(-0.5 * (s / sigma) ** 2) * np.cos(2.0 * math.pi * s / wavelength)


def exact_1d(x, t, kind, x_source, sigma, wavelength, amplitude, x_interface, rho1, c1, rho2, c2):
    """(p, u) of incident + reflected (x <= x_I) and transmitted (x > x_I) waves at time t (module docstring).

    The packet is centred on ``x_source`` < x_I at t = 0 and moves right; ``wavelength`` is
    its carrier's in medium 1.
    """
    x = np.asarray(x, dtype=np.float64)
    z1, z2 = rho1 * c1, rho2 * c2
    r, tr = coefficients(z1, z2)
    g = lambda s: packet(kind, s - x_source, sigma, wavelength, amplitude)  # noqa: E731
    left = x <= x_interface
    pi, pr = g(x - c1 * t), r * g(2.0 * x_interface - x - c1 * t)
    pt = tr * g(x_interface + (c1 / c2) * (x - x_interface) - c1 * t)
    p = np.where(left, pi + pr, pt)
    u = np.where(left, (pi - pr) / z1, pt / z2)
    return p, u


def fit_amplitude(p, s, mask, kind, sigma, wavelength, max_delay=None, phase_ref=0.0):
    """Least-squares amplitude of ``packet(kind, s - δ)`` in the field ``p`` over ``mask``.

    ``s`` is the distance from the exact packet's centre, in the waveform's own
    units (medium 1's metres). δ, the packet's delay (m), is searched over
    ±``max_delay`` (default 1.5 σ); for the tone burst the carrier's phase φ is free
    too (p ≈ a env sin + b env cos, amplitude ±√(a² + b²), φ = atan2(b, a)); the sign is
    the one that puts φ within 90 degrees of ``phase_ref`` (the phase the scheme's
    propagation alone gives the packet, measured on a run without the interface).
    Returns dict(amplitude, delay, phase, residual_rel): residual_rel = |p - fit| / |p| over the mask.
    """
    p = np.asarray(p, dtype=np.float64)[mask]
    s = np.asarray(s, dtype=np.float64)[mask]
    if p.size < 4:
        raise ConfigError("t-end", "leaves too few particles in the wave to fit its amplitude; lengthen the run")
    span = 1.5 * sigma if max_delay is None else max_delay

    def solve(delay):
        cols = [packet(kind, s - delay, sigma, wavelength)]
        q = quadrature(kind, s - delay, sigma, wavelength)
        if q is not None:
            cols.append(q)
        a = np.stack(cols, axis=1)
        coef, *_ = np.linalg.lstsq(a, p, rcond=None)
        return float(np.sum((a @ coef - p) ** 2)), coef

    grid = np.linspace(-span, span, 121)
    res = [solve(d)[0] for d in grid]
    k = int(np.argmin(res))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    for _ in range(60):  # golden-section refinement of the delay
        m1, m2 = lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo)
        if solve(m1)[0] < solve(m2)[0]:
            hi = m2
        else:
            lo = m1
    delay = 0.5 * (lo + hi)
    res, coef = solve(delay)
    a = float(coef[0])
    b = float(coef[1]) if coef.size > 1 else 0.0
    phase = math.atan2(b, a)
    amp = math.hypot(a, b)
    if coef.size > 1 and math.cos(phase - phase_ref) < 0.0:
        amp, phase = -amp, math.atan2(-b, -a)
    elif coef.size == 1:
        amp = a
    norm = float(np.sum(p**2))
    return {"amplitude": amp, "delay": float(delay), "phase": float(phase) if coef.size > 1 else 0.0,
            "residual_rel": math.sqrt(res / norm) if norm > 0 else float("nan")}
