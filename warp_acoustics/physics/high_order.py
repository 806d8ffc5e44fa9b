"""The fourth-order gradient (``order=4``): a moving-least-squares derivative folded into the stored weights.

Today's pair weight m_j ∇_i W_ij makes the SPH gradient exact for constants (on a
symmetric support) and, with the kernel gradient correction, for linear fields:
second order. ``order=4`` replaces it by the derivative of the local weighted
least-squares fit of degree p = 3 (the MLS / reproducing-kernel family: Lind &
Stansby 2016, Nasar et al. 2021), in units y = (x_j - x_i)/h:

    P(y) = the monomials y^α of degree |α| <= 3  (nb = 4, 10, 20 in d = 1, 2, 3; P_0 = 1),
    φ_ij = V_j W(|x_j - x_i|, h)                 (the window: the run's kernel; j = i included),
    M_i  = Σ_j φ_ij P(y_ij) P(y_ij)^T            (nb x nb),
    g_ij = (1/h) φ_ij P(y_ij)^T M_i^{-1} E       (E (nb, d): the columns of the monomials y_c),

so that Σ_j g_ij f_j = ∇f(x_i) exactly for every polynomial f of degree <= 3 (the sum
over j includes i). Because P_0 = 1 is in the basis, Σ_j g_ij = 0: g_ii = -Σ_{j≠i} g_ij
and Σ_j g_ij f_j = Σ_{j≠i} g_ij (f_j - f_i). On a lattice with a support symmetric
about i (an exact lattice in a fully periodic box) φ is even and M_i couples the
odd monomials only to odd ones, so g is odd in x_j - x_i, g_ii = 0, and the even
moments vanish too: the derivative is exact for degree 4 and its error is O(dx^4).
The stored pair weight is ρ_w g_ij (ρ_w = ρ0 with one medium, as m_j ∇_i W_ij = ρ0 V_j
∇_i W_ij), so eqs. (4)-(5) keep their pair forms (u_i - u_j)·w_ij and -(pr_i + pr_j) w_ij
and the step's cost is that of the support, not of the order: on a symmetric support
Σ_{j≠i} w_ij = 0 and both give ρ0 times the fourth-order derivative.

Stability (leapfrog, :func:`max_stable_cfl`). On the lattice (dx = 1) a Fourier mode
e^{iθ·x} is an eigenvector of the derivative with eigenvalue i g(θ),

    g(θ) = Σ_o g_o sin(θ·o)     (g_o = the weights of offset o, odd in o),

and, exactly as for today's scheme (physics/stability.py), one step maps (δρ, u·ĝ) by a
2 x 2 matrix of trace 2 - a^2 and determinant 1, a = c0 dt |g(θ)| / dx: stable iff a <= 2
for every θ in the Brillouin zone, i.e.

    CFL = c0 dt / h <= 2 / (h_ratio max_θ |g(θ)|).

In 1D with a support of 2 < support/dx <= 3 the fit interpolates the five points
i-2 .. i+2 and g is the central difference (8 sin θ - sin 2θ)/6, whatever the kernel.

Leapfrog's own error, ω̃ = c0 |σ| (1 + (c0 dt |σ|)^2 / 24 + ...), is second order; with
``time_correction`` the weights are those of ∇ + nu2 ∇Δ, nu2 = (c0 dt)^2 / 24
(:func:`leapfrog_term`: the same fit gives ∇Δ exactly for cubics), which cancels it: the
fully discrete scheme is fourth order in space and time together, and its limit follows from
the CFL-dependent symbol (:func:`max_stable_cfl`).

Walls. A plane mirror wall (model/boundaries.Wall) on a lattice plane or half-way between two
continues the lattice with its ghosts (ghosts of ghosts at edges and corners), each holding its
partner's state with the wall's signs: every particle's support is then the symmetric one of the
interior, the fit gives it the interior's weights, and the discrete rates are those of the image
problem (the mirrored room, a periodic box twice as long). The ghosts reach one kernel support
beyond the wall (solver/boundary_kernels.prepare_boundaries), which is the reach of the fit: every
neighbour of a particle within the support has its ghost. :func:`fold_weights` checks that every
fitted stencil is symmetric (g_ii = 0) and refuses it otherwise.

The option (issue 26): an exact lattice in a box whose faces are periodic or closed by plane
mirror walls, one medium or media of one sound speed meeting at planes normal to x (the image
extension of physics/high_order_interface.py), no layers, zones, density diffusion or neighbour search in every step
(an interpolated-ghost wall, a shaped domain's, runs only with ``allow_unstable``, and to be stable
needs density diffusion, which order 4 takes only there: without it the interpolated ghosts let
grid-scale modes grow, at order 2 as at order 4; with it the limit is not derived) — each refused with the reason (:func:`check_config`,
:func:`check_scene`); on the lattice, CSR and band structures.
"""

