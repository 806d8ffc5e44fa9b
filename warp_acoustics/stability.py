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


# ---------------------------------------------------------------------------
# The same limit for an actual particle set (ends, source zones, disorder)
# ---------------------------------------------------------------------------


def operator_matrices(x, volume, kernel: SmoothingKernel, h: float, free=None):
    """The linearised SPH operators of eqs. (4)-(5) assembled on particles at ``x``.

    About rest, with V_j = m_j / ρ0 and G_ij = ∂W_ij/∂x_i,

        dδρ_i/dt = ρ0 (D u)_i,          (D u)_i = Σ_j V_j (u_i - u_j) G_ij   (eq. 4)
        du_i/dt  = -(c0^2/ρ0) (S δρ)_i,  (S f)_i = Σ_j V_j (f_i + f_j) G_ij   (eq. 5)

    restricted to the ``free`` particles (driven ones are prescribed: they force
    the free ones but are no unknowns). Returns (D, S) as dense arrays, shape
    (n_free, n_free). Dense: meant for analysis of up to a few thousand particles.
    """
    x = np.asarray(x, dtype=np.float64)
    v = np.asarray(volume, dtype=np.float64)
    free = np.ones(x.shape, dtype=bool) if free is None else np.asarray(free, dtype=bool)
    r = x[:, None] - x[None, :]
    g = np.where(r != 0.0, kernel.dw_dr(np.abs(r), h, dim=1) * np.sign(r), 0.0)
    vg = g * v[None, :]
    diag = vg.sum(axis=1)  # Σ_j V_j G_ij, over driven neighbours too
    d = -vg
    s = vg.copy()
    np.fill_diagonal(d, diag)
    np.fill_diagonal(s, diag)
    return d[np.ix_(free, free)], s[np.ix_(free, free)]


def operator_max_stable_cfl(x, volume, kernel: SmoothingKernel, h: float, free=None) -> float:
    """Largest CFL = c0 dt / h for which leapfrog is stable on these particles.

    Eliminating u gives d²δρ/dt² = -c0^2 D S δρ. Because D = V^-1 S^T V, the
    matrix D S is similar to B^T B with B = V^(1/2) S V^(-1/2): its eigenvalues
    are real, >= 0, the squares of B's singular values. Leapfrog is stable for
    c0 dt sqrt(λ_max) <= 2, i.e. CFL <= 2 / (h ||B||_2). On a long uniform lattice
    this tends to :func:`max_stable_cfl`; on a disordered set it is what the
    uniform-lattice analysis cannot tell.
    """
    _, s = operator_matrices(x, volume, kernel, h, free)
    v = np.asarray(volume, dtype=np.float64)
    if free is not None:
        v = v[np.asarray(free, dtype=bool)]
    sq = np.sqrt(v)
    b = sq[:, None] * s / sq[None, :]
    norm = float(np.linalg.norm(b, 2))
    return float("inf") if norm == 0.0 else 2.0 / (h * norm)


# ---------------------------------------------------------------------------
# The d-dimensional lattice (square in 2D, cubic in 3D)
# ---------------------------------------------------------------------------


def lattice_weights_nd(kernel: SmoothingKernel, h_ratio: float, dim: int):
    """Offsets o (K, dim) and V ∇W_o (K, dim) of the lattice with dx = 1, h = h_ratio.

    ∇W_o = ∇_i W(x_i - x_j) for x_j = x_i + o: odd in o.
    """
    radius = kernel.support * h_ratio * (1.0 - 1e-9)
    m = int(np.ceil(radius))
    grids = np.meshgrid(*([np.arange(-m, m + 1)] * dim), indexing="ij")
    o = np.stack([g.ravel() for g in grids], axis=1).astype(np.float64)
    r = np.sqrt((o**2).sum(axis=1))
    keep = (r > 0.0) & (r < radius)
    o, r = o[keep], r[keep]
    return o, (kernel.dw_dr(r, h_ratio, dim=dim) / r)[:, None] * (-o)


def gradient_moment_nd(kernel: SmoothingKernel, h_ratio: float, dim: int) -> np.ndarray:
    """M = Σ_j V ∇_i W_ij ⊗ (x_j - x_i) on the d-dimensional lattice (d x d; M1 I by symmetry).

    The SPH gradient of a linear field a·x is M a: M1 = M[0, 0] is the long-wave
    phase speed over c0, as :func:`gradient_moment` in 1D.
    """
    o, g = lattice_weights_nd(kernel, h_ratio, dim)
    return g.T @ o


def symbol_nd(kernel: SmoothingKernel, h_ratio: float, dim: int, theta) -> np.ndarray:
    """g(θ) dx = Σ_o V ∇W_o sin(θ·o) for wavevectors θ = k dx, shape (..., dim).

    A mode e^{i k·x} has eq. (5)'s gradient i g(θ) and eq. (4)'s divergence
    i g(θ)·û, so the semi-discrete modes oscillate at ω = c0 |g(θ)| / dx.
    """
    o, g = lattice_weights_nd(kernel, h_ratio, dim)
    theta = np.asarray(theta, dtype=np.float64)
    return np.sin(theta @ o.T) @ g


def max_stable_cfl_nd(kernel: SmoothingKernel, h_ratio: float, dim: int, correction: str = "none") -> float:
    """Largest CFL = c0 dt / h for which leapfrog is stable on the d-dimensional lattice.

    Stable iff dt c0 max_θ |g(θ)| / dx <= 2 (worst wavevector, every direction);
    the maximum is found on a grid of the Brillouin zone refined twice around
    its best point. The correction on a periodic lattice divides g by M1.
    """
    if dim == 1:
        from .accuracy import max_stable_cfl as cfl_1d  # the 1D limit as the 1D solver states it

        return cfl_1d(kernel, h_ratio, correction) if correction != "none" else max_stable_cfl(kernel, h_ratio)
    n = {2: 65, 3: 33}[dim]
    axes = [np.linspace(0.0, np.pi, n)] * dim  # |g| is even in each component of θ on the lattice
    th = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)
    best = th[np.argmax(np.linalg.norm(symbol_nd(kernel, h_ratio, dim, th), axis=1))]
    step = np.pi / (n - 1)
    for _ in range(2):
        local = [np.clip(np.linspace(b - step, b + step, 21), 0.0, np.pi) for b in best]
        th = np.stack([a.ravel() for a in np.meshgrid(*local, indexing="ij")], axis=1)
        mag = np.linalg.norm(symbol_nd(kernel, h_ratio, dim, th), axis=1)
        best = th[np.argmax(mag)]
        step /= 10.0
    g_max = float(mag.max())
    if correction == "kgc":
        g_max /= float(gradient_moment_nd(kernel, h_ratio, dim)[0, 0])
    return float("inf") if g_max <= 0.0 else 2.0 / (h_ratio * g_max)
