"""The counter-propagating (interference) scene, the paper's Fig. 4.

Runs use dx = 0.25 m (681 particles) or 0.1 m.

The exact solution is written out here from the paper's description, not taken
from the scene, so that a wrong entry point, direction or amplitude in the
scene's zones cannot hide behind an equally wrong reference.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scenarios import counter_propagating as cp
from scenarios import one_way
from warp_acoustics import ConfigError, cli
from warp_acoustics.physics import analytic

ROOT = Path(__file__).resolve().parents[1]
PL, PR, OMEGA, C0, RHO0, T, L = 40.0, 60.0, 50.0, 340.0, 1.0, 0.3, 150.0

# About twice the errors of a correct run at dx = 0.25 m with the default method
# (``python -m scenarios.counter_propagating --dx 0.25 --no-figures`` prints them);
# a wrong sign of the right zone's velocity, a doubled right amplitude or a right
# wave entering with the wrong phase gives an overlap rms error of order 1.
TOL_OVERLAP_RMS = 0.05
TOL_OVERLAP_MAX = 0.15
TOL_DOMAIN_RMS = 0.04


def paper_pressure(x, t=T, pl=PL, pr=PR, omega=OMEGA, c0=C0, length=L):
    """pL sin(w t - k x) where the left wave has arrived plus pR sin(w t - k (L - x)) where the right one has."""
    k = omega / c0
    x = np.asarray(x, dtype=np.float64)
    left = np.where(x <= c0 * t, pl * np.sin(omega * t - k * x), 0.0)
    right = np.where(length - x <= c0 * t, pr * np.sin(omega * t - k * (length - x)), 0.0)
    return left + right


def paper_velocity(x, t=T, pl=PL, pr=PR, omega=OMEGA, c0=C0, length=L, rho0=RHO0):
    k = omega / c0
    x = np.asarray(x, dtype=np.float64)
    left = np.where(x <= c0 * t, pl * np.sin(omega * t - k * x), 0.0)
    right = np.where(length - x <= c0 * t, pr * np.sin(omega * t - k * (length - x)), 0.0)
    return (left - right) / (rho0 * c0)


@pytest.fixture(scope="module")
def coarse(device):
    return cp.run(dx=0.25, device=device)


# -- the scene's declaration (no run) -----------------------------------------


def test_scene_declares_the_papers_setup():
    """Zones, reference pressure, interference zone [48, 102] m and exact solution as in the paper."""
    sc = cp.scene(zones="driven")
    assert sc.p_ref == PL + PR
    assert sc.physical == (0.0, L)
    assert sc.regions == {"overlap": (48.0, 102.0)}
    assert sc.x_min == -10.0 and sc.x_max == L + 10.0
    x = np.linspace(sc.x_min, sc.x_max, 3401)
    np.testing.assert_allclose(sc.exact_pressure(x, T), paper_pressure(x), rtol=0, atol=1e-12)
    np.testing.assert_allclose(sc.exact_velocity(x, T), paper_velocity(x), rtol=0, atol=1e-14)
    # what the zones prescribe is the incoming wave of each
    left, right = sc.zones
    xl, xr = np.linspace(-10, -0.1, 50), np.linspace(L + 0.1, L + 10, 50)
    np.testing.assert_allclose(left.pressure(xl, T, C0), PL * np.sin(OMEGA * T - OMEGA / C0 * xl), atol=1e-12)
    np.testing.assert_allclose(right.pressure(xr, T, C0), PR * np.sin(OMEGA * T - OMEGA / C0 * (L - xr)),
                               atol=1e-12)
    np.testing.assert_allclose(right.velocity(xr, T, C0, RHO0), -right.pressure(xr, T, C0) / (RHO0 * C0))


def test_detail_windows_sit_on_a_peak_and_a_valley_of_the_interference():
    """Fig. 4 (b), (c): windows centred on a local max (> 0) and min (< 0) of the exact p inside the overlap."""
    sc = cp.scene()
    (t_peak, (a, b)), (t_valley, (c, d)) = sc.details
    assert "peak" in t_peak and "valley" in t_valley
    x_peak, x_valley = (a + b) / 2, (c + d) / 2
    for xc in (x_peak, x_valley):
        assert 48.0 < xc < 102.0
    eps = 0.05
    p = lambda x: paper_pressure(np.array([x]))[0]  # noqa: E731
    assert p(x_peak) > 0.7 * (PL + PR) and p(x_peak) >= max(p(x_peak - eps), p(x_peak + eps))
    assert p(x_valley) < -0.7 * (PL + PR) and p(x_valley) <= min(p(x_valley - eps), p(x_valley + eps))
    # the global extremes of the pattern in the overlap
    xs = np.linspace(48, 102, 20001)
    assert abs(p(x_peak) - paper_pressure(xs).max()) < 1e-3
    assert abs(p(x_valley) - paper_pressure(xs).min()) < 1e-3


def test_no_overlap_before_the_waves_meet():
    """Before L / (2 c0) there is no interference zone: no region, and the details fall back to the domain."""
    sc = cp.scene(t_end=0.2)
    assert sc.regions == {}
    assert sc.params["overlap_lo"] is None and sc.params["overlap_hi"] is None
    assert sc.params["t_meet"] == pytest.approx(L / (2 * C0))
    assert all("no interference yet" in title for title, _ in sc.details)


@pytest.mark.parametrize("kwargs, name", [
    (dict(amplitude=-1.0), "amplitude"),
    (dict(amplitude_right=float("nan")), "amplitude_right"),
    (dict(amplitude=0.0, amplitude_right=0.0), "amplitude"),
    (dict(length=0.0), "length"),
    (dict(length=float("inf")), "length"),
    (dict(omega=-50.0), "omega"),
    (dict(c0=0.0), "c0"),
    (dict(rho0=float("nan")), "rho0"),
    (dict(t_end=0.0), "t_end"),
    (dict(zones="open"), "zones"),
    (dict(zone_width=0.0), "zone_width"),
])
def test_bad_scene_parameters_name_the_parameter(kwargs, name):
    with pytest.raises(ConfigError) as e:
        cp.scene(**kwargs)
    assert e.value.parameter == name


def test_one_zero_amplitude_is_allowed():
    assert cp.scene(amplitude_right=0.0).p_ref == PL
    assert cp.scene(amplitude=0.0).p_ref == PR


# -- runs against theory --------------------------------------------------------


def test_overlap_zone_against_theory(coarse):
    """SPH matches the paper's superposition in the interference zone (and over the whole domain)."""
    r = coarse
    assert r.status == "ok" and r.t == pytest.approx(T)
    pe = paper_pressure(r.x)
    m = (r.x >= 48.0) & (r.x <= 102.0)
    err = (r.p - pe)[m] / (PL + PR)
    rms, mx = float(np.sqrt(np.mean(err**2))), float(np.abs(err).max())
    assert rms < TOL_OVERLAP_RMS, rms
    assert mx < TOL_OVERLAP_MAX, mx
    # the scene's reported numbers are the same measurement
    assert r.metrics["rms_error_rel_overlap"] == pytest.approx(rms, rel=1e-9)
    assert r.metrics["max_error_rel_overlap"] == pytest.approx(mx, rel=1e-9)
    assert r.metrics["rms_error_rel"] < TOL_DOMAIN_RMS
    # velocity too: the right wave's u = -p / (rho0 c0)
    uerr = (r.u - paper_velocity(r.x))[m] * RHO0 * C0 / (PL + PR)
    assert float(np.sqrt(np.mean(uerr**2))) < TOL_OVERLAP_RMS


