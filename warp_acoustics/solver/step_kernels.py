"""The step kernels of the d-dimensional solver, written once over any neighbour structure.

The per-pair summands of physics/equations.py (``pair_continuity``, ``pair_momentum``,
written once for the 1D and the d-dimensional solver) and those below hand
eqs. (4) and (5) (vector form) to a structure's loop (structures/): the
structure decides which j are visited and with which weight
w_ij = m_j ∇_i W_ij, the summand what is summed. With the
loops ``L4`` and ``L5`` the two launches of a leapfrog step are

    drift:  δρ_i^{n+1} = δρ_i^n + dt ρ_i Σ_j (1/ρ_j) (u_i - u_j)·w_ij      (eq. 4, u = u^{n+1/2})
            then 1/ρ_i and p_i/ρ_i^2 (eq. 6) of the new δρ, stored for the kick;
    kick:   a_i = -Σ_j (p_i/ρ_i^2 + p_j/ρ_j^2) w_ij,  u_i^{n+3/2} = u_i^{n+1/2} + dt a_i   (eq. 5)

with ρ_i = ρ0 + δρ_i (the paper) or ρ0 (``linear``, physics/accuracy.py). Point sources
add, after the drift, dt ρ0 Q_s(t^n + dt/2) ŵ_is to δρ_i on the particles near
each source (a volume velocity Q_s injected through the normalised smoothing
weights ŵ_is, Σ_i V_i ŵ_is = 1), and record the work they did on the field so
that the energy guard knows what the sources could supply.

Several media (``multi``: ρ0_i and c0_i per particle, solver.Simulation's
``regions``): the weights are then geometric, w_ij = V_j ∇_i W_ij (m^d/m, the
mass m_j = ρ0_j V_j enters through a per-particle ρ0 array where a form needs
it), and ``form`` (INTERFACE_FORMS) picks the summands:

=============  =================================================================
``paper``      eqs. (4)-(5) with local densities: m_j/ρ_j (u_i - u_j)·∇W and
               -m_j (p_i/ρ_i^2 + p_j/ρ_j^2) ∇W, m_j = ρ0_j V_j
``colagrossi`` the volume form of Colagrossi & Landrini (2003):
               dδρ_i/dt = ρ_i Σ V_j (u_i - u_j)·∇W, du_i/dt = -(1/ρ_i) Σ V_j (p_i + p_j) ∇W
``hu_adams``   Hu & Adams (2006): the same continuity, and the density-weighted
               inter-particle pressure p̃ = (ρ_j p_i + ρ_i p_j)/(ρ_i + ρ_j) in
               du_i/dt = -(2/ρ_i) Σ V_j p̃_ij ∇W (their (V_i^2 + V_j^2)/m_i on equal volumes)
``riemann``    the interface states of the linear acoustic Riemann problem
               between i and j (Z = ρ0 c0): p* = (Z_j p_i + Z_i p_j)/(Z_i + Z_j),
               u* = (Z_i u_i + Z_j u_j)/(Z_i + Z_j), without the dissipative
               jump terms: dδρ_i/dt = 2 ρ_i Σ V_j (u_i - u*)·∇W,
               du_i/dt = -(2/ρ_i) Σ V_j p* ∇W
=============  =================================================================

In one medium colagrossi, hu_adams and riemann are one scheme (p̃ = p* = (p_i + p_j)/2).
Which keeps p and u_n continuous at the interface, and why: docs/interface.md.

Units: δρ kg/m^3, p Pa, u m/s, w kg/m^(d+1) (one medium) or m^(d-1) (several), Q m^d/s,
time float64 s.
"""

from typing import Any

import warp as wp

from warp_acoustics.physics.equations import (ENERGY_CHUNK, inner, momentum_eq5, pair_continuity, pair_continuity_linear,  # noqa: F401
                        pair_momentum, state_eq6, store_density)
from warp_acoustics.model.point_sources import source_strength


# -- several media: the interface forms' summands (w_ij = V_j ∇_i W_ij) ----------

INTERFACE_FORMS = ("paper", "colagrossi", "hu_adams", "riemann")
PAPER, COLAGROSSI, HU_ADAMS, RIEMANN = range(4)


@wp.func
def pair_continuity_volume(i: int, j: int, w: Any, u: wp.array(dtype=Any), unused: wp.array(dtype=Any)):
    """Colagrossi & Landrini / Hu & Adams continuity summand: (u_i - u_j) · V_j ∇_i W_ij."""
    return inner(u[i] - u[j], w)


