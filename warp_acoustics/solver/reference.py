"""A plain-NumPy, float64 SPH acoustics scheme in d = 1, 2, 3: the yardstick for the Warp solvers.

Written from the equations alone: it shares no code with the Warp solvers for the search,
the kernel gradient, the rates, the zones or the time loop (it imports neither ``warp``,
``equations*``, ``structures``, ``boundaries``, ``zone_kernels`` nor a solver). It uses only the
host kernel functions :meth:`SmoothingKernel.w` and :meth:`SmoothingKernel.dw_dr`, and the
waves :meth:`SourceZone.pressure` / :meth:`SourceZone.velocity` and ``PointSource.q`` of the
sources it is given. Agreement with a Warp solver to round-off therefore checks its kernels.

Particles i at x_i (N, d) with volumes V_i, masses m_j = rho0 V_j, fixed in space.
Pairs (i, j), i != j, |x_i - x_j| < support h (minimum image on periodic axes; in 1D the
test is |x_i - x_j| < support h exactly), r_vec = x_i - x_j, and the pair weight

    w_ij = m_j grad_i W_ij = rho0 V_j dW/dr(|r_vec|) r_vec / |r_vec|          (kg/m^(d+2)),

or, with the kernel gradient correction ``correction="kgc"``, w_ij = L_i (that), where
L_i = M_i^{-1} and M_i[a, b] = Σ_j V_j (grad_i W_ij)_a (x_j - x_i)_b over all neighbours of i
(zone particles too), so that Σ_j V_j (f_j - f_i) L_i grad_i W_ij is exactly grad f for every
linear f (in 1D L_i = 1 / Σ_j V_j (x_j - x_i) dW_ij/dx_i).

Rates with ρ_i = rho0 + δρ_i (``formulation="paper"``, eqs. (4)-(5) of the paper) or
ρ_i = rho0 (``"linear"``), pr_i = c0^2 δρ_i / ρ_i^2 (eq. (6): p = c0^2 δρ):

    eq. (4)  dδρ_i/dt = ρ_i Σ_j (1/ρ_j) (u_i - u_j)·w_ij
    eq. (5)  du_i/dt  = a_i(δρ) = -Σ_j (pr_i + pr_j) w_ij

Point sources (:class:`warp_acoustics.model.point_sources.PointSource`) add rho0 Q_s(t) times
a smoothing of the delta function to eq. (4): on the particles within the kernel's
support around x_s, wts_i = W(|x_i - x_s|, h_source) / Σ_k V_k W(|x_k - x_s|, h_source),
so that Σ_i V_i wts_i = 1 and the injected mass rate is exactly rho0 Q_s.

Density diffusion (δ-SPH, ``diffusion`` = delta > 0) adds to eq. (4), with x_ji = x_j - x_i,
r_ij = |x_ji| and the kernel's gradient ∇_i W_ij (uncorrected),

    D_i = delta h c0 Σ_j ψ_ij (x_ji · ∇_i W_ij) / r_ij^2 V_j
    ψ_ij = 2 (δρ_j - δρ_i)                                  (``diffusion_form="molteni"``)
    ψ_ij = 2 (δρ_j - δρ_i) - (G_i + G_j) · x_ji             (``"antuono"``)
    G_i = M_i^{-1} Σ_j V_j (δρ_j - δρ_i) ∇_i W_ij            (M_i as for kgc, whatever ``correction``)

evaluated on δρ^n, over every particle's neighbours.

Plane-wave source zones (:class:`warp_acoustics.model.sources.SourceZone`, in any d): the
particles with zone.contains(x[axis]) carry the wave p_z(x_a, t), δρ_z = p_z / c0^2,
u_z = u_zone(x_a, t) e_axis. A plain SourceZone is *driven*: its particles are not evolved;
δρ = δρ_z(t^{n+1}) after each drift, u = u_z(t^n + dt/2) after each kick (the opening
half-kick too), u_z(t^n) at output. A *transparent* zone (an object with ``zone`` and
``profile``, e.g. ``zone_kernels.TransparentZone``) evolves its particles with the equations
and relaxes each state s (δρ, u) towards its wave s_z over each update of length τ
(τ = dt for the drift and the kicks, dt/2 for the opening half-kick):

    s_new = s_z(t_new) + e^{-σ τ} (s_old - s_z(t_new - τ)) + e^{-σ τ/2} (τ rate - (s_z(t_new) - s_z(t_new - τ)))

with σ = Σ_(m, S) (m + 1) S c0 / W (ξ / W)^m over the profile's (order, strength) terms,
ξ = -dir (x_a - x_ref) the depth into the zone of width W; its particles within one kernel
support of the zone's outer end stay driven. Zone particles start on the wave at t = 0.

Leapfrog, δρ at whole steps and u at half steps (the Warp solvers' order):

    u^{1/2}    = u^0 + dt/2 a(δρ^0)
    δρ^{n+1}   = δρ^n + dt [(4)(δρ^n, u^{n+1/2}) + D(δρ^n)] + dt rho0 Σ_s Q_s(t^n + dt/2) wts_s
    u^{n+3/2}  = u^{n+1/2} + dt a(δρ^{n+1})
    (the zones' updates after each drift and kick, as above)
    output:  δρ^n, p = c0^2 δρ^n, u^n = u^{n+1/2} - dt/2 a(δρ^n) (u_z(t^n) on driven particles)

Walls (:func:`wall_images`): the particles beyond a wall are cut away and every particle
within one kernel support of it gets a ghost at its mirror image (ghosts of ghosts where walls
meet), which after every drift and kick copies its partner's state with the wall's signs
(rigid: δρ even, normal u odd; release: δρ odd, tangential u odd) and, for Antuono's term,
its G mirrored like u; the ghosts are neighbours, their own rows are never evaluated.

Interpolated ghosts (``ghosts``, a :class:`warp_acoustics.model.filling.GhostWall`, for walls of
any shape): ghost particles at given positions whose states are linear combinations of the
fluid's, refreshed where the mirror ghosts are (after every drift and kick, and G for Antuono's
term): δρ_g = s_g Σ_j A_gj δρ_j, u_g = T_g Σ_j A_gj u_j, G_g = T_g Σ_j A_gj G_j (A a CSR over
the particles x, s_g and T_g the wall's sign and map). On a box filled on the lattice of its
mirror walls, with the mirror model, this is the mirror wall (A_g· one particle, weight 1).

Interpolated ghosts make the semi-discrete operator non-normal, and some of its eigenvalues grow
(benchmarks/disc_modes_reference.py measures the rates). ``ghost_coupling="adjoint"`` (linear
rates only) keeps the ghosts' pressure in eq. (5) as above and replaces their velocity in eq. (4)
by the adjoint of that coupling, so that the pairs (fluid, ghost) exchange no energy that the
pairs (ghost, fluid) do not return: in eq. (4) of fluid particle i the ghost pairs keep u_i·w_ig
and, in place of -Σ_g u_g·w_ig,

    + (1 / V_i) Σ_g A_gi s_g Σ_k V_k w_kg · u_k          (k: the fluid neighbours of ghost g)

which is the mirror wall's term where A is a mirror (each ghost one partner, no particle on the
wall: a particle on the wall is its own image, which this form does not see).

Sums over pairs are ``np.bincount`` over the pair list built once, so one step costs a few
vectorised passes over the pairs.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.physics.kernels import SmoothingKernel, get_kernel
from warp_acoustics.model.sources import SourceZone
from warp_acoustics.validation import non_negative, periods, positive

CORRECTIONS = ("none", "kgc")
FORMULATIONS = ("paper", "linear")
DIFFUSION_FORMS = ("antuono", "molteni")
GHOST_COUPLINGS = ("interpolated", "adjoint")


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

    The distance is sqrt(Σ_a r_a^2) in float64 (in 1D exactly |x_i - x_j|).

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
    radius = positive("radius", radius)
    n, d = x.shape
    period = periods(box, d)
    if np.any(np.isfinite(period) & (period < 2.0 * radius)):
        raise ConfigError("box", f"periodic lengths must be at least twice the search radius ({2 * radius:g} m), "
                          f"got {box!r}")
    # cells a little wider than the radius, so that round-off in the cell index cannot put a pair
    # at a distance just below the radius two cells apart
    cell = radius * (1.0 + 1e-6)
    cells = np.empty((n, d), dtype=np.int64)
    n_cells = np.empty(d, dtype=np.int64)
    for a in range(d):
        if np.isfinite(period[a]):
            n_cells[a] = max(1, int(period[a] // cell))
            size = period[a] / n_cells[a]
            cells[:, a] = np.floor(np.mod(x[:, a], period[a]) / size)
        else:
            lo = x[:, a].min()
            n_cells[a] = max(1, int((x[:, a].max() - lo) // cell) + 1)
            cells[:, a] = np.floor((x[:, a] - lo) / cell)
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
        near = np.sqrt(np.sum(r * r, axis=1)) < radius
        out_i.append(a_idx[near])
        out_j.append(jj[near])
        out_r.append(r[near])
    i = np.concatenate(out_i)
    j = np.concatenate(out_j)
    r = np.concatenate(out_r)
    sort = np.lexsort((j, i))
    return i[sort], j[sort], r[sort]


def kernel_gradient(r_vec, kernel, h) -> np.ndarray:
    """grad_i W_ij = dW/dr(|r_vec|, h) r_vec / |r_vec| for each pair's r_vec = x_i - x_j (nnz, d), 1/m^(d+1)."""
    rv = np.asarray(r_vec, dtype=np.float64)
    rv = rv[:, None] if rv.ndim == 1 else rv
    kern = _kernel(kernel)
    r = np.sqrt(np.sum(rv * rv, axis=1))
    if np.any(r == 0.0):
        raise ConfigError("x", f"two particles coincide (pair {int(np.nonzero(r == 0.0)[0][0])} of the list)")
    return kern.dw_dr(r, positive("h", h), dim=rv.shape[1])[:, None] * rv / r[:, None]


