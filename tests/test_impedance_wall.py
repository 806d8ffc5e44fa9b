"""Impedance walls (model/boundaries.impedance_wall, solver/impedance_walls.py, scenarios/impedance_wall.py).

The exact plane-wave reflection of a locally reacting wall of specific impedance Z is
R(θ) = (Z cos θ - 1)/(Z cos θ + 1) (physics, not the code under test): the scene measures R as the ratio of the
reflected packet's carrier amplitude to a rigid-wall run's, at 20 points per wavelength. The tolerances are the
scheme's measured errors with a margin (docs/impedance_walls.md): at normal incidence (1D, the characteristic
ghosts of solver/characteristic_walls.py) the issue's goal 1e-3, which a wall with the impedance's sign flipped
(R -> -R), an undelayed history or a delay at c0 instead of the scheme's phase speed misses; at 45 degrees
(2D) a wall with the wrong sign, a rigid wall or one that ignores the angle misses them by 0.1 or more. Bad input is refused in one line
naming the parameter; scene files give the wall as Z, R or α.
"""

import json
import math

import numpy as np
import pytest

from warp_acoustics.errors import ConfigError
from warp_acoustics.io.scene_file import load
from warp_acoustics.model.boundaries import Wall, impedance_wall, reflection_exact, wall_impedance
from scenarios import impedance_wall as scene


def exact_r(z, angle_deg):
    c = math.cos(math.radians(angle_deg))
    return (z * c - 1.0) / (z * c + 1.0)


@pytest.mark.parametrize("z, tol", [(0.2, 1e-3), (0.5, 1e-3), (2.0, 1e-3), (5.0, 1e-3), (20.0, 1e-3)])
def test_normal_incidence_reflection_in_a_tube(z, tol):
    m = scene.run(impedance=z, angle=0.0, progress=False).metrics
    assert m["dim"] == 1
    assert m["reflection_exact"] == pytest.approx(exact_r(z, 0.0), abs=1e-15)
    assert abs(m["reflection_coefficient"] - exact_r(z, 0.0)) < tol


def test_a_matched_wall_absorbs():
    """Z = 1 (ρ0 c0): R = 0 at normal incidence; the rigid wall reflects 1, the release wall -1."""
    m = scene.run(impedance=1.0, angle=0.0, progress=False).metrics
    assert abs(m["reflection_coefficient"]) < 1e-4  # the ghosts hold the arriving wave only


@pytest.mark.parametrize("z, kind", [(1e7, "rigid"), (1e-7, "release")])
def test_the_characteristic_ghost_tends_to_the_mirrors(z, kind):
    """R -> 1 (Z -> inf) is the rigid mirror, R -> -1 (Z -> 0) the release mirror: the same tube, the same field to
    |1 - |R|| = 2e-7 of the pulse's amplitude."""
    from warp_acoustics import Medium, SolverConfig
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.solver.simulation import Simulation

    dx = 0.05
    ps = box_lattice(Box((0.0,), (2.0,), (False,)), dx)
    p0 = np.exp(-((ps.x[:, 0] - 1.2) / 0.15) ** 2)
    fields = []
    for wall in (impedance_wall(2.0 + 0.5 * dx, "high", impedance=z), Wall(kind, 2.0 + 0.5 * dx, "high")):
        sim = Simulation(ps, Medium(340.0, 1.0), SolverConfig(dx=dx, formulation="linear"),
                         walls=[Wall("rigid", -0.5 * dx, "low"), wall])
        snap = sim.run(1.6 / 340.0, initial=(p0 / 340.0**2, p0[:, None] / 340.0))  # hits the wall and returns
        fields.append(snap.p)
    assert np.max(np.abs(fields[0] - fields[1])) < 1e-5
    assert np.max(np.abs(fields[1])) > 0.3


def test_history_weights_interpolate_cubics_exactly():
    """The delayed value from a history at t = first - k (units of dt): Lagrange through POINTS = 4 levels is
    exact for a cubic in time, at every lag the ghosts use (inside the history and a little past its newest)."""
    from warp_acoustics.solver.characteristic_walls import history_weights

    f = lambda t: 0.3 - 1.1 * t + 0.7 * t**2 + 0.25 * t**3  # noqa: E731
    lags = np.array([0.3, 0.5, 1.0, 1.7, 2.5, 4.2])
    for first in (0.0, -0.5):
        w = history_weights(lags, first, 10)
        values = f(first - np.arange(10))
        assert np.allclose(w @ values, f(-lags), rtol=0, atol=1e-12)
        assert np.allclose(w.sum(axis=1), 1.0)


