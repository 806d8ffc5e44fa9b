"""The one-way scene (paper, Fig. 2) against the analytic solution, and its command line.

Theory: a wave p = A sin(omega t - k x) enters at x = 0 at t = 0; at time t it fills
0 <= x <= c0 t and the pipe beyond the front is at rest; u = p / (rho0 c0).
Tolerances sit about twice above the errors of a correct build (``python -m
scenarios.one_way --dx 0.2 --no-figures`` prints them); they were checked to fail
with a sign flipped in eq. (4) or eq. (5), a factor 2 in eq. (6) and the source
zone's velocity of the wrong sign.
"""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scenarios import one_way
from warp_acoustics import KERNELS
from warp_acoustics.physics import analytic

ROOT = Path(__file__).resolve().parents[1]
A, OMEGA, C0, RHO0, T_END = 50.0, 50.0, 340.0, 1.0, 0.2  # the paper's scene


def errors(result, exact_p, mask):
    err = result.p[mask] - exact_p[mask]
    return float(np.sqrt(np.mean(err**2)) / A), float(np.max(np.abs(err)) / A)


@pytest.fixture(scope="module")
def runs(device):
    """Correct coarse runs, cubic spline, shared by the tests below (each well under 0.1 s)."""
    out = {}
    for dx, h_ratio in ((0.2, 2.0), (0.1, 2.0), (0.2, 1.3)):
        out[dx, h_ratio] = one_way.run(dx=dx, h_ratio=h_ratio, kernel="cubic", device=device)
    return out


def physical(r):
    return (r.x >= 0.0) & (r.x <= 80.0)


def behind_front(r):
    """0 <= x <= c0 t - 10 m: the steady wave train, away from the front's kink."""
    return (r.x >= 0.0) & (r.x <= C0 * r.t - 10.0)


def test_exact_solution_is_the_paper_wave(runs):
    """The scene's exact field is the analytic wave written out here (guards scene/analytic)."""
    r = runs[0.2, 2.0]
    x = r.x
    p = np.where(x <= C0 * T_END, A * np.sin(OMEGA * T_END - OMEGA / C0 * x), 0.0)
    np.testing.assert_allclose(r.p_exact, p, rtol=0, atol=1e-12 * A)
    np.testing.assert_allclose(r.u_exact, p / (RHO0 * C0), rtol=0, atol=1e-12 * A)
    assert r.t == pytest.approx(T_END, rel=1e-12)


def test_pressure_and_velocity_match_theory(runs):
    """dx = 0.2 m, h/dx = 2: p and u near the wave everywhere, the largest error at the
    front's kink, smaller behind it; ahead of the front the pipe is at rest."""
    r = runs[0.2, 2.0]
    rms, mx = errors(r, r.p_exact, physical(r))
    assert r.metrics["rms_error_rel"] == pytest.approx(rms, rel=1e-12)
    assert r.metrics["max_error_rel"] == pytest.approx(mx, rel=1e-12)
    assert rms < 3e-2 and mx < 0.14
    rms_b, mx_b = errors(r, r.p_exact, behind_front(r))
    assert rms_b < 1e-2 and mx_b < 4e-2
    free = physical(r)
    u_rms = np.sqrt(np.mean((r.u[free] - r.u_exact[free]) ** 2)) / (A / (RHO0 * C0))
    assert u_rms < 3e-2
    # the numerical precursor ahead of the front decays fast: 8 m (20 h) ahead of it the pipe is at rest
    ahead = r.x > C0 * r.t + 8.0
    assert np.max(np.abs(r.p[ahead])) < 5e-5 * A


def test_error_decreases_with_dx(runs):
    """Halving dx at h/dx = 2 about halves the error (first order, limited by the front)."""
    coarse = errors(runs[0.2, 2.0], runs[0.2, 2.0].p_exact, physical(runs[0.2, 2.0]))[0]
    fine = errors(runs[0.1, 2.0], runs[0.1, 2.0].p_exact, physical(runs[0.1, 2.0]))[0]
    assert fine < 0.7 * coarse


