"""scenarios/disc_room.py's contract on a coarse, short run: metrics.json's ten modes, exact values from physics/modes.py,
and the lowest measured lines near the exact ones of the wall asked for (a release wall; a rigid one's lie 20 % and
more away)."""

import json

import numpy as np
import pytest

from scenarios import disc_room
from warp_acoustics.physics import modes


def test_disc_room_writes_the_ten_modes_and_finds_the_lowest(tmp_path):
    wall = "release"
    out = tmp_path / wall
    rc = disc_room.main(["--radius", "0.5", "--c0", "340", "--wall", wall, "--ppw", "8", "--t-end", "0.08",
                         "--out", str(out), "--quiet"])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    exact = modes.disc_mode_frequencies(0.5, 10, c0=340.0, wall=wall)
    assert [(r["m"], r["n"]) for r in m["modes"]] == [(e["m"], e["n"]) for e in exact]
    np.testing.assert_allclose([r["f_exact_hz"] for r in m["modes"]], [e["f_hz"] for e in exact], rtol=1e-12)
    errors = [abs(r["f_measured_hz"] / r["f_exact_hz"] - 1.0) for r in m["modes"]]
    assert m["worst_mode_error_rel"] == pytest.approx(max(errors))
    # the three lowest lines of this wall (a rigid wall's lie 20 % and more away), at 8 points per wavelength of
    # the 10th and a record of 0.08 s
    assert max(errors[:3]) < 0.05
    assert (out / "disc_room.png").exists()
