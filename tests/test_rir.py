"""Room impulse responses (analysis/rir.py, io/audio.py, scenes/room_response.py): decay times against the exact
decay of an exponential, the deconvolution against a known delayed and scaled impulse, the source's spectrum
against its signal's numerical transform, the spread factor against the field of the solver's distribution, the
WAV round trip, and ``run FILE --rir`` on a tiny 2D scene."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from warp_acoustics import command
from warp_acoustics.analysis import rir, shoebox
from warp_acoustics.errors import ConfigError
from warp_acoustics.io import audio
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.physics import analytic
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.solver.particle_setup import source_weights


def _decaying(delta, fs, seconds, carrier=0.0):
    t = np.arange(int(seconds * fs)) / fs
    return np.exp(-delta * t) * (np.cos(2 * math.pi * carrier * t) if carrier else 1.0)


@pytest.mark.parametrize("delta", [6.0, 20.0])
def test_decay_times_of_an_exponential_are_60_db_over_its_decay_rate(delta):
    """h = exp(-delta t): its level falls 20 log10(e) delta dB/s, so T30 = T20 = EDT = 60 / (8.686 delta) s."""
    fs = 8000
    h = _decaying(delta, fs, 14.0 / delta)  # to -120 dB: the truncation is far below every fit range
    exact = 60.0 / (20.0 * delta / math.log(10.0))
    d = rir.decay_times(h, fs)
    for key in ("t30_s", "t20_s", "edt_s"):
        assert d[key] == pytest.approx(exact, rel=2e-3), key
    assert d["reasons"] == {}


def test_decay_times_with_a_carrier_and_a_delay():
    """A 500 Hz tone decaying at delta = 10 1/s after 20 ms of silence: the onset is found, the ripple of cos^2
    averages out in the backward integral."""
    fs, delta = 16000, 10.0
    h = np.concatenate([np.zeros(320), _decaying(delta, fs, 1.4, carrier=500.0)])
    exact = 3.0 * math.log(10.0) / delta
    d = rir.decay_times(h, fs)
    for key in ("t30_s", "t20_s", "edt_s"):
        assert d[key] == pytest.approx(exact, rel=1e-2), key


def test_a_decay_the_record_cuts_short_is_null_with_its_reason():
    """Cut at -30 dB of energy: T30 (-35 dB and 10 dB of margin) and T20 (-35 dB) are not reached; EDT is."""
    fs, delta = 8000, 20.0
    h = _decaying(delta, fs, 30.0 / (20.0 * delta / math.log(10.0)))  # to -30 dB
    d = rir.decay_times(h, fs)
    assert d["t30_s"] is None and d["t20_s"] is None
    assert "t_end" in d["reasons"]["t30_s"]
    assert d["edt_s"] == pytest.approx(3.0 * math.log(10.0) / delta, rel=2e-2)


def _source(**kw):
    return PointSource((0.0, 0.0, 0.0), 1e-4, kw.pop("waveform", "gaussian"), kw.pop("frequency", 300.0),
                       delay=kw.pop("delay", 0.005))


@pytest.mark.parametrize("waveform", ["gaussian", "ricker"])
def test_source_spectrum_is_the_transform_of_its_signal(waveform):
    """S(f) in closed form against the numerical transform Σ s(t_n) exp(-2 pi i f t_n) dt of s = rho0 Q'."""
    src = _source(waveform=waveform)
    dt = 1.0 / 50000
    t = np.arange(int(0.03 / dt)) * dt
    f = np.linspace(0.0, 1500.0, 61)
    numeric = np.exp(-2j * math.pi * f[:, None] * t[None, :]) @ rir.source_signal(src, t, 1.2) * dt
    exact = rir.source_spectrum(src, f, 1.2)
    assert np.max(np.abs(numeric - exact)) <= 1e-7 * np.max(np.abs(exact))


def test_deconvolution_recovers_a_delayed_scaled_impulse_in_band():
    """p = a1 s(t - tau1) + a2 s(t - tau2) (arrivals off the sample grid): h is the band's Σ a_k δ(t - tau_k),
    i.e. the inverse transform of B(f) Σ a_k exp(-2 pi i f tau_k) on the record's grid."""
    src = _source()
    rho0, fs = 1.2, 20000.0
    dt = 1.0 / fs
    t = np.arange(2000) * dt
    arrivals = [(1.0 / (4 * math.pi * 1.3), 3.71e-3), (-0.4 / (4 * math.pi * 2.9), 8.53e-3)]
    p = sum(a * rir.source_signal(src, t - tau, rho0) for a, tau in arrivals)
    band = rir.rir_band(src, 340.0, 0.01)
    h, hf, f = rir.deconvolve(p, dt, lambda f: rir.source_spectrum(src, f, rho0), band)
    nfft = rir.fft_length(t.size)
    expected = np.fft.irfft(rir.band_mask(f, band) * sum(a * np.exp(-2j * math.pi * f * tau) for a, tau in arrivals),
                            nfft)[:t.size]
    assert np.sqrt(np.mean((h - expected) ** 2) / np.mean(expected**2)) <= 1e-3
    k = int(round(arrivals[0][1] * fs))  # and the response peaks where the first arrival is
    assert abs(int(np.argmax(h)) - k) <= 1


