"""The default 1D runs stay bit-identical, and are the independent NumPy reference to round-off.

tests/data/bit_identity_1d.json holds the default one-way and counter-propagating fields
(counter_propagating with driven source zones): 25 sampled pressures and velocities as exact
float hex strings, the SHA-256 of the whole float64 pressure array and the rms error. Any
change to the order or form of the 1D arithmetic changes them.

Re-baselined once, when the 1D scenes moved to the one solver (issue 21; Warp 1.20.1, CPU;
before: commit 9601c79's fields, which the deleted 1D stack reproduced bit for bit up to
commit dd42eb7). The one solver's band evaluates the same weights and loop; its source zones
take sin(ωt) and cos(ωt) once per zone and half step and combine them with each particle's
stored cos(kx), sin(kx) (solver/zone_kernels.py), which changes the last bits. The largest differences of
the whole fields, old against new, relative to their largest magnitude: one_way p 4.1e-13,
u 3.9e-13; counter_propagating p 1.75e-12, u 1.8e-12. Against the NumPy reference
(warp_acoustics.solver.reference, which shares no code with the solver) the new fields differ by at
most 8.8e-15 (p) and 8.1e-15 (u) where the old ones differed by up to 1.8e-12:
:func:`test_default_1d_runs_are_the_numpy_reference` holds them to 1e-12.

``WA_WRITE_BIT_IDENTITY=1 python -m pytest tests/test_bit_identity_1d.py`` writes the file again
from the runs (only for a deliberate re-baseline, stated here with its reason and size).
"""

import hashlib
import json
import os
from pathlib import Path

import numpy as np
import pytest

from scenarios import counter_propagating, one_way
from warp_acoustics.solver import reference
from warp_acoustics.model.geometry import tube

DATA = Path(__file__).parent / "data" / "bit_identity_1d.json"
CASES = [("one_way", one_way, {}), ("counter_propagating", counter_propagating, {"zones": "driven"})]


def _record(r) -> dict:
    idx = np.linspace(0, r.p.size - 1, 25).astype(int)  # 25 samples, both ends included
    return {"n": int(r.p.size), "index": idx.tolist(), "p": [float(v).hex() for v in r.p[idx]],
            "u": [float(v).hex() for v in r.u[idx]],
            "sha256_p": hashlib.sha256(np.ascontiguousarray(r.p, dtype="<f8").tobytes()).hexdigest(),
            "rms_error_rel": float(r.metrics["rms_error_rel"]).hex()}


@pytest.fixture(scope="module")
def runs():
    return {name: module.run(**kwargs) for name, module, kwargs in CASES}


@pytest.mark.parametrize("name", [c[0] for c in CASES])
def test_default_1d_runs_are_bit_identical_to_the_stored_ones(runs, name):
    r = runs[name]
    if os.environ.get("WA_WRITE_BIT_IDENTITY") == "1":
        stored = json.loads(DATA.read_text()) if DATA.exists() else {}
        stored[name] = _record(r)
        DATA.write_text(json.dumps(stored, indent=1) + "\n")
    ref = json.loads(DATA.read_text())[name]
    assert r.metrics["structure"] == "band"  # auto in 1D: the fast path
    assert r.p.size == ref["n"]
    idx = np.asarray(ref["index"])
    assert [float(v).hex() for v in r.p[idx]] == ref["p"]
    assert [float(v).hex() for v in r.u[idx]] == ref["u"]
    assert hashlib.sha256(np.ascontiguousarray(r.p, dtype="<f8").tobytes()).hexdigest() == ref["sha256_p"]
    assert float(r.metrics["rms_error_rel"]).hex() == ref["rms_error_rel"]


@pytest.mark.parametrize("name", [c[0] for c in CASES])
def test_default_1d_runs_are_the_numpy_reference(runs, name):
    """The same particles, zones, dt and steps in the plain-NumPy scheme: p and u to 1e-12 of their largest
    magnitudes (a wrong sign, weight or time level in any kernel is 1e-3 or more)."""
    r = runs[name]
    sc, c = r.scene, r.config
    ps = tube(sc.x_min, sc.x_max, c.dx)
    np.testing.assert_array_equal(ps.x[:, 0], r.x)
    ref = reference.run(ps.x, ps.volume, sc.medium.rho0, sc.medium.c0, c.kernel, c.h_ratio * c.dx, r.metrics["dt"],
                        r.metrics["n_steps"], zones=list(sc.zones))
    p_ref, u_ref = ref["p"], ref["u"][:, 0]
    assert np.max(np.abs(p_ref)) > 0.5 * sc.p_ref  # the wave is there
    assert np.max(np.abs(r.p - p_ref)) <= 1e-12 * np.max(np.abs(p_ref))
    assert np.max(np.abs(r.u - u_ref)) <= 1e-12 * np.max(np.abs(u_ref))