def _moments(i, rv, grad, volume, n, d) -> np.ndarray:
    """M_i[a, b] = Σ_j V_j (grad_i W_ij)_a (x_j - x_i)_b, (N, d, d) in 1/m^0 (dimensionless)."""
    m = np.zeros((n, d, d))
    for a in range(d):
        for b in range(d):
            m[:, a, b] = np.bincount(i, weights=volume * grad[:, a] * (-rv[:, b]), minlength=n)
    return m


def _invert(m, what, radius) -> np.ndarray:
    d = m.shape[1]
    det = np.linalg.det(m)
    scale = np.max(np.abs(m), axis=(1, 2)) ** d
    bad = ~(np.abs(det) > 1e-12 * scale)
    if np.any(bad):
        raise ConfigError(what, f"needs an invertible moment matrix on every particle; particle "
                          f"{int(np.nonzero(bad)[0][0])} has too few neighbours in support {radius:g} m")
    return np.linalg.inv(m)


def _corrected(inv, i, w) -> np.ndarray:
    """L_i w_ij for every pair: the correction of row i applied to its weights (nnz, d)."""
    return np.einsum("pab,pb->pa", inv[i], w)


def correction_matrices(x, volume, kernel, h, box=None) -> np.ndarray:
    """L_i = M_i^{-1} (module doc) on every particle, (N, d, d); in 1D L_i[0, 0] = L_i."""
    x = _positions(x)
    n, d = x.shape
    kern = _kernel(kernel)
    volume = _volumes(volume, n)
    i, j, rv = pairs(x, kern.radius(positive("h", h)), box)
    return _invert(_moments(i, rv, kernel_gradient(rv, kern, h), volume[j], n, d), "correction", kern.radius(h))


