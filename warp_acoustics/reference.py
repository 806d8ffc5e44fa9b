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

The accuracy options of the fast path (:mod:`warp_acoustics.accuracy`), from
their written definitions too (this module does not import that one either):

* ``correction="kgc"``: every pair weight m_j ∂W_ij/∂x_i of particle i, in eqs. (4)
  and (5), times L_i = 1 / Σ_j V_j (x_j - x_i) ∂W_ij/∂x_i (V_j = m_j / ρ0);
* ``formulation="linear"``: ρ0 in place of ρ = ρ0 + δρ in eqs. (4) and (5) (the
  factor ρ_i, 1/ρ_j and p/ρ^2);
* ``diffusion=delta``: eq. (4) gains D_i = delta h c0 Σ_j ψ_ij (x_j - x_i)/r_ij^2
  ∂W_ij/∂x_i V_j, evaluated from δρ^n in the drift, with ψ_ij = 2 (δρ_j - δρ_i) -
  (G_i + G_j)(x_j - x_i) (``antuono``) or 2 (δρ_j - δρ_i) (``molteni``), and
  G_i = L_i Σ_j V_j (δρ_j - δρ_i) ∂W_ij/∂x_i the corrected density gradient
  (corrected whatever ``correction`` is), over every particle's neighbours.

