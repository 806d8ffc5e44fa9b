"""Exact scattering of a harmonic plane wave by a rigid circular cylinder (2D), time factor e^{-iωt}.

Incident wave p_i = p0 e^{i(k x - ω t)} (k = ω / c0, travelling towards +x), written in polar
coordinates about the cylinder's axis by the Jacobi-Anger expansion

    e^{i k r cos θ} = Σ_{n >= 0} ε_n i^n J_n(k r) cos(n θ),       ε_0 = 1, ε_n = 2 (n >= 1).

A rigid cylinder of radius a (∂(p_i + p_s)/∂r = 0 at r = a) scatters the outgoing field (H^(1)_n is
outgoing with e^{-iωt})

    p_s(r, θ) = -p0 Σ_{n >= 0} ε_n i^n [J'_n(k a) / H'_n(k a)] H^(1)_n(k r) cos(n θ)     (Pa),

the complex amplitude of the physical field Re(p_s e^{-iωt}). The terms fall off faster than
geometrically once n exceeds k r (J'_n(k a) / H'_n(k a) ~ (k a / 2)^{2n} / (n! (n - 1)!)): the
series is summed to n_max = ceil(k r_max) + 30, far past that. Velocities follow from the
momentum equation, u = ∇p / (i ω ρ0).

Shapes: ``r``, ``theta`` broadcast together (m, rad); returns complex arrays of their shape.
"""

from __future__ import annotations

import math

import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.validation import positive

#: terms past k r_max that the series keeps
EXTRA_TERMS = 30


def terms_needed(kr_max: float) -> int:
    """The number of terms n = 0 .. n_max - 1 summed for k r <= ``kr_max`` (module doc)."""
    return int(math.ceil(kr_max)) + EXTRA_TERMS


def _check(ka, r, a):
    ka = positive("ka", ka)
    r = np.asarray(r, dtype=np.float64)
    if np.any(r < a * (1.0 - 1e-12)):
        raise ConfigError("r", f"the scattered field is defined outside the cylinder, r >= a = {a:g} m")
    return ka, r


def scattering_coefficients(ka: float, n_terms: int) -> np.ndarray:
    """c_n = -ε_n i^n J'_n(ka) / H'_n(ka), n = 0 .. n_terms - 1 (complex, dimensionless)."""
    from scipy.special import h1vp, jvp

    ka = positive("ka", ka)
    n = np.arange(int(n_terms))
    eps = np.where(n == 0, 1.0, 2.0)
    return -eps * (1j ** n) * jvp(n, ka) / h1vp(n, ka)


def _series(r, theta, ka: float, radius: float, amplitude: float, n_terms, radial) -> np.ndarray:
    """amplitude Σ_n c_n radial(n, k, k r) cos(n θ) over the series' terms (the two fields below)."""
    a = positive("radius", radius)
    ka, r = _check(ka, r, a)
    k = ka / a
    theta = np.asarray(theta, dtype=np.float64)
    r, theta = np.broadcast_arrays(r, theta)
    n_terms = terms_needed(k * float(np.max(r, initial=a))) if n_terms is None else int(n_terms)
    c = scattering_coefficients(ka, n_terms)
    out = np.zeros(r.shape, dtype=complex)
    for n in range(n_terms):
        out += c[n] * radial(n, k, k * r) * np.cos(n * theta)
    return amplitude * out


def rigid_cylinder_scattered(r, theta, ka: float, radius: float = 1.0, amplitude: float = 1.0,
                             n_terms: int = None) -> np.ndarray:
    """The complex scattered pressure p_s(r, θ) (Pa) of the module doc, for a cylinder of ``radius`` a (m)
    at k a = ``ka`` (k = ka / a), incident amplitude ``amplitude`` p0 (Pa); r >= a (m), θ from +x (rad).
    ``n_terms``: terms of the series (default :func:`terms_needed` of k r_max)."""
    from scipy.special import hankel1

    return _series(r, theta, ka, radius, amplitude, n_terms, lambda n, k, kr: hankel1(n, kr))


def rigid_cylinder_scattered_radial_derivative(r, theta, ka: float, radius: float = 1.0, amplitude: float = 1.0,
                                               n_terms: int = None) -> np.ndarray:
    """∂p_s/∂r (Pa/m), complex, of :func:`rigid_cylinder_scattered` (same arguments)."""
    from scipy.special import h1vp

    return _series(r, theta, ka, radius, amplitude, n_terms, lambda n, k, kr: k * h1vp(n, kr))


def plane_wave(x, k: float, amplitude: float = 1.0) -> np.ndarray:
    """The incident complex pressure p0 e^{i k x} (Pa) at positions ``x`` (N, d), m (x = x[:, 0])."""
    x = np.asarray(x, dtype=np.float64)
    return amplitude * np.exp(1j * k * x[:, 0])
