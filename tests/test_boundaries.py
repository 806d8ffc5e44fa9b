"""Walls (mirror particles), absorbing layers and transparent source zones (issue 10, 1D).

The exact answers come from physics, written out here: the image principle
(a rigid wall reflects with R = +1, a pressure-release wall with R = -1), the
modes of a closed tube, leapfrog's energy bound for a harmonic oscillator, and
the superposition of incoming waves.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from scenarios import absorbing_layer, closed_tube, counter_propagating as cp, one_way, tube_reflection
from warp_acoustics import ConfigError, Medium, SolverConfig, cli, get_kernel, left_zone
from warp_acoustics.model.boundaries import Layer, Profile, Wall, damping_rate, mirror_ghosts
from warp_acoustics.model.geometry import tube
from warp_acoustics.solver.simulation import Simulation
from warp_acoustics.physics.stability import symbol

C0 = 340.0


# -- geometry (no run) ------------------------------------------------------------


def test_mirror_ghosts_of_a_1d_wall():
    """Particles 0..9 m, wall at 9.5 m, support 2.5 m: ghosts at 10 and 11 m mirror 9 and 8 m (7 m is 2.5 m off)."""
    x = np.arange(10.0)
    rigid = mirror_ghosts(x, Wall("rigid", 9.5, "high"), 2.5)
    order = np.argsort(rigid.x[:, 0])
    np.testing.assert_array_equal(rigid.x[order, 0], [10.0, 11.0])
    np.testing.assert_array_equal(rigid.partner[order], [9, 8])
    np.testing.assert_array_equal(rigid.drho_sign, [1.0, 1.0])
    np.testing.assert_array_equal(rigid.u_sign[:, 0], [-1.0, -1.0])
    release = mirror_ghosts(x, Wall("release", 9.5, "high"), 2.5)
    np.testing.assert_array_equal(release.drho_sign, [-1.0, -1.0])
    np.testing.assert_array_equal(release.u_sign[:, 0], [1.0, 1.0])
    low = mirror_ghosts(x, Wall("rigid", -0.5, "low"), 2.5)
    np.testing.assert_array_equal(np.sort(low.x[:, 0]), [-2.0, -1.0])


def test_mirror_ghosts_in_2d_flip_the_right_velocity_components():
    """A wall y = 0 below the fluid: mirrors at -y; rigid flips u_y only, release flips u_x (and p)."""
    pts = np.array([[0.3, 0.2], [1.0, 0.7], [2.0, 3.0]])
    g = mirror_ghosts(pts, Wall("rigid", 0.0, "low", axis=1), 1.0)
    np.testing.assert_array_equal(g.partner, [0, 1])
    np.testing.assert_allclose(g.x, [[0.3, -0.2], [1.0, -0.7]])
    np.testing.assert_array_equal(g.u_sign, [[1.0, -1.0], [1.0, -1.0]])
    g = mirror_ghosts(pts, Wall("release", 0.0, "low", axis=1), 1.0)
    np.testing.assert_array_equal(g.u_sign, [[-1.0, 1.0], [-1.0, 1.0]])
    np.testing.assert_array_equal(g.drho_sign, [-1.0, -1.0])


def test_layer_profile_attenuates_by_its_strength():
    """σ = (m+1) S c0/d (ξ/d)^m: zero in front, ∫σ dξ / c0 = S across the layer, largest at the end."""
    d, s, m = 3.0, 4.0, 3.0
    x = np.linspace(-1.0, 10.0, 110001)
    sig = damping_rate(x, Layer(5.0, d, "high", Profile(m, s)), C0)
    assert np.all(sig[x < 5.0] == 0.0) and np.all(sig[x > 5.0 + d + 1e-9] == 0.0)
    xi = np.linspace(5.0, 5.0 + d, 30001)
    assert np.trapezoid(damping_rate(xi, Layer(5.0, d, "high", Profile(m, s)), C0), xi) / C0 == pytest.approx(s, rel=1e-6)
    assert sig.max() == pytest.approx((m + 1) * s * C0 / d, rel=1e-9)


def test_staged_profile_attenuates_by_the_sum_of_its_strengths():
    """A profile graded in stages adds its power laws: ∫σ dξ / c0 = Σ S_k, σ(d) = Σ (m_k+1) S_k c0/d."""
    d = 2.0
    prof = Profile(2.5, 2.0, terms=((9.3, 1.6), (30.0, 3.0)))
    xi = np.linspace(1.0, 1.0 + d, 200001)
    sig = damping_rate(xi, Layer(1.0, d, "high", prof), C0)
    assert np.trapezoid(sig, xi) / C0 == pytest.approx(2.0 + 1.6 + 3.0, rel=1e-6)
    assert sig[-1] == pytest.approx((3.5 * 2.0 + 10.3 * 1.6 + 31.0 * 3.0) * C0 / d, rel=1e-9)
    assert sig[0] == 0.0
    with pytest.raises(ConfigError, match="^strength:"):
        Profile(3.0, 4.0, terms=((2.0, -1.0),))


# -- walls against the image principle ----------------------------------------------


@pytest.mark.parametrize("end, r_exact", [("rigid", 1.0), ("release", -1.0)])
def test_wall_reflects_the_pulse_as_its_image(end, r_exact):
    """A pulse off a rigid / release end: R within 0.5 % of +1 / -1 (measured 0.9967 / -0.9979 at dx = 0.05 m),
    and the reflected field's error that of the free field folded about the wall (within 1 %)."""
    m = tube_reflection.run(dx=0.05, end=end).metrics
    assert abs(m["reflection_coefficient"] - r_exact) < 5e-3, m["reflection_coefficient"]
    assert m["error_ratio_to_free_field"] < 1.01, m["error_ratio_to_free_field"]


