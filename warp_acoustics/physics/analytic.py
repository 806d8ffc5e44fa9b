"""Exact solutions of the linear acoustic equations: the paper's 1D scenes, then 2D and 3D.

A plane wave sent into the domain from ``x_ref`` in ``direction`` (+1 or -1),
starting at t = 0, has travelled ξ = direction (x - x_ref) into the domain and
reaches only ξ <= c0 t (d'Alembert: the field ahead of the front is at rest):

    p(x, t) = A sin(omega t - k ξ)   for ξ <= c0 t,   0 beyond,   k = omega / c0,
    u(x, t) = direction p(x, t) / (rho0 c0).

Behind x_ref (ξ < 0, the source zone) this is the prescribed incoming wave.
Linear waves superpose, so a scene with several zones sums their waves.

Further down, in 1, 2 and 3 dimensions: the periodic Gaussian pulse (:func:`periodic_gaussian`,
:func:`min_sigma`), the fields of monopole point sources (:func:`monopole_pressure`,
:func:`monopole_velocity`, :func:`superpose`, :func:`nodal_lines_2d`), rigid-room modes
(:func:`room_mode_frequencies`) and the coefficients of an interface between two media
(:func:`interface_coefficients`, :func:`snell_angle`).
"""

from __future__ import annotations

import itertools as _itertools
import math as _math

import numpy as np

from warp_acoustics import validation as _validation
from warp_acoustics.errors import ConfigError as _ConfigError
from warp_acoustics.model.point_sources import PointSource as _PointSource
from warp_acoustics.model.point_sources import bandwidth_hz as _bandwidth_hz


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


# ---------------------------------------------------------------------------------------------
# Exact solutions in 1, 2 and 3 dimensions: a periodic Gaussian pulse and monopole point sources
# ---------------------------------------------------------------------------------------------
#
# The continuous linear acoustic equations  p_t = -rho0 c0^2 div u,  rho0 u_t = -grad p.
#
# Periodic box: a Fourier mode p = P e^{i k.x}, u = U e^{i k.x} with U(0) = 0 evolves as
#     P(t) = P(0) cos(c0 |k| t),   U(t) = -i k P(0) sin(c0 |k| t) / (rho0 c0 |k|)
# (then rho0 U' = -i k P and P' = -rho0 c0^2 i k.U = -c0 |k| P(0) sin(c0 |k| t)).
#
# Monopole of volume velocity Q(t) at the origin (continuity dδρ/dt + rho0 div u = rho0 Q δ(x)):
#     p_tt - c0^2 lap p = c0^2 rho0 Q'(t) δ(x), so p = c0^2 rho0 Q' * G with the causal Green's
#     function G of the wave operator: 3D δ(t - r/c0) / (4 pi c0^2 r); 2D H(t - r/c0) /
#     (2 pi c0^2 sqrt(t^2 - r^2/c0^2)); 1D H(t - r/c0) / (2 c0).

#: |Fourier coefficient| / peak below which the spectral tail of a sampled Gaussian is round-off
SPECTRAL_TAIL = 1e-13
#: spectral terms smaller than this (relative) are left out of periodic_gaussian's alias sums
_NEGLIGIBLE = 1e-20


def min_sigma(dx: float) -> float:
    """The narrowest Gaussian (standard deviation, m) a lattice of spacing ``dx`` carries to round-off.

    The smallest sigma with exp(-sigma^2 k_nyq^2 / 2) <= SPECTRAL_TAIL (1e-13) at the lattice's
    Nyquist wavenumber k_nyq = pi / dx: sigma = dx sqrt(2 ln 1e13) / pi, about 2.46 dx.
    """
    dx = _validation.positive("dx", dx)
    return dx * _math.sqrt(2.0 * _math.log(1.0 / SPECTRAL_TAIL)) / _math.pi


