"""Impedance walls on the device: a rigid mirror wall that moves with u·n = p_w / (Z ρ0 c0).

A plane :class:`warp_acoustics.model.boundaries.Wall` of kind ``"impedance"`` (specific normal impedance Z,
units of ρ0 c0) gets the ghosts of a rigid wall (solver/boundary_kernels.py: δρ_g = δρ_m, normal u flipped) and
in addition moves with the normal velocity v_w = p_w / (Z ρ0 c0) of the locally reacting wall: the ghost's normal
velocity is that of a mirror moving with the wall, u_g,n = 2 v_w - u_m,n. The ghosts keep the rigid copy of u;
the wall's part 2 v_w n enters the one place it acts, the drift of the fluid particles that see the ghosts
(eq. (4) is linear in the ghosts' velocity):

    δρ_i^{n+1} = δρ_i^{n+1,rigid} + dt Σ_c e_ic v_c^{n+1/2},   e_ic = -2 Σ_{g in c} n·w_ig,

with w_ig the stored pair weight (ρ0 V_g ∇_i W_ig, the gradient correction folded in) and n the wall's
outward normal. The wall is divided into columns c, the ghosts with one tangential position (one column in
1D). Each column's wall pressure is the average that its ghosts see, p_w,c = c0^2 Σ_i C_ci δρ_i with
C_ci ∝ Σ_{g in c} n·w_ig >= 0 (Σ_i C_ci = 1). Time-centred (trapezoidal) wall velocity:

    v_c^{n+1/2} = (p_w,c^n + p_w,c^{n+1}) / (2 Z ρ0 c0).

p_w^{n+1} depends on v^{n+1/2} through the correction; with the column coupling lumped (m_c = Σ_i C_ci Σ_c' e_ic'
dt, exact where v is uniform along the wall) it is solved per column:

    v_c = c0^2 Σ_i C_ci (δρ_i^n + δρ_i^{n+1,rigid}) / (2 Z ρ0 c0 - c0^2 m_c),   m_c <= 0.

Why this form: the leapfrog's plane wave has u^{n+1/2} = (p^n + p^{n+1}) / (2 ρ0 c0 cos(ω dt/2)), so the same
average at the wall gives R = (Z - 1)/(Z + 1) with no time-step error in the ratio, and the implicit solve keeps
it stable for every Z > 0 (the explicit, extrapolated v_w diverged below Z = 1 in a trial). With the rates'
weights, the wall's work per step is -(2/Z) Σ_c (Σ C p)^2 / ... <= 0: it only takes energy out.
Ghosts of ghosts (edges and corners) keep the rigid copy. One medium only; the linearised influence
(ρ_i/ρ_g = 1) is used with the paper's rates too.

Arrays (device): ``col_ptr`` (C + 1,), ``col_idx`` (nnz_C,) fluid indices, ``col_w`` (nnz_C,) C_ci; ``factor``
(C,) c0^2 / (2 Z ρ0 c0 - c0^2 m_c) (m^3 kg^-1 m s^-1 ... i.e. v per δρ); ``row_i`` (R,) the fluid particles
corrected, ``row_ptr`` (R + 1,), ``row_col`` (nnz_R,) columns, ``row_e`` (nnz_R,) e_ic (kg/m^3 per m/s per s);
``v`` (C,) the columns' v^{n+1/2}, m/s.
"""