def weights(x, volume, rho0, kernel, h, box=None, correction="none"):
    """Pair weights w_ij = m_j grad_i W_ij (or L_i times that with ``correction="kgc"``).

    Returns:
        (i, j, w): the pairs of :func:`pairs` at radius support h, and w (nnz, d) in kg/m^(d+2).
    """
    x = _positions(x)
    n, d = x.shape
    volume = _volumes(volume, n)
    rho0 = positive("rho0", rho0)
    kern = _kernel(kernel)
    h = positive("h", h)
    _choice("correction", correction, CORRECTIONS)
    i, j, rv = pairs(x, kern.radius(h), box)
    grad = kernel_gradient(rv, kern, h)
    w = rho0 * volume[j][:, None] * grad
    if correction == "kgc":
        w = _corrected(_invert(_moments(i, rv, grad, volume[j], n, d), "correction", kern.radius(h)), i, w)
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
    h_source = positive("h_source", h_source)
    period = periods(box, d)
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


# ---- source zones ----------------------------------------------------------------------------------

def _grading(profile, depth, width, c0) -> np.ndarray:
    """σ (1/s) = Σ_(m, S) (m + 1) S c0 / W (ξ / W)^m at depth ξ into a zone of width W; 0 outside [0, W]."""
    q = np.asarray(depth, dtype=np.float64) / width
    qc = np.clip(q, 0.0, 1.0)
    terms = ((float(profile.order), float(profile.strength)),) + tuple(profile.terms)
    s = sum((m + 1.0) * st * c0 / width * qc**m for m, st in terms)
    return np.where((q >= 0.0) & (q <= 1.0 + 1e-12), s, 0.0)


