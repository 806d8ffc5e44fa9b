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

A wall with a ``drive`` (model/incidence.py: an incident wave in the scattered-field formulation)
adds b_g(t) = Re(B_g e^{-iωt}) R(t) to each of the three after the sum, at the time level of the
refresh: δρ at t = clock[1] dt (after a drift: step n + 1; 0 at the start), u at (clock[0] + 1/2) dt
(after a kick), G at clock[0] dt (before a drift), and (du/dt)_g gains db/dt. One launch of one thread
computes R cos ωt, R sin ωt and the two coefficients of db/dt in float64 before each refresh
(``coefficients``), so that a captured graph replays the right times.

One medium only (the ghosts carry no medium of their own), d = 2 or 3, no plane walls beside it
(one wall model at a time), no source zones. The energy guard sums the fluid particles only.

Arrays (device): ``indptr`` (G + 1,) int32, ``nbr`` (nnz,) int32 fluid indices, ``weight`` (nnz,)
scalar, ``sign`` (G,) scalar, ``umap`` (G,) mat(d, d); with a drive ``b_rho`` 2 x (G,) scalar (Re, Im of B^ρ),
``b_u`` and ``b_grad`` 2 x (G,) vec(d), ``coef`` (4,) float64.
"""


import functools
import math
from typing import Any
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
    drive: object = None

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
    drive = getattr(wall, "drive", None)
    if drive is not None:
        check_drive(drive, g, dim)
    return InterpolatedGhosts(x, volume, indptr, indices, weights, sign, umap, drive)


def check_drive(drive, g: int, dim: int) -> None:
    """ConfigError naming ``walls`` where a ghost wall's drive (model/incidence.GhostDrive) does not fit its G
    ghosts in ``dim`` D or is not finite."""
    try:
        ok = (np.shape(drive.drho) == (g,) and np.shape(drive.u) == (g, dim) and np.shape(drive.grad) == (g, dim)
              and all(np.all(np.isfinite(np.asarray(a))) for a in (drive.drho, drive.u, drive.grad))
              and math.isfinite(drive.omega) and drive.omega > 0.0 and math.isfinite(drive.ramp_s)
              and drive.ramp_s >= 0.0 and math.isfinite(drive.power_bound_w) and drive.power_bound_w >= 0.0)
    except (AttributeError, TypeError, ValueError):
        ok = False
    if not ok:
        raise ConfigError("walls", f"the ghost wall's drive must be a model.incidence.GhostDrive of its {g} ghosts in "
                          f"{dim}D, finite, with omega > 0 and ramp_s >= 0")


@wp.func
def mls_sum(indptr: wp.array(dtype=wp.int32), nbr: wp.array(dtype=wp.int32), weight: wp.array(dtype=Any),
            field: wp.array(dtype=Any), e: int, acc: Any):
    """acc + Σ_k A_gk f_k over ghost e's stored row (its fluid neighbours k, weights A_gk)."""
    for k in range(indptr[e], indptr[e + 1]):
        acc += weight[k] * field[nbr[k]]
    return acc


@wp.func
def mls_sum_pair(indptr: wp.array(dtype=wp.int32), nbr: wp.array(dtype=wp.int32), weight: wp.array(dtype=Any),
                 f: wp.array(dtype=Any), g: wp.array(dtype=Any), e: int, zero: Any):
    """(Σ_k A_gk f_k, Σ_k A_gk g_k) over ghost e's row in one pass (u and du/dt)."""
    acc = zero
    rate = zero
    for k in range(indptr[e], indptr[e + 1]):
        j = nbr[k]
        acc += weight[k] * f[j]
        rate += weight[k] * g[j]
    return acc, rate