@pytest.mark.parametrize("end", ["rigid", "release"])
def test_linear_rates_make_the_wall_an_exact_image(end):
    """With linearised rates the mirrored set is exactly the image problem: the wall adds no error at all
    to the free field's (folded about the wall), whatever the resolution (here coarse: dx = 0.2 m)."""
    m = tube_reflection.run(dx=0.2, end=end, formulation="linear", length=50.0).metrics
    assert m["error_ratio_to_free_field"] == pytest.approx(1.0, abs=1e-9)
    assert np.sign(m["reflection_coefficient"]) == (1 if end == "rigid" else -1)


@pytest.mark.parametrize("end", ["rigid", "release"])
def test_harmonic_wave_off_a_wall(end):
    """A sinusoid driven by a transparent zone into a closed end: the standing wave of R = +-1 (to 0.5 %)."""
    m = tube_reflection.run(dx=0.1, end=end, signal="harmonic").metrics
    assert abs(m["reflection_coefficient"] - (1 if end == "rigid" else -1)) < 5e-3, m["reflection_coefficient"]
    assert abs(m["reflection_phase_rad"]) < 2e-2
    assert m["rms_error_rel"] < 3e-2


# -- energy ----------------------------------------------------------------------


@pytest.mark.parametrize("ends", ["rigid", "release"])
def test_closed_tube_conserves_energy_over_1000_periods(ends):
    """Mode 1 of a tube closed by two walls, no damping, 40 particles: for 1000 periods the energy stays in
    leapfrog's band [1 - e, 1] E0, e = (ω_h dt / 2)^2 (ω_h: the SPH mode's frequency), and never drifts."""
    n, dx, cfl = 40, 1.0, 1.0
    kernel, h_ratio = get_kernel("cubic"), 2.0
    length = n * dx
    k = math.pi / length
    omega_h = C0 * float(symbol(kernel, h_ratio, k * dx)) / dx  # the SPH derivative of e^{ikx} is i σ(k)
    dt = cfl * h_ratio * dx / C0
    steps = int(1000 * (2 * math.pi / omega_h) / dt) + 2
    run = closed_tube.run(n=n, dx=dx, cfl=cfl, n_steps=steps, initial="standing", mode=1, ends=ends,
                          formulation="linear", check_interval=50)
    assert run.diverged is None
    e = np.asarray(run.energy) / run.e0
    eps = (omega_h * dt / 2) ** 2
    assert e.max() <= 1.0 + 1e-9, e.max()
    assert e.min() >= 1.0 - eps * (1 + 1e-6), (e.min(), eps)
    assert e.min() < 1.0 - 0.5 * eps  # the band is reached: this is the bound, not a loose one


