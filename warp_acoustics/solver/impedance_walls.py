"""Impedance walls on the device: a mirror wall that moves with the locally reacting wall.

A plane :class:`warp_acoustics.model.boundaries.Wall` of kind ``"impedance"`` (specific normal impedance Z, units
of ρ0 c0: p_w = Z ρ0 c0 v_w at the wall, v_w the outward normal velocity, n the outward normal) gets the ghosts
of a mirror wall (solver/boundary_kernels.py) and the wall's motion on top of them, in one of two dual forms
(Wall.release_share β: 0 for Z >= 1, 1 for Z < 1):

* β = 0, the moving rigid mirror: the ghosts are a rigid wall's (δρ_g = δρ_m, normal u flipped) moving with the
  wall, u_g,n = 2 v_w - u_m,n with v_w = p_w / (Z ρ0 c0), and with the wall's pressure slope,
  p_g = p_m + 2 δ_g ∂p/∂n, ∂p/∂n = -ρ0 ∂v_w/∂t (δ_g the ghost's distance from the wall): the continuation of
  the field is then third order in δ in p and second order in u_n.
* β = 1, the release mirror about the wall pressure: the ghosts are a release wall's (δρ_g = -δρ_m, tangential
  u flipped) about p_w = Z ρ0 c0 v_w, p_g = 2 p_w - p_m, with the normal velocity's slope
  u_g,n = u_m,n + 2 δ_g ∂u_n/∂n, ∂u_n/∂n = -(1/(ρ0 c0^2)) ∂p_w/∂t (the tangential divergence left out).

In 1D the two forms are each other's image under p <-> ρ0 c0 u, Z <-> 1/Z (R <-> -R); each is used where its
wall term (1/Z, resp. Z) is at most 1, and the rigid and the release wall are their limits.

Where it acts. The ghosts keep the plain mirror's copy; the wall's part enters the half step that reads it, as
the rates are linear in the ghosts' state. β = 0: the drift, δρ_i^{n+1} = δρ_i^{n+1,plain} + dt Σ_c e_ic v_c^{n+1/2},
where e_ic is the effect of the velocity offsets the wall's motion makes: 2 v_c n on its ghosts and, for the
slope, κ_ic v_c on the fluid particles next to it (κ_ic = Σ_{g in c} 2 δ_g w_ig / ρ0) and their mirrors. The slope
term in the kick, Δu_i = κ_i (v^{n+3/2} - v^{n+1/2}), is carried as the change of variables u = ũ + κ v: the
particles next to the wall hold ũ, and the term stays time-centred. β = 1 likewise in the kick,
u_i += τ Σ_c f_ic p_c, f_ic the effect on eq. (5) of the density offsets 2 p_c / c0^2 on the ghosts and
λ_ic p_c on the fluid particles next to the wall (λ_ic = Σ_{g in c} 2 δ_g n·w_ig / (ρ0 c0^2), held as
δρ = δ̃ρ + λ p). w_ig is the stored pair weight (ρ0 V_g ∇_i W_ig, the gradient correction folded in).

The wall is divided into columns c, the ghosts with one tangential position (one column in 1D); a column's wall
value is the average its ghosts see, p_w,c = c0^2 q_c, q_c = Σ_i C_ci δρ_i, v_w,c = Σ_i C_ci n·u_i, with
C_ci ∝ Σ_{g in c} n·w_ig >= 0 (Σ_i C_ci = 1). Time: the wall value at the half step is the quadratic through the
three levels it is known at (TIME_WEIGHTS (a_new, a_now, a_prev) = (3/8, 6/8, -1/8)):

    Z ρ0 c0 v_c^{n+1/2} = c0^2 (a_new q_c^{n+1} + a_now q_c^n + a_prev q_c^{n-1}),
    p_c^{n+1} = Z ρ0 c0 (a_new v_c^{n+3/2} + a_now v_c^{n+1/2} + a_prev v_c^{n-1/2});

the trapezoid (1/2, 1/2, 0) makes the wall's impedance Z / cos(ω dt/2) (resp. Z cos(ω dt/2)) at the angular
frequency ω. The implicit part (q^{n+1} depends on v^{n+1/2}, v^{n+3/2} on p^{n+1}) is solved per column with the
coupling between columns lumped (m_c = dt Σ_i C_ci Σ_c' e_ic', μ_c = Σ_i C_ci n·Σ_c' f_ic'; exact where the wall
moves uniformly along it):

    v_c = c0^2 (a_new q_c^{n+1,plain} + a_now q_c^n + a_prev q_c^{n-1}) / (Z ρ0 c0 - a_new c0^2 m_c),
    p_c = Z ρ0 c0 (a_new v_c^{plain} + a_now v_c^{n+1/2} + a_prev v_c^{n-1/2}) / (1 - a_new Z ρ0 c0 τ μ_c).

Ghosts of ghosts (edges and corners) keep the plain mirror's copy with the wall's offsets of their partner's
mirror. One medium only; the linearised influence (ρ_i/ρ_g = 1) is used with the paper's rates too. The ghosts'
stored state is the plain mirror's and the particles next to the wall hold ũ (β = 0) or δ̃ρ (β = 1): an output
or a probe there reads those.

Arrays (device): the columns' C as CSR ``col_ptr`` (C + 1,), ``col_idx`` fluid indices, ``col_w``; ``normal``
(C,) vec(d); per form the columns it acts on (``v_cols``, ``p_cols``) and its rows (``row_i``, ``row_ptr``,
``row_col``, ``row_e`` scalar e_ic / dt, resp. ``urow_*`` with ``urow_f`` vec(d) f_ic); ``v`` (C,) m/s and
``p`` (C,) Pa the columns' last wall values, ``q_prev`` (C,) kg/m^3 and ``v_prev`` (C,) m/s the previous ones.
"""


