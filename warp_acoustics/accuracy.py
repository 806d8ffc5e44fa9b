"""Accuracy options of the fast path: gradient correction, linearised rates, density diffusion.

All three are off by default, which is the paper's scheme.

Kernel gradient correction (``correction="kgc"``)
    The SPH derivative of a linear field on particle i is Σ_j V_j (x_j - x_i)
    ∂W_ij/∂x_i = M_i times the exact one; on a uniform lattice M_i is the
    gradient moment M1 of :mod:`warp_acoustics.stability` (1.0224 for the cubic
    spline at h = 1.3 dx), so the long-wave phase speed is M1 c0. The
    correction (first-order consistency, the 1D case of the CSPM / KGC family)
    multiplies every pair weight m_j ∂W_ij/∂x_i of particle i by

        L_i = 1 / Σ_j V_j (x_j - x_i) ∂W_ij/∂x_i,

    which makes the derivative of a linear field exact on every particle, ends
    of the domain included. Particles do not move, so L_i is computed once and
    folded into the neighbour band: it costs nothing per step. On the lattice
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
    untouched. :func:`warp_acoustics.stability.max_stable_cfl` gives the leapfrog limit
    with it, in every dimension (:func:`warp_acoustics.stability.diffusion_symbol_nd`).

Only the fast path (``update="once"``) implements the options; the searching
paths refuse them (:func:`check_supported`).
"""


import numpy as np
import warp as wp

from . import equations as eq
from .errors import ConfigError
from .kernels import SmoothingKernel
from .stability import DIFFUSION_FORMS, gradient_moment, symbol  # noqa: F401 (DIFFUSION_FORMS: one name)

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
        raise ConfigError("update", f"{', '.join(on)} need update='once' (the neighbour band, where the "
                          f"correction and the diffusion weights are precomputed); got update={config.update!r}")


# ---------------------------------------------------------------------------
# Kernel gradient correction
# ---------------------------------------------------------------------------


def _rows(offsets: np.ndarray) -> np.ndarray:
    return np.repeat(np.arange(offsets.shape[0] - 1), np.diff(offsets))


def kgc_factors(x: np.ndarray, volume: np.ndarray, offsets: np.ndarray, nbr: np.ndarray,
                dwdx: np.ndarray) -> np.ndarray:
    """L_i = 1 / Σ_j V_j (x_j - x_i) ∂W_ij/∂x_i from a CSR neighbour list (NumPy, float64).

    ``x`` m, ``volume`` m, ``dwdx`` 1/m^2; particles without neighbours get 1.
    """
    rows = _rows(offsets)
    moment = np.bincount(rows, weights=volume[nbr] * (x[nbr] - x[rows]) * dwdx, minlength=x.shape[0])
    out = np.ones_like(moment)
    nz = moment != 0.0
    out[nz] = 1.0 / moment[nz]
    return out


def scale_band_rows(band, factors: np.ndarray) -> None:
    """Multiply the weights of row i of a structures.band.Band by ``factors[i]``, in place."""
    w = band.m_dwdx.numpy().astype(np.float64)
    w = w * (factors[None, :] if band.column_major else factors[:, None])
    band.m_dwdx.assign(wp.array(w, dtype=band.m_dwdx.dtype, device=band.m_dwdx.device))


def _band_from_csr(values: np.ndarray, offsets: np.ndarray, nbr: np.ndarray, first: np.ndarray, width: int,
                   column_major: bool) -> np.ndarray:
    n = offsets.shape[0] - 1
    rows = _rows(offsets)
    cols = nbr - first[rows]
    out = np.zeros((width, n) if column_major else (n, width))
    if column_major:
        out[cols, rows] = values
    else:
        out[rows, cols] = values
    return out


# ---------------------------------------------------------------------------
# Von Neumann analysis with the options (uniform lattice, dx = 1, h = h_ratio)
# ---------------------------------------------------------------------------


