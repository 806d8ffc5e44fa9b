"""Room impulse responses from the probes' record: deconvolution in the resolved band, decay times, resampling.

The source signal
-----------------
A monopole of volume velocity Q(t) radiates p = rho0 Q'(t - r/c0) / (4 pi r) in 3D
(model/point_sources.py). The signal of the room's response is therefore

    s(t) = rho0 dQ/dt                        [Pa m in 3D],   S(f) = rho0 (2 pi i f) Q^(f) D(f),

with Q^ the Fourier transform X(f) = ∫ x(t) exp(-2 pi i f t) dt of the pulse (closed forms below) and
D(f) the injected distribution's radiation factor: the solver spreads the source over the particles i
near x_s with weights V_i ŵ_i (Σ V_i ŵ_i = 1, solver/particle_setup.source_weights), whose field outside
the spread is, averaged over directions, that of a point source times

    D(f) = Σ_i V_i ŵ_i sin(k r_i) / (k r_i),   k = 2 pi f / c0,   r_i = |x_i - x_s|

(exact for a spherically symmetric spread; D = 1 for a point). Pulses (t0 = ``delay``, f0 = ``frequency``):

    gaussian  Q = Q0 exp(-pi^2 f0^2 (t - t0)^2):   Q^ = Q0 exp(-(f/f0)^2) exp(-2 pi i f t0) / (sqrt(pi) f0)
    ricker    Q = Q0 (1 - 2a) exp(-a):            Q^ = 2 (f/f0)^2 x the gaussian's (Q = -G'' / (2 pi^2 f0^2))

The impulse response h is then defined by p(t) = (h * s)(t): in free space h = δ(t - r/c0) / (4 pi r), the
image-source convention of pyroomacoustics up to its 4 pi (benchmarks/shoebox_peer.py). On a grid of rate fs
the discrete h[n] (1/m) is such that p[n] = Σ_k h[k] s[n - k], i.e. h[n] = h(t_n) / fs.

The band
--------
:func:`rir_band`: [f_lo, f_hi] where |S(f)| is at least ``RIR_LEVEL`` of its peak (the division is then
never by less than that), and f_hi at most the highest frequency the run resolves,
c0_min / (MIN_POINTS_PER_WAVELENGTH dx) (model/resolution.py).

Deconvolution
-------------
:func:`deconvolve`: the record p(t_n) (t_n = n dt) and the known S are divided in the band with a Tikhonov
term, H(f) = P(f) S*(f) / (|S(f)|^2 + (eps max|S|)^2) B(f), on a zero-padded FFT (no wrap-around of the
response into its own start); B(f) is 1 inside the band with raised-cosine tapers over its outer
``taper`` fraction at each edge, and 0 outside: nothing outside the band is returned.

Decay (ISO 3382-1)
------------------
:func:`decay_times`: from the onset (the first sample within 20 dB of the peak of h^2), the Schroeder
backward integral EDC(t) = ∫_t^T h^2 / ∫_0^T h^2 in dB; a least-squares line L(t) = a + b t through the
EDC between two levels gives the decay time -60 / b: T20 from -5 to -25 dB (20 dB of decay, times 3),
T30 from -5 to -35 dB (times 2), EDT from 0 to -10 dB (times 6). A value is None with its reason when the
EDC does not fall 10 dB below the fit range's lower end within the first 90 % of the record: the
truncated integral then bends the fit (for an exponential decay the condition keeps the tail that the
record cuts off below -54 dB).

Resampling
----------
:func:`resample`: scipy.signal.resample_poly by the ratio up/down, the fraction nearest fs_to / fs_from
with a denominator up to ``MAX_DENOMINATOR`` (its relative rate error is returned), the samples scaled by
fs_from / fs_to to keep the discrete convention above.
"""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.io import audio, files
from warp_acoustics.model.geometry import ParticleSet
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.model.resolution import MIN_POINTS_PER_WAVELENGTH
from warp_acoustics.solver.particle_setup import source_weights

