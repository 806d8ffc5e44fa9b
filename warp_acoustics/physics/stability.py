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

On the square and cubic lattices (d = 2, 3) σ becomes the vector symbol g(θ)
(:func:`symbol_nd`), and the density diffusion of physics/accuracy.py / physics/diffusion.py
damps each mode by the factor b = ν dt μ(θ)/dx^2 per step (:func:`diffusion_symbol`,
:func:`diffusion_symbol_nd`). :func:`max_stable_cfl` is the one limit for every d,
correction and diffusion (the 1D and the 2D/3D solvers both check it); this module
imports nothing of the options' modules.
"""

from __future__ import annotations

import numpy as np

from warp_acoustics.physics.kernels import SmoothingKernel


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



# ---------------------------------------------------------------------------
# Density diffusion (δ-SPH, physics/accuracy.py) on the lattice
# ---------------------------------------------------------------------------


DIFFUSION_FORMS = ("antuono", "molteni")


def diffusion_symbol(kernel: SmoothingKernel, h_ratio: float, theta, form: str = "antuono") -> np.ndarray:
    """μ(θ) dx^2 of the 1D diffusion operator Σ_j (ψ_ij / 2) 2 V (-W'/r) for θ = k dx (<= 0: it damps).

    Molteni: Σ_m w_m 2 (cos θm - 1); Antuono adds Σ_m w_m σ_g(θ) m sin θm with
    σ_g = σ / M1 the corrected gradient's symbol; w_m = 2 (-W'(m)/m). These are the
    sums of :func:`diffusion_symbol_nd` for d = 1 with the offsets ±m folded together.
    """
    m = np.arange(1, int(np.ceil(kernel.support * h_ratio)) + 1, dtype=np.float64)
    w = -2.0 * kernel.dw_dr(m, h_ratio, dim=1) / m
    theta = np.asarray(theta, dtype=np.float64)
    tm = np.multiply.outer(theta, m)
    mu = 2.0 * (np.cos(tm) - 1.0) @ w
    if form == "antuono":
        sg = symbol(kernel, h_ratio, theta) / gradient_moment(kernel, h_ratio)
        mu = mu + sg * ((m * np.sin(tm)) @ w)
    return mu


def diffusion_symbol_nd(kernel: SmoothingKernel, h_ratio: float, dim: int, theta, form: str = "antuono") -> np.ndarray:
    """μ(θ) dx^2 of the d-dimensional diffusion operator for wavevectors θ = k dx, shape (..., dim) (<= 0).

    With F_o = -W'(|o|)/|o| (dx = 1, V = 1: F_o = (x_j - x_i)·∇_i W_ij / r_ij^2 V_j) the
    diffusion D_i = ν Σ_o ψ_o F_o of physics/accuracy.py maps the mode δρ = e^{iθ·x} to ν μ(θ) δρ with

        Molteni:  μ = Σ_o F_o 2 (cos θ·o - 1),
        Antuono:  μ = Σ_o F_o [2 (cos θ·o - 1) + sin(θ·o) (g̃(θ)·o)],

    g̃ = g / M1 the symbol of the corrected density gradient G (:func:`symbol_nd`: G = i g̃ δρ;
    the pair term -(G_i + G_j)·o F_o keeps only its part even in o).
    """
    return _lattice_sums(kernel, h_ratio, dim, theta, form)[1]


def _lattice_sums(kernel: SmoothingKernel, h_ratio: float, dim: int, theta, form=None):
    """(g(θ) of :func:`symbol_nd`, μ(θ) of :func:`diffusion_symbol_nd` or None without ``form``), sharing sin θ·o."""
    o, g = lattice_weights_nd(kernel, h_ratio, dim)
    phase = np.asarray(theta, dtype=np.float64) @ o.T    # (..., K)
    sines = np.sin(phase)
    grad = sines @ g
    if form is None:
        return grad, None
    r = np.sqrt((o**2).sum(axis=1))
    f = -kernel.dw_dr(r, h_ratio, dim=dim) / r
    mu = (2.0 * (np.cos(phase) - 1.0)) @ f
    if form == "antuono":
        gt = grad / float(gradient_moment_nd(kernel, h_ratio, dim)[0, 0])   # (..., dim)
        mu = mu + (sines * (gt @ o.T)) @ f
    return grad, mu


# ---------------------------------------------------------------------------
# The leapfrog limit, every dimension and option
# ---------------------------------------------------------------------------


def _symbols(kernel, h_ratio, dim, correction, form, with_mu, theta):
    """(|g̃(θ)|, μ(θ) or None) on the modes θ (M,) in 1D, (M, dim) otherwise."""
    if dim == 1:
        sig = symbol(kernel, h_ratio, theta)
        if correction == "kgc":
            sig = sig / gradient_moment(kernel, h_ratio)
        mu = diffusion_symbol(kernel, h_ratio, theta, form) if with_mu else None
    else:
        grad, mu = _lattice_sums(kernel, h_ratio, dim, theta, form if with_mu else None)
        sig = np.linalg.norm(grad, axis=-1)
        if correction == "kgc":
            sig = sig / float(gradient_moment_nd(kernel, h_ratio, dim)[0, 0])
    return sig, mu


def _scores(sig, mu, h_ratio, diffusion):
    """(β + sqrt(β^2 + 4 α), β) per mode: a^2 = CFL^2 α (the wave), b = -CFL β (the diffusion)."""
    alpha = (h_ratio * sig) ** 2                         # a^2 / CFL^2
    beta = np.zeros_like(alpha)
    if mu is not None:
        beta = -diffusion * h_ratio**2 * np.minimum(mu, 0.0)  # -b / CFL
    return beta + np.sqrt(beta**2 + 4.0 * alpha), beta


def _mesh(axes):
    return np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)


_COARSE = {}


def _maxima(kernel, h_ratio, dim, correction, diffusion, form, n_theta):
    """(max_θ (β + sqrt(β^2 + 4 α)), max_θ β) over θ in (0, π]^d: a uniform grid of ``n_theta`` points in 1D
    (θ = 0 left out, where both vanish), in 2D/3D a grid of the quadrant refined twice around each
    maximum's best point (the scores are even in each component of θ on the lattice). The symbols on
    the first grid do not depend on the diffusion's coefficient: they are kept for the next call."""
    with_mu = diffusion > 0.0
    key = (kernel.name, float(h_ratio), dim, correction, form if with_mu else None, n_theta)
    if key not in _COARSE:
        if len(_COARSE) > 64:
            _COARSE.clear()
        th = np.linspace(0.0, np.pi, n_theta)[1:] if dim == 1 else _mesh([np.linspace(0.0, np.pi, {2: 65, 3: 33}[dim])] * dim)
        _COARSE[key] = (th, *_symbols(kernel, h_ratio, dim, correction, form, with_mu, th))
    th0, sig0, mu0 = _COARSE[key]
    coarse = _scores(sig0, mu0, h_ratio, diffusion)
    out = []
    for which in range(2 if with_mu else 1):
        val = coarse[which]
        if dim > 1:
            best, step = th0[np.argmax(val)], np.pi / ({2: 65, 3: 33}[dim] - 1)
            for _ in range(2):
                th = _mesh([np.clip(np.linspace(b - step, b + step, 21), 0.0, np.pi) for b in best])
                val = _scores(*_symbols(kernel, h_ratio, dim, correction, form, with_mu, th), h_ratio,
                              diffusion)[which]
                best = th[np.argmax(val)]
                step /= 10.0
        out.append(float(val.max()))
    return out[0], (out[1] if with_mu else 0.0)