def lattice_phase_speed(kernel, h_ratio, k_dx):
    """c_num / c0 = σ(k)/k, σ(k) dx = -2 Σ_m dx dW/dr(m dx) sin(m k dx) on a unit lattice."""
    m = np.arange(1, int(math.ceil(kernel.support * h_ratio)) + 1)
    return float(-2.0 * np.sum(kernel.dw_dr(m * 1.0, h_ratio, 1) * np.sin(m * k_dx)) / k_dx)


def test_h_ratio_2_beats_1_3_by_phase_speed(runs):
    """At the same dx the cubic spline is far more accurate at h/dx = 2 than at 1.3, and the
    difference is the lattice phase-speed error.

    Its discrete gradient moment is 1.022 at h/dx = 1.3 (1 at 2.0), so the wave runs 2.2 %
    fast and its phase drifts by k x 0.022 ~ 0.2 rad across the domain. Against a wave
    moving at the predicted speed σ(k)/k c0 the 1.3 run's error behind the front drops
    more than tenfold.
    """
    r13, r20 = runs[0.2, 1.3], runs[0.2, 2.0]
    e13 = errors(r13, r13.p_exact, physical(r13))[0]
    e20 = errors(r20, r20.p_exact, physical(r20))[0]
    assert e20 < 0.5 * e13

    ratio = lattice_phase_speed(KERNELS["cubic"], 1.3, OMEGA / C0 * 0.2)
    assert ratio == pytest.approx(1.022, abs=1e-3)
    p_fast = analytic.one_way(r13.x / ratio, r13.t, A, OMEGA, C0)  # same wave at ratio * c0
    behind = behind_front(r13)
    e_exact = errors(r13, r13.p_exact, behind)[0]
    e_fast = errors(r13, p_fast, behind)[0]
    assert e_fast < 0.1 * e_exact


# ---------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------


def cli(*args, cwd=ROOT):
    return subprocess.Popen([sys.executable, "-m", "scenarios.one_way", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=_env())


def _env():
    import os

    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def stderr_lines(text):
    # Warp's native library prints this on machines without a GPU; it is not ours
    return [ln for ln in text.splitlines() if ln.strip() and not ln.startswith("Warp CUDA warning")]


def test_cli_writes_results(tmp_path):
    """The documented command writes result.npz and metrics.json with the promised contents."""
    out = tmp_path / "run"
    proc = cli("--out", str(out), "--dx", "0.2", "--no-figures")
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    assert stderr_lines(stderr) == []
    with np.load(out / "result.npz") as f:
        for name in ("x", "p", "p_exact", "u"):
            assert f[name].shape == f["x"].shape and np.all(np.isfinite(f[name]))
        x, p, p_exact = f["x"], f["p"], f["p_exact"]
    m = json.loads((out / "metrics.json").read_text())
    for key in ("rms_error_rel", "max_error_rel", "n_particles", "n_steps", "dt", "wall_time_s",
                "particle_steps_per_s", "device", "config", "versions"):
        assert key in m, key
    assert m["n_particles"] == x.size == 451  # x = -10, -9.8, ..., 80
    assert m["n_steps"] * m["dt"] == pytest.approx(T_END, rel=1e-12)
    cfl = m["config"]["cfl"]
    assert 0 < cfl <= 1.93  # the default lies inside the cubic spline's stability limit at h = 2 dx
    assert m["dt"] <= cfl * 2.0 * 0.2 / C0 * (1 + 1e-12)  # h = 2 dx
    assert m["dt"] > 0.5 * cfl * 2.0 * 0.2 / C0  # shortened only to hit t_end
    assert m["config"]["dx"] == 0.2 and m["device"] == "cpu"
    assert {"warp", "numpy", "python"} <= set(m["versions"])
    assert m["wall_time_s"] > 0 and m["particle_steps_per_s"] > 0
    phys = (x >= 0) & (x <= 80)
    assert m["rms_error_rel"] == pytest.approx(np.sqrt(np.mean((p - p_exact)[phys] ** 2)) / A, rel=1e-9)
    assert m["rms_error_rel"] < 3e-2
    assert not any(Path(out).glob("*.png"))
