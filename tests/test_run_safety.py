"""Runs that stop cleanly and lose nothing: kill and resume, SIGINT/SIGTERM, checkpoints, quiet library.

The kill-and-resume test starts the real command line in a subprocess, kills
it with SIGKILL once it has written a checkpoint, resumes it with ``--resume``
alone and compares result.npz with an uninterrupted run's, bit for bit.
"""

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from scenarios import one_way
from warp_acoustics import ConfigError, cli
from warp_acoustics.io import files

ROOT = Path(__file__).resolve().parents[1]
# 9001 particles, 3400 steps (about a second of stepping on one CPU core), a
# checkpoint every 340 steps: long enough to be killed part-way
LONG = ["--dx", "0.01", "--no-figures", "--quiet"]
EVERY = ["--checkpoint-every", "340"]


def _start(out, *extra):
    return subprocess.Popen([sys.executable, "-m", "scenarios.one_way", *LONG, *extra, "--out", str(out)], cwd=ROOT,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(path: Path, proc, timeout=120.0):
    t0 = time.monotonic()
    while not path.exists():
        assert proc.poll() is None, f"the run ended before writing {path}: {proc.communicate()}"
        assert time.monotonic() - t0 < timeout, f"no {path} after {timeout} s"
        time.sleep(0.005)


def _resume(out):
    return subprocess.run([sys.executable, "-m", "scenarios.one_way", "--resume", str(out)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def _arrays(path):
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _assert_bit_identical(a: Path, b: Path):
    x, y = _arrays(a), _arrays(b)
    assert x.keys() == y.keys()
    for k in x:
        assert x[k].dtype == y[k].dtype and x[k].shape == y[k].shape, k
        assert x[k].tobytes() == y[k].tobytes(), f"{k} differs: max |diff| {np.max(np.abs(x[k] - y[k]))}"
    assert a.read_bytes() == b.read_bytes()  # fixed zip time stamps: the files too


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted run (started in the background while the tests below set up theirs)."""
    out = tmp_path_factory.mktemp("reference")
    proc = _start(out, *EVERY)
    yield proc, out


def _reference_result(reference):
    proc, out = reference
    if proc.returncode is None:
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
    return out / "result.npz"


def test_sigkill_part_way_then_resume_is_bit_identical(tmp_path, reference):
    out = tmp_path / "killed"
    proc = _start(out, *EVERY)
    _wait_for(out / "checkpoint.json", proc)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGKILL
    assert not (out / "result.npz").exists()  # killed part-way, before the end
    step = json.loads((out / "checkpoint.json").read_text())["step"]
    assert 0 < step < 3400
    done = _resume(out)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "ok" and metrics["resumed_from_step"] >= step and metrics["n_steps"] == 3400
    _assert_bit_identical(out / "result.npz", _reference_result(reference))
    assert not (out / "checkpoint.json").exists()  # a finished run clears its checkpoint


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_at_a_check_writes_the_state_exits_4_and_resumes(tmp_path, reference, sig):
    out = tmp_path / "stopped"
    proc = _start(out, *EVERY)
    _wait_for(out / "checkpoint.json", proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 4, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"error: interrupted by {signal.Signals(sig).name} at step")
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "interrupted" and 0 < metrics["n_steps"] < 3400
    assert metrics["interrupted_step"] == metrics["n_steps"]
    r = _arrays(out / "result.npz")
    assert np.all(np.isfinite(r["p"])) and np.abs(r["p"]).max() > 1.0  # a real state part-way
    # the error of the interrupted state is measured against the exact solution at its own time
    assert r["t"] == pytest.approx(metrics["t"]) and metrics["rms_error_rel"] < 1e-2
    done = _resume(out)
    assert done.returncode == 0, done.stderr
    _assert_bit_identical(out / "result.npz", _reference_result(reference))


def _checkpoint(tmp_path) -> Path:
    """A small real checkpoint: the first state a run hands to its on_checkpoint, written as the CLI does."""
    out = tmp_path / "ck"
    from warp_acoustics.model import presets
    from warp_acoustics.model.geometry import tube
    from warp_acoustics.solver.simulation import Simulation

    sc = one_way.scene()
    cfg = presets.solver_config(None, dx=0.5)
    sim = Simulation(tube(sc.x_min, sc.x_max, 0.5), sc.medium, cfg, zones=sc.zones)
    states = []
    sim.run(sc.t_end, checkpoint_every=20, on_checkpoint=states.append)
    assert states
    files.write_checkpoint(out, states[0], {"scene": "one_way", "args": {}, "step": int(states[0]["step"])})
    return out


def _cli_resume(folder, capsys):
    status = cli.main(one_way.NAME, "one way", one_way.add_arguments, one_way.build, ["--resume", str(folder)])
    err = capsys.readouterr().err.strip().splitlines()
    return status, err


def test_bad_or_truncated_checkpoint_is_refused_in_one_line_naming_the_file(tmp_path, capsys):
    out = _checkpoint(tmp_path)
    meta = json.loads((out / "checkpoint.json").read_text())
    npz = out / meta["arrays"]
    files.read_checkpoint(out)  # the intact one reads

    cases = []
    cut = tmp_path / "truncated"
    shutil.copytree(out, cut)
    data = (cut / meta["arrays"]).read_bytes()
    (cut / meta["arrays"]).write_bytes(data[: len(data) // 2])
    cases.append((cut, meta["arrays"], "truncated"))

    garbled = tmp_path / "garbled"
    shutil.copytree(out, garbled)
    (garbled / "checkpoint.json").write_text('{"format": 1, "arrays": ')
    cases.append((garbled, "checkpoint.json", "JSON"))

    # an npz holding a pickled object, with checkpoint.json's hash made to match
    pickled = tmp_path / "pickled"
    shutil.copytree(out, pickled)
    np.savez(pickled / meta["arrays"], drho=np.array([{"a": 1}], dtype=object))
    m = dict(meta, sha256=files._sha256(pickled / meta["arrays"]))
    (pickled / "checkpoint.json").write_text(json.dumps(m))
    cases.append((pickled, meta["arrays"], "plain arrays"))

    missing = tmp_path / "empty"
    missing.mkdir()
    cases.append((missing, "checkpoint.json", "no checkpoint"))

    for folder, name, what in cases:
        with pytest.raises(ConfigError) as e:
            files.read_checkpoint(folder)
        assert e.value.parameter == "resume" and name in str(e.value) and what in str(e.value), str(e.value)
        status, err = _cli_resume(folder, capsys)
        assert status == 2 and len(err) == 1 and err[0].startswith("error: --resume:") and name in err[0], err
    assert npz.exists()


def test_resume_takes_no_other_flag(tmp_path, capsys):
    status = cli.main(one_way.NAME, "one way", one_way.add_arguments, one_way.build,
                      ["--resume", str(tmp_path), "--dx", "0.1"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and err[0].startswith("error: --resume:") and "--dx" in err[0], err


def test_refused_run_leaves_no_folder(tmp_path, capsys):
    for n, args in enumerate([["--dx", "1000"], ["--omega", "1e6"], ["--t-end", "100"], ["--cfl", "5"]]):
        out = tmp_path / f"a{n}" / "b"
        status = cli.main(one_way.NAME, "one way", one_way.add_arguments, one_way.build,
                          args + ["--out", str(out), "--quiet"])
        assert status == 2
        assert not (tmp_path / f"a{n}").exists()
    capsys.readouterr()


def test_atomic_write_keeps_the_old_file_when_writing_fails(tmp_path):
    path = tmp_path / "metrics.json"
    files.write_json(path, {"a": 1})
    with pytest.raises(TypeError):
        files.write_json(path, {"a": object()})  # not serialisable: fails half-way through
    assert json.loads(path.read_text()) == {"a": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["metrics.json"]  # no temporary left


def test_atomic_write_leaves_a_pipe_a_pipe_and_gives_plain_file_modes(tmp_path):
    """A target that is not a regular file (here a named pipe, as /dev/null is a device) is written in
    place, not replaced by a plain file; a new file gets 0666 less the umask, as open() would give."""
    import os
    import stat
    import threading

    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(fifo.read_text()), daemon=True)
    reader.start()
    files.write_json(fifo, {"a": 1})
    reader.join(timeout=10)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
    assert json.loads(got[0]) == {"a": 1}
    umask = os.umask(0)
    os.umask(umask)
    files.write_json(tmp_path / "m.json", {"a": 1})
    assert stat.S_IMODE(os.stat(tmp_path / "m.json").st_mode) == 0o666 & ~umask


def test_library_prints_nothing(tmp_path):
    """Importing and running from Python: no Warp banner, no module lines, no CUDA-driver notice."""
    code = "from scenarios import one_way; r = one_way.run(dx=0.5, t_end=0.05); assert r.status == 'ok'"
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == "" and proc.stderr == ""


def test_device_cuda_without_a_driver_is_one_line():
    import warp as wp

    if wp.is_cuda_available():
        pytest.skip("this machine has a CUDA driver")
    proc = subprocess.run([sys.executable, "-m", "scenarios.one_way", "--device", "cuda", "--out", "unused"],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().splitlines() == [
        "error: --device: 'cuda' is not available here: no CUDA driver or GPU found; available: cpu"]
    assert not (ROOT / "unused").exists()


def test_start_line_says_what_the_run_does(tmp_path, capsys):
    args = ["--dx", "0.5", "--no-figures", "--out", str(tmp_path)]
    assert cli.main(one_way.NAME, "one way", one_way.add_arguments, one_way.build, args) == 0
    out = capsys.readouterr().out.splitlines()
    start = [line for line in out if "neighbours/particle" in line and "about" in line]
    # 90 m / 0.5 m + 1 particles; dt = h / c0 shortened to hit 0.2 s: 68 steps
    assert start and "N = 181 particles" in start[0] and "68 steps" in start[0] and "cpu float64" in start[0]
    assert out.index(start[0]) < next(i for i, line in enumerate(out) if "rms error" in line)


def test_plain_progress_lines_are_few(capsys):
    from warp_acoustics.io.progress import Progress

    bar = Progress(True, 1000, 0, 1e-3, min_interval_s=0.0)
    for done in range(10, 1001, 10):
        bar.update(done)
    bar.close()
    lines = capsys.readouterr().err.splitlines()
    assert 5 <= len(lines) <= 10 and all("eta" in line for line in lines)


def test_closed_tube_command_line_matches_the_standing_wave(tmp_path, capsys):
    """p = A sin(m pi (x - lo)/L) cos(omega t), omega = m pi c0 / L: after 10 periods the run still matches it."""
    from scenarios import closed_tube

    args = ["--dx", "0.05", "--no-figures", "--quiet", "--out", str(tmp_path)]
    assert cli.main(closed_tube.NAME, "tube", closed_tube.add_arguments, closed_tube.build, args) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["status"] == "ok" and m["scene_params"]["omega"] == pytest.approx(4 * np.pi * 340.0 / 10.0)
    assert m["rms_error_rel"] < 2e-2
    r = _arrays(tmp_path / "result.npz")
    assert np.abs(r["p_exact"]).max() > 0.9  # near a maximum of cos(omega t) after whole periods
    capsys.readouterr()
