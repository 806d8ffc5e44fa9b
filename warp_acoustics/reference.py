"""A plain-NumPy, float64 implementation of the SPH acoustics scheme: the yardstick for the Warp kernels.

It implements the same discrete scheme as :mod:`warp_acoustics.solver` from the
written equations alone, sharing none of its code for the search, the kernel
gradient, the rates or the time loop (it imports neither ``equations``,
``neighbours`` nor ``solver``). It uses only the host kernel methods
:meth:`SmoothingKernel.dw_dr`, the particle set and the source zones'
prescribed wave. Agreement with the Warp solver to round-off therefore checks
the Warp kernels; it also serves as a CPU benchmark peer.

The scheme, for particles i with neighbours j (|x_i - x_j| < support h, j != i),
masses m_j = ρ0 V_j and ∂W_ij/∂x_i = dW/dr(r_ij) (x_i - x_j) / r_ij:

    eq. (4)  dδρ_i/dt = (ρ0 + δρ_i) Σ_j m_j / (ρ0 + δρ_j) (u_i - u_j) ∂W_ij/∂x_i
    eq. (5)  du_i/dt  = - Σ_j m_j [ p_i / (ρ0 + δρ_i)^2 + p_j / (ρ0 + δρ_j)^2 ] ∂W_ij/∂x_i
    eq. (6)  p_i      = c0^2 δρ_i

Leapfrog, δρ at whole steps and u at half steps, dt = t_end / ceil(t_end / (cfl h / c0)):

    u^{1/2}   = u^0 + dt/2 · a(δρ^0)
    δρ^{n+1}  = δρ^n + dt · (4)(u^{n+1/2}, δρ^n)          [drift]
    a^{n+1}   = (5)(δρ^{n+1})
    u^{n+3/2} = u^{n+1/2} + dt · a^{n+1}                 [kick]
    output:  u^n = u^{n+1/2} - dt/2 · a^n

Driven (source-zone) particles are not evolved: in each drift δρ = p_zone(x, t^{n+1}) / c0^2,
in each kick (the initial half-kick too) u = u_zone(x, t^n + dt/2), and at output
u = u_zone(x, t^n). At t = 0 free particles are at rest and driven ones carry the
wave at t = 0.

Sums over pairs are ``np.bincount`` over precomputed (i, j) arrays, so one step
costs a few vectorised passes over the pairs.
"""

from __future__ import annotations

import math
from typing import Tuple

import numpy as np

from .kernels import SmoothingKernel, get_kernel
from .particles import Particles


def neighbour_pairs(x: np.ndarray, radius: float) -> Tuple[np.ndarray, np.ndarray]:
    """All ordered pairs (i, j), i != j, with |x_i - x_j| < ``radius``.

    Sorts the positions, takes for each particle the window of sorted positions
    within ``radius`` (found by ``np.searchsorted``, widened by one entry on each
    side so that rounding in ``x_i ± radius`` cannot drop a pair), and then keeps
    exactly the pairs that pass the test ``|x_i - x_j| < radius`` in float64.

    Returns:
        (i, j): int64 arrays of equal length, sorted by i and then by j.
    """
    x = np.asarray(x, dtype=np.float64)
    n = x.size
    order = np.argsort(x, kind="stable")
    xs = x[order]
    lo = np.maximum(np.searchsorted(xs, xs - radius, side="left") - 1, 0)
    hi = np.minimum(np.searchsorted(xs, xs + radius, side="right") + 1, n)
    width = hi - lo
    a = np.repeat(np.arange(n), width)                         # position in sorted order of i
    start = np.repeat(np.cumsum(width) - width, width)
    b = lo[a] + (np.arange(a.size) - start)                   # position in sorted order of j
    i, j = order[a], order[b]
    keep = (i != j) & (np.abs(x[i] - x[j]) < radius)
    i, j = i[keep], j[keep]
    sort = np.lexsort((j, i))
    return i[sort], j[sort]


def kernel_gradient(x: np.ndarray, i: np.ndarray, j: np.ndarray, kernel: SmoothingKernel, h: float) -> np.ndarray:
    """∂W_ij/∂x_i = dW/dr(r_ij, h) (x_i - x_j) / r_ij in 1D, 1/m^2, for each pair."""
    dx = x[i] - x[j]
    r = np.abs(dx)
    return kernel.dw_dr(r, h, dim=1) * dx / r


def time_step(t_end: float, h: float, c0: float, cfl: float) -> Tuple[float, int]:
    """(dt, n_steps) with dt = t_end / ceil(t_end / (cfl h / c0)).

    A quotient within 1e-9 of a whole number counts as that number, so that round-off
    in t_end / dt_max never adds a step.
    """
    dt_max = cfl * h / c0
    n_steps = max(1, int(math.ceil(t_end / dt_max - 1e-9)))
    return t_end / n_steps, n_steps


