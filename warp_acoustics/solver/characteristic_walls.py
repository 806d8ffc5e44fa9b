"""Impedance walls as characteristic ghosts: the scaled mirror plus the delayed arriving wave.

A plane impedance wall (specific normal impedance Z in units of ρ0 c0, n its outward normal, R = (Z - 1)/(Z + 1)
its normal-incidence reflection) splits the field next to it into the wave arriving at it and the one leaving it,

    L = (p + ρ0 c0 u·n) / 2,   W = (p - ρ0 c0 u·n) / 2,    p = L + W,   ρ0 c0 u·n = L - W.

A plane wave at normal incidence continued across the wall to the mirror image of a fluid particle m at distance
δ from the wall is, exactly: its arriving part the arriving part at m, delayed by τ = 2 δ / c (the way to the
ghost and back), and its leaving part R times the arriving part at m now:

    L_g(t) = L_m(t - τ),   W_g(t) = R L_m(t).

The second term mixes p and u at the same time, which the leapfrog holds at different ones (p at whole steps, u
at half steps); with W_m(t) = R L_m(t - τ) of the same plane wave it is rewritten as the scaled mirror of m's
instantaneous state plus a delayed term alone (no division by R, exact at R = 0):

    p_g(t)         =  R p_m(t)         + (1 - R^2) L_m(t - τ),
    ρ0 c0 u_g·n(t) = -R ρ0 c0 u_m·n(t) + (1 - R^2) L_m(t - τ),
    u_g,t(t)       =  R u_m,t(t)       + (1 - R^2) u_m,t(t - τ)   (the tangential part, t ⊥ n),

each state at its own time level (p at the drift, u at the kick), as the mirrors do. R = 1 is the rigid mirror
(p_g = p_m, normal u flipped) and R = -1 the release mirror (p_g = -p_m, tangential u flipped) exactly.

The delayed L_m is interpolated in time from a short history of the partner's p (whole steps) and u (half
steps): Lagrange through the ``POINTS`` levels nearest to t - τ among those known (module constant), weights set
once per time step on the host. τ = 2 δ / c_ph with c_ph the phase speed of the scheme's own plane wave along n at
``DELAY_PPW`` points per wavelength (from the structure's pair weights at an interior particle, the spatial
operator's symbol k_eff(k) = |Σ_j sin(k n·(x_j - x_i)) n·w_ij| / ρ0, c_ph = c0 k_eff / k): the discrete wave
travels slower than c0, and the delayed copy must meet it in phase; c0 itself is kept as ``DELAY_PPW = None``.

Edges and corners: the walls make their ghosts in turn, the characteristic walls last (boundary_kernels), so
that a ghost of a ghost made by a characteristic wall is that wall's ghost of the ghost it images (partner a
ghost, with that ghost's history): it carries both walls' conditions when the first is rigid, release or
characteristic; the launches go by depth (the ghosts of fluid particles, then of those, ...). A ghost of a
ghost made by a moving-mirror wall (solver/impedance_walls.py) keeps the plain mirror's copy. du/dt of a ghost
is the scaled mirror's, R (du_m/dt with its normal part flipped). One medium, linear p = c0^2 δρ.

Arrays (device), E the characteristic walls' ghosts (by depth): ``ghost`` (E,) their particle index, ``partner`` (E,),
``normal`` (E,) vec(d), ``refl`` (E,) R; histories ``p_hist`` (E, K) Pa (p_hist[e, k] = p_m at the k-th latest whole
step) and ``u_hist`` (E, K) vec(d) m/s (half steps); weights (E, K) ``wd_p``, ``wd_u`` (the density ghost's
delayed time from the histories' latest levels), ``wv_p``, ``wv_u`` (the velocity ghost's).
"""


import functools
import math

import numpy as np
import warp as wp

from warp_acoustics.physics.equations import store_density

#: points of the Lagrange interpolation of the histories in time
POINTS = 4
#: the delay's phase speed: the scheme's at this many points per wavelength (None: c0)
DELAY_PPW = 20.0


def lagrange_weights(nodes: np.ndarray, t: float) -> np.ndarray:
    """Weights of the Lagrange polynomial through ``nodes`` evaluated at ``t`` (same units)."""
    nodes = np.asarray(nodes, dtype=np.float64)
    w = np.ones(nodes.size)
    for a in range(nodes.size):
        for b in range(nodes.size):
            if a != b:
                w[a] *= (t - nodes[b]) / (nodes[a] - nodes[b])
    return w


