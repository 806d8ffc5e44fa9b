"""The field of a moving monopole in 3D (retarded time) and the Doppler shift it is heard with.

A monopole of volume velocity Q(t) on a subsonic path X(t) adds ρ0 Q(t) δ(x - X(t)) to the
continuity equation, so p_tt - c0² ∇²p = c0² ρ0 ∂/∂t [Q(t) δ(x - X(t))]. Its free-field solution
in 3D (the Liénard-Wiechert form; Dowling & Ffowcs Williams, Sound and Sources of Sound, ch. 9):

    p(x, t) = ρ0 / (4π) ∂/∂t [ Q(τ) / (R (1 - M_R)) ],

at the emission time τ(x, t) solving t - τ = R / c0, R = |x - X(τ)|, M_R = V(τ)·(x - X(τ)) / (c0 R)
the Mach number towards the observer (one root for |V| < c0), and dτ/dt = 1 / (1 - M_R).

A line at constant velocity V = M c0 e (the closed form). With r = x - X(t) the observer from where the
source is *now*, ξ = r·e along the motion and ρ² = |r|² - ξ² across it,

    R* := R (1 - M_R) = sqrt(ξ² + (1 - M²) ρ²),      R = (M ξ + R*) / (1 - M²),

(from R² = |r + M e R|², the source having moved M R since τ), and dR*/dt = -M c0 ξ / R* (ξ falls
at M c0), so

    p(x, t) = ρ0 / (4π) [ Q'(τ) R / R*² + Q(τ) M c0 ξ / R*³ ],    τ = t - R / c0.

At M = 0: R* = R = |r|, p = ρ0 Q'(t - r/c0) / (4π r), analytic.monopole_pressure's fixed monopole.
A general path (circle, function): τ by the contraction τ ← t - |x - X(τ)| / c0 (factor M < 1),
and the time derivative by a central difference of Q(τ) / (R (1 - M_R)).

Doppler. A tone Q = Q0 sin(2π f τ) is heard with phase 2π f τ(x, t): the received frequency is
f dτ/dt = f / (1 - M_R) = f / (1 - M cos θ), θ the emission angle (between V(τ) and x - X(τ)):
f / (1 - M) ahead on the line of motion, f / (1 + M) behind; in 2D too (the phase is carried at
the emission time there as well; the 2D field has no closed form for a moving source).
"""

from __future__ import annotations

import math

import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.model.source_paths import CirclePath, LinePath

#: relative time step of the central differences of the general path's field (times the path's time scale)
_FD_REL = 1e-4


def _path(source: PointSource):
    if not isinstance(source, PointSource):
        raise ConfigError("source", f"must be a PointSource, got {type(source).__name__}")
    return source.path if source.path is not None else LinePath(np.zeros(source.dim))


def _points(x, dim) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    if x.ndim == 1:
        x = x[None, :]
    if x.ndim != 2 or x.shape[1] != dim or not np.all(np.isfinite(x)):
        raise ConfigError("x", f"must be finite points (P, {dim}) in m")
    return x


def _mach_line(path: LinePath, c0: float) -> tuple:
    v = path.velocity
    speed = float(np.linalg.norm(v))
    mach = speed / c0
    if mach >= 1.0:
        raise ConfigError("path", f"Mach {mach:.4g} >= 1: no subsonic retarded-time solution")
    e = v / speed if speed > 0.0 else np.zeros_like(v)
    return mach, e


def emission_time(x, t, source: PointSource, c0: float, iterations: int = 400) -> np.ndarray:
    """τ (P, T) s: the emission times of the signal heard at points ``x`` (P, d) m at times ``t`` (T,) s.

    Line: τ = t - R / c0 with the closed form R = (M ξ + R*) / (1 - M²) (module doc); otherwise the
    contraction τ ← t - |x - X(τ)| / c0 until it no longer moves (to round-off)."""
    path = _path(source)
    x = _points(x, source.dim)
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    if isinstance(path, LinePath):
        mach, e = _mach_line(path, c0)
        xs = source.position_at(t)  # (T, d) where the source is at t
        r = x[:, None, :] - xs[None, :, :]
        xi = r @ e
        rho2 = np.maximum(np.sum(r * r, axis=2) - xi * xi, 0.0)
        rstar = np.sqrt(xi * xi + (1.0 - mach * mach) * rho2)
        big_r = (mach * xi + rstar) / (1.0 - mach * mach)
        return t[None, :] - big_r / c0
    tau = np.repeat(t[None, :], x.shape[0], axis=0)
    for _ in range(iterations):
        xs = source.position_at(tau.reshape(-1)).reshape(tau.shape + (source.dim,))
        new = t[None, :] - np.linalg.norm(x[:, None, :] - xs, axis=2) / c0
        if np.max(np.abs(new - tau)) <= 1e-15 * max(1.0, float(np.max(np.abs(t)))):
            return new
        tau = new
    return tau


