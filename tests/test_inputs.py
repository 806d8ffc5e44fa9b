"""Every bad input a user can pass ends in one clear ConfigError (or exit 2) naming the parameter.

The cases live in tests/bad_input_cases.py (``python -m benchmarks.bad_inputs``
prints them with their real messages for docs/stability.md). Each expected
parameter name there is written by hand, not taken from the code under test. The command-line cases run
in-process; one real subprocess checks what only a process shows: the exit
status and that no traceback reaches stderr.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

import bad_input_cases
from scenarios import one_way
from warp_acoustics import cli
from warp_acoustics.model import presets

ROOT = Path(__file__).resolve().parents[1]
CASES = bad_input_cases.cases()


@pytest.mark.parametrize("case", CASES, ids=[f"{c[0]}: {c[1]}" for c in CASES])
def test_bad_input_is_refused_naming_the_parameter(case):
    where, what, param, _ = case
    kind, message = bad_input_cases.outcome(case)
    if where == "command line":
        assert kind == "exit 2", message
        assert "Traceback" not in message
        assert len(message.splitlines()) == 1, message
        assert param in message, message
        if not message.startswith("python -m"):  # ours, not argparse's
            assert message.startswith(f"error: {param}:"), message
    else:
        assert kind == "ConfigError", message
        assert "\n" not in message
        assert message.startswith(param) and message[len(param)] in ": [", message


def test_bad_command_line_input_in_a_real_process_exits_2_with_one_line():
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, "-m", "scenarios.one_way", "--dx", "nan"], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().splitlines() == ["error: --dx: must be a finite number > 0, got nan"]


def test_out_of_memory_names_the_spacing_in_use(monkeypatch, tmp_path, capsys):
    """dx from a preset (no --dx given): the message names the preset's dx, not None."""
    from warp_acoustics.scenes import plane_wave as scene

    def no_memory(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(scene, "run_scene", no_memory)
    argv = ["--preset", "fast", "--out", str(tmp_path), "--no-figures", "--quiet"]
    assert cli.main(one_way.NAME, "test", one_way.add_arguments, one_way.build, argv) == 2
    dx = presets.preset_fields("fast")["dx"]
    assert capsys.readouterr().err.strip().splitlines() == [
        f"error: --dx: {dx:g} m needs more memory than this machine has; use a larger dx"]


def test_good_inputs_are_accepted():
    # the checks must not refuse what is fine: numpy scalars, ints for floats, the defaults
    import numpy as np

    from warp_acoustics import Medium, SolverConfig
    from warp_acoustics.model.geometry import tube

    SolverConfig(dx=np.float32(0.5), h_ratio=2, cfl=np.float64(1.0), check_interval=np.int64(4)).validate()
    SolverConfig(graph=np.bool_(False), allow_unstable=True, progress=False, cfl=3.0).validate()
    Medium(c0=340, rho0=np.float64(1.2)).validate()
    assert tube(0, 1, 0.25, jitter=0.1, seed=np.int64(3)).n == 5
