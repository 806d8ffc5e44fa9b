"""The 1D fast path stays bit-identical while the solver grows dimensions.

tests/data/bit_identity_1d.json holds the default one-way and counter-propagating
fields as computed before the d-dimensional work began (commit 9601c79, Warp
1.20.1, CPU; counter_propagating with the driven source zones that were its
default then — transparent zones are the default since issue 10): 25 sampled pressures and velocities as exact float hex strings,
and the SHA-256 of the whole float64 pressure array. Any change to the order or
form of the 1D arithmetic changes them.
"""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from scenarios import counter_propagating, one_way

STORED = json.loads((Path(__file__).parent / "data" / "bit_identity_1d.json").read_text())


@pytest.mark.parametrize("name, module, kwargs", [("one_way", one_way, {}),
                                                  ("counter_propagating", counter_propagating, {"zones": "driven"})])
def test_default_1d_runs_are_bit_identical_to_the_stored_ones(name, module, kwargs):
    ref = STORED[name]
    r = module.run(**kwargs)
    assert r.p.size == ref["n"]
    idx = np.asarray(ref["index"])
    assert [float(v).hex() for v in r.p[idx]] == ref["p"]
    assert [float(v).hex() for v in r.u[idx]] == ref["u"]
    assert hashlib.sha256(np.ascontiguousarray(r.p, dtype="<f8").tobytes()).hexdigest() == ref["sha256_p"]
    assert float(r.metrics["rms_error_rel"]).hex() == ref["rms_error_rel"]