def test_band_is_where_the_spectrum_holds_and_the_run_resolves():
    src = _source(frequency=300.0)
    lo, hi = rir.rir_band(src, 340.0, 0.001)  # fine dx: the spectrum's 1e-2 level bounds the band
    mag = lambda f: np.abs(rir.source_spectrum(src, np.atleast_1d(f), 1.0))[0]  # noqa: E731
    peak = mag(300.0 / math.sqrt(2.0))  # |S| ∝ f exp(-(f/f0)^2) peaks at f0 / sqrt(2)
    assert mag(lo) == pytest.approx(1e-2 * peak, rel=1e-2) and mag(hi) == pytest.approx(1e-2 * peak, rel=1e-2)
    assert rir.rir_band(src, 340.0, 0.05)[1] == pytest.approx(340.0 / (20 * 0.05))  # coarse dx: the resolved edge


def test_resample_keeps_a_band_limited_signal():
    """A 300 Hz tone sampled at an awkward rate, resampled to 16 kHz: the tone at the new times (the filter's
    edges aside), scaled by fs_from / fs_to (the discrete response's convention)."""
    fs_from, fs_to = 5873.3, 16000
    t = np.arange(3000) / fs_from
    x = np.sin(2 * math.pi * 300.0 * t)
    y, err = rir.resample(x, fs_from, fs_to)
    assert err < 1e-6
    tt = np.arange(y.size) / fs_to
    mid = (tt > 0.05) & (tt < t[-1] - 0.05)
    assert np.max(np.abs(y[mid] * fs_to / fs_from - np.sin(2 * math.pi * 300.0 * tt[mid]))) < 2e-3


def test_wav_round_trip_gives_the_same_float32_samples_and_rate(tmp_path):
    x = (np.random.default_rng(3).standard_normal(4001) * 0.3).astype(np.float32)
    x[7] = 3.5  # float WAVs hold values beyond 1
    path = audio.write_wav(tmp_path / "a.wav", x, 16000)
    y, fs = audio.read_wav(path)
    assert fs == 16000 and y.dtype == np.float32
    np.testing.assert_array_equal(y, x)


@pytest.mark.parametrize("fs", [0, 15999.5, -8000, float("nan")])
def test_wav_rate_must_be_whole(fs, tmp_path):
    with pytest.raises(ConfigError, match="rir_fs"):
        audio.write_wav(tmp_path / "a.wav", np.zeros(4), fs)


SCENE = """
[scene]
name = "tiny_room"
dimension = 2
t_end = 0.04

[domain]
lo = [0.0, 0.0]
hi = [0.6, 0.5]

[[sources]]
position = [0.225, 0.225]
amplitude = 1e-3
waveform = "gaussian"
frequency = 300.0
delay = 0.005

{probes}

[boundaries]
walls = [
  {{ kind = "rigid", position = 0.0, side = "low", axis = 0 }},
  {{ kind = "rigid", position = 0.6, side = "high", axis = 0 }},
  {{ kind = "rigid", position = 0.0, side = "low", axis = 1 }},
  {{ kind = "rigid", position = 0.5, side = "high", axis = 1 }},
]

[method]
dx = 0.025
"""
PROBES = "[[probes]]\nx = [0.45, 0.3]\n\n[[probes]]\nx = [0.1, 0.4]\n"


def _scene(tmp_path, probes=PROBES):
    path = tmp_path / "tiny_room.toml"
    path.write_text(SCENE.format(probes=probes))
    return str(path)