#: the level of |S(f)|, relative to its peak, down to which the band reaches
RIR_LEVEL = 1e-2
#: eps of the Tikhonov term, relative to the peak of |S|
REGULARISATION = 1e-3
#: the fraction of the band's width over which each of its edges tapers (raised cosine, inside the band)
TAPER = 0.1
#: the largest denominator of the resampling ratio up/down
MAX_DENOMINATOR = 4000
#: the fit ranges, dB (upper, lower), and the factor from the range's decay to 60 dB
RANGES = {"edt_s": (0.0, -10.0, 6.0), "t20_s": (-5.0, -25.0, 3.0), "t30_s": (-5.0, -35.0, 2.0)}
#: the onset: the first sample with h^2 within this many dB of its peak (ISO 3382-1, A.3.4)
ONSET_DB = 20.0
#: how far (dB) below a fit range's lower end the EDC must fall within TRUNCATION_FRACTION of the record
MARGIN_DB = 10.0
TRUNCATION_FRACTION = 0.9
PULSES = ("gaussian", "ricker")


def check_source(source) -> PointSource:
    """``source`` if it is a fixed pulse (gaussian or ricker): ConfigError naming ``sources`` otherwise."""
    if not isinstance(source, PointSource) or source.waveform not in PULSES:
        what = getattr(source, "waveform", type(source).__name__)
        raise ConfigError("sources", f"--rir deconvolves a pulse of known spectrum: the source must be one of "
                          f"{', '.join(PULSES)}, got {what}")
    if source.moves:
        raise ConfigError("sources", "--rir needs a fixed source (a moving one has no time-invariant response)")
    return source


