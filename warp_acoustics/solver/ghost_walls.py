"""Walls of any shape in the d-dimensional solver: interpolated ghost particles refreshed on the device.

A :class:`warp_acoustics.model.filling.GhostWall` (a shaped domain's wall: model/filling.py) given
to :class:`warp_acoustics.solver.simulation.Simulation` in ``walls`` puts G ghost particles after the
N fluid particles (particles N .. N + G - 1, their positions and volumes the wall's). The neighbour
structure is CSR over fluid and ghosts (the ghosts are not on a lattice); the rate launches run over
the fluid rows only (the ghosts' rates are never used, as in solver/reference.py). After every drift
and every kick (and at t = 0) one launch over the ghosts sets their state from the fluid's by the
wall's CSR A (G x N), sign s_g and map T_g (the NumPy reference's rule, solver/reference.py):

    δρ_g = s_g Σ_k A_gk δρ_k          (stored with 1/ρ_g and p_g/ρ_g^2)
    u_g  = T_g Σ_k A_gk u_k,   (du/dt)_g = T_g Σ_k A_gk (du/dt)_k
    G_g  = T_g Σ_k A_gk G_k           (Antuono's density gradient, before each drift)

so that a ghost's velocity is synchronised as a fluid particle's is (u^n = u^{n+1/2} - dt/2 a^n, for
the probes). On a box filled on the lattice of its mirror walls with the mirror model every row of
A is one particle with weight 1 and this is the mirror walls' copy (boundary_kernels.py).

One medium only (the ghosts carry no medium of their own), d = 2 or 3, no plane walls beside it
(one wall model at a time), no source zones. The energy guard sums the fluid particles only.

Arrays (device): ``indptr`` (G + 1,) int32, ``nbr`` (nnz,) int32 fluid indices, ``weight`` (nnz,)
scalar, ``sign`` (G,) scalar, ``umap`` (G,) mat(d, d).
"""


from dataclasses import dataclass

import numpy as np
import warp as wp

from warp_acoustics.errors import ConfigError
from warp_acoustics.model.filling import GhostWall
from warp_acoustics.physics.equations import store_density


@dataclass
class InterpolatedGhosts:
    """A ghost wall checked against the run, on the host: positions ``x`` (G, d) m, ``volume`` (G,) m^d, the CSR
    ``indptr`` (G + 1,), ``indices`` (nnz,) fluid indices < N, ``weights`` (nnz,), ``sign`` (G,) s_g, ``umap``
    (G, d, d) T_g."""

    x: np.ndarray
    volume: np.ndarray
    indptr: np.ndarray
    indices: np.ndarray
    weights: np.ndarray
    sign: np.ndarray
    umap: np.ndarray

    @property
    def n(self) -> int:
        return int(self.x.shape[0])


def is_ghost_wall(wall) -> bool:
    """Whether ``wall`` is an interpolated-ghost wall (model.filling.GhostWall) rather than a plane."""
    return isinstance(wall, GhostWall)


def check_ghost_wall(wall, n_fluid: int, dim: int) -> InterpolatedGhosts:
    """The ghost wall ``wall`` over ``n_fluid`` fluid particles in ``dim`` D as :class:`InterpolatedGhosts`;
    ConfigError naming ``walls`` where its arrays do not fit (another filling's wall, another dimension)."""
    if dim < 2:
        raise ConfigError("walls", "an interpolated-ghost wall needs d = 2 or 3 (a shaped domain); in 1D use "
                          "plane walls (boundaries.Wall)")
    try:
        x = np.asarray(wall.x, dtype=np.float64).reshape(-1, dim)
        g = x.shape[0]
        volume = np.broadcast_to(np.asarray(wall.volume, dtype=np.float64), (g,)).copy()
        indptr = np.asarray(wall.indptr, dtype=np.int64).reshape(g + 1)
        indices = np.asarray(wall.indices, dtype=np.int64).reshape(-1)
        weights = np.asarray(wall.weights, dtype=np.float64).reshape(indices.size)
        sign = np.broadcast_to(np.asarray(wall.drho_sign, dtype=np.float64), (g,)).copy()
        umap = np.broadcast_to(np.asarray(wall.u_map, dtype=np.float64), (g, dim, dim)).copy()
    except (AttributeError, TypeError, ValueError) as err:
        raise ConfigError("walls", f"a ghost wall must be a model.filling.GhostWall in {dim}D: {err}") from None
    if indptr[0] != 0 or indptr[-1] != indices.size or np.any(np.diff(indptr) < 0):
        raise ConfigError("walls", "the ghost wall's indptr is no CSR row pointer of its indices")
    if indices.size and (indices.min() < 0 or indices.max() >= n_fluid):
        raise ConfigError("walls", f"the ghost wall reads fluid particle {int(indices.max())}, but the run has "
                          f"{n_fluid}: give the particles of the filling it was made from (filling.x, in order)")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(weights)) and np.all(volume > 0.0)):
        raise ConfigError("walls", "the ghost wall's positions and weights must be finite, its volumes > 0")
    return InterpolatedGhosts(x, volume, indptr, indices, weights, sign, umap)


_KERNELS = {}


