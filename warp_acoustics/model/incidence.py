"""An incident harmonic wave on a shaped wall, in the scattered-field formulation: the wall's ghosts drive it.

The total field is p = p_i + p_s: a known incident wave p_i (here a plane wave, exact) plus the
field p_s the obstacle scatters. The solver carries p_s alone (δρ_s, u_s on the fluid particles;
the rest state is p_s = 0, and an absorbing layer or PML can take p_s out of the box, since p_s is
outgoing), and the incident wave enters only at the wall: the wall's rule holds for the *total*
field. With the interpolated ghosts of model/filling.py (δρ_g = s_g Σ_k A_gk δρ_k, u_g = T_g Σ_k
A_gk u_k for the total field), the ghosts of the scattered field are

    δρ_s,g = s_g Σ_k A_gk δρ_s,k + b^ρ_g(t),    b^ρ_g(t) = s_g Σ_k A_gk δρ_i(x_k, t) - δρ_i(x_g, t)
    u_s,g  = T_g Σ_k A_gk u_s,k  + b^u_g(t),    b^u_g(t) = T_g Σ_k A_gk u_i(x_k, t) - u_i(x_g, t)
    G_s,g  = T_g Σ_k A_gk G_s,k  + b^G_g(t),    b^G_g(t) likewise with G_i = ∇δρ_i

(G: Antuono's density gradient), so that p_s,g + p_i(x_g) is the wall's ghost of p_s + p_i
exactly. The incident wave is the exact one everywhere, so it carries no dispersion of the
scheme: the run without the obstacle (no ghosts, no drive) stays at rest, and the run with it
is the scattered field itself (the difference of the two).

For a harmonic wave p_i = Re(p̂_i(x) e^{-iωt}) switched on smoothly, each b(t) = Re(B_g e^{-iωt})
R(t) with complex B_g (one per ghost and component) and the ramp

    R(t) = q^3 (10 - 15 q + 6 q^2),  q = min(t / t_ramp, 1)    (C^2: 0 with its first two derivatives
                                                                 at t = 0, 1 from t_ramp on),

evaluated on the device at the time level of each refresh (solver/ghost_walls.py). A plane wave
p̂_i = p0 e^{i k x} (k = ω / c0, along +x) has δρ̂_i = p̂_i / c0^2, û_i = p̂_i / (ρ0 c0) e_x and
Ĝ_i = i k δρ̂_i e_x.

Energy: the drive feeds the field through the wall; :class:`GhostDrive` ``power_bound_w`` bounds
its power (W, per unit length in 2D) by 2 max|p̂_i| max|û_i| S over the wall's surface S (m in
2D): the scattered pressure on a rigid wall is at most about that of the wave reflected whole, and
its normal velocity that of the incident wave. The energy guard allows that power times t.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.validation import non_negative, positive


@dataclass(frozen=True)
class PlaneWave:
    """p_i = Re(p0 e^{i(k x - ω t)}) along +x: ``amplitude`` p0 (Pa), ``frequency_hz`` f (ω = 2π f),
    medium ``c0`` (m/s), ``rho0`` (kg/m^3)."""

    amplitude: float
    frequency_hz: float
    c0: float
    rho0: float

    def __post_init__(self):
        for name in ("amplitude", "frequency_hz", "c0", "rho0"):
            positive(name, getattr(self, name))

    @property
    def omega(self) -> float:
        return 2.0 * math.pi * self.frequency_hz

    @property
    def k(self) -> float:
        return self.omega / self.c0

    def pressure(self, x) -> np.ndarray:
        """p̂_i (N,) complex, Pa, at positions (N, d) m."""
        return self.amplitude * np.exp(1j * self.k * np.asarray(x, dtype=np.float64)[:, 0])

    def density(self, x) -> np.ndarray:
        """δρ̂_i = p̂_i / c0^2 (N,) complex, kg/m^3."""
        return self.pressure(x) / self.c0**2

    def velocity(self, x) -> np.ndarray:
        """û_i = p̂_i / (ρ0 c0) e_x (N, d) complex, m/s."""
        x = np.asarray(x, dtype=np.float64)
        out = np.zeros(x.shape, dtype=complex)
        out[:, 0] = self.pressure(x) / (self.rho0 * self.c0)
        return out

    def density_gradient(self, x) -> np.ndarray:
        """Ĝ_i = ∇δρ̂_i = i k δρ̂_i e_x (N, d) complex, kg/m^4."""
        x = np.asarray(x, dtype=np.float64)
        out = np.zeros(x.shape, dtype=complex)
        out[:, 0] = 1j * self.k * self.density(x)
        return out


@dataclass
class GhostDrive:
    """The ghosts' share of an incident wave (module doc): b(t) = Re(B e^{-iωt}) R(t).

    Attributes: ``omega`` (rad/s), ``ramp_s`` t_ramp (s, 0: switched on at once), ``drho`` (G,) complex
    B^ρ (kg/m^3), ``u`` (G, d) complex B^u (m/s), ``grad`` (G, d) complex B^G (kg/m^4), ``power_bound_w``
    (W; per unit length in 2D) the most power it feeds the field.
    """

    omega: float
    ramp_s: float
    drho: np.ndarray
    u: np.ndarray
    grad: np.ndarray
    power_bound_w: float

    def supplied(self, t: float) -> float:
        """Most energy fed in by ``t`` (s), J: ``power_bound_w`` t."""
        return self.power_bound_w * max(float(t), 0.0)


def ramp(t, ramp_s: float) -> tuple:
    """(R(t), R'(t)) of the module doc at times ``t`` (s); R = 1 for ramp_s = 0."""
    t = np.asarray(t, dtype=np.float64)
    if ramp_s <= 0.0:
        return np.ones_like(t), np.zeros_like(t)
    q = np.clip(t / ramp_s, 0.0, 1.0)
    return q**3 * (10.0 - 15.0 * q + 6.0 * q**2), np.where(t < ramp_s, 30.0 * q**2 * (1.0 - q) ** 2 / ramp_s, 0.0)


def drive_values(drive: GhostDrive, t: float) -> tuple:
    """(b^ρ (G,), b^u (G, d), b^G (G, d)) at time ``t`` (s), real: what the device adds to the ghosts then."""
    r, _ = ramp(t, drive.ramp_s)
    ph = np.exp(-1j * drive.omega * t)
    return (float(r) * np.real(drive.drho * ph), float(r) * np.real(drive.u * ph), float(r) * np.real(drive.grad * ph))


def scattered_field_wall(wall, fluid_x, wave: PlaneWave, surface: float, ramp_s: float = 0.0):
    """``wall`` (a model.filling.GhostWall over the fluid particles ``fluid_x`` (N, d), m) driving the incident
    ``wave`` in the scattered-field formulation (module doc): a copy with its ``drive`` set.

    ``surface``: the wall's surface S (m in 2D, m^2 in 3D: the power bound); ``ramp_s`` t_ramp (s)."""
    fluid_x = np.asarray(fluid_x, dtype=np.float64)
    positive("surface", surface)
    non_negative("ramp_s", ramp_s)
    if wall.kind != "rigid":
        raise ConfigError("wall", "the scattered-field drive is built for a rigid obstacle (its power bound); a "
                          f"{wall.kind} wall is not supported")
    n = fluid_x.shape[0]
    if wall.indices.size and int(wall.indices.max()) >= n:
        raise ConfigError("fluid_x", f"the wall reads fluid particle {int(wall.indices.max())}, but {n} were given: "
                          "give the particles of the filling it was made from, in order")
    a = wall.matrix(n)
    gx = np.asarray(wall.x, dtype=np.float64)
    umap = np.asarray(wall.u_map, dtype=np.float64)
    sign = np.asarray(wall.drho_sign, dtype=np.float64)

    def vec(f):
        fx = f(fluid_x)
        return np.einsum("gab,gb->ga", umap, (a @ fx.real) + 1j * (a @ fx.imag)) - f(gx)

    rho = wave.density(fluid_x)
    b_rho = sign * ((a @ rho.real) + 1j * (a @ rho.imag)) - wave.density(gx)
    p_max = float(np.abs(wave.pressure(gx)).max(initial=0.0))
    bound = 2.0 * p_max * p_max / (wave.rho0 * wave.c0) * float(surface)
    drive = GhostDrive(omega=wave.omega, ramp_s=float(ramp_s), drho=b_rho, u=vec(wave.velocity),
                       grad=vec(wave.density_gradient), power_bound_w=bound)
    return dataclasses.replace(wall, drive=drive)
