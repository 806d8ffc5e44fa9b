"""Exact 1D solutions of linear acoustics with a moving rigid boundary: the piston and the moving mirror.

The model: the linear equations ∂δρ/∂t = -ρ0 ∂u/∂x, ρ0 ∂u/∂t = -∂p/∂x, p = c0² δρ in the fluid, with
the boundary condition imposed where the wall really is, u(X(t), t) = V(t) = dX/dt (what the solver's
moving walls, solver/moving_walls.py, discretise). Let n = +1 when the fluid lies at x > X (the wall
closes the tube's low end, a piston), n = -1 when it lies below.

Piston (fluid at rest, the wall's motion alone). The field is one simple wave leaving the wall,
p = n ρ0 c0 u, u(x, t) = F(t - n x / c0); the boundary condition says u on the wall at its emission
time τ is V(τ), and the wave carries it unchanged to x:

    p(x, t) = n ρ0 c0 V(τ),   u(x, t) = V(τ),   t - τ = n (x - X(τ)) / c0,

τ the emission time (before the wall starts, τ < 0: V = 0, silence). g(τ) = τ + n (x - X(τ))/c0 - t
has g' = 1 - n V(τ)/c0 > 0 for |V| < c0: one root, found by bisection (:func:`emission_time`).

Moving mirror (an incident wave on a moving rigid wall; the wall's own field above is superposed,
the equations being linear for a given path). With the fluid below the wall (n = -1) and the
incident wave p_i(t - x/c0) (u_i = p_i/(ρ0 c0)), the reflected one is p_r = g(t + x/c0), u_r = -p_r/(ρ0 c0),
and the incident part's condition u_i + u_r = 0 on x = X(t) gives g(t + X(t)/c0) = p_i(t - X(t)/c0):

    p_r(x, t) = p_i(τ - X(τ)/c0),   τ + X(τ)/c0 = t + x/c0,

τ the time of reflection (root unique: 1 + V/c0 > 0). The reflected pressure on the wall equals the
incident one: amplitude factor 1 (in pressure). For X(t) = X0 + V t, M = V/c0, τ = (t + (x - X0)/c0)/(1 + M)
and p_r = p_i((1 - M)/(1 + M) (t + (x - X0)/c0) - X0/c0): the tone f comes back at f (1 - M)/(1 + M) —
lower from a receding wall (M > 0), f (1 + |M|)/(1 - |M|) from an approaching one — with the same
pressure amplitude, its train stretched (receding) or compressed by (1 + M)/(1 - M).
"""

from __future__ import annotations

import numpy as np

BISECTIONS = 80


def _root(g, lo, hi):
    """Bisection of an increasing g on [lo, hi] (arrays), g(lo) <= 0 <= g(hi)."""
    lo, hi = np.array(lo, dtype=np.float64), np.array(hi, dtype=np.float64)
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        neg = g(mid) < 0.0
        lo, hi = np.where(neg, mid, lo), np.where(neg, hi, mid)
    return 0.5 * (lo + hi)


def _path(wall):
    """X(τ), V(τ) of ``wall`` (model/wall_paths.MovingWall) with the wall at rest before t = 0."""
    def X(tau):
        return wall.position_at(np.maximum(tau, 0.0))

    def V(tau):
        return np.where(tau >= 0.0, wall.velocity_at(np.maximum(tau, 0.0)), 0.0)
    return X, V


def emission_time(x, t, wall, c0: float, x_range: float) -> np.ndarray:
    """τ with t - τ = n (x - X(τ))/c0 at points ``x`` (P,) m and time ``t`` s; ``x_range`` m bounds |x - X|
    over the points and the path (the bracket's width is x_range / c0 + t)."""
    x = np.asarray(x, dtype=np.float64)
    n = wall.into_fluid
    X, _ = _path(wall)
    lo = np.full(x.shape, t - 2.0 * x_range / c0 - 1.0 / c0)
    hi = np.full(x.shape, float(t))
    return _root(lambda tau: tau + n * (x - X(tau)) / c0 - t, lo, hi)


def piston_pressure(x, t, wall, rho0: float, c0: float, x_range: float) -> tuple:
    """(p (P,) Pa, u (P,) m/s) of the piston's simple wave at ``x`` (fluid side) and time ``t`` (module doc)."""
    tau = emission_time(x, t, wall, c0, x_range)
    _, V = _path(wall)
    u = V(tau)
    return wall.into_fluid * rho0 * c0 * u, u


def reflection_time(x, t, wall, c0: float, x_range: float) -> np.ndarray:
    """τ with τ + X(τ)/c0 = t + x/c0 (the wall closing the fluid from above, n = -1)."""
    x = np.asarray(x, dtype=np.float64)
    X, _ = _path(wall)
    s = t + x / c0
    lo = np.full(x.shape, t - 2.0 * x_range / c0 - 1.0 / c0)
    hi = np.full(x.shape, float(t) + 2.0 * x_range / c0 + 1.0 / c0)
    return _root(lambda tau: tau + X(tau) / c0 - s, lo, hi)


def reflected_pressure(x, t, wall, incident, c0: float, x_range: float) -> np.ndarray:
    """p_r (P,) Pa at ``x``, ``t`` of the incident wave ``incident(ξ)`` = p_i at ξ = t - x/c0 (Pa) reflected by
    ``wall`` (side high: the fluid below; module doc)."""
    X, _ = _path(wall)
    tau = reflection_time(x, t, wall, c0, x_range)
    return incident(tau - X(tau) / c0)


def reflected_frequency(frequency: float, mach: float) -> float:
    """f (1 - M)/(1 + M), Hz: a tone of ``frequency`` reflected by a wall moving away from it at Mach ``mach``
    (negative: towards it)."""
    return frequency * (1.0 - mach) / (1.0 + mach)
