"""A plain-NumPy, float64 SPH acoustics scheme in d = 1, 2, 3: the yardstick for the d-dimensional Warp solver.

Written from the equations alone: it shares no code with the Warp solver except
the host kernel functions :meth:`SmoothingKernel.w` and :meth:`SmoothingKernel.dw_dr`
(it imports neither ``equations``, ``neighbours``, ``solver`` nor ``reference``).

Particles i at x_i (N, d) with volumes V_i, masses m_j = rho0 V_j, fixed in space.
Pairs (i, j), i != j, |x_i - x_j| < support h (minimum image on periodic axes),
r_vec = x_i - x_j, and the pair weight

    w_ij = m_j grad_i W_ij = rho0 V_j dW/dr(|r_vec|) r_vec / |r_vec|          (kg/m^(d+2)),

or, with the kernel gradient correction ``correction="kgc"``, w_ij = L_i (that), where
L_i = M_i^{-1} and M_i[a, b] = Σ_j V_j (grad_i W_ij)_a (x_j - x_i)_b, so that
Σ_j V_j (f_j - f_i) L_i grad_i W_ij is exactly grad f for every linear f.

Rates with ρ_i = rho0 + δρ_i (``formulation="paper"``, eqs. (4)-(5) of the paper) or
ρ_i = rho0 (``"linear"``), pr_i = c0^2 δρ_i / ρ_i^2 (eq. (6): p = c0^2 δρ):

    eq. (4)  dδρ_i/dt = ρ_i Σ_j (1/ρ_j) (u_i - u_j)·w_ij
    eq. (5)  du_i/dt  = a_i(δρ) = -Σ_j (pr_i + pr_j) w_ij

Point sources (:class:`warp_acoustics.point_sources.PointSource`) add rho0 Q_s(t) times
a smoothing of the delta function to eq. (4): on the particles within the kernel's
support around x_s, wts_i = W(|x_i - x_s|, h_source) / Σ_k V_k W(|x_k - x_s|, h_source),
so that Σ_i V_i wts_i = 1 and the injected mass rate is exactly rho0 Q_s.

Density diffusion (δ-SPH, ``diffusion`` = delta > 0) adds to eq. (4), with x_ji = x_j - x_i,
r_ij = |x_ji| and the kernel's gradient ∇_i W_ij (uncorrected),

    D_i = delta h c0 Σ_j ψ_ij (x_ji · ∇_i W_ij) / r_ij^2 V_j
    ψ_ij = 2 (δρ_j - δρ_i)                                  (``diffusion_form="molteni"``)
    ψ_ij = 2 (δρ_j - δρ_i) - (G_i + G_j) · x_ji             (``"antuono"``)
    G_i = M_i^{-1} Σ_j V_j (δρ_j - δρ_i) ∇_i W_ij            (M_i as for kgc, whatever ``correction``)

evaluated on δρ^n.

Leapfrog, δρ at whole steps and u at half steps (the Warp solver's order):

    u^{1/2}    = u^0 + dt/2 a(δρ^0)
    δρ^{n+1}   = δρ^n + dt [(4)(δρ^n, u^{n+1/2}) + D(δρ^n)] + dt rho0 Σ_s Q_s(t^n + dt/2) wts_s
    u^{n+3/2}  = u^{n+1/2} + dt a(δρ^{n+1})
    output:  δρ^n, p = c0^2 δρ^n, u^n = u^{n+1/2} - dt/2 a(δρ^n)

Sums over pairs are ``np.bincount`` over the pair list built once.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from .errors import ConfigError
from .kernels import SmoothingKernel, get_kernel

CORRECTIONS = ("none", "kgc")
FORMULATIONS = ("paper", "linear")
DIFFUSION_FORMS = ("antuono", "molteni")


# ---- input checks ------------------------------------------------------------------------------

def _positions(x) -> np.ndarray:
    try:
        x = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError("x", "must be an (N, d) array of finite positions in m, d = 1, 2 or 3") from None
    if x.ndim == 1:
        x = x[:, None]
    if x.ndim != 2 or not 1 <= x.shape[1] <= 3 or x.shape[0] < 1 or not np.all(np.isfinite(x)):
        raise ConfigError("x", f"must be an (N, d) array of finite positions in m, d = 1, 2 or 3; got shape {x.shape}")
    return x


def _periods(box, d: int) -> np.ndarray:
    """(d,) periods, np.inf on open axes (box None, or entries np.inf or 0)."""
    if box is None:
        return np.full(d, np.inf)
    try:
        b = np.asarray(box, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        b = np.array([np.nan])
    if b.size != d or np.any(np.isnan(b)) or np.any(b < 0.0):
        raise ConfigError("box", f"must be {d} periods > 0 m (np.inf or 0 for an open axis), got {box!r}")
    return np.where(b == 0.0, np.inf, b)


def _positive(name, value) -> float:
    try:
        if isinstance(value, (str, bytes, bool, np.bool_)):
            raise TypeError
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"must be a finite number > 0, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ConfigError(name, f"must be a finite number > 0, got {value!r}")
    return v


def _kernel(kernel) -> SmoothingKernel:
    return kernel if isinstance(kernel, SmoothingKernel) else get_kernel(kernel)


def _volumes(volume, n: int) -> np.ndarray:
    try:
        v = np.broadcast_to(np.asarray(volume, dtype=np.float64), (n,)).copy()
    except (TypeError, ValueError):
        raise ConfigError("volume", f"must be one finite volume > 0 or N = {n} of them (m^d)") from None
    if not np.all(np.isfinite(v)) or np.any(v <= 0.0):
        raise ConfigError("volume", "must be finite and > 0 (m^d)")
    return v


def _choice(name, value, allowed):
    if not isinstance(value, str) or value not in allowed:
        raise ConfigError(name, f"must be one of {', '.join(allowed)}; got {value!r}")
    return value


def _min_image(r: np.ndarray, period: np.ndarray) -> np.ndarray:
    """r_vec wrapped to the nearest image on the periodic axes (in place on a copy)."""
    r = r.copy()
    for a, length in enumerate(period):
        if np.isfinite(length):
            r[:, a] -= length * np.round(r[:, a] / length)
    return r


# ---- neighbours and weights ----------------------------------------------------------------------

def pairs(x, radius, box=None):
    """All ordered pairs i != j with |x_i - x_j| < ``radius`` (m), by a cell list.

    Args:
        x: (N, d) positions, m (an (N,) array is taken as 1D).
        radius: search radius, m.
        box: None (no periodic axis) or (d,) periods in m, np.inf or 0 for an open axis;
            a periodic axis must be at least 2 radius long (one image per pair).

    Returns:
        (i, j, r_vec): int64 arrays sorted by i then j, and r_vec = x_i - x_j (minimum
        image on periodic axes), float64 (nnz, d).
    """
    x = _positions(x)
    radius = _positive("radius", radius)
    n, d = x.shape
    period = _periods(box, d)
    if np.any(np.isfinite(period) & (period < 2.0 * radius)):
        raise ConfigError("box", f"periodic lengths must be at least twice the search radius ({2 * radius:g} m), "
                          f"got {box!r}")
    cells = np.empty((n, d), dtype=np.int64)
    n_cells = np.empty(d, dtype=np.int64)
    for a in range(d):
        if np.isfinite(period[a]):
            n_cells[a] = max(1, int(period[a] // radius))
            size = period[a] / n_cells[a]
            cells[:, a] = np.floor(np.mod(x[:, a], period[a]) / size)
        else:
            lo = x[:, a].min()
            n_cells[a] = max(1, int((x[:, a].max() - lo) // radius) + 1)
            cells[:, a] = np.floor((x[:, a] - lo) / radius)
        cells[:, a] = np.clip(cells[:, a], 0, n_cells[a] - 1)
    strides = np.cumprod(np.concatenate([[1], n_cells[:-1]]))
    cell_id = cells @ strides
    order = np.argsort(cell_id, kind="stable")
    count = np.bincount(cell_id, minlength=int(np.prod(n_cells)))
    first = np.cumsum(count) - count
    offsets_per_axis = []
    for a in range(d):
        if np.isfinite(period[a]):
            offsets_per_axis.append(sorted({o % n_cells[a] for o in (-1, 0, 1)}))   # distinct cells only
        else:
            offsets_per_axis.append([-1, 0, 1])
    out_i, out_j, out_r = [], [], []
    for off in itertools.product(*offsets_per_axis):
        nb = cells + np.array(off)
        ok = np.ones(n, dtype=bool)
        for a in range(d):
            if np.isfinite(period[a]):
                nb[:, a] %= n_cells[a]
            else:
                ok &= (nb[:, a] >= 0) & (nb[:, a] < n_cells[a])
        ii = np.nonzero(ok)[0]
        nb_id = nb[ii] @ strides
        width = count[nb_id]
        a_idx = np.repeat(ii, width)
        start = np.repeat(np.cumsum(width) - width, width)
        jj = order[np.repeat(first[nb_id], width) + (np.arange(a_idx.size) - start)]
        keep = a_idx != jj
        a_idx, jj = a_idx[keep], jj[keep]
        r = _min_image(x[a_idx] - x[jj], period)
        near = np.sum(r * r, axis=1) < radius * radius
        out_i.append(a_idx[near])
        out_j.append(jj[near])
        out_r.append(r[near])
    i = np.concatenate(out_i)
    j = np.concatenate(out_j)
    r = np.concatenate(out_r)
    sort = np.lexsort((j, i))
    return i[sort], j[sort], r[sort]


def weights(x, volume, rho0, kernel, h, box=None, correction="none"):
    """Pair weights w_ij = m_j grad_i W_ij (or L_i times that with ``correction="kgc"``).

    Returns:
        (i, j, w): the pairs of :func:`pairs` at radius support h, and w (nnz, d) in kg/m^(d+2).
    """
    x = _positions(x)
    n, d = x.shape
    volume = _volumes(volume, n)
    rho0 = _positive("rho0", rho0)
    kern = _kernel(kernel)
    h = _positive("h", h)
    _choice("correction", correction, CORRECTIONS)
    i, j, rv = pairs(x, kern.radius(h), box)
    r = np.sqrt(np.sum(rv * rv, axis=1))
    if np.any(r == 0.0):
        k = int(np.nonzero(r == 0.0)[0][0])
        raise ConfigError("x", f"particles {i[k]} and {j[k]} coincide")
    grad = (kern.dw_dr(r, h, dim=d) / r)[:, None] * rv              # grad_i W_ij, 1/m^(d+1)
    w = rho0 * volume[j][:, None] * grad
    if correction == "kgc":
        m = np.zeros((n, d, d))
        for a in range(d):
            for b in range(d):
                m[:, a, b] = np.bincount(i, weights=volume[j] * grad[:, a] * (-rv[:, b]), minlength=n)
        det = np.linalg.det(m)
        scale = np.max(np.abs(m), axis=(1, 2)) ** d
        bad = ~(np.abs(det) > 1e-12 * scale)
        if np.any(bad):
            raise ConfigError("correction", f"kgc needs an invertible moment matrix on every particle; particle "
                              f"{int(np.nonzero(bad)[0][0])} has too few neighbours in support {kern.radius(h):g} m")
        inv = np.linalg.inv(m)
        w = np.einsum("pab,pb->pa", inv[i], w)
    return i, j, w


def source_weights(x, volume, sources, kernel, h_source, box=None):
    """Per source, the particles near it and the weights that spread its volume velocity over them.

    Returns:
        a list, one (idx, wts) per source: idx the particle indices with |x_i - x_s| <
        support h_source (minimum image on periodic axes), wts_i = W(|x_i - x_s|, h_source) /
        Σ_k V_k W(|x_k - x_s|, h_source) in 1/m^d, so that Σ_i V_i wts_i = 1.

    Take h_source a few spacings wide (the tests use 2 dx in 3D and 3 dx in 2D with h = 1.3 dx):
    a source as narrow as the lattice pumps grid-scale noise into its core, which the scheme
    does not carry away; a wide one filters the radiated field by the kernel's spectrum.
    """
    x = _positions(x)
    n, d = x.shape
    volume = _volumes(volume, n)
    kern = _kernel(kernel)
    h_source = _positive("h_source", h_source)
    period = _periods(box, d)
    out = []
    for s in sources:
        pos = np.asarray(getattr(s, "position", None), dtype=np.float64).reshape(-1)
        if pos.size != d:
            raise ConfigError("sources", f"positions must have {d} coordinates, got {getattr(s, 'position', s)!r}")
        r = np.sqrt(np.sum(_min_image(x - pos[None, :], period) ** 2, axis=1))
        idx = np.nonzero(r < kern.radius(h_source))[0]
        wk = kern.w(r[idx], h_source, dim=d)
        total = np.sum(volume[idx] * wk)
        if not total > 0.0:
            raise ConfigError("sources", f"no particle within {kern.radius(h_source):g} m of the source at "
                              f"{tuple(pos)}: it lies outside the particle set or h_source is too small")
        out.append((idx, wk / total))
    return out


# ---- time stepping ---------------------------------------------------------------------------------

def _initial(initial, n, d, c0):
    drho = np.zeros(n)
    u = np.zeros((n, d))
    if initial is None:
        return drho, u
    if isinstance(initial, dict):
        unknown = set(initial) - {"drho", "p", "u"}
        if unknown or ("drho" in initial and "p" in initial):
            raise ConfigError("initial", f"must have keys drho (or p) and u; got {sorted(initial)}")
        if "drho" in initial:
            drho = initial["drho"]
        elif "p" in initial:
            drho = np.asarray(initial["p"], dtype=np.float64) / c0**2
        u = initial.get("u", u)
    else:
        try:
            drho, u = initial
        except (TypeError, ValueError):
            raise ConfigError("initial", "must be a dict {drho or p, u} or a pair (drho, u)") from None
    try:
        drho = np.broadcast_to(np.asarray(drho, dtype=np.float64), (n,)).copy()
        u = np.asarray(u, dtype=np.float64)
        if d == 1 and u.shape == (n,):
            u = u[:, None]
        u = np.broadcast_to(u, (n, d)).copy()
    except (TypeError, ValueError):
        raise ConfigError("initial", f"drho must have shape ({n},) and u ({n}, {d})") from None
    if not (np.all(np.isfinite(drho)) and np.all(np.isfinite(u))):
        raise ConfigError("initial", "must be finite")
    return drho, u


def diffusion_operator(x, volume, c0, kernel, h, delta, form="antuono", box=None):
    """The density diffusion D(δρ) of the module doc as a function of δρ (N,) -> (N,) kg/(m^3 s)."""
    x = _positions(x)
    n, d = x.shape
    volume = _volumes(volume, n)
    kern = _kernel(kernel)
    _choice("diffusion_form", form, DIFFUSION_FORMS)
    i, j, rv = pairs(x, kern.radius(h), box)
    r = np.sqrt(np.sum(rv * rv, axis=1))
    grad = (kern.dw_dr(r, h, dim=d) / r)[:, None] * rv                # grad_i W_ij
    xji = -rv
    f = volume[j] * np.sum(xji * grad, axis=1) / r**2                 # (x_ji . grad W) / r^2 V_j
    nu = delta * h * c0
    m = np.zeros((n, d, d))
    for a in range(d):
        for b in range(d):
            m[:, a, b] = np.bincount(i, weights=volume[j] * grad[:, a] * xji[:, b], minlength=n)
    inv = np.linalg.inv(m) if form == "antuono" else None

    def apply(dr):
        psi = 2.0 * (dr[j] - dr[i])
        if inv is not None:
            raw = np.stack([np.bincount(i, weights=volume[j] * (dr[j] - dr[i]) * grad[:, a], minlength=n)
                            for a in range(d)], axis=-1)
            g = np.einsum("pab,pb->pa", inv, raw)
            psi = psi - np.sum((g[i] + g[j]) * xji, axis=1)
        return nu * np.bincount(i, weights=psi * f, minlength=n)

    return apply


def run(x, volume, rho0, c0, kernel, h, dt, n_steps, box=None, initial=None, sources=(), h_source=None,
        correction="none", formulation="paper", diffusion=0.0, diffusion_form="antuono"):
    """Advance the scheme of the module doc ``n_steps`` steps of ``dt`` (s) from t = 0.

    Args:
        x: (N, d) positions, m; volume: V_i (scalar or (N,)), m^d; rho0 kg/m^3; c0 m/s;
        kernel: name or SmoothingKernel; h: smoothing length, m.
        box: periods per axis (see :func:`pairs`).
        initial: None (rest), a dict with ``drho`` (kg/m^3) or ``p`` (Pa) and ``u`` ((N, d) m/s),
            or a pair (drho, u).
        sources: PointSource objects; h_source: their smoothing length, m (default h).
        correction: "none" or "kgc"; formulation: "paper" or "linear".
        diffusion: delta >= 0 (0: none); diffusion_form: "antuono" or "molteni".

    Returns:
        dict(drho=(N,) kg/m^3, p=(N,) Pa, u=(N, d) m/s, t=n_steps dt) at the last whole step.
    """
    x = _positions(x)
    n, d = x.shape
    volume = _volumes(volume, n)
    rho0 = _positive("rho0", rho0)
    c0 = _positive("c0", c0)
    dt = _positive("dt", dt)
    if isinstance(n_steps, (bool, np.bool_)) or not isinstance(n_steps, (int, np.integer)) or n_steps < 0:
        raise ConfigError("n_steps", f"must be an integer >= 0, got {n_steps!r}")
    _choice("formulation", formulation, FORMULATIONS)
    sources = list(sources)
    i, j, w = weights(x, volume, rho0, kernel, h, box, correction)
    try:
        diffusion = float(diffusion)
    except (TypeError, ValueError):
        diffusion = float("nan")
    if not (math.isfinite(diffusion) and diffusion >= 0.0):
        raise ConfigError("diffusion", f"must be a finite number >= 0, got {diffusion!r}")
    _choice("diffusion_form", diffusion_form, DIFFUSION_FORMS)
    diffuse = diffusion_operator(x, volume, c0, kernel, h, diffusion, diffusion_form, box) if diffusion > 0 else None
    src_w = source_weights(x, volume, sources, kernel, h if h_source is None else h_source, box) if sources else []
    drho, u = _initial(initial, n, d, c0)
    linear = formulation == "linear"

    def density(dr):
        return np.full(n, rho0) if linear else rho0 + dr

    w_axes = [np.ascontiguousarray(w[:, a]) for a in range(d)]     # one contiguous array per axis

    def acceleration(dr):
        rho = density(dr)
        pr = c0**2 * dr / rho**2
        s = pr[i] + pr[j]
        return np.stack([-np.bincount(i, weights=s * w_axes[a], minlength=n) for a in range(d)], axis=-1)

    def continuity(dr, vel):
        rho = density(dr)
        terms = np.zeros(i.size)
        for a in range(d):
            ua = np.ascontiguousarray(vel[:, a])
            terms += (ua[i] - ua[j]) * w_axes[a]
        return rho * np.bincount(i, weights=terms / rho[j], minlength=n)

    a = acceleration(drho)
    u = u + 0.5 * dt * a
    for step in range(int(n_steps)):
        t_mid = step * dt + 0.5 * dt
        rate = continuity(drho, u)
        if diffuse is not None:
            rate = rate + diffuse(drho)
        drho = drho + dt * rate
        for src, (idx, wts) in zip(sources, src_w):
            drho[idx] += dt * rho0 * float(src.q(t_mid)) * wts
        a = acceleration(drho)
        u = u + dt * a
    u_out = u - 0.5 * dt * a
    return dict(drho=drho, p=c0**2 * drho, u=u_out, t=int(n_steps) * dt)