def history_weights(lag: np.ndarray, first: float, k_levels: int, points: int = POINTS) -> np.ndarray:
    """(E, K) weights over a history whose k-th entry is at time ``first - k`` (units of dt, ``first`` <= 0) for
    the targets ``-lag`` (E,) (units of dt): the ``points`` consecutive entries that centre each target best."""
    out = np.zeros((lag.size, k_levels))
    for e, s in enumerate(np.asarray(lag, dtype=np.float64)):
        c = first + s  # the target's distance (entries) back from the newest entry, fractional
        lo = int(min(max(round(c - 0.5 * (points - 1)), 0), k_levels - points))
        idx = np.arange(lo, lo + points)
        out[e, idx] = lagrange_weights(first - idx, -s)
    return out


def phase_speed(offsets, nbr, w, x_all: np.ndarray, n_real: int, normal: np.ndarray, rho0: float, c0: float,
                wavelength: float) -> float:
    """c_ph = c0 k_eff / k (m/s) of the scheme's plane wave along ``normal`` at ``wavelength`` (m), from the pair
    weights of the real particle with the most neighbours, none of them ghosts (module doc)."""
    counts = np.diff(offsets)[:n_real]
    for i in np.argsort(-counts, kind="stable"):
        j = np.asarray(nbr[offsets[i]:offsets[i + 1]], dtype=np.int64)
        if np.all(j < n_real):
            break
    k = 2.0 * math.pi / wavelength
    r = (x_all[j] - x_all[i]) @ normal
    k_eff = abs(float(np.sum(np.sin(k * r) * (np.asarray(w[offsets[i]:offsets[i + 1]]) @ normal)))) / rho0
    return c0 * k_eff / k


