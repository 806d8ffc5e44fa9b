"""Exact acoustic modes of a circular room (2D): p_mn(r, θ, t) = J_m(k_mn r) cos(m θ + φ) cos(2π f_mn t).

For a disc of radius R and sound speed c0 the modes of the wave equation are separable in polar
coordinates; the wall condition fixes k_mn = z_mn / R and

    f_mn = c0 z_mn / (2 π R)                                               (Hz)

* rigid wall (∂p/∂r = 0 at r = R): z_mn = j'_mn, the n-th positive zero of J'_m. The constant
  mode (m = 0, f = 0: the zero of J'_0 at the origin) is excluded, so n counts from 1 for every m;
* release wall (p = 0 at r = R): z_mn = j_mn, the n-th zero of J_m.

Each m > 0 frequency is double (cos m θ and sin m θ, multiplicity 2); m = 0 is single. The lists
below give distinct frequencies, lowest first, each once with its multiplicity, so that the ten
lowest are ten spectral lines a probe can see.
"""

from __future__ import annotations

import math

import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.validation import choice, positive, positive_int

WALLS = ("rigid", "release")


def disc_mode_zeros(wall: str, n_modes: int) -> list:
    """The ``n_modes`` lowest distinct z_mn (module doc), each {m, n, z, multiplicity}, lowest first."""
    from scipy.special import jn_zeros, jnp_zeros

    choice("wall", wall, WALLS)
    n_modes = positive_int("n_modes", n_modes)
    zeros = jnp_zeros if wall == "rigid" else jn_zeros
    # every m whose first zero (> m for both kinds) could be among the lowest, each with n_modes radial orders
    rows = []
    m = 0
    while True:
        z = zeros(m, n_modes)
        if rows and len(rows) >= n_modes and z[0] > sorted(r["z"] for r in rows)[n_modes - 1]:
            break
        rows += [dict(m=m, n=k + 1, z=float(v), multiplicity=1 if m == 0 else 2) for k, v in enumerate(z)]
        m += 1
    rows.sort(key=lambda r: (r["z"], r["m"]))
    return rows[:n_modes]


def disc_mode_frequencies(radius: float, n_modes: int = 10, c0: float = 343.0, wall: str = "rigid") -> list:
    """The ``n_modes`` lowest distinct mode frequencies of a disc of ``radius`` (m), c0 (m/s), ``wall`` rigid or
    release: each {m, n, z, multiplicity, f_hz} with f_hz = c0 z / (2 π R), lowest first."""
    radius = positive("radius", radius)
    c0 = positive("c0", c0)
    out = disc_mode_zeros(wall, n_modes)
    for r in out:
        r["f_hz"] = c0 * r["z"] / (2.0 * math.pi * radius)
    return out


def disc_mode_shape(m: int, z: float, radius: float, x, centre=(0.0, 0.0), phase: float = 0.0) -> np.ndarray:
    """J_m(z r / R) cos(m θ + phase) at points ``x`` (N, 2) m, about ``centre``: the mode's pressure shape."""
    from scipy.special import jv

    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 2:
        raise ConfigError("x", f"must be an (N, 2) array of positions in m; got shape {x.shape}")
    v = x - np.asarray(centre, dtype=np.float64)
    r = np.hypot(v[:, 0], v[:, 1])
    th = np.arctan2(v[:, 1], v[:, 0])
    return jv(m, z * r / positive("radius", radius)) * np.cos(m * th + phase)