@pytest.mark.parametrize("z, tol", [(5.0, 5e-3), (0.5, 3e-2)])
def test_oblique_incidence_in_2d(z, tol):
    """45 degrees: exact R = 0.559 for Z = 5 (0.667 at normal incidence: a wall blind to the angle fails), -0.477
    for Z = 0.5 (-0.333), the two forms of the 2D wall (moving rigid mirror, release mirror)."""
    m = scene.run(impedance=z, angle=45.0, progress=False).metrics
    assert m["dim"] == 2
    assert abs(m["reflection_coefficient"] - exact_r(z, 45.0)) < tol


def test_energy_only_leaves_through_impedance_walls():
    """A tube closed by two impedance walls: the acoustic energy never grows (beyond leapfrog's ripple)."""
    from warp_acoustics import Medium, SolverConfig
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.solver.simulation import Simulation

    dx = 0.05
    ps = box_lattice(Box((0.0,), (4.0,), (False,)), dx)
    walls = [impedance_wall(-0.5 * dx, "low", impedance=0.3), impedance_wall(4.0 + 0.5 * dx, "high", impedance=4.0)]
    sim = Simulation(ps, Medium(340.0, 1.0), SolverConfig(dx=dx, formulation="linear"), walls=walls)
    p0 = np.exp(-((ps.x[:, 0] - 1.3) / 0.2) ** 2)
    energies = []
    sim.run(3 * 4.0 / 340.0, initial=(p0 / 340.0**2, np.zeros((ps.n, 1))),
            on_check=lambda step, n: energies.append(sim.energy(sim.dt)[0]))
    e = np.array(energies) / sim.initial_energy
    assert e[-1] < 0.5  # three crossings: each reflection keeps R^2 <= 0.36 of what hits the wall
    assert e.max() <= 1.0 + 1e-9  # leapfrog keeps the discrete energy in [1 - eps, 1] of a conserved one


@pytest.mark.parametrize("dim", [2, 3])
def test_energy_only_leaves_a_box_of_impedance_walls(dim):
    """A box closed by impedance walls (Z = 0.3 and 4: the release dual and the moving mirror) on every face, edges
    and corners included: the energy never grows and the walls take some of it."""
    from warp_acoustics import Medium, SolverConfig
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.solver.simulation import Simulation

    dx, side = 0.05, 0.6
    box = Box((0.0,) * dim, (side,) * dim, (False,) * dim)
    ps = box_lattice(box, dx)
    walls = []
    for a in range(dim):
        walls += [impedance_wall(-0.5 * dx, "low", a, impedance=0.3),
                  impedance_wall(side + 0.5 * dx, "high", a, impedance=4.0)]
    sim = Simulation(ps, Medium(340.0, 1.0), SolverConfig(dx=dx, structure="csr", h_ratio=1.3, correction="kgc",
                                                          formulation="linear", cfl=1.8), walls=walls)
    p0 = np.exp(-np.sum((ps.x - 0.35 * side) ** 2, axis=1) / 0.1**2)
    energies = []
    sim.run(3 * side / 340.0, initial=(p0 / 340.0**2, np.zeros((ps.n, dim))),
            on_check=lambda step, n: energies.append(sim.energy(sim.dt)[0]))
    e = np.array(energies) / sim.initial_energy
    assert e.max() <= 1.0 + 1e-6 and e[-1] < 0.5


def _channel(dim, z, closed):
    """p at t = 2 m / c0, sorted by position, of a wave uniform across a channel between two impedance walls on x;
    the other axes periodic (``closed`` False) or closed by rigid walls on the same lattice (True)."""
    from warp_acoustics import Medium, SolverConfig
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.solver.simulation import Simulation

    dx, lx, ny = 0.05, 1.0, 6
    box = Box((0.0,) * dim, (lx,) + (ny * dx,) * (dim - 1), (False,) + (not closed,) * (dim - 1))
    walls = [impedance_wall(-0.5 * dx, "low", 0, impedance=z), impedance_wall(lx + 0.5 * dx, "high", 0, impedance=z)]
    for a in range(1, dim) if closed else ():
        walls += [Wall("rigid", -0.5 * dx, "low", a), Wall("rigid", (ny - 0.5) * dx, "high", a)]
    sim = Simulation(box_lattice(box, dx), Medium(340.0, 1.0),
                     SolverConfig(dx=dx, structure="csr", h_ratio=1.3, correction="kgc", formulation="linear",
                                  cfl=1.8), walls=walls)
    x = sim.particles.x
    p0 = np.exp(-((x[:, 0] - 0.4) / 0.1) ** 2)
    snap = sim.run(2.0 / 340.0, initial=(p0 / 340.0**2, p0[:, None] * np.eye(dim)[0] / 340.0))
    order = np.lexsort(x.T[::-1])
    return x[order], snap.p[order]


