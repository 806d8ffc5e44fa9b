"""The paper's SPH equations of linear acoustics as Warp functions and kernels.

Units: positions m, δρ kg/m^3, p Pa, u m/s, masses kg (per unit cross-section in
1D), ∂W/∂x 1/m^2 in 1D. Every function is generic over float32/float64 (``Any``
arguments take the run's precision); time is always float64.

The three equations each live in one function:

* :func:`continuity_eq4` — eq. (4), density-change rate,
* :func:`momentum_eq5`   — eq. (5), pressure-gradient acceleration (with the
  minus sign the printed equation lacks),
* :func:`state_eq6`      — eq. (6), linear equation of state.

They are written over per-particle quantities that change only when δρ does —
1/ρ_j and p_j/ρ_j^2, stored by the kernel that updates δρ — and over the pair
weight m_j ∂W_ij/∂x_i, so that no pair recomputes a division.

The per-pair summands (:func:`pair_continuity`, :func:`pair_momentum`, and the
diffusion's :func:`pair_difference`, :func:`pair_antuono`) hand them to a
neighbour structure's loop, which decides which j are visited and with which
weight (structures/): in 1D the band (structures/band.py, weights precomputed
once — particles do not move in linear acoustics, so neither the neighbours nor
the weights can change; this is the fast path) and the searches
(structures/search1d.py: a ``wp.HashGrid`` or all pairs, ∂W/∂x evaluated in
every call); in 2D and 3D the structures of equations_nd.py. So
:func:`make_step_kernels` writes the 1D drift and kick once for every structure.

Each rate is fused with the leapfrog update that consumes it (drift of δρ, kick
of u); driven particles get the prescribed wave instead. Kernels are typed for
the run's precision when they are made (``x``, read only for the driven phase,
is float64).
"""

from typing import Any

import warp as wp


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


# ---------------------------------------------------------------------------
# The per-pair summands: handed to a neighbour structure's loop (structures/)
# ---------------------------------------------------------------------------
#
# A structure's ``loop(summand)`` sums summand(i, j, w_ij, a, b) over the
# neighbours j of i, w_ij its pair weight (m_j ∇_i W_ij for eqs. (4)-(5); the
# band's other tables for the diffusion), a and b per-particle arrays. Each
# equation is written here once for every structure and dimension.


@wp.func
def pair_continuity(i: int, j: int, w: Any, u: wp.array(dtype=Any), inv_rho: wp.array(dtype=Any)):
    """Summand of eq. (4) for the pair (i, j): (1/ρ_j) (u_i - u_j) · w_ij."""
    return continuity_eq4(inv_rho[j], u[i] - u[j], w)


@wp.func
def pair_continuity_linear(i: int, j: int, w: Any, u: wp.array(dtype=Any), unused: wp.array(dtype=Any)):
    """Summand of eq. (4) with the linearised rates (ρ = ρ0 throughout): ρ_i / ρ_j = 1, so (u_i - u_j) · w_ij.

    Reads no 1/ρ_j: one load per neighbour fewer than :func:`pair_continuity`.
    """
    return continuity_eq4(type(w[0])(1.0), u[i] - u[j], w)


@wp.func
def pair_momentum(i: int, j: int, w: Any, pr: wp.array(dtype=Any), unused: wp.array(dtype=Any)):
    """Summand of eq. (5) for the pair (i, j): -(p_i/ρ_i^2 + p_j/ρ_j^2) w_ij."""
    return momentum_eq5(pr[i], pr[j], w)


@wp.func
def pair_difference(i: int, j: int, w: Any, f: wp.array(dtype=Any), unused: wp.array(dtype=Any)):
    """w_ij (f_j - f_i): with the Laplacian weights the diffusion's δρ term (accuracy.py),
    2 ν V_j (-W'/r) (δρ_j - δρ_i); with the gradient weights L_i V_j ∂W_ij/∂x_i the corrected
    density gradient G_i of Antuono's form."""
    return w * (f[j] - f[i])


