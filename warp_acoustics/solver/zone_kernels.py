"""Plane-wave source zones in d dimensions (d = 1, 2, 3): driven and transparent.

A zone (sources.SourceZone) is the 1D zone in a slab across the box: the particles
with x_min <= x_a < x_max (x_a = x[axis]; the end facing the domain open, see
SourceZone.contains) carry the plane wave

    p(x, t) = A sin(omega t - dir k (x_a - x_ref)),  δρ = p / c0^2,  u = dir p / (rho0 c0) e_axis,

k = omega / c0, with ρ0 and c0 of the medium the zone lies in. It enters a 2D duct
(periodic or rigid-walled across) or a 3D pipe as the 1D scene's wave does a pipe.

Two kinds, as in 1D:

* driven (a plain SourceZone, the paper's): the zone's particles get the prescribed
  state at their time levels, δρ^{n+1} = p(t^{n+1}) / c0^2 after the drift and
  u^{n+1/2} = u(t^{n+1/2}) after the kick. The kick stores du/dt = 2 (u(t^{n+1/2}) -
  u(t^n)) / dt so that the solver's synchronised velocity u^{n+1/2} - dt/2 du/dt is the
  wave's u(t^n);
* transparent (:class:`TransparentZone`, a SourceZone with a grading Profile): the
  particles evolve with the equations and relax towards the wave, s -> s_in + a (s - s_in)
  + b (dt rate - Δs_in) for s = δρ and u after each drift and kick (a = e^{-σ τ},
  b = e^{-σ τ/2} over a half step of length τ), σ graded by the profile from 0 at the
  entry x_ref to its largest at the outer end (boundaries.zone_relaxation_rate); the
  particles within one kernel support of the outer end stay driven (their neighbourhood
  is cut by the end of the particle set), as in model/boundaries.py. The difference from the
  incoming wave obeys the damped equations of a layer, so the zone drives its wave and
  lets the waves from inside leave.

Why a wrapper and not a flag on SourceZone: the 1D stack makes all of a run's zones
transparent at once (boundaries.Boundaries(transparent=Profile)); a field on the zone
that the 1D solver would have to ignore would let the two stacks read one zone two
ways. TransparentZone carries what transparency needs, the grading, and nothing else.

The launches run over the zones' particles only (two index lists: driven, relaxed),
one per half step and kind, each thread evaluating sin and cos of omega t for its
particle (see the kernels' section), so their cost follows the zones' share of the
particles and no launch is spent on the phases alone.

Energy: a zone feeds at most its wave's intensity bound A^2 / (ρ0 c0) times its
cross-section S (the box's extent across the axis; 1 in 1D) per second, and holds at
most A^2 / (ρ0 c0^2) V_zone (:meth:`Zones.supplied`): the guard's bound adds both.
"""

from dataclasses import dataclass, field, replace
from typing import Any, Sequence

import numpy as np
import warp as wp

from warp_acoustics.model.boundaries import Layer, Profile, Wall, zone_profile, zone_relaxation_rate
from warp_acoustics.physics.equations import store_density
from warp_acoustics.solver.step_kernels import (store_density_media, wave_pressure, zone_density, zone_times,
                                                 zone_velocity)
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.sources import SourceZone
from warp_acoustics import validation

#: columns of the zones' table: A, omega, dir k, x_ref, dir/(rho0 c0) (sources.zone_table's), then rho0, c0
TABLE_COLUMNS = 7


@dataclass(frozen=True)
class TransparentZone:
    """A source zone that relaxes towards its wave instead of prescribing it (module docstring).

    Attributes:
        zone: the SourceZone (slab, wave, axis).
        profile: the relaxation's grading σ(depth) over the zone's width (boundaries.Profile;
            default boundaries.zone_profile(), the 1D zones').
    """

    zone: SourceZone
    profile: Profile = field(default_factory=zone_profile)

    def __post_init__(self):
        validation.instance("zone", self.zone, SourceZone)
        validation.instance("profile", self.profile, Profile)