import functools
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import warp as wp

from warp_acoustics.physics.equations import store_density


@dataclass
class WallColumns:
    """The impedance walls' ghosts grouped in columns, on the host.

    Attributes:
        ghost_column: (G,) the column of each ghost, -1 for a ghost that is no direct ghost of an impedance wall.
        impedance: (C,) Z of each column's wall (units of ρ0 c0).   normal: (C, d) its outward unit normal.
        wall: (C,) the index of its wall in the run's walls.
        ghost_parent: (G,) what each ghost images: a fluid particle (< n_fluid) or n_fluid + a ghost made before.
        ghost_z, ghost_normal, ghost_offset: (G,), (G, d), (G,) Z of the wall that made it (nan: no impedance
            wall), its outward normal and n·x of its plane (m).
    """

    dim: int
    n_fluid: int = 0
    ghost_column: Any = None
    impedance: Any = None
    normal: Any = None
    wall: Any = None
    share: Any = None
    offset: Any = None
    positions: Any = None
    dx: float = 0.0
    ghost_parent: Any = None
    ghost_z: Any = None
    ghost_normal: Any = None
    ghost_offset: Any = None
    _per_ghost: list = field(default_factory=list)
    _cols: list = field(default_factory=list)
    _keys: dict = field(default_factory=dict)
    _info: list = field(default_factory=list)
    _n_candidates: int = 0

    @classmethod
    def collect(cls, walls, dim: int) -> "WallColumns":
        return cls(dim)

    def add(self, k: int, wall, selected: np.ndarray, pos: np.ndarray, n_fluid: int, dx: float) -> None:
        """Wall ``k`` makes ghosts of the candidates ``selected`` (indices into ``pos``, the particles then the
        ghosts made so far): a fluid candidate of an impedance wall gives a ghost of the column of its
        tangential position; every other ghost none."""
        cols = np.full(selected.size, -1, dtype=np.int64)
        if self.positions is None:
            self.positions, self.dx = np.array(pos[:n_fluid], dtype=np.float64), float(dx)
        if wall.kind == "impedance":
            tangential = [a for a in range(self.dim) if a != wall.axis]
            for e, c in enumerate(selected):
                if c >= n_fluid:
                    continue
                key = (k,) + tuple(int(v) for v in np.rint(pos[c, tangential] / (0.25 * dx)))
                if key not in self._keys:
                    self._keys[key] = len(self._info)
                    n = np.zeros(self.dim)
                    n[wall.axis] = wall.outward
                    self._info.append((k, wall.impedance, n, wall.release_share, wall.outward * wall.position))
                cols[e] = self._keys[key]
        self._cols.append(cols)
        n = np.zeros(self.dim)
        n[wall.axis] = wall.outward
        z = float(wall.impedance) if wall.kind == "impedance" else np.nan
        m = selected.size
        self._per_ghost.append((np.asarray(selected, dtype=np.int64), np.full(m, z), np.repeat(n[None, :], m, axis=0),
                                np.full(m, wall.outward * wall.position)))

    def finish(self, n_fluid: int) -> "WallColumns":
        self.ghost_column = np.concatenate(self._cols) if self._cols else np.zeros(0, dtype=np.int64)
        self.wall = np.array([i[0] for i in self._info], dtype=np.int64)
        self.impedance = np.array([i[1] for i in self._info], dtype=np.float64)
        self.normal = np.array([i[2] for i in self._info], dtype=np.float64).reshape(-1, self.dim)
        self.share = np.array([i[3] for i in self._info], dtype=np.float64)
        self.offset = np.array([i[4] for i in self._info], dtype=np.float64)
        g = self._per_ghost
        cat = lambda i, empty: np.concatenate([t[i] for t in g]) if g else empty  # noqa: E731
        self.ghost_parent = cat(0, np.zeros(0, dtype=np.int64))  # < n_fluid: a fluid particle; else ghost - n_fluid
        self.ghost_z = cat(1, np.zeros(0))
        self.ghost_normal = cat(2, np.zeros((0, self.dim)))
        self.ghost_offset = cat(3, np.zeros(0))
        self.n_fluid = int(n_fluid)
        self._cols, self._keys, self._info, self._per_ghost = [], {}, [], []
        return self

    def reordered(self, order: np.ndarray) -> "WallColumns":
        """The same columns with the ghosts renumbered (ghost e of the result is ghost ``order[e]``)."""
        order = np.asarray(order, dtype=np.int64)
        parent = self.ghost_parent.copy()
        if parent is not None and parent.size:
            new_index = np.empty(order.size, dtype=np.int64)
            new_index[order] = np.arange(order.size)
            ghost = parent >= self.n_fluid
            parent[ghost] = new_index[parent[ghost] - self.n_fluid] + self.n_fluid
            parent = parent[order]
        return replace(self, ghost_column=self.ghost_column[order], ghost_parent=parent,
                       ghost_z=self.ghost_z[order], ghost_normal=self.ghost_normal[order],
                       ghost_offset=self.ghost_offset[order])

    @property
    def n_columns(self) -> int:
        return int(self.impedance.size)


