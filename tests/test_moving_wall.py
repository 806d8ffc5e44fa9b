"""Moving rigid walls (solver/moving_walls.py): the piston against its exact solution, the moving mirror's
Doppler shift, the exact solutions themselves, and what is refused.

Tolerances (the measured errors are in docs/moving_walls.md): the harmonic piston at M = 0.1 has about 280
points per wavelength, so the scheme's dispersion is negligible there and the test's 2e-3 is the boundary's
treatment; a continuation that ignores the wall's velocity leaves the tube nearly silent (error ~1), and
uncovered particles that start at rest (the tone's piston recedes and uncovers particles) put errors of a
fraction of ρ0 c0 V0 into the tube. The pulse at M = 0.25 has 60 points per wavelength: 1e-2. The moving
mirror's reflected frequency is held to the scheme's own Doppler line (the wall-frame condition with its phase
speed) and, more loosely, to the exact line.
"""

import math

import numpy as np
import pytest

from scenarios import moving_wall as mw_scene
from scenarios import piston as piston_scene
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.boundaries import Layer, Wall
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.model.wall_paths import HarmonicMotion, LineMotion, MovingWall, PulseMotion
from warp_acoustics.physics import piston
from warp_acoustics.solver.simulation import Simulation

C0, RHO0 = 340.0, 1.2
CONFIG = SolverConfig(dx=0.01, h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.0)


# -- the exact solutions (physics/piston.py) ------------------------------------------------------


@pytest.mark.parametrize("motion", [PulseMotion(100.0, 2e-3), HarmonicMotion(50.0, 300.0, 1.0)])
def test_piston_solution_meets_the_wall_and_the_wave_equation(motion):
    wall = MovingWall(0.1, "low", motion)
    t = np.array([0.7e-3, 1.3e-3, 2.9e-3])
    for ti in t:  # on the wall: p = ρ0 c0 V(t), u = V(t)
        x = wall.position_at(np.array([ti])) + 1e-12
        p, u = piston.piston_pressure(x, ti, wall, RHO0, C0, 2.0)
        assert p[0] == pytest.approx(RHO0 * C0 * motion.velocity_at(np.array([ti]))[0], rel=1e-9, abs=1e-9)
    # a simple wave: p(x, t) = p(x + c0 s, t + s) away from the wall; and the emission time by a fixed point
    x = np.linspace(0.3, 0.9, 7)
    p1, _ = piston.piston_pressure(x, 3e-3, wall, RHO0, C0, 2.0)
    p2, _ = piston.piston_pressure(x + C0 * 4e-4, 3.4e-3, wall, RHO0, C0, 2.0)
    assert np.allclose(p1, p2, rtol=0, atol=1e-9 * RHO0 * C0 * 100.0)
    tau = np.full(x.shape, 3e-3)
    for _ in range(200):  # τ = t - (x - X(τ))/c0, a contraction for |V| < c0
        tau = 3e-3 - (x - wall.position_at(np.maximum(tau, 0.0))) / C0
    assert np.allclose(piston.emission_time(x, 3e-3, wall, C0, 2.0), tau, atol=1e-13)


def test_moving_mirror_solution_doppler_and_boundary_condition():
    m = 0.2
    wall = MovingWall(0.0, "high", LineMotion(m * C0))
    f = 300.0

    def incident(xi):
        return np.sin(2 * math.pi * f * xi)

    t = np.linspace(0.01, 0.02, 1201)
    x = np.full(t.shape, -1.0)
    pr = np.array([piston.reflected_pressure(x[:1], ti, wall, incident, C0, 10.0)[0] for ti in t])
    k = np.nonzero((pr[:-1] < 0) & (pr[1:] >= 0))[0]
    tc = t[k] - pr[k] * (t[k + 1] - t[k]) / (pr[k + 1] - pr[k])
    assert (tc.size - 1) / (tc[-1] - tc[0]) == pytest.approx(f * (1 - m) / (1 + m), rel=1e-6)
    # on the wall the reflected pressure equals the incident one (u_i + u_r = 0 there)
    for ti in (0.004, 0.011):
        xw = wall.position_at(np.array([ti]))
        assert piston.reflected_pressure(xw, ti, wall, incident, C0, 10.0)[0] == pytest.approx(
            incident(ti - xw[0] / C0), abs=1e-9)