class ReferenceScheme:
    """The scheme on a fixed particle set: pairs, gradients and masses precomputed once.

    Args:
        particles: positions, volumes and source zones.
        medium: object with ``c0`` (m/s) and ``rho0`` (kg/m^3).
        kernel: a :class:`SmoothingKernel` or its name.
        h: smoothing length, m.
    """

    def __init__(self, particles: Particles, medium, kernel, h: float):
        self.particles = particles
        self.c0 = float(medium.c0)
        self.rho0 = float(medium.rho0)
        self.kernel = get_kernel(kernel) if isinstance(kernel, str) else kernel
        self.h = float(h)
        self.x = np.asarray(particles.x, dtype=np.float64)
        self.n = self.x.size
        self.mass = self.rho0 * np.asarray(particles.volume, dtype=np.float64)   # m_j = ρ0 V_j
        self.zone_of = np.asarray(particles.zone_of)
        self.free = self.zone_of < 0
        # r < support h exactly as written; a pair at r = support h (a lattice distance when
        # support h / dx is whole) may fall either side by round-off, but there dW/dr = 0
        # up to (round-off)^2, so it adds nothing to the sums.
        i, j = neighbour_pairs(self.x, self.kernel.radius(self.h))
        # driven particles' rates are never used: keep only the pairs of free particles i
        keep = self.free[i]
        self.i, self.j = i[keep], j[keep]
        self.dwdx = kernel_gradient(self.x, self.i, self.j, self.kernel, self.h)

    def _sum_over_j(self, terms: np.ndarray) -> np.ndarray:
        """Σ_j terms_ij for every particle i (0 where i has no pair)."""
        return np.bincount(self.i, weights=terms, minlength=self.n)

    def continuity_rate(self, drho: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Eq. (4): (ρ0 + δρ_i) Σ_j m_j / (ρ0 + δρ_j) (u_i - u_j) ∂W_ij/∂x_i, kg/(m^3 s)."""
        i, j = self.i, self.j
        rho = self.rho0 + drho
        return rho * self._sum_over_j(self.mass[j] / rho[j] * (u[i] - u[j]) * self.dwdx)

    def pressure(self, drho: np.ndarray) -> np.ndarray:
        """Eq. (6): p = c0^2 δρ, Pa."""
        return self.c0**2 * drho

    def acceleration(self, drho: np.ndarray) -> np.ndarray:
        """Eq. (5): - Σ_j m_j [p_i / (ρ0 + δρ_i)^2 + p_j / (ρ0 + δρ_j)^2] ∂W_ij/∂x_i, m/s^2."""
        i, j = self.i, self.j
        rho = self.rho0 + drho
        p_over_rho2 = self.pressure(drho) / rho**2
        return -self._sum_over_j(self.mass[j] * (p_over_rho2[i] + p_over_rho2[j]) * self.dwdx)

    def zone_pressure(self, t: float) -> np.ndarray:
        """Prescribed p on the driven particles at time t (0 on free ones), Pa."""
        out = np.zeros(self.n)
        for z_index, zone in enumerate(self.particles.zones):
            sel = self.zone_of == z_index
            out[sel] = zone.pressure(self.x[sel], t, self.c0)
        return out

    def zone_velocity(self, t: float) -> np.ndarray:
        """Prescribed u on the driven particles at time t (0 on free ones), m/s."""
        out = np.zeros(self.n)
        for z_index, zone in enumerate(self.particles.zones):
            sel = self.zone_of == z_index
            out[sel] = zone.velocity(self.x[sel], t, self.c0, self.rho0)
        return out

    def run(self, dt: float, n_steps: int) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Advance n_steps leapfrog steps of size dt from t = 0; return (x, δρ, p, u) at t = n_steps dt."""
        free, driven = self.free, ~self.free

        # t = 0: free particles at rest, driven ones on the wave
        drho = self.zone_pressure(0.0) / self.c0**2
        u = self.zone_velocity(0.0)

        # opening half-kick: u^{1/2} = u^0 + dt/2 a^0
        a = np.where(free, self.acceleration(drho), 0.0)
        u = np.where(free, u + 0.5 * dt * a, self.zone_velocity(0.5 * dt))

        for n in range(n_steps):
            t_new = (n + 1) * dt
            # drift: δρ^{n+1} = δρ^n + dt (4)(u^{n+1/2}, δρ^n)
            drho_free = drho + dt * self.continuity_rate(drho, u)
            drho = np.where(free, drho_free, self.zone_pressure(t_new) / self.c0**2)
            # kick: a^{n+1} = (5)(δρ^{n+1});  u^{n+3/2} = u^{n+1/2} + dt a^{n+1}
            a = np.where(free, self.acceleration(drho), 0.0)
            u = np.where(free, u + dt * a, self.zone_velocity(t_new + 0.5 * dt))

        # u^n = u^{n+1/2} - dt/2 a^n on free particles; the prescribed u(t^n) on driven ones
        t = n_steps * dt
        u_out = np.where(driven, self.zone_velocity(t), u - 0.5 * dt * a)
        return self.x.copy(), drho, self.pressure(drho), u_out


def run_reference(particles: Particles, medium, config, t_end: float
                  ) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Run the reference scheme from t = 0 to ``t_end`` (s).

    Args:
        particles: the particle set (e.g. from :func:`warp_acoustics.lattice`).
        medium: object with ``c0`` (m/s) and ``rho0`` (kg/m^3), e.g. a ``Medium``.
        config: object with ``dx`` (m), ``h_ratio``, ``kernel`` (name) and ``cfl``,
            e.g. a ``SolverConfig``; h = h_ratio dx.
        t_end: end time, s.

    Returns:
        (x, δρ, p, u) at t_end, float64 arrays of shape (N,), in m, kg/m^3, Pa, m/s.
    """
    h = float(config.h_ratio) * float(config.dx)
    scheme = ReferenceScheme(particles, medium, config.kernel, h)
    dt, n_steps = time_step(float(t_end), h, scheme.c0, float(config.cfl))
    return scheme.run(dt, n_steps)