def _split(zones):
    """(SourceZone, Profile or None) per entry; ConfigError for anything else."""
    if isinstance(zones, (str, bytes)) or not hasattr(zones, "__iter__"):
        raise ConfigError("zones", f"must be a sequence of SourceZone or TransparentZone, got {zones!r}")
    out = []
    for z in zones:
        if isinstance(z, TransparentZone):
            out.append((z.zone, z.profile))
        elif isinstance(z, SourceZone):
            out.append((z, None))
        else:
            raise ConfigError("zones", f"must hold SourceZone or TransparentZone, got {type(z).__name__}")
    return out


def check_boundaries(zones, walls: Sequence[Wall], layers: Sequence[Layer], radius: float) -> None:
    """Refuse walls and layers that cannot coexist with the zones (one line each, with the reason).

    A wall normal to a zone's axis may not lie inside the zone or within a kernel support of
    it; a rigid wall along the axis (a duct wall) keeps the plane wave exact (u·n = 0 there),
    a pressure-release one does not (the wave's p is not 0 on it). A layer normal to the axis
    may not overlap the zone; one along the axis crosses the zone's slab and would damp its wave.
    """
    if any(not isinstance(w, Wall) for w in walls):
        raise ConfigError("zones", "plane-wave source zones are slabs across a box closed by plane walls; an "
                          "interpolated-ghost wall (a shaped domain) takes none")
    for k, (z, _) in enumerate(_split(zones)):
        for w in walls:
            if w.axis == z.axis:
                if z.x_min - radius < w.position < z.x_max + radius:
                    raise ConfigError("wall position", f"{w.position} m lies inside source zone {k} [{z.x_min}, "
                                      f"{z.x_max}] m on axis {z.axis} or within a kernel support ({radius:.4g} m) "
                                      "of it; move the wall or the zone")
            elif w.kind != "rigid":
                raise ConfigError("wall kind", f"a {w.kind} wall along source zone {k}'s axis {z.axis}: the zone's "
                                  "plane wave has p != 0 on it, so it is no wave of that duct; use rigid walls")
        for layer in layers:
            if layer.axis != z.axis:
                raise ConfigError("layers", f"the layer on axis {layer.axis} crosses source zone {k} (a slab across "
                                  f"the box along axis {z.axis}) and would damp the wave the zone prescribes")
            lo, hi = (layer.start, layer.start + layer.thickness) if layer.side == "high" else \
                (layer.start - layer.thickness, layer.start)
            if lo < z.x_max and z.x_min < hi:
                raise ConfigError("thickness", f"the absorbing layer [{lo:g}, {hi:g}] m overlaps source zone {k} "
                                  f"[{z.x_min}, {z.x_max}] m on axis {z.axis}")


@dataclass
class PreparedZones:
    """The zones' particles and waves, on the host.

    Attributes:
        zones: the SourceZones (transparent ones unwrapped), Z of them.
        table: (Z, TABLE_COLUMNS) float64: A, omega, dir k, x_ref, dir/(ρ0 c0), ρ0, c0.
        axes: (Z,) int, each zone's axis.
        driven, driven_zone: indices of the driven particles and their zone, int32.
        relaxed, relaxed_zone, sigma: the relaxed particles, their zone, σ (1/s).
        area, volume: (Z,) cross-section (m^(d-1); 1 in 1D) and particle volume (m^d) of each zone.
    """

    zones: tuple
    table: np.ndarray
    axes: np.ndarray
    driven: np.ndarray
    driven_zone: np.ndarray
    relaxed: np.ndarray
    relaxed_zone: np.ndarray
    sigma: np.ndarray
    area: np.ndarray
    volume: np.ndarray