from __future__ import annotations

import itertools

import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.model.boundaries import Wall
from warp_acoustics.model.filling import GhostWall
from warp_acoustics.physics.kernels import SmoothingKernel
from warp_acoustics.physics.stability import max_stable_cfl as _second_order_limit

#: the orders of the spatial derivative a run may ask for (SolverConfig.order)
ORDERS = (2, 4)
#: the degree of the least-squares fit of each order above 2
DEGREE = {4: 3}
#: the smallest |det| of a normalised moment matrix taken as invertible
_SINGULAR = 1e-10


def check_order(order) -> int:
    """``order`` if it is one of ORDERS; ConfigError naming ``order`` otherwise."""
    if isinstance(order, (bool, np.bool_)) or order not in ORDERS:
        raise ConfigError("order", f"must be one of {', '.join(map(str, ORDERS))}; got {order!r}")
    return int(order)


def exponents(dim: int, degree: int) -> np.ndarray:
    """The exponents α (nb, dim) of the monomials y^α with |α| <= ``degree``, by degree; row 0 is α = 0."""
    out = [a for a in itertools.product(range(degree + 1), repeat=dim) if sum(a) <= degree]
    return np.array(sorted(out, key=lambda a: (sum(a), tuple(-v for v in a))), dtype=np.int64)


def _monomials(y: np.ndarray, expo: np.ndarray) -> np.ndarray:
    """P (n, nb): y (n, d) raised to each exponent row."""
    return np.prod(y[:, None, :] ** expo[None, :, :], axis=2)


def mls_gradient(rows: np.ndarray, n_rows: int, y: np.ndarray, phi: np.ndarray, phi_self: np.ndarray, h: float,
                 degree: int = 3, nu2: float = 0.0) -> np.ndarray:
    """The MLS derivative weights g_ij (P, d), 1/m, of the module docstring; with ``nu2`` = (c0 dt)^2 / 24 > 0 (m^2)
    the weights of ∇ + nu2 ∇Δ (the leapfrog term, :func:`leapfrog_term`).

    ``rows`` (P,): the row i of each pair; ``y`` (P, d) = (x_j - x_i)/h (minimum image), j ≠ i;
    ``phi`` (P,) = V_j W_ij and ``phi_self`` (n_rows,) = V_i W(0) (any common unit: it cancels);
    ``h`` m. ConfigError naming ``h_ratio`` where some M_i is singular (too few neighbours in reach).
    """
    d = y.shape[1]
    expo = exponents(d, degree)
    nb = expo.shape[0]
    p = _monomials(y, expo)
    m = np.zeros((n_rows, nb, nb))
    for a in range(nb):
        for b in range(a, nb):
            m[:, a, b] = m[:, b, a] = np.bincount(rows, weights=phi * p[:, a] * p[:, b], minlength=n_rows)
    m[:, 0, 0] += phi_self
    # the moment matrix normalised by its diagonal: its determinant measures how far it is from singular
    s = 1.0 / np.sqrt(np.einsum("nii->ni", m))
    if not np.all(np.isfinite(s)) or np.any(np.abs(np.linalg.det(m * s[:, :, None] * s[:, None, :])) < _SINGULAR):
        raise ConfigError("h_ratio", f"order 4 fits a polynomial of degree {degree} to each particle's neighbours "
                          f"and some particle has too few in reach; widen the support (raise h_ratio)")
    e = _targets(expo, d, h, nu2)
    coef = np.linalg.solve(m, np.broadcast_to(e, (n_rows, nb, d)))       # (n_rows, nb, d)
    g = np.empty((rows.size, d))
    for c in range(d):
        g[:, c] = phi * np.einsum("pb,pb->p", p, coef[rows, :, c])
    return g


