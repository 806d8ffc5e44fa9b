"""The step kernels of the d-dimensional solver, written once over any neighbour structure.

The per-pair summands below hand eqs. (4) and (5) of equations.py (vector form)
to a structure's loop (structures/): the structure decides which j are visited
and with which weight w_ij = m_j ∇_i W_ij, the summand what is summed. With the
loops ``L4`` and ``L5`` the two launches of a leapfrog step are

    drift:  δρ_i^{n+1} = δρ_i^n + dt ρ_i Σ_j (1/ρ_j) (u_i - u_j)·w_ij      (eq. 4, u = u^{n+1/2})
            then 1/ρ_i and p_i/ρ_i^2 (eq. 6) of the new δρ, stored for the kick;
    kick:   a_i = -Σ_j (p_i/ρ_i^2 + p_j/ρ_j^2) w_ij,  u_i^{n+3/2} = u_i^{n+1/2} + dt a_i   (eq. 5)

with ρ_i = ρ0 + δρ_i (the paper) or ρ0 (``linear``, accuracy.py). Point sources
add, after the drift, dt ρ0 Q_s(t^n + dt/2) ŵ_is to δρ_i on the particles near
each source (a volume velocity Q_s injected through the normalised smoothing
weights ŵ_is, Σ_i V_i ŵ_is = 1), and record the work they did on the field so
that the energy guard knows what the sources could supply.

Units: δρ kg/m^3, p Pa, u m/s, w kg/m^(d+1), Q m^d/s, time float64 s.
"""

from typing import Any

import warp as wp

from .equations import continuity_eq4, momentum_eq5, state_eq6, store_density

ENERGY_CHUNK = 256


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


_STEP = {}


def make_step_kernels(structure, linear: bool):
    """(drift, kick) for ``structure`` (a structures.* object) and the formulation flag, cached."""
    key = (structure.key, bool(linear))
    if key in _STEP:
        return _STEP[key]
    Arrays = structure.arrays_type
    vec = wp.types.vector(structure.dim, structure.scalar)
    s = structure.scalar
    LIN = int(bool(linear))
    L4 = structure.loop(pair_continuity_linear if LIN else pair_continuity)
    L5 = structure.loop(pair_momentum)

    @wp.kernel(module="unique")
    def drift(nb: Arrays, drho_in: wp.array(dtype=s), inv_rho_in: wp.array(dtype=s), u: wp.array(dtype=vec),
              clock: wp.array(dtype=wp.int32), rho0: s, c0: s, dt: s,
              drho_out: wp.array(dtype=s), inv_rho_out: wp.array(dtype=s), pr_out: wp.array(dtype=s)):
        """δρ^{n+1} = δρ^n + dt · eq. (4); stores 1/ρ and p/ρ^2; clock[1] = n + 1."""
        i = wp.tid()
        if i == 0:
            clock[1] = clock[0] + 1
        rate = L4(i, nb, u, inv_rho_in, s(0.0))
        d = drho_in[i]
        if wp.static(LIN):
            d = d + dt * rate  # ρ_i Σ (1/ρ_j) ... with ρ = ρ0 on both sides
        else:
            d = d + dt * ((rho0 + d) * rate)
        store_density(i, d, rho0, c0, LIN, drho_out, inv_rho_out, pr_out)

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

    _STEP[key] = (drift, kick)
    return _STEP[key]


_AUX = {}


def make_aux_kernels(dim: int, scalar):
    """(derive, synchronise, energy) kernels for vectors of ``dim`` components of ``scalar``, cached."""
    key = (dim, scalar)
    if key in _AUX:
        return _AUX[key]
    vec = wp.types.vector(dim, scalar)
    s = scalar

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

    @wp.kernel(module="unique")
    def energy(drho: wp.array(dtype=s), u: wp.array(dtype=vec), volume: wp.array(dtype=s), rho0: s, c0: s,
               total: wp.array(dtype=wp.float64), n_bad: wp.array(dtype=wp.int32)):
        """E = Σ V_i (ρ0 |u_i|^2 / 2 + p_i^2 / (2 ρ0 c0^2)), J (per unit length in 2D); counts non-finite values."""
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
                p = state_eq6(d, c0)
                e += wp.float64(volume[i] * (s(0.5) * rho0 * wp.dot(v, v) + p * p / (s(2.0) * rho0 * c0 * c0)))
        wp.atomic_add(total, 0, e)
        if bad > 0:
            wp.atomic_add(n_bad, 0, bad)

    _AUX[key] = (derive, synchronise, energy)
    return _AUX[key]


_INJECT = {}


def make_inject_kernel(scalar):
    """The point-source kernel for ``scalar`` state (point_sources.py gives Q(t)), cached."""
    if scalar in _INJECT:
        return _INJECT[scalar]
    from .point_sources import source_strength

    s = scalar

    @wp.kernel(module="unique")
    def inject(idx: wp.array(dtype=wp.int32), wts: wp.array(dtype=s), table: wp.array2d(dtype=wp.float64),
               src: int, clock: wp.array(dtype=wp.int32), dt64: wp.float64, rho0: s, c0: s, dt: s, linear: int,
               volume: wp.array(dtype=s), drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s),
               pr: wp.array(dtype=s), work: wp.array(dtype=wp.float64)):
        """δρ_i += dt ρ0 Q_s(t^n + dt/2) ŵ_is after the drift n -> n+1; adds |work| done to ``work``."""
        k = wp.tid()
        i = idx[k]
        q = source_strength(table, src, (wp.float64(clock[0]) + wp.float64(0.5)) * dt64)
        d = drho[i] + dt * (rho0 * s(q) * wts[k])
        store_density(i, d, rho0, c0, linear, drho, inv_rho, pr)
        # dE/dt of the injection: V_i p_i Q ŵ_i (E's potential part is V p^2 / (2 rho0 c0^2))
        wp.atomic_add(work, 0, wp.abs(wp.float64(volume[i] * state_eq6(d, c0) * wts[k]) * q * dt64))

    _INJECT[scalar] = inject
    return inject
