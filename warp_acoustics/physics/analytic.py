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
:func:`monopole_velocity`, :func:`superpose` with its tabulated 2D Green's function
:class:`Green2DTable` and its stop checks :func:`checked`, :func:`nodal_lines_2d`), rigid-room modes
(:func:`room_mode_frequencies`) and the coefficients of an interface between two media
(:func:`interface_coefficients`, :func:`snell_angle`).
"""

from __future__ import annotations

import contextlib as _contextlib
import contextvars as _contextvars
import dataclasses as _dataclasses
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


#: relative tolerance of a Green2DTable: its interpolation error estimate, against the table's largest |g|
GREEN2D_RTOL = 1e-9
#: source-point pairs per chunk of superpose (closed forms, tables) and of a direct 2D quadrature, between checks
_CHUNK_PAIRS = 1 << 18
_CHUNK_DIRECT = 1 << 11
_CHECK = _contextvars.ContextVar("warp_acoustics_exact_check", default=None)


@_contextlib.contextmanager
def checked(on_check):
    """Within the block, :func:`superpose` (and the tables it builds) call ``on_check()`` between chunks.

    ``on_check`` raises to stop the evaluation (e.g. on SIGINT: scenes/field_scene.py); a chunk is
    at most ``_CHUNK_PAIRS`` source-point pairs of closed forms or table look-ups, or ``_CHUNK_DIRECT``
    2D quadratures, so that checks come often. An ``on_check`` passed to :func:`superpose` itself wins.
    """
    token = _CHECK.set(on_check)
    try:
        yield
    finally:
        _CHECK.reset(token)


_SCALE = _contextvars.ContextVar("warp_acoustics_exact_scale", default=1.0)


@_contextlib.contextmanager
def as_if_scaled(factor: float):
    """Within the block, :func:`superpose` chooses and sizes its 2D tables as for ``factor`` times the
    source-point pairs it has: an estimate that evaluates an evenly spread subset of the points then pays
    what the whole set's evaluation will (the same table, interpolated at fewer points), not a direct
    quadrature that only a small set would choose."""
    token = _SCALE.set(float(factor))
    try:
        yield
    finally:
        _SCALE.reset(token)


def _no_check():
    return None


class Green2DTable:
    """g(r) = ∫_0^inf Q'(t - (r/c0) cosh w) dw of one signal of unit amplitude at one time t, tabulated in r.

    2D monopole fields are p = rho0 / (2 pi) Σ_j A_j g(r_j) (monopole_pressure); at a fixed t, g depends on r
    alone and is the same for every source of one signal (waveform, frequency, delay, phase, ramp), so it is
    computed once (by _green2d's quadrature) on nodes uniform in s = ln r (g ~ Q'(t) ln(1/r) near the source
    is linear in s there) covering [r_lo, r_hi], and interpolated by the cubic through the 4 nodes around s.

    Error: the cubic's error on a cell [s_k, s_k + h] is (σ + 1) σ (σ - 1) (σ - 2) h^4 g''''(ξ) / 24
    (σ = (s - s_k) / h), largest in magnitude at the midpoint σ = 1/2 (9/16 h^4 |g''''| / 24). The table
    measures that error at every cell's midpoint against the quadrature and halves h while more than 1/64
    of the cells (and more than 4) exceed ``rtol`` times the largest |g|. It then keeps the halved grid (the
    nodes and the midpoints: for g'''' smooth over a cell its error is 1/16 of the one measured) and marks
    each cell whose measurement failed, with 2 fine cells either side, for direct quadrature: where g is not
    smooth (an abrupt start's 1/sqrt front, a ramp's end, a pulse's edges) it is evaluated, not interpolated.
    ``max_nodes`` caps the table's quadratures; cells still failing there are evaluated directly.
    """

    def __init__(self, source, t, c0, r_lo, r_hi, rtol=GREEN2D_RTOL, max_nodes=1 << 17, on_check=None):
        _validation.instance("source", source, _PointSource)
        self.unit = _dataclasses.replace(source, amplitude=1.0)
        self.t, self.c0 = _validation.finite("t", t), _validation.positive("c0", c0)
        r_lo = _validation.positive("r_lo", r_lo)
        r_hi = max(_validation.positive("r_hi", r_hi), r_lo * (1.0 + 1e-6))
        self.rtol = _validation.positive("rtol", rtol)
        self._check = on_check or _no_check
        wavelength = c0 / _quadrature_frequency(self.unit)
        s_lo, s_hi = _math.log(r_lo), _math.log(r_hi)
        h = min(wavelength / 64.0 / r_hi, (s_hi - s_lo) / 8.0)
        n = int(np.ceil((s_hi - s_lo) / h))
        h = (s_hi - s_lo) / n
        self.s0 = s_lo - h                          # nodes s0 + k h, k = 0 .. n + 2: cells 1 .. n cover [s_lo, s_hi]
        g = self._direct(self.s0 + h * np.arange(n + 3))
        while True:
            mid = self._direct(self.s0 + h * (np.arange(g.size - 1) + 0.5))
            interp = (-g[:-3] + 9.0 * g[1:-2] + 9.0 * g[2:-1] - g[3:]) / 16.0   # cells 1 .. size - 3
            scale = max(float(np.max(np.abs(g))), float(np.max(np.abs(mid))))
            bad = np.abs(interp - mid[1:-1]) > self.rtol * scale
            merged = np.empty(2 * g.size - 1)
            merged[0::2], merged[1::2] = g, mid
            g, h = merged, 0.5 * h
            if int(bad.sum()) <= max(4, bad.size // 64) or 2 * g.size > max_nodes:
                break
        self.h, self.g, self.scale = h, g, scale
        direct = np.zeros(g.size - 1, dtype=bool)      # per fine cell
        for k in np.flatnonzero(bad) + 1:                # coarse cell k: fine cells 2k, 2k + 1
            direct[max(2 * k - 2, 0):2 * k + 4] = True
        self.direct = direct
        self.n_direct_cells = int(direct.sum())

    def _direct(self, s):
        out = np.empty(s.size)
        for a in range(0, s.size, _CHUNK_DIRECT):
            self._check()
            out[a:a + _CHUNK_DIRECT] = _green2d(np.exp(s[a:a + _CHUNK_DIRECT]), self.t, self.unit, self.c0, False)
        return out

    def __call__(self, r):
        """g at distances ``r`` (m, within [r_lo, r_hi]), any shape."""
        r = np.asarray(r, dtype=np.float64)
        flat = r.reshape(-1)
        u = (np.log(flat) - self.s0) / self.h
        k = np.clip(np.floor(u).astype(np.int64), 1, self.g.size - 3)
        f = u - k
        g = self.g
        out = (-f * (f - 1.0) * (f - 2.0) / 6.0 * g[k - 1] + (f + 1.0) * (f - 1.0) * (f - 2.0) / 2.0 * g[k]
               - (f + 1.0) * f * (f - 2.0) / 2.0 * g[k + 1] + (f + 1.0) * f * (f - 1.0) / 6.0 * g[k + 2])
        idx = np.flatnonzero(self.direct[k])
        for a in range(0, idx.size, _CHUNK_DIRECT):
            self._check()
            sel = idx[a:a + _CHUNK_DIRECT]
            out[sel] = _green2d(flat[sel], self.t, self.unit, self.c0, False)
        return out.reshape(r.shape)


def _signal_key(src):
    return (src.waveform, src.frequency, src.delay, src.phase, src.ramp)


def _pair_chunks(n_points, n_sources, per_chunk):
    """(rows, cols) slices covering n_points x n_sources pairs, about ``per_chunk`` pairs each."""
    cols = max(1, min(n_sources, per_chunk))
    rows = max(1, per_chunk // cols)
    for a in range(0, n_points, rows):
        for b in range(0, n_sources, cols):
            yield slice(a, a + rows), slice(b, b + cols)


def _near_distances(pts, pos, reach, dim):
    r2 = np.zeros((pts.shape[0], pos.shape[0]))
    for a in range(pts.shape[1]):
        r2 += (pts[:, a, None] - pos[None, :, a]) ** 2
    r = np.sqrt(r2)
    near = r < reach
    _distances(r[near], dim)
    return r, near


def superpose(points, sources, t, rho0, c0, dim, box=None, on_check=None, method="auto"):
    """Sum of monopole_pressure (Pa) of ``sources`` at ``points`` (N, dim), m.

    ``box``: None (free field) or (dim,) periods per axis (np.inf or 0 for an open axis);
    on periodic axes every image source whose signal can have arrived by time t is added.

    Sources of one signal (all fields but position and amplitude alike) are summed together,
    p = Σ_j A_j f(r_j) with f the unit source's radial field, in chunks of source-point pairs with
    ``on_check()`` (or that of :func:`checked`) called between them. 3D and 1D: the closed forms.
    2D (``method``): ``"table"`` interpolates a :class:`Green2DTable` of f (within GREEN2D_RTOL of its
    largest value, see there), ``"direct"`` integrates every pair (_green2d), ``"auto"`` takes the table
    where it costs fewer quadratures than the pairs.
    """
    sources = list(sources)
    if isinstance(dim, (bool, np.bool_)) or dim not in (1, 2, 3):
        raise _ConfigError("dim", f"must be 1, 2 or 3, got {dim!r}")
    if method not in ("auto", "table", "direct"):
        raise _ConfigError("method", f"must be auto, table or direct, got {method!r}")
    t = _validation.finite("t", t)
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim == 1 and dim == 1:
        pts = pts[:, None]
    if pts.ndim != 2 or pts.shape[1] != dim or not np.all(np.isfinite(pts)):
        raise _ConfigError("points", f"must be an (N, {dim}) array of finite coordinates in m")
    period = _validation.periods(box, dim)
    check = on_check or _CHECK.get() or _no_check
    p = np.zeros(pts.shape[0])
    if pts.shape[0] == 0:
        return p
    lo_pt, hi_pt = pts.min(axis=0), pts.max(axis=0)
    groups = {}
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
        group = groups.setdefault(_signal_key(src), (src, reach, [], []))
        shifts = np.array(list(_itertools.product(*ranges)), dtype=np.float64).reshape(-1, dim)
        images = pos[None, :] + shifts * np.where(np.isfinite(period), period, 0.0)[None, :]
        gap = np.linalg.norm(np.maximum(np.maximum(lo_pt[None, :] - images, images - hi_pt[None, :]), 0.0), axis=1)
        images = images[gap < reach]                  # else no point lies within reach of the image
        group[2].append(images)
        group[3].append(np.full(images.shape[0], src.amplitude))
    for src, reach, positions, amplitudes in groups.values():
        pos, amp = np.concatenate(positions), np.concatenate(amplitudes)
        if pos.shape[0] == 0:
            continue
        unit = _dataclasses.replace(src, amplitude=1.0)
        per_chunk = _CHUNK_PAIRS
        if dim == 3:
            radial = lambda r, u=unit: rho0 * u.dq(t - r / c0) / (4.0 * _math.pi * r)  # noqa: E731
        elif dim == 1:
            radial = lambda r, u=unit: 0.5 * rho0 * c0 * u.q(t - r / c0)  # noqa: E731
        else:
            radial = _radial_2d(pts, pos, unit, t, rho0, c0, reach, method, check)
            if radial is None:
                radial = lambda r, u=unit: rho0 / (2.0 * _math.pi) * _green2d(r, t, u, c0, False)  # noqa: E731
                per_chunk = _CHUNK_DIRECT
        for rows, cols in _pair_chunks(pts.shape[0], pos.shape[0], per_chunk):
            check()
            r, near = _near_distances(pts[rows], pos[cols], reach, dim)
            f = np.zeros(r.shape)
            f[near] = radial(r[near])
            p[rows] += f @ amp[cols]
    return p


def _radial_2d(pts, pos, unit, t, rho0, c0, reach, method, check):
    """rho0 / (2 pi) g(r) by a Green2DTable over the pairs' distances within reach; None: integrate directly."""
    if method == "direct":
        return None
    r_lo, r_hi, n_pairs = np.inf, 0.0, 0
    for rows, cols in _pair_chunks(pts.shape[0], pos.shape[0], _CHUNK_PAIRS):
        check()
        r, near = _near_distances(pts[rows], pos[cols], reach, 2)
        if np.any(near):
            r_lo, r_hi = min(r_lo, float(r[near].min())), max(r_hi, float(r[near].max()))
            n_pairs += int(near.sum())
    if n_pairs == 0:
        return lambda r: np.zeros(np.shape(r))
    budget = int(n_pairs * _SCALE.get()) // 4  # as_if_scaled: as for the whole set a subset stands for
    if method == "auto":
        first = _math.log(max(r_hi, r_lo * (1.0 + 1e-6)) / r_lo) * r_hi * 64.0 * _quadrature_frequency(unit) / c0
        if 2.0 * (first + 3.0) > budget:
            return None
    table = Green2DTable(unit, t, c0, r_lo, r_hi, max_nodes=max(budget, 1 << 12) if method == "auto" else 1 << 17,
                         on_check=check)
    return lambda r: rho0 / (2.0 * _math.pi) * table(r)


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
