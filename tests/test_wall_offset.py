"""A rigid wall off the half-spacing position (benchmarks/wall_offset.py): the moving wall's machinery at rest reflects
a pulse as well wherever the wall sits between two particles; the fixed mirror wall only at the half-spacing.

Against the image principle's exact field (a pulse of 10 spacings' width, the moving walls' method): at f = 0 the two
walls are one scheme (mid-reflection rms 1.7e-2, R = 0.9932, docs/moving_walls.md); the still moving wall keeps that
at f = 0.3 (1.6e-2, R = 0.9932), where the fixed wall's mirror particles, off the lattice, give 0.60 and R = -0.46.
"""

import pytest

from warp_acoustics.analysis import wall_offset


def test_still_moving_wall_reflects_alike_wherever_the_wall_sits():
    at_half = wall_offset.case("still", 0.0, 0.1, 1.0, "piston")
    off = wall_offset.case("still", 0.3, 0.1, 1.0, "piston")
    assert off["reflection"] == pytest.approx(at_half["reflection"], abs=1e-3)
    assert abs(off["reflection"] - 1.0) < 1e-2
    assert off["mid_rms"] < 1.1 * at_half["mid_rms"] and off["mid_rms"] < 2e-2
    fixed = wall_offset.case("fixed", 0.0, 0.1, 1.0, "piston")  # at the half-spacing the two are one scheme
    assert fixed["mid_rms"] == pytest.approx(at_half["mid_rms"], rel=1e-6)


def _tube(length: float, dx: float, jitter: float = 0.0):
    from warp_acoustics.model.geometry import Box, box_lattice
    return box_lattice(Box((0.0,), (length,), (False,)), dx, jitter=jitter, seed=3)


@pytest.mark.parametrize("f", [0.1, 0.25, 0.49])
def test_a_mirror_wall_off_the_half_spacing_is_refused_in_one_line(f):
    """Its mirror particles leave the lattice and it reflects wrongly (R = 0.82 at f = 0.25, -0.08 at 0.49 above:
    docs/boundaries.md); refused before anything is built, naming where the wall may go."""
    from warp_acoustics.model.boundaries import Wall
    from warp_acoustics.model.config import ConfigError, Medium, SolverConfig
    from warp_acoustics.solver.simulation import Simulation
    dx = 0.1
    parts = _tube(2.0, dx)
    edge = float(parts.x[:, 0].max())
    with pytest.raises(ConfigError, match=r"wall position.*half a spacing beyond it .*" + f"{edge + 0.5 * dx:.6g}"):
        Simulation(parts, Medium(340.0, 1.0), SolverConfig(dx=dx, progress=False),
                   walls=[Wall("rigid", edge + (0.5 + f) * dx, "high")])


def test_a_mirror_wall_at_the_half_spacing_on_a_particle_or_beside_jitter_is_taken():
    from warp_acoustics.model.boundaries import Wall
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.solver.simulation import Simulation
    dx = 0.1
    parts = _tube(2.0, dx)
    edge = float(parts.x[:, 0].max())
    for X in (edge + 0.5 * dx, edge + 0.51 * dx, edge):  # within MIRROR_GAP_TOL, and a particle on the wall
        Simulation(parts, Medium(340.0, 1.0), SolverConfig(dx=dx, progress=False), walls=[Wall("rigid", X, "high")])
    jittered = _tube(2.0, dx, jitter=0.2)  # no lattice planes: the check does not apply (the set's own error)
    e = float(jittered.x[:, 0].max())
    Simulation(jittered, Medium(340.0, 1.0), SolverConfig(dx=dx, progress=False), walls=[Wall("rigid", e + 0.7 * dx, "high")])
