"""Accuracy options of the scheme: gradient correction, linearised rates, density diffusion.

All three are off by default, which is the paper's scheme.

Kernel gradient correction (``correction="kgc"``)
    The SPH derivative of a linear field on particle i is Σ_j V_j (x_j - x_i)
    ∂W_ij/∂x_i = M_i times the exact one; on a uniform lattice M_i is the
    gradient moment M1 of :mod:`warp_acoustics.physics.stability` (1.0224 for the cubic
    spline at h = 1.3 dx), so the long-wave phase speed is M1 c0. The
    correction (first-order consistency, the 1D case of the CSPM / KGC family)
    multiplies every pair weight m_j ∂W_ij/∂x_i of particle i by

        L_i = 1 / Σ_j V_j (x_j - x_i) ∂W_ij/∂x_i,

    which makes the derivative of a linear field exact on every particle, ends
    of the domain included (in d dimensions L_i is the inverse of the d x d moment
    matrix, solver/simulation.py). Particles do not move, so L_i is computed once and
    folded into the stored pair weights: it costs nothing per step. On the lattice
    it scales the operator's symbol by 1/M1, so the stable CFL by M1.

Linearised rates (``formulation="linear"``)
    Eqs. (4) and (5) carry ρ = ρ0 + δρ. On fixed particles of fixed mass
    m_j = ρ0 V_j their continuum limits are ∂δρ/∂t = -ρ0 ∂u/∂x and
    ∂u/∂t = -ρ0 ∂(p/ρ^2)/∂x = -(c0^2/ρ0)(1 - 3 δρ/ρ0 + ...) ∂δρ/∂x: the wave
    speed is c0 (1 - 2 δρ/ρ0 + ...), so a wave of amplitude pA steepens and
    grows a second harmonic of relative amplitude k x pA / (ρ0 c0^2) at a
    distance x from the source (3.3e-3 at x = 52 m in the one-way scene). The
    analytic solution the scenes compare with is that of the linear equations;
    ``linear`` evaluates eqs. (4) and (5) with ρ0 in place of ρ (1/ρ_j = 1/ρ0,
    p/ρ^2 = p/ρ0^2, the factor ρ_i of eq. (4) = ρ0), which is exactly that.

Density diffusion (``diffusion=delta``, δ-SPH)
    Adds to eq. (4) the term of Molteni & Colagrossi (2009), in the form of
    Antuono et al. (2010):

        D_i = delta h c0 Σ_j ψ_ij (x_j - x_i)/r_ij^2 ∂W_ij/∂x_i V_j,
        ψ_ij = 2 (δρ_j - δρ_i) - (G_i + G_j)(x_j - x_i)          (``antuono``)
        ψ_ij = 2 (δρ_j - δρ_i)                                    (``molteni``)

    with G_i = L_i Σ_j V_j (δρ_j - δρ_i) ∂W_ij/∂x_i the corrected density
    gradient, evaluated from δρ^n in an extra pass before each drift. The
    ``molteni`` form is a Laplacian: it damps a wave of wavenumber k at the
    rate delta h c0 M1 k^2 / 2, whatever k h. The ``antuono`` form vanishes on
    linear fields; on the lattice its symbol is O((k h)^4): it damps the
    grid-scale ripples behind a front and leaves a resolved wave almost
    untouched. :func:`warp_acoustics.physics.stability.max_stable_cfl` gives the leapfrog limit
    with it, in every dimension (:func:`warp_acoustics.physics.stability.diffusion_symbol_nd`).

The structures that store their weights (``update="once"``: band, lattice, CSR)
implement the options; the search structure (``update="every_step"``) refuses
them (:func:`check_supported`).
"""


import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.physics.kernels import SmoothingKernel
from warp_acoustics.physics.stability import DIFFUSION_FORMS, gradient_moment, gradient_moment_nd, symbol  # noqa: F401 (DIFFUSION_FORMS: one name)

CORRECTIONS = ("none", "kgc")
FORMULATIONS = ("paper", "linear")


def is_plain(config) -> bool:
    """True when the configuration is the paper's scheme (no option of this module on)."""
    return (config.correction == "none" and config.formulation == "paper" and config.diffusion == 0.0)


def check_supported(config) -> None:
    """ConfigError when an option of this module is asked of a path that lacks it."""
    if config.update != "once" and not is_plain(config):
        on = [f"{name}={getattr(config, name)!r}" for name, off in
              (("correction", "none"), ("formulation", "paper"), ("diffusion", 0.0)) if getattr(config, name) != off]
        raise ConfigError("update", f"{', '.join(on)} need update='once' (a structure that stores its pair weights, where the "
                          f"correction and the diffusion weights are precomputed); got update={config.update!r}")