@wp.func
def pair_continuity_riemann(i: int, j: int, w: Any, u: wp.array(dtype=Any), z: wp.array(dtype=Any)):
    """2 (u_i - u*)·V_j ∇W with u* = (Z_i u_i + Z_j u_j)/(Z_i + Z_j): 2 Z_j/(Z_i + Z_j) (u_i - u_j)·w."""
    zi = z[i]
    zj = z[j]
    return (zj + zj) / (zi + zj) * inner(u[i] - u[j], w)


@wp.func
def pair_momentum_mass(i: int, j: int, w: Any, pr: wp.array(dtype=Any), rho0: wp.array(dtype=Any)):
    """Eq. (5) with local masses m_j = ρ0_j V_j: -(p_i/ρ_i^2 + p_j/ρ_j^2) ρ0_j V_j ∇W."""
    return momentum_eq5(pr[i], pr[j], rho0[j] * w)


@wp.func
def pair_momentum_volume(i: int, j: int, w: Any, p: wp.array(dtype=Any), unused: wp.array(dtype=Any)):
    """Colagrossi & Landrini: -(p_i + p_j) V_j ∇W (the kick multiplies by 1/ρ_i)."""
    return -(p[i] + p[j]) * w


@wp.func
def pair_momentum_hu_adams(i: int, j: int, w: Any, p: wp.array(dtype=Any), inv_rho: wp.array(dtype=Any)):
    """Hu & Adams: -2 p̃ V_j ∇W, p̃ = (ρ_j p_i + ρ_i p_j)/(ρ_i + ρ_j) = (p_i/ρ_i + p_j/ρ_j)/(1/ρ_i + 1/ρ_j)."""
    a = inv_rho[i]
    b = inv_rho[j]
    pt = (p[i] * a + p[j] * b) / (a + b)
    return -(pt + pt) * w


@wp.func
def pair_momentum_riemann(i: int, j: int, w: Any, p: wp.array(dtype=Any), z: wp.array(dtype=Any)):
    """-2 p* V_j ∇W, p* = (Z_j p_i + Z_i p_j)/(Z_i + Z_j) (the kick multiplies by 1/ρ_i)."""
    zi = z[i]
    zj = z[j]
    ps = (zj * p[i] + zi * p[j]) / (zi + zj)
    return -(ps + ps) * w


_CONTINUITY = {PAPER: pair_continuity, COLAGROSSI: pair_continuity_volume, HU_ADAMS: pair_continuity_volume,
               RIEMANN: pair_continuity_riemann}
_MOMENTUM = {PAPER: pair_momentum_mass, COLAGROSSI: pair_momentum_volume, HU_ADAMS: pair_momentum_hu_adams,
             RIEMANN: pair_momentum_riemann}


@wp.func
def store_density_media(i: int, drho: Any, rho0: Any, c0: Any, linear: int, form: int,
                        drho_out: wp.array(dtype=Any), inv_rho_out: wp.array(dtype=Any), pr_out: wp.array(dtype=Any)):
    """Store δρ_i and what the interface form's summands read of particle i (ρ0_i, c0_i its medium's):

    paper: ρ0_i/ρ_i (so that m_i/ρ_i = V_i ρ0_i/ρ_i) and p_i/ρ_i^2; the other forms: 1/ρ_i and p_i.
    """
    rho = rho0 + drho
    if linear != 0:
        rho = rho0
    inv_rho = type(drho)(1.0) / rho
    p = state_eq6(drho, c0)
    drho_out[i] = drho
    if form == 0:
        inv_rho_out[i] = rho0 * inv_rho
        pr_out[i] = p * inv_rho * inv_rho
    else:
        inv_rho_out[i] = inv_rho
        pr_out[i] = p


# The wave of a driven plane-wave zone (solver/zone_kernels.py) at particle e of zone z: by the
# angle-difference formula p = A sin(omega t - φ_e) = A (sin(omega t) cos φ_e - cos(omega t) sin φ_e),
# φ_e = dir k (x_a - x_ref), with (cos φ_e, sin φ_e) stored per particle (float64) and sin, cos of omega t
# evaluated by the thread that updates the particle. The zones' table (zone_kernels.TABLE_COLUMNS):
# A, omega, dir k, x_ref, dir/(ρ0 c0), ρ0, c0.