class _Zones:
    """The zones' particles (driven, relaxed with σ) and their waves on them."""

    def __init__(self, zones, x, radius, rho0, c0, n_all):
        n, d = x.shape
        self.entries = []                         # (zone, members, their x along the axis)
        owner = np.full(n_all, -1)
        self.driven = np.zeros(n_all, dtype=bool)
        self.relaxed = np.zeros(n_all, dtype=bool)
        self.sigma = np.zeros(n_all)
        self.c0, self.rho0 = c0, rho0
        for k, entry in enumerate(zones):
            zone, profile = (entry.zone, entry.profile) if hasattr(entry, "profile") else (entry, None)
            if not isinstance(zone, SourceZone):
                raise ConfigError("zones", f"must hold SourceZone or TransparentZone, got {type(entry).__name__}")
            if zone.axis >= d:
                raise ConfigError("zone axis", f"zone {k}'s axis {zone.axis} does not exist in {d} dimension(s)")
            xa = x[:, zone.axis]
            idx = np.flatnonzero(zone.contains(xa))
            if idx.size == 0:
                raise ConfigError("zones", f"source zone {k} [{zone.x_min}, {zone.x_max}] m holds no particle")
            if np.any(owner[idx] >= 0):
                raise ConfigError("zones", f"source zones {int(owner[idx].max())} and {k} overlap")
            owner[idx] = k
            if profile is None:
                self.driven[idx] = True
            else:
                outer = zone.x_min if zone.direction > 0 else zone.x_max
                relax = np.abs(xa[idx] - outer) >= radius          # the outer kernel support stays driven
                self.driven[idx[~relax]] = True
                self.relaxed[idx[relax]] = True
                self.sigma[idx[relax]] = _grading(profile, -zone.direction * (xa[idx[relax]] - zone.x_ref),
                                                  zone.width, c0)
            self.entries.append((zone, idx, xa[idx]))
        self.members = owner >= 0
        self.any_relaxed = bool(np.any(self.relaxed))

    def density(self, t, out=None) -> np.ndarray:
        """δρ_z(t) on the zones' particles (0 elsewhere), kg/m^3."""
        out = np.zeros(self.members.size) if out is None else out
        for zone, idx, xa in self.entries:
            out[idx] = zone.pressure(xa, t, self.c0) / self.c0**2
        return out

    def velocity(self, t, d) -> np.ndarray:
        """u_z(t) e_axis on the zones' particles (0 elsewhere), (N, d) m/s."""
        out = np.zeros((self.members.size, d))
        for zone, idx, xa in self.entries:
            out[idx, zone.axis] = zone.velocity(xa, t, self.c0, self.rho0)
        return out

    def relax(self, s_old, s_new, goal_old, goal_new, tau):
        """s_new on the relaxed particles replaced by the damped update towards the goal (module doc)."""
        r = self.relaxed
        sig = self.sigma[r] if s_old.ndim == 1 else self.sigma[r][:, None]
        a, b = np.exp(-sig * tau), np.exp(-0.5 * sig * tau)
        step = s_new[r] - s_old[r]                                   # τ rate (and the sources' share)
        s_new[r] = goal_new[r] + a * (s_old[r] - goal_old[r]) + b * (step - (goal_new[r] - goal_old[r]))
        return s_new


# ---- walls -------------------------------------------------------------------------------------------

WALL_KINDS = ("rigid", "release")


def wall_images(x, walls, radius, box=None):
    """Cut ``x`` (N, d) at the walls and mirror what is left within ``radius`` of each wall.

    A wall (``kind`` "rigid" or "release", ``position`` m, ``side`` "high": fluid at x[axis] <
    position, "low": fluid above, ``axis``; e.g. boundaries.Wall) keeps the particles on its fluid
    side (within tol = 1e-7 radius of the plane included) and gives each particle at a distance d,
    tol < d < radius, from the plane a ghost at its mirror image. Walls are taken in turn, each
    mirroring the particles and the ghosts made so far (ghosts of ghosts at edges and corners);
    a ghost copies the state of the kept particle it images, with the product of the walls' signs:
    rigid δρ_g = δρ_m, u_g = u_m with the normal component flipped; release δρ_g = -δρ_m,
    u_g = -u_m with the normal component kept (the tangential ones flipped).

    Returns:
        (keep (N,) mask of the kept particles, ghost positions (G, d), partner (G,) index among the
        kept ones, drho_sign (G,), u_sign (G, d)).
    """
    x = _positions(x)
    n, d = x.shape
    period = periods(box, d)
    tol = 1e-7 * radius
    keep = np.ones(n, dtype=bool)
    for k, w in enumerate(walls):
        kind, side, axis = getattr(w, "kind", None), getattr(w, "side", None), getattr(w, "axis", None)
        if kind not in WALL_KINDS or side not in ("low", "high") or axis not in range(d):
            raise ConfigError("walls", f"wall {k} must have kind rigid or release, side low or high and an axis "
                              f"0 to {d - 1}; got {w!r}")
        if np.isfinite(period[axis]):
            raise ConfigError("walls", f"wall {k} closes axis {axis}, which is periodic; a face with a wall must "
                              "be open")
        outward = 1.0 if side == "high" else -1.0
        keep &= outward * (x[:, axis] - float(w.position)) <= tol
    xf = x[keep]
    nf = xf.shape[0]
    pos, part, ds, us = xf, np.arange(nf), np.ones(nf), np.ones((nf, d))
    for w in walls:
        outward = 1.0 if w.side == "high" else -1.0
        dist = outward * (float(w.position) - pos[:, w.axis])
        sel = (dist > tol) & (dist < radius)
        gx = pos[sel].copy()
        gx[:, w.axis] = 2.0 * float(w.position) - gx[:, w.axis]
        su = np.ones(d)
        if w.kind == "rigid":
            sd, su[w.axis] = 1.0, -1.0
        else:
            sd, su[:] = -1.0, -1.0
            su[w.axis] = 1.0
        pos = np.concatenate([pos, gx])
        part = np.concatenate([part, part[sel]])
        ds = np.concatenate([ds, ds[sel] * sd])
        us = np.concatenate([us, us[sel] * su])
    return keep, pos[nf:], part[nf:], ds[nf:], us[nf:]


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