def _targets(expo: np.ndarray, d: int, h: float, nu2: float) -> np.ndarray:
    """E (nb, d): column c holds ∂_c P(0) + nu2 ∂_c Δ P(0) in x (P in y = x/h): 1/h on y_c; with nu2, 6 nu2/h^3
    on y_c^3 and 2 nu2/h^3 on y_c y_b^2 (b ≠ c)."""
    e = np.zeros((expo.shape[0], d))
    for c in range(d):
        unit = np.eye(d, dtype=np.int64)[c]
        e[(expo == unit).all(axis=1), c] = 1.0 / h
        if nu2 != 0.0:
            for b in range(d):
                alpha = unit + 2 * np.eye(d, dtype=np.int64)[b]
                e[(expo == alpha).all(axis=1), c] = (6.0 if b == c else 2.0) * nu2 / h**3
    return e


def leapfrog_term(c0: float, dt: float) -> float:
    """nu2 = (c0 dt)^2 / 24, m^2: the coefficient of ∇Δ that cancels leapfrog's leading error.

    Leapfrog maps a mode of the semi-discrete frequency ω = c0 |σ(k)| to sin(ω̃ dt/2) = c0 dt |σ| / 2, so
    ω̃ = c0 |σ| (1 + (c0 dt |σ|)^2 / 24 + ...). With the symbol σ̃ = σ (1 - nu2 |k|^2), the symbol of
    ∇ + nu2 ∇Δ, the product is c0 |k| (1 + O(dx^4) + O(dt^4)): fourth order in space and time together.
    Both eqs. (4) and (5) take the same weights (the divergence and the gradient stay adjoint).
    """
    return (c0 * dt) ** 2 / 24.0


# ---------------------------------------------------------------------------
# The uniform lattice: one row of weights per offset, the symbol and the limit
# ---------------------------------------------------------------------------


def lattice_offsets(kernel: SmoothingKernel, h_ratio: float, dim: int) -> np.ndarray:
    """Integer offsets o (K, dim) with 0 < |o| < support h_ratio (dx = 1), as structures/lattice.py keeps them."""
    radius = kernel.support * h_ratio * (1.0 - 1e-9)
    m = int(np.ceil(radius))
    o = np.array(list(itertools.product(range(-m, m + 1), repeat=dim)), dtype=np.float64)
    r = np.sqrt((o**2).sum(axis=1))
    return o[(r > 0.0) & (r < radius)]


def offset_gradient(offsets: np.ndarray, kernel: SmoothingKernel, h_ratio: float, dim: int,
                    nu2: float = 0.0) -> np.ndarray:
    """g_o (K, dim) of the integer offsets ``offsets`` (K, >= dim) on the lattice with dx = 1, V = 1, h = h_ratio:
    Σ_o g_o f(x + o) = ∇f(x) + nu2 ∇Δf(x) + O(dx^4) (``nu2`` in units of dx^2). Multiply by 1/dx for a
    lattice of spacing dx (and give nu2 / dx^2)."""
    o = np.asarray(offsets, dtype=np.float64)[:, :dim]
    r = np.sqrt((o**2).sum(axis=1))
    phi = kernel.w(r, h_ratio, dim=dim)
    phi_self = kernel.w(np.zeros(1), h_ratio, dim=dim)
    rows = np.zeros(o.shape[0], dtype=np.int64)
    return mls_gradient(rows, 1, o / h_ratio, phi, phi_self, h_ratio, DEGREE[4], nu2)


def symbol(kernel: SmoothingKernel, h_ratio: float, dim: int, theta, nu2: float = 0.0) -> np.ndarray:
    """g(θ) dx = Σ_o g_o sin(θ·o) (..., dim) for wavevectors θ = k dx (..., dim); in 1D θ may be (M,);
    ``nu2`` (units of dx^2): the weights of ∇ + nu2 ∇Δ."""
    o = lattice_offsets(kernel, h_ratio, dim)
    g = offset_gradient(o, kernel, h_ratio, dim, nu2)
    theta = np.asarray(theta, dtype=np.float64)
    if dim == 1 and (theta.ndim == 0 or theta.shape[-1] != 1):
        theta = theta[..., None]
    return np.sin(theta @ o.T) @ g


