"""Order 4 across an interface between two media: the image extension of the fitted derivative.

At a plane x_0 = x_I between media of impedances Z_1 = ρ_1 c and Z_2 = ρ_2 c (one sound speed c),
every solution of linear acoustics is, by the method of images, on side 1 the incident field P
plus R times its mirror image and on side 2 T times P (R = (Z_2 - Z_1)/(Z_1 + Z_2), T = 1 + R,
whatever the angle: with c_2 = c_1 Snell's law keeps the angle). So the field on side i continues
smoothly across the plane — the continuation the fourth-order fit of physics/high_order.py needs
— and at a point x_j of the other side its value is a combination of the field there and at the
mirror point M x_j (M: the reflection about the plane), with Z_i, Z_j the two sides' impedances:

    p_ext,i(x_j) = 2 Z_i/(Z_i + Z_j) p(x_j) + q_ij p(M x_j),
    u_ext,i(x_j) = 2 Z_j/(Z_i + Z_j) u(x_j) + q_ij M u(M x_j),     q_ij = (Z_j - Z_i)/(Z_i + Z_j)

(u: M flips its normal component). These are exact for every field that satisfies the interface
conditions (p and u_n continuous) and the wave equation on both sides, not only for polynomials:
so the derivative Σ_j g_ij (f_ext,i(x_j) - f_i) with the interior's fitted weights g_ij is the
one-medium derivative of the continuation, O(dx^4) up to the interface.

The riemann form (solver/step_kernels.py) already is this extension with the mirror value
approximated by the particle's own, p(M x_j) ≈ p_i and M u(M x_j) ≈ -u_i:
-(2/ρ_i) Σ_j g_ij p*_ij = -(1/ρ_i) Σ_j g_ij 2 Z_i/(Z_i + Z_j) (p_j - p_i) where Σ_{j≠i} g_ij = 0, and its
continuity likewise with 2 Z_j/(Z_i + Z_j): a first-order approximation of the mirror value, the
second-order interface error of docs/interface.md. The image correction adds the difference,
over the pairs (i, k = m(j)) of each cross-interface neighbour j and its mirror particle k:

    C_ik = q_ij g_ij                                      (m^(d-1) on equal volumes; (nnz, d)),
    dδρ_i/dt += -ρ0_i Σ_k C_ik · (M u_k + u_i),
    du_i/dt  += -(1/ρ0_i) Σ_k C_ik (p_k - p_i).

On a lattice with the interface half-way between two lattice planes normal to axis 0 the mirror
of a particle is a particle (or a wall's ghost), so the correction is exact pair weights folded
once, like the fit itself. One medium: no cross pair, nothing added. Where it does not hold it is
refused, naming ``order`` (:func:`check_media`, :func:`image_pairs`): several sound speeds (the
continuation then stretches the other side by c_j/c_i and its points leave the lattice), other
interface forms than riemann (their cross-pair factors are not the extension's), the paper's
nonlinear rates (the images are of the linear solution), an interface not a plane normal to x
or two interfaces within a support of each other.
"""

from __future__ import annotations

import numpy as np

from warp_acoustics.errors import ConfigError

#: the interface form whose cross-pair factors are the image extension's (step_kernels.INTERFACE_FORMS)
FORM = "riemann"


def check_media(config, form_name, rho0: np.ndarray, c0: np.ndarray) -> None:
    """ConfigError naming ``order`` where order 4 does not take these media (module docstring); nothing at
    order 2 or with one medium. ``rho0``, ``c0`` (N,): each particle's medium."""
    if config.order == 2 or form_name is None:
        return
    if np.unique(np.asarray(c0)).size > 1:
        raise ConfigError("order", "4 across an interface takes media of one sound speed: with c2 != c1 the image "
                          "continuation of the other side is stretched by c2/c1 and its points leave the lattice; "
                          "use order 2 with several sound speeds, or one medium")
    if form_name != FORM:
        raise ConfigError("order", f"4 with several media takes interface_form {FORM} only: its pair states are "
                          f"the image extension the interface correction completes (got {form_name}); or one medium")
    if config.formulation != "linear":
        raise ConfigError("order", "4 with several media takes formulation linear: the image extension across an "
                          "interface is that of the linear acoustic solution; or one medium")