@wp.func
def zone_times(clock: wp.array(dtype=wp.int32), dt64: wp.float64, kick64: wp.float64, after_kick: int):
    """(t1, t0, t2) of the half step, s (float64), read after the half step's launch set the clock.

    After the drift (clock[1] = n + 1): t1 = t^{n+1}, t0 = t^n, t2 = t1. After a kick of length
    τ = ``kick64`` (clock[0] = n): t1 = t^n + dt/2, t0 = t1 - τ, t2 = t^n.
    """
    t1 = wp.float64(clock[1]) * dt64
    t0 = t1 - dt64
    t2 = t1
    if after_kick != 0:
        t2 = wp.float64(clock[0]) * dt64
        t1 = t2 + wp.float64(0.5) * dt64
        t0 = t1 - kick64
    return wp.vec3d(t1, t0, t2)


@wp.func
def wave_pressure(table: wp.array2d(dtype=wp.float64), z: int, t: wp.float64, cs: wp.vec2d):
    """p = A (sin(omega t) cos φ - cos(omega t) sin φ) of zone z at time ``t``, Pa."""
    w = table[z, 1]
    return table[z, 0] * (wp.sin(w * t) * cs[0] - wp.cos(w * t) * cs[1])


@wp.func
def zone_density(table: wp.array2d(dtype=wp.float64), z: int, t: wp.float64, cs: wp.vec2d, c0: Any):
    """δρ = p(t) / c0^2 of a driven zone's particle (``c0`` in the run's precision: its type is the result's)."""
    return type(c0)(wave_pressure(table, z, t, cs)) / (c0 * c0)


@wp.func
def zone_velocity(table: wp.array2d(dtype=wp.float64), z: int, t: wp.float64, cs: wp.vec2d, axis: Any):
    """u = dir p(t) / (ρ0 c0) e_axis of a driven zone's particle (``axis`` the zone's unit vector, its type the
    result's)."""
    return type(axis[0])(table[z, 4] * wave_pressure(table, z, t, cs)) * axis


_STEP = {}