def _max_norm(kernel, h_ratio, dim, n_theta, nu2=0.0, refine=True):
    """max over the Brillouin zone of |g(θ)| (weights of ∇ + nu2 ∇Δ, nu2 in dx^2): a grid of the quadrant (|g| is
    even in each θ_a on the lattice), refined twice around its best point in 2D/3D (``refine``). The weights are
    linear in nu2, g = g1 + nu2 g3: the two symbols on the first grid are kept for the next call."""
    key = (kernel.name, float(h_ratio), dim, n_theta)
    if key not in _GRIDS:
        if len(_GRIDS) > 32:
            _GRIDS.clear()
        o = lattice_offsets(kernel, h_ratio, dim)
        g1 = offset_gradient(o, kernel, h_ratio, dim)
        g3 = offset_gradient(o, kernel, h_ratio, dim, 1.0) - g1
        if dim == 1:
            th = np.linspace(0.0, np.pi, n_theta)[:, None]
        else:
            n = {2: 65, 3: 33}[dim]
            th = np.stack([a.ravel() for a in np.meshgrid(*([np.linspace(0.0, np.pi, n)] * dim), indexing="ij")], axis=1)
        sines = np.sin(th @ o.T)
        _GRIDS[key] = (o, g1, g3, th, sines @ g1, sines @ g3)
    o, g1, g3, th, s1, s3 = _GRIDS[key]
    val = np.linalg.norm(s1 + nu2 * s3, axis=-1)
    top = float(val.max())
    if dim == 1 or not refine:
        return top
    g = g1 + nu2 * g3
    best, step = th[np.argmax(val)], np.pi / ({2: 65, 3: 33}[dim] - 1)
    for _ in range(2):
        axes = [np.clip(np.linspace(b - step, b + step, 21), 0.0, np.pi) for b in best]
        fine = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)
        val = np.linalg.norm(np.sin(fine @ o.T) @ g, axis=-1)
        best, step, top = fine[np.argmax(val)], step / 10.0, max(top, float(val.max()))
    return top


_GRIDS = {}
_LIMITS = {}


def max_stable_cfl(kernel: SmoothingKernel, h_ratio: float, dim: int = 1, time_correction: bool = False,
                   n_theta: int = 4097) -> float:
    """Largest CFL = c0 dt / h for which leapfrog with the fourth-order derivative is stable on the uniform
    lattice (module docstring; ``n_theta`` grid points in 1D).

    Without ``time_correction``: 2 / (h_ratio max_θ |g(θ)|). With it the weights are those of ∇ + nu2 ∇Δ,
    nu2 = (CFL h_ratio)^2 / 24 in units of dx^2 (:func:`leapfrog_term`), so the symbol depends on the CFL:
    the limit is the smallest CFL at which F(CFL) = CFL h_ratio max_θ |g(θ; CFL)| reaches 2, found by a scan
    in steps of 2 % of the plain limit and a bisection (every smaller CFL is stable).
    """
    if dim not in (1, 2, 3):
        raise ValueError(f"dim must be 1, 2 or 3, got {dim!r}")
    key = (kernel.name, float(h_ratio), dim, bool(time_correction), n_theta)
    if key in _LIMITS:
        return _LIMITS[key]
    top = _max_norm(kernel, h_ratio, dim, n_theta)
    plain = 2.0 / (h_ratio * top) if top > 0.0 else float("inf")
    limit = plain
    if time_correction and np.isfinite(plain):
        def excess(cfl, refine=True):
            return cfl * h_ratio * _max_norm(kernel, h_ratio, dim, n_theta, (cfl * h_ratio) ** 2 / 24.0,
                                             refine) - 2.0

        lo = 0.5 * plain
        hi = lo
        while excess(hi, refine=False) <= 0.0:  # the coarse grid's crossing; the bisection refines
            lo, hi = hi, hi + 0.02 * plain
            if hi > 4.0 * plain:
                break
        while lo > 0.25 * plain and excess(lo) > 0.0:  # the refined maximum may cross below the coarse one
            lo, hi = lo - 0.02 * plain, lo
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if excess(mid) <= 0.0 else (lo, mid)
        limit = lo
    if len(_LIMITS) > 256:
        _LIMITS.clear()
    _LIMITS[key] = float(limit)
    return float(limit)


