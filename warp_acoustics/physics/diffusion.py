"""Density diffusion (δ-SPH) in the d-dimensional solver: its pair weights, summands and kernels.

The 1D fast path's diffusion (physics/accuracy.py) in vector form. With ν = delta h c0 (m^2/s),
x_ji = x_j - x_i, r_ij = |x_ji| and the kernel's (uncorrected) gradient,

    D_i = ν Σ_j ψ_ij F_ij,     F_ij = (x_ji · ∇_i W_ij) / r_ij^2 V_j = V_j (-W'(r_ij) / r_ij)   (1/m^2)
    ψ_ij = 2 (δρ_j - δρ_i)                                        (``molteni``)
    ψ_ij = 2 (δρ_j - δρ_i) - (G_i + G_j) · x_ji                   (``antuono``)
    G_i  = L_i Σ_j V_j (δρ_j - δρ_i) ∇_i W_ij,   L_i = M_i^{-1},  M_i = Σ_j V_j ∇_i W_ij ⊗ x_ji

is added to eq. (4): δρ^{n+1} = δρ^n + dt (eq. (4) + D_i(δρ^n)). G_i is the renormalised
density gradient of δρ^n (exact on linear fields, whatever the correction of the rates: the
1D fast path's G, so that one stability analysis serves every d), computed in a pass before
each drift. Since F_ij x_ji = V_j ∇_i W_ij = g_ij, Antuono's pair term is -(G_i + G_j)·g_ij.

Pair weights: one table in the structure's own layout (per offset on the lattice, where x_ji
is the offset times dx; per stored pair in the CSR list, x_ji from the positions at set-up),
with c components per pair: (2 ν F_ij) for ``molteni`` (c = 1), (2 ν F_ij, ν g_ij) for
``antuono`` (c = d + 1). The moment M_i is summed from the same table (g ⊗ x = g ⊗ g / F).
On CSR the table is stored rather than recomputed from the positions in every step: c values
per pair against d float64 coordinates of x_j, a minimum image and a kernel evaluation.
Nothing of this is built, compiled or launched when the diffusion is off.

Launches per step with diffusion: (antuono) the gradient G over the real particles, then
its halo share and its copy to the walls' ghosts (G_ghost = s ⊙ G_partner with the ghost's
velocity signs s: the gradient of δρ mirrors as u = -∇p/(ρ0 ∂t) does); after the drift,
one launch over the real particles adding dt D_i to δρ^{n+1} (and storing 1/ρ, p/ρ^2).
Ghosts carry the mirrored δρ^n, so sums over them are the wall's image sums. In a PML
layer the split-field update rewrites δρ^{n+1} (no diffusion there); a damping layer
damps the diffused value.

Units: δρ kg/m^3, G kg/m^4, ν m^2/s, F 1/m^2, g 1/m; table entries 1/s (2 ν F) and m/s (ν g).
"""


from typing import Any

import numpy as np
import warp as wp

from warp_acoustics.physics.equations import store_density
from warp_acoustics.errors import ConfigError
from warp_acoustics.structures import csr, lattice
from warp_acoustics.structures import band

FORMS = ("antuono", "molteni")
_KERNELS = {}
_TABLE_TYPES = {"lattice": lattice.arrays_type, "csr": csr.arrays_type, "band": band.arrays_type}


def _pair_geometry(structure, x_all, v_all, box, dx):
    """(x_ji (P, d), V_j (P,)) of every pair the structure's loop visits, in its order (P = K or nnz)."""
    d = structure.dim
    if structure.kind == "lattice":
        xji = structure.offsets[:, :d].astype(np.float64) * dx  # x_j = x_i + o dx
        return xji, np.full(xji.shape[0], float(v_all[0]))
    offsets, nbr, _ = structure.host_lists()
    rows = np.repeat(np.arange(offsets.shape[0] - 1), np.diff(offsets))
    return box.minimum_image(x_all[nbr] - x_all[rows]), v_all[nbr]


def pair_table(kernel, h: float, xji: np.ndarray, vol: np.ndarray, nu: float, form: str) -> np.ndarray:
    """The per-pair weights (P, c), float64: (2 ν F) or (2 ν F, ν g) (module docstring)."""
    r = np.sqrt(np.sum(xji * xji, axis=1))
    f = vol * (-kernel.dw_dr(r, h, dim=xji.shape[1]) / r)
    if form == "molteni":
        return (2.0 * nu * f)[:, None]
    return np.concatenate([(2.0 * nu * f)[:, None], nu * f[:, None] * xji], axis=1)


def viscosity(delta: float, h: float, c0: float) -> float:
    """ν = delta h c0, m^2/s (module docstring)."""
    return float(delta) * h * c0