# -- the solver against them -----------------------------------------------------------------------


def test_harmonic_piston_matches_the_exact_solution():
    """The tone's piston advances and recedes (particles covered and uncovered) over a 10-spacing swing."""
    r = piston_scene.run(motion="harmonic", mach=0.1, displacement=10, periods=2.0)
    m = r.metrics
    assert m["status"] == "ok"
    lo, hi = r.scene.params["swing_spacings"]
    assert hi - lo >= 10.0 and lo < -1.0  # it recedes behind its start: particles are uncovered
    assert m["rms_error_rel"] < 2e-3
    assert m["rms_error_rel_space_time"] < 2e-3


def test_pulse_piston_ten_spacings_matches_the_exact_solution():
    m = piston_scene.run(motion="pulse", mach=0.25, displacement=10).metrics
    assert m["ppw"] == pytest.approx(60.0)
    assert m["rms_error_rel"] < 1e-2
    assert m["rms_error_rel_space_time"] < 1e-2


@pytest.mark.parametrize("mach", [0.1, -0.1])
def test_moving_wall_reflects_at_the_doppler_frequency(mach):
    m = mw_scene.run(mach=mach, periods=10, ppw=40).metrics
    assert m["f_incident_hz"] == pytest.approx(340.0, rel=1e-3)
    assert m["f_reflected_hz"] == pytest.approx(m["f_scheme_hz"], rel=2e-4)
    assert m["f_reflected_hz"] == pytest.approx(340.0 * (1 - mach) / (1 + mach), rel=2e-3)
    assert m["f_ratio"] == pytest.approx((1 - mach) / (1 + mach), rel=2e-3)
    assert m["amplitude_ratio"] == pytest.approx(1.0, abs=1e-2)


def test_fast_receding_wall_uncovers_more_than_half_a_spacing_per_step():
    """At M = 0.5 the wall recedes 0.65 dx per step: uncovered particles join beyond dx/2 of it (their own branch)."""
    m = mw_scene.run(mach=0.5, periods=10, ppw=40).metrics
    assert m["f_reflected_hz"] == pytest.approx(m["f_scheme_hz"], rel=2e-4)
    assert m["amplitude_ratio"] == pytest.approx(1.0, abs=1e-2)


def test_a_wall_at_rest_reflects_like_the_fixed_mirror_wall():
    """A pulse on a still moving wall and on the fixed mirror wall half a spacing beyond the last particle: there the
    continuation's nodes are the mirror's partners (the cubic through them is exact at a node), so the two are the
    same scheme: the same field mid-reflection to rounding."""
    box = Box((0.0,), (1.0,), (False,))
    ps = box_lattice(box, 0.01)
    xw = 0.805  # half a spacing beyond x = 0.80
    layer = Layer(0.2, 0.2, "low")
    fields = []
    for wall in (MovingWall(xw, "high", LineMotion(0.0)), Wall("rigid", xw, "high")):
        sim = Simulation(ps, Medium(C0, RHO0), CONFIG, walls=[wall], layers=[layer], absorber="damping")
        x = sim.particles.x[:, 0]
        p0 = np.exp(-((x - 0.6) / 0.08) ** 2) * (x < xw)
        snap = sim.run(0.2 / C0, initial=(p0 / C0**2, (p0 / (RHO0 * C0))[:, None]))
        fluid = x < xw
        fields.append(dict(zip(np.round(x[fluid], 9), snap.p[fluid])))
    common = sorted(set(fields[0]) & set(fields[1]))
    pa, pb = (np.array([f[k] for k in common]) for f in fields)
    assert len(common) > 70 and np.max(np.abs(pa)) > 1.5  # mid-reflection: incident and reflected overlap
    assert np.max(np.abs(pa - pb)) < 1e-9


# -- refusals ---------------------------------------------------------------------------------------


def _sim(walls, layers=(), sources=(), t_end=None, particles=None):
    box = Box((0.0,), (1.0,), (False,))
    ps = particles if particles is not None else box_lattice(box, 0.01)
    sim = Simulation(ps, Medium(C0, RHO0), CONFIG, walls=walls, layers=layers, absorber="damping", sources=sources)
    if t_end is not None:
        sim.schedule(t_end)
    return sim


