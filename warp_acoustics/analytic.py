"""Exact solutions of the 1D linear acoustic equations for the paper's scenes.

A plane wave sent into the domain from ``x_ref`` in ``direction`` (+1 or -1),
starting at t = 0, has travelled ξ = direction (x - x_ref) into the domain and
reaches only ξ <= c0 t (d'Alembert: the field ahead of the front is at rest):

    p(x, t) = A sin(omega t - k ξ)   for ξ <= c0 t,   0 beyond,   k = omega / c0,
    u(x, t) = direction p(x, t) / (rho0 c0).

Behind x_ref (ξ < 0, the source zone) this is the prescribed incoming wave.
Linear waves superpose, so a scene with several zones sums their waves.
"""

from __future__ import annotations

import numpy as np


def incoming_wave(x, t: float, amplitude: float, omega: float, c0: float, x_ref: float = 0.0,
                  direction: int = 1) -> np.ndarray:
    """p(x, t) in Pa of a sinusoidal wave entering at ``x_ref`` at t = 0 (see module doc)."""
    xi = direction * (np.asarray(x, dtype=np.float64) - x_ref)
    k = omega / c0
    return np.where(xi <= c0 * t, amplitude * np.sin(omega * t - k * xi), 0.0)


def one_way(x, t: float, amplitude: float, omega: float, c0: float) -> np.ndarray:
    """The paper's Fig. 2 solution: p = A sin(omega t - k x) for x <= c0 t, 0 beyond."""
    return incoming_wave(x, t, amplitude, omega, c0, 0.0, +1)


def zones_pressure(x, t: float, zones, c0: float) -> np.ndarray:
    """Superposition of the waves sent by ``zones`` (each a sources.SourceZone), Pa."""
    p = np.zeros_like(np.asarray(x, dtype=np.float64))
    for z in zones:
        p = p + incoming_wave(x, t, z.amplitude, z.omega, c0, z.x_ref, z.direction)
    return p


def zones_velocity(x, t: float, zones, c0: float, rho0: float) -> np.ndarray:
    """Superposed particle velocity of the waves sent by ``zones``, m/s."""
    u = np.zeros_like(np.asarray(x, dtype=np.float64))
    for z in zones:
        u = u + z.direction * incoming_wave(x, t, z.amplitude, z.omega, c0, z.x_ref, z.direction) / (rho0 * c0)
    return u
