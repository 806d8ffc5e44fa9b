"""An absorbing shoebox: the SPH room's decay times against image sources and the statistical estimates.

The room [0, L_x] x [0, L_y] x [0, L_z] (m) is closed by six plane walls, each rigid or an impedance wall of
real specific normal impedance Z (units of rho0 c0; model/boundaries.impedance_wall). The SPH lattice holds
the particles at (i + 1/2) dx, i = 0 .. L_a / dx - 1 per axis, the walls half a spacing beyond the end ones (at
0 and L_a), where the mirror's image lattice is uniform (docs/boundaries.md). One fixed pulse source and
receivers at particles; every receiver's record p(t) is deconvolved in the band (analysis/rir.impulse_responses,
with the source's spread factor D(f)) and its decay times taken by analysis/rir.decay_times (ISO 3382-1).

The references (:func:`reference_decays`) run through the same deconvolution and the same decay code, their p(t)
at the SPH record's sample times:

* ``images_angle``: physics/images.py with the plane-wave reflection of a locally reacting wall per image,
  R(θ) = (Z cos θ - 1) / (Z cos θ + 1), θ the image path's angle of incidence on that wall (the closest model to
  the wall the SPH run solves, up to the plane-wave approximation of a spherical wave's reflection);
* ``peer_statistical``: pyroomacoustics' image sources (analysis/shoebox.peer_response) with the energy
  absorption coefficient α_st of the walls' Z, the random-incidence (Paris) average of the locally reacting
  wall's α(θ) = 1 - R(θ)^2 = 4 ζ cos θ / (ζ cos θ + 1)^2 (ζ = Z, real):

      α_st = ∫_0^{π/2} α(θ) sin 2θ dθ = (8 / ζ) [1 + 1 / (1 + ζ) - (2 / ζ) ln(1 + ζ)]

  (:func:`statistical_absorption`; the integral in closed form with u = ζ cos θ + 1), each image's amplitude
  times sqrt(1 - α) per reflection at every angle;
* ``peer_normal``: the same with the normal-incidence α_n = 4 ζ / (ζ + 1)^2 (:func:`normal_absorption`);
* Sabine T = 24 ln 10 V / (c0 S α) and Eyring T = 24 ln 10 V / (-c0 S ln(1 - α)) with α = α_st
  (:func:`sabine`, :func:`eyring`; S the absorbing walls' area, V the volume): for orientation only, as
  they assume a diffuse field.

Walls are given as ``walls`` {(axis, side): Z or "rigid"}, axis 0..2, side "low" or "high"; left out: rigid.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Mapping, Optional, Sequence

import numpy as np

from warp_acoustics.analysis import rir, shoebox
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.boundaries import Wall, impedance_wall
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.model.geometry import Box
from warp_acoustics.model.probes import weights as probe_weights
from warp_acoustics.physics import images
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.scenes.field_scene import free_field_scene, run_field_scene

SIDES = ("low", "high")
#: the impulse responses' sample rate, Hz (the decay code runs on h at this rate)
FS = 16000


def normal_absorption(z) -> np.ndarray:
    """α_n = 1 - R(0)^2 = 4 ζ / (ζ + 1)^2 of a locally reacting wall of real specific impedance ζ > 0."""
    z = np.asarray(z, dtype=np.float64)
    return 4.0 * z / (z + 1.0) ** 2


def statistical_absorption(z) -> np.ndarray:
    """α_st = (8 / ζ) [1 + 1 / (1 + ζ) - (2 / ζ) ln(1 + ζ)], the random-incidence (Paris) average
    ∫_0^{π/2} α(θ) sin 2θ dθ of α(θ) = 4 ζ cos θ / (ζ cos θ + 1)^2, ζ > 0 real (module doc)."""
    z = np.asarray(z, dtype=np.float64)
    return (8.0 / z) * (1.0 + 1.0 / (1.0 + z) - (2.0 / z) * np.log1p(z))


def reflection(z: float):
    """R(cos θ) = (ζ cos θ - 1) / (ζ cos θ + 1), a callable of cos θ (array) for physics/images.py."""
    z = float(z)
    return lambda c: (z * np.asarray(c) - 1.0) / (z * np.asarray(c) + 1.0)


def wall_impedances(walls, dim: int = 3) -> dict:
    """{(axis, side): Z or None (rigid)} of ``walls`` (module doc): a number Z or "rigid" for all six, or a
    mapping."""
    if walls is None or isinstance(walls, (int, float, str)):
        walls = {(a, s): walls for a in range(dim) for s in SIDES}
    out = {}
    for a in range(dim):
        for s in SIDES:
            w = walls.get((a, s), "rigid")
            if w is None or w == "rigid":
                out[(a, s)] = None
                continue
            if isinstance(w, bool) or not isinstance(w, (int, float)) or not 0.0 < float(w) < math.inf:
                raise ConfigError("walls", f"a wall is 'rigid' or an impedance Z > 0 (units of rho0 c0), got {w!r}")
            out[(a, s)] = float(w)
    return out


def room_figures(lengths, table: Mapping) -> tuple:
    """(V m^3, S_abs m^2 the absorbing walls' area, S m^2 the whole surface) of the room and its walls."""
    lx = np.asarray(lengths, dtype=np.float64)
    vol = float(np.prod(lx))
    face = [vol / lx[a] for a in range(lx.size)]
    s_abs = sum(face[a] for (a, s), z in table.items() if z is not None)
    return vol, float(s_abs), float(2.0 * sum(face))


def sabine(lengths, table: Mapping, c0: float) -> float:
    """Sabine's T = 24 ln 10 V / (c0 Σ S_i α_i), α_i the walls' :func:`statistical_absorption`, s."""
    vol = float(np.prod(lengths))
    a = sum(float(statistical_absorption(z)) * vol / lengths[ax] for (ax, s), z in table.items() if z is not None)
    return 24.0 * math.log(10.0) * vol / (c0 * a) if a > 0 else math.inf


def eyring(lengths, table: Mapping, c0: float) -> float:
    """Eyring's T = 24 ln 10 V / (-c0 S ln(1 - ᾱ)), ᾱ the area-weighted mean of the walls' α_st over the whole
    surface S, s."""
    vol, _, surf = room_figures(lengths, table)
    a = sum(float(statistical_absorption(z)) * vol / lengths[ax] for (ax, s), z in table.items() if z is not None)
    mean = a / surf
    return 24.0 * math.log(10.0) * vol / (-c0 * surf * math.log1p(-mean)) if mean > 0 else math.inf


def on_particles(x, dx: float) -> np.ndarray:
    """``x`` (..., d) m moved to the nearest particle of the room's lattice, (i + 1/2) dx."""
    return (np.floor(np.asarray(x, dtype=np.float64) / dx) + 0.5) * dx


def _counts(lengths, dx: float) -> list:
    n = [float(a) / dx for a in lengths]
    if any(abs(k - round(k)) > 1e-9 * max(1.0, k) or round(k) < 4 for k in n):
        raise ConfigError("dx", f"the room's lengths {tuple(lengths)} m must be whole numbers (>= 4) of dx = {dx:g} m")
    return [int(round(k)) for k in n]


def solver_walls(table: Mapping, lengths, dx: float) -> list:
    """The Wall list of the SPH lattice (its frame: particles at i dx, the room's x - dx/2), walls half a spacing
    beyond the end particles: rigid mirrors or impedance walls."""
    n = _counts(lengths, dx)
    out = []
    for (a, s), z in table.items():
        pos = -0.5 * dx if s == "low" else (n[a] - 0.5) * dx
        out.append(Wall("rigid", pos, s, a) if z is None else impedance_wall(pos, s, a, impedance=z))
    return out


def run_sph(lengths, source, receivers, config: SolverConfig, t_end: float, walls=None,
            medium: Medium = Medium(340.0, 1.2), band: Optional[Sequence[float]] = None, probe_method: str = "nearest",
            run=None) -> dict:
    """The SPH room's receivers' impulse responses (module doc). ``source``: a fixed gaussian or ricker
    model/point_sources.PointSource at a particle (:func:`on_particles`), room coordinates; ``receivers`` (M, 3)
    m likewise, a kernel support from the walls (the particles next to an impedance wall hold its change of
    variables). ``probe_method``: "nearest" (the particle's value) or "sph" (the Shepard average over the
    kernel's support, model/probes.py; the record is then divided by its spread factor D_p(f) in the band, so that
    h is a point receiver's, as the references'). ``band``: (f_lo, f_hi) Hz, f_hi at most the resolved frequency
    (default analysis/rir.rir_band). ``p`` returned is the record so divided.
    Returns dict(rr = analysis/rir.impulse_responses's dict, t (S,) s and p (S, M) Pa the record,
    band_hz, metrics, table, positions (M, 3) m, receiver_spread (radii, weights) of the SPH probes or None)."""
    rir.check_source(source)
    lengths = [float(a) for a in lengths]
    dim = len(lengths)
    dx = float(config.dx)
    n = _counts(lengths, dx)
    table = wall_impedances(walls, dim)
    shift = np.full(dim, 0.5 * dx)  # room frame = lattice frame + dx / 2
    box = Box((0.0,) * dim, tuple((k - 1) * dx for k in n), (False,) * dim)
    src = replace(source, position=tuple(np.asarray(source.position, dtype=np.float64) - shift))
    rec = np.atleast_2d(np.asarray(receivers, dtype=np.float64)) - shift
    scene = free_field_scene("absorbing_shoebox", box, medium, t_end, 1.0, [src],
                             walls=solver_walls(table, lengths, dx), probes=rec, probe_interval=1)
    scene = replace(scene, probe_method=probe_method)
    result = (run or run_field_scene)(scene, config)
    t, p = np.asarray(result.probes.t), np.asarray(result.probes.p)
    band = octave_band_within(band, source, medium.c0, dx)
    idx, w = result.source_weights[0]
    radii = np.linalg.norm(result.positions[idx] - np.asarray(src.position), axis=1)
    where = np.asarray(result.probes.positions)
    receiver = None
    if probe_method == "sph":  # the probes' Shepard average: a receiver's spread factor, the same for each
        index, weight = probe_weights(result.positions, np.full(result.positions.shape[0], dx ** dim), where,
                                      get_kernel(config.kernel), config.h_ratio * dx)
        receiver = (np.linalg.norm(result.positions[index[0]] - where[0], axis=1), np.asarray(weight[0]))
        p = shoebox.filtered(p, float(t[1] - t[0]), lambda f: 1.0 / np.maximum(
            rir.spread_factor(f, receiver[0], receiver[1], medium.c0, dim), 0.5))
    rr = rir.impulse_responses(t, p, src, medium.rho0, band, FS, spread=(radii, w), c0=medium.c0, dim=dim)
    return dict(rr=rr, t=t, p=p, band_hz=list(band), metrics=result.metrics, table=table,
                positions=where + shift, receiver_spread=receiver)


def octave_band_within(band, source, c0: float, dx: float) -> tuple:
    """``band`` (f_lo, f_hi) Hz checked against the resolved frequency (analysis/rir.resolved_frequency_hz) and
    the source's band (analysis/rir.rir_band); None: the source's band. ConfigError naming ``band``."""
    full = rir.rir_band(source, c0, dx)
    if band is None:
        return full
    lo, hi = float(band[0]), float(band[1])
    if not (full[0] <= lo < hi <= full[1] * (1.0 + 1e-9)):
        raise ConfigError("band", f"must lie within the source's resolved band {full[0]:.4g} to {full[1]:.4g} Hz "
                          f"(f_lo < f_hi), got {lo:.4g} to {hi:.4g} Hz")
    return lo, hi


def image_sum(receivers, t, source, lengths, rho0: float, c0: float, walls: Optional[Mapping] = None) -> np.ndarray:
    """p (T, M) Pa: the 3D image sum of physics/images.image_pressure (the same images, each image's field
    rho0 Q'(t - r / c0) / (4 pi r) times its amplitude), evaluated over blocks of times at once, each block
    over the images whose delay r / c0 lies within twice the pulse's reach s = t0 + 6 / (pi f0) (images.py's
    margin of its image set) of the block's times: outside it the pulse's Q'(t - r / c0) is negligible.
    ``walls`` as physics/images.py's (constants or callables of cos θ). t (T,) s ascending, receivers (M, 3) m."""
    t = np.atleast_1d(np.asarray(t, dtype=np.float64))
    receivers = np.atleast_2d(np.asarray(receivers, dtype=np.float64))
    reach = source.delay + 6.0 / (math.pi * source.frequency)
    r_max = c0 * float(t.max()) + c0 * reach
    out = np.zeros((t.size, receivers.shape[0]))
    for m, xr in enumerate(receivers):
        _, amp, dist = images.image_sources(lengths, source.position, xr, r_max, walls)
        order = np.argsort(dist)
        delay, w = dist[order] / c0, (amp / (4.0 * math.pi * dist))[order]
        for i0 in range(0, t.size, 16):
            tb = t[i0:i0 + 16]
            j0, j1 = np.searchsorted(delay, [tb[0] - 2.0 * reach, tb[-1] + 2.0 * reach])
            if j1 > j0:
                out[i0:i0 + 16, m] = (rho0 * source.dq(tb[:, None] - delay[None, j0:j1])) @ w[j0:j1]
    return out


def reference_decays(lengths, source, receivers, t, table: Mapping, medium: Medium = Medium(340.0, 1.2),
                     band: Optional[Sequence[float]] = None, peer: bool = True, peer_fs: int = 96000) -> dict:
    """{name: analysis/rir.impulse_responses's dict} of the references (module doc) at ``receivers`` (M, 3) m,
    their p computed at the times ``t`` (S,) s (the SPH record's) and deconvolved in ``band`` (default
    analysis/rir.rir_band at the resolved frequency is the caller's; here the source's own band). The peer needs
    every wall to share one Z (pyroomacoustics takes one material here)."""
    src = rir.check_source(source)
    band = rir.rir_band(src, medium.c0, 1e-9) if band is None else band
    angle = {k: (1.0 if z is None else reflection(z)) for k, z in table.items()}
    out = {}
    p = image_sum(receivers, t, src, lengths, medium.rho0, medium.c0, angle)
    out["images_angle"] = rir.impulse_responses(t, p, src, medium.rho0, band, FS)
    zs = {z for z in table.values()}
    if peer and len(zs) == 1 and None not in zs:
        z = zs.pop()
        for name, alpha in (("peer_statistical", statistical_absorption(z)), ("peer_normal", normal_absorption(z))):
            p, _ = shoebox.peer_response(lengths, src, receivers, t, medium.rho0, medium.c0, peer_fs,
                                         absorption=float(alpha))
            out[name] = rir.impulse_responses(t, p, src, medium.rho0, band, FS)
    return out


__all__ = ["normal_absorption", "statistical_absorption", "reflection", "wall_impedances", "sabine", "eyring",
           "on_particles", "solver_walls", "run_sph", "octave_band_within", "image_sum", "reference_decays"]