def test_refusals_in_one_line():
    with pytest.raises(ConfigError, match="motion.*Mach 1"):
        _sim([MovingWall(0.5, "low", LineMotion(C0))])
    with pytest.raises(ConfigError, match="mach.*outruns"):
        piston_scene.run(mach=1.0)
    with pytest.raises(ConfigError, match="mach.*outruns"):
        mw_scene.run(mach=-1.2)
    with pytest.raises(ConfigError, match="motion: moving wall 0 takes its ghosts or stencil past the end"):
        _sim([MovingWall(0.5, "low", LineMotion(100.0))], t_end=0.01)  # 1 m on: beyond the tube's end
    with pytest.raises(ConfigError, match="motion: moving wall 0 reaches the layer"):
        _sim([MovingWall(0.1, "low", PulseMotion(170.0, 0.005))], layers=[Layer(0.6, 0.3, "high")], t_end=0.005)
    with pytest.raises(ConfigError, match="walls: a moving wall runs without fixed walls"):
        _sim([MovingWall(0.1, "low", LineMotion(1.0)), Wall("rigid", 0.9, "high")])
    with pytest.raises(ConfigError, match="sources"):
        _sim([MovingWall(0.1, "low", LineMotion(1.0))], sources=[PointSource((0.5,), 1e-3, "harmonic", 340.0)])
    with pytest.raises(ConfigError, match="kind"):
        MovingWall(0.1, "low", LineMotion(1.0), kind="release")
    for err in (ConfigError,):
        with pytest.raises(err, match="displacement"):
            piston_scene.run(displacement=-1.0)
    assert "\n" not in str(pytest.raises(ConfigError, _sim, [MovingWall(0.5, "low", LineMotion(100.0))],
                                         t_end=0.01).value)


@pytest.mark.parametrize("axis", [0, 1])
def test_plane_wall_in_2d_is_the_tube_on_every_line(axis):
    """A plane piston normal to x or y in a 2D box periodic across it: each lattice line is the 1D tube."""
    dx, m = 0.01, 0.25
    lo, hi, per = [0.0, 0.0], [0.06, 0.06], [True, True]
    lo[axis], hi[axis], per[axis] = 0.0, 1.4, False
    motion = PulseMotion(m * C0, 2 * 10 * dx / (m * C0))
    wall = MovingWall(0.09, "low", motion, axis=axis)
    cfg = SolverConfig(dx=dx, h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.0, structure="csr")
    sim = Simulation(box_lattice(Box(tuple(lo), tuple(hi), tuple(per)), dx), Medium(C0, RHO0), cfg, walls=[wall],
                     layers=[Layer(1.1, 0.3, "high", axis=axis)], absorber="damping")
    snap = sim.run(2 * motion.duration)
    x = snap.x[:, axis]
    fluid = sim.moving_wall_fluid(snap.t) & (x < 1.1)
    pe, _ = piston.piston_pressure(x[fluid], snap.t, wall, RHO0, C0, 2.0)
    ref = RHO0 * C0 * m * C0
    assert np.sqrt(np.mean((snap.p[fluid] - pe) ** 2)) / ref < 1e-2
    k = np.rint(x[fluid] / dx).astype(int)
    assert max(np.ptp(snap.p[fluid][k == kk]) for kk in np.unique(k)) < 1e-9 * ref  # the same on every line
    assert np.max(np.abs(snap.u[fluid][:, 1 - axis])) < 1e-9 * m * C0  # no tangential flow


def test_a_resumed_run_with_a_moving_wall_is_the_same_run_bit_for_bit():
    def make():
        cfg = SolverConfig(dx=0.01, h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.0, check_interval=20)
        return Simulation(box_lattice(Box((0.0,), (1.5,), (False,)), 0.01), Medium(C0, RHO0), cfg,
                          walls=[MovingWall(0.2, "low", HarmonicMotion(34.0, 200.0, 0.5))],
                          layers=[Layer(1.2, 0.3, "high")], absorber="damping")

    t_end = 0.9 / C0
    saved = []
    whole = make().run(t_end, checkpoint_every=20, on_checkpoint=saved.append)
    assert len(saved) >= 2
    resumed = make().run(t_end, resume=saved[1])
    assert np.array_equal(whole.p, resumed.p) and np.array_equal(whole.u, resumed.u)