def make_step_kernels(structure, linear: bool, form: int = -1, driven: bool = False):
    """(drift, kick) for ``structure`` (a structures.* object) and the formulation flag, cached.

    ``form`` -1: one medium (the weights hold m_j); else an index into INTERFACE_FORMS
    (several media, geometric weights, per-particle ρ0, c0 and Z arrays read). The form is
    compiled in, and so is the signature, each kernel taking only what it reads: one medium,
    the drift takes ρ0 and c0 as numbers and 1/ρ (not with the linearised rates, whose
    summand reads nothing of j but u), the kick p alone; several, the drift takes the ρ0 and
    c0 arrays and the array its summand reads of j (ρ0/ρ for paper, Z for riemann, none for
    colagrossi and hu_adams), the kick ρ0 (paper) or 1/ρ (the others) and Z (riemann).

    ``driven`` (one medium only): the particles of driven zones get their wave in the same launches
    (δρ^{n+1} = p(t^{n+1}) / c0^2 in the drift; u^{n+1/2} = u(t^n + dt/2) and du/dt = 2 (u(t^n + dt/2) -
    u(t^n)) / dt in the kick, zone_kernels' drive_density and drive_velocity), read through ``zmap`` (N,):
    each particle's entry in the zones' driven lists (zone, (cos φ, sin φ)), -1 for the others. The values
    are those the separate drive launches write, without their launches (a GPU step at small N costs
    its launches).
    """
    if driven and form >= 0:
        raise ValueError("driven zones in the step kernels are for one medium")
    key = (structure.key, bool(linear), int(form), bool(driven))
    if key in _STEP:
        return _STEP[key]
    Arrays = structure.arrays_type
    vec = wp.types.vector(structure.dim, structure.scalar)
    s = structure.scalar
    MULTI = int(form >= 0)
    FORM = int(form)
    LIN = int(bool(linear))
    if MULTI:
        L4 = structure.loop(_CONTINUITY[FORM])
        L5 = structure.loop(_MOMENTUM[FORM])
    else:
        L4 = structure.loop(pair_continuity_linear if LIN else pair_continuity)
        L5 = structure.loop(pair_momentum)

    if MULTI:
        @wp.func
        def drift_media(i: int, nb: Arrays, drho_in: wp.array(dtype=s), of_j: wp.array(dtype=s),
                        u: wp.array(dtype=vec), clock: wp.array(dtype=wp.int32), rho0_i: wp.array(dtype=s),
                        c0_i: wp.array(dtype=s), dt: s, drho_out: wp.array(dtype=s), inv_rho_out: wp.array(dtype=s),
                        pr_out: wp.array(dtype=s)):
            """δρ^{n+1} = δρ^n + dt · eq. (4) with the form's continuity summand (``of_j``: what it reads of j,
            ρ0/ρ for paper, Z for riemann, unread otherwise), ρ0 and c0 of the particle's own medium; stores
            the form's quantities; clock[1] = n + 1."""
            if i == 0:
                clock[1] = clock[0] + 1
            d = drho_in[i]
            rate = L4(i, nb, u, of_j, s(0.0))
            r0 = rho0_i[i]
            rho_m = r0 + d
            if wp.static(LIN):
                rho_m = r0
            store_density_media(i, d + dt * (rho_m * rate), r0, c0_i[i], LIN, FORM, drho_out, inv_rho_out,
                                pr_out)

        @wp.func
        def kick_media(i: int, nb: Arrays, pr: wp.array(dtype=s), clock: wp.array(dtype=wp.int32), kick_dt: s,
                       scale: wp.array(dtype=s), of_j: wp.array(dtype=s), u: wp.array(dtype=vec),
                       du_dt: wp.array(dtype=vec)):
            """a = eq. (5) with the form's momentum summand (``of_j``: what it reads of j), times ``scale``_i =
            1/ρ_i but for paper; u += kick_dt a; clock[0] = clock[1]."""
            if i == 0:
                clock[0] = clock[1]
            a = L5(i, nb, pr, of_j, vec())
            if wp.static(FORM != PAPER):
                a = scale[i] * a
            u[i] = u[i] + kick_dt * a
            du_dt[i] = a

        if FORM in (PAPER, RIEMANN):  # the continuity summand reads ρ0/ρ (paper) or Z (riemann) of j
            @wp.kernel(module="unique")
            def drift(nb: Arrays, drho_in: wp.array(dtype=s), of_j: wp.array(dtype=s), u: wp.array(dtype=vec),
                      clock: wp.array(dtype=wp.int32), rho0_i: wp.array(dtype=s), c0_i: wp.array(dtype=s), dt: s,
                      drho_out: wp.array(dtype=s), inv_rho_out: wp.array(dtype=s), pr_out: wp.array(dtype=s)):
                """δρ^{n+1} (drift_media), ``of_j`` ρ0/ρ as stored (paper) or Z (riemann)."""
                drift_media(wp.tid(), nb, drho_in, of_j, u, clock, rho0_i, c0_i, dt, drho_out, inv_rho_out, pr_out)
        else:  # colagrossi, hu_adams: (u_i - u_j) · V_j ∇W reads nothing of j but u
            @wp.kernel(module="unique")
            def drift(nb: Arrays, drho_in: wp.array(dtype=s), u: wp.array(dtype=vec),
                      clock: wp.array(dtype=wp.int32), rho0_i: wp.array(dtype=s), c0_i: wp.array(dtype=s), dt: s,
                      drho_out: wp.array(dtype=s), inv_rho_out: wp.array(dtype=s), pr_out: wp.array(dtype=s)):
                """δρ^{n+1} (drift_media) with the volume form's summand (its unused slot given δρ)."""
                drift_media(wp.tid(), nb, drho_in, drho_in, u, clock, rho0_i, c0_i, dt, drho_out, inv_rho_out,
                            pr_out)

        if FORM == PAPER:  # m_j = ρ0_j V_j, no factor 1/ρ_i
            @wp.kernel(module="unique")
            def kick(nb: Arrays, pr: wp.array(dtype=s), clock: wp.array(dtype=wp.int32), kick_dt: s,
                     rho0: wp.array(dtype=s), u: wp.array(dtype=vec), du_dt: wp.array(dtype=vec)):
                """a = eq. (5) with local masses (kick_media, ``rho0`` per particle)."""
                kick_media(wp.tid(), nb, pr, clock, kick_dt, rho0, rho0, u, du_dt)
        elif FORM == RIEMANN:
            @wp.kernel(module="unique")
            def kick(nb: Arrays, pr: wp.array(dtype=s), clock: wp.array(dtype=wp.int32), kick_dt: s,
                     inv_rho: wp.array(dtype=s), z: wp.array(dtype=s), u: wp.array(dtype=vec),
                     du_dt: wp.array(dtype=vec)):
                """a = (1/ρ_i) eq. (5) with p* (kick_media, ``z`` = Z per particle)."""
                kick_media(wp.tid(), nb, pr, clock, kick_dt, inv_rho, z, u, du_dt)
        else:  # colagrossi reads nothing of j but p, hu_adams 1/ρ_j
            @wp.kernel(module="unique")
            def kick(nb: Arrays, pr: wp.array(dtype=s), clock: wp.array(dtype=wp.int32), kick_dt: s,
                     inv_rho: wp.array(dtype=s), u: wp.array(dtype=vec), du_dt: wp.array(dtype=vec)):
                """a = (1/ρ_i) eq. (5) with the form's summand (kick_media, 1/ρ its slot of j)."""
                kick_media(wp.tid(), nb, pr, clock, kick_dt, inv_rho, inv_rho, u, du_dt)
    else:
        @wp.func
        def drift_one(i: int, nb: Arrays, drho_in: wp.array(dtype=s), of_j: wp.array(dtype=s),
                      u: wp.array(dtype=vec), clock: wp.array(dtype=wp.int32), rho0: s, c0: s, dt: s,
                      drho_out: wp.array(dtype=s), inv_rho_out: wp.array(dtype=s), pr_out: wp.array(dtype=s)):
            """δρ^{n+1} = δρ^n + dt · eq. (4) (``of_j``: 1/ρ_j, unread with the linearised rates); stores 1/ρ and
            p/ρ^2; clock[1] = n + 1."""
            if i == 0:
                clock[1] = clock[0] + 1
            d = drho_in[i]
            rate = L4(i, nb, u, of_j, s(0.0))
            if wp.static(LIN):
                d = d + dt * rate  # ρ_i Σ (1/ρ_j) ... with ρ = ρ0 on both sides
            else:
                d = d + dt * ((rho0 + d) * rate)
            store_density(i, d, rho0, c0, LIN, drho_out, inv_rho_out, pr_out)

        if LIN:  # (u_i - u_j) · w_ij reads nothing of j but u
            @wp.kernel(module="unique")
            def drift(nb: Arrays, drho_in: wp.array(dtype=s), u: wp.array(dtype=vec),
                      clock: wp.array(dtype=wp.int32), rho0: s, c0: s, dt: s,
                      drho_out: wp.array(dtype=s), inv_rho_out: wp.array(dtype=s), pr_out: wp.array(dtype=s)):
                """δρ^{n+1} (drift_one) with the linearised rates (the summand's unused slot given δρ)."""
                drift_one(wp.tid(), nb, drho_in, drho_in, u, clock, rho0, c0, dt, drho_out, inv_rho_out, pr_out)
        else:
            @wp.kernel(module="unique")
            def drift(nb: Arrays, drho_in: wp.array(dtype=s), inv_rho_in: wp.array(dtype=s), u: wp.array(dtype=vec),
                      clock: wp.array(dtype=wp.int32), rho0: s, c0: s, dt: s,
                      drho_out: wp.array(dtype=s), inv_rho_out: wp.array(dtype=s), pr_out: wp.array(dtype=s)):
                """δρ^{n+1} (drift_one), 1/ρ_j read."""
                drift_one(wp.tid(), nb, drho_in, inv_rho_in, u, clock, rho0, c0, dt, drho_out, inv_rho_out, pr_out)

        @wp.kernel(module="unique")
        def kick(nb: Arrays, pr: wp.array(dtype=s), clock: wp.array(dtype=wp.int32), kick_dt: s,
                 u: wp.array(dtype=vec), du_dt: wp.array(dtype=vec)):
            """a = eq. (5); u += kick_dt a (dt, or dt/2 at the start); clock[0] = clock[1]."""
            i = wp.tid()
            if i == 0:
                clock[0] = clock[1]
            a = L5(i, nb, pr, pr, vec())
            u[i] = u[i] + kick_dt * a
            du_dt[i] = a

        if driven:
            @wp.func
            def driven_density(i: int, e: int, zone: wp.array(dtype=wp.int32), cs: wp.array(dtype=wp.vec2d),
                               table: wp.array2d(dtype=wp.float64), clock: wp.array(dtype=wp.int32),
                               dt64: wp.float64, drho_out: wp.array(dtype=s), inv_rho_out: wp.array(dtype=s),
                               pr_out: wp.array(dtype=s)):
                # zone_kernels' drive_density; t^{n+1} from clock[0] + 1 (clock[1] is being set in this launch)
                z = zone[e]
                c0z = s(table[z, 6])
                t1 = wp.float64(clock[0] + 1) * dt64
                store_density(i, zone_density(table, z, t1, cs[e], c0z), s(table[z, 5]), c0z, LIN, drho_out,
                              inv_rho_out, pr_out)

            @wp.func
            def drift_driven_one(i: int, nb: Arrays, drho_in: wp.array(dtype=s), inv_rho_in: wp.array(dtype=s),
                                 u: wp.array(dtype=vec), clock: wp.array(dtype=wp.int32), rho0: s, c0: s, dt: s,
                                 zmap: wp.array(dtype=wp.int32), zone: wp.array(dtype=wp.int32),
                                 cs: wp.array(dtype=wp.vec2d), table: wp.array2d(dtype=wp.float64), dt64: wp.float64,
                                 drho_out: wp.array(dtype=s), inv_rho_out: wp.array(dtype=s),
                                 pr_out: wp.array(dtype=s)):
                # drift_one off the zones; a driven zone's particle on its wave (and the clock's new level)
                e = zmap[i]
                if e < 0:
                    drift_one(i, nb, drho_in, inv_rho_in, u, clock, rho0, c0, dt, drho_out, inv_rho_out, pr_out)
                else:
                    driven_density(i, e, zone, cs, table, clock, dt64, drho_out, inv_rho_out, pr_out)
                    if i == 0:
                        clock[1] = clock[0] + 1

            if LIN:
                @wp.kernel(module="unique")
                def drift_driven(nb: Arrays, drho_in: wp.array(dtype=s), u: wp.array(dtype=vec),
                          clock: wp.array(dtype=wp.int32), rho0: s, c0: s, dt: s, zmap: wp.array(dtype=wp.int32),
                          zone: wp.array(dtype=wp.int32), cs: wp.array(dtype=wp.vec2d),
                          table: wp.array2d(dtype=wp.float64), dt64: wp.float64,
                          drho_out: wp.array(dtype=s), inv_rho_out: wp.array(dtype=s), pr_out: wp.array(dtype=s)):
                    """δρ^{n+1} (drift_one, linearised rates), a driven zone's particles on their wave."""
                    drift_driven_one(wp.tid(), nb, drho_in, drho_in, u, clock, rho0, c0, dt, zmap, zone, cs, table,
                                     dt64, drho_out, inv_rho_out, pr_out)
            else:
                @wp.kernel(module="unique")
                def drift_driven(nb: Arrays, drho_in: wp.array(dtype=s), inv_rho_in: wp.array(dtype=s),
                          u: wp.array(dtype=vec), clock: wp.array(dtype=wp.int32), rho0: s, c0: s, dt: s,
                          zmap: wp.array(dtype=wp.int32), zone: wp.array(dtype=wp.int32), cs: wp.array(dtype=wp.vec2d),
                          table: wp.array2d(dtype=wp.float64), dt64: wp.float64,
                          drho_out: wp.array(dtype=s), inv_rho_out: wp.array(dtype=s), pr_out: wp.array(dtype=s)):
                    """δρ^{n+1} (drift_one, 1/ρ_j read), a driven zone's particles on their wave."""
                    drift_driven_one(wp.tid(), nb, drho_in, inv_rho_in, u, clock, rho0, c0, dt, zmap, zone, cs,
                                     table, dt64, drho_out, inv_rho_out, pr_out)

            @wp.kernel(module="unique")
            def kick_driven(nb: Arrays, pr: wp.array(dtype=s), clock: wp.array(dtype=wp.int32), kick_dt: s,
                     zmap: wp.array(dtype=wp.int32), zone: wp.array(dtype=wp.int32), cs: wp.array(dtype=wp.vec2d),
                     table: wp.array2d(dtype=wp.float64), e_axis: wp.array(dtype=vec), dt64: wp.float64,
                     two_over_dt: s, u: wp.array(dtype=vec), du_dt: wp.array(dtype=vec)):
                """a = eq. (5); u += kick_dt a; clock[0] = clock[1]; a driven zone's particles on their wave
                (zone_kernels' drive_velocity: t^n from clock[1], which this launch copies into clock[0])."""
                i = wp.tid()
                if i == 0:
                    clock[0] = clock[1]
                e = zmap[i]
                if e < 0:
                    a = L5(i, nb, pr, pr, vec())
                    u[i] = u[i] + kick_dt * a
                    du_dt[i] = a
                else:
                    z = zone[e]
                    t2 = wp.float64(clock[1]) * dt64
                    t1 = t2 + wp.float64(0.5) * dt64
                    half = zone_velocity(table, z, t1, cs[e], e_axis[z])
                    now = zone_velocity(table, z, t2, cs[e], e_axis[z])
                    u[i] = half
                    du_dt[i] = two_over_dt * (half - now)

            drift, kick = drift_driven, kick_driven

    _STEP[key] = (drift, kick)
    return _STEP[key]