def cfl_limit(kernel: SmoothingKernel, h_ratio: float, dim: int, correction: str = "none", diffusion: float = 0.0,
              diffusion_form: str = "antuono", order: int = 2, time_correction: bool = False) -> float:
    """The leapfrog limit of a run of ``order``: stability.max_stable_cfl for order 2 (correction, diffusion),
    :func:`max_stable_cfl` for order 4 (which takes no diffusion: :func:`check_config`)."""
    if order == 2:
        return _second_order_limit(kernel, h_ratio, dim, correction, diffusion, diffusion_form)
    return max_stable_cfl(kernel, h_ratio, dim, time_correction)


# ---------------------------------------------------------------------------
# What order 4 takes, and folding it into a structure
# ---------------------------------------------------------------------------


def check_config(config) -> None:
    """ConfigError naming the setting that order 4 does not take (yet), with the reason; nothing for order 2."""
    order = check_order(config.order)
    if order == 2:
        return
    if config.update != "once":
        raise ConfigError("order", "4 folds its fitted weights into a structure that stores them once; "
                          "update every_step evaluates ∇W in every rate call: use update once")
    if config.diffusion > 0.0 and not config.allow_unstable:
        raise ConfigError("order", "4 takes no density diffusion yet: its stability limit is derived without "
                          "it; use diffusion 0 (or order 2)")


def check_scene(config, particles, several_media: bool, n_walls_layers: int, n_zones: int, walls=()) -> None:
    """ConfigError where the particle set or the scene is one order 4 does not run (yet), with the reason.

    ``particles``: the set as given (before the walls' cut); ``n_walls_layers``: the walls and layers together;
    ``walls``: the walls themselves. Plane mirror walls (boundaries.Wall) are taken: their ghosts continue the
    lattice, so every particle's support is the symmetric one of the interior (:func:`fold_weights` checks that
    each fitted stencil is); a face of the box is then periodic or closed by such a wall. An interpolated-ghost
    wall (model/filling.GhostWall, a shaped domain's) is taken only with ``allow_unstable`` (and, to be stable,
    density diffusion): its ghosts lie on the lattice (symmetric supports again) but hold interpolated states,
    and the run's stability is neither derived nor guaranteed (measured: docs/high_order.md).
    """
    if config.order == 2:
        return
    # several media: physics/high_order_interface.check_media (the image extension across the interface)
    shaped = any(isinstance(w, GhostWall) for w in walls)
    if shaped and not config.allow_unstable:
        raise ConfigError("order", "4 with an interpolated-ghost wall runs only with allow_unstable (and density "
                          "diffusion): without diffusion the interpolated ghosts let grid-scale modes grow at every "
                          "CFL (as at order 2), and with it the limit is not derived (it is measured: "
                          "docs/high_order.md); use order 2")
    if config.diffusion > 0.0 and not shaped:
        raise ConfigError("order", "4 takes density diffusion only with an interpolated-ghost wall (and "
                          "allow_unstable): its stability limit is derived without it; use diffusion 0 (or order 2)")
    if shaped:  # a shaped domain's filling: the lattice clipped to it, its ghosts on the lattice beyond, so every
        return  # support is the lattice's (fold_weights checks it); one wall model at a time (boundary_kernels)
    mirrors = [w for w in walls if isinstance(w, Wall)]
    if any(w.kind == "impedance" for w in mirrors):
        raise ConfigError("order", "4 takes rigid and release walls; an impedance wall's motion is folded into "
                          "the second-order pair sums (solver/impedance_walls.py): use order 2")
    if n_zones or n_walls_layers != len(mirrors):
        raise ConfigError("order", "4 takes no layers or zones: there the fitted stencil is one-sided or damped and "
                              "the symmetric pair form of eq. (5) loses its consistency; use order 2 (plane mirror "
                              "walls are taken)")
    closed = {(w.axis, w.side) for w in mirrors}
    d = len(particles.box.periodic)
    if any(not particles.box.periodic[a] and (a, s) not in closed for a in range(d) for s in ("low", "high")):
        raise ConfigError("order", "4 needs every face of the box periodic or closed by a plane mirror wall: at an "
                              "open face the fitted stencil is one-sided and the symmetric pair form of eq. (5) loses "
                              "its consistency there; use order 2")
    if particles.shape is None or not np.all(particles.volume == particles.volume[0]):
        raise ConfigError("order", "4 needs an exact lattice (no jitter): on a disordered set the fitted "
                          "derivative's pair form is neither consistent in eq. (5) nor analysed for stability; use "
                          "order 2")