@functools.cache  # one build per (dim, scalar)
def make_kernels(dim: int, scalar) -> dict:
    """The characteristic ghosts' two kernels for vectors of ``dim`` components of ``scalar``, cached."""
    s = scalar
    vec = wp.types.vector(dim, s)

    @wp.func
    def delayed(e: int, wp_: wp.array2d(dtype=s), wu: wp.array2d(dtype=s), ph: wp.array2d(dtype=s),
                uh: wp.array2d(dtype=vec), k_levels: int, zero_v: vec):
        """(Σ_k wp_ek p_hist[e, k], Σ_k wu_ek u_hist[e, k]): p (Pa) and u (m/s) of the partner at t - τ."""
        pd = wp_[e, 0] * ph[e, 0]
        ud = zero_v
        for k in range(k_levels):
            ud += wu[e, k] * uh[e, k]
            if k > 0:
                pd += wp_[e, k] * ph[e, k]
        return pd, ud

    @wp.kernel(module="unique")
    def ghost_density(ghost: wp.array(dtype=wp.int32), partner: wp.array(dtype=wp.int32),
                      normal: wp.array(dtype=vec), refl: wp.array(dtype=s), wd_p: wp.array2d(dtype=s),
                      wd_u: wp.array2d(dtype=s), k_levels: int, rho0: s, c0: s, linear: int,
                      u_hist: wp.array2d(dtype=vec), p_hist: wp.array2d(dtype=s), drho: wp.array(dtype=s),
                      inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
        """Push p_m = c0^2 δρ_m into the history, then p_g = R p_m + (1 - R^2) L_m(t - τ), stored as δρ_g."""
        e = wp.tid()
        m = partner[e]
        for k in range(k_levels - 1, 0, -1):
            p_hist[e, k] = p_hist[e, k - 1]
        p_m = c0 * c0 * drho[m]
        p_hist[e, 0] = p_m
        pd, ud = delayed(e, wd_p, wd_u, p_hist, u_hist, k_levels, vec())
        r = refl[e]
        big_l = s(0.5) * (pd + rho0 * c0 * wp.dot(normal[e], ud))
        store_density(ghost[e], (r * p_m + (s(1.0) - r * r) * big_l) / (c0 * c0), rho0, c0, linear, drho, inv_rho,
                      pr)

    @wp.kernel(module="unique")
    def ghost_velocity(ghost: wp.array(dtype=wp.int32), partner: wp.array(dtype=wp.int32),
                       normal: wp.array(dtype=vec), refl: wp.array(dtype=s), wv_p: wp.array2d(dtype=s),
                       wv_u: wp.array2d(dtype=s), k_levels: int, rho0: s, c0: s, p_hist: wp.array2d(dtype=s),
                       u_hist: wp.array2d(dtype=vec), u: wp.array(dtype=vec), du_dt: wp.array(dtype=vec)):
        """Push u_m into the history, then u_g: normal part (-R ρ0 c0 u_m·n + (1 - R^2) L_m(t - τ)) / (ρ0 c0),
        tangential part R u_m,t + (1 - R^2) u_m,t(t - τ); du_g/dt the scaled mirror's."""
        e = wp.tid()
        m = partner[e]
        for k in range(k_levels - 1, 0, -1):
            u_hist[e, k] = u_hist[e, k - 1]
        u_m = u[m]
        u_hist[e, 0] = u_m
        pd, ud = delayed(e, wv_p, wv_u, p_hist, u_hist, k_levels, vec())
        n = normal[e]
        r = refl[e]
        one = s(1.0) - r * r
        z = rho0 * c0
        big_l = s(0.5) * (pd + z * wp.dot(n, ud))
        un = wp.dot(n, u_m)
        tang = r * (u_m - un * n) + one * (ud - wp.dot(n, ud) * n)
        g = ghost[e]
        u[g] = tang + ((-r * z * un + one * big_l) / z) * n
        a = du_dt[m]
        du_dt[g] = r * (a - s(2.0) * wp.dot(n, a) * n)

    return dict(ghost_density=ghost_density, ghost_velocity=ghost_velocity)


class CharacteristicGhosts:
    """The characteristic impedance walls' ghosts (module doc), on the device.

    Args:
        columns: the host's impedance_walls.WallColumns (the ghosts' columns: Z, normal, wall offset, positions).
        structure: the run's neighbour structure (its host_lists).   n_real: N.   state: the run's StateArrays.
        medium: the one medium (ρ0, c0).   linear: the linearised rates.   boundary: the PreparedBoundaries.
        take: the largest Z (units of ρ0 c0) whose walls' ghosts are characteristic (default every Z).
    """

    def __init__(self, columns, structure, n_real: int, state, medium, linear: bool, boundary, take=None):
        s, dev, vec = state.scalar, state.device, state.vec
        self.state, self.linear, self.n_real = state, bool(linear), int(n_real)
        self.rho0, self.c0 = float(medium.rho0), float(medium.c0)
        gz = np.asarray(columns.ghost_z, dtype=np.float64)
        limit = np.inf if take is None else float(take)
        chosen = np.flatnonzero(np.isfinite(gz) & (gz <= limit))
        parent = np.asarray(columns.ghost_parent, dtype=np.int64)
        # depth: 1 for the image of a fluid particle, 1 + its parent's for a ghost of a ghost (edges, corners)
        depth = np.ones(parent.size, dtype=np.int64)
        for g in range(parent.size):  # a ghost's parent was made before it
            if parent[g] >= self.n_real:
                depth[g] = depth[parent[g] - self.n_real] + 1
        chosen = chosen[np.argsort(depth[chosen], kind="stable")]
        levels = depth[chosen]
        self.level_ptr = [int(np.searchsorted(levels, v)) for v in range(1, int(levels.max(initial=0)) + 2)]
        z = gz[chosen]
        self.refl_host = (z - 1.0) / (z + 1.0)
        normal = np.asarray(columns.ghost_normal, dtype=np.float64)[chosen].reshape(-1, state.dim)
        gx = np.asarray(boundary.ghost_x, dtype=np.float64)[chosen]
        self.delta = np.abs(np.einsum("gd,gd->g", gx, normal) - columns.ghost_offset[chosen])  # m
        c_ph = np.full(chosen.size, self.c0)
        if DELAY_PPW is not None and chosen.size and columns.positions is not None:
            x_all = np.concatenate([columns.positions, np.asarray(boundary.ghost_x, dtype=np.float64)])
            lists = structure.host_lists()
            for n in np.unique(normal, axis=0):
                c_ph[np.all(normal == n, axis=1)] = phase_speed(*lists, x_all, self.n_real, n, self.rho0, self.c0,
                                                                DELAY_PPW * columns.dx)
        self.tau = 2.0 * self.delta / c_ph  # s
        self.n = chosen.size
        i32 = lambda a: wp.array(np.asarray(a, dtype=np.int32), dtype=wp.int32, device=dev)  # noqa: E731
        self.ghost = i32(self.n_real + chosen)
        self.partner = i32(parent[chosen])  # the particle (fluid or ghost) each one images
        self.normal = wp.array(np.ascontiguousarray(normal.reshape(-1, state.dim)), dtype=vec, device=dev)
        self.refl = wp.array(self.refl_host, dtype=s, device=dev)
        self.k_levels = 0
        self.p_hist = self.u_hist = None
        self.weights = None
        self.kernels = make_kernels(state.dim, s)

    def set_time_step(self, dt: float) -> None:
        """The histories' length K and the four weight tables for the run's dt (s)."""
        s, dev = self.state.scalar, self.state.device
        lag = self.tau / dt if self.n else np.zeros(0)
        k = int(math.ceil(float(lag.max(initial=0.0)) + 0.5)) + POINTS + 1
        # density ghost at t^{n+1}: p entries at 0, -1, ..; u entries at -1/2, -3/2, ..
        # velocity ghost at t^{n+3/2}: u entries at 0, -1, ..; p entries at -1/2, -3/2, ..
        tables = (history_weights(lag, 0.0, k), history_weights(lag, -0.5, k), history_weights(lag, -0.5, k),
                  history_weights(lag, 0.0, k))
        self.weights = [wp.array(np.ascontiguousarray(t), dtype=s, device=dev) for t in tables]
        if k != self.k_levels:
            self.k_levels = k
            self.p_hist = wp.zeros((self.n, k), dtype=s, device=dev)
            self.u_hist = wp.zeros((self.n, k), dtype=self.state.vec, device=dev)
        self.views = {}
        for a, b in zip(self.level_ptr[:-1], self.level_ptr[1:]):  # each level's rows (views, no copies)
            self.views[(a, b)] = dict(ghost=self.ghost[a:b], partner=self.partner[a:b], normal=self.normal[a:b],
                                      refl=self.refl[a:b], p_hist=self.p_hist[a:b], u_hist=self.u_hist[a:b],
                                      **{f"w{i}": w[a:b] for i, w in enumerate(self.weights)})

    def start(self, drho0: np.ndarray = None) -> None:
        """t = 0: every level of the histories holds the partner's start (p^0, u^0), then the ghosts."""
        part = self.partner.numpy().astype(np.int64)  # fluid particles and ghosts (mirrored already)
        p0 = self.c0 * self.c0 * self.state.drho[0].numpy().astype(np.float64)[part]
        self.p_hist.assign(wp.array(np.repeat(p0[:, None], self.k_levels, axis=1), dtype=self.state.scalar,
                                    device=self.state.device))
        u_all = self.state.u.numpy().astype(np.float64)
        um = u_all[part].reshape(self.n, 1, -1)
        self.u_hist.assign(wp.array(np.ascontiguousarray(np.repeat(um, self.k_levels, axis=1)),
                                    dtype=self.state.vec, device=self.state.device))

    def density(self, buf: int) -> None:
        """After the mirrors' δρ copy into buffer ``buf``: the characteristic ghosts' δρ."""
        if not self.n:
            return
        st, s = self.state, self.state.scalar
        for a, b in zip(self.level_ptr[:-1], self.level_ptr[1:]):  # edges and corners after the ghosts they image
            v = self.views[(a, b)]
            wp.launch(self.kernels["ghost_density"], b - a,
                      inputs=[v["ghost"], v["partner"], v["normal"], v["refl"], v["w0"], v["w1"], self.k_levels,
                              s(self.rho0), s(self.c0), int(self.linear), v["u_hist"]],
                      outputs=[v["p_hist"], st.drho[buf], st.inv_rho[buf], st.pr], device=st.device)

    def velocity(self) -> None:
        """After the mirrors' u copy: the characteristic ghosts' u and du/dt."""
        if not self.n:
            return
        st, s = self.state, self.state.scalar
        for a, b in zip(self.level_ptr[:-1], self.level_ptr[1:]):
            v = self.views[(a, b)]
            wp.launch(self.kernels["ghost_velocity"], b - a,
                      inputs=[v["ghost"], v["partner"], v["normal"], v["refl"], v["w2"], v["w3"], self.k_levels,
                              s(self.rho0), s(self.c0), v["p_hist"]],
                      outputs=[v["u_hist"], st.u, st.du_dt], device=st.device)

    def named(self) -> dict:
        """What a checkpoint holds of this part: the partners' histories of p and u that the delayed arriving
        wave is interpolated from (``characteristic_p_hist`` (G, K), ``characteristic_u_hist`` (G, K, d))."""
        return {"characteristic_p_hist": self.p_hist, "characteristic_u_hist": self.u_hist} if self.n else {}

    def kernel_list(self) -> list:
        return list(self.kernels.values())

    def device_arrays(self) -> list:
        return [a for a in (self.ghost, self.partner, self.normal, self.refl, self.p_hist, self.u_hist,
                            *(self.weights or [])) if a is not None]