def _vector(name, value, d):
    try:
        v = np.asarray(value, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise _ConfigError(name, f"must be {d} finite numbers, got {value!r}") from None
    if v.size != d or not np.all(np.isfinite(v)):
        raise _ConfigError(name, f"must be {d} finite numbers, got {value!r}")
    return v


def _shape(shape):
    try:
        dims = tuple(shape)
    except TypeError:
        raise _ConfigError("shape", f"must be a tuple of 1 to 3 integers >= 1, got {shape!r}") from None
    if not 1 <= len(dims) <= 3:
        raise _ConfigError("shape", f"must be a tuple of 1 to 3 integers >= 1, got {shape!r}")
    return tuple(_validation.positive_int("shape", n) for n in dims)


def periodic_gaussian(shape, lo, dx, center, sigma, amplitude, c0, rho0, t):
    """Exact (p, u) at time ``t`` of a Gaussian pressure pulse released at rest in a periodic box.

    The box has ``shape`` (d ints, d = 1, 2, 3) cells of spacing ``dx`` (m) per axis, starts at
    ``lo`` (d, m) and has period L = shape dx on each axis. At t = 0,
    p = amplitude Σ_images exp(-|x - center - n L|^2 / (2 sigma^2)) (Pa) and u = 0. The
    periodised Gaussian's Fourier coefficients are, for k = 2 pi m / L,

        c_k = amplitude (2 pi sigma^2)^(d/2) / prod(L) exp(-sigma^2 |k|^2 / 2) exp(-i k.center),

    and each mode evolves as in the comment above this function. The series is evaluated at
    the lattice points x = lo + i dx (i = 0 .. shape - 1) with an inverse FFT; modes beyond the
    lattice's Nyquist wavenumber are folded onto their lattice aliases until their terms are
    below 1e-20 of the largest, so the values are those of the continuous solution for any
    sigma >= dx / 2 (and exactly band-limited on the lattice when sigma >= min_sigma(dx)).

    Returns:
        p: (N,) Pa and u: (N, d) m/s, N = prod(shape), flattened with axis 0 fastest
        (particle index i = ix + nx (iy + ny iz)).
    """
    shape = _shape(shape)
    d = len(shape)
    lo = _vector("lo", lo, d)
    center = _vector("center", center, d)
    dx = _validation.positive("dx", dx)
    sigma = _validation.positive("sigma", sigma)
    if sigma < 0.5 * dx:
        raise _ConfigError("sigma", f"must be >= dx / 2 = {0.5 * dx:g} m for the alias sums to close, got {sigma!r}")
    amplitude = _validation.finite("amplitude", amplitude)
    c0 = _validation.positive("c0", c0)
    rho0 = _validation.positive("rho0", rho0)
    t = _validation.finite("t", t)
    n = np.array(shape)
    length = n * dx
    pref = amplitude * (2.0 * _math.pi * sigma**2) ** (d / 2.0) / np.prod(length)
    # aliases q per axis: wavenumbers of alias q != 0 start at (2|q| - 1) pi / dx
    q_max = 1
    while _math.exp(-0.5 * (sigma * (2 * q_max + 1) * _math.pi / dx) ** 2) > _NEGLIGIBLE:
        q_max += 1
    p_hat = np.zeros(shape, dtype=np.complex128)
    u_hat = np.zeros((d,) + shape, dtype=np.complex128)
    base = [np.fft.fftfreq(n_a, 1.0 / n_a) for n_a in shape]     # integer modes in FFT order
    for q in _itertools.product(range(-q_max, q_max + 1), repeat=d):
        k_min2 = sum(((2 * abs(qa) - 1) * _math.pi / dx) ** 2 for qa in q if qa != 0)
        if _math.exp(-0.5 * sigma**2 * k_min2) < _NEGLIGIBLE:
            continue
        k_axes = [2.0 * _math.pi * (base[a] + q[a] * shape[a]) / length[a] for a in range(d)]
        k = np.meshgrid(*k_axes, indexing="ij")
        kk = np.sqrt(sum(ka**2 for ka in k))
        # e^{i k.x} at x = lo + i dx is e^{i k.lo} times the FFT's e^{2 pi i m i / n}
        phase = sum(ka * (center[a] - lo[a]) for a, ka in enumerate(k))
        c = pref * np.exp(-0.5 * sigma**2 * kk**2) * np.exp(-1j * phase)
        p_hat += c * np.cos(c0 * kk * t)
        with np.errstate(invalid="ignore", divide="ignore"):
            s = np.where(kk > 0.0, np.sin(c0 * kk * t) / (rho0 * c0 * kk), 0.0)
        for a in range(d):
            u_hat[a] += -1j * k[a] * c * s
    total = float(np.prod(n))
    p = np.real(np.fft.ifftn(p_hat)) * total
    u = np.stack([np.real(np.fft.ifftn(u_hat[a])) * total for a in range(d)], axis=-1)
    return p.reshape(-1, order="F"), u.reshape(-1, d, order="F")


# ---- monopoles ------------------------------------------------------------------------------

_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)
_PULSE_HALF_WIDTH = 2.4     # Ricker and Gaussian Q'(t) < 1e-20 of its peak beyond |t - t0| = 2.4 / f0
_PANEL_PERIODS = 0.5       # longest quadrature panel in tau, in periods of the highest frequency
_PANEL_W = 1.0             # longest quadrature panel in w