#: the wall value at the half step between the levels it is known at (module doc): (a_new, a_now, a_prev), the
#: quadratic through the three levels (3/8, 6/8, -1/8); (1/2, 1/2, 0) is the trapezoid
TIME_WEIGHTS = (0.375, 0.75, -0.125)

#: per dimension, the largest Z (units of ρ0 c0) whose wall takes the characteristic ghosts
#: (solver/characteristic_walls.py: exact at normal incidence; every Z in 1D); a wall of larger Z takes this
#: module's moving rigid mirror (Z >= 1) or its release dual (Z < 1): in 2D and 3D every wall, as the
#: characteristic ghosts there let the energy grow over many crossings (docs/impedance_walls.md)
CHARACTERISTIC_UP_TO = {1: float("inf"), 2: 0.0, 3: 0.0}


def is_characteristic(wall, dim: int) -> bool:
    """Whether an impedance ``wall`` takes the characteristic ghosts in ``dim`` dimensions."""
    return wall.kind == "impedance" and float(wall.impedance) <= CHARACTERISTIC_UP_TO[dim]


def characteristic_columns(columns: "WallColumns", dim: int) -> np.ndarray:
    """(C,) bool: the columns whose wall takes the characteristic ghosts (:data:`CHARACTERISTIC_UP_TO`)."""
    return np.asarray(columns.impedance, dtype=np.float64) <= CHARACTERISTIC_UP_TO[dim]

