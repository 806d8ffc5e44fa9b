"""The paper's SPH equations of linear acoustics as Warp functions and kernels.

Units: positions m, δρ kg/m^3, p Pa, u m/s, masses kg (per unit cross-section in
1D), ∂W/∂x 1/m^2 in 1D. Every kernel is generic over float32/float64 (``Any``
arguments are instantiated with the run's precision); time is always float64.

The three equations each live in one function:

* :func:`continuity_eq4` — eq. (4), density-change rate,
* :func:`momentum_eq5`   — eq. (5), pressure-gradient acceleration (with the
  minus sign the printed equation lacks),
* :func:`state_eq6`      — eq. (6), linear equation of state.

They are written over per-particle quantities that change only when δρ does —
1/ρ_j and p_j/ρ_j^2, stored by the kernel that updates δρ — and over the pair
weight m_j ∂W_ij/∂x_i, so that no pair recomputes a division.

Three families of kernels sum them over the neighbours j of particle i:

* ``make_band_kernels(width)``: over a band of neighbour indices with the pair
  weights precomputed once. Particles do not move in linear acoustics, so
  neither the neighbours nor the weights can change — this is the fast path;
  in 1D, sorted particles have contiguous neighbour indices, so no index
  table is stored, and the compile-time width lets the compiler unroll the loop;
* ``make_search_kernels("hashgrid")``: querying a ``wp.HashGrid`` and
  evaluating ∂W/∂x in every call, as a solver with moving particles must;
* ``make_search_kernels("allpairs")``: testing all N particles, the paper's
  search, O(N^2).

Each rate is fused with the leapfrog update that consumes it (drift of δρ, kick
of u); driven particles get the prescribed wave instead.
"""

from __future__ import annotations

from typing import Any

import warp as wp

from .kernels import dshape_dq

# ---------------------------------------------------------------------------
# The equations
# ---------------------------------------------------------------------------


@wp.func
def state_eq6(drho: Any, c0: Any):
    """Eq. (6), linear state equation:  p_i = c0^2 δρ_i."""
    return c0 * c0 * drho


@wp.func
def inner(a: wp.float32, b: wp.float32):
    """a · b: the product of two scalars (1D) ..."""
    return a * b


@wp.func
def inner(a: wp.float64, b: wp.float64):
    """... or the dot product of two vectors (2D, 3D), so that eq. (4) is one function in every dimension."""
    return a * b


@wp.func
def inner(a: wp.types.vector(length=Any, dtype=wp.float32), b: wp.types.vector(length=Any, dtype=wp.float32)):
    return wp.dot(a, b)


@wp.func
def inner(a: wp.types.vector(length=Any, dtype=wp.float64), b: wp.types.vector(length=Any, dtype=wp.float64)):
    return wp.dot(a, b)


@wp.func
def continuity_eq4(inv_rho_j: Any, u_ij: Any, m_dwdx_ij: Any):
    """Summand of eq. (4), the density-change rate:

        d(δρ_i)/dt = (ρ0 + δρ_i) Σ_j  m_j / (ρ0 + δρ_j)  u_ij · ∇_i W_ij,
        u_ij = u_i - u_j,

    given 1/ρ_j, u_ij and the pair weight m_j ∇_i W_ij (in 1D the scalar
    m_j ∂W_ij/∂x_i; in 2D and 3D vectors, u_ij too). The caller multiplies the
    sum by ρ_i = ρ0 + δρ_i.
    """
    return inner(inv_rho_j * u_ij, m_dwdx_ij)


@wp.func
def momentum_eq5(pr_i: Any, pr_j: Any, m_dwdx_ij: Any):
    """Summand of eq. (5), the pressure-gradient acceleration:

        du_i/dt = - Σ_j m_j [ p_i / (ρ0 + δρ_i)^2 + p_j / (ρ0 + δρ_j)^2 ] ∇_i W_ij,

    given pr = p/ρ^2 of both particles (:func:`pressure_over_rho2`) and the pair
    weight m_j ∇_i W_ij (a scalar in 1D, a vector in 2D and 3D). The minus sign, missing in the printed equation,
    makes pressure push from high to low: without it the scheme is unstable.
    """
    return -(pr_i + pr_j) * m_dwdx_ij


@wp.func
def pressure_over_rho2(drho: Any, inv_rho: Any, c0: Any):
    """p / ρ^2 with p from eq. (6), given 1/ρ = 1/(ρ0 + δρ): the per-particle factor of eq. (5)."""
    return state_eq6(drho, c0) * inv_rho * inv_rho