@wp.func
def pair_antuono(i: int, j: int, w: Any, grad: wp.array(dtype=Any), unused: wp.array(dtype=Any)):
    """Antuono's correction of the diffusion, -w_ij (G_i + G_j) with w_ij = ν V_j ∂W_ij/∂x_i (accuracy.py)."""
    return -(w * (grad[i] + grad[j]))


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
# The step kernels, written once for every 1D neighbour structure
# ---------------------------------------------------------------------------

_STEP = {}


def make_step_kernels(structure, linear: bool = False, diffuse: bool = False, antuono: bool = False):
    """(continuity, momentum): the drift and kick kernels over ``structure``'s loop, cached.

    ``structure`` is a 1D neighbour structure (structures.band.Band, structures.search1d.Search):
    it decides which j are visited and with which weight; the summands above say what is
    summed. The kernels are typed for the structure's precision; ``x`` (float64) is read only
    for the driven particles' phase. ``linear``, ``diffuse`` and ``antuono`` compile in the
    accuracy options of accuracy.py (linearised rates; density diffusion, in Antuono's form),
    whose tables ``lap``, ``lapx`` come in the structure's layout (unread when off); all off
    is the paper's scheme.
    """
    key = (structure.key, bool(linear), bool(diffuse), bool(diffuse and antuono))
    if key in _STEP:
        return _STEP[key]
    LIN, DIF, ANT = int(key[1]), key[2], key[3]
    Arrays = structure.arrays_type
    s = structure.scalar
    L4 = structure.loop(pair_continuity)
    L5 = structure.loop(pair_momentum)
    LD = structure.loop(pair_difference) if DIF else L4
    LA = structure.loop(pair_antuono) if ANT else L4

    @wp.kernel(module="unique")
    def continuity(nb: Arrays, lap: Arrays, lapx: Arrays, grad: wp.array(dtype=s),
                   drho_in: wp.array(dtype=s), inv_rho_in: wp.array(dtype=s), u: wp.array(dtype=s),
                   x: wp.array(dtype=wp.float64), zone_of: wp.array(dtype=wp.int32),
                   zones: wp.array2d(dtype=wp.float64), clock: wp.array(dtype=wp.int32), dt64: wp.float64,
                   rho0: s, c0: s, dt: s,
                   drho_out: wp.array(dtype=s), inv_rho_out: wp.array(dtype=s), pr_out: wp.array(dtype=s)):
        """δρ^{n+1} = δρ^n + dt · eq. (4)(u^{n+1/2}, δρ^n) over the neighbours.

        With diffusion, D_i = Σ_j lap_ij (δρ_j - δρ_i) [- Σ_j lapx_ij (G_i + G_j)]
        is added (tables from accuracy.FastPathOptions).
        """
        i = wp.tid()
        rate = s(0.0)
        diff = s(0.0)
        if zone_of[i] < 0:
            rate = L4(i, nb, u, inv_rho_in, s(0.0))
            if wp.static(DIF):
                diff = LD(i, lap, drho_in, drho_in, s(0.0))
            if wp.static(ANT):
                diff = diff + LA(i, lapx, grad, grad, s(0.0))
        t_new = drift_clock(clock, i, dt64)
        drift_or_drive(i, rate, diff, wp.static(LIN), drho_in, x, rho0, c0, dt, t_new, zone_of, zones, drho_out,
                       inv_rho_out, pr_out)

    @wp.kernel(module="unique")
    def momentum(nb: Arrays, pr: wp.array(dtype=s), x: wp.array(dtype=wp.float64),
                 zone_of: wp.array(dtype=wp.int32), zones: wp.array2d(dtype=wp.float64),
                 clock: wp.array(dtype=wp.int32), dt64: wp.float64, kick: s, u: wp.array(dtype=s),
                 du_dt: wp.array(dtype=s)):
        """a^n = eq. (5)(δρ^n);  u += kick · a^n over the neighbours.

        Reads only δρ-derived values, so updating u in place is race-free. Driven
        particles get the prescribed u at t^n + dt/2, where the loop keeps u.
        """
        i = wp.tid()
        a = s(0.0)
        if zone_of[i] < 0:
            a = L5(i, nb, pr, pr, s(0.0))
        t_half = kick_clock(clock, i, dt64)
        kick_or_drive(i, a, x, kick, t_half, zone_of, zones, u, du_dt)

    _STEP[key] = (continuity, momentum)
    return _STEP[key]

