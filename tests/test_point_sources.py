"""Point-source waveforms: the Warp function against the NumPy one, dQ/dt against Q, and input checks."""

import math

import numpy as np
import pytest
import warp as wp

from warp_acoustics.errors import ConfigError
from warp_acoustics.model.point_sources import (WAVEFORMS, PointSource, bandwidth_hz, source_strength,
                                          source_table)

SOURCES = [
    PointSource((0.0, 0.0), 2.5, "ricker", 120.0, delay=0.012),
    PointSource((1.0, 2.0, 3.0), -0.7, "gaussian", 80.0, delay=0.02),
    PointSource((0.5,), 1.3, "harmonic", 150.0, phase=0.7, ramp=2.0),
    PointSource((0.5, 0.1), 0.9, "harmonic", 90.0, phase=-1.1, ramp=0.0),
    PointSource((0.0, 0.0), 1.0, "ricker", 60.0),   # delay 0: half the wavelet before t = 0
]


@wp.kernel
def _eval(table: wp.array2d(dtype=wp.float64), t: wp.array(dtype=wp.float64), out: wp.array2d(dtype=wp.float64)):
    s, k = wp.tid()
    out[s, k] = source_strength(table, s, t[k])


def test_warp_function_equals_numpy_q():
    """source_strength in a kernel (cpu, float64) = PointSource.q to round-off for every waveform."""
    t = np.linspace(-0.01, 0.05, 4001)
    table = source_table(SOURCES)
    out = wp.zeros((len(SOURCES), t.size), dtype=wp.float64, device="cpu")
    wp.launch(_eval, dim=(len(SOURCES), t.size), device="cpu",
              inputs=[wp.array(table, dtype=wp.float64, device="cpu"), wp.array(t, dtype=wp.float64, device="cpu")],
              outputs=[out])
    got = out.numpy()
    for s, src in enumerate(SOURCES):
        want = src.q(t)
        assert np.max(np.abs(want)) > 0.5 * abs(src.amplitude)   # the window holds the signal
        err = np.max(np.abs(got[s] - want)) / abs(src.amplitude)
        assert err < 5e-15, f"{src.waveform}: |warp - numpy| = {err:.2e} of Q0"


def test_empty_table_is_silent():
    table = source_table([])
    assert table.shape == (1, 6) and not table.any()
    out = wp.zeros((1, 3), dtype=wp.float64, device="cpu")
    wp.launch(_eval, dim=(1, 3), device="cpu",
              inputs=[wp.array(table, dtype=wp.float64, device="cpu"),
                      wp.array(np.array([-1.0, 0.0, 1.0]), dtype=wp.float64, device="cpu")], outputs=[out])
    assert not out.numpy().any()


def test_table_rows():
    row = source_table([PointSource((0.0,), 2.0, "harmonic", 50.0, delay=0.0, phase=0.3, ramp=3.0)])[0]
    np.testing.assert_array_equal(row, [WAVEFORMS.index("harmonic"), 2.0, 50.0, 0.0, 0.3, 3.0 / 50.0])


@pytest.mark.parametrize("src", SOURCES, ids=lambda s: f"{s.waveform}-ramp{s.ramp}")
def test_dq_matches_finite_difference(src):
    """dq = 6th-order central difference of q, away from the kinks of an abrupt or ramped start."""
    t = np.linspace(-0.01, 0.05, 3001)
    if src.waveform == "harmonic":   # Q' has a kink at 0 (and at T_r): keep the stencil off them
        kinks = [0.0, src.ramp_time]
        t = t[np.min(np.abs(t[:, None] - np.array(kinks)[None, :]), axis=1) > 4e-5]
    e = 1e-5
    fd = (-src.q(t - 3 * e) + 9 * src.q(t - 2 * e) - 45 * src.q(t - e)
          + 45 * src.q(t + e) - 9 * src.q(t + 2 * e) + src.q(t + 3 * e)) / (60 * e)
    scale = np.max(np.abs(src.dq(t)))
    assert scale > 0
    assert np.max(np.abs(fd - src.dq(t))) < 1e-8 * scale