from __future__ import annotations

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
    """

    dim: int
    ghost_column: Any = None
    impedance: Any = None
    normal: Any = None
    wall: Any = None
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
                    self._info.append((k, wall.impedance, n))
                cols[e] = self._keys[key]
        self._cols.append(cols)

    def finish(self, n_fluid: int) -> "WallColumns":
        self.ghost_column = np.concatenate(self._cols) if self._cols else np.zeros(0, dtype=np.int64)
        self.wall = np.array([i[0] for i in self._info], dtype=np.int64)
        self.impedance = np.array([i[1] for i in self._info], dtype=np.float64)
        self.normal = np.array([i[2] for i in self._info], dtype=np.float64).reshape(-1, self.dim)
        self._cols, self._keys, self._info = [], {}, []
        return self

    def reordered(self, order: np.ndarray) -> "WallColumns":
        """The same columns with the ghosts renumbered (ghost e of the result is ghost ``order[e]``)."""
        return replace(self, ghost_column=self.ghost_column[np.asarray(order, dtype=np.int64)])

    @property
    def n_columns(self) -> int:
        return int(self.impedance.size)


def wall_tables(columns: WallColumns, offsets: np.ndarray, nbr: np.ndarray, w: np.ndarray, n_real: int) -> dict:
    """The host tables of the correction from the structure's rows (``offsets`` (N_rows + 1,), ``nbr``, ``w``
    (P, d) as structures' host_lists): C_ci (normalised per column), e_ic / dt = -2 Σ n·w_ig, and the lumped
    coupling m_c / dt = Σ_i C_ci Σ_c' e_ic' / dt (module doc)."""
    d = columns.dim
    w = np.asarray(w, dtype=np.float64).reshape(-1, d)
    rows = np.repeat(np.arange(offsets.size - 1), np.diff(offsets))
    j = np.asarray(nbr, dtype=np.int64)
    sel = (rows < n_real) & (j >= n_real)
    rows, j, w = rows[sel], j[sel], w[sel]
    col = columns.ghost_column[j - n_real]
    keep = col >= 0
    rows, col, w = rows[keep], col[keep], w[keep]
    nw = np.einsum("pd,pd->p", w, columns.normal[col])  # n·w_ig > 0 for a ghost beyond the wall
    nc = columns.n_columns
    # C: per column, over fluid rows
    key = col * (n_real + 1) + rows
    uniq, inv = np.unique(key, return_inverse=True)
    cw = np.bincount(inv, weights=nw)
    c_col, c_row = uniq // (n_real + 1), uniq % (n_real + 1)
    total = np.bincount(c_col, weights=cw, minlength=nc)
    if np.any(total <= 0.0):
        raise ValueError("an impedance wall's column sees no fluid particle")
    cw = cw / total[c_col]
    # e: per fluid row, over columns
    e = -2.0 * np.bincount(inv, weights=nw)  # the same (column, row) pairs
    order = np.lexsort((c_col, c_row))
    r_row, r_col, r_e = c_row[order], c_col[order], e[order]
    row_i, row_start = np.unique(r_row, return_index=True)
    row_ptr = np.concatenate([row_start, [r_row.size]])
    e_sum = np.zeros(n_real)
    np.add.at(e_sum, r_row, r_e)
    m_per_dt = np.bincount(c_col, weights=cw * e_sum[c_row], minlength=nc)
    col_ptr = np.concatenate([[0], np.cumsum(np.bincount(c_col, minlength=nc))])
    return dict(col_ptr=col_ptr, col_idx=c_row, col_w=cw, row_i=row_i, row_ptr=row_ptr, row_col=r_col, row_e=r_e,
                m_per_dt=m_per_dt)


@wp.func
def column_sum(ptr: wp.array(dtype=wp.int32), idx: wp.array(dtype=wp.int32), weight: wp.array(dtype=Any),
               a: wp.array(dtype=Any), b: wp.array(dtype=Any), c: int, zero: Any):
    """Σ_k C_ck (a_k + b_k) over column c's fluid particles k: the column's δρ^n + δρ^{n+1,rigid} seen by its
    ghosts (times c0^2: twice the wall pressure averaged over the step)."""
    acc = zero
    for k in range(ptr[c], ptr[c + 1]):
        i = idx[k]
        acc += weight[k] * (a[i] + b[i])
    return acc


@wp.func
def wall_push(ptr: wp.array(dtype=wp.int32), col: wp.array(dtype=wp.int32), e: wp.array(dtype=Any),
              v: wp.array(dtype=Any), r: int, zero: Any):
    """Σ_c e_ic v_c over row r's columns: the rate of δρ_i the walls' motion adds (kg/m^3/s)."""
    acc = zero
    for k in range(ptr[r], ptr[r + 1]):
        acc += e[k] * v[col[k]]
    return acc


_KERNELS = {}


def make_kernels(scalar) -> dict:
    """(wall_velocity, wall_correct) for ``scalar``, cached."""
    if scalar in _KERNELS:
        return _KERNELS[scalar]
    s = scalar

    @wp.kernel(module="unique")
    def wall_velocity(ptr: wp.array(dtype=wp.int32), idx: wp.array(dtype=wp.int32), weight: wp.array(dtype=s),
                      factor: wp.array(dtype=s), drho_old: wp.array(dtype=s), drho_new: wp.array(dtype=s),
                      v: wp.array(dtype=s)):
        """v_c^{n+1/2} = factor_c Σ_k C_ck (δρ_k^n + δρ_k^{n+1,rigid}) (module doc), m/s."""
        c = wp.tid()
        v[c] = factor[c] * column_sum(ptr, idx, weight, drho_old, drho_new, c, s(0.0))

    @wp.kernel(module="unique")
    def wall_correct(row_i: wp.array(dtype=wp.int32), ptr: wp.array(dtype=wp.int32), col: wp.array(dtype=wp.int32),
                     e: wp.array(dtype=s), v: wp.array(dtype=s), dt: s, rho0: s, c0: s, linear: int,
                     drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
        """δρ_i^{n+1} = δρ_i^{n+1,rigid} + dt Σ_c e_ic v_c, stored with 1/ρ_i and p_i/ρ_i^2."""
        r = wp.tid()
        i = row_i[r]
        store_density(i, drho[i] + dt * wall_push(ptr, col, e, v, r, s(0.0)), rho0, c0, linear, drho, inv_rho, pr)

    _KERNELS[s] = dict(wall_velocity=wall_velocity, wall_correct=wall_correct)
    return _KERNELS[s]


class ImpedanceStep:
    """The impedance walls' correction after each drift, on the device (module doc).

    Args:
        columns: the host's :class:`WallColumns`.   structure: the run's neighbour structure (its host_lists).
        n_real: N.   state: the run's StateArrays.   medium: the one medium (ρ0, c0).   linear: the linearised rates.
    """

    def __init__(self, columns: WallColumns, structure, n_real: int, state, medium, linear: bool):
        s, dev = state.scalar, state.device
        self.state, self.linear = state, bool(linear)
        self.rho0, self.c0 = float(medium.rho0), float(medium.c0)
        self.columns = columns
        t = wall_tables(columns, *structure.host_lists(), int(n_real))
        self.tables = t
        i32 = lambda a: wp.array(np.asarray(a, dtype=np.int32), dtype=wp.int32, device=dev)  # noqa: E731
        sc = lambda a: wp.array(np.asarray(a, dtype=np.float64), dtype=s, device=dev)  # noqa: E731
        self.col_ptr, self.col_idx, self.col_w = i32(t["col_ptr"]), i32(t["col_idx"]), sc(t["col_w"])
        self.row_i, self.row_ptr, self.row_col, self.row_e = (i32(t["row_i"]), i32(t["row_ptr"]), i32(t["row_col"]),
                                                              sc(t["row_e"]))
        self.v = wp.zeros(columns.n_columns, dtype=s, device=dev)
        self.factor = None
        self.kernels = make_kernels(s)

    def set_time_step(self, dt: float) -> None:
        """factor_c = c0^2 / (2 Z_c ρ0 c0 - c0^2 m_c) with m_c = dt Σ_i C_ci Σ_c' e_ic' (<= 0)."""
        c0, rho0 = self.c0, self.rho0
        m = dt * self.tables["m_per_dt"]  # <= 0
        f = c0 * c0 / (2.0 * self.columns.impedance * rho0 * c0 - c0 * c0 * m)
        self.factor = wp.array(f, dtype=self.state.scalar, device=self.state.device)

    def after_drift(self, src: int, dst: int, dt: float) -> None:
        """The columns' v^{n+1/2} from δρ^n (buffer ``src``) and the rigid drift's δρ^{n+1} (``dst``), then
        the correction of the fluid particles next to the walls."""
        st, k, s = self.state, self.kernels, self.state.scalar
        wp.launch(k["wall_velocity"], self.columns.n_columns,
                  inputs=[self.col_ptr, self.col_idx, self.col_w, self.factor, st.drho[src], st.drho[dst]],
                  outputs=[self.v], device=st.device)
        wp.launch(k["wall_correct"], self.row_i.shape[0],
                  inputs=[self.row_i, self.row_ptr, self.row_col, self.row_e, self.v, s(dt), s(self.rho0),
                          s(self.c0), int(self.linear)],
                  outputs=[st.drho[dst], st.inv_rho[dst], st.pr], device=st.device)

    def kernel_list(self) -> list:
        return list(self.kernels.values())

    def device_arrays(self) -> list:
        return [self.col_ptr, self.col_idx, self.col_w, self.row_i, self.row_ptr, self.row_col, self.row_e, self.v]

    def wall_velocity(self) -> np.ndarray:
        """The columns' v^{n+1/2} of the last drift (C,), m/s (> 0: the wall moves outward)."""
        return self.v.numpy().astype(np.float64)