def _support(source):
    """Segments [a, b] in time (s) between which Q' is smooth and outside which it is negligible."""
    f0 = source.frequency
    if source.waveform == "harmonic":
        tr = source.ramp_time
        return [(0.0, tr), (tr, np.inf)] if tr > 0.0 else [(0.0, np.inf)]
    half = _PULSE_HALF_WIDTH / f0
    return [(source.delay - half, source.delay + half)]


def _quadrature_frequency(source) -> float:
    """The highest frequency Q' carries (Hz), sets the panels of the 2D time integrals."""
    if source.waveform == "harmonic":
        return source.frequency * (1.0 + (1.0 / source.ramp if source.ramp > 0.0 else 0.0))
    return _bandwidth_hz(source)


def _green2d(r, t, source, c0, weight_cosh):
    """∫_0^inf Q'(t - a cosh w) [cosh w if weight_cosh] dw, a = r / c0, with an abrupt start's jump.

    This is ∫ Q'(tau) dtau / sqrt((t - tau)^2 - a^2) over tau < t - a written with
    tau = t - a cosh w, which removes the inverse-square-root singularity. Each smooth piece of
    Q' (between the kinks of a harmonic start, inside a pulse's support) is integrated with
    8-point Gauss-Legendre panels, each panel no longer than 1 in w and half a period
    of the highest frequency in tau.
    """
    r = np.asarray(r, dtype=np.float64)
    flat = r.reshape(-1)
    out = np.zeros(flat.size)
    a_all = flat / c0
    top_all = t - a_all                                           # tau at the wave front
    dtau = _PANEL_PERIODS / _quadrature_frequency(source)
    x_n, w_n = _GAUSS_NODES, _GAUSS_WEIGHTS
    chunk = 2048
    for seg_lo, seg_hi in _support(source):
        for start in range(0, flat.size, chunk):
            a = a_all[start:start + chunk]
            top = top_all[start:start + chunk]
            hi = np.minimum(seg_hi, top)
            live = hi > seg_lo
            if not np.any(live):
                continue
            a, top, hi = a[live], top[live], hi[live]
            y_near, y_far = top - hi, top - seg_lo                # y = a (cosh w - 1) >= 0
            w_near = _acosh1p(y_near / a)
            w_far = _acosh1p(y_far / a)
            m_w = int(np.ceil(np.max(w_far - w_near) / _PANEL_W))
            m_t = int(np.ceil(np.max(y_far - y_near) / dtau))
            s_w = np.linspace(0.0, 1.0, m_w + 1)
            s_t = np.linspace(0.0, 1.0, m_t + 1)
            grid_w = w_near[:, None] + (w_far - w_near)[:, None] * s_w[None, :]
            y_t = y_near[:, None] + (y_far - y_near)[:, None] * s_t[None, :]
            grid_t = _acosh1p(y_t / a[:, None])
            edges = np.sort(np.concatenate([grid_w, grid_t], axis=1), axis=1)
            left, right = edges[:, :-1], edges[:, 1:]
            half = 0.5 * (right - left)
            w = (0.5 * (left + right))[:, :, None] + half[:, :, None] * x_n[None, None, :]
            tau = top[:, None, None] - 2.0 * a[:, None, None] * np.sinh(0.5 * w) ** 2
            f = source.dq(tau)
            if weight_cosh:
                f = f * np.cosh(w)
            part = np.sum(f * w_n[None, None, :] * half[:, :, None], axis=(1, 2))
            idx = np.arange(start, min(start + chunk, flat.size))[live]
            out[idx] += part
    if source.waveform == "harmonic" and source.ramp == 0.0:
        # an abrupt start: Q jumps by Q(0+) at tau = 0, Q' holds Q(0+) δ(tau)
        jump = float(source.q(0.0))
        reached = top_all > 0.0
        with np.errstate(invalid="ignore", divide="ignore"):
            root = np.sqrt(np.maximum(t**2 - a_all**2, 0.0))
            term = jump / root if not weight_cosh else jump * t / (a_all * root)
        out += np.where(reached, term, 0.0)
    return out.reshape(r.shape)


