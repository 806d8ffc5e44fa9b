"""The plain-NumPy reference of the fourth-order gradient (``order=4``), for the tests.

Written from the definition, not from physics/high_order.py: for each particle i, the weights
g_ij (j over the neighbours of :func:`warp_acoustics.solver.reference.pairs` and i itself) are
the solution of least norm Σ_j g_j^2 / φ_ij (φ_ij = V_j W_ij) of the reproduction conditions

    Σ_j g_j (x_j - x_i)^α = ∂_c (x - x_i)^α at x_i = [α = e_c]     for every |α| <= 3,

i.e. the derivative along axis c that is exact for every cubic. With the leapfrog term ``nu2``
(m^2) the right-hand side is that of ∂_c + nu2 ∂_c Δ instead: it gains 6 nu2 for α = 3 e_c and
2 nu2 for α = e_c + 2 e_b (b ≠ c). Found per particle with ``numpy.linalg.lstsq`` on the system
in metres (no change of units). That minimiser is the moving-least-squares derivative of the module physics/high_order.py
derives by its normal equations; the two share no code. The pair weight is
w_ij = ρ0 g_ij (the self weight g_ii folds into the pair forms: Σ_j g_ij = 0).

:func:`run` is the leapfrog of solver/reference.py's module doc (kick-drift-kick, δρ at
whole steps, u at half steps) with these weights in eqs. (4)-(5):

    dδρ_i/dt = ρ_i Σ_j (1/ρ_j) (u_i - u_j)·w_ij,     du_i/dt = -Σ_j (pr_i + pr_j) w_ij,

ρ = ρ0 + δρ (``paper``) or ρ0 (``linear``), pr = c0^2 δρ / ρ^2; periodic boxes only.
"""

from __future__ import annotations

import itertools

import numpy as np

from warp_acoustics.solver.reference import pairs


def _exponents(d: int, degree: int):
    return [a for a in itertools.product(range(degree + 1), repeat=d) if sum(a) <= degree]


def fitted_weights(x, volume, rho0: float, kernel, h: float, box=None, degree: int = 3, nu2: float = 0.0):
    """(i, j, w): the pairs of :func:`pairs` at radius support h (sorted by i then j) and w (nnz, d) =
    ρ0 g_ij, kg/m^(d+1) (module doc). ``x`` (N, d) m, ``volume`` (N,) m^d, ``box`` the periods (m)."""
    x = np.asarray(x, dtype=np.float64)
    x = x[:, None] if x.ndim == 1 else x
    n, d = x.shape
    volume = np.broadcast_to(np.asarray(volume, dtype=np.float64), (n,))
    i, j, rv = pairs(x, kernel.radius(h), box)
    expo = _exponents(d, degree)
    w = np.zeros((i.size, d))
    start = np.searchsorted(i, np.arange(n + 1))
    for p in range(n):
        sl = slice(start[p], start[p + 1])
        xji = np.vstack([np.zeros((1, d)), -rv[sl]])          # x_j - x_i: i itself first
        r = np.sqrt((xji**2).sum(axis=1))
        phi = np.concatenate([[volume[p]], volume[j[sl]]]) * kernel.w(r, h, dim=d)
        b = np.array([[np.prod(xji[k] ** np.array(a)) for k in range(xji.shape[0])] for a in expo])  # (nb, K+1)
        root = np.sqrt(phi)
        for c in range(d):
            rhs = np.zeros(len(expo))
            for k, a in enumerate(expo):
                a = np.array(a)
                if sum(a) == 1 and a[c] == 1:
                    rhs[k] = 1.0
                elif sum(a) == 3 and a[c] == 3:
                    rhs[k] = 6.0 * nu2                       # ∂_c ∂_c^2 x_c^3
                elif sum(a) == 3 and a[c] == 1 and np.max(a) == 2:
                    rhs[k] = 2.0 * nu2                       # ∂_c ∂_b^2 x_c x_b^2
            z = np.linalg.lstsq(b * root[None, :], rhs, rcond=None)[0]
            w[sl, c] = rho0 * (root * z)[1:]
    return i, j, w


def run(x, volume, rho0: float, c0: float, kernel, h: float, dt: float, n_steps: int, box, initial,
        formulation: str = "paper", time_correction: bool = True, start_correction: bool = True) -> dict:
    """Leapfrog (module doc) from ``initial`` = (δρ0 (N,) kg/m^3, u0 (N, d) m/s) for ``n_steps`` of ``dt`` s;
    ``time_correction``: the weights of ∇ + (c0 dt)^2/24 ∇Δ (the modified equation of leapfrog:
    sin(ω dt/2) = c0 dt σ/2 makes ω = c0 σ (1 + (c0 dt σ)^2/24 + ...), which that term cancels);
    ``start_correction``: the opening half-kick u^0 + dt/2 a(δρ^0 + dt/4 D(v)), v = u^0 - dt/4 a(dt/4 D(u^0))
    (D the continuity's rate, with 1/ρ_j of δρ^0 and, from rest, ρ_i = ρ0), i.e. with the terms
    (dt^2/8) a(D(u^0)) - (dt^4/128) a(D(a(D(u^0)))) of the scheme's own start (solver/stepper.Stepper.start), in
    place of u^0 + dt/2 a(δρ^0).

    Returns dict(drho (N,), p (N,) Pa, u (N, d) m/s synchronised to the last whole step, t s)."""
    x = np.asarray(x, dtype=np.float64)
    x = x[:, None] if x.ndim == 1 else x
    n, d = x.shape
    i, j, w = fitted_weights(x, volume, rho0, kernel, h, box, nu2=(c0 * dt) ** 2 / 24.0 if time_correction else 0.0)
    linear = formulation == "linear"

    def rho(dr):
        return np.full(n, rho0) if linear else rho0 + dr

    def acceleration(dr):
        r = rho(dr)
        pr = c0**2 * dr / r**2
        s = pr[i] + pr[j]
        return np.stack([-np.bincount(i, weights=s * w[:, a], minlength=n) for a in range(d)], axis=-1)

    def continuity(dr, u, r_j=None):
        r = rho(dr)
        terms = np.sum((u[i] - u[j]) * w, axis=1) / (r if r_j is None else r_j)[j]
        return r * np.bincount(i, weights=terms, minlength=n)

    drho = np.asarray(initial[0], dtype=np.float64).reshape(n).copy()
    u = np.asarray(initial[1], dtype=np.float64).reshape(n, d).copy()
    if start_correction and np.any(u != 0.0):
        v = u - 0.25 * dt * acceleration(0.25 * dt * continuity(np.zeros(n), u, r_j=rho(drho)))
        a = acceleration(drho + 0.25 * dt * continuity(drho, v))
    else:
        a = acceleration(drho)
    u = u + 0.5 * dt * a
    for _ in range(int(n_steps)):
        drho = drho + dt * continuity(drho, u)
        a = acceleration(drho)
        u = u + dt * a
    return dict(drho=drho, p=c0**2 * drho, u=u - 0.5 * dt * a, t=int(n_steps) * dt)
