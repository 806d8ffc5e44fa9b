"""Mode frequencies measured from probe records: windowed spectrum peaks, matched to exact lines or counted from below.

A room's probes record p(t) (T samples at times t, s); each record (a *channel*: one probe, or a projection of
several) has spectrum peaks (:func:`spectrum_peaks`: the record less its windowed mean, a 4-term Blackman-Harris
window, sidelobes below -92 dB, each peak of a zero-padded FFT refined by maximising the windowed discrete-time
Fourier transform |Σ w(t_n) p(t_n) e^{-2πi f t_n}| by golden-section search to 1e-9 Hz).

* :func:`nearest_lines`: where the exact lines f_k are known, line k is the peak nearest f_k among the peaks of
  its channels above ``rel_threshold`` of each channel's strongest, taken from the channel where that peak is
  strongest (scenarios/disc_room.py: the channels of mode (m, n) are the probe rings' cos m θ and sin m θ
  projections; a polygon room: every probe);
* :func:`lowest_lines`: where they are not, the lowest ``n`` distinct lines of all the channels' peaks above
  ``rel_threshold`` of each channel's strongest, peaks closer than ``merge_hz`` (default 2 / record length, half
  the window's main lobe) being one line, its frequency from the channel where it is strongest.
"""

from __future__ import annotations

import math

import numpy as np

def blackman_harris(n: int) -> np.ndarray:
    k = 2.0 * np.pi * np.arange(n) / (n - 1)
    return 0.35875 - 0.48829 * np.cos(k) + 0.14128 * np.cos(2 * k) - 0.01168 * np.cos(3 * k)


def _candidates(t: np.ndarray, p: np.ndarray, f_hi: float, threshold: float, f_lo: float):
    """(windowed record x, dt, frequencies, indices of the 16-fold padded spectrum's local maxima in (f_lo, f_hi)
    above ``threshold`` times its largest value there)."""
    w = blackman_harris(t.size)
    x = (p - np.dot(p, w) / w.sum()) * w
    dt = t[1] - t[0]
    pad = 16 * int(2 ** math.ceil(math.log2(t.size)))
    mag = np.abs(np.fft.rfft(x, pad))
    freqs = np.fft.rfftfreq(pad, dt)
    top = mag[freqs < f_hi].max()
    k = np.arange(1, mag.size - 1)
    keep = ((freqs[k] > f_lo) & (freqs[k] < f_hi) & (mag[k] >= mag[k - 1]) & (mag[k] > mag[k + 1])
            & (mag[k] > threshold * top))
    return x, dt, freqs, k[keep].tolist()


def count_peaks(t: np.ndarray, p: np.ndarray, f_hi: float, threshold: float = 1e-4, f_lo: float = 0.0) -> int:
    """How many peaks :func:`spectrum_peaks` finds (each of its candidates gives one), without refining them."""
    return len(_candidates(t, p, f_hi, threshold, f_lo)[3])


def spectrum_peaks(t: np.ndarray, p: np.ndarray, f_hi: float, threshold: float = 1e-4, f_lo: float = 0.0):
    """Peaks (f_hz, amplitude) in (``f_lo``, ``f_hi``) of the windowed record, refined by maximising the windowed
    DTFT. The record's windowed mean (the constant mode) is removed first."""
    x, dt, freqs, cand = _candidates(t, p, f_hi, threshold, f_lo)

    uniform = np.allclose(np.diff(t), dt, rtol=1e-9, atol=0.0)
    powers = np.empty(t.size, dtype=np.complex128)

    def dtft(f):
        if uniform:  # |sum_k x_k z^k|, z = exp(-2 pi i f dt): the powers by a running product, one exponential
            powers.fill(np.exp(-2j * np.pi * f * dt))
            powers[0] = 1.0
            return abs(np.dot(x, np.cumprod(powers, out=powers)))
        return abs(np.dot(x, np.exp(-2j * np.pi * f * (t - t[0]))))

    out = []
    g = (math.sqrt(5) - 1) / 2
    for k in cand:
        a, b = freqs[k - 1], freqs[k + 1]
        c, d = b - g * (b - a), a + g * (b - a)
        fc, fd = dtft(c), dtft(d)
        while b - a > 1e-9:
            if fc > fd:
                b, d, fd = d, c, fc
                c = b - g * (b - a)
                fc = dtft(c)
            else:
                a, c, fc = c, d, fd
                d = a + g * (b - a)
                fd = dtft(d)
        f = 0.5 * (a + b)
        out.append((f, dtft(f)))
    return out


def _peaks_above(t, sig, f_hi, f_lo, rel_threshold):
    peaks = spectrum_peaks(t, sig, f_hi, f_lo=f_lo)
    if not peaks:
        return []
    top = max(a for _, a in peaks)
    return [(f, a) for f, a in peaks if a > rel_threshold * top]


def _live(sig, floor) -> bool:
    return bool(np.any(sig != 0.0)) and not np.ptp(sig) < floor


def nearest_lines(t, channels, targets_hz, f_lo: float, f_hi: float, floor: float = 0.0,
                  rel_threshold: float = 1e-2) -> list:
    """The measured frequency (Hz; NaN where no channel has a peak) of each exact line ``targets_hz[k]`` (module
    doc): ``channels(k)`` yields the records (T,) that may show line k, sampled at ``t`` (T,) s; peaks in
    (``f_lo``, ``f_hi``) Hz; a record whose peak-to-peak range is below ``floor`` (Pa) is left out."""
    t = np.asarray(t, dtype=np.float64)
    found = []
    for k, target in enumerate(targets_hz):
        best = None
        for sig in channels(k):
            if not _live(sig, floor):
                continue
            peaks = _peaks_above(t, sig, f_hi, f_lo, rel_threshold)
            if not peaks:
                continue
            fp, a = min(peaks, key=lambda q: abs(q[0] - target))
            if best is None or a > best[1]:
                best = (fp, a)
        found.append(best[0] if best is not None else float("nan"))
    return found


def lowest_lines(t, signals, n: int, f_lo: float, f_hi: float, floor: float = 0.0, rel_threshold: float = 1e-2,
                 merge_hz: float = None) -> list:
    """The ``n`` lowest distinct lines (Hz, lowest first; fewer where fewer are found) in (``f_lo``, ``f_hi``) of
    the records ``signals`` ((T, C): C channels sampled at ``t`` (T,) s; module doc)."""
    t = np.asarray(t, dtype=np.float64)
    signals = np.asarray(signals, dtype=np.float64).reshape(t.size, -1)
    merge = 2.0 / (t[-1] - t[0]) if merge_hz is None else float(merge_hz)
    pooled = []
    for c in range(signals.shape[1]):
        sig = signals[:, c]
        if _live(sig, floor):
            pooled += _peaks_above(t, sig, f_hi, f_lo, rel_threshold)
    pooled.sort()
    lines = []                                   # [first f of the cluster, f of its strongest peak, amplitude]
    for f, a in pooled:
        if lines and f - lines[-1][0] < merge:
            if a > lines[-1][2]:
                lines[-1][1:] = [f, a]
            continue
        lines.append([f, f, a])
    return [f for _, f, _ in lines[:n]]