def pair_values(structure, x_all, v_all, box, dx, kernel, h: float, nu: float, form: str) -> np.ndarray:
    """The pair weights (P, c) float64 of every pair ``structure``'s loop visits, in its order (:func:`pair_table`
    of the pairs' geometry: x_ji the offset times dx on the lattice, x_j - x_i (minimum image) on CSR rows)."""
    xji, vol = _pair_geometry(structure, np.asarray(x_all), np.asarray(v_all), box, dx)
    return pair_table(kernel, h, xji, vol, nu, form)


def make_kernels(structure, form: str, linear: bool):
    """(moment, gradient, mirror, diffuse) kernels over ``structure``'s loop, cached (moment, gradient
    and mirror None for ``molteni``)."""
    key = (structure.key, form, bool(linear))
    if key in _KERNELS:
        return _KERNELS[key]
    D = structure.dim
    s = structure.scalar
    ANT = int(form == "antuono")
    C = D + 1 if ANT else 1
    vec = wp.types.vector(D, s)
    mat = wp.types.matrix((D, D), s)
    Table = _TABLE_TYPES[structure.kind](D, s, C)  # the struct of structure.table(values (P, C))
    LIN = int(bool(linear))

    @wp.func
    def pair_molteni(i: int, j: int, w: Any, drho: wp.array(dtype=Any), grad: wp.array(dtype=Any)):
        """2 ν F_ij (δρ_j - δρ_i)."""
        return w[0] * (drho[j] - drho[i])

    @wp.func
    def pair_antuono(i: int, j: int, w: Any, drho: wp.array(dtype=Any), grad: wp.array(dtype=Any)):
        """2 ν F_ij (δρ_j - δρ_i) - ν g_ij · (G_i + G_j)."""
        gs = grad[i] + grad[j]
        t = w[0] * (drho[j] - drho[i])
        for c in range(wp.static(D)):
            t -= w[c + 1] * gs[c]
        return t

    @wp.func
    def pair_gradient(i: int, j: int, w: Any, drho: wp.array(dtype=Any), unused: wp.array(dtype=Any)):
        """ν g_ij (δρ_j - δρ_i): ν times the uncorrected gradient's summand."""
        g = vec()
        for c in range(wp.static(D)):
            g[c] = w[c + 1]
        return g * (drho[j] - drho[i])

    @wp.func
    def pair_moment(i: int, j: int, w: Any, unused: wp.array(dtype=Any), unused2: wp.array(dtype=Any)):
        """g_ij ⊗ x_ji = (ν g) ⊗ (ν g) / (ν^2 F) = 2 (ν g) ⊗ (ν g) / (ν · 2 ν F): ν times the moment's summand
        (0 for an entry that is no pair, F = 0: the band's, structures/band.py)."""
        m = mat()
        if w[0] == s(0.0):
            return m
        for a in range(wp.static(D)):
            for b in range(wp.static(D)):
                m[a, b] = s(2.0) * w[a + 1] * w[b + 1] / w[0]
        return m

    LD = structure.loop(pair_antuono if ANT else pair_molteni, C)

    @wp.kernel(module="unique")
    def diffuse(tab: Table, drho_old: wp.array(dtype=s), grad: wp.array(dtype=vec), rho0: s, c0: s, dt: s,
                drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
        """δρ_i^{n+1} += dt D_i(δρ^n) after the drift wrote δρ^n + dt eq. (4); stores 1/ρ and p/ρ^2."""
        i = wp.tid()
        rate = LD(i, tab, drho_old, grad, s(0.0))
        store_density(i, drho[i] + dt * rate, rho0, c0, LIN, drho, inv_rho, pr)

    moment = gradient = mirror = None
    if ANT:
        LM = structure.loop(pair_moment, C)
        LG = structure.loop(pair_gradient, C)

        @wp.kernel(module="unique")
        def moment(tab: Table, dummy: wp.array(dtype=s), nu: s, out: wp.array(dtype=mat)):
            """M_i = Σ_j V_j ∇_i W_ij ⊗ x_ji (set-up)."""
            i = wp.tid()
            out[i] = LM(i, tab, dummy, dummy, mat()) / nu

        @wp.kernel(module="unique")
        def gradient(tab: Table, drho: wp.array(dtype=s), lmat: wp.array(dtype=mat), grad: wp.array(dtype=vec)):
            """G_i = (L_i / ν) Σ_j ν g_ij (δρ_j - δρ_i) on the real particles."""
            i = wp.tid()
            grad[i] = lmat[i] * LG(i, tab, drho, drho, vec())

        @wp.kernel(module="unique")
        def mirror(ghost0: int, partner: wp.array(dtype=wp.int32), sign: wp.array(dtype=vec),
                   grad: wp.array(dtype=vec)):
            """G of a wall's ghost: its velocity signs times its partner's G."""
            e = wp.tid()
            grad[ghost0 + e] = wp.cw_mul(sign[e], grad[partner[e]])

    _KERNELS[key] = (moment, gradient, mirror, diffuse)
    return _KERNELS[key]


class Diffusion:
    """The density diffusion of one d-dimensional run: its table, gradient array and launches.

    Args: the run's structure (lattice or CSR); ``x_all`` (N + G, d) m and ``v_all`` (N + G,)
    m^d of the particles the structure indexes (real ones, then the walls' ghosts); the box
    (geometry.Box: minimum image); dx m; the kernel and h m; delta, form, c0 (m/s), the
    linear flag; the number of real particles; the walls' (partner, velocity signs) device
    arrays (or, for an interpolated-ghost wall, ``refresh(G)`` filling the ghosts' G:
    solver/ghost_walls.py) or None; ``share(*arrays)``: the halo exchange (a no-op on one process); the
    run's scalar type and device; ``values``: the pair weights (P, c) float64 in the structure's
    loop order, given instead of computed from the geometry (a rank's slab: the whole set's rows,
    whose x_ji on the lattice is the offset times dx, not x_j - x_i: other bits), or None.

    Attribute ``values``: the pair weights (P, c) float64 the table holds (:func:`pair_table`).
    """

    def __init__(self, structure, x_all, v_all, box, dx, kernel, h, delta, form, c0, linear, n_real, ghosts,
                 share, scalar, device, values=None):
        if form not in FORMS:
            raise ConfigError("diffusion_form", f"must be one of {', '.join(FORMS)}; got {form!r}")
        self.form, self.n, self.device, self.share, self.ghosts = form, int(n_real), device, share, ghosts
        self.nu = viscosity(delta, h, c0)
        if values is None:
            values = pair_values(structure, x_all, v_all, box, dx, kernel, h, self.nu, form)
        c = structure.dim + 1 if form == "antuono" else 1
        values = np.asarray(values, dtype=np.float64)
        if values.ndim != 2 or values.shape[1] != c:
            raise ConfigError("diffusion values", f"must have shape (pairs, {c}), got {values.shape}")
        self.values = values
        self.table = structure.table(values)
        self.moment_k, self.gradient_k, self.mirror_k, self.diffuse_k = make_kernels(structure, form, linear)
        d = structure.dim
        vec, mat = wp.types.vector(d, scalar), wp.types.matrix((d, d), scalar)
        n_all = np.asarray(x_all).shape[0]
        self.grad = wp.zeros(n_all if form == "antuono" else 1, dtype=vec, device=device)
        self.lmat = wp.zeros(1, dtype=mat, device=device)
        if form == "antuono":
            m = wp.zeros(self.n, dtype=mat, device=device)
            wp.launch(self.moment_k, self.n, inputs=[self.table, wp.zeros(1, dtype=scalar, device=device),
                                                      scalar(self.nu)], outputs=[m], device=device)
            moment = m.numpy().astype(np.float64).reshape(self.n, d, d)
            rows = np.asarray(structure.counts[:self.n]) > 0  # a rank's halo rows are empty: G arrives there
            det = np.abs(np.linalg.det(moment[rows]))
            if np.any(det < 1e-12 * np.abs(np.einsum("nii->n", moment[rows])) ** d):
                raise ConfigError("diffusion_form", "antuono: the gradient moment is singular on some particle (too "
                                  "few or collinear neighbours); raise h_ratio or use diffusion_form='molteni'")
            lmat = np.zeros_like(moment)
            lmat[rows] = np.linalg.inv(moment[rows]) / self.nu
            self.lmat = wp.array(lmat, dtype=mat, device=device)

    def kernels(self) -> list:
        """The kernels a step launches (to load before graph capture)."""
        return [k for k in (self.gradient_k, self.mirror_k, self.diffuse_k) if k is not None]

    def nbytes(self) -> int:
        """Device memory of the table, the gradient and the L_i, bytes."""
        return self.table.w.capacity + self.grad.capacity + self.lmat.capacity

    def before_drift(self, drho) -> None:
        """Antuono's G of δρ^n on the real particles, then on the halo and the walls' ghosts."""
        if self.form != "antuono":
            return
        wp.launch(self.gradient_k, self.n, inputs=[self.table, drho, self.lmat], outputs=[self.grad],
                  device=self.device)
        self.share(self.grad)
        if callable(self.ghosts):  # an interpolated-ghost wall: G_g = T_g Σ_k A_gk G_k (solver/ghost_walls.py)
            self.ghosts(self.grad)
        elif self.ghosts is not None and self.ghosts[0].shape[0]:
            partner, sign = self.ghosts
            wp.launch(self.mirror_k, partner.shape[0], inputs=[self.n, partner, sign], outputs=[self.grad],
                      device=self.device)

    def after_drift(self, drho_old, drho, inv_rho, pr, rho0, c0, dt) -> None:
        """δρ^{n+1} += dt D(δρ^n) on the real particles (before the sources, layers, halo and ghosts)."""
        wp.launch(self.diffuse_k, self.n, inputs=[self.table, drho_old, self.grad, rho0, c0, dt],
                  outputs=[drho, inv_rho, pr], device=self.device)