@pytest.mark.parametrize("dim, z", [(2, 0.5), (2, 4.0), (3, 4.0)])
def test_rigid_walls_across_a_uniform_wave_are_invisible_at_the_corners(dim, z, monkeypatch):
    """A wave uniform across a channel, bouncing between impedance walls: rigid walls across it (u·n = 0,
    ∂p/∂n = 0 hold already) change nothing, on the same lattice, if the ghosts at the edges and corners carry the
    impedance wall's condition as well as the rigid one's. The characteristic ghosts in 2D and 3D (not the default
    there: over many crossings they let the energy grow) for this short run."""
    from warp_acoustics.solver import impedance_walls

    monkeypatch.setattr(impedance_walls, "CHARACTERISTIC_UP_TO", {1: math.inf, 2: math.inf, 3: math.inf})
    xa, pa = _channel(dim, z, closed=False)
    xb, pb = _channel(dim, z, closed=True)
    assert np.allclose(xa, xb, rtol=0, atol=1e-12)
    assert np.max(np.abs(pa)) > 0.1  # the wave has met both impedance walls
    assert np.max(np.abs(pa - pb)) < 1e-10 * np.max(np.abs(pa))


def test_a_tube_of_characteristic_walls_stays_stable():
    """Thirty crossings of a 1 m tube between walls of Z = 0.5 and 4 (R = -1/3, 0.6): the energy never grows and
    falls to below 5 % (|R1 R2|^2 = 0.04 per round trip for the part at normal incidence: 15 round trips)."""
    from warp_acoustics import Medium, SolverConfig
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.solver.simulation import Simulation

    dx = 0.05
    ps = box_lattice(Box((0.0,), (1.0,), (False,)), dx)
    walls = [impedance_wall(-0.5 * dx, "low", impedance=0.5), impedance_wall(1.0 + 0.5 * dx, "high", impedance=4.0)]
    sim = Simulation(ps, Medium(340.0, 1.0), SolverConfig(dx=dx, formulation="linear"), walls=walls)
    p0 = np.exp(-((ps.x[:, 0] - 0.37) / 0.1) ** 2)
    energies = []
    sim.run(30 * 1.0 / 340.0, initial=(p0 / 340.0**2, np.zeros((ps.n, 1))),
            on_check=lambda step, n: energies.append(sim.energy(sim.dt)[0]))
    e = np.array(energies) / sim.initial_energy
    assert e.max() <= 1.0 + 1e-9 and e[-1] < 0.05 and np.all(np.diff(e[len(e) // 2:]) <= 1e-12)


@pytest.mark.parametrize("z", [0.3, 4.0])
def test_a_run_resumed_from_a_checkpoint_ends_bit_identical(z):
    """The checkpoint falls while the pulse is on the wall: the wall values' previous levels (q^{n-1} for Z >= 1,
    v^{n-1/2} below) are part of the state, so the resumed run is the run never stopped, bit for bit."""
    import copy

    from warp_acoustics import Medium, SolverConfig
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.solver.simulation import Simulation

    dx = 0.05
    ps = box_lattice(Box((0.0,), (2.0,), (False,)), dx)
    p0 = np.exp(-((ps.x[:, 0] - 1.5) / 0.15) ** 2)
    initial = (p0 / 340.0**2, np.zeros((ps.n, 1)))

    def sim():
        return Simulation(ps, Medium(340.0, 1.0), SolverConfig(dx=dx, formulation="linear", check_interval=20),
                          walls=[impedance_wall(2.0 + 0.5 * dx, "high", impedance=z)])

    states = []
    a = sim()
    whole = a.run(120 * a.config.cfl * a.h / 340.0, initial=initial, checkpoint_every=60, handle_signals=False,
                  on_checkpoint=lambda s: states.append(copy.deepcopy(s)))
    assert int(np.asarray(states[0]["step"])) == 60 and np.max(np.abs(states[0]["drho"][-5:])) > 1e-3 / 340.0**2
    again = sim().run(120 * a.config.cfl * a.h / 340.0, resume=states[0], handle_signals=False)
    assert np.asarray(whole.drho).tobytes() == np.asarray(again.drho).tobytes()
    assert np.asarray(whole.u).tobytes() == np.asarray(again.u).tobytes()


def test_the_three_ways_to_give_a_wall():
    assert wall_impedance(impedance=2.5) == 2.5
    assert wall_impedance(reflection=0.5) == pytest.approx(3.0)       # (1 + R)/(1 - R)
    assert wall_impedance(reflection=-0.5) == pytest.approx(1.0 / 3.0)
    assert wall_impedance(absorption=0.75) == pytest.approx(3.0)      # R = sqrt(1 - 0.75) = 0.5
    assert wall_impedance(absorption=1.0) == pytest.approx(1.0)
    w = impedance_wall(1.0, "high", 0, absorption=0.75)
    assert w.kind == "impedance" and w.impedance == pytest.approx(3.0) and w.mirror_kind == "rigid"
    assert reflection_exact(3.0, 60.0) == pytest.approx((1.5 - 1.0) / (1.5 + 1.0))


@pytest.mark.parametrize("kwargs, parameter", [
    (dict(impedance=-1.0), "impedance"), (dict(impedance=0.0), "impedance"), (dict(impedance=math.inf), "impedance"),
    (dict(impedance=math.nan), "impedance"), (dict(reflection=1.5), "reflection"), (dict(reflection=-1.0), "reflection"),
    (dict(absorption=1.2), "absorption"), (dict(absorption=-0.1), "absorption"), (dict(absorption=0.0), "absorption"),
    (dict(impedance=2.0, reflection=0.3), "impedance"), (dict(), "impedance"),
])
def test_bad_walls_are_refused_in_one_line(kwargs, parameter):
    with pytest.raises(ConfigError) as e:
        impedance_wall(1.0, "high", **kwargs)
    assert e.value.parameter == parameter and "\n" not in str(e.value)


def test_a_wall_kind_and_its_impedance_must_agree():
    with pytest.raises(ConfigError, match="impedance"):
        Wall("impedance", 1.0, "high")
    with pytest.raises(ConfigError, match="impedance"):
        Wall("rigid", 1.0, "high", 0, 2.0)


def test_impedance_walls_refuse_what_they_do_not_cover():
    """Several media (Z is in units of the one medium's ρ0 c0) and order 4 are refused naming the parameter."""
    from warp_acoustics import Medium, SolverConfig
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.solver.simulation import Simulation

    dx = 0.1
    ps = box_lattice(Box((0.0, 0.0), (2.0, 1.0), (False, True)), dx)
    walls = [Wall("rigid", -0.5 * dx, "low", 0), impedance_wall(2.0 + 0.5 * dx, "high", 0, impedance=2.0)]
    with pytest.raises(ConfigError) as e:
        Simulation(ps, Medium(340.0, 1.0), SolverConfig(dx=dx, structure="csr"), walls=walls,
                   regions=[(Medium(1500.0, 1000.0), lambda x: x[:, 0] < 0.5)])
    assert e.value.parameter == "regions"
    with pytest.raises(ConfigError) as e:
        Simulation(ps, Medium(340.0, 1.0), SolverConfig(dx=dx, structure="csr", order=4), walls=walls)
    assert e.value.parameter == "order"


TUBE = """[scene]
name = "tube"
t_end = 0.01
p_ref = 1.0
[domain]
x_min = 0.0
x_max = 10.0
[boundaries]
[[boundaries.walls]]
kind = "rigid"
position = 0.0
side = "low"
[[boundaries.walls]]
position = 10.0
side = "high"
wall = { WALL }
"""

ROOM = """[scene]
name = "room"
dimension = 2
t_end = 0.01
[domain]
lo = [0.0, 0.0]
hi = [2.0, 1.0]
[boundaries]
[[boundaries.walls]]
position = 2.0
side = "high"
axis = "x"
wall = { WALL }
"""


@pytest.mark.parametrize("spec, z", [("impedance = 2.5", 2.5), ("reflection = 0.5", 3.0), ("absorption = 0.75", 3.0)])
@pytest.mark.parametrize("text", [TUBE, ROOM])
def test_scene_files_give_an_impedance_wall_three_ways(tmp_path, text, spec, z):
    path = tmp_path / "s.toml"
    path.write_text(text.replace("WALL", spec))
    f = load(path)
    walls = f.scene.boundaries.walls if f.dim in (0, 1) and hasattr(f.scene, "boundaries") else f.scene.walls
    (w,) = [w for w in walls if w.kind == "impedance"]
    assert w.impedance == pytest.approx(z) and w.position == (10.0 if text is TUBE else 2.0)


@pytest.mark.parametrize("spec, key", [("impedance = -1.0", "wall"), ("absorption = 1.5", "wall"),
                                       ("impedance = 1.0, reflection = 0.2", "wall"), ("damping = 1.0", "damping")])
def test_scene_files_refuse_a_bad_wall_naming_its_key(tmp_path, spec, key):
    path = tmp_path / "s.toml"
    path.write_text(TUBE.replace("WALL", spec))
    with pytest.raises(ConfigError) as e:
        load(path)
    assert e.value.parameter.endswith(key) and "\n" not in str(e.value)
    if key == "wall":
        assert "line" in e.value.message


def test_the_scene_writes_its_contract(tmp_path):
    out = tmp_path / "o"
    scene.main(["--impedance", "2", "--angle", "0", "--out", str(out)])
    m = json.loads((out / "metrics.json").read_text())
    assert {"reflection_coefficient", "reflection_exact"} <= set(m)
    assert m["reflection_exact"] == pytest.approx(1.0 / 3.0)
    assert (out / "impedance_wall.png").exists()