def _acosh1p(z):
    """acosh(1 + z) for z >= 0, accurate for small z."""
    z = np.maximum(z, 0.0)
    return np.log1p(z + np.sqrt(z * (z + 2.0)))


def _distances(r, dim):
    r = np.asarray(r, dtype=np.float64)
    if not np.all(np.isfinite(r)):
        raise _ConfigError("r", "must be finite distances in m")
    if dim == 1:
        if np.any(r < 0.0):
            raise _ConfigError("r", "must be distances >= 0 m")
    elif np.any(r <= 0.0):
        raise _ConfigError("r", f"must be distances > 0 m in {dim}D (the field of a point source is singular at r = 0)")
    return r


def _monopole_args(t, source, rho0, c0, dim):
    _validation.instance("source", source, _PointSource)
    if isinstance(dim, (bool, np.bool_)) or dim not in (1, 2, 3):
        raise _ConfigError("dim", f"must be 1, 2 or 3, got {dim!r}")
    return _validation.finite("t", t), _validation.positive("rho0", rho0), _validation.positive("c0", c0)


def monopole_pressure(r, t, source, rho0, c0, dim):
    """Free-field pressure (Pa) at distances ``r`` (m) from a monopole of volume velocity Q = source.q.

    dim 3: p = rho0 Q'(t - r/c0) / (4 pi r).
    dim 2: p = rho0 / (2 pi) ∫_{-inf}^{t - r/c0} Q'(tau) / sqrt((t - tau)^2 - r^2/c0^2) dtau
           = rho0 / (2 pi) ∫_0^inf Q'(t - (r/c0) cosh w) dw  (by Gauss-Legendre panels, see
           _green2d; vectorised over r).
    dim 1: p = rho0 c0 Q(t - r/c0) / 2.
    An abrupt harmonic start (ramp 0) with sin(phase) != 0 makes Q jump; in 3D the impulse it
    radiates on the front r = c0 t is not in the returned values (2D and 1D include the jump).
    """
    t, rho0, c0 = _monopole_args(t, source, rho0, c0, dim)
    r = _distances(r, dim)
    if dim == 3:
        return rho0 * source.dq(t - r / c0) / (4.0 * _math.pi * r)
    if dim == 1:
        return 0.5 * rho0 * c0 * source.q(t - r / c0)
    return rho0 / (2.0 * _math.pi) * _green2d(r, t, source, c0, weight_cosh=False)


