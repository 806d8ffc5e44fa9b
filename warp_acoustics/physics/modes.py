"""Exact acoustic modes of a circular room (2D): p_mn(r, θ, t) = J_m(k_mn r) cos(m θ + φ) cos(2π f_mn t); the
tabulated modes of the L-shaped room, the exact ones of a rectangle or a box, and those of a spherical room
(below: f_ln = c0 x_ln / (2 π R), x_ln the zeros of j_l' (rigid) or j_l (release), multiplicity 2 l + 1).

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


def _with_frequencies(zeros, wall: str, n_modes: int, radius: float, c0: float) -> list:
    """``zeros(wall, n_modes)``'s rows of a ball room (each with its zero ``z``) given f_hz = c0 z / (2 π R)."""
    radius = positive("radius", radius)
    c0 = positive("c0", c0)
    rows = zeros(wall, n_modes)
    for r in rows:
        r["f_hz"] = c0 * r["z"] / (2.0 * math.pi * radius)
    return rows


def disc_mode_frequencies(radius: float, n_modes: int = 10, c0: float = 343.0, wall: str = "rigid") -> list:
    """The ``n_modes`` lowest distinct mode frequencies of a disc of ``radius`` (m), c0 (m/s), ``wall`` rigid or
    release: each {m, n, z, multiplicity, f_hz} with f_hz = c0 z / (2 π R), lowest first."""
    return _with_frequencies(disc_mode_zeros, wall, n_modes, radius, c0)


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


# ---- the L-shaped room ---------------------------------------------------------------------------------------------

#: The canonical L-shaped domain: the square [-1, 1]^2 less the quadrant [0, 1] x [-1, 0] (side 2, area 3), its
#: vertices counter-clockwise from the re-entrant corner (0, 0), whose interior angle is 3 π / 2.
L_SHAPE_VERTICES = ((0.0, 0.0), (0.0, -1.0), (-1.0, -1.0), (-1.0, 1.0), (1.0, 1.0), (1.0, 0.0))

#: The five lowest eigenvalues λ of -Δ on the canonical L (side 2) with u = 0 on the boundary (a membrane; the
#: pressure-release room), each once per eigenfunction, lowest first. λ_1, λ_2, λ_4, λ_5: Fox, Henrici & Moler,
#: "Approximations and bounds for eigenvalues of elliptic operators", SIAM J. Numer. Anal. 4 (1967) 89-102, to the
#: digits of Trefethen & Betcke, "Computed eigenmodes of planar regions", Contemp. Math. 412 (2006) 297-314
#: (λ_1 = 9.6397238440219 to 14 digits); λ_3 = 2 π^2 exactly: sin(π x) sin(π y) vanishes on every edge of the L.
L_SHAPE_DIRICHLET = (9.6397238440219, 15.1972519264, 19.7392088022, 29.5214811, 31.9126360)

#: The five lowest non-zero eigenvalues of -Δ on the canonical L (side 2) with ∂u/∂n = 0 on the boundary (the rigid
#: room; the constant mode λ = 0 left out), each once per eigenfunction: M. Dauge, "Benchmark computations for
#: Maxwell equations for the approximation of highly singular solutions" (IRMAR, Université de Rennes 1, 2004), the
#: L-shaped domain's Maxwell eigenvalues, which are the Neumann Laplacian's non-zero ones. λ_3 = λ_4 = π^2 exactly:
#: cos(π x) and cos(π y) have ∂u/∂n = 0 on every edge.
L_SHAPE_NEUMANN = (1.4756218241, 3.5340313668, 9.8696044011, 9.8696044011, 11.3894793979)

#: two tabulated eigenvalues within this relative distance are one (multiple) eigenvalue: one spectral line
_SAME_LINE_REL = 1e-9


def l_shape_eigenvalues(wall: str) -> tuple:
    """The tabulated eigenvalues λ of the canonical L (side 2, module constants), ``wall`` rigid (Neumann) or
    release (Dirichlet); dimensionless (λ of side 2, in m^-2 for side 2 m)."""
    choice("wall", wall, WALLS)
    return L_SHAPE_NEUMANN if wall == "rigid" else L_SHAPE_DIRICHLET


def l_shape_mode_frequencies(side: float, c0: float = 343.0, wall: str = "rigid", n_modes: int = None) -> list:
    """The tabulated mode frequencies of an L-shaped room of ``side`` L (m; the L of module doc scaled by L / 2),
    ``c0`` (m/s), ``wall`` rigid or release: the distinct spectral lines lowest first, each {n, lam, multiplicity,
    f_hz} with n the index (from 1) of its first eigenvalue, lam the side-2 eigenvalue and

        f = c0 sqrt(λ) / (2 π) (2 / L)                                        (Hz)

    (λ scales as 1 / L^2). ``n_modes``: at most this many lines (None: every tabulated one)."""
    side = positive("side", side)
    c0 = positive("c0", c0)
    lams = l_shape_eigenvalues(wall)
    rows = []
    for k, lam in enumerate(lams):
        if rows and abs(lam / rows[-1]["lam"] - 1.0) < _SAME_LINE_REL:
            rows[-1]["multiplicity"] += 1
            continue
        rows.append(dict(n=k + 1, lam=lam, multiplicity=1, f_hz=c0 * math.sqrt(lam) / (2.0 * math.pi) * (2.0 / side)))
    if n_modes is not None:
        rows = rows[:positive_int("n_modes", n_modes)]
    return rows