def time_step(t_end: float, h: float, c0: float, cfl: float):
    """(dt, n_steps) with dt = t_end / ceil(t_end / (cfl h / c0)).

    A quotient within 1e-9 of a whole number counts as that number, so that round-off
    in t_end / dt_max never adds a step.
    """
    dt_max = cfl * h / c0
    n_steps = max(1, int(math.ceil(t_end / dt_max - 1e-9)))
    return t_end / n_steps, n_steps


class Scheme:
    """The scheme of the module doc on a fixed particle set: pairs, weights, sources and zones built once.

    Args:
        x: (N, d) positions, m (an (N,) array is 1D); volume: V_i (scalar or (N,)), m^d;
        rho0 kg/m^3; c0 m/s; kernel: name or SmoothingKernel; h: smoothing length, m.
        box: periods per axis (see :func:`pairs`).
        sources: PointSource objects; h_source: their smoothing length, m (default h).
        zones: SourceZone (driven) or TransparentZone-like (``zone``, ``profile``) entries.
        walls: boundaries.Wall-like entries (``kind``, ``position``, ``side``, ``axis``): see :func:`wall_images`.
        ghosts: None or an interpolated-ghost wall (filling.GhostWall-like: ``x`` (G, d), ``volume`` (G,),
            ``indptr``, ``indices``, ``weights`` the CSR over x, ``drho_sign`` (G,), ``u_map`` (G, d, d));
            not with ``walls``.
        ghost_coupling: "interpolated" (the ghosts' states in both equations) or "adjoint" (module doc).
        correction: "none" or "kgc"; formulation: "paper" or "linear".
        diffusion: delta >= 0 (0: none); diffusion_form: "antuono" or "molteni".

    Attributes: ``x``, ``volume``, ``n`` the particles the walls keep (``kept``, a mask of the
    input; all without walls), ``dim``, ``i``, ``j`` the pairs (sorted by i then j; the walls'
    ghosts are particles n .. n + G - 1), ``driven`` (n,) mask of the driven zone particles,
    ``kgc`` (n + G, d, d) L_i when the correction or Antuono's diffusion needs it (else None).
    """

    def __init__(self, x, volume, rho0, c0, kernel, h, box=None, sources=(), h_source=None, zones=(), walls=(),
                 correction="none", formulation="paper", diffusion=0.0, diffusion_form="antuono", ghosts=None,
                 ghost_coupling="interpolated"):
        x = _positions(x)
        n, d = x.shape
        volume = _volumes(volume, n)
        self.rho0 = positive("rho0", rho0)
        self.c0 = positive("c0", c0)
        kern = _kernel(kernel)
        self.h = positive("h", h)
        _choice("correction", correction, CORRECTIONS)
        _choice("formulation", formulation, FORMULATIONS)
        self.diffusion = non_negative("diffusion", diffusion)
        _choice("diffusion_form", diffusion_form, DIFFUSION_FORMS)
        self.linear = formulation == "linear"
        radius = kern.radius(self.h)
        walls = tuple(walls)
        # the walls' ghosts are particles n .. n + G - 1 whose state copies their partners' (wall_images)
        kept, gx, self._partner, self._drho_sign, self._u_sign = wall_images(x, walls, radius, box) if walls else (
            np.ones(n, dtype=bool), np.zeros((0, d)), np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros((0, d)))
        x, volume = x[kept], volume[kept]
        n = x.shape[0]
        self.x, self.n, self.dim, self.volume, self.kept = x, n, d, volume, kept
        self._ghosts = self._ghost_wall(ghosts, walls, n, d) if ghosts is not None else None
        gv = volume[self._partner]
        if self._ghosts is not None:
            gx, gv = self._ghosts[0], self._ghosts[1]
        n_all = self._n_all = n + gx.shape[0]
        xa, va = np.concatenate([x, gx]), np.concatenate([volume, gv])
        i, j, rv = pairs(xa, radius, box)
        grad = kernel_gradient(rv, kern, self.h)
        vj = va[j]
        need_l = correction == "kgc" or (self.diffusion > 0.0 and diffusion_form == "antuono")
        if need_l:
            m = _moments(i, rv, grad, vj, n_all, d)
            m[n:] = np.eye(d)                                    # ghosts' rows are never evaluated
            self.kgc = _invert(m, "correction" if correction == "kgc" else "diffusion_form", radius)
        else:
            self.kgc = None
        w = self.rho0 * vj[:, None] * grad
        if correction == "kgc":
            w = _corrected(self.kgc, i, w)
        self.i, self.j = i, j
        self._adjoint = None
        if _choice("ghost_coupling", ghost_coupling, GHOST_COUPLINGS) == "adjoint":
            if self._ghosts is None or not self.linear:
                raise ConfigError("ghost_coupling", "adjoint needs interpolated ghosts (ghosts=) and "
                                  "formulation=\"linear\"; allowed otherwise: interpolated")
            gp = (i < n) & (j >= n)
            self._adjoint = (i[gp], j[gp] - n, [np.ascontiguousarray(volume[i[gp]] * w[gp, a]) for a in range(d)],
                             self._ghosts[2].T.tocsr())
        self.zones = _Zones(list(zones), x, radius, self.rho0, self.c0, n_all) if len(zones) else None
        driven = self.zones.driven if self.zones is not None else np.zeros(n_all, dtype=bool)
        self.driven = driven[:n]
        # the rates of driven particles and ghosts are never used: their rows are left out of the sums
        keep = ~driven[i] & (i < n)
        self._ri, self._rj = i[keep], j[keep]
        self._w = [np.ascontiguousarray(w[keep, a]) for a in range(d)]
        self._diff = None
        if self.diffusion > 0.0:
            xji = -rv
            f = self.diffusion * self.h * self.c0 * vj * np.sum(xji * grad, axis=1) / np.sum(xji * xji, axis=1)
            real = i < n
            g = ([np.ascontiguousarray(vj[real] * grad[real, a]) for a in range(d)], self.kgc, i[real], j[real]) \
                if diffusion_form == "antuono" else None
            self._diff = (f[keep], [np.ascontiguousarray(xji[keep, a]) for a in range(d)], g)
        sources = list(sources)
        self.sources = sources
        self._src = source_weights(x, self.volume, sources, kern, self.h if h_source is None else h_source,
                                   box) if sources else []

    # -- ghosts --------------------------------------------------------------------------------------

    @staticmethod
    def _ghost_wall(ghosts, walls, n, d):
        """(positions (G, d), volumes (G,), A as scipy CSR (G x n), s (G,), T (G, d, d)) of an interpolated wall."""
        from scipy.sparse import csr_matrix

        if walls:
            raise ConfigError("ghosts", "one wall model at a time: give walls (mirror planes) or ghosts, not both")
        try:
            gx = np.asarray(ghosts.x, dtype=np.float64).reshape(-1, d)
            g = gx.shape[0]
            gv = _volumes(ghosts.volume, g)
            a = csr_matrix((np.asarray(ghosts.weights, dtype=np.float64), np.asarray(ghosts.indices),
                            np.asarray(ghosts.indptr)), shape=(g, n))
            sign = np.broadcast_to(np.asarray(ghosts.drho_sign, dtype=np.float64), (g,)).copy()
            umap = np.broadcast_to(np.asarray(ghosts.u_map, dtype=np.float64), (g, d, d)).copy()
        except (AttributeError, TypeError, ValueError) as err:
            raise ConfigError("ghosts", f"must be a GhostWall (model.filling) over the {n} particles in {d}D: {err}") \
                from None
        return gx, gv, a, sign, umap

    def _ghost_scalar(self, s) -> np.ndarray:
        """The ghosts' δρ from the fluid's s[:n]: a mirror wall's partner copy with its sign, or s_g (A s)_g."""
        if self._ghosts is None:
            return self._drho_sign * s[self._partner]
        _, _, a, sign, _ = self._ghosts
        return sign * (a @ s[:self.n])

    def _ghost_vector(self, v) -> np.ndarray:
        """The ghosts' u (or G) from the fluid's v[:n]: partner copy with u_sign, or T_g (A v)_g."""
        if self._ghosts is None:
            return self._u_sign * v[self._partner]
        _, _, a, _, umap = self._ghosts
        return np.einsum("gab,gb->ga", umap, a @ v[:self.n])

    # -- rates ---------------------------------------------------------------------------------------

    def _rho(self, dr):
        return np.full(self._n_all, self.rho0) if self.linear else self.rho0 + dr

    def density_gradient(self, dr) -> np.ndarray:
        """G_i = M_i^{-1} Σ_j V_j (δρ_j - δρ_i) ∇_i W_ij on every particle, (N + G, d) kg/m^4.

        A wall's ghost carries its partner's G mirrored as a velocity is (u_sign): the gradient of
        an even δρ has an odd normal component, that of an odd one odd tangential components.
        """
        vgrad, inv, i, j = self._diff[2]
        diff = dr[j] - dr[i]
        raw = np.stack([np.bincount(i, weights=diff * vg, minlength=self._n_all) for vg in vgrad], axis=-1)
        g = np.einsum("pab,pb->pa", inv, raw)
        g[self.n:] = self._ghost_vector(g)
        return g

    def diffusion_rate(self, dr) -> np.ndarray:
        """D_i of the module doc (0 on driven particles), kg/(m^3 s)."""
        f, xji, g = self._diff
        i, j = self._ri, self._rj
        psi = 2.0 * (dr[j] - dr[i])
        if g is not None:
            grad = self.density_gradient(dr)
            for a in range(self.dim):
                psi = psi - (grad[i, a] + grad[j, a]) * xji[a]
        return np.bincount(i, weights=psi * f, minlength=self._n_all)

    def continuity_rate(self, dr, vel) -> np.ndarray:
        """Eq. (4) (+ D with diffusion), kg/(m^3 s); 0 on driven particles."""
        if self._adjoint is not None:
            ai, ag, vw, at = self._adjoint
            g = self._n_all - self.n
            flux = np.zeros(g)
            for a in range(self.dim):
                flux += np.bincount(ag, weights=vw[a] * vel[ai, a], minlength=g)
            vel = vel.copy()
            vel[self.n:] = 0.0
            rate = self._continuity(dr, vel)
            rate[:self.n] += (at @ (self._ghosts[3] * flux)) / self.volume
            return rate
        return self._continuity(dr, vel)

    def _continuity(self, dr, vel) -> np.ndarray:
        i, j = self._ri, self._rj
        rho = self._rho(dr)
        terms = np.zeros(i.size)
        for a in range(self.dim):
            ua = np.ascontiguousarray(vel[:, a])
            terms += (ua[i] - ua[j]) * self._w[a]
        rate = rho * np.bincount(i, weights=terms / rho[j], minlength=self._n_all)
        return rate + self.diffusion_rate(dr) if self._diff is not None else rate

    def acceleration(self, dr) -> np.ndarray:
        """Eq. (5), (N, d) m/s^2; 0 on driven particles."""
        i, j = self._ri, self._rj
        rho = self._rho(dr)
        pr = self.c0**2 * dr / rho**2
        s = pr[i] + pr[j]
        return np.stack([-np.bincount(i, weights=s * wa, minlength=self._n_all) for wa in self._w], axis=-1)

    def rates(self, drho, u):
        """The semi-discrete rates of a fluid state: (dδρ/dt (n,), du/dt (n, d)) of eqs. (4)-(5) (+ D),
        the ghosts (mirror or interpolated) filled from ``drho`` (n,) kg/m^3 and ``u`` (n, d) m/s;
        zones and sources left out. Linear in the state with ``formulation="linear"``."""
        g = self._n_all - self.n
        dr = np.concatenate([np.asarray(drho, dtype=np.float64).reshape(self.n), np.zeros(g)])
        vel = np.concatenate([np.asarray(u, dtype=np.float64).reshape(self.n, self.dim), np.zeros((g, self.dim))])
        dr[self.n:] = self._ghost_scalar(dr)
        vel[self.n:] = self._ghost_vector(vel)
        return self.continuity_rate(dr, vel)[:self.n], self.acceleration(dr)[:self.n]

    # -- the time loop ---------------------------------------------------------------------------------

    def _kick(self, u, a, tau, t_new):
        """u + τ a, and the zones' u at t_new (relaxed over τ, or prescribed)."""
        u_new = u + tau * a
        z = self.zones
        if z is not None:
            goal_new = z.velocity(t_new, self.dim)
            if z.any_relaxed:
                u_new = z.relax(u, u_new, z.velocity(t_new - tau, self.dim), goal_new, tau)
            u_new[z.driven] = goal_new[z.driven]
        u_new[self.n:] = self._ghost_vector(u_new)
        return u_new

    def run(self, dt, n_steps, initial=None, record=None) -> dict:
        """Advance ``n_steps`` steps of ``dt`` (s) from t = 0 (module doc).

        Args:
            initial: None (rest), a dict with ``drho`` (kg/m^3) or ``p`` (Pa) and ``u`` ((N, d) m/s),
                or a pair (drho, u); the zones' particles start on their wave whatever it says.
            record: None, or a (P, N) matrix (dense or scipy.sparse) R: the probes' pressures R p^n
                at every whole step are returned as ``record`` ((n_steps + 1, P), Pa).

        Returns:
            dict(x=(N, d) m, drho=(N,) kg/m^3, p=(N,) Pa, u=(N, d) m/s, t=n_steps dt) at the last whole step
            (and ``record`` where asked).
        """
        dt = positive("dt", dt)
        if isinstance(n_steps, (bool, np.bool_)) or not isinstance(n_steps, (int, np.integer)) or n_steps < 0:
            raise ConfigError("n_steps", f"must be an integer >= 0, got {n_steps!r}")
        n, d, z = self.n, self.dim, self.zones
        drho, u = _initial(initial, n, d, self.c0)
        g = self._n_all - n
        drho, u = np.concatenate([drho, np.zeros(g)]), np.concatenate([u, np.zeros((g, d))])
        if z is not None:
            drho[z.members] = z.density(0.0)[z.members]
            u[z.members] = z.velocity(0.0, d)[z.members]
        drho[n:] = self._ghost_scalar(drho)
        u[n:] = self._ghost_vector(u)
        a = self.acceleration(drho)
        u = self._kick(u, a, 0.5 * dt, 0.5 * dt)
        goal = z.density(0.0) if z is not None else None
        rec = None
        if record is not None:
            rec = np.empty((int(n_steps) + 1, record.shape[0]))
            rec[0] = record @ (self.c0**2 * drho[:n])
        for step in range(int(n_steps)):
            t_new = (step + 1) * dt
            new = drho + dt * self.continuity_rate(drho, u)
            for src, (idx, wts) in zip(self.sources, self._src):
                new[idx] += dt * self.rho0 * float(src.q(step * dt + 0.5 * dt)) * wts
            if z is not None:
                goal_new = z.density(t_new)
                if z.any_relaxed:
                    new = z.relax(drho, new, goal, goal_new, dt)
                new[z.driven] = goal_new[z.driven]
                goal = goal_new
            new[n:] = self._ghost_scalar(new)
            drho = new
            if rec is not None:
                rec[step + 1] = record @ (self.c0**2 * drho[:n])
            a = self.acceleration(drho)
            u = self._kick(u, a, dt, t_new + 0.5 * dt)
        t = int(n_steps) * dt
        u_out = u - 0.5 * dt * a
        if z is not None:
            u_out[z.driven] = z.velocity(t, d)[z.driven]
        drho, u_out = drho[:n], u_out[:n]
        out = dict(x=self.x.copy(), drho=drho, p=self.c0**2 * drho, u=u_out, t=t)
        if rec is not None:
            out["record"] = rec
        return out