def prepare_zones(zones, x: np.ndarray, volume: np.ndarray, box, dx: float, radius: float, rho0_i: np.ndarray,
                  c0_i: np.ndarray) -> PreparedZones:
    """Find each zone's particles among ``x`` (N, d), grade the transparent ones; ConfigError on bad zones."""
    entries = _split(zones)
    n, d = x.shape
    owner = np.full(n, -1, dtype=np.int64)
    rows, drv, drv_z, rel, rel_z, sig, area, vol = [], [], [], [], [], [], [], []
    lo_box, hi_box = np.asarray(box.lo, dtype=np.float64), np.asarray(box.hi, dtype=np.float64)
    for k, (z, profile) in enumerate(entries):
        a = z.axis
        if a >= d:
            raise ConfigError("zone axis", f"zone {k}'s axis {a} does not exist in {d} dimension(s); allowed 0 to "
                              f"{d - 1}")
        if box.periodic[a]:
            raise ConfigError("zone axis", f"zone {k}'s axis {a} is periodic: a source zone stands at an open end "
                              "of the particle set; make that axis open")
        if z.x_max < lo_box[a] or z.x_min > hi_box[a]:
            raise ConfigError("zones", f"source zone {k} [{z.x_min}, {z.x_max}] m lies outside the box "
                              f"[{lo_box[a]:g}, {hi_box[a]:g}] m along axis {a}")
        xa = x[:, a]
        inside = z.contains(xa)
        if not np.any(inside):
            raise ConfigError("zones", f"source zone {k} [{z.x_min}, {z.x_max}] m holds no particle at dx = {dx:g} "
                              "m; refine dx or widen the zone")
        if np.any(owner[inside] >= 0):
            raise ConfigError("zones", f"source zones {int(owner[inside].max())} and {k} overlap")
        owner[inside] = k
        width = float(xa[inside].max() - xa[inside].min()) + dx
        if width < radius:
            raise ConfigError("zones", f"source zone {k} is {width:.4g} m wide, less than the kernel support "
                              f"{radius:.4g} m; widen it or reduce h")
        outer = z.x_min if z.direction > 0 else z.x_max
        end = xa.min() if z.direction > 0 else xa.max()
        if z.direction * (end - outer) < -0.5 * dx:  # a jittered end particle may stand up to dx / 2 outside
            raise ConfigError("zones", f"source zone {k}'s outer end {outer} m lies inside the particle set (which "
                              f"ends at {end:g} m on axis {a}): a zone stands at an end of the set; move it there")
        r0, c0 = np.unique(rho0_i[inside]), np.unique(c0_i[inside])
        if r0.size > 1 or c0.size > 1:
            raise ConfigError("zones", f"source zone {k} straddles media (rho0 or c0 differ inside it): its plane "
                              "wave (k = omega / c0) holds in one medium; keep the zone inside one region")
        r0, c0 = float(r0[0]), float(c0[0])
        rows.append([z.amplitude, z.omega, z.direction * z.omega / c0, z.x_ref, z.direction / (r0 * c0), r0, c0])
        idx = np.flatnonzero(inside)
        if profile is None:
            drv.append(idx)
            drv_z.append(np.full(idx.size, k))
        else:
            relax = np.abs(xa[idx] - outer) >= radius  # the outer kernel support stays driven
            if not np.any(relax):
                raise ConfigError("zones", f"transparent zone {k} is {width:.4g} m wide: its outer kernel support "
                                  f"({radius:.4g} m) stays driven and leaves no particle to relax; widen it")
            drv.append(idx[~relax])
            drv_z.append(np.full(int((~relax).sum()), k))
            rel.append(idx[relax])
            rel_z.append(np.full(int(relax.sum()), k))
            sig.append(zone_relaxation_rate(xa[idx[relax]], z, profile, c0))
        across = [box.hi[b] - box.lo[b] for b in range(d) if b != a]
        area.append(float(np.prod(across)) if across else 1.0)
        vol.append(float(volume[inside].sum()))
    cat = lambda parts, dtype: (np.concatenate(parts) if parts else np.zeros(0)).astype(dtype)  # noqa: E731
    return PreparedZones(tuple(z for z, _ in entries), np.asarray(rows, dtype=np.float64).reshape(-1, TABLE_COLUMNS),
                         np.asarray([z.axis for z, _ in entries], dtype=np.int64), cat(drv, np.int32),
                         cat(drv_z, np.int32), cat(rel, np.int32), cat(rel_z, np.int32), cat(sig, np.float64),
                         np.asarray(area), np.asarray(vol))