@pytest.mark.parametrize("structure", ["lattice", "csr", "band"])
def test_energy_leaves_through_absorbing_layers(structure):
    """A pulse between two damping layers splits and leaves: the energy falls monotonically (up to leapfrog's
    ripple) to below 1e-6 of the start, on every 1D structure."""
    dx, c0 = 0.1, C0
    d = 20.0
    parts = tube(-d, 40.0 + d, dx)
    sim = Simulation(parts, Medium(c0, 1.0), SolverConfig(dx=dx, check_interval=20, structure=structure),
                       layers=[Layer(0.0, d, "low"), Layer(40.0, d, "high")], absorber="damping")
    assert sim.structure.kind == structure
    x = sim.particles.x[:, 0]
    drho0, u0 = closed_tube.gaussian_pulse(x, 20.0, 1.0, 1.0, c0)
    energy = []
    sim.run(80.0 / c0, on_check=lambda done, total: energy.append(sim.energy(sim.dt)[0]),
            initial=(drho0, u0[:, None]))
    e0 = float(np.sum(sim.particles.volume * (c0**2 * drho0) ** 2 / (2 * c0**2)))
    e = np.asarray(energy) / e0
    assert e[-1] < 1e-6, e[-1]
    assert np.all(np.diff(e) <= 1e-3), np.diff(e).max()


# -- absorbing layer and transparent zones --------------------------------------------


def test_default_layer_reflects_less_than_1e3_at_20_points_per_wavelength():
    """Measured 2.9e-4 (1.5 wavelengths, order 3, strength 4): the goal is 1e-3."""
    m = absorbing_layer.run(dx=0.05).metrics
    assert m["reflection_coefficient"] < 1e-3, m["reflection_coefficient"]
    assert m["rms_error_rel"] < 1e-2


def test_transparent_zones_keep_the_long_run_exact():
    """Counter-propagating waves to t = 3 s (seven crossings): rms error no more than twice that at 0.3 s
    (measured 0.63x at dx = 0.25 m); driven zones refuse t = 3 s."""
    e03 = cp.run(dx=0.25, t_end=0.3).metrics["rms_error_rel"]
    e3 = cp.run(dx=0.25, t_end=3.0).metrics["rms_error_rel"]
    assert e3 <= 2.0 * e03, (e3, e03)
    with pytest.raises(ConfigError) as e:  # refused up front by run_scene (allow_long_run would force it)
        cp.run(dx=0.25, t_end=3.0, zones="driven")
    assert e.value.parameter == "t_end"


def test_one_way_with_an_absorbing_end_runs_past_the_front():
    """t = 1 s, the front long gone through x = 80 m: the whole domain is the incoming wave (rms 2.4e-3)."""
    m = one_way.run(dx=0.1, t_end=1.0, end="absorbing").metrics
    assert m["rms_error_rel"] < 5e-3 and m["max_error_rel"] < 1.5e-2
    with pytest.raises(ConfigError) as e:  # refused up front by run_scene (allow_long_run would force it)
        one_way.run(dx=0.1, t_end=0.3)
    assert e.value.parameter == "t_end"


# -- bad input --------------------------------------------------------------------


def test_wall_inside_a_source_zone_is_refused():
    parts = tube(-10.0, 40.0, 0.25)
    with pytest.raises(ConfigError) as e:
        Simulation(parts, Medium(), SolverConfig(dx=0.25), zones=[left_zone(-10.0, 0.0, 50.0, 50.0)],
                     walls=[Wall("rigid", -5.0, "low")])
    assert e.value.parameter == "wall position" and "source zone" in str(e.value)


# the command line's bad input (one_way --t-end past the open end, absorbing_layer --thickness
# thicker than the domain, tube_reflection --end soft, ...) is in tests/bad_input_cases.py's table


def test_tube_reflection_cli_writes_its_files(tmp_path):
    argv = ["--out", str(tmp_path), "--dx", "0.1", "--length", "50", "--end", "release", "--quiet"]
    assert cli.main(tube_reflection.NAME, "test", tube_reflection.add_arguments, tube_reflection.build, argv) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["reflection_coefficient"] < -0.9 and 0 < m["rms_error_rel"] < 0.2
    with np.load(tmp_path / "result.npz") as f:
        assert f["p"].shape == f["x"].shape
    assert (tmp_path / "tube_reflection.png").stat().st_size > 10_000
