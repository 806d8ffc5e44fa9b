"""Von Neumann analysis of the SPH derivative operator with leapfrog, on a uniform 1D lattice.

Linearised about rest, eqs. (4)-(6) on a lattice of spacing dx (volume V = dx)
read  dδρ_i/dt = -ρ0 (G u)_i,  du_i/dt = -(c0^2/ρ0) (G δρ)_i  with the SPH
derivative

    (G f)_i = Σ_j V f_j ∂W_ij/∂x_i       (the Σ_j V ∂W_ij/∂x_i f_i term vanishes
                                          on an interior lattice by symmetry).

A Fourier mode f_j = exp(i k x_j) is an eigenvector of G with eigenvalue i σ(k),

    σ(k) = -2 dx Σ_{m>=1} dW/dr(m dx) sin(k m dx),

so the semi-discrete modes oscillate at ω(k) = c0 σ(k). Leapfrog (kick-drift-kick)
is stable when dt ω <= 2 for every resolved k in (0, π/dx], i.e.

    CFL = c0 dt / h  <=  2 / (h max_k σ(k)).

For k -> 0, σ(k)/k -> M1 = -2 dx Σ_m (m dx) dW/dr(m dx), the discrete first
moment of the kernel gradient: the long-wave phase speed is M1 c0, so M1 != 1
is a phase-speed error that no refinement at fixed h/dx removes.
"""

from __future__ import annotations

import numpy as np

from .kernels import SmoothingKernel


def _lattice_terms(kernel: SmoothingKernel, h_ratio: float):
    m = np.arange(1, int(np.ceil(kernel.support * h_ratio)) + 1, dtype=np.float64)
    # dx = 1, h = h_ratio: dimensionless lattice
    return m, kernel.dw_dr(m, h_ratio, dim=1)


def symbol(kernel: SmoothingKernel, h_ratio: float, theta) -> np.ndarray:
    """σ(k) dx for θ = k dx in [0, π] (dimensionless)."""
    m, dw = _lattice_terms(kernel, h_ratio)
    theta = np.asarray(theta, dtype=np.float64)
    return -2.0 * np.sin(np.multiply.outer(theta, m)) @ dw


def gradient_moment(kernel: SmoothingKernel, h_ratio: float) -> float:
    """M1 = -2 dx Σ_m (m dx) dW/dr(m dx): long-wave phase speed over c0 (1 when exact)."""
    m, dw = _lattice_terms(kernel, h_ratio)
    return float(-2.0 * np.sum(m * dw))


def max_stable_cfl(kernel: SmoothingKernel, h_ratio: float, n_theta: int = 4097) -> float:
    """Largest CFL = c0 dt / h for which leapfrog is stable on the uniform lattice."""
    theta = np.linspace(0.0, np.pi, n_theta)
    s_max = float(np.max(np.abs(symbol(kernel, h_ratio, theta))))
    if s_max <= 0.0:
        return float("inf")
    # dt c0 σ_max <= 2  with  σ_max = s_max / dx,  dt = CFL h / c0,  h = h_ratio dx
    return 2.0 / (h_ratio * s_max)


def phase_speed_ratio(kernel: SmoothingKernel, h_ratio: float, k_dx) -> np.ndarray:
    """c_num / c0 = σ(k)/k of the semi-discrete scheme at wavenumbers ``k_dx`` = k dx."""
    k_dx = np.asarray(k_dx, dtype=np.float64)
    return symbol(kernel, h_ratio, k_dx) / k_dx
