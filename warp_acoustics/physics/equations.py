"""The paper's SPH equations of linear acoustics as Warp functions and kernels.

Units: positions m, δρ kg/m^3, p Pa, u m/s, masses kg (per unit cross-section in
1D, per unit length in 2D), ∇W 1/m^(d+1). Every function is generic over float32/float64 (``Any``
arguments take the run's precision); time is always float64.

The three equations each live in one function:

* :func:`continuity_eq4` — eq. (4), density-change rate,
* :func:`momentum_eq5`   — eq. (5), pressure-gradient acceleration (with the
  minus sign the printed equation lacks),
* :func:`state_eq6`      — eq. (6), linear equation of state.

They are written over per-particle quantities that change only when δρ does —
1/ρ_j and p_j/ρ_j^2, stored by the kernel that updates δρ — and over the pair
weight m_j ∂W_ij/∂x_i, so that no pair recomputes a division.

The per-pair summands (:func:`pair_continuity`, :func:`pair_momentum`; the
diffusion's are physics/diffusion.py's) hand them to a
neighbour structure's loop, which decides which j are visited and with which
weight (structures/: the band, lattice, CSR and search, in every dimension the
solver runs). solver/step_kernels.py fuses each rate with the leapfrog update that
consumes it (the drift of δρ, the kick of u) in the solver's kernels.
"""

from typing import Any

import warp as wp


# ---------------------------------------------------------------------------
# The equations
# ---------------------------------------------------------------------------


@wp.func
def state_eq6(drho: Any, c0: Any):
    """Eq. (6), linear state equation:  p_i = c0^2 δρ_i."""
    return c0 * c0 * drho


@wp.func
def inner(a: wp.float32, b: wp.float32):
    """a · b: the product of two scalars (1D) ..."""
    return a * b


@wp.func
def inner(a: wp.float64, b: wp.float64):
    """... or the dot product of two vectors (2D, 3D), so that eq. (4) is one function in every dimension."""
    return a * b


@wp.func
def inner(a: wp.types.vector(length=Any, dtype=wp.float32), b: wp.types.vector(length=Any, dtype=wp.float32)):
    return wp.dot(a, b)


@wp.func
def inner(a: wp.types.vector(length=Any, dtype=wp.float64), b: wp.types.vector(length=Any, dtype=wp.float64)):
    return wp.dot(a, b)


@wp.func
def continuity_eq4(inv_rho_j: Any, u_ij: Any, m_dwdx_ij: Any):
    """Summand of eq. (4), the density-change rate:

        d(δρ_i)/dt = (ρ0 + δρ_i) Σ_j  m_j / (ρ0 + δρ_j)  u_ij · ∇_i W_ij,
        u_ij = u_i - u_j,

    given 1/ρ_j, u_ij and the pair weight m_j ∇_i W_ij (in 1D the scalar
    m_j ∂W_ij/∂x_i; in 2D and 3D vectors, u_ij too). The caller multiplies the
    sum by ρ_i = ρ0 + δρ_i.
    """
    return inner(inv_rho_j * u_ij, m_dwdx_ij)


@wp.func
def momentum_eq5(pr_i: Any, pr_j: Any, m_dwdx_ij: Any):
    """Summand of eq. (5), the pressure-gradient acceleration:

        du_i/dt = - Σ_j m_j [ p_i / (ρ0 + δρ_i)^2 + p_j / (ρ0 + δρ_j)^2 ] ∇_i W_ij,

    given pr = p/ρ^2 of both particles (:func:`pressure_over_rho2`) and the pair
    weight m_j ∇_i W_ij (a scalar in 1D, a vector in 2D and 3D). The minus sign, missing in the printed equation,
    makes pressure push from high to low: without it the scheme is unstable.
    """
    return -(pr_i + pr_j) * m_dwdx_ij


@wp.func
def pressure_over_rho2(drho: Any, inv_rho: Any, c0: Any):
    """p / ρ^2 with p from eq. (6), given 1/ρ = 1/(ρ0 + δρ): the per-particle factor of eq. (5)."""
    return state_eq6(drho, c0) * inv_rho * inv_rho


# ---------------------------------------------------------------------------
# The per-pair summands: handed to a neighbour structure's loop (structures/)
# ---------------------------------------------------------------------------
#
# A structure's ``loop(summand)`` sums summand(i, j, w_ij, a, b) over the
# neighbours j of i, w_ij its pair weight (m_j ∇_i W_ij for eqs. (4)-(5); the
# diffusion's pair values), a and b per-particle arrays. Each
# equation is written here once for every structure and dimension.


@wp.func
def pair_continuity(i: int, j: int, w: Any, u: wp.array(dtype=Any), inv_rho: wp.array(dtype=Any)):
    """Summand of eq. (4) for the pair (i, j): (1/ρ_j) (u_i - u_j) · w_ij."""
    return continuity_eq4(inv_rho[j], u[i] - u[j], w)


@wp.func
def pair_continuity_linear(i: int, j: int, w: Any, u: wp.array(dtype=Any), unused: wp.array(dtype=Any)):
    """Summand of eq. (4) with the linearised rates (ρ = ρ0 throughout): ρ_i / ρ_j = 1, so (u_i - u_j) · w_ij.

    Reads no 1/ρ_j: one load per neighbour fewer than :func:`pair_continuity`.
    """
    return continuity_eq4(type(w[0])(1.0), u[i] - u[j], w)


@wp.func
def pair_momentum(i: int, j: int, w: Any, pr: wp.array(dtype=Any), unused: wp.array(dtype=Any)):
    """Summand of eq. (5) for the pair (i, j): -(p_i/ρ_i^2 + p_j/ρ_j^2) w_ij."""
    return momentum_eq5(pr[i], pr[j], w)


# ---------------------------------------------------------------------------
# Per-particle state: δρ and what the rates need of it
# ---------------------------------------------------------------------------


@wp.func
def store_density(i: int, drho: Any, rho0: Any, c0: Any, linear: int, drho_out: wp.array(dtype=Any),
                  inv_rho_out: wp.array(dtype=Any), pr_out: wp.array(dtype=Any)):
    """Store δρ_i with 1/ρ_i and p_i/ρ_i^2; ``linear`` puts ρ0 in place of ρ (physics/accuracy.py)."""
    rho = rho0 + drho
    if linear != 0:
        rho = rho0
    inv_rho = type(drho)(1.0) / rho  # the only division per particle and step
    drho_out[i] = drho
    inv_rho_out[i] = inv_rho
    pr_out[i] = pressure_over_rho2(drho, inv_rho, c0)


#: particles per thread of the energy kernels' partial sums (step_kernels.make_aux_kernels)
ENERGY_CHUNK = 256
