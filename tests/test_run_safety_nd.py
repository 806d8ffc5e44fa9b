"""2D/3D runs say what they do and keep what they computed (the shared run loop, solver/run_loop.py).

The signal test starts the real command line of a 2D scene in a subprocess, waits
for its start line (printed once the loop listens for signals), sends SIGINT or
SIGTERM and checks that the state at the next check is written with status
"interrupted", measured against the exact solution at its own time, that the
exit status is 4, and that ``--resume`` then finishes the run with a result.npz
identical, byte for byte, to that of the run never stopped.
"""

import json
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scenarios import periodic_pulse
from warp_acoustics import cli
from warp_acoustics.scenes import field_scene
from warp_acoustics.io import progress

ROOT = Path(__file__).resolve().parents[1]
# 10 000 particles, 1453 steps (about two seconds of stepping): long enough to be stopped part-way
LONG = ["--dim", "2", "--dx", "0.1", "--t-end", "1", "--no-figures"]
# 1600 particles, 6 steps: a quick run
SMALL = ["--dim", "2", "--dx", "0.25", "--sigma", "1", "--t-end", "0.01", "--no-figures"]


def _main(args):
    return cli.main(periodic_pulse.NAME, "pulse", periodic_pulse.add_arguments, periodic_pulse.build, args,
                    kind="field", method_defaults=periodic_pulse.method_defaults)