def restrict_zones(prepared: PreparedZones, loc: np.ndarray, keep: np.ndarray) -> PreparedZones:
    """The zones' entries of the particles ``keep`` marks, renumbered by ``loc``: a subset's zones.

    ``keep`` bool (N,) and ``loc`` int (N,) (each kept particle's index in the subset) over the
    particles the zones were found among. The entries keep their order and their per-particle
    values (zone, σ); the zones themselves (table, axes, area, volume) stay whole, so
    :meth:`Zones.supplied` of the subset is still the whole zones' bound, counted once
    (parallel/ranks.py: an MPI rank's share).
    """
    keep = np.asarray(keep, dtype=bool)
    loc = np.asarray(loc, dtype=np.int64)

    def cut(idx, *per_entry):
        sel = keep[idx]
        if np.any(loc[idx[sel]] < 0):
            raise ValueError("a kept zone particle has no index in the subset")
        return (loc[idx[sel]].astype(np.int32),) + tuple(a[sel] for a in per_entry)

    driven, driven_zone = cut(prepared.driven, prepared.driven_zone)
    relaxed, relaxed_zone, sigma = cut(prepared.relaxed, prepared.relaxed_zone, prepared.sigma)
    return replace(prepared, driven=driven, driven_zone=driven_zone, relaxed=relaxed, relaxed_zone=relaxed_zone,
                   sigma=sigma)


# ---------------------------------------------------------------------------
# Device kernels
# ---------------------------------------------------------------------------
#
# The wave at particle e of zone z and time t is, by the angle-difference formula,
#     p = A sin(omega t - φ_e) = A (sin(omega t) cos φ_e - cos(omega t) sin φ_e),  φ_e = dir k (x_a - x_ref),
# so (cos φ_e, sin φ_e) are stored once per particle (float64, on the host) and each thread evaluates
# sin and cos of omega t at the half step's time levels (step_kernels.zone_times) in the launch that updates
# its particle: no launch of its own for the phases (on a GPU a step's cost at small N is its launches).
# With one medium the driven particles get their wave inside the drift and the kick themselves
# (step_kernels.make_step_kernels(driven=True), :meth:`Zones.fold_driven`): the drive launches below
# then serve several media and the runs that add to δρ after the drift (diffusion, point sources).


@wp.func
def relaxed_update(old: Any, rate_part: Any, goal_old: Any, goal_new: Any, a: Any, b: Any):
    """s^{n+1} = goal^{n+1} + a (s^n - goal^n) + b (dt rate - Δgoal): the damped update of s - goal."""
    return goal_new + a * (old - goal_old) + b * (rate_part - (goal_new - goal_old))


_KERNELS = {}