def test_run_file_rir_writes_the_contract_files(tmp_path):
    out = tmp_path / "out"
    code = command.main(["run", _scene(tmp_path), "--rir", "--rir-fs", "8000", "--out", str(out), "--quiet"])
    assert code == 0
    with np.load(out / "rir.npz") as z:
        t, h, fs, band = z["t"], z["h"], int(z["fs"]), z["band_hz"]
    assert fs == 8000 and h.shape == (2, t.size) and band.shape == (2,) and band[1] <= 340.0 / (20 * 0.025) + 1e-9
    np.testing.assert_allclose(np.diff(t), 1.0 / 8000)
    for k in (1, 2):
        samples, rate = audio.read_wav(out / f"rir_{k}.wav")
        assert rate == 8000
        np.testing.assert_array_equal(samples, h[k - 1].astype(np.float32))
        assert (out / f"rir_{k}.png").stat().st_size > 0
    m = json.loads((out / "metrics.json").read_text())
    for key in ("t30_s", "t20_s", "edt_s"):
        assert len(m[key]) == 2
    assert m["rir"]["band_hz"] == list(band) and m["rir"]["fs"] == 8000
    # the response's direct sound where the distance says: the first sample within 6 dB of the first peak
    r = np.hypot(0.45 - 0.225, 0.3 - 0.225)
    first = int(np.argmax(np.abs(h[0]) > 0.5 * np.abs(h[0][: int(2 * r / 340.0 * fs)]).max()))
    assert abs(first / fs - r / 340.0) < 1.0 / band[1]


def test_run_file_rir_refuses_a_rate_the_band_cannot_fill(tmp_path, capsys):
    code = command.main(["run", _scene(tmp_path), "--rir", "--rir-fs", "600", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and "--rir-fs" in err and "twice the band's upper edge" in err
    assert not (tmp_path / "o").exists()


def test_run_file_rir_refuses_a_scene_without_probes(tmp_path, capsys):
    code = command.main(["run", _scene(tmp_path, probes=""), "--rir", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in err and "probes" in err


def test_rir_refuses_a_tone():
    with pytest.raises(ConfigError, match="sources"):
        rir.check_source(PointSource((0.0, 0.0), 1e-3, "harmonic", 100.0))


def test_spread_factor_is_the_field_of_the_solvers_distribution():
    """Outside the solver's source distribution (particles within 6 dx) its field, summed over the particles as
    monopoles of Q V_i ŵ_i, is the point source's through D(f) = Σ w_i sin(k r_i) / (k r_i) (spherical symmetry)."""
    dx = 0.025
    box = Box((0.0,) * 3, (0.6, 0.5, 0.4), (False,) * 3)
    src = PointSource((0.2, 0.2, 0.175), 1e-4, "ricker", 212.0, delay=1.5 / 212.0)
    ps = box_lattice(box, dx)
    radii, w = rir.spread_of(src, ps.x, box, dx, get_kernel("cubic"))
    idx, wh = source_weights(src, ps, get_kernel("cubic"))
    rec = np.array([0.125, 0.375, 0.125])  # 0.197 m from the source, 0.047 m outside its distribution
    dt = 1.0 / 20000
    t = np.arange(600) * dt
    virt = [replace(src, position=tuple(ps.x[i]), amplitude=src.amplitude * ps.volume[i] * wi) for i, wi in zip(idx, wh)]
    dist = np.array([np.linalg.norm(rec - np.asarray(v.position)) for v in virt])
    p_virt = np.array([sum(analytic.monopole_pressure(dist[j:j + 1], ti, v, 1.2, 340.0, 3)[0]
                           for j, v in enumerate(virt)) for ti in t[::6]])
    r0 = np.linalg.norm(rec - np.asarray(src.position))
    p_point = np.array([analytic.monopole_pressure(np.array([r0]), ti, src, 1.2, 340.0, 3)[0] for ti in t])
    p_d = shoebox.filtered(p_point[:, None], dt, lambda f: rir.spread_factor(f, radii, w, 340.0))[::6, 0]
    scale = np.sqrt(np.mean(p_virt**2))
    assert np.sqrt(np.mean((p_virt - p_d) ** 2)) <= 1e-5 * scale
    assert np.sqrt(np.mean((p_virt - p_point[::6]) ** 2)) > 1e-2 * scale  # and D matters here


@pytest.mark.parametrize("method", ["sph", "nearest"])
def test_a_box_scene_file_chooses_its_probes_rule(tmp_path, method):
    """[output] probe_method reaches the probes (recorded in probes.npz); a box scene's default stays nearest."""
    out = tmp_path / "out"
    path = _scene(tmp_path, PROBES + f'\n[output]\nprobe_method = "{method}"\n')
    assert command.main(["run", path, "--out", str(out), "--quiet"]) == 0
    with np.load(out / "probes.npz") as z:
        assert str(z["method"]) == method
    plain = tmp_path / "plain"
    assert command.main(["run", _scene(tmp_path), "--out", str(plain), "--quiet"]) == 0
    with np.load(plain / "probes.npz") as z:
        assert str(z["method"]) == "nearest"