def leading_dispersion(kernel: SmoothingKernel, h_ratio: float, correction: str = "none") -> dict:
    """Leading-order dispersion of the scheme for long waves, from the lattice symbol.

    The semi-discrete phase speed is c/c0 = m1 (1 - beta (k h)^2 + ...), with
    m1 = M1 (1 with the correction); leapfrog adds + CFL^2 (k h)^2 / 24, so the
    fully discrete phase speed error is m1 - 1 - (beta - CFL^2/24)(k h)^2.
    Returns ``m1``, ``beta`` and ``cfl_cancel`` = sqrt(24 beta), the CFL at which
    the two (k h)^2 terms cancel (compare with :func:`warp_acoustics.stability.max_stable_cfl`).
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


def make_gradient_kernel(band):
    """The kernel of the corrected density gradient G_i (Antuono's diffusion) over ``band``'s loop, cached."""
    if band.key in _CACHE:
        return _CACHE[band.key]
    Arrays, s = band.arrays_type, band.scalar
    gradient = band.loop(eq.pair_difference)

    @wp.kernel(module="unique")
    def density_gradient(g_w: Arrays, drho: wp.array(dtype=s), grad: wp.array(dtype=s)):
        """G_i = Σ_j L_i V_j (δρ_j - δρ_i) ∂W_ij/∂x_i, on every particle."""
        i = wp.tid()
        grad[i] = gradient(i, g_w, drho, drho, s(0.0))

    _CACHE[band.key] = density_gradient
    return density_gradient


class FastPathOptions:
    """What the Simulation needs to run the fast path with the options of this module.

    Built from the float64 neighbour list before it is dropped; holds the
    diffusion and gradient weight tables in the band's layout (the correction is
    folded into the Simulation's own band). Its interface is public: the flags the
    step kernels compile in (:meth:`flags`), the tables their diffusion summands
    read (:meth:`tables`), the kernels it launches and the launch before each
    drift; it sees nothing of the Simulation but what it is given.
    """

    def __init__(self, config, band, particles, medium, h: float, scalar, device, nl):
        """Args: the SolverConfig; the run's structures.band.Band (its rows are scaled
        in place by the correction); the particles and medium; h in m; the run's scalar
        type and device; the float64 neighbours.NeighbourList the weights are built from."""
        c = config
        self.linear = c.formulation == "linear"
        self.diffuse = c.diffusion > 0.0
        self.antuono = self.diffuse and c.diffusion_form == "antuono"
        s, dev = scalar, device
        self.device, self.n = device, particles.n
        x = particles.x
        vol = particles.volume  # V_j = m_j / ρ0
        offsets, nbr, dwdx = nl.offsets.numpy(), nl.nbr.numpy(), nl.dwdx.numpy().astype(np.float64)
        factors = kgc_factors(x, vol, offsets, nbr, dwdx)
        self.kgc_factors = factors
        if c.correction == "kgc":
            scale_band_rows(band, factors)
        first = band.first()
        # without diffusion the kernels never read these tables: keep 1 x 1 placeholders
        lap = lapx = gw = np.zeros((1, 1))
        if self.diffuse:
            rows = _rows(offsets)
            xji = x[nbr] - x[rows]
            nu = c.diffusion * h * medium.c0
            lap_v = nu * 2.0 * vol[nbr] * xji * dwdx / xji**2
            lapx_v = 0.5 * lap_v * xji if c.diffusion_form == "antuono" else np.zeros_like(lap_v)
            g_v = factors[rows] * vol[nbr] * dwdx
            lap = _band_from_csr(lap_v, offsets, nbr, first, band.width, band.column_major)
            lapx = _band_from_csr(lapx_v, offsets, nbr, first, band.width, band.column_major)
            gw = _band_from_csr(g_v, offsets, nbr, first, band.width, band.column_major)
        self.lap = wp.array(lap, dtype=s, device=dev)
        self.lapx = wp.array(lapx, dtype=s, device=dev)
        self.grad_w = wp.array(gw, dtype=s, device=dev)
        self.grad = wp.zeros(particles.n if self.antuono else 1, dtype=s, device=dev)
        self.gradient_kernel = make_gradient_kernel(band)
        self._tables = (band.table(self.lap), band.table(self.lapx), self.grad)
        self._grad_table = band.table(self.grad_w)

    def flags(self) -> tuple:
        """(linear, diffuse, antuono): what equations.make_step_kernels compiles in."""
        return self.linear, self.diffuse, self.antuono

    def tables(self) -> tuple:
        """(lap, lapx, grad): the diffusion's Laplacian and Antuono tables as the band loop's
        arguments, and the density gradient array G, for the drift kernel."""
        return self._tables

    def nbytes(self) -> int:
        """Device memory of the options' tables and gradient, bytes."""
        return sum(a.capacity for a in (self.lap, self.lapx, self.grad_w, self.grad))

    def kernels(self) -> tuple:
        """The kernels the options launch themselves (for registration before graph capture)."""
        return (self.gradient_kernel,) if self.antuono else ()

    def before_drift(self, drho) -> None:
        """The corrected density gradient of δρ^n that Antuono's diffusion needs, if on."""
        if self.antuono:
            wp.launch(self.gradient_kernel, self.n, inputs=[self._grad_table, drho],
                      outputs=[self.grad], device=self.device)