@functools.cache  # one build per (dim, scalar)
def make_kernels(dim: int, scalar) -> dict:
    """(density, velocity, vector) kernels of the ghosts' refresh (module doc), cached by (dim, scalar)."""
    s = scalar
    vec = wp.types.vector(dim, s)
    mat = wp.types.matrix((dim, dim), s)

    @wp.kernel(module="unique")
    def ghost_density(ghost0: int, indptr: wp.array(dtype=wp.int32), nbr: wp.array(dtype=wp.int32),
                      weight: wp.array(dtype=s), sign: wp.array(dtype=s), rho0: s, c0: s, linear: int,
                      drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
        """δρ_g = s_g Σ_k A_gk δρ_k on ghost g = ghost0 + e, stored with 1/ρ_g and p_g/ρ_g^2."""
        e = wp.tid()
        acc = mls_sum(indptr, nbr, weight, drho, e, s(0.0))
        store_density(ghost0 + e, sign[e] * acc, rho0, c0, linear, drho, inv_rho, pr)

    @wp.kernel(module="unique")
    def ghost_velocity(ghost0: int, indptr: wp.array(dtype=wp.int32), nbr: wp.array(dtype=wp.int32),
                       weight: wp.array(dtype=s), umap: wp.array(dtype=mat), u: wp.array(dtype=vec),
                       du_dt: wp.array(dtype=vec)):
        """u_g = T_g Σ_k A_gk u_k and (du/dt)_g likewise."""
        e = wp.tid()
        acc, rate = mls_sum_pair(indptr, nbr, weight, u, du_dt, e, vec())
        u[ghost0 + e] = umap[e] * acc
        du_dt[ghost0 + e] = umap[e] * rate

    @wp.kernel(module="unique")
    def ghost_vector(ghost0: int, indptr: wp.array(dtype=wp.int32), nbr: wp.array(dtype=wp.int32),
                     weight: wp.array(dtype=s), umap: wp.array(dtype=mat), v: wp.array(dtype=vec)):
        """v_g = T_g Σ_k A_gk v_k (Antuono's G)."""
        e = wp.tid()
        v[ghost0 + e] = umap[e] * mls_sum(indptr, nbr, weight, v, e, vec())

    return dict(ghost_density=ghost_density, ghost_velocity=ghost_velocity, ghost_vector=ghost_vector)


@functools.cache  # one build per (dim, scalar)
def make_drive_kernels(dim: int, scalar) -> dict:
    """The driven refresh (module doc): ``coefficients`` and the driven density, velocity and vector kernels,
    cached by (dim, scalar)."""
    s = scalar
    vec = wp.types.vector(dim, s)
    mat = wp.types.matrix((dim, dim), s)
    f64 = wp.float64

    @wp.kernel(module="unique")
    def coefficients(clock: wp.array(dtype=wp.int32), level: int, offset: f64, dt: f64, omega: f64, ramp_s: f64,
                     coef: wp.array(dtype=f64)):
        """t = (clock[level] + offset) dt; coef = (R cos ωt, R sin ωt, -ω R sin ωt + R' cos ωt,
        ω R cos ωt + R' sin ωt): b = coef0 Re B + coef1 Im B, db/dt = coef2 Re B + coef3 Im B."""
        t = (f64(clock[level]) + offset) * dt
        r = f64(1.0)
        dr = f64(0.0)
        if ramp_s > f64(0.0) and t < ramp_s:
            q = wp.max(t / ramp_s, f64(0.0))
            r = q * q * q * (f64(10.0) - f64(15.0) * q + f64(6.0) * q * q)
            dr = f64(30.0) * q * q * (f64(1.0) - q) * (f64(1.0) - q) / ramp_s
        c = wp.cos(omega * t)
        sn = wp.sin(omega * t)
        coef[0] = r * c
        coef[1] = r * sn
        coef[2] = -omega * r * sn + dr * c
        coef[3] = omega * r * c + dr * sn

    @wp.kernel(module="unique")
    def driven_density(ghost0: int, indptr: wp.array(dtype=wp.int32), nbr: wp.array(dtype=wp.int32),
                       weight: wp.array(dtype=s), sign: wp.array(dtype=s), b_re: wp.array(dtype=s),
                       b_im: wp.array(dtype=s), coef: wp.array(dtype=f64), rho0: s, c0: s, linear: int,
                       drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
        """δρ_g = s_g Σ_k A_gk δρ_k + coef0 Re B^ρ_g + coef1 Im B^ρ_g, stored with 1/ρ_g and p_g/ρ_g^2."""
        e = wp.tid()
        acc = mls_sum(indptr, nbr, weight, drho, e, s(0.0))
        b = s(coef[0]) * b_re[e] + s(coef[1]) * b_im[e]
        store_density(ghost0 + e, sign[e] * acc + b, rho0, c0, linear, drho, inv_rho, pr)

    @wp.kernel(module="unique")
    def driven_velocity(ghost0: int, indptr: wp.array(dtype=wp.int32), nbr: wp.array(dtype=wp.int32),
                        weight: wp.array(dtype=s), umap: wp.array(dtype=mat), b_re: wp.array(dtype=vec),
                        b_im: wp.array(dtype=vec), coef: wp.array(dtype=f64), u: wp.array(dtype=vec),
                        du_dt: wp.array(dtype=vec)):
        """u_g = T_g Σ_k A_gk u_k + b^u_g and (du/dt)_g = T_g Σ_k A_gk (du/dt)_k + db^u_g/dt."""
        e = wp.tid()
        acc, rate = mls_sum_pair(indptr, nbr, weight, u, du_dt, e, vec())
        u[ghost0 + e] = umap[e] * acc + s(coef[0]) * b_re[e] + s(coef[1]) * b_im[e]
        du_dt[ghost0 + e] = umap[e] * rate + s(coef[2]) * b_re[e] + s(coef[3]) * b_im[e]

    @wp.kernel(module="unique")
    def driven_vector(ghost0: int, indptr: wp.array(dtype=wp.int32), nbr: wp.array(dtype=wp.int32),
                      weight: wp.array(dtype=s), umap: wp.array(dtype=mat), b_re: wp.array(dtype=vec),
                      b_im: wp.array(dtype=vec), coef: wp.array(dtype=f64), v: wp.array(dtype=vec)):
        """v_g = T_g Σ_k A_gk v_k + b^G_g (Antuono's G)."""
        e = wp.tid()
        v[ghost0 + e] = umap[e] * mls_sum(indptr, nbr, weight, v, e, vec()) + s(coef[0]) * b_re[e] + s(coef[1]) * b_im[e]

    return dict(coefficients=coefficients, driven_density=driven_density,
                               driven_velocity=driven_velocity, driven_vector=driven_vector)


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
        self.drive = ghosts.drive  # model/incidence.GhostDrive or None
        self.dt = None  # set_time_step (a drive's times)
        if self.drive is not None:
            vec = state.vec
            parts = lambda a, dtype: [wp.array(np.ascontiguousarray(f(np.asarray(a))), dtype=dtype, device=dev)  # noqa: E731
                                      for f in (np.real, np.imag)]
            self.b_rho = parts(self.drive.drho, s)
            self.b_u, self.b_grad = parts(self.drive.u, vec), parts(self.drive.grad, vec)
            self.coef = wp.zeros(4, dtype=wp.float64, device=dev)
            self.kernels = dict(self.kernels, **make_drive_kernels(d, s))

    def kernel_list(self) -> list:
        return list(self.kernels.values())

    def device_arrays(self) -> list:
        out = [self.indptr, self.nbr, self.weight, self.sign, self.umap]
        if self.drive is not None:
            out += [*self.b_rho, *self.b_u, *self.b_grad, self.coef]
        return out

    def set_time_step(self, dt: float) -> None:
        """The step a drive's times are counted in (module doc), s."""
        self.dt = float(dt)

    def _csr(self) -> list:
        return [self.n_real, self.indptr, self.nbr, self.weight]

    def _coefficients(self, level: int, offset: float) -> None:
        dr, f64 = self.drive, wp.float64
        if self.dt is None:
            raise RuntimeError("a driven ghost wall needs set_time_step before its refresh")
        wp.launch(self.kernels["coefficients"], 1,
                  inputs=[self.state.clock, int(level), f64(offset), f64(self.dt), f64(dr.omega), f64(dr.ramp_s)],
                  outputs=[self.coef], device=self.state.device)

    def density(self, buf: int) -> None:
        """δρ of the ghosts in buffer ``buf`` (with 1/ρ and p/ρ^2); a drive's b^ρ at clock[1] dt."""
        st = self.state
        if not self.count:
            return
        if self.drive is not None:
            self._coefficients(1, 0.0)
            wp.launch(self.kernels["driven_density"], self.count,
                      inputs=[*self._csr(), self.sign, *self.b_rho, self.coef, *self.medium, self.linear],
                      outputs=[st.drho[buf], st.inv_rho[buf], st.pr], device=st.device)
            return
        wp.launch(self.kernels["ghost_density"], self.count,
                  inputs=[*self._csr(), self.sign, *self.medium, self.linear],
                  outputs=[st.drho[buf], st.inv_rho[buf], st.pr], device=st.device)

    def velocity(self) -> None:
        """u and du/dt of the ghosts; a drive's b^u at (clock[0] + 1/2) dt."""
        st = self.state
        if not self.count:
            return
        if self.drive is not None:
            self._coefficients(0, 0.5)
            wp.launch(self.kernels["driven_velocity"], self.count,
                      inputs=[*self._csr(), self.umap, *self.b_u, self.coef], outputs=[st.u, st.du_dt],
                      device=st.device)
            return
        wp.launch(self.kernels["ghost_velocity"], self.count, inputs=[*self._csr(), self.umap],
                  outputs=[st.u, st.du_dt], device=st.device)

    def vector(self, v) -> None:
        """A vector field's ghost entries (Antuono's G) from its fluid entries, mapped by T_g; a drive's b^G at
        clock[0] dt (before a drift)."""
        if not self.count:
            return
        if self.drive is not None:
            self._coefficients(0, 0.0)
            wp.launch(self.kernels["driven_vector"], self.count,
                      inputs=[*self._csr(), self.umap, *self.b_grad, self.coef], outputs=[v],
                      device=self.state.device)
            return
        wp.launch(self.kernels["ghost_vector"], self.count, inputs=[*self._csr(), self.umap], outputs=[v],
                  device=self.state.device)

    def supplied(self, t: float) -> float:
        """Most energy a drive can have fed in by ``t`` (s), J (0 without one)."""
        return self.drive.supplied(t) if self.drive is not None else 0.0