@wp.func
def band_start(i: int, n: int, half: int, width: int):
    """First index of particle i's neighbour band: the ``width`` indices centred on i, clamped to [0, n)."""
    return wp.max(0, wp.min(i - half, n - width))


@wp.func
def kernel_dwdx(xi: Any, xj: Any, kind: int, inv_h: Any, grad_scale: Any):
    """∂W_ij/∂x_i = dW/dr (x_i - x_j)/r in 1D; ``grad_scale`` = sigma_1 / h^2."""
    dx = xi - xj
    r = wp.abs(dx)
    if r == type(r)(0.0):
        return type(r)(0.0)
    return grad_scale * dshape_dq(kind, 1, r * inv_h) * dx / r


# ---------------------------------------------------------------------------
# Source zones (float64 phase: t reaches 1e3 periods in long runs)
# ---------------------------------------------------------------------------


@wp.func
def driven_pressure(zones: wp.array2d(dtype=wp.float64), z: int, x: wp.float64, t: wp.float64):
    """p = A sin(omega t - direction k (x - x_ref)) of zone ``z`` (see sources.py)."""
    return zones[z, 0] * wp.sin(zones[z, 1] * t - zones[z, 2] * (x - zones[z, 3]))


@wp.func
def driven_velocity(zones: wp.array2d(dtype=wp.float64), z: int, x: wp.float64, t: wp.float64):
    """u = direction p / (rho0 c0) of zone ``z``."""
    return zones[z, 4] * driven_pressure(zones, z, x, t)


# ---------------------------------------------------------------------------
# Per-particle state: δρ and what the rates need of it
# ---------------------------------------------------------------------------


@wp.func
def store_density(i: int, drho: Any, rho0: Any, c0: Any, linear: int, drho_out: wp.array(dtype=Any),
                  inv_rho_out: wp.array(dtype=Any), pr_out: wp.array(dtype=Any)):
    """Store δρ_i with 1/ρ_i and p_i/ρ_i^2; ``linear`` puts ρ0 in place of ρ (accuracy.py)."""
    rho = rho0 + drho
    if linear != 0:
        rho = rho0
    inv_rho = type(drho)(1.0) / rho  # the only division per particle and step
    drho_out[i] = drho
    inv_rho_out[i] = inv_rho
    pr_out[i] = pressure_over_rho2(drho, inv_rho, c0)


@wp.kernel
def derive_density(drho: wp.array(dtype=Any), rho0: Any, c0: Any, linear: int,
                   inv_rho: wp.array(dtype=Any), pr: wp.array(dtype=Any)):
    """1/ρ and p/ρ^2 from δρ (used once, at the start)."""
    i = wp.tid()
    store_density(i, drho[i], rho0, c0, linear, drho, inv_rho, pr)


@wp.func
def drift_clock(clock: wp.array(dtype=wp.int32), i: int, dt64: wp.float64):
    """t^{n+1} for the drift of step n -> n+1; also sets clock[1] = n + 1.

    The step counter lives on the device so that a captured graph replays at the
    right times. Two cells avoid a race without a third launch: the drift reads
    clock[0] and writes clock[1], the kick reads clock[1] and writes clock[0].
    """
    n = clock[0]
    if i == 0:
        clock[1] = n + 1
    return wp.float64(n + 1) * dt64


@wp.func
def kick_clock(clock: wp.array(dtype=wp.int32), i: int, dt64: wp.float64):
    """t^n + dt/2 for the kick after the drift to t^n; also sets clock[0] = n."""
    n = clock[1]
    if i == 0:
        clock[0] = n
    return (wp.float64(n) + wp.float64(0.5)) * dt64


@wp.func
def drift_or_drive(i: int, rate_sum: Any, diffusion: Any, linear: int, drho_in: wp.array(dtype=Any),
                   x: wp.array(dtype=Any), rho0: Any, c0: Any, dt: Any, t_new: wp.float64,
                   zone_of: wp.array(dtype=wp.int32), zones: wp.array2d(dtype=wp.float64),
                   drho_out: wp.array(dtype=Any), inv_rho_out: wp.array(dtype=Any), pr_out: wp.array(dtype=Any)):
    """δρ^{n+1} = δρ^n + dt (ρ_i Σ(...) + D_i) on free particles, the wave on driven ones.

    D_i is the optional density diffusion and ``linear`` the linearised rates
    (ρ_i = ρ0) of accuracy.py; both are off in the paper's scheme.
    """
    z = zone_of[i]
    d = drho_in[i]
    if z >= 0:
        d = type(rho0)(driven_pressure(zones, z, wp.float64(x[i]), t_new)) / (c0 * c0)
    else:
        rho_i = rho0 + d
        if linear != 0:
            rho_i = rho0
        d = d + dt * (rho_i * rate_sum + diffusion)
    store_density(i, d, rho0, c0, linear, drho_out, inv_rho_out, pr_out)