def monopole_velocity(r, t, source, rho0, c0, dim):
    """Radial particle velocity (m/s, positive away from the source) of the monopole, from rho0 u_t = -p_r.

    dim 3: u = Q(t - r/c0) / (4 pi r^2) + Q'(t - r/c0) / (4 pi r c0).
    dim 2: u = 1 / (2 pi c0) ∫_0^inf Q'(t - (r/c0) cosh w) cosh w dw.
    dim 1: u = Q(t - r/c0) / 2.
    Near the source the volume flux through a sphere (circle, pair of points) tends to Q(t).
    """
    t, rho0, c0 = _monopole_args(t, source, rho0, c0, dim)
    r = _distances(r, dim)
    tr = t - r / c0
    if dim == 3:
        return source.q(tr) / (4.0 * _math.pi * r**2) + source.dq(tr) / (4.0 * _math.pi * r * c0)
    if dim == 1:
        return 0.5 * source.q(tr)
    return _green2d(r, t, source, c0, weight_cosh=True) / (2.0 * _math.pi * c0)


def superpose(points, sources, t, rho0, c0, dim, box=None):
    """Sum of monopole_pressure (Pa) of ``sources`` at ``points`` (N, dim), m.

    ``box``: None (free field) or (dim,) periods per axis (np.inf or 0 for an open axis);
    on periodic axes every image source whose signal can have arrived by time t is added.
    """
    sources = list(sources)
    if isinstance(dim, (bool, np.bool_)) or dim not in (1, 2, 3):
        raise _ConfigError("dim", f"must be 1, 2 or 3, got {dim!r}")
    t = _validation.finite("t", t)
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim == 1 and dim == 1:
        pts = pts[:, None]
    if pts.ndim != 2 or pts.shape[1] != dim or not np.all(np.isfinite(pts)):
        raise _ConfigError("points", f"must be an (N, {dim}) array of finite coordinates in m")
    period = _validation.periods(box, dim)
    p = np.zeros(pts.shape[0])
    for src in sources:
        pos = np.asarray(src.position, dtype=np.float64)
        if pos.size != dim:
            raise _ConfigError("sources", f"positions must have {dim} coordinates, got {src.position!r}")
        earliest = min(a for a, _ in _support(src))
        reach = c0 * (t - earliest)
        if reach <= 0.0:
            continue
        ranges = [range(-int(np.ceil(reach / L)) - 1, int(np.ceil(reach / L)) + 2) if np.isfinite(L) else range(0, 1)
                  for L in period]
        for shift in _itertools.product(*ranges):
            offset = np.array([s * L if np.isfinite(L) else 0.0 for s, L in zip(shift, period)])
            r = np.linalg.norm(pts - (pos + offset), axis=1)
            near = r < reach
            if np.any(near):
                p[near] += monopole_pressure(r[near], t, src, rho0, c0, dim)
    return p


def nodal_lines_2d(s1, s2, wavelength, n_max, extent=None, n_points=201):
    """Predicted nodal curves of two coherent in-phase monopoles at ``s1`` and ``s2`` (2D, m).

    The fields cancel where the path difference is an odd number of half wavelengths,
    r1 - r2 = ±(n + 1/2) lambda: a hyperbola branch with foci s1, s2 for each n = 0 .. n_max
    with (n + 1/2) lambda < |s1 - s2|. Each branch is sampled at ``n_points`` points out to
    ``extent`` (m, default 5 |s1 - s2|) from the midpoint of the sources.

    Returns:
        a list of dicts {"n", "sign" (+1: r1 - r2 = +(n + 1/2) lambda, the branch nearer s2),
        "path_difference" (m), "xy" ((n_points, 2) m)}.
    """
    s1, s2 = _vector("s1", s1, 2), _vector("s2", s2, 2)
    wavelength = _validation.positive("wavelength", wavelength)
    n_max = _validation.integer("n_max", n_max, 0)
    sep = np.linalg.norm(s2 - s1)
    if sep == 0.0:
        raise _ConfigError("s2", "must differ from s1")
    extent = 5.0 * sep if extent is None else _validation.positive("extent", extent)
    n_points = _validation.integer("n_points", n_points, 3)
    mid, axis = 0.5 * (s1 + s2), (s2 - s1) / sep
    normal = np.array([-axis[1], axis[0]])
    c = 0.5 * sep
    lines = []
    for n in range(n_max + 1):
        half_diff = 0.5 * (n + 0.5) * wavelength          # A: half the path difference
        if half_diff >= c:
            break
        b = _math.sqrt(c**2 - half_diff**2)
        s_max = _math.asinh(extent / b)
        s = np.linspace(-s_max, s_max, n_points)
        for sign in (+1, -1):
            along = sign * half_diff * np.cosh(s)
            across = b * np.sinh(s)
            xy = mid[None, :] + along[:, None] * axis[None, :] + across[:, None] * normal[None, :]
            lines.append({"n": n, "sign": sign, "path_difference": sign * 2.0 * half_diff, "xy": xy})
    return lines