def _start(out, *extra):
    return subprocess.Popen([sys.executable, "-m", "scenarios.periodic_pulse", *LONG, *extra, "--out", str(out)],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted run (started in the background while the tests below set up theirs)."""
    out = tmp_path_factory.mktemp("reference_nd")
    proc = _start(out, "--quiet")
    yield proc, out
    if proc.poll() is None:
        proc.kill()
        proc.communicate()


def _reference_result(reference):
    proc, out = reference
    if proc.returncode is None:
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
    return out / "result.npz"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_a_2d_scene_at_a_check_writes_the_state_exits_4_and_resumes(tmp_path, reference, sig):
    out = tmp_path / "stopped"
    proc = _start(out)
    try:
        seen = []
        for line in proc.stdout:  # the start line comes once the loop listens for the signal
            seen.append(line)
            if "neighbours/particle" in line and "about" in line:
                break
        else:
            pytest.fail(f"no start line: {seen} {proc.communicate()}")
        assert "N = 10000 particles" in line and "1453 steps" in line and "cpu float64" in line
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 4, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: interrupted by {signal.Signals(sig).name} at step"), err
    assert lines[0].endswith(f"--resume {out}")
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "interrupted" and m["interrupted_by"] == signal.Signals(sig).name
    assert 0 < m["n_steps"] < 1453 and m["interrupted_step"] == m["n_steps"]
    assert json.loads((out / "checkpoint.json").read_text())["step"] == m["n_steps"]
    with np.load(out / "result.npz", allow_pickle=False) as z:
        p, p_exact, t = z["p"], z["p_exact"], float(z["t"])
    assert t == pytest.approx(m["n_steps"] * m["dt"]) and t == pytest.approx(m["t"]) and t < 1.0
    assert np.all(np.isfinite(p)) and np.abs(p).max() > 0.05  # a real state part-way (1 Pa at t = 0)
    # measured against the spectral solution at its own time: the 10 000-particle run stays within
    # 6e-2 of the amplitude up to t = 1 s (5e-3 at 0.02 s)
    assert m["rms_error_rel"] < 0.1
    assert np.sqrt(np.mean((p - p_exact) ** 2)) == pytest.approx(m["rms_error_rel"], rel=1e-9)
    done = subprocess.run([sys.executable, "-m", "scenarios.periodic_pulse", "--resume", str(out)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    # nothing but progress lines on stderr (plain "  step ..." lines where the resumed run lasts long enough)
    assert done.returncode == 0 and not [l for l in done.stderr.splitlines() if not l.startswith("  step ")], done.stderr
    assert f"1453 steps, resuming at step {m['n_steps']}," in done.stdout
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "ok" and m["n_steps"] == 1453 and m["resumed_from_step"] > 0
    assert (out / "result.npz").read_bytes() == _reference_result(reference).read_bytes()
    assert not (out / "checkpoint.json").exists()  # a finished run clears its checkpoint


def test_2d_progress_lines_with_progress_and_none_with_quiet(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(progress, "PLAIN_INTERVAL_S", 0.0)  # a plain line at each tenth of the run
    assert _main([*LONG[:4], "--t-end", "0.1", "--no-figures", "--out", str(tmp_path / "talk")]) == 0
    cap = capsys.readouterr()
    start = [line for line in cap.out.splitlines() if "neighbours/particle" in line and "about" in line]
    assert start and "N = 10000 particles" in start[0] and "146 steps" in start[0]
    steps = [line for line in cap.err.splitlines() if line.strip().startswith("step ")]
    assert len(steps) >= 3 and all("/146" in line and "eta" in line for line in steps), cap.err

    assert _main([*SMALL, "--quiet", "--out", str(tmp_path / "quiet")]) == 0
    cap = capsys.readouterr()
    assert cap.out == "" and cap.err == ""
    assert json.loads((tmp_path / "quiet" / "metrics.json").read_text())["status"] == "ok"


def test_2d_library_is_quiet_unless_progress_is_asked_for(capsys):
    code = ("from scenarios import periodic_pulse; r = periodic_pulse.run(dim=2, dx=0.25, sigma=1.0, t_end=0.01); "
            "assert r.status == 'ok'")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "" and proc.stderr == ""
    r = periodic_pulse.run(dim=2, dx=0.25, sigma=1.0, t_end=0.01, progress=True)
    assert r.status == "ok"
    out = capsys.readouterr().out
    assert "N = 1600 particles" in out and "6 steps" in out and "of stepping (from a warm-up)" in out


def _layered_scene(t_end=0.04):
    """A Ricker monopole between two PML layers (x open, y periodic), recorded at two probes: every
    kind of state a 2D run carries (ghost-free CSR rows, the sources' work, the PML's split δρ, probes)."""
    from warp_acoustics.model.boundaries import Layer
    from warp_acoustics.model.geometry import Box
    from warp_acoustics.model.point_sources import PointSource
    from warp_acoustics.model.config import Medium

    box = Box((-2.0, -2.0), (2.0, 2.0), (False, True))
    return field_scene.free_field_scene("ck", box, Medium(), t_end, 1.0,
                                        sources=[PointSource((0.0, 0.0), 1e-3, "ricker", 200.0, 0.005)],
                                        layers=[Layer(1.4, 0.6, "high"), Layer(-1.4, 0.6, "low")],
                                        probes=[(0.5, 0.0), (1.45, 0.5)], probe_interval=2)


def test_2d_run_resumed_from_a_checkpoint_is_bit_identical():
    from warp_acoustics import ConfigError
    from warp_acoustics.model.config import SolverConfig

    config = SolverConfig(dx=0.05, h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.5)
    scene = _layered_scene()
    whole = field_scene.build(scene, config)
    states = []
    end = whole.run(scene.t_end, checkpoint_every=30, on_checkpoint=states.append)
    assert len(states) >= 2 and 0 < int(states[1]["step"]) < whole.n_steps
    assert "pml_split" in states[1] and "probe_p" in states[1] and float(states[1]["work"][0]) != 0.0
    resumed = field_scene.build(scene, config)
    checks = []
    again = resumed.run(scene.t_end, resume=states[1], on_check=lambda done, n: checks.append(done))
    assert again.step == end.step == whole.n_steps
    assert checks[0] > int(states[1]["step"])  # it went on from the checkpoint, not from t = 0
    for a, b in ((end.drho, again.drho), (end.u, again.u)):
        assert a.tobytes() == b.tobytes(), f"max |diff| {np.max(np.abs(a - b))}"
    r1, r2 = whole.probe_record(), resumed.probe_record()
    assert np.abs(r1["p"]).max() > 0.0
    assert r1["p"].tobytes() == r2["p"].tobytes() and r1["u"].tobytes() == r2["u"].tobytes()
    other = field_scene.build(scene, config)
    with pytest.raises(ConfigError, match="resume: the state was saved with n_steps"):
        other.run(2 * scene.t_end, resume=states[1])