#: the wall's normal slope in the ghosts (module doc): the pressure's in the moving rigid mirror, the normal
#: velocity's in the release mirror; False: the plain mirrors (kept for the measurements of docs/impedance_walls.md)
SLOPE = True


def wall_tables(columns: WallColumns, offsets: np.ndarray, nbr: np.ndarray, w: np.ndarray, n_real: int,
                rho0: float, c0: float, ghost_x: np.ndarray, partner: np.ndarray, drho_sign: np.ndarray,
                u_sign: np.ndarray, slope: bool = None) -> dict:
    """The host tables of both forms (module doc) from the structure's rows (``offsets`` (N_rows + 1,), ``nbr``,
    ``w`` (P, d) as structures' host_lists), ρ0 (kg/m^3), c0 (m/s) and the ghosts (positions (G, d), partners
    (G,), signs (G,), (G, d)): C_ci as CSR over the columns, the moving rigid mirror's rows e_ic / dt and lumped
    m_c / dt, the release mirror's rows f_ic (vectors) and lumped μ_c."""
    from scipy import sparse

    slope = SLOPE if slope is None else bool(slope)
    d = columns.dim
    w = np.asarray(w, dtype=np.float64).reshape(-1, d)
    rows = np.repeat(np.arange(offsets.size - 1), np.diff(offsets))
    j = np.asarray(nbr, dtype=np.int64)
    sel = rows < n_real
    rows, j, w = rows[sel], j[sel], w[sel]
    n_ghost = columns.ghost_column.size
    n_all = n_real + n_ghost
    nc = columns.n_columns
    gcol = np.concatenate([np.full(n_real, -1), columns.ghost_column])[j]
    on = gcol >= 0  # the pairs (i, g), g a direct ghost of an impedance wall's column
    pi, pg, pw, pc = rows[on], j[on] - n_real, w[on], gcol[on]
    nw = np.einsum("pd,pd->p", pw, columns.normal[pc])  # n·w_ig > 0 for a ghost beyond the wall
    cmat = sparse.csr_matrix((nw, (pc, pi)), shape=(nc, n_real))
    total = np.asarray(cmat.sum(axis=1)).ravel()
    if np.any(total <= 0.0):
        raise ValueError("an impedance wall's column sees no fluid particle")
    cmat = (sparse.diags(1.0 / total) @ cmat).tocsr()
    beta = columns.share
    delta = np.abs(np.einsum("gd,gd->g", ghost_x[pg] - 0.0, columns.normal[pc]) - columns.offset[pc])  # δ_g, m
    pick = sparse.csr_matrix((np.ones(n_ghost), (np.arange(n_ghost), partner)), shape=(n_ghost, n_real))
    direct = np.flatnonzero(columns.ghost_column >= 0)
    dcol = columns.ghost_column[direct]
    wa = [sparse.csr_matrix((w[:, a], (rows, j)), shape=(n_real, n_all)).tocsr() for a in range(d)]
    rs = [np.asarray(m.sum(axis=1)).ravel() for m in wa]
    # the moving rigid mirror (columns with β < 1): the velocity offsets Δu_j = Σ_c K[j, c] v_c
    r_on = beta[pc] < 1.0
    e = sparse.csr_matrix((n_real, nc))
    for a in range(d):
        kappa = sparse.csr_matrix(((2.0 * delta * pw[:, a] / rho0)[r_on] * (1.0 - beta[pc[r_on]]),
                                   (pi[r_on], pc[r_on])), shape=(n_real, nc)) if slope else sparse.csr_matrix(
            (n_real, nc))
        own = sparse.csr_matrix((2.0 * (1.0 - beta[dcol]) * columns.normal[dcol, a] * (beta[dcol] < 1.0),
                                 (direct, dcol)), shape=(n_ghost, nc))
        k_a = sparse.vstack([kappa, sparse.diags(np.asarray(u_sign, dtype=np.float64)[:, a]) @ pick @ kappa
                             + own]).tocsr()
        e = e + sparse.diags(rs[a]) @ k_a[:n_real] - wa[a] @ k_a  # Σ_j (Δu_i - Δu_j)·w_ij
    e = e.tocsr()
    e.eliminate_zeros()
    m_per_dt = np.asarray((cmat @ e).sum(axis=1)).ravel()
    # the release mirror (columns with β > 0): the density offsets Δδρ_j = Σ_c L[j, c] p_c
    q_on = beta[pc] > 0.0
    lam = sparse.csr_matrix(((2.0 * delta * nw / (rho0 * c0 * c0))[q_on] * beta[pc[q_on]], (pi[q_on], pc[q_on])),
                            shape=(n_real, nc)) if slope else sparse.csr_matrix((n_real, nc))
    own = sparse.csr_matrix((2.0 * beta[dcol] / (c0 * c0) * (beta[dcol] > 0.0), (direct, dcol)),
                            shape=(n_ghost, nc))
    big_l = sparse.vstack([lam, sparse.diags(np.asarray(drho_sign, dtype=np.float64)) @ pick @ lam + own]).tocsr()
    # a_i = -Σ_j (pr_i + pr_j) w_ij, pr = c0^2 δρ / ρ0^2
    f = [(-(c0 * c0) / rho0**2 * (sparse.diags(rs[a]) @ big_l[:n_real] + wa[a] @ big_l)).tocsr()
         for a in range(d)]
    mu = np.zeros(nc)
    for a in range(d):
        mu += columns.normal[:, a] * np.asarray((cmat @ f[a]).sum(axis=1)).ravel()
    out = dict(col_ptr=cmat.indptr, col_idx=cmat.indices, col_w=cmat.data, m_per_dt=m_per_dt, mu=mu,
               v_cols=np.flatnonzero(beta < 1.0), p_cols=np.flatnonzero(beta > 0.0))
    row_i = np.flatnonzero(np.diff(e.indptr) > 0)
    sub = e[row_i]
    out.update(row_i=row_i, row_ptr=sub.indptr, row_col=sub.indices, row_e=sub.data)
    pattern = abs(f[0])
    for a in range(1, d):
        pattern = pattern + abs(f[a])
    pattern = pattern.tocsr()
    pattern.eliminate_zeros()
    urow_i = np.flatnonzero(np.diff(pattern.indptr) > 0)
    psub = pattern[urow_i].tocoo()
    order = np.lexsort((psub.col, psub.row))
    r_, c_ = psub.row[order], psub.col[order]
    vec = (np.stack([np.asarray(f[a][urow_i[r_], c_]).ravel() for a in range(d)], axis=1) if r_.size
           else np.zeros((0, d)))
    uptr = np.concatenate([[0], np.cumsum(np.bincount(r_, minlength=urow_i.size))])
    out.update(urow_i=urow_i, urow_ptr=uptr, urow_col=c_, urow_f=vec)
    return out