@wp.func
def kick_or_drive(i: int, accel: Any, x: wp.array(dtype=Any), kick: Any, t_half: wp.float64,
                  zone_of: wp.array(dtype=wp.int32), zones: wp.array2d(dtype=wp.float64),
                  u: wp.array(dtype=Any), du_dt: wp.array(dtype=Any)):
    """u += kick a on free particles (kick = dt, or dt/2 at the start); the wave on driven ones."""
    z = zone_of[i]
    if z >= 0:
        u[i] = type(kick)(driven_velocity(zones, z, wp.float64(x[i]), t_half))
        du_dt[i] = type(kick)(0.0)
    else:
        u[i] = u[i] + kick * accel
        du_dt[i] = accel


# ---------------------------------------------------------------------------
# Fast path: banded neighbour table, weights precomputed
# ---------------------------------------------------------------------------

_BAND_CACHE = {}
_WEIGHT_FUNCS = {}


def band_weight(column_major: bool):
    """The device function ``weight(table, i, k)``: band entry k of particle i in either layout."""
    CM = bool(column_major)
    if CM not in _WEIGHT_FUNCS:

        @wp.func
        def weight(table: wp.array2d(dtype=Any), i: int, k: int):
            if wp.static(CM):
                return table[k, i]
            return table[i, k]

        _WEIGHT_FUNCS[CM] = weight
    return _WEIGHT_FUNCS[CM]


def make_band_kernels(width: int, half: int, column_major: bool, linear: bool = False, diffuse: bool = False,
                      antuono: bool = False):
    """The (continuity, momentum) kernels for a neighbour band ``width`` wide.

    In 1D, with particles sorted by x, the neighbours of i lie in the ``width``
    indices centred on i (:func:`band_start`; entries that are not neighbours,
    i itself included, carry weight 0). The compile-time width lets the
    compiler unroll the loop. ``column_major`` stores weight k of particle i at
    [k, i]: adjacent GPU threads then read adjacent words; the CPU, one thread
    streaming a whole row, prefers [i, k]. ``linear``, ``diffuse`` and
    ``antuono`` compile in the accuracy options of accuracy.py (linearised
    rates; density diffusion, in Antuono's form); all off is the paper's scheme.
    """
    key = (int(width), int(half), bool(column_major), bool(linear), bool(diffuse), bool(diffuse and antuono))
    if key in _BAND_CACHE:
        return _BAND_CACHE[key]
    W, H, LIN, DIF, ANT = key[0], key[1], int(key[3]), key[4], key[5]
    weight = band_weight(key[2])

    @wp.kernel(module="unique")
    def continuity_band(m_dwdx: wp.array2d(dtype=Any), lap_w: wp.array2d(dtype=Any), lapx_w: wp.array2d(dtype=Any),
                        grad: wp.array(dtype=Any),
                        drho_in: wp.array(dtype=Any), inv_rho_in: wp.array(dtype=Any), u: wp.array(dtype=Any),
                        x: wp.array(dtype=Any), zone_of: wp.array(dtype=wp.int32),
                        zones: wp.array2d(dtype=wp.float64), clock: wp.array(dtype=wp.int32), dt64: wp.float64,
                        rho0: Any, c0: Any, dt: Any,
                        drho_out: wp.array(dtype=Any), inv_rho_out: wp.array(dtype=Any),
                        pr_out: wp.array(dtype=Any)):
        """δρ^{n+1} = δρ^n + dt · eq. (4)(u^{n+1/2}, δρ^n) over the neighbour band.

        With diffusion, D_i = Σ_j lap_w_ij (δρ_j - δρ_i) [- lapx_w_ij (G_i + G_j)]
        is added (weights from accuracy.FastPathOptions; unused otherwise).
        """
        i = wp.tid()
        s = type(rho0)(0.0)
        diff = type(rho0)(0.0)
        if zone_of[i] < 0:
            ui = u[i]
            di = drho_in[i]
            j0 = band_start(i, u.shape[0], wp.static(H), wp.static(W))
            for k in range(wp.static(W)):
                j = j0 + k
                s += continuity_eq4(inv_rho_in[j], ui - u[j], weight(m_dwdx, i, k))
                if wp.static(DIF):
                    diff += weight(lap_w, i, k) * (drho_in[j] - di)
                if wp.static(ANT):
                    diff -= weight(lapx_w, i, k) * (grad[i] + grad[j])
        t_new = drift_clock(clock, i, dt64)
        drift_or_drive(i, s, diff, wp.static(LIN), drho_in, x, rho0, c0, dt, t_new, zone_of, zones, drho_out,
                       inv_rho_out, pr_out)

    @wp.kernel(module="unique")
    def momentum_band(m_dwdx: wp.array2d(dtype=Any), pr: wp.array(dtype=Any),
                      x: wp.array(dtype=Any), zone_of: wp.array(dtype=wp.int32),
                      zones: wp.array2d(dtype=wp.float64), clock: wp.array(dtype=wp.int32), dt64: wp.float64,
                      kick: Any, u: wp.array(dtype=Any), du_dt: wp.array(dtype=Any)):
        """a^n = eq. (5)(δρ^n);  u += kick · a^n over the neighbour band.

        Reads only δρ-derived values, so updating u in place is race-free. Driven
        particles get the prescribed u at t^n + dt/2, where the loop keeps u.
        """
        i = wp.tid()
        a = type(kick)(0.0)
        if zone_of[i] < 0:
            pri = pr[i]
            j0 = band_start(i, pr.shape[0], wp.static(H), wp.static(W))
            for k in range(wp.static(W)):
                a += momentum_eq5(pri, pr[j0 + k], weight(m_dwdx, i, k))
        t_half = kick_clock(clock, i, dt64)
        kick_or_drive(i, a, x, kick, t_half, zone_of, zones, u, du_dt)

    _BAND_CACHE[key] = (continuity_band, momentum_band)
    return _BAND_CACHE[key]