Sums over pairs are ``np.bincount`` over precomputed (i, j) arrays, so one step
costs a few vectorised passes over the pairs.
"""

from __future__ import annotations

import math
import numbers
from typing import Tuple

import numpy as np

from .errors import ConfigError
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
        correction, formulation, diffusion, diffusion_form: the accuracy options
            (module docstring); the defaults are the paper's scheme.
    """

    CORRECTIONS = ("none", "kgc")
    FORMULATIONS = ("paper", "linear")
    DIFFUSION_FORMS = ("antuono", "molteni")

    def __init__(self, particles: Particles, medium, kernel, h: float, correction: str = "none",
                 formulation: str = "paper", diffusion: float = 0.0, diffusion_form: str = "antuono"):
        for name, value, allowed in (("correction", correction, self.CORRECTIONS),
                                     ("formulation", formulation, self.FORMULATIONS),
                                     ("diffusion_form", diffusion_form, self.DIFFUSION_FORMS)):
            if value not in allowed:
                raise ConfigError(name, f"must be one of {', '.join(allowed)}, got {value!r}")
        if not (isinstance(diffusion, numbers.Real) and not isinstance(diffusion, bool) and math.isfinite(diffusion)
                and diffusion >= 0.0):
            raise ConfigError("diffusion", f"must be a finite number >= 0, got {diffusion!r}")
        self.particles = particles
        self.c0 = float(medium.c0)
        self.rho0 = float(medium.rho0)
        self.kernel = get_kernel(kernel) if isinstance(kernel, str) else kernel
        self.h = float(h)
        self.linear = formulation == "linear"
        self.diffusion = float(diffusion)
        self.antuono = diffusion_form == "antuono"
        self.x = np.asarray(particles.x, dtype=np.float64)
        self.n = self.x.size
        self.volume = np.asarray(particles.volume, dtype=np.float64)
        self.mass = self.rho0 * self.volume                                     # m_j = ρ0 V_j
        self.zone_of = np.asarray(particles.zone_of)
        self.free = self.zone_of < 0
        # r < support h exactly as written; a pair at r = support h (a lattice distance when
        # support h / dx is whole) may fall either side by round-off, but there dW/dr = 0
        # up to (round-off)^2, so it adds nothing to the sums.
        ia, ja = neighbour_pairs(self.x, self.kernel.radius(self.h))
        dwdx_all = kernel_gradient(self.x, ia, ja, self.kernel, self.h)
        # L_i over all neighbours of i (driven ones too); 1 where the moment vanishes
        moment = np.bincount(ia, weights=self.volume[ja] * (self.x[ja] - self.x[ia]) * dwdx_all, minlength=self.n)
        self.kgc = np.where(moment != 0.0, 1.0 / np.where(moment != 0.0, moment, 1.0), 1.0)
        # the corrected density gradient of the diffusion needs every particle's row
        self.ia, self.ja, self.grad_w = ia, ja, self.kgc[ia] * self.volume[ja] * dwdx_all
        # driven particles' rates are never used: keep only the pairs of free particles i
        keep = self.free[ia]
        self.i, self.j = ia[keep], ja[keep]
        self.dwdx = dwdx_all[keep]
        if correction == "kgc":
            self.dwdx = self.kgc[self.i] * self.dwdx
        xji = self.x[self.j] - self.x[self.i]
        # D_i = Σ_j nu ψ_ij (x_j - x_i) / r^2 ∂W_ij/∂x_i V_j,  nu = delta h c0
        self.diff_w = self.diffusion * self.h * self.c0 * xji / xji**2 * dwdx_all[keep] * self.volume[self.j]
        self.xji = xji

    def _sum_over_j(self, terms: np.ndarray) -> np.ndarray:
        """Σ_j terms_ij for every particle i (0 where i has no pair)."""
        return np.bincount(self.i, weights=terms, minlength=self.n)

    def _rho(self, drho: np.ndarray) -> np.ndarray:
        """ρ as the rates use it: ρ0 + δρ, or ρ0 with the linearised rates."""
        return np.full_like(drho, self.rho0) if self.linear else self.rho0 + drho

    def density_gradient(self, drho: np.ndarray) -> np.ndarray:
        """G_i = L_i Σ_j V_j (δρ_j - δρ_i) ∂W_ij/∂x_i on every particle, kg/m^4."""
        return np.bincount(self.ia, weights=self.grad_w * (drho[self.ja] - drho[self.ia]), minlength=self.n)

    def diffusion_rate(self, drho: np.ndarray) -> np.ndarray:
        """The δ-SPH term D_i of eq. (4), kg/(m^3 s); 0 without diffusion."""
        if self.diffusion == 0.0:
            return np.zeros(self.n)
        i, j = self.i, self.j
        psi = 2.0 * (drho[j] - drho[i])
        if self.antuono:
            g = self.density_gradient(drho)
            psi = psi - (g[i] + g[j]) * self.xji
        return self._sum_over_j(psi * self.diff_w)

    def continuity_rate(self, drho: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Eq. (4): ρ_i Σ_j m_j / ρ_j (u_i - u_j) ∂W_ij/∂x_i (+ D_i), kg/(m^3 s); ρ = ρ0 + δρ (or ρ0)."""
        i, j = self.i, self.j
        rho = self._rho(drho)
        return rho * self._sum_over_j(self.mass[j] / rho[j] * (u[i] - u[j]) * self.dwdx) + self.diffusion_rate(drho)

    def pressure(self, drho: np.ndarray) -> np.ndarray:
        """Eq. (6): p = c0^2 δρ, Pa."""
        return self.c0**2 * drho

    def acceleration(self, drho: np.ndarray) -> np.ndarray:
        """Eq. (5): - Σ_j m_j [p_i / ρ_i^2 + p_j / ρ_j^2] ∂W_ij/∂x_i, m/s^2; ρ = ρ0 + δρ (or ρ0)."""
        i, j = self.i, self.j
        rho = self._rho(drho)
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
            e.g. a ``SolverConfig``; h = h_ratio dx. Its ``correction``,
            ``formulation``, ``diffusion`` and ``diffusion_form``, where present,
            select the accuracy options (absent: the paper's scheme).
        t_end: end time, s.

    Returns:
        (x, δρ, p, u) at t_end, float64 arrays of shape (N,), in m, kg/m^3, Pa, m/s.
    """
    h = float(config.h_ratio) * float(config.dx)
    options = {name: getattr(config, name) for name in ("correction", "formulation", "diffusion", "diffusion_form")
               if hasattr(config, name)}
    scheme = ReferenceScheme(particles, medium, config.kernel, h, **options)
    dt, n_steps = time_step(float(t_end), h, scheme.c0, float(config.cfl))
    return scheme.run(dt, n_steps)
