"""Every bad input a user can pass ends in one clear ConfigError (or exit 2) naming the parameter.

The cases live in benchmarks/bad_inputs.py, which also prints them with their
real messages for docs/stability.md. Each expected parameter name there is
written by hand, not taken from the code under test.
"""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # benchmarks/ is not installed

from benchmarks import bad_inputs  # noqa: E402

CASES = bad_inputs.cases()


@pytest.mark.parametrize("case", CASES, ids=[f"{c[0]}: {c[1]}" for c in CASES])
def test_bad_input_is_refused_naming_the_parameter(case):
    where, what, param, _ = case
    kind, message = bad_inputs.outcome(case)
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


def test_good_inputs_are_accepted():
    # the checks must not refuse what is fine: numpy scalars, ints for floats, the defaults
    import numpy as np

    from warp_acoustics import Medium, SolverConfig, lattice

    SolverConfig(dx=np.float32(0.5), h_ratio=2, cfl=np.float64(1.0), check_interval=np.int64(4)).validate()
    SolverConfig(graph=np.bool_(False), allow_unstable=True, progress=False, cfl=3.0).validate()
    Medium(c0=340, rho0=np.float64(1.2)).validate()
    assert lattice(0, 1, 0.25, jitter=0.1, seed=np.int64(3)).n == 5