# ---------------------------------------------------------------------------
# Bookkeeping kernels
# ---------------------------------------------------------------------------


# ---------------------------------------------------------------------------
# Bookkeeping kernels
# ---------------------------------------------------------------------------

ENERGY_CHUNK = 256
_AUX = {}


def make_aux_kernels(scalar) -> dict:
    """``derive`` (1/ρ and p/ρ^2 from δρ), ``synchronise`` (u^n) and ``energy`` (the guard's sum) for
    state in ``scalar`` (``x`` float64, read for the driven phase), cached."""
    if scalar in _AUX:
        return _AUX[scalar]
    s = scalar

    @wp.kernel(module="unique")
    def derive(drho: wp.array(dtype=s), rho0: s, c0: s, linear: int, inv_rho: wp.array(dtype=s),
               pr: wp.array(dtype=s)):
        """1/ρ and p/ρ^2 from δρ (used once, at the start)."""
        i = wp.tid()
        store_density(i, drho[i], rho0, c0, linear, drho, inv_rho, pr)

    @wp.kernel(module="unique")
    def synchronise(u_half: wp.array(dtype=s), du_dt: wp.array(dtype=s), x: wp.array(dtype=wp.float64),
                    zone_of: wp.array(dtype=wp.int32), zones: wp.array2d(dtype=wp.float64),
                    clock: wp.array(dtype=wp.int32), dt64: wp.float64, half_dt: s, u_out: wp.array(dtype=s)):
        """u^n = u^{n+1/2} - dt/2 a^n: the velocity at the time level of δρ^n."""
        i = wp.tid()
        z = zone_of[i]
        if z >= 0:
            u_out[i] = s(driven_velocity(zones, z, x[i], wp.float64(clock[0]) * dt64))
        else:
            u_out[i] = u_half[i] - half_dt * du_dt[i]

    @wp.kernel(module="unique")
    def energy(drho: wp.array(dtype=s), u: wp.array(dtype=s), volume: wp.array(dtype=s),
               zone_of: wp.array(dtype=wp.int32), rho0: s, c0: s,
               total: wp.array(dtype=wp.float64), n_bad: wp.array(dtype=wp.int32)):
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
                e += wp.float64(volume[i] * (s(0.5) * rho0 * v * v + p * p / (s(2.0) * rho0 * c0 * c0)))
        wp.atomic_add(total, 0, e)
        if bad > 0:
            wp.atomic_add(n_bad, 0, bad)

    _AUX[scalar] = dict(derive=derive, synchronise=synchronise, energy=energy)
    return _AUX[scalar]


_TYPED = {}


def typed(kernel, scalar):
    """The overload of a generic kernel with every ``Any`` (a scalar, or an array's dtype) taken as ``scalar``.

    For the kernels other modules define generically (boundaries.py, probes.py), resolved
    once by their annotations' types, so that no launch matches types.
    """
    if not kernel.is_generic:
        return kernel
    key = (kernel.key, scalar)
    if key not in _TYPED:
        types = []
        for a in kernel.adj.args:
            t = a.type
            if t is Any:
                types.append(scalar)
            elif wp.types.is_array(t) and t.dtype is Any:
                types.append(wp.array(dtype=scalar, ndim=t.ndim))
            else:
                types.append(t)
        _TYPED[key] = wp.overload(kernel, types)
    return _TYPED[key]