@wp.func
def column_sum(ptr: wp.array(dtype=wp.int32), idx: wp.array(dtype=wp.int32), weight: wp.array(dtype=Any),
               a: wp.array(dtype=Any), c: int, zero: Any):
    """q_c = Σ_k C_ck a_k over column c's fluid particles k: the column's δρ seen by its ghosts (times c0^2: its
    wall pressure)."""
    acc = zero
    for k in range(ptr[c], ptr[c + 1]):
        acc += weight[k] * a[idx[k]]
    return acc


@wp.func
def column_normal_sum(ptr: wp.array(dtype=wp.int32), idx: wp.array(dtype=wp.int32), weight: wp.array(dtype=Any),
                      n: Any, u: wp.array(dtype=Any), du_dt: wp.array(dtype=Any), back: Any, c: int, zero: Any):
    """Σ_k C_ck n·(u_k - back a_k): the column's wall velocity (m/s) after a kick (``back`` 0) or before it
    (``back`` the kick's length τ: the kick wrote u + τ a)."""
    acc = zero
    for k in range(ptr[c], ptr[c + 1]):
        i = idx[k]
        acc += weight[k] * wp.dot(n, u[i] - back * du_dt[i])
    return acc


@wp.func
def wall_push(ptr: wp.array(dtype=wp.int32), col: wp.array(dtype=wp.int32), e: wp.array(dtype=Any),
              v: wp.array(dtype=Any), r: int, zero: Any):
    """Σ_c e_ic v_c over row r's columns: the rate of δρ_i (kg/m^3/s) the walls' motion adds, or (vector e)
    the acceleration of u_i (m/s^2) the walls' pressure adds."""
    acc = zero
    for k in range(ptr[r], ptr[r + 1]):
        acc += e[k] * v[col[k]]
    return acc