def test_overlap_error_shrinks_with_dx(coarse, device):
    """Refining 0.25 m -> 0.1 m cuts the overlap rms error (first order: to about 0.4 of it)."""
    fine = cp.run(dx=0.1, device=device)
    ratio = fine.metrics["rms_error_rel_overlap"] / coarse.metrics["rms_error_rel_overlap"]
    assert ratio < 0.6, ratio


def test_right_wave_off_is_one_way_propagation(device):
    """amplitude_right = 0 leaves the left wave alone: the one_way scene on the same lattice, and its theory."""
    dx = 0.25
    c = cp.run(dx=dx, amplitude=PL, amplitude_right=0.0, zones="driven", device=device)
    # one_way with its domain reaching the end of our right zone: same particles,
    # the resting right zone there being free (but untouched) particles
    o = one_way.run(dx=dx, amplitude=PL, t_end=T, x_min=-10.0, length=L + 10.0, device=device)
    assert np.array_equal(o.x, c.x)
    inside = c.x <= L
    np.testing.assert_allclose(c.p[inside], o.p[inside], rtol=0, atol=1e-9 * PL)
    np.testing.assert_allclose(c.u[inside], o.u[inside], rtol=0, atol=1e-9 * PL / (RHO0 * C0))
    np.testing.assert_allclose(c.p_exact, analytic.one_way(c.x, T, PL, OMEGA, C0), rtol=0, atol=1e-12)
    assert c.metrics["rms_error_rel"] < TOL_DOMAIN_RMS
    # nothing enters from the right
    assert np.abs(c.p[(c.x > 110.0) & inside]).max() < 1e-3 * PL