def lattice_index(x: np.ndarray, dx: float, period: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """Integer lattice coordinates (M, d) of the points ``x`` (M, d) m (spacing ``dx``) from ``origin`` (d,) m,
    wrapped on periodic axes (``period`` (d,) m, 0 where open)."""
    k = np.rint((x - origin) / dx).astype(np.int64)
    if not np.allclose(k * dx, x - origin, rtol=0.0, atol=1e-6 * dx):
        raise ConfigError("order", "4 across an interface needs an exact lattice (particles at integer multiples of "
                          "dx): the mirror of a particle must be a particle")
    for a, per in enumerate(period):
        if per > 0.0:
            k[:, a] = np.mod(k[:, a], int(round(per / dx)))
    return k


def image_pairs(x_all: np.ndarray, dx: float, period: np.ndarray, z_all: np.ndarray, n_real: int,
                rows: np.ndarray, cols: np.ndarray, g: np.ndarray):
    """The image correction's pairs: (rows (P,), cols (P,), C (P, d)) sorted by row, C_ik = q_ij g_ij summed over
    the cross-interface neighbours j whose mirror is k (module docstring).

    ``x_all`` (M, d) m and ``z_all`` (M,) kg/(m^2 s): every point the structure's columns index (particles, then
    the walls' ghosts), their impedances; ``rows``, ``cols`` (Q,), ``g`` (Q, d) 1/m: the fitted pair weights of
    the real particles' rows (j != i). ConfigError naming ``order`` where an interface is not a plane normal to
    axis 0 between lattice planes, or a cross pair spans two interfaces, or a mirror is missing.
    """
    d = x_all.shape[1]
    k = lattice_index(x_all, dx, period, x_all[:n_real].min(axis=0))
    n0 = int(round(period[0] / dx)) if period[0] > 0.0 else 0
    columns, inverse = np.unique(k[:, 0], return_inverse=True)
    z_col = np.full(columns.size, np.nan)
    z_col[inverse] = z_all
    if not np.all(z_all == z_col[inverse]):
        raise ConfigError("order", "4 across an interface takes planes normal to x: the image extension mirrors "
                          "about a plane, and here a lattice plane x = const holds two media")
    z_of = dict(zip(columns.tolist(), z_col.tolist()))
    lookup = {tuple(v): n for n, v in enumerate(k.tolist())}
    cross = z_all[rows] != z_all[cols]
    out_r, out_c, out_w = [], [], []
    for i, j, w in zip(rows[cross], cols[cross], g[cross]):
        ki, kj = k[i], k[j]
        step = int(np.sign(_wrap(kj[0] - ki[0], n0)))
        if step == 0:
            raise ConfigError("order", "4 across an interface takes planes normal to x (a cross pair at one x)")
        span = abs(_wrap(kj[0] - ki[0], n0))
        path = [_wrap(ki[0] + step * t, n0, absolute=True) for t in range(span + 1)]
        zs = [z_of.get(c) for c in path]
        first = next(t for t in range(span + 1) if zs[t] != z_all[i])  # the first column of j's medium
        if any(zv != z_all[j] for zv in zs[first:]):
            raise ConfigError("order", "4 across an interface needs interfaces more than a kernel support apart: "
                              "a pair crosses two, and the image of one is not a particle of the other medium")
        last = ki[0] + step * (first - 1)  # the last column of i's medium; the plane lies half a spacing beyond
        beyond = span - first  # j's columns beyond the first of its medium
        m0 = last - step * beyond  # j's column mirrored about the plane
        own = [z_of.get(_wrap(last - step * t, n0, absolute=True)) for t in range(beyond + 1)]
        mirror = kj.copy()
        mirror[0] = _wrap(m0, n0, absolute=True)
        kk = lookup.get(tuple(mirror.tolist()))
        if kk is None:
            raise ConfigError("order", "4 across an interface needs the mirror of each neighbour across it on the "
                              "lattice of its own side: an interface within a support of an open end")
        if z_all[kk] != z_all[i] or any(zv != z_all[i] for zv in own):
            raise ConfigError("order", "4 across an interface needs interfaces more than two kernel supports apart: "
                              "the mirror of a neighbour across one lies beyond another")
        q = (z_all[j] - z_all[i]) / (z_all[i] + z_all[j])
        out_r.append(i)
        out_c.append(kk)
        out_w.append(q * w)
    if not out_r:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros((0, d))
    r, c, w = np.array(out_r), np.array(out_c), np.array(out_w).reshape(-1, d)
    key = r * (x_all.shape[0] + 1) + c  # merge repeated (i, k) pairs, sort by row then column
    uniq, inv = np.unique(key, return_inverse=True)
    wsum = np.zeros((uniq.size, d))
    np.add.at(wsum, inv, w)
    return uniq // (x_all.shape[0] + 1), uniq % (x_all.shape[0] + 1), wsum


def _wrap(v: int, n: int, absolute: bool = False) -> int:
    """A lattice difference (or, ``absolute``, a coordinate) on an axis of ``n`` columns (0: open)."""
    if n == 0:
        return int(v)
    if absolute:
        return int(v % n)
    v = int(v % n)
    return v - n if v > n // 2 else v