_AUX = {}


def make_aux_kernels(dim: int, scalar, form: int = -1):
    """(derive, synchronise, energy) kernels for vectors of ``dim`` components of ``scalar``, cached.

    ``form`` >= 0: several media (per-particle ρ0 and c0 arrays where one medium's kernels take the
    two numbers; the form's stored quantities).
    """
    key = (dim, scalar, int(form))
    if key in _AUX:
        return _AUX[key]
    vec = wp.types.vector(dim, scalar)
    s = scalar
    MULTI = int(form >= 0)
    FORM = int(form)

    if MULTI:
        @wp.kernel(module="unique")
        def derive(drho: wp.array(dtype=s), rho0_i: wp.array(dtype=s), c0_i: wp.array(dtype=s), linear: int,
                   inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
            """The form's stored quantities from δρ, each particle with its medium's ρ0, c0 (used at the start)."""
            i = wp.tid()
            store_density_media(i, drho[i], rho0_i[i], c0_i[i], linear, FORM, drho, inv_rho, pr)
    else:
        @wp.kernel(module="unique")
        def derive(drho: wp.array(dtype=s), rho0: s, c0: s, linear: int, inv_rho: wp.array(dtype=s),
                   pr: wp.array(dtype=s)):
            """1/ρ and p/ρ^2 from δρ (used at the start)."""
            i = wp.tid()
            store_density(i, drho[i], rho0, c0, linear, drho, inv_rho, pr)

    @wp.kernel(module="unique")
    def synchronise(u_half: wp.array(dtype=vec), du_dt: wp.array(dtype=vec), half_dt: s, u_out: wp.array(dtype=vec)):
        """u^n = u^{n+1/2} - dt/2 a^n."""
        i = wp.tid()
        u_out[i] = u_half[i] - half_dt * du_dt[i]

    MEDIUM = wp.array(dtype=s) if MULTI else s  # several media: each particle's ρ0, c0; one medium: the numbers

    @wp.kernel(module="unique")
    def energy(drho: wp.array(dtype=s), u: wp.array(dtype=vec), volume: wp.array(dtype=s), rho0: MEDIUM,
               c0: MEDIUM, total: wp.array(dtype=wp.float64), n_bad: wp.array(dtype=wp.int32)):
        """E = Σ V_i (ρ0_i |u_i|^2 / 2 + p_i^2 / (2 ρ0_i c0_i^2)), J (per unit length in 2D), ρ0_i, c0_i each
        particle's medium's; counts non-finite values."""
        t = wp.tid()
        n = drho.shape[0]
        e = wp.float64(0.0)
        bad = int(0)
        for i in range(t * ENERGY_CHUNK, wp.min(n, (t + 1) * ENERGY_CHUNK)):
            d = drho[i]
            v = u[i]
            ok = wp.isfinite(d)
            for c in range(wp.static(dim)):
                ok = ok and wp.isfinite(v[c])
            if not ok:
                bad += 1
            else:
                if wp.static(MULTI):
                    r0 = rho0[i]
                    ci = c0[i]
                else:
                    r0 = rho0
                    ci = c0
                p = state_eq6(d, ci)
                e += wp.float64(volume[i] * (s(0.5) * r0 * wp.dot(v, v) + p * p / (s(2.0) * r0 * ci * ci)))
        wp.atomic_add(total, 0, e)
        if bad > 0:
            wp.atomic_add(n_bad, 0, bad)

    _AUX[key] = (derive, synchronise, energy)
    return _AUX[key]


_INJECT = {}


@wp.func
def inject_one(i: int, w: Any, q: wp.float64, dt64: wp.float64, rho0: Any, c0: Any, dt: Any, linear: int,
               volume: wp.array(dtype=Any), drho: wp.array(dtype=Any), inv_rho: wp.array(dtype=Any),
               pr: wp.array(dtype=Any), work: wp.array(dtype=wp.float64)):
    """δρ_i += dt ρ0 Q ŵ_i (one medium: 1/ρ and p/ρ² stored); |work| of the injection added to ``work``:
    dE/dt = V_i p_i Q ŵ_i (E's potential part is V p^2 / (2 rho0 c0^2))."""
    d = drho[i] + dt * (rho0 * type(dt)(q) * w)
    store_density(i, d, rho0, c0, linear, drho, inv_rho, pr)
    wp.atomic_add(work, 0, wp.abs(wp.float64(volume[i] * state_eq6(d, c0) * w) * q * dt64))


@wp.func
def inject_one_media(i: int, w: Any, q: wp.float64, dt64: wp.float64, rho0_i: wp.array(dtype=Any),
                     c0_i: wp.array(dtype=Any), dt: Any, linear: int, form: int, volume: wp.array(dtype=Any),
                     drho: wp.array(dtype=Any), inv_rho: wp.array(dtype=Any), pr: wp.array(dtype=Any),
                     work: wp.array(dtype=wp.float64)):
    """:func:`inject_one` with the particle's own medium (ρ0_i, c0_i) and the interface form's stored quantities."""
    r0 = rho0_i[i]
    c = c0_i[i]
    d = drho[i] + dt * (r0 * type(dt)(q) * w)
    store_density_media(i, d, r0, c, linear, form, drho, inv_rho, pr)
    wp.atomic_add(work, 0, wp.abs(wp.float64(volume[i] * state_eq6(d, c) * w) * q * dt64))


def make_inject_kernel(scalar, form: int = -1):
    """The point-source kernel for ``scalar`` state (model/point_sources.py gives Q(t)), cached.

    ``form`` >= 0: several media (each particle injects with its own ρ0 and c0, arrays where one
    medium's kernel takes the two numbers, and stores the form's quantities, as the drift does).
    """
    key = (scalar, int(form))
    if key in _INJECT:
        return _INJECT[key]

    s = scalar
    MULTI = int(form >= 0)
    FORM = int(form)

    if MULTI:
        @wp.kernel(module="unique")
        def inject(idx: wp.array(dtype=wp.int32), wts: wp.array(dtype=s), table: wp.array2d(dtype=wp.float64),
                   src: int, clock: wp.array(dtype=wp.int32), dt64: wp.float64, rho0_i: wp.array(dtype=s),
                   c0_i: wp.array(dtype=s), dt: s, linear: int, volume: wp.array(dtype=s), drho: wp.array(dtype=s),
                   inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s), work: wp.array(dtype=wp.float64)):
            """δρ_i += dt ρ0_i Q_s(t^n + dt/2) ŵ_is after the drift n -> n+1 (ρ0_i, c0_i the particle's medium's);
            adds |work| done to ``work``."""
            k = wp.tid()
            q = source_strength(table, src, (wp.float64(clock[0]) + wp.float64(0.5)) * dt64)
            inject_one_media(idx[k], wts[k], q, dt64, rho0_i, c0_i, dt, linear, FORM, volume, drho, inv_rho, pr,
                             work)
    else:
        @wp.kernel(module="unique")
        def inject(idx: wp.array(dtype=wp.int32), wts: wp.array(dtype=s), table: wp.array2d(dtype=wp.float64),
                   src: int, clock: wp.array(dtype=wp.int32), dt64: wp.float64, rho0: s, c0: s, dt: s, linear: int,
                   volume: wp.array(dtype=s), drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s),
                   pr: wp.array(dtype=s), work: wp.array(dtype=wp.float64)):
            """δρ_i += dt ρ0 Q_s(t^n + dt/2) ŵ_is after the drift n -> n+1; adds |work| done to ``work``."""
            k = wp.tid()
            q = source_strength(table, src, (wp.float64(clock[0]) + wp.float64(0.5)) * dt64)
            inject_one(idx[k], wts[k], q, dt64, rho0, c0, dt, linear, volume, drho, inv_rho, pr, work)

    _INJECT[key] = inject
    return inject
