"""A rigid wall off the half-spacing position (benchmarks/wall_offset.py): the moving wall's machinery at rest reflects
a pulse as well wherever the wall sits between two particles; the fixed mirror wall only at the half-spacing.

Against the image principle's exact field (a pulse of 10 spacings' width, the moving walls' method): at f = 0 the two
walls are one scheme (mid-reflection rms 1.7e-2, R = 0.9932, docs/moving_walls.md); the still moving wall keeps that
at f = 0.3 (1.6e-2, R = 0.9932), where the fixed wall's mirror particles, off the lattice, give 0.60 and R = -0.46.
"""

import pytest

from benchmarks import wall_offset


def test_still_moving_wall_reflects_alike_wherever_the_wall_sits():
    at_half = wall_offset.case("still", 0.0, 0.1, 1.0, "piston")
    off = wall_offset.case("still", 0.3, 0.1, 1.0, "piston")
    assert off["reflection"] == pytest.approx(at_half["reflection"], abs=1e-3)
    assert abs(off["reflection"] - 1.0) < 1e-2
    assert off["mid_rms"] < 1.1 * at_half["mid_rms"] and off["mid_rms"] < 2e-2
    fixed = wall_offset.case("fixed", 0.0, 0.1, 1.0, "piston")  # at the half-spacing the two are one scheme
    assert fixed["mid_rms"] == pytest.approx(at_half["mid_rms"], rel=1e-6)