def test_harmonic_ramp_and_start():
    src = PointSource((0.0,), 2.0, "harmonic", 100.0, phase=0.4, ramp=2.0)
    assert src.q(-1e-9) == 0.0 and src.q(0.0) == 0.0 and src.dq(0.0) == 0.0   # smooth start
    t = np.linspace(0.02, 0.05, 101)    # after T_r = 0.02 s: the plain tone
    np.testing.assert_allclose(src.q(t), 2.0 * np.sin(2 * np.pi * 100.0 * t + 0.4), rtol=0, atol=1e-14)
    np.testing.assert_allclose(src.q(0.01), 2.0 * 0.5 * np.sin(2 * np.pi + 0.4), rtol=1e-14)   # R(T_r/2) = 1/2
    abrupt = PointSource((0.0,), 2.0, "harmonic", 100.0, phase=0.4, ramp=0.0)
    assert abrupt.q(0.0) == pytest.approx(2.0 * np.sin(0.4), rel=1e-15)


def test_ricker_has_zero_mean_and_zero_net_change():
    """∫Q dt = 0 (a Ricker wavelet adds no net volume) and ∫dQ dt = 0 (it starts and ends at rest)."""
    src = PointSource((0.0, 0.0, 0.0), 1.0, "ricker", 100.0, delay=0.03)
    t, dt = np.linspace(0.0, 0.06, 60001, retstep=True)
    integral_q = np.sum(src.q(t)) * dt
    integral_dq = np.sum(src.dq(t)) * dt
    # scale: the area of one lobe, ~ Q0 / f0
    assert abs(integral_q) < 1e-12 * (1.0 / 100.0)
    assert abs(integral_dq) < 1e-12
    gauss = PointSource((0.0,), 1.0, "gaussian", 100.0, delay=0.03)
    assert np.sum(gauss.q(t)) * dt == pytest.approx(1.0 / (math.sqrt(math.pi) * 100.0), rel=1e-12)


def test_bandwidth_is_where_spectrum_falls_to_1e_3():
    """Measured on the discrete spectrum of the sampled pulse."""
    for wave in ("ricker", "gaussian"):
        src = PointSource((0.0,), 1.0, wave, 50.0, delay=0.5)
        t, dt = np.linspace(0.0, 1.0, 2**16, endpoint=False, retstep=True)
        spec = np.abs(np.fft.rfft(src.q(t)))
        f = np.fft.rfftfreq(t.size, dt)
        fb = bandwidth_hz(src)
        peak = spec.max()
        assert spec[f > fb * 1.01].max() < 1e-3 * peak < spec[(f < fb * 0.99) & (f > 50.0)].max()
    assert bandwidth_hz(PointSource((0.0,), 1.0, "harmonic", 70.0)) == 70.0
    assert bandwidth_hz(PointSource((0.0,), 1.0, "harmonic", 70.0, ramp=0.0)) == math.inf


@pytest.mark.parametrize("kwargs, field", [
    (dict(position=(0.0, float("nan"))), "position"),
    (dict(position=(0.0, 0.0, 0.0, 0.0)), "position"),
    (dict(position="origin"), "position"),
    (dict(position=()), "position"),
    (dict(amplitude=float("inf")), "amplitude"),
    (dict(amplitude="1"), "amplitude"),
    (dict(waveform="sine"), "waveform"),
    (dict(frequency=0.0), "frequency"),
    (dict(frequency=-5.0), "frequency"),
    (dict(delay=-1e-3), "delay"),
    (dict(delay=float("nan")), "delay"),
    (dict(phase=float("inf")), "phase"),
    (dict(ramp=-1.0), "ramp"),
])
def test_bad_input_names_the_field(kwargs, field):
    args = dict(position=(0.0, 0.0), amplitude=1.0)
    args.update(kwargs)
    with pytest.raises(ConfigError) as info:
        PointSource(**args)
    assert info.value.parameter == field
    assert str(info.value).startswith(field + ":") and "\n" not in str(info.value)