def run(x, volume, rho0, c0, kernel, h, dt, n_steps, box=None, initial=None, sources=(), h_source=None, zones=(),
        walls=(), correction="none", formulation="paper", diffusion=0.0, diffusion_form="antuono", ghosts=None,
        ghost_coupling="interpolated") -> dict:
    """:class:`Scheme` (same arguments) advanced ``n_steps`` steps of ``dt`` from ``initial``: see :meth:`Scheme.run`.

    With walls, ``initial`` and the result are on the particles the walls keep (Scheme.kept)."""
    return Scheme(x, volume, rho0, c0, kernel, h, box=box, sources=sources, h_source=h_source, zones=zones, walls=walls,
                  correction=correction, formulation=formulation, diffusion=diffusion,
                  diffusion_form=diffusion_form, ghosts=ghosts, ghost_coupling=ghost_coupling).run(dt, n_steps, initial)


def run_configured(particles, medium, config, t_end, boundaries=None) -> dict:
    """The scheme as a solver would run it from a particle set, a medium and a ``SolverConfig``.

    Args:
        particles: an object with ``x`` ((N,) or (N, d), m), ``volume`` (m^d) and, where present,
            ``zones`` (SourceZones, e.g. a 1D :class:`warp_acoustics.particles.Particles`) and
            ``box`` (a geometry.Box: its periods).
        medium: ``c0`` (m/s), ``rho0`` (kg/m^3).
        config: ``dx``, ``h_ratio``, ``kernel``, ``cfl``, and where present ``correction``,
            ``formulation``, ``diffusion``, ``diffusion_form``; h = h_ratio dx and dt from :func:`time_step`.
        t_end: end time, s.
        boundaries: None, or a 1D solver's ``Boundaries``: its ``walls``, and its ``transparent``
            grading (a Profile: every zone transparent; None: driven). It may hold no layer.

    Returns:
        :meth:`Scheme.run`'s dict at t_end, with ``dt`` and ``n_steps``.
    """
    h = float(config.h_ratio) * float(config.dx)
    options = {name: getattr(config, name) for name in ("correction", "formulation", "diffusion", "diffusion_form")
               if hasattr(config, name)}
    zones = tuple(getattr(particles, "zones", ()) or ())
    walls = tuple(getattr(boundaries, "walls", ()) or ())
    if tuple(getattr(boundaries, "layers", ()) or ()):
        raise ConfigError("layers", "the reference has no absorbing layers; leave them out")
    transparent = getattr(boundaries, "transparent", None)
    if transparent is not None:
        zones = tuple(_Transparent(zn, transparent) for zn in zones)
    box = getattr(particles, "box", None)
    scheme = Scheme(particles.x, particles.volume, medium.rho0, medium.c0, config.kernel, h,
                    box=box.period() if box is not None else None, zones=zones, walls=walls, **options)
    dt, n_steps = time_step(float(t_end), h, scheme.c0, float(config.cfl))
    out = scheme.run(dt, n_steps)
    out.update(dt=dt, n_steps=n_steps)
    return out


class _Transparent:
    """A zone with a grading: what a transparent zone carries (``zone``, ``profile``)."""

    def __init__(self, zone, profile):
        self.zone, self.profile = zone, profile