def max_stable_cfl(kernel: SmoothingKernel, h_ratio: float, dim: int = 1, correction: str = "none",
                   diffusion: float = 0.0, diffusion_form: str = "antuono", n_theta: int = 4097) -> float:
    """Largest CFL = c0 dt / h for which the leapfrog is stable on the uniform ``dim``-dimensional lattice.

    Per Fourier mode θ = k dx only the velocity along g(θ) couples to δρ, so one step
    maps (δρ^n, u_g^{n+1/2}) by a 2 x 2 matrix, with a = c0 dt |g̃(θ)| / dx (g̃ = g, or
    g / M1 with the correction ``kgc``; |g| = |σ| in 1D) and b = ν dt μ(θ) / dx^2 the
    diffusion's factor (ν = diffusion h c0, μ :func:`diffusion_symbol_nd`, b = 0 without):
    its determinant is 1 + b, its trace 2 + b - a^2, so it is stable iff -2 <= b <= 0 and
    a^2 <= 4 + 2 b. With a^2 = CFL^2 α(θ) and b = -CFL β(θ), α = (h_ratio |g̃|)^2,
    β = -diffusion h_ratio^2 min(μ, 0), that is, over every mode,

        CFL <= 4 / (β + sqrt(β^2 + 4 α))   and   CFL <= 2 / β,

    i.e. CFL <= min(4 / max_θ (β + sqrt(β^2 + 4 α)), 2 / max_θ β). Without diffusion
    this is 2 / (h_ratio max_θ |g̃|). The maxima are found on the grids of :func:`_maxima`
    (``n_theta`` points in 1D).
    """
    if dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")
    # a pure function of its arguments, asked for several times by each run's checks: kept (the refined grids of
    # 2D/3D cost a tenth of a second a call on a CPU)
    key = (kernel.name, float(h_ratio), dim, correction, float(diffusion), diffusion_form, n_theta)
    if key in _LIMITS:
        return _LIMITS[key]
    q_max, b_max = _maxima(kernel, h_ratio, dim, correction, diffusion, diffusion_form, n_theta)
    limit = 4.0 / q_max if q_max > 0.0 else float("inf")
    if b_max > 0.0:
        limit = min(limit, 2.0 / b_max)
    if len(_LIMITS) > 256:
        _LIMITS.clear()
    _LIMITS[key] = float(limit)
    return float(limit)


_LIMITS = {}


def allowed_diffusion(kernel: SmoothingKernel, h_ratio: float, cfl: float, dim: int = 1, correction: str = "none",
                      diffusion_form: str = "antuono", upper: float = 1.0) -> float:
    """The largest diffusion in [0, ``upper``] whose :func:`max_stable_cfl` is at least ``cfl`` (bisection:
    60 steps in 1D, 40 in 2D/3D, a relative 1e-12 of ``upper``).

    The limit falls as the diffusion grows: what a refusal of a too large diffusion states as allowed.
    """
    lo, hi = 0.0, upper
    for _ in range(60 if dim == 1 else 40):
        mid = 0.5 * (lo + hi)
        ok = max_stable_cfl(kernel, h_ratio, dim, correction, mid, diffusion_form) >= cfl
        lo, hi = (mid, hi) if ok else (lo, mid)
    return lo