# ---------------------------------------------------------------------------
# Searching paths: neighbours and ∂W/∂x found in every call
# ---------------------------------------------------------------------------


_SEARCH_CACHE = {}


@wp.func
def search_weight(i: int, j: int, x: wp.array(dtype=Any), radius: Any, kind: int, inv_h: Any, grad_scale: Any,
                  mass: wp.array(dtype=Any)):
    """m_j ∂W_ij/∂x_i if j != i lies within the support (the search returns candidates), else 0."""
    w = type(radius)(0.0)
    if j != i and wp.abs(x[j] - x[i]) < radius:
        w = mass[j] * kernel_dwdx(x[i], x[j], kind, inv_h, grad_scale)
    return w


def make_search_kernels(search: str):
    """The (continuity, momentum) kernels that search in every call: ``hashgrid`` or ``allpairs``.

    ``hashgrid`` queries the ``wp.HashGrid`` ``grid`` built over ``points``;
    ``allpairs`` (the paper's search) tests every particle and ignores both.
    """
    if search in _SEARCH_CACHE:
        return _SEARCH_CACHE[search]
    GRID = search == "hashgrid"

    @wp.kernel(module="unique")
    def continuity_search(grid: wp.uint64, points: wp.array(dtype=Any), radius: Any,
                          kind: int, inv_h: Any, grad_scale: Any, mass: wp.array(dtype=Any),
                          drho_in: wp.array(dtype=Any), inv_rho_in: wp.array(dtype=Any), u: wp.array(dtype=Any),
                          x: wp.array(dtype=Any), zone_of: wp.array(dtype=wp.int32),
                          zones: wp.array2d(dtype=wp.float64), clock: wp.array(dtype=wp.int32), dt64: wp.float64,
                          rho0: Any, c0: Any, dt: Any,
                          drho_out: wp.array(dtype=Any), inv_rho_out: wp.array(dtype=Any),
                          pr_out: wp.array(dtype=Any)):
        """Drift with eq. (4), searching the neighbours and ∂W/∂x in each call."""
        i = wp.tid()
        s = type(rho0)(0.0)
        if zone_of[i] < 0:
            ui = u[i]
            if wp.static(GRID):
                for j in wp.hash_grid_query(grid, points[i], radius):
                    w = search_weight(i, j, x, radius, kind, inv_h, grad_scale, mass)
                    if w != type(w)(0.0):
                        s += continuity_eq4(inv_rho_in[j], ui - u[j], w)
            else:
                for j in range(x.shape[0]):
                    w = search_weight(i, j, x, radius, kind, inv_h, grad_scale, mass)
                    if w != type(w)(0.0):
                        s += continuity_eq4(inv_rho_in[j], ui - u[j], w)
        t_new = drift_clock(clock, i, dt64)
        drift_or_drive(i, s, type(rho0)(0.0), 0, drho_in, x, rho0, c0, dt, t_new, zone_of, zones, drho_out,
                       inv_rho_out, pr_out)

    @wp.kernel(module="unique")
    def momentum_search(grid: wp.uint64, points: wp.array(dtype=Any), radius: Any,
                        kind: int, inv_h: Any, grad_scale: Any, mass: wp.array(dtype=Any), pr: wp.array(dtype=Any),
                        x: wp.array(dtype=Any), zone_of: wp.array(dtype=wp.int32),
                        zones: wp.array2d(dtype=wp.float64), clock: wp.array(dtype=wp.int32), dt64: wp.float64,
                        kick: Any, u: wp.array(dtype=Any), du_dt: wp.array(dtype=Any)):
        """Kick with eq. (5), searching the neighbours and ∂W/∂x in each call."""
        i = wp.tid()
        a = type(kick)(0.0)
        if zone_of[i] < 0:
            pri = pr[i]
            if wp.static(GRID):
                for j in wp.hash_grid_query(grid, points[i], radius):
                    w = search_weight(i, j, x, radius, kind, inv_h, grad_scale, mass)
                    if w != type(w)(0.0):
                        a += momentum_eq5(pri, pr[j], w)
            else:
                for j in range(x.shape[0]):
                    w = search_weight(i, j, x, radius, kind, inv_h, grad_scale, mass)
                    if w != type(w)(0.0):
                        a += momentum_eq5(pri, pr[j], w)
        t_half = kick_clock(clock, i, dt64)
        kick_or_drive(i, a, x, kick, t_half, zone_of, zones, u, du_dt)

    _SEARCH_CACHE[search] = (continuity_search, momentum_search)
    return _SEARCH_CACHE[search]