def make_kernels(dim: int, scalar) -> dict:
    """(density, velocity, vector) kernels of the ghosts' refresh (module doc), cached by (dim, scalar)."""
    key = (dim, scalar)
    if key in _KERNELS:
        return _KERNELS[key]
    s = scalar
    vec = wp.types.vector(dim, s)
    mat = wp.types.matrix((dim, dim), s)

    @wp.kernel(module="unique")
    def ghost_density(ghost0: int, indptr: wp.array(dtype=wp.int32), nbr: wp.array(dtype=wp.int32),
                      weight: wp.array(dtype=s), sign: wp.array(dtype=s), rho0: s, c0: s, linear: int,
                      drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
        """δρ_g = s_g Σ_k A_gk δρ_k on ghost g = ghost0 + e, stored with 1/ρ_g and p_g/ρ_g^2."""
        e = wp.tid()
        acc = s(0.0)
        for k in range(indptr[e], indptr[e + 1]):
            acc += weight[k] * drho[nbr[k]]
        store_density(ghost0 + e, sign[e] * acc, rho0, c0, linear, drho, inv_rho, pr)

    @wp.kernel(module="unique")
    def ghost_velocity(ghost0: int, indptr: wp.array(dtype=wp.int32), nbr: wp.array(dtype=wp.int32),
                       weight: wp.array(dtype=s), umap: wp.array(dtype=mat), u: wp.array(dtype=vec),
                       du_dt: wp.array(dtype=vec)):
        """u_g = T_g Σ_k A_gk u_k and (du/dt)_g likewise."""
        e = wp.tid()
        acc = vec()
        rate = vec()
        for k in range(indptr[e], indptr[e + 1]):
            j = nbr[k]
            acc += weight[k] * u[j]
            rate += weight[k] * du_dt[j]
        u[ghost0 + e] = umap[e] * acc
        du_dt[ghost0 + e] = umap[e] * rate

    @wp.kernel(module="unique")
    def ghost_vector(ghost0: int, indptr: wp.array(dtype=wp.int32), nbr: wp.array(dtype=wp.int32),
                     weight: wp.array(dtype=s), umap: wp.array(dtype=mat), v: wp.array(dtype=vec)):
        """v_g = T_g Σ_k A_gk v_k (Antuono's G)."""
        e = wp.tid()
        acc = vec()
        for k in range(indptr[e], indptr[e + 1]):
            acc += weight[k] * v[nbr[k]]
        v[ghost0 + e] = umap[e] * acc

    _KERNELS[key] = dict(ghost_density=ghost_density, ghost_velocity=ghost_velocity, ghost_vector=ghost_vector)
    return _KERNELS[key]


class GhostRefresh:
    """The ghosts of an :class:`InterpolatedGhosts` on the device, refreshed from the fluid of ``state``.

    Args: the host ghosts; the run's StateArrays; N (ghost g is particle N + g); the one medium
    (``rho0``, ``c0``: the numbers the density is stored with); the linear flag.
    """

    def __init__(self, ghosts: InterpolatedGhosts, state, n_real: int, rho0: float, c0: float, linear: bool):
        s, dev, d = state.scalar, state.device, state.dim
        self.state, self.n_real, self.count = state, int(n_real), ghosts.n
        self.medium = (s(rho0), s(c0))
        self.linear = int(bool(linear))
        i32 = lambda a: wp.array(np.asarray(a, dtype=np.int32), dtype=wp.int32, device=dev)  # noqa: E731
        self.indptr, self.nbr = i32(ghosts.indptr), i32(ghosts.indices if ghosts.indices.size else np.zeros(1))
        self.weight = wp.array(ghosts.weights if ghosts.weights.size else np.zeros(1), dtype=s, device=dev)
        self.sign = wp.array(ghosts.sign, dtype=s, device=dev)
        self.umap = wp.array(ghosts.umap, dtype=wp.types.matrix((d, d), s), device=dev)
        self.kernels = make_kernels(d, s)

    def kernel_list(self) -> list:
        return list(self.kernels.values())

    def device_arrays(self) -> list:
        return [self.indptr, self.nbr, self.weight, self.sign, self.umap]

    def _csr(self) -> list:
        return [self.n_real, self.indptr, self.nbr, self.weight]

    def density(self, buf: int) -> None:
        """δρ of the ghosts in buffer ``buf`` (with 1/ρ and p/ρ^2)."""
        st = self.state
        if self.count:
            wp.launch(self.kernels["ghost_density"], self.count,
                      inputs=[*self._csr(), self.sign, *self.medium, self.linear],
                      outputs=[st.drho[buf], st.inv_rho[buf], st.pr], device=st.device)

    def velocity(self) -> None:
        """u and du/dt of the ghosts."""
        st = self.state
        if self.count:
            wp.launch(self.kernels["ghost_velocity"], self.count, inputs=[*self._csr(), self.umap],
                      outputs=[st.u, st.du_dt], device=st.device)

    def vector(self, v) -> None:
        """A vector field's ghost entries (Antuono's G) from its fluid entries, mapped by T_g."""
        if self.count:
            wp.launch(self.kernels["ghost_vector"], self.count, inputs=[*self._csr(), self.umap], outputs=[v],
                      device=self.state.device)