def test_mirror_symmetry(device):
    """Right-only with amplitude A is the mirror image p(x) <-> p(L - x), u -> -u, of left-only with A."""
    dx, A = 0.25, 50.0
    left = cp.run(dx=dx, amplitude=A, amplitude_right=0.0, device=device)
    right = cp.run(dx=dx, amplitude=0.0, amplitude_right=A, device=device)
    np.testing.assert_array_equal(right.x[::-1], L - left.x)  # the lattice is its own mirror image
    np.testing.assert_array_equal(right.driven[::-1], left.driven)
    np.testing.assert_allclose(right.p[::-1], left.p, rtol=0, atol=1e-12 * A)
    np.testing.assert_allclose(right.u[::-1], -left.u, rtol=0, atol=1e-12 * A / (RHO0 * C0))
    assert right.metrics["rms_error_rel"] == pytest.approx(left.metrics["rms_error_rel"], rel=1e-9)
    assert right.metrics["rms_error_rel_overlap"] == pytest.approx(left.metrics["rms_error_rel_overlap"],
                                                                   rel=1e-9)


# -- command line ---------------------------------------------------------------


def test_cli_writes_result_and_metrics(tmp_path):
    out = tmp_path / "cp"
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, "-m", "scenarios.counter_propagating", "--out", str(out), "--dx", "0.25",
                           "--no-figures"], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "[overlap] rms error" in proc.stdout
    with np.load(out / "result.npz") as f:
        for key in ("x", "p", "p_exact", "u"):
            assert f[key].shape == f["x"].shape
        np.testing.assert_allclose(f["p_exact"], paper_pressure(f["x"]), atol=1e-12)
    m = json.loads((out / "metrics.json").read_text())
    for key in ("rms_error_rel", "max_error_rel", "rms_error_rel_overlap", "max_error_rel_overlap"):
        assert isinstance(m[key], float) and 0.0 < m[key] < 1.0, key
    assert m["scene"] == "counter_propagating" and m["status"] == "ok"
    assert m["scene_params"]["amplitude"] == PL and m["scene_params"]["amplitude_right"] == PR
    assert (m["scene_params"]["overlap_lo"], m["scene_params"]["overlap_hi"]) == (48.0, 102.0)
    assert not (out / "counter_propagating.png").exists()


def _main(argv):
    return cli.main(cp.NAME, "test", cp.add_arguments, cp.build, argv)


def test_cli_before_the_waves_meet(tmp_path, capsys):
    """--t-end 0.1: the run works, says there is no interference zone, and reports no overlap keys."""
    assert _main(["--out", str(tmp_path), "--dx", "0.25", "--no-figures", "--t-end", "0.1"]) == 0
    stdout = capsys.readouterr().out
    assert "no interference zone" in stdout and "[overlap]" not in stdout
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert "rms_error_rel_overlap" not in m and m["scene_params"]["overlap_lo"] is None


def test_cli_figure(tmp_path):
    assert _main(["--out", str(tmp_path), "--dx", "0.25", "--amplitude-right", "0", "--quiet"]) == 0
    assert (tmp_path / "counter_propagating.png").stat().st_size > 10_000