# ---- rooms and interfaces ---------------------------------------------------------------------

def room_mode_frequencies(lengths, n_modes=10, c0=None):
    """The ``n_modes`` lowest eigenfrequencies of a rigid rectangular room (2D or 3D), sorted.

    Rigid walls (∂p/∂n = 0) give the modes p = Π_a cos(m_a pi x_a / L_a), m_a >= 0, at
    f = (c0 / 2) sqrt(Σ_a (m_a / L_a)^2); the constant (0, 0[, 0]) mode is left out.

    Args:
        lengths: (Lx, Ly) or (Lx, Ly, Lz), m.
        n_modes: how many modes to return (>= 1).
        c0: speed of sound, m/s (required).

    Returns:
        a list of dicts {"m", "n", ("l",) "f_hz"}, by frequency (ties by the indices).
    """
    if c0 is None:
        raise _ConfigError("c0", "is required (speed of sound in m/s, > 0)")
    c0 = _validation.positive("c0", c0)
    n_modes = _validation.positive_int("n_modes", n_modes)
    try:
        dims = [float(v) for v in lengths]
    except (TypeError, ValueError):
        raise _ConfigError("lengths", f"must be 2 or 3 lengths > 0 m, got {lengths!r}") from None
    if len(dims) not in (2, 3):
        raise _ConfigError("lengths", f"must be 2 or 3 lengths > 0 m, got {lengths!r}")
    dims = [_validation.positive("lengths", v) for v in dims]
    # a mode with an index above n_modes on some axis lies above that axis's first n_modes modes
    modes = []
    for idx in _itertools.product(range(n_modes + 1), repeat=len(dims)):
        if any(idx):
            f = 0.5 * c0 * _math.sqrt(sum((m / length) ** 2 for m, length in zip(idx, dims)))
            modes.append((f, idx))
    modes.sort()
    names = ("m", "n", "l")
    return [dict({names[a]: int(v) for a, v in enumerate(idx)}, f_hz=f) for f, idx in modes[:n_modes]]


def interface_coefficients(rho1, c1, rho2, c2):
    """(R, T): reflected and transmitted pressure over incident at normal incidence, medium 1 -> 2.

    Continuity of pressure (1 + R = T) and of normal velocity ((1 - R) / Z1 = T / Z2), Z = rho0 c0:
    R = (Z2 - Z1) / (Z2 + Z1), T = 2 Z2 / (Z1 + Z2).
    """
    z1 = _validation.positive("rho1", rho1) * _validation.positive("c1", c1)
    z2 = _validation.positive("rho2", rho2) * _validation.positive("c2", c2)
    return (z2 - z1) / (z2 + z1), 2.0 * z2 / (z1 + z2)


def snell_angle(theta1, c1, c2):
    """Refraction angle (rad) for incidence ``theta1`` (rad from the normal, |theta1| <= pi/2),
    from sin(theta2) / sin(theta1) = c2 / c1; None past the critical angle (total reflection)."""
    theta1 = _validation.finite("theta1", theta1)
    if abs(theta1) > 0.5 * _math.pi:
        raise _ConfigError("theta1", f"must be an angle from the normal in [-pi/2, pi/2] rad, got {theta1!r}")
    s = _validation.positive("c2", c2) / _validation.positive("c1", c1) * _math.sin(theta1)
    if abs(s) > 1.0:
        return None
    return _math.asin(s)