def leading_dispersion(kernel: SmoothingKernel, h_ratio: float, correction: str = "none") -> dict:
    """Leading-order dispersion of the scheme for long waves, from the lattice symbol.

    The semi-discrete phase speed is c/c0 = m1 (1 - beta (k h)^2 + ...), with
    m1 = M1 (1 with the correction); leapfrog adds + CFL^2 (k h)^2 / 24, so the
    fully discrete phase speed error is m1 - 1 - (beta - CFL^2/24)(k h)^2.
    Returns ``m1``, ``beta`` and ``cfl_cancel`` = sqrt(24 beta), the CFL at which
    the two (k h)^2 terms cancel (compare with :func:`warp_acoustics.physics.stability.max_stable_cfl`).
    """
    m1 = gradient_moment(kernel, h_ratio)
    theta = np.array([1e-3, 2e-3])
    ratio = symbol(kernel, h_ratio, theta) / theta / m1          # 1 - beta (theta h_ratio)^2
    beta = float((ratio[0] - ratio[1]) / ((theta[1] ** 2 - theta[0] ** 2) * h_ratio**2))
    return {"m1": 1.0 if correction == "kgc" else m1, "beta": beta,
            "cfl_cancel": float(np.sqrt(24.0 * beta)) if beta > 0 else float("nan")}


# ---------------------------------------------------------------------------
# Warp kernels: the drift with the options (the kick is the paper's band kernel)
# ---------------------------------------------------------------------------


_CACHE = {}


def kgc_lattice(structure, kernel, h_ratio: float, dim: int) -> np.ndarray:
    """Fold the periodic lattice's one gradient correction L = M^-1 into its per-offset weights (w_o -> L w_o);
    returns L (d, d), dimensionless (M: stability.gradient_moment_nd)."""
    lmat = np.linalg.inv(gradient_moment_nd(kernel, h_ratio, dim))
    structure.scale_weights(lmat)
    return lmat


def kgc_rows(x_all: np.ndarray, box, offsets: np.ndarray, nbr: np.ndarray, w: np.ndarray, rho0: float,
             n_real: int) -> tuple:
    """CSR rows' weights with the kernel gradient correction folded in: (w' (nnz, d) float64, L (n_real, d, d)).

    ``x_all`` (M, d) m: the points the rows index; ``offsets`` (M + 1,), ``nbr`` (nnz,), ``w`` (nnz, d) float64
    (m_j ∇_i W_ij, kg/m^(d+1)): the rows; ``rho0`` the density folded into w. For each row i < ``n_real``,
    M_i = Σ_j (w_ij / ρ0) ⊗ x_ji (x_ji = x_j - x_i, minimum image, summed in row order), L_i = M_i^-1 and
    w'_ij = L_i w_ij; rows from ``n_real`` on (walls' ghosts, or a rank's halo: never evaluated) keep w.
    ConfigError where some M_i is singular.
    """
    dim = x_all.shape[1]
    n_all = offsets.shape[0] - 1
    rows = np.repeat(np.arange(n_all), np.diff(offsets))
    xji = box.minimum_image(x_all[nbr] - x_all[rows])
    grad = w / rho0  # V_j ∇_i W_ij (m_j = rho0 V_j)
    if n_all > n_real:  # rows past n_real are never evaluated: leave them uncorrected
        real = rows < n_real
        moment = np.zeros((n_real, dim, dim))
        np.add.at(moment, rows[real], grad[real, :, None] * xji[real, None, :])
        check_moment(moment)
        lmat = np.linalg.inv(moment)
        w = w.copy()
        w[real] = np.einsum("kab,kb->ka", lmat[rows[real]], w[real])
        return w, lmat
    moment = np.zeros((n_real, dim, dim))
    np.add.at(moment, rows, grad[:, :, None] * xji[:, None, :])
    check_moment(moment)
    lmat = np.linalg.inv(moment)
    return np.einsum("kab,kb->ka", lmat[rows], w), lmat


def check_moment(moment: np.ndarray) -> None:
    """ConfigError where a gradient moment M_i (n, d, d) is singular (too few or collinear neighbours)."""
    dim = moment.shape[-1]
    if np.any(np.abs(np.linalg.det(moment)) < 1e-12 * np.abs(np.einsum("nii->n", moment)) ** dim):
        raise ConfigError("correction", "kgc: the gradient moment is singular on some particle (too few or "
                          "collinear neighbours); raise h_ratio or use correction='none'")