# ---------------------------------------------------------------------------
# Bookkeeping kernels
# ---------------------------------------------------------------------------


@wp.kernel
def synchronise_velocity(u_half: wp.array(dtype=Any), du_dt: wp.array(dtype=Any), x: wp.array(dtype=Any),
                         zone_of: wp.array(dtype=wp.int32), zones: wp.array2d(dtype=wp.float64),
                         clock: wp.array(dtype=wp.int32), dt64: wp.float64, half_dt: Any,
                         u_out: wp.array(dtype=Any)):
    """u^n = u^{n+1/2} - dt/2 a^n: the velocity at the time level of δρ^n."""
    i = wp.tid()
    z = zone_of[i]
    if z >= 0:
        u_out[i] = type(half_dt)(driven_velocity(zones, z, wp.float64(x[i]), wp.float64(clock[0]) * dt64))
    else:
        u_out[i] = u_half[i] - half_dt * du_dt[i]


ENERGY_CHUNK = 256


@wp.kernel
def acoustic_energy(drho: wp.array(dtype=Any), u: wp.array(dtype=Any), volume: wp.array(dtype=Any),
                    zone_of: wp.array(dtype=wp.int32), rho0: Any, c0: Any,
                    energy: wp.array(dtype=wp.float64), n_bad: wp.array(dtype=wp.int32)):
    """E = Σ_free V_i (ρ0 u_i^2 / 2 + p_i^2 / (2 ρ0 c0^2)) in J/m^2; counts non-finite values.

    Each thread sums ENERGY_CHUNK consecutive particles before one atomic add: a
    single atomic per particle serialises on a GPU (docs/performance.md).
    """
    t = wp.tid()
    n = drho.shape[0]
    e = wp.float64(0.0)
    bad = int(0)
    for i in range(t * ENERGY_CHUNK, wp.min(n, (t + 1) * ENERGY_CHUNK)):
        d = drho[i]
        v = u[i]
        if not (wp.isfinite(d) and wp.isfinite(v)):
            bad += 1
        elif zone_of[i] == -1:  # free (ghosts, -2, mirror free particles: not counted twice)
            p = state_eq6(d, c0)
            e += wp.float64(volume[i] * (type(d)(0.5) * rho0 * v * v + p * p / (type(d)(2.0) * rho0 * c0 * c0)))
    wp.atomic_add(energy, 0, e)
    if bad > 0:
        wp.atomic_add(n_bad, 0, bad)