def pressure(x, t, source: PointSource, rho0: float, c0: float) -> np.ndarray:
    """p (P, T) Pa of the moving monopole ``source`` (its path and Q(t)) in 3D free space (module doc)."""
    if source.dim != 3:
        raise ConfigError("dim", f"the moving monopole's closed form is 3D; the source has {source.dim} coordinates")
    path = _path(source)
    x = _points(x, 3)
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    if isinstance(path, LinePath):
        mach, e = _mach_line(path, c0)
        xs = source.position_at(t)
        r = x[:, None, :] - xs[None, :, :]
        xi = r @ e
        rho2 = np.maximum(np.sum(r * r, axis=2) - xi * xi, 0.0)
        rstar = np.sqrt(xi * xi + (1.0 - mach * mach) * rho2)
        big_r = (mach * xi + rstar) / (1.0 - mach * mach)
        tau = t[None, :] - big_r / c0
        return rho0 / (4.0 * math.pi) * (source.dq(tau) * big_r / rstar**2 + source.q(tau) * mach * c0 * xi / rstar**3)
    scale = 1.0 / source.frequency
    if isinstance(path, CirclePath) and path.angular_speed != 0.0:
        scale = min(scale, 1.0 / abs(path.angular_speed))
    e = _FD_REL * scale

    def bracket(tt):
        tau = emission_time(x, tt, source, c0)
        flat = tau.reshape(-1)
        xs = source.position_at(flat).reshape(tau.shape + (3,))
        vel = ((source.position_at(flat + e) - source.position_at(flat - e)) / (2.0 * e)).reshape(tau.shape + (3,))
        d = x[:, None, :] - xs
        big_r = np.linalg.norm(d, axis=2)
        return source.q(tau) / (big_r - np.sum(vel * d, axis=2) / c0)

    return rho0 / (4.0 * math.pi) * (bracket(t + e) - bracket(t - e)) / (2.0 * e)


def received_frequency(frequency: float, mach: float, cos_theta) -> np.ndarray:
    """f / (1 - M cos θ), Hz: the frequency a tone of ``frequency`` emitted at angle θ to the motion is heard at."""
    return frequency / (1.0 - mach * np.asarray(cos_theta, dtype=np.float64))


def mean_received_frequency(x, t0: float, t1: float, source: PointSource, c0: float) -> np.ndarray:
    """f (τ(t1) - τ(t0)) / (t1 - t0), Hz (P,): the received frequency averaged over [t0, t1] at points ``x``
    (P, d) (f / (1 - M_R) averaged over the emission angles of the window); exact for any path and d."""
    tau = emission_time(x, np.array([t0, t1]), source, c0)
    return source.frequency * (tau[:, 1] - tau[:, 0]) / (t1 - t0)


def emission_angle(x, t, source: PointSource, c0: float) -> np.ndarray:
    """θ (P,) rad between the source's velocity at the emission time and x - X(τ), for the signal heard at ``x``
    (P, d) at time ``t`` (s)."""
    x = _points(x, source.dim)
    tau = emission_time(x, np.array([float(t)]), source, c0)[:, 0]
    e = 1e-6 / source.frequency
    xs = source.position_at(tau)
    v = (source.position_at(tau + e) - source.position_at(tau - e)) / (2.0 * e)
    d = x - xs
    cos = np.sum(v * d, axis=1) / (np.linalg.norm(v, axis=1) * np.linalg.norm(d, axis=1))
    return np.arccos(np.clip(cos, -1.0, 1.0))


__all__ = ["emission_time", "pressure", "received_frequency", "mean_received_frequency", "emission_angle"]