def make_zone_kernels(dim: int, scalar, form: int = -1) -> dict:
    """drive_density, drive_velocity, relax_density, relax_velocity for ``dim``-vectors of ``scalar``, cached.

    Each reads its particles' (cos φ, sin φ) (``cs``) and evaluates the wave at the half step's times
    (:func:`zone_times`: ``clock``, dt, the kick's length). ``form`` >= 0: several media, δρ stored with the interface form's
    quantities (step_kernels.store_density_media), as the drift stores them.
    """
    key = (dim, scalar, int(form))
    if key in _KERNELS:
        return _KERNELS[key]
    s = scalar
    vec = wp.types.vector(dim, s)
    MULTI = int(form >= 0)
    FORM = int(form)

    @wp.func
    def store(i: int, d: s, r0: s, c0: s, linear: int, drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s),
              pr: wp.array(dtype=s)):
        # δρ_i with what the step reads of it: one medium's (store_density) or the interface form's
        if wp.static(MULTI):
            store_density_media(i, d, r0, c0, linear, FORM, drho, inv_rho, pr)
        else:
            store_density(i, d, r0, c0, linear, drho, inv_rho, pr)

    @wp.kernel(module="unique")
    def drive_density(index: wp.array(dtype=wp.int32), zone: wp.array(dtype=wp.int32), cs: wp.array(dtype=wp.vec2d),
                      table: wp.array2d(dtype=wp.float64), clock: wp.array(dtype=wp.int32), dt64: wp.float64,
                      linear: int, drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
        """δρ_i^{n+1} = p(x_a, t^{n+1}) / c0^2."""
        e = wp.tid()
        i = index[e]
        z = zone[e]
        c0 = s(table[z, 6])
        tt = zone_times(clock, dt64, dt64, 0)
        store(i, zone_density(table, z, tt[0], cs[e], c0), s(table[z, 5]), c0, linear, drho, inv_rho, pr)

    @wp.kernel(module="unique")
    def drive_velocity(index: wp.array(dtype=wp.int32), zone: wp.array(dtype=wp.int32), cs: wp.array(dtype=wp.vec2d),
                       table: wp.array2d(dtype=wp.float64), clock: wp.array(dtype=wp.int32), dt64: wp.float64,
                       kick64: wp.float64, e_axis: wp.array(dtype=vec), two_over_dt: s, u: wp.array(dtype=vec),
                       du_dt: wp.array(dtype=vec)):
        """u_i = u(x_a, t^n + dt/2) e_axis; du/dt = 2 (u(t^n + dt/2) - u(t^n)) / dt, u = dir p / (ρ0 c0)."""
        e = wp.tid()
        i = index[e]
        z = zone[e]
        tt = zone_times(clock, dt64, kick64, 1)
        half = zone_velocity(table, z, tt[0], cs[e], e_axis[z])
        now = zone_velocity(table, z, tt[2], cs[e], e_axis[z])
        u[i] = half
        du_dt[i] = two_over_dt * (half - now)

    @wp.kernel(module="unique")
    def relax_density(index: wp.array(dtype=wp.int32), zone: wp.array(dtype=wp.int32), cs: wp.array(dtype=wp.vec2d),
                      decay: wp.array(dtype=s), half_decay: wp.array(dtype=s), table: wp.array2d(dtype=wp.float64),
                      clock: wp.array(dtype=wp.int32), dt64: wp.float64, linear: int, drho_old: wp.array(dtype=s),
                      drho: wp.array(dtype=s), inv_rho: wp.array(dtype=s), pr: wp.array(dtype=s)):
        """The drift's δρ^{n+1} (δρ^n + dt D, written by the drift) relaxed towards the wave over the step."""
        e = wp.tid()
        i = index[e]
        z = zone[e]
        old = drho_old[i]
        r0 = s(table[z, 5])
        c0 = s(table[z, 6])
        inv_c2 = s(1.0) / (c0 * c0)
        tt = zone_times(clock, dt64, dt64, 0)
        g_new = s(wave_pressure(table, z, tt[0], cs[e])) * inv_c2
        g_old = s(wave_pressure(table, z, tt[1], cs[e])) * inv_c2
        d = relaxed_update(old, drho[i] - old, g_old, g_new, decay[e], half_decay[e])
        store(i, d, r0, c0, linear, drho, inv_rho, pr)

    @wp.kernel(module="unique")
    def relax_velocity(index: wp.array(dtype=wp.int32), zone: wp.array(dtype=wp.int32), cs: wp.array(dtype=wp.vec2d),
                       decay: wp.array(dtype=s), half_decay: wp.array(dtype=s), table: wp.array2d(dtype=wp.float64),
                       clock: wp.array(dtype=wp.int32), dt64: wp.float64, kick64: wp.float64,
                       e_axis: wp.array(dtype=vec), kick: s, u: wp.array(dtype=vec), du_dt: wp.array(dtype=vec)):
        """The kick's u (u_old + τ a, written by the kick; τ = ``kick``) relaxed towards the wave over the kick."""
        e = wp.tid()
        i = index[e]
        z = zone[e]
        step = kick * du_dt[i]
        old = u[i] - step
        tt = zone_times(clock, dt64, kick64, 1)
        g_new = s(table[z, 4] * wave_pressure(table, z, tt[0], cs[e])) * e_axis[z]
        g_old = s(table[z, 4] * wave_pressure(table, z, tt[1], cs[e])) * e_axis[z]
        u[i] = relaxed_update(old, step, g_old, g_new, decay[e], half_decay[e])

    _KERNELS[key] = dict(drive_density=drive_density, drive_velocity=drive_velocity, relax_density=relax_density,
                         relax_velocity=relax_velocity)
    return _KERNELS[key]


class Zones:
    """The zones of a d-dimensional run on the device, and their share of each half step.

    Args: a PreparedZones, the positions (N, d) they were found among, the dimension,
    the run's scalar type and device, the interface form index (-1: one medium) and the
    linear formulation flag; ``start``: the PreparedZones whose entries :meth:`start_fields`
    puts on their wave (default ``prepared``; on an MPI rank, :func:`restrict_zones` of its
    owned and halo particles, while the half steps' launches update its owned ones and the
    halo's values come from their owners).
    """

    def __init__(self, prepared: PreparedZones, x: np.ndarray, dim: int, scalar, device, form: int, linear: bool,
                 start: PreparedZones = None):
        self.prepared, self.dim, self.scalar, self.device = prepared, dim, scalar, device
        self._start = prepared if start is None else start
        self.linear = int(bool(linear))
        p, dev, s = prepared, device, scalar
        vec = wp.types.vector(dim, s)
        i32 = lambda a: wp.array(np.asarray(a, dtype=np.int32), dtype=wp.int32, device=dev)  # noqa: E731
        self._table = wp.array(p.table, dtype=wp.float64, device=dev)
        self._e_axis = wp.array(np.eye(dim)[p.axes], dtype=vec, device=dev)
        self._driven, self._driven_zone = i32(p.driven), i32(p.driven_zone)
        self._driven_cs = wp.array(self._cos_sin(x, p.driven, p.driven_zone), dtype=wp.vec2d, device=dev)
        self._relaxed, self._relaxed_zone = i32(p.relaxed), i32(p.relaxed_zone)
        self._relaxed_cs = wp.array(self._cos_sin(x, p.relaxed, p.relaxed_zone), dtype=wp.vec2d, device=dev)
        self._x = x
        self.kernels = make_zone_kernels(dim, scalar, form)
        self._factor = self._half_factor = None
        self._zmap = None  # fold_driven: each particle's entry in the driven lists, -1 for the others

    @property
    def driven_count(self) -> int:
        """The driven entries (particles on their wave, not relaxed)."""
        return int(self._driven.shape[0])

    def fold_driven(self, n: int) -> list:
        """Hand the driven particles to the step kernels (step_kernels.make_step_kernels(driven=True)) of a run
        of ``n`` particles: :meth:`after_drift` and :meth:`after_kick` then launch only the relaxed ones.
        Returns the arrays the drift reads after the clock's and medium's (zmap, zone, (cos φ, sin φ), table);
        the kick reads those and :meth:`e_axis`."""
        zmap = np.full(int(n), -1, dtype=np.int32)
        zmap[self.prepared.driven] = np.arange(len(self.prepared.driven), dtype=np.int32)
        self._zmap = wp.array(zmap, dtype=wp.int32, device=self.device)
        return [self._zmap, self._driven_zone, self._driven_cs, self._table]

    @property
    def e_axis(self):
        """Each zone's axis as a unit vector (Z,) on the device."""
        return self._e_axis

    def _cos_sin(self, x, idx, zid) -> np.ndarray:
        """(cos φ, sin φ) per entry, φ = dir k (x_a - x_ref) of its zone (float64, (E, 2))."""
        p = self.prepared
        phi = p.table[zid, 2] * (x[idx, p.axes[zid]] - p.table[zid, 3]) if idx.size else np.zeros(0)
        return np.stack([np.cos(phi), np.sin(phi)], axis=1).reshape(-1, 2)

    def start_fields(self, drho0: np.ndarray, u0: np.ndarray) -> tuple:
        """(δρ0, u0) at t = 0 with every zone particle (driven and relaxed) on its wave, host float64."""
        p, x = self._start, self._x
        drho0, u0 = drho0.copy(), u0.copy()
        for idx, zid in ((p.driven, p.driven_zone), (p.relaxed, p.relaxed_zone)):
            for k, z in enumerate(p.zones):
                sel = idx[zid == k]
                rho0, c0 = p.table[k, 5], p.table[k, 6]
                xa = x[sel, z.axis]
                drho0[sel] = z.pressure(xa, 0.0, c0) / c0**2
                u0[sel] = 0.0
                u0[sel, z.axis] = z.velocity(xa, 0.0, c0, rho0)
        return drho0, u0

    def set_time_step(self, dt: float) -> None:
        """The relaxation factors (e^{-σ τ}, e^{-σ τ/2}) for τ = dt (the steps) and dt/2 (the opening kick)."""
        sig, s, dev = self.prepared.sigma, self.scalar, self.device
        self._factor = [wp.array(np.exp(-f * sig * dt), dtype=s, device=dev) for f in (1.0, 0.5)]
        self._half_factor = [wp.array(np.exp(-f * sig * dt), dtype=s, device=dev) for f in (0.5, 0.25)]

    def after_drift(self, dt, clock, drho_old, drho, inv_rho, pr) -> None:
        """The zones' δρ^{n+1}: after the drift (and point sources) wrote δρ^n + dt D into ``drho``."""
        k, dev = self.kernels, self.device
        out = [drho, inv_rho, pr]
        if self._relaxed.shape[0]:
            wp.launch(k["relax_density"], self._relaxed.shape[0],
                      inputs=[self._relaxed, self._relaxed_zone, self._relaxed_cs, *self._factor, self._table,
                              clock, wp.float64(dt), self.linear, drho_old], outputs=out, device=dev)
        if self._driven.shape[0] and self._zmap is None:
            wp.launch(k["drive_density"], self._driven.shape[0],
                      inputs=[self._driven, self._driven_zone, self._driven_cs, self._table, clock, wp.float64(dt),
                              self.linear], outputs=out, device=dev)

    def after_kick(self, dt, kick, clock, u, du_dt) -> None:
        """The zones' u^{n+1/2}: after a kick of length ``kick`` (dt, or dt/2 at the start) wrote u + kick a."""
        k, dev, s = self.kernels, self.device, self.scalar
        if self._relaxed.shape[0]:
            if kick == dt:
                factors = self._factor
            elif kick == 0.5 * dt:
                factors = self._half_factor
            else:
                raise ValueError(f"a kick of {kick} s is neither dt nor dt/2")
            wp.launch(k["relax_velocity"], self._relaxed.shape[0],
                      inputs=[self._relaxed, self._relaxed_zone, self._relaxed_cs, *factors, self._table,
                              clock, wp.float64(dt), wp.float64(kick), self._e_axis, s(kick)], outputs=[u, du_dt],
                      device=dev)
        if self._driven.shape[0] and self._zmap is None:
            wp.launch(k["drive_velocity"], self._driven.shape[0],
                      inputs=[self._driven, self._driven_zone, self._driven_cs, self._table, clock, wp.float64(dt),
                              wp.float64(kick), self._e_axis, s(2.0 / dt)], outputs=[u, du_dt], device=dev)

    def supplied(self, t: float) -> float:
        """Most energy the zones can have fed in by ``t`` (s) and hold, J: Σ A^2/(ρ0 c0) S t + A^2/(ρ0 c0^2) V."""
        p = self.prepared
        a2, rho0, c0 = p.table[:, 0] ** 2, p.table[:, 5], p.table[:, 6]
        return float(np.sum(a2 / (rho0 * c0) * p.area * t + a2 / (rho0 * c0**2) * p.volume))

    def device_arrays(self) -> list:
        """The device arrays held (for memory accounting)."""
        out = [self._table, self._e_axis, self._driven, self._driven_zone, self._driven_cs,
               self._relaxed, self._relaxed_zone, self._relaxed_cs]
        return out + list(self._factor or []) + list(self._half_factor or []) + ([self._zmap] if self._zmap is not None
                                                                                  else [])