#: the largest |Σ_{j≠i} g_ij| / Σ_{j≠i} |g_ij| (a row's self weight, which its pair form drops, relative to the
#: row's weights; components summed) a symmetric stencil leaves: round-off
SYMMETRY_TOL = 1e-8


def fold_weights(structure, particles, kernel: SmoothingKernel, h: float, rho_w: float, nu2: float = 0.0,
                 points=None) -> None:
    """Replace ``structure``'s pair weights by ρ_w g_ij (kg/m^(d+1) with ρ_w in kg/m^3): per offset on the lattice
    (one row: every particle's support is the same in a periodic box), per pair on the CSR and the band;
    ``nu2`` (m^2, :func:`leapfrog_term`): the weights of ∇ + nu2 ∇Δ. ``points``: (positions (M, d) m, volumes
    (M,) m^d) of everything the structure's columns index — the particles, then the walls' mirror ghosts
    (solver/particle_setup.all_points) — or None (the particles alone). Rows of the particles only are fitted
    (the ghosts' rows are never evaluated; their weights stay).

    ConfigError naming ``order`` where a particle's fitted stencil is not symmetric (its self weight
    g_ii = -Σ_{j≠i} g_ij is not 0): the pair forms of eqs. (4)-(5) drop g_ii, consistent only where it vanishes —
    on the lattice continued by mirror ghosts, not where the ghosts are cut short or off the lattice."""
    p, d = particles, particles.dim
    if structure.kind == "lattice":
        g = offset_gradient(structure.offsets, kernel, h / p.dx, d, nu2 / p.dx**2) / p.dx
        structure.set_weights(rho_w * g)
        return
    x_all, v_all = (p.x, p.volume) if points is None else points
    offsets, nbr, w = structure.host_lists()
    rows = np.repeat(np.arange(offsets.shape[0] - 1), np.diff(offsets))
    real = rows < p.n
    rows_r, nbr_r = rows[real], nbr[real]
    rvec = p.box.minimum_image(x_all[nbr_r] - x_all[rows_r])
    r = np.sqrt((rvec**2).sum(axis=1))
    phi = v_all[nbr_r] * kernel.w(r, h, dim=d)
    phi_self = p.volume * kernel.w(np.zeros(1), h, dim=d)
    g = mls_gradient(rows_r, p.n, rvec / h, phi, phi_self, h, DEGREE[4], nu2)
    self_weight = np.zeros((p.n, d))
    np.add.at(self_weight, rows_r, g)
    scale = np.zeros(p.n)
    np.add.at(scale, rows_r, np.abs(g).sum(axis=1))
    worst = float(np.max(np.abs(self_weight).sum(axis=1) / np.maximum(scale, 1e-300)))
    if worst > SYMMETRY_TOL:
        i = int(np.argmax(np.abs(self_weight).sum(axis=1) / np.maximum(scale, 1e-300)))
        raise ConfigError("order", f"4 needs a symmetric support at every particle (its fitted self weight "
                          f"dropped by the pair form of eq. (5)); the particle at "
                          f"{tuple(round(float(v), 6) for v in p.x[i])} m "
                          f"has a one-sided one (relative self weight {worst:.2g}): a wall off the lattice (not on a "
                          f"lattice plane or half-way between two) or ghosts cut short; use order 2")
    w = w.copy()
    w[real] = rho_w * g
    structure.set_weights(w)
