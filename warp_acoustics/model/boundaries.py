"""Walls, absorbing layers and transparent source zones.

Rigid and pressure-release walls: mirror (ghost) particles
----------------------------------------------------------
A wall is a plane normal to an ``axis`` at ``position``; ``side`` says which side
it closes: ``"high"`` — the fluid lies below the wall (x_axis < position),
``"low"`` — above it. For every fluid particle m within one kernel support of
the wall a ghost particle sits at its mirror image 2 position - x_m (along the
axis) with m's volume, and its state is m's at every time level:

* rigid wall (u·n = 0, ∂p/∂n = 0): δρ_g = δρ_m, u_g,n = -u_m,n, u_g,t = u_m,t;
* pressure-release wall (p = 0): δρ_g = -δρ_m, u_g,n = u_m,n, u_g,t = -u_m,t.

Near the wall a fluid particle then sees what it would see in an unbounded fluid
holding the field plus its mirror image (rigid: even p, odd u_n; release: odd p,
even u_n) — the image principle — so the wall reflects with R = +1 / -1, the
discrete rates being exactly those of the image problem. Why mirrors and not
the other SPH walls: repulsive (Lennard-Jones) particles hold moving fluid off a
wall but carry no acoustic boundary condition; fixed dummy particles with an
extrapolated pressure impose ∂p/∂n = 0 only to the order of the extrapolation
and cannot express p = 0 at all; mirrors impose both conditions exactly (to the
kernel's own accuracy), are the same for every kernel and smoothing length,
keep the scheme's energy conservation (the discrete operator on the mirrored
set is the free one), and since particles do not move, which ghost mirrors which
particle is found once: each step only copies the ghosts' state (a launch over
the ghosts), and the neighbour weights, ghosts included, are built once.

The geometry (:func:`mirror_ghosts`, :func:`damping_rate`) takes positions of
shape (N, d); the velocity signs are per component (``u_sign`` has shape (G, d)).
This module declares the boundaries and computes their geometry on the host; the
solver's solver/boundary_kernels.py builds the ghosts, layers and PML of a run from them
and holds their device kernels.

Absorbing layers: graded damping, matched on δρ and u
-----------------------------------------------------
A layer of ``thickness`` d beyond an end of the domain damps both fields at the
same rate, ∂δρ/∂t = ... - σ δρ, ∂u/∂t = ... - σ u, with
σ(ξ) = (order + 1) strength c0 / d (ξ / d)^order growing from 0 at the layer's
inner face (depth ξ = 0) to its outer end. Equal rates on δρ and u keep the
layer's impedance that of the fluid: in 1D at normal incidence this damping
layer is the perfectly matched layer (the PML's splitting is needed only for
oblique incidence in 2D/3D, which this layer does not match), so the continuous
layer reflects nothing and all reflection comes from the discretisation of σ's
grading. ``strength`` is the one-way attenuation exponent ∫σ dξ / c0: a wave
that crosses the layer and comes back from its end is attenuated by
exp(-2 strength). The damping is integrated exactly over each half of the
leapfrog step: the drift's update becomes δρ^{n+1} = e^{-σ dt} δρ^n + e^{-σ dt/2}
dt D^{n+1/2} (the rate, evaluated mid-step, decays over half a step), and the
kick's likewise for u: second order in σ dt like the rest of the step, where
damping the result, e^{-σ dt} (δρ^n + dt D), is first order and measurably
reflects. The factors are precomputed per particle and at most 1: stable for any
σ dt.

Transparent source zones: relaxation towards the incoming wave
--------------------------------------------------------------
A transparent zone's particles evolve with the equations like the free ones and
in addition relax towards the zone's incoming wave (model/sources.py) with the same
graded profile, strongest at the zone's outer end: after each drift and each
kick, the difference s - s_in for s = δρ and u is damped as in a layer. The
particles within one kernel support of the outer end stay driven, as the whole
zone is in the paper: their neighbourhood is cut by the end of the particle set. The incoming wave
solves the equations, so the difference (the field the domain sends back) obeys
the damped equations of a layer and is absorbed, while the total tends to the
incoming wave where σ is large. The zone therefore drives its wave and lets
waves from inside leave.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np

from warp_acoustics import validation
from warp_acoustics.errors import ConfigError

WALL_KINDS = ("rigid", "release", "impedance")
SIDES = ("low", "high")
# Defaults chosen from measurements (docs/boundaries.md): the absorbing layers'
# from python -m benchmarks.absorbing_layer_study, the transparent zones' from
# python -m benchmarks.transparent_zones.
DEFAULT_ORDER = 3.0
DEFAULT_STRENGTH = 4.0
DEFAULT_THICKNESS_WAVELENGTHS = 1.5
ZONE_ORDER = 2.0
ZONE_STRENGTH = 8.0
ZONE_WIDTH_WAVELENGTHS = 1.0


@dataclass(frozen=True)
class Wall:
    """A rigid, pressure-release or impedance wall: the plane x[axis] = ``position`` closing the fluid on ``side``.

    Attributes:
        kind: ``"rigid"`` (u·n = 0), ``"release"`` (p = 0) or ``"impedance"`` (p = Z ρ0 c0 u·n, a
            locally reacting wall: docs/impedance_walls.md; build one with :func:`impedance_wall`).
        position: the wall's coordinate along ``axis``, m.
        side: ``"high"`` — fluid at x[axis] < position; ``"low"`` — fluid at x[axis] > position.
        axis: 0 for x (1, 2 for y, z in more dimensions).
        impedance: kind ``"impedance"`` only: Z, the wall's real normal impedance in units of ρ0 c0
            (the specific impedance, dimensionless, 0 < Z < inf); plane-wave reflection
            R(θ) = (Z cos θ - 1)/(Z cos θ + 1).
    """

    kind: str
    position: float
    side: str
    axis: int = 0
    impedance: Optional[float] = None

    def __post_init__(self):
        validation.choice("wall kind", self.kind, WALL_KINDS)
        validation.finite("wall position", self.position)
        validation.choice("wall side", self.side, SIDES)
        validation.integer("wall axis", self.axis, 0)
        if self.kind == "impedance":
            object.__setattr__(self, "impedance", check_impedance(self.impedance))
        elif self.impedance is not None:
            raise ConfigError("impedance", f"is given for a {self.kind} wall; only kind \"impedance\" takes one")

    @property
    def outward(self) -> int:
        """+1 if the wall closes the fluid towards +axis (side high), -1 otherwise."""
        return 1 if self.side == "high" else -1

    @property
    def mirror_kind(self) -> str:
        """The mirror whose signs the ghosts take: a rigid wall's and a release wall's own; an impedance wall's
        the nearer of the two (rigid for Z >= 1), its exact share being :attr:`release_share`."""
        if self.kind == "impedance":
            return "rigid" if self.release_share < 0.5 else "release"
        return self.kind

    @property
    def release_share(self) -> float:
        """β: an impedance wall's ghosts are (1 - β) the rigid mirror moving with v_w = p_w / (Z ρ0 c0) and β the
        release mirror about p_w = Z ρ0 c0 v_w (solver/impedance_walls.py); 0 for a rigid wall, 1 for a release
        wall."""
        if self.kind == "impedance":
            return release_share(self.impedance)
        return 1.0 if self.kind == "release" else 0.0

    def fluid(self, x: np.ndarray, tol: float = 0.0) -> np.ndarray:
        """Mask of the positions (N, d) on the fluid side, within ``tol`` of the wall included."""
        return self.outward * (x[:, self.axis] - self.position) <= tol


def release_share(z: float) -> float:
    """β(Z) of an impedance wall (:attr:`Wall.release_share`): 0 (the moving rigid mirror) for Z >= 1, 1 (the
    release mirror with a wall pressure) for Z < 1: each form where its wall term, 1/Z resp. Z, is at most 1."""
    return 0.0 if z >= 1.0 else 1.0


def check_impedance(z) -> float:
    """Z (units of ρ0 c0) checked: a finite number > 0; ConfigError naming ``impedance`` otherwise."""
    if isinstance(z, bool) or not isinstance(z, (int, float, np.floating, np.integer)) or not np.isfinite(z) or z <= 0:
        raise ConfigError("impedance", f"must be a finite number > 0 (units of rho0 c0; 0 is a release wall, "
                          f"infinity a rigid one), got {z!r}")
    return float(z)


def wall_impedance(impedance=None, reflection=None, absorption=None) -> float:
    """Z (units of ρ0 c0) from exactly one of: ``impedance`` Z (0 < Z < inf), ``reflection`` R, the
    normal-incidence reflection coefficient (-1 < R < 1; Z = (1 + R)/(1 - R)), or ``absorption`` α,
    the normal-incidence absorption coefficient (0 < α <= 1; α = 1 - R^2 with R >= 0, so
    Z = (1 + sqrt(1 - α))/(1 - sqrt(1 - α)) >= 1). ConfigError naming the parameter and its range."""
    given = [(k, v) for k, v in (("impedance", impedance), ("reflection", reflection), ("absorption", absorption))
             if v is not None]
    if len(given) != 1:
        raise ConfigError("impedance", f"give exactly one of impedance, reflection, absorption, got "
                          f"{', '.join(k for k, _ in given) or 'none'}")
    key, value = given[0]
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)) or not np.isfinite(value):
        raise ConfigError(key, f"must be a finite number, got {value!r}")
    value = float(value)
    if key == "impedance":
        return check_impedance(value)
    if key == "reflection":
        if not -1.0 < value < 1.0:
            raise ConfigError("reflection", f"must lie in (-1, 1) (R = +1 is a rigid wall, -1 a release wall), "
                              f"got {value:g}")
        return (1.0 + value) / (1.0 - value)
    if not 0.0 < value <= 1.0:
        raise ConfigError("absorption", f"must lie in (0, 1] (alpha = 0 is a rigid wall), got {value:g}")
    r = float(np.sqrt(1.0 - value))
    return (1.0 + r) / (1.0 - r)


def impedance_wall(position: float, side: str, axis: int = 0, *, impedance=None, reflection=None,
                   absorption=None) -> Wall:
    """An impedance :class:`Wall` at ``position`` (m) closing ``side`` of ``axis``, given by exactly one of
    ``impedance`` (Z in units of ρ0 c0), ``reflection`` (R at normal incidence) or ``absorption`` (α at normal
    incidence): :func:`wall_impedance`."""
    return Wall("impedance", position, side, axis, wall_impedance(impedance, reflection, absorption))


def reflection_exact(impedance: float, angle_deg: float = 0.0) -> float:
    """R(θ) = (Z cos θ - 1)/(Z cos θ + 1) of a plane wave at incidence θ (degrees from the normal) on a locally
    reacting wall of specific impedance Z (units of ρ0 c0)."""
    zc = float(impedance) * np.cos(np.radians(angle_deg))
    return (zc - 1.0) / (zc + 1.0)


@dataclass(frozen=True)
class Profile:
    """Grading of a damping profile: σ(ξ) = (order + 1) strength c0 / d (ξ / d)^order.

    Attributes:
        order: polynomial order of the grading (0: constant).
        strength: one-way attenuation exponent ∫σ dξ / c0 across the layer (dimensionless).
        terms: further (order, strength) pairs whose gradings are added (a layer graded in
            stages); the layer's whole attenuation exponent is the sum of the strengths.
    """

    order: float = DEFAULT_ORDER
    strength: float = DEFAULT_STRENGTH
    terms: tuple = ()

    def __post_init__(self):
        validation.non_negative("order", self.order)
        validation.positive("strength", self.strength)
        try:
            terms = tuple((float(m), float(s)) for m, s in self.terms)
        except (TypeError, ValueError):
            raise ConfigError("terms", f"must be (order, strength) pairs, got {self.terms!r}") from None
        for m, s in terms:
            validation.non_negative("order", m)
            validation.positive("strength", s)
        object.__setattr__(self, "terms", terms)

    def rate(self, depth: np.ndarray, thickness: float, c0: float) -> np.ndarray:
        """σ in 1/s at ``depth`` (m, 0 at the inner face) into a layer ``thickness`` m thick; 0 outside."""
        q = np.asarray(depth, dtype=np.float64) / thickness
        inside = (q >= 0.0) & (q <= 1.0 + 1e-12)
        qc = np.clip(q, 0.0, 1.0)
        s = sum((m + 1.0) * st * c0 / thickness * qc**m for m, st in ((self.order, self.strength),) + self.terms)
        return np.where(inside, s, 0.0)


@dataclass(frozen=True)
class Layer:
    """An absorbing layer ``thickness`` m thick whose inner face is at x[axis] = ``start``.

    ``side`` ``"high"``: the layer is start <= x[axis] <= start + thickness (it ends the
    domain towards +axis); ``"low"``: start - thickness <= x[axis] <= start.
    """

    start: float
    thickness: float
    side: str
    profile: Profile = field(default_factory=Profile)
    axis: int = 0

    def __post_init__(self):
        validation.finite("layer start", self.start)
        validation.positive("thickness", self.thickness)
        validation.choice("layer side", self.side, SIDES)
        validation.instance("profile", self.profile, Profile)
        validation.integer("layer axis", self.axis, 0)

    def depth(self, x: np.ndarray) -> np.ndarray:
        """Depth into the layer (m) of positions (N, d); negative in front of it."""
        return (1 if self.side == "high" else -1) * (x[:, self.axis] - self.start)


def zone_profile() -> "Profile":
    """The default grading of a transparent zone (it differs from a layer's: see docs/boundaries.md)."""
    return Profile(ZONE_ORDER, ZONE_STRENGTH)


def _as_points(x) -> np.ndarray:
    x = np.asarray(x, dtype=np.float64)
    return x[:, None] if x.ndim == 1 else x


@dataclass
class Ghosts:
    """Mirror particles of one wall.

    Attributes:
        x: positions, m, shape (G, d).
        partner: index of each ghost's mirror partner among the input positions, shape (G,).
        drho_sign: +1 (rigid) or -1 (release), shape (G,).
        u_sign: sign of each velocity component, shape (G, d): the normal one flips at
            a rigid wall, the tangential ones at a release wall.
    """

    x: np.ndarray
    partner: np.ndarray
    drho_sign: np.ndarray
    u_sign: np.ndarray


def mirror_ghosts(x, wall: Wall, radius: float, candidates: Optional[np.ndarray] = None, tol: float = 0.0) -> Ghosts:
    """The ghosts of ``wall`` for positions ``x`` (N, d) (or (N,) in 1D): one per particle within ``radius``.

    ``candidates`` (mask, shape (N,)) restricts the partners (e.g. to free
    particles); a particle within ``tol`` of the wall is its own mirror and gets
    no ghost (its normal velocity, resp. its pressure, stays 0 by symmetry).
    """
    pts = _as_points(x)
    n, d = pts.shape
    if wall.axis >= d:
        raise ConfigError("wall axis", f"{wall.axis} does not exist in {d} dimension(s)")
    dist = wall.outward * (wall.position - pts[:, wall.axis])  # > 0 on the fluid side
    sel = (dist > tol) & (dist < radius)
    if candidates is not None:
        sel &= np.asarray(candidates, dtype=bool)
    partner = np.flatnonzero(sel)
    gx = pts[partner].copy()
    gx[:, wall.axis] = 2.0 * wall.position - gx[:, wall.axis]
    g = partner.size
    u_sign = np.ones((g, d))
    if wall.mirror_kind == "rigid":
        u_sign[:, wall.axis] = -1.0
        drho_sign = np.ones(g)
    else:
        u_sign[:, :] = -1.0
        u_sign[:, wall.axis] = 1.0
        drho_sign = -np.ones(g)
    return Ghosts(gx, partner, drho_sign, u_sign)


def damping_rate(x, layer: Layer, c0: float) -> np.ndarray:
    """σ (1/s) of ``layer`` at positions (N, d) (or (N,)); 0 outside the layer."""
    pts = _as_points(x)
    return layer.profile.rate(layer.depth(pts), layer.thickness, c0)


def zone_relaxation_rate(x, zone, profile: Profile, c0: float) -> np.ndarray:
    """σ (1/s) of a transparent zone at 1D positions ``x``: 0 at its entry x_ref, largest at its outer end."""
    x = np.asarray(x, dtype=np.float64)
    depth = -zone.direction * (x - zone.x_ref)
    return np.where(zone.contains(x), profile.rate(depth, zone.width, c0), 0.0)


@dataclass(frozen=True)
class Boundaries:
    """The walls, absorbing layers and kind of source zones of a plane-wave scene (scene.Scene).

    Attributes:
        walls: :class:`Wall` s.
        layers: :class:`Layer` s.
        transparent: None — source zones prescribe their wave (driven, the paper's);
            a :class:`Profile` — zones are transparent, relaxing towards their wave.
    """

    walls: Sequence[Wall] = ()
    layers: Sequence[Layer] = ()
    transparent: Optional[Profile] = None

    def __post_init__(self):
        for w in self.walls:
            validation.instance("walls", w, Wall)
        for layer in self.layers:
            validation.instance("layers", layer, Layer)
        if self.transparent is not None:
            validation.instance("transparent", self.transparent, Profile)

    @property
    def empty(self) -> bool:
        return not self.walls and not self.layers and self.transparent is None
