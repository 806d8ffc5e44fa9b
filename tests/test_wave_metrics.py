"""The wave metrics of analysis/metrics.py on synthetic fields with known errors (no solver run).

The expected regions and fitted values are written out from the definitions in
docs/accuracy.md (margins lambda/4 around fronts, lambda/8 around entry points,
lambda = 2 pi c0 / omega) and from the synthetic field's construction.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from scenarios import counter_propagating as cp
from scenarios import one_way
from warp_acoustics.analysis.metrics import fit_waves, wave_metrics, wave_regions

C0, OMEGA = 340.0, 50.0
K = OMEGA / C0
LAM = 2 * math.pi * C0 / OMEGA
X = np.arange(0.0, 150.0, 0.01) + 0.003  # never exactly on a region's edge


def _intervals(mask, x):
    """(first, last) x of each run of True in ``mask``."""
    idx = np.flatnonzero(mask)
    if idx.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(idx) > 1)
    starts = np.concatenate(([idx[0]], idx[breaks + 1]))
    ends = np.concatenate((idx[breaks], [idx[-1]]))
    return [(x[a], x[b]) for a, b in zip(starts, ends)]


def _same_intervals(got, want, tol=0.011):
    assert len(got) == len(want), (got, want)
    for (a, b), (c, d) in zip(got, want):
        assert abs(a - c) < tol and abs(b - d) < tol, (got, want)


def test_one_way_regions():
    """Smooth region [lambda/8, 68 - lambda/4]; front window 68 +- lambda/4 (front at c0 t = 68 m)."""
    sc = one_way.scene()
    x = X[X <= 80.0]
    reg = wave_regions(x, 0.2, sc.zones, C0, sc.physical)
    assert reg["wavelength"] == pytest.approx(LAM)
    _same_intervals(_intervals(reg["smooth"], x), [(LAM / 8, 68.0 - LAM / 4)])
    _same_intervals(_intervals(reg["front"], x), [(68.0 - LAM / 4, 68.0 + LAM / 4)])


def test_counter_propagating_regions():
    """Fronts at 48 m (right wave) and 102 m (left wave); entry points 0 and 150 m."""
    sc = cp.scene()
    reg = wave_regions(X, 0.3, sc.zones, C0, sc.physical)
    _same_intervals(_intervals(reg["smooth"], X), [(LAM / 8, 48 - LAM / 4), (48 + LAM / 4, 102 - LAM / 4),
                                                   (102 + LAM / 4, 150 - LAM / 8)])
    _same_intervals(_intervals(reg["front"], X), [(48 - LAM / 4, 48 + LAM / 4), (102 - LAM / 4, 102 + LAM / 4)])


def test_fit_recovers_amplitude_and_phase_of_one_wave():
    sc = one_way.scene()
    x = X[X <= 80.0]
    t = 0.2
    a_err, phi = -0.0123, 0.0456
    p = np.where(x <= C0 * t, 50.0 * (1 + a_err) * np.sin(OMEGA * t - K * x + phi), 0.0)
    m = wave_metrics(x, p, sc.exact_pressure(x, t), t, sc.zones, C0, sc.physical, sc.p_ref)
    assert m["amplitude_error_rel"] == pytest.approx(a_err, abs=1e-12)
    assert m["phase_error_rad"] == pytest.approx(phi, abs=1e-12)


def test_fit_separates_the_two_waves_of_the_superposition():
    """Each zone's wave has its own amplitude and phase error; the fit gets both, the worst is reported."""
    sc = cp.scene()
    t = 0.3
    (ea, pa), (eb, pb) = (0.01, -0.02), (-0.03, 0.005)
    left = np.where(X <= C0 * t, 40.0 * (1 + ea) * np.sin(OMEGA * t - K * X + pa), 0.0)
    right = np.where(150.0 - X <= C0 * t, 60.0 * (1 + eb) * np.sin(OMEGA * t - K * (150.0 - X) + pb), 0.0)
    fits = fit_waves(X, left + right, t, sc.zones, C0, wave_regions(X, t, sc.zones, C0, sc.physical)["smooth"])
    assert fits[0]["amplitude_error_rel"] == pytest.approx(ea, abs=1e-12)
    assert fits[0]["phase_error_rad"] == pytest.approx(pa, abs=1e-12)
    assert fits[1]["amplitude_error_rel"] == pytest.approx(eb, abs=1e-12)
    assert fits[1]["phase_error_rad"] == pytest.approx(pb, abs=1e-12)
    m = wave_metrics(X, left + right, sc.exact_pressure(X, t), t, sc.zones, C0, sc.physical, sc.p_ref)
    assert m["amplitude_error_rel"] == pytest.approx(eb)   # |-0.03| > |0.01|
    assert m["phase_error_rad"] == pytest.approx(pa)       # |-0.02| > |0.005|


def test_a_fast_wave_has_a_positive_phase_error():
    """A wave travelling at 1.01 c0 leads the exact one: phi > 0, about k x (1 - 1/1.01) on average."""
    sc = one_way.scene()
    x = X[X <= 80.0]
    t = 0.2
    p = np.where(x <= 1.01 * C0 * t, 50.0 * np.sin(OMEGA * t - K * x / 1.01), 0.0)
    m = wave_metrics(x, p, sc.exact_pressure(x, t), t, sc.zones, C0, sc.physical, sc.p_ref)
    x_mid = 0.5 * (LAM / 8 + 68.0 - LAM / 4)
    assert m["phase_error_rad"] == pytest.approx(K * x_mid * (1 - 1 / 1.01), rel=0.05)


def test_front_and_smooth_errors_are_measured_where_they_belong():
    """A 2 Pa bump at the front counts in the overshoot only; a 0.1 Pa wiggle in the bulk in the smooth rms only."""
    sc = one_way.scene()
    x = X[X <= 80.0]
    t = 0.2
    pe = sc.exact_pressure(x, t)
    bump = 2.0 * np.exp(-(((x - 67.5) / 0.2) ** 2))
    wiggle = np.where((x > 20) & (x < 40), 0.1 * np.sin(3 * x), 0.0)
    m = wave_metrics(x, pe + bump + wiggle, pe, t, sc.zones, C0, sc.physical, sc.p_ref)
    assert m["front_overshoot_rel"] == pytest.approx(2.0 / 50.0, rel=1e-3)
    sm = (x >= LAM / 8) & (x <= 68 - LAM / 4)
    assert m["rms_error_rel_smooth"] == pytest.approx(np.sqrt(np.mean(wiggle[sm] ** 2)) / 50.0, rel=1e-9)


def test_no_front_inside_the_domain_gives_nan_overshoot():
    """Once the front has left the domain there is no front window: NaN, never a perfect 0."""
    sc = one_way.scene(t_end=0.3, end="absorbing")  # front at 102 m > 80 m
    x = X[X <= 80.0]
    m = wave_metrics(x, sc.exact_pressure(x, 0.3), sc.exact_pressure(x, 0.3), 0.3, sc.zones, C0, sc.physical,
                     sc.p_ref)
    assert math.isnan(m["front_overshoot_rel"])
    assert m["rms_error_rel_smooth"] == 0.0


def test_front_just_beyond_the_end_keeps_its_window_inside():
    """Front at c0 t = 85 m, beyond the 80 m end: its ripples within lambda/4 behind it are still the front's."""
    sc = one_way.scene(t_end=0.25, end="absorbing")
    x = X[X <= 80.0]
    reg = wave_regions(x, 0.25, sc.zones, C0, sc.physical)
    _same_intervals(_intervals(reg["front"], x), [(85.0 - LAM / 4, x[-1])])