#: the mode indices of a box's axes (x, y, z)
BOX_INDICES = ("m", "n", "q")


def rectangle_mode_frequencies(lengths, n_modes: int = 10, c0: float = 343.0, wall: str = "rigid") -> list:
    """The ``n_modes`` lowest distinct mode frequencies of the rectangle [0, Lx] x [0, Ly] (or the box
    [0, Lx] x [0, Ly] x [0, Lz]; ``lengths`` m), ``wall`` rigid (p = cos(m π x / Lx) cos(n π y / Ly) (cos(q π z / Lz)),
    indices >= 0, the constant mode left out) or release (sines, indices >= 1): each {m, n, (q,) multiplicity, f_hz},
    f = (c0 / 2) sqrt((m / Lx)^2 + (n / Ly)^2 (+ (q / Lz)^2)), lowest first (ties by m, then n)."""
    import itertools

    choice("wall", wall, WALLS)
    try:
        lengths = [float(v) for v in lengths]
    except (TypeError, ValueError):
        lengths = []
    if len(lengths) not in (2, 3):
        raise ConfigError("lengths", "must be the 2 or 3 side lengths of a rectangle or a box, m")
    lengths = [positive("lengths", v) for v in lengths]
    n_modes = positive_int("n_modes", n_modes)
    c0 = positive("c0", c0)
    first = 0 if wall == "rigid" else 1
    names = BOX_INDICES[:len(lengths)]
    rows = []
    for idx in itertools.product(range(first, n_modes + 2), repeat=len(lengths)):
        if not any(idx):
            continue
        rows.append(dict(zip(names, idx), f_hz=0.5 * c0 * math.sqrt(sum((k / ln) ** 2 for k, ln in zip(idx, lengths)))))
    rows.sort(key=lambda r: (r["f_hz"],) + tuple(r[k] for k in names[:-1]))
    lines = []
    for r in rows:
        if lines and abs(r["f_hz"] / lines[-1]["f_hz"] - 1.0) < _SAME_LINE_REL:
            lines[-1]["multiplicity"] += 1
            continue
        lines.append(dict(r, multiplicity=1))
    return lines[:n_modes]


# ---- the spherical room ---------------------------------------------------------------------------------------------

def spherical_bessel_zeros(l: int, n: int, derivative: bool = False) -> np.ndarray:
    """The ``n`` lowest positive zeros of the spherical Bessel function j_l (or of j_l' where ``derivative``; the zero
    of j_0' at x = 0 left out): sign changes on a grid of step 0.05 (zeros of j_l and j_l' are more than 2 apart)
    refined by Brent's method to 1e-14."""
    from scipy.optimize import brentq
    from scipy.special import spherical_jn

    f = lambda x: spherical_jn(l, x, derivative=derivative)  # noqa: E731
    out = []
    x0 = 1e-6
    while len(out) < n:
        grid = np.arange(x0, x0 + 20.0 + 1e-12, 0.05)
        v = f(grid)
        for k in np.nonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)[0]:
            out.append(brentq(f, grid[k], grid[k + 1], xtol=1e-14, rtol=1e-15))
            if len(out) == n:
                break
        x0 = grid[-1]
    return np.asarray(out)


def sphere_mode_zeros(wall: str, n_modes: int) -> list:
    """The ``n_modes`` lowest distinct x_ln of a spherical room, each {l, n, z, multiplicity = 2 l + 1}, lowest
    first: the zeros of j_l' (rigid; the constant mode left out, n counts from 1 for every l) or of j_l (release)."""
    choice("wall", wall, WALLS)
    n_modes = positive_int("n_modes", n_modes)
    rows = []
    l = 0
    while True:
        z = spherical_bessel_zeros(l, n_modes, derivative=(wall == "rigid"))
        if rows and len(rows) >= n_modes and z[0] > sorted(r["z"] for r in rows)[n_modes - 1]:
            break
        rows += [dict(l=l, n=k + 1, z=float(v), multiplicity=2 * l + 1) for k, v in enumerate(z)]
        l += 1
    rows.sort(key=lambda r: (r["z"], r["l"]))
    return rows[:n_modes]


def sphere_mode_frequencies(radius: float, n_modes: int = 10, c0: float = 343.0, wall: str = "rigid") -> list:
    """The ``n_modes`` lowest distinct mode frequencies of a spherical room of ``radius`` (m), c0 (m/s), ``wall``
    rigid or release: p_lmn = j_l(x_ln r / R) Y_lm(θ, φ) cos(2π f t), each {l, n, z, multiplicity, f_hz} with
    f_hz = c0 x_ln / (2 π R), lowest first."""
    return _with_frequencies(sphere_mode_zeros, wall, n_modes, radius, c0)