@functools.cache  # one build per (dim, scalar)
def make_kernels(dim: int, scalar) -> dict:
    """The four kernels of both forms for vectors of ``dim`` components of ``scalar``, cached."""
    s = scalar
    vec = wp.types.vector(dim, s)

    @wp.kernel(module="unique")
    def wall_velocity(cols: wp.array(dtype=wp.int32), ptr: wp.array(dtype=wp.int32), idx: wp.array(dtype=wp.int32),
                      weight: wp.array(dtype=s), factor: wp.array(dtype=s), a_new: s, a_now: s, a_prev: s,
                      drho_old: wp.array(dtype=s), drho_new: wp.array(dtype=s), q_prev: wp.array(dtype=s),
                      v: wp.array(dtype=s)):
        """Moving rigid mirror: v_c^{n+1/2} = factor_c (a_new q_c^{n+1,rigid} + a_now q_c^n + a_prev q_c^{n-1})
        (module doc), m/s; then q_prev = q^n."""
        c = cols[wp.tid()]
        q_now = column_sum(ptr, idx, weight, drho_old, c, s(0.0))
        v[c] = factor[c] * (a_new * column_sum(ptr, idx, weight, drho_new, c, s(0.0)) + a_now * q_now
                            + a_prev * q_prev[c])
        q_prev[c] = q_now

    @wp.kernel(module="unique")
    def wall_correct(row_i: wp.array(dtype=wp.int32), ptr: wp.array(dtype=wp.int32), col: wp.array(dtype=wp.int32),
                     e: wp.array(dtype=s), v: wp.array(dtype=s), dt: s, rho0: s, c0: s, linear: int,
                     drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
        """δρ_i^{n+1} = δρ_i^{n+1,rigid} + dt Σ_c e_ic v_c, stored with 1/ρ_i and p_i/ρ_i^2."""
        r = wp.tid()
        i = row_i[r]
        store_density(i, drho[i] + dt * wall_push(ptr, col, e, v, r, s(0.0)), rho0, c0, linear, drho, inv_rho, pr)

    @wp.kernel(module="unique")
    def wall_pressure(cols: wp.array(dtype=wp.int32), ptr: wp.array(dtype=wp.int32), idx: wp.array(dtype=wp.int32),
                      weight: wp.array(dtype=s), normal: wp.array(dtype=vec), zrc: wp.array(dtype=s),
                      mu: wp.array(dtype=s), kick: s, a_new: s, a_now: s, a_prev: s, u: wp.array(dtype=vec),
                      du_dt: wp.array(dtype=vec), v_prev: wp.array(dtype=s), p: wp.array(dtype=s)):
        """Release mirror: p_c = Z ρ0 c0 (a_new v_c^{new} + a_now v_c^{old} + a_prev v_c^{prev}) / (1 - a_new Z ρ0 c0
        τ μ_c), Pa, v the columns' wall velocity after, before and one kick before this kick of length τ; then
        v_prev = v^{old}."""
        c = cols[wp.tid()]
        z = zrc[c]
        n = normal[c]
        v_old = column_normal_sum(ptr, idx, weight, n, u, du_dt, kick, c, s(0.0))
        v_new = column_normal_sum(ptr, idx, weight, n, u, du_dt, s(0.0), c, s(0.0))
        p[c] = z * (a_new * v_new + a_now * v_old + a_prev * v_prev[c]) / (s(1.0) - a_new * z * kick * mu[c])
        v_prev[c] = v_old

    @wp.kernel(module="unique")
    def wall_kick(row_i: wp.array(dtype=wp.int32), ptr: wp.array(dtype=wp.int32), col: wp.array(dtype=wp.int32),
                  f: wp.array(dtype=vec), p: wp.array(dtype=s), kick: s, u: wp.array(dtype=vec),
                  du_dt: wp.array(dtype=vec)):
        """u_i += τ Σ_c f_ic p_c and a_i += Σ_c f_ic p_c (the walls' pressure in eq. (5))."""
        r = wp.tid()
        i = row_i[r]
        a = wall_push(ptr, col, f, p, r, vec())
        u[i] = u[i] + kick * a
        du_dt[i] = du_dt[i] + a

    return dict(wall_velocity=wall_velocity, wall_correct=wall_correct, wall_pressure=wall_pressure,
                         wall_kick=wall_kick)


class ImpedanceStep:
    """The impedance walls' share of each half step, on the device (module doc): after a drift the moving rigid
    mirrors' correction of δρ, after a kick the release mirrors' correction of u.

    Args:
        columns: the host's :class:`WallColumns`.   structure: the run's neighbour structure (its host_lists).
        n_real: N.   state: the run's StateArrays.   medium: the one medium (ρ0, c0).   linear: the linearised rates.
        skip: (C,) bool, the columns another form holds (solver/characteristic_walls.py), or None.
    """

    def __init__(self, columns: WallColumns, structure, n_real: int, state, medium, linear: bool, boundary,
                 skip=None):
        s, dev, vec = state.scalar, state.device, state.vec
        self.state, self.linear = state, bool(linear)
        self.rho0, self.c0 = float(medium.rho0), float(medium.c0)
        self.columns = columns
        b = boundary
        t = wall_tables(columns, *structure.host_lists(), int(n_real), self.rho0, self.c0, b.ghost_x, b.partner,
                        b.drho_sign, b.u_sign)
        self.tables = t
        i32 = lambda a: wp.array(np.asarray(a, dtype=np.int32), dtype=wp.int32, device=dev)  # noqa: E731
        sc = lambda a: wp.array(np.asarray(a, dtype=np.float64), dtype=s, device=dev)  # noqa: E731
        self.col_ptr, self.col_idx, self.col_w = i32(t["col_ptr"]), i32(t["col_idx"]), sc(t["col_w"])
        self.normal = wp.array(np.ascontiguousarray(columns.normal), dtype=vec, device=dev)
        if skip is not None:  # columns another form holds (their wall values stay 0: no correction)
            t["v_cols"], t["p_cols"] = t["v_cols"][~skip[t["v_cols"]]], t["p_cols"][~skip[t["p_cols"]]]
        self.v_cols, self.p_cols = i32(t["v_cols"]), i32(t["p_cols"])
        self.row_i, self.row_ptr, self.row_col, self.row_e = (i32(t["row_i"]), i32(t["row_ptr"]), i32(t["row_col"]),
                                                              sc(t["row_e"]))
        self.urow_i, self.urow_ptr, self.urow_col = i32(t["urow_i"]), i32(t["urow_ptr"]), i32(t["urow_col"])
        self.urow_f = wp.array(np.ascontiguousarray(t["urow_f"]), dtype=vec, device=dev)
        self.zrc = sc(columns.impedance * self.rho0 * self.c0)
        self.mu = sc(t["mu"])
        self.v = wp.zeros(columns.n_columns, dtype=s, device=dev)
        self.p = wp.zeros(columns.n_columns, dtype=s, device=dev)
        # the columns' previous wall values: q^{n-1} (rigid) and v^{n-1/2} (release), set at the start
        self.q_prev = wp.zeros(columns.n_columns, dtype=s, device=dev)
        self.v_prev = wp.zeros(columns.n_columns, dtype=s, device=dev)
        self.opening = True
        self.factor = None
        self.kernels = make_kernels(state.dim, s)

    def set_time_step(self, dt: float) -> None:
        """factor_c = c0^2 / (2 Z_c ρ0 c0 - c0^2 m_c) with m_c = dt Σ_i C_ci Σ_c' e_ic' (<= 0)."""
        c0, rho0 = self.c0, self.rho0
        m = dt * self.tables["m_per_dt"]  # <= 0
        f = c0 * c0 / (self.columns.impedance * rho0 * c0 - TIME_WEIGHTS[0] * c0 * c0 * m)
        self.factor = wp.array(f, dtype=self.state.scalar, device=self.state.device)

    def after_drift(self, src: int, dst: int, dt: float) -> None:
        """The moving rigid mirrors: their columns' v^{n+1/2} from δρ^n (buffer ``src``) and the drift's
        δρ^{n+1} (``dst``), then the correction of the fluid particles next to them."""
        if not self.v_cols.shape[0]:
            return
        st, k, s = self.state, self.kernels, self.state.scalar
        wp.launch(k["wall_velocity"], self.v_cols.shape[0],
                  inputs=[self.v_cols, self.col_ptr, self.col_idx, self.col_w, self.factor,
                          *[s(a) for a in TIME_WEIGHTS], st.drho[src], st.drho[dst]], outputs=[self.q_prev, self.v],
                  device=st.device)
        wp.launch(k["wall_correct"], self.row_i.shape[0],
                  inputs=[self.row_i, self.row_ptr, self.row_col, self.row_e, self.v, s(dt), s(self.rho0),
                          s(self.c0), int(self.linear)],
                  outputs=[st.drho[dst], st.inv_rho[dst], st.pr], device=st.device)

    def start(self, drho0: np.ndarray) -> None:
        """t = 0: q^{-1} = q^0, the columns' δρ of the start (the release mirrors' v^{-1/2} is set by the
        opening half-kick)."""
        t = self.tables
        q0 = np.zeros(self.columns.n_columns)
        if t["col_w"].size:
            q0 = np.add.reduceat(t["col_w"] * np.asarray(drho0, dtype=np.float64)[t["col_idx"]], t["col_ptr"][:-1])
        self.q_prev.assign(wp.array(q0, dtype=self.state.scalar, device=self.state.device))

    def after_kick(self, kick: float, opening: bool = False) -> None:
        """The release mirrors: their columns' wall pressure over the kick of length ``kick`` (s) from u before and
        after it, then the correction of the fluid particles' u and du/dt next to them."""
        if not self.p_cols.shape[0]:
            return
        st, k, s = self.state, self.kernels, self.state.scalar
        weights = TIME_WEIGHTS
        if opening:  # u^0 and u^{1/2}: the trapezoid (no earlier value)
            weights = (0.5, 0.5, 0.0)
        wp.launch(k["wall_pressure"], self.p_cols.shape[0],
                  inputs=[self.p_cols, self.col_ptr, self.col_idx, self.col_w, self.normal, self.zrc, self.mu,
                          s(kick), *[s(a) for a in weights], st.u, st.du_dt], outputs=[self.v_prev, self.p],
                  device=st.device)
        wp.launch(k["wall_kick"], self.urow_i.shape[0],
                  inputs=[self.urow_i, self.urow_ptr, self.urow_col, self.urow_f, self.p, s(kick)],
                  outputs=[st.u, st.du_dt], device=st.device)

    def named(self) -> dict:
        """What a checkpoint holds of this part: the columns' previous wall values q^{n-1} and v^{n-1/2}, which the
        next drift's and kick's wall values read (``impedance_q_prev``, ``impedance_v_prev``)."""
        return {"impedance_q_prev": self.q_prev, "impedance_v_prev": self.v_prev}

    def kernel_list(self) -> list:
        return list(self.kernels.values())

    def device_arrays(self) -> list:
        return [self.col_ptr, self.col_idx, self.col_w, self.normal, self.v_cols, self.p_cols, self.row_i,
                self.row_ptr, self.row_col, self.row_e, self.urow_i, self.urow_ptr, self.urow_col, self.urow_f,
                self.zrc, self.mu, self.v, self.p, self.q_prev, self.v_prev]

    def wall_values(self) -> tuple:
        """(v (C,) m/s, p (C,) Pa): the columns' last wall velocity (moving rigid mirrors; > 0 outward) and wall
        pressure (release mirrors)."""
        return self.v.numpy().astype(np.float64), self.p.numpy().astype(np.float64)