def spread_factor(f, radii, weights, c0: float, dim: int = 3) -> np.ndarray:
    """D(f) = Σ_i w_i g(k r_i), k = 2 pi f / c0, the weights normalised to sum 1 (module doc): g is the
    average of a plane wave over the sphere (3D: sin(kr) / (kr)), the circle (2D: J0(kr)) or the pair of
    points at ±r (1D: cos(kr)), the factor by which a symmetric shell of radius r radiates as its centre.

    f (F,) Hz, radii (K,) m, weights (K,) (V_i ŵ_i; any common factor), c0 m/s. Returns (F,) float64.
    """
    from scipy.special import j0

    f = np.asarray(f, dtype=np.float64)
    r = np.asarray(radii, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    w = w / w.sum()
    kr = 2.0 * math.pi * f[:, None] * r[None, :] / c0
    if dim == 3:
        return np.sinc(kr / math.pi) @ w  # np.sinc(x) = sin(pi x) / (pi x)
    if dim == 2:
        return j0(kr) @ w
    return np.cos(kr) @ w


def pulse_spectrum(source: PointSource, f) -> np.ndarray:
    """Q^(f), the Fourier transform of Q(t) (m^3 in 3D), complex (F,), closed forms of the module doc."""
    check_source(source)
    f = np.asarray(f, dtype=np.float64)
    x = f / source.frequency
    g = source.amplitude * np.exp(-x**2) / (math.sqrt(math.pi) * source.frequency)
    if source.waveform == "ricker":
        g = 2.0 * x**2 * g
    return g * np.exp(-2j * math.pi * f * source.delay)


def source_spectrum(source: PointSource, f, rho0: float, spread: Optional[np.ndarray] = None) -> np.ndarray:
    """S(f) = rho0 (2 pi i f) Q^(f) D(f), complex (F,) (Pa m s in 3D); ``spread``: D(f) (F,), None: 1."""
    f = np.asarray(f, dtype=np.float64)
    s = rho0 * 2j * math.pi * f * pulse_spectrum(source, f)
    return s if spread is None else s * np.asarray(spread)


def source_signal(source: PointSource, t, rho0: float) -> np.ndarray:
    """s(t) = rho0 dQ/dt (Pa m in 3D) of a point source, (T,) float64."""
    return rho0 * source.dq(np.asarray(t, dtype=np.float64))


def resolved_frequency_hz(c0_min: float, dx: float) -> float:
    """The highest frequency the run carries: c0_min / (MIN_POINTS_PER_WAVELENGTH dx), Hz."""
    return c0_min / (MIN_POINTS_PER_WAVELENGTH * dx)


def rir_band(source: PointSource, c0_min: float, dx: float, level: float = RIR_LEVEL) -> tuple:
    """(f_lo, f_hi) Hz: where |S(f)| >= ``level`` of its peak, f_hi at most :func:`resolved_frequency_hz`.

    ConfigError naming ``sources`` where the source's spectrum does not reach ``level`` of its peak below
    the resolved frequency (then no band is left).
    """
    check_source(source)
    f_res = resolved_frequency_hz(c0_min, dx)
    f = np.linspace(0.0, 6.0 * source.frequency, 60001)
    mag = np.abs(source_spectrum(source, f, 1.0))
    above = np.flatnonzero(mag >= level * mag.max())
    f_lo, f_hi = float(f[above[0]]), min(float(f[above[-1]]), f_res)
    if not f_hi > f_lo:
        raise ConfigError("sources", f"the source's spectrum reaches {level:g} of its peak only from {f_lo:.4g} Hz, "
                          f"above the {f_res:.4g} Hz the run resolves at dx = {dx:g} m: lower its frequency or dx")
    return f_lo, f_hi


def band_mask(f, band: Sequence[float], taper: float = TAPER) -> np.ndarray:
    """B(f) (F,): 1 inside ``band`` = (f_lo, f_hi), raised-cosine tapers over ``taper`` of its width inside each
    edge, 0 outside."""
    f = np.asarray(f, dtype=np.float64)
    lo, hi = float(band[0]), float(band[1])
    w = taper * (hi - lo)
    b = ((f >= lo) & (f <= hi)).astype(np.float64)
    if w > 0.0:
        up = (f >= lo) & (f < lo + w)
        b[up] = 0.5 * (1.0 - np.cos(math.pi * (f[up] - lo) / w))
        down = (f > hi - w) & (f <= hi)
        b[down] = 0.5 * (1.0 - np.cos(math.pi * (hi - f[down]) / w))
    return b


def fft_length(n: int) -> int:
    """A fast FFT length of at least 2 n (the zero padding that keeps a response from wrapping)."""
    from scipy.fft import next_fast_len

    return int(next_fast_len(2 * int(n), real=True))


def deconvolve(p, dt: float, spectrum, band: Sequence[float], eps: float = REGULARISATION,
               taper: float = TAPER) -> tuple:
    """(h (S,) or (S, M), H (F,) or (F, M), f (F,)): the band's impulse response of the record ``p``.

    p: (S,) or (S, M) Pa sampled at t_n = n dt (s). spectrum: S(f) (complex, the continuous transform,
    Pa m s) as a callable of f (F,) Hz. band: (f_lo, f_hi) Hz. h is the discrete response at the record's
    rate (p[n] = Σ_k h[k] s[n - k]: module doc), H(f) the transfer function (1/m) on the FFT's
    frequencies f, B(f) included.
    """
    p = np.asarray(p, dtype=np.float64)
    one = p.ndim == 1
    p2 = p[:, None] if one else p
    n = p2.shape[0]
    nfft = fft_length(n)
    f = np.fft.rfftfreq(nfft, dt)
    pf = np.fft.rfft(p2, nfft, axis=0) * dt  # the continuous transform of the record
    s = np.asarray(spectrum(f), dtype=np.complex128)
    b = band_mask(f, band, taper)
    peak = float(np.abs(s[b > 0]).max()) if np.any(b > 0) else 0.0
    if not peak > 0.0:
        raise ConfigError("band_hz", f"the source's spectrum is zero over the band {tuple(band)} Hz")
    hf = pf * (np.conj(s) * b / (np.abs(s) ** 2 + (eps * peak) ** 2))[:, None]
    h = np.fft.irfft(hf, nfft, axis=0)[:n]
    return (h[:, 0], hf[:, 0], f) if one else (h, hf, f)


def resample(h, fs_from: float, fs_to: float, max_denominator: int = MAX_DENOMINATOR) -> tuple:
    """(h at fs_to, relative rate error): scipy.signal.resample_poly by the nearest fraction up/down of
    fs_to / fs_from (denominator <= ``max_denominator``), along axis 0, scaled by fs_from / fs_to."""
    from scipy.signal import resample_poly

    ratio = Fraction(fs_to / fs_from).limit_denominator(max_denominator)
    up, down = ratio.numerator, ratio.denominator
    out = resample_poly(np.asarray(h, dtype=np.float64), up, down, axis=0) * (fs_from / fs_to)
    return out, abs(fs_from * up / down - fs_to) / fs_to


def schroeder_db(h, fs: float) -> tuple:
    """(t (S',) s from the onset, EDC (S',) dB): the Schroeder backward integral of h^2 from the onset
    (module doc), normalised to 0 dB there."""
    e = np.asarray(h, dtype=np.float64) ** 2
    if not e.max() > 0.0:
        raise ConfigError("h", "the impulse response is zero")
    start = int(np.flatnonzero(e >= e.max() * 10.0 ** (-ONSET_DB / 10.0))[0])
    tail = np.cumsum(e[start:][::-1])[::-1]
    with np.errstate(divide="ignore"):
        edc = 10.0 * np.log10(tail / tail[0])
    return np.arange(tail.size) / fs, edc


def decay_times(h, fs: float) -> dict:
    """{"t30_s", "t20_s", "edt_s": s or None, "reasons": {key: why None}, "edc_fits": {key: (a dB, b dB/s,
    t_from s, t_to s)}} of one response h (S,) at fs Hz (module doc: ISO 3382-1's definitions)."""
    t, edc = schroeder_db(h, fs)
    out, reasons, fits = {}, {}, {}
    for key, (hi, lo, factor) in RANGES.items():
        below = np.flatnonzero(edc <= lo - MARGIN_DB)
        if below.size == 0 or below[0] > TRUNCATION_FRACTION * (t.size - 1):
            reached = float(edc[int(TRUNCATION_FRACTION * (t.size - 1))])
            out[key] = None
            reasons[key] = (f"the decay reaches {reached:.1f} dB at {TRUNCATION_FRACTION:g} of the record; "
                            f"{key[:-2]} needs {lo - MARGIN_DB:g} dB there (its range to {lo:g} dB and "
                            f"{MARGIN_DB:g} dB of margin): a longer t_end, or walls that absorb (a rigid or "
                            "pressure-release room keeps its energy)")
            continue
        i0 = int(np.flatnonzero(edc <= hi)[0])
        i1 = int(np.flatnonzero(edc <= lo)[0])
        sel = slice(i0, i1 + 1)
        if i1 - i0 < 2:
            out[key] = None
            reasons[key] = f"fewer than 3 samples between {hi:g} and {lo:g} dB (a higher sample rate)"
            continue
        b, a = np.polyfit(t[sel], edc[sel], 1)
        if not b < 0.0:
            out[key], reasons[key] = None, "the fitted decay does not fall"
            continue
        out[key] = float(-60.0 / b)
        fits[key] = (float(a), float(b), float(t[i0]), float(t[i1]))
    out["reasons"], out["edc_fits"] = reasons, fits
    return out


# -- the room impulse responses of a run: computed, written, drawn -------------------------------------------

DEFAULT_FS = 48000


def check_rate(fs, band: Sequence[float]) -> int:
    """``fs`` (Hz) as a WAV's whole rate at least twice the band's upper edge; ConfigError naming ``rir_fs``."""
    fs = audio.check_rate(fs)
    if fs < 2.0 * band[1]:
        raise ConfigError("rir_fs", f"{fs} Hz cannot carry the band to {band[1]:.6g} Hz: a sample rate >= "
                          f"{2.0 * band[1]:.6g} Hz (twice the band's upper edge) is needed")
    return fs


def spread_of(source: PointSource, positions, box, dx: float, kernel) -> tuple:
    """(radii (K,) m, weights (K,)): the solver's distribution of ``source`` over the particles at ``positions``
    (N, d) m in ``box`` (solver/particle_setup.source_weights, equal volumes dx^d, as on a lattice)."""
    x = np.asarray(positions, dtype=np.float64)
    ps = ParticleSet(x, np.full(x.shape[0], dx ** x.shape[1]), box, None, dx)
    idx, w = source_weights(source, ps, kernel)
    radii = np.linalg.norm(box.minimum_image(x[idx] - np.asarray(source.position)), axis=1)
    return radii, w


def impulse_responses(t, p, source: PointSource, rho0: float, band: Sequence[float], fs: int,
                      spread: Optional[tuple] = None, c0: float = 340.0, dim: int = 3) -> dict:
    """The receivers' impulse responses in ``band`` from their record p (S, M) Pa at times t (S,) s (t_n = n dt).

    ``spread``: (radii, weights) of the source's distribution (:func:`spread_of`; None: a point), with ``c0``
    (m/s) and ``dim`` for its D(f). h is kept up to t_end - :func:`pulse_end` (what the record determines). Returns a
    dict: ``t`` (L,) s and ``h`` (M, L) 1/m at ``fs`` Hz (:func:`resample`),
    ``fs``, ``band_hz``, ``fs_record`` and ``h_record`` (M, S) at the record's rate, ``f`` (F,) Hz and ``H``
    (M, F) the transfer function, ``rate_error`` (the resampling's relative rate error), ``decay`` (per
    receiver, :func:`decay_times`).
    """
    t = np.asarray(t, dtype=np.float64)
    p = np.asarray(p, dtype=np.float64)
    dt = float(t[1] - t[0])
    if abs(t[0]) > 1e-9 * dt or np.max(np.abs(np.diff(t) - dt)) > 1e-6 * dt:
        raise ConfigError("probes", "the record must be sampled evenly from t = 0")
    fs_record = 1.0 / dt
    if fs_record < 2.0 * band[1]:
        raise ConfigError("probe_every", f"the probes sample at {fs_record:.6g} Hz, below twice the band's upper "
                          f"edge {band[1]:.6g} Hz: record more often")
    src = check_source(source)
    d = None if spread is None else (lambda f: spread_factor(f, spread[0], spread[1], c0, dim))
    spectrum = lambda f: source_spectrum(src, f, rho0, None if d is None else d(f))  # noqa: E731
    h_rec, hf, f = deconvolve(p, dt, spectrum, band)
    h_rec = np.atleast_2d(h_rec.T) if h_rec.ndim == 2 else h_rec[None, :]
    keep = int(np.floor((t[-1] - pulse_end(src)) / dt)) + 1  # the part of h the record determines
    if keep < 8:
        raise ConfigError("t_end", f"the record ({t[-1]:.4g} s) ends before the source's pulse does "
                          f"({pulse_end(src):.4g} s): a longer t_end")
    h_rec = h_rec[:, :keep]
    h, err = resample(h_rec.T, fs_record, fs)
    h = np.ascontiguousarray(h.T)
    return dict(t=np.arange(h.shape[1]) / fs, h=h, fs=int(fs), band_hz=[float(band[0]), float(band[1])],
                fs_record=fs_record, h_record=h_rec, f=f, H=np.atleast_2d(hf.T), rate_error=err,
                decay=[decay_times(row, fs) for row in h])


def pulse_end(source: PointSource) -> float:
    """When the pulse is over, s: t0 + 1.5 / f0 (the gaussian's Q is then below 1e-9 of its peak, the ricker's
    below 1e-7): the last that long of a record does not determine h (it holds the response to s only in part)."""
    return source.delay + 1.5 / source.frequency


def rir_metrics(rr: dict) -> dict:
    """What metrics.json holds of :func:`impulse_responses`: ``t30_s``, ``t20_s``, ``edt_s`` (per receiver, s or
    null), ``decay_reasons`` (per receiver, why a value is null), and ``rir`` (band_hz, fs, fs_record,
    the resampling's relative rate error, the samples per receiver)."""
    out = {key: [d[key] for d in rr["decay"]] for key in RANGES}
    out["decay_reasons"] = [d["reasons"] for d in rr["decay"]]
    out["rir"] = dict(band_hz=rr["band_hz"], fs=rr["fs"], fs_record=rr["fs_record"],
                      resample_rate_error_rel=rr["rate_error"], samples=int(rr["h"].shape[1]),
                      regularisation=REGULARISATION, level=RIR_LEVEL, taper=TAPER)
    return out


def write_rir(out, rr: dict, figures: bool = True, name: str = "") -> list:
    """``out``/rir.npz (``t``, ``h`` (M, L) one row per receiver, ``fs``, ``band_hz``; also ``h_record``,
    ``fs_record``, ``f``, ``H``), ``rir_<k>.wav`` per receiver k = 1.. (float32 at fs), and with ``figures``
    ``rir_<k>.png`` (:func:`rir_figure`). Returns the paths written."""
    out = Path(out)
    files.write_npz(out / "rir.npz", t=rr["t"], h=rr["h"], fs=np.int64(rr["fs"]),
                    band_hz=np.asarray(rr["band_hz"]), h_record=rr["h_record"], fs_record=np.float64(rr["fs_record"]),
                    f=rr["f"], H=rr["H"])
    paths = [out / "rir.npz"]
    for k, row in enumerate(rr["h"], 1):
        paths.append(audio.write_wav(out / f"rir_{k}.wav", row, rr["fs"]))
        if figures:
            path = out / f"rir_{k}.png"
            with files.atomic_file(path, "wb") as f:
                rir_figure(rr, k - 1, f, name)
            paths.append(path)
    return paths


def rir_figure(rr: dict, k: int, path, name: str = "") -> None:
    """Four panels of receiver ``k``: (a) h(t), (b) |H(f)| dB in the band, (c) the Schroeder curve with the
    T20, T30 and EDT fits, (d) the spectrogram of h."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.signal import spectrogram

    h, fs, t = rr["h"][k], rr["fs"], rr["t"]
    band = rr["band_hz"]
    fig, ax = plt.subplots(2, 2, figsize=(12, 8))
    ax[0, 0].plot(t * 1e3, h, lw=0.7)
    ax[0, 0].set_xlabel("t (ms)")
    ax[0, 0].set_ylabel(f"h (1/m per sample at {fs} Hz)")
    ax[0, 0].set_title("(a) impulse response")
    f, hf = rr["f"], np.abs(rr["H"][k])
    sel = (f >= band[0]) & (f <= band[1])
    with np.errstate(divide="ignore"):
        ax[0, 1].plot(f[sel], 20 * np.log10(hf[sel] / hf[sel].max()), lw=0.7)
    ax[0, 1].set_xlabel("f (Hz)")
    ax[0, 1].set_ylabel("|H(f)| (dB re its peak)")
    ax[0, 1].set_title(f"(b) transfer function, band {band[0]:.4g} to {band[1]:.4g} Hz")
    te, edc = schroeder_db(h, fs)
    ax[1, 0].plot(te * 1e3, edc, "k-", lw=1.2, label="Schroeder curve")
    d = rr["decay"][k]
    for key, color in (("edt_s", "tab:green"), ("t20_s", "tab:blue"), ("t30_s", "tab:red")):
        if key in d["edc_fits"]:
            a, b, t0, t1 = d["edc_fits"][key]
            tt = np.array([t0, t1])
            ax[1, 0].plot(tt * 1e3, a + b * tt, "-", color=color, lw=3, alpha=0.7,
                          label=f"{key[:-2].upper()} = {d[key]:.3g} s")
        else:
            ax[1, 0].plot([], [], " ", label=f"{key[:-2].upper()}: n/a")
    ax[1, 0].set_ylim(max(-80.0, float(np.min(edc[np.isfinite(edc)]))), 3)
    ax[1, 0].set_xlabel("t from the onset (ms)")
    ax[1, 0].set_ylabel("EDC (dB)")
    ax[1, 0].legend(fontsize=8)
    ax[1, 0].set_title("(c) energy decay")
    nper = max(16, min(h.size // 4, int(fs * 20.0 / band[1])))  # about band / 20 of frequency resolution
    fq, ts, sxx = spectrogram(h, fs, nperseg=nper, noverlap=nper * 3 // 4)
    keep = fq <= band[1] * 1.2
    with np.errstate(divide="ignore"):
        db = 10 * np.log10(sxx[keep] / sxx[keep].max())
    im = ax[1, 1].pcolormesh(ts * 1e3, fq[keep], db, vmin=-80, vmax=0, shading="auto", cmap="magma")
    fig.colorbar(im, ax=ax[1, 1], label="dB")
    ax[1, 1].set_xlabel("t (ms)")
    ax[1, 1].set_ylabel("f (Hz)")
    ax[1, 1].set_title("(d) spectrogram")
    fig.suptitle(f"{name + ': ' if name else ''}receiver {k + 1}, fs = {fs} Hz")
    fig.tight_layout()
    fig.savefig(path, dpi=100, format="png")
    plt.close(fig)
