"""Two media: R and T at normal incidence against the exact ones, Snell's law and total reflection in 2D.

Exact values come from physics: R = (Z2 - Z1)/(Z2 + Z1), T = 2 Z2/(Z1 + Z2) from
continuity of p and u at the plane (warp_acoustics/physics/interface.py); sin θ2 / sin θ1
= c2/c1 from the trace wavenumber. The tolerances are set from the measured
errors of the riemann form (docs/interface.md) with a margin, and are broken by
a form that keeps the wrong continuity (the test that checks the colagrossi and
hu_adams forms exceed them).
"""

import contextlib
import io
import math

import numpy as np
import pytest

from scenarios import interface as iface
from scenarios import refraction
from warp_acoustics import cli
from warp_acoustics.scenes import field_scene
from warp_acoustics.physics import interface as exact
from warp_acoustics.errors import ConfigError, SimulationDiverged
from warp_acoustics.model.geometry import Box, box_lattice, cube
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation


def test_exact_coefficients_and_the_exact_field_keep_p_and_u_continuous():
    r, t = exact.coefficients(1.2 * 343.0, 4.8 * 343.0)
    assert r == pytest.approx(0.6) and t == pytest.approx(1.6)
    # p and u on both sides of the plane at a time the packet straddles it
    args = ("harmonic", -5.0, 1.0, 1.0, 1.0, 0.0, 1.2, 343.0, 1000.0, 1480.0)
    x = np.array([-1e-9, 1e-9])
    for t_ in (4.0 / 343.0, 5.0 / 343.0, 5.3 / 343.0):
        p, u = exact.exact_1d(x, t_, *args)
        assert p[0] == pytest.approx(p[1], abs=1e-6) and u[0] == pytest.approx(u[1], abs=1e-9)
    from warp_acoustics.physics import analytic
    from scenarios import refraction

    assert analytic.snell_angle(math.radians(30.0), 343.0, 514.5) == pytest.approx(math.asin(0.75))
    assert refraction.oblique_coefficients(30.0, 1.2, 343.0, 1.2, 514.5)[0] == pytest.approx(
        math.degrees(math.asin(0.75)))
    assert math.isnan(refraction.oblique_coefficients(45.0, 1.2, 343.0, 1.2, 514.5)[0])


@pytest.mark.parametrize("ratio", [4.0, 0.1])
def test_riemann_form_gives_the_exact_r_and_t(ratio):
    # 40 points per wavelength; "vs scheme": against the scheme's own incident wave (no propagation error)
    m = iface.run(rho2=1.2 * ratio).metrics
    assert m["R_error_vs_scheme"] <= 1e-3 and m["T_error_vs_scheme"] <= 1e-3
    assert m["R_error"] <= 1e-2 and m["T_error"] <= 1e-2
    assert m["max_error_near_interface_vs_scheme_rel"] <= 5e-2


@pytest.mark.parametrize("form", ["colagrossi", "hu_adams"])
def test_forms_with_the_wrong_interface_weights_break_the_tolerance(form):
    m = iface.run(rho2=4.8, interface_form=form).metrics
    assert max(m["R_error_vs_scheme"], m["T_error_vs_scheme"]) > 1e-3


def test_the_papers_form_with_local_densities_diverges_at_a_density_jump():
    with pytest.raises(SimulationDiverged):
        iface.run(rho2=4.8, interface_form="paper", ppw=20)


def test_air_into_water():
    m = iface.run(rho2=1000.0, c2=1480.0).metrics
    assert m["R_error"] <= 1e-2 and m["T_error"] <= 1e-2
    assert m["R_error_vs_scheme"] <= 1e-3


def test_riemann_form_conserves_the_acoustic_energy_across_the_jump():
    sc = iface.scene(0.05, rho2=120.0, h_ratio=1.2)
    cfg = SolverConfig(dx=0.05, h_ratio=1.2, cfl=1.0, correction="none", formulation="linear")
    sim = field_scene.build(sc, cfg)
    p0, u0 = sc.initial(sim.particles.x)
    sim.run(sc.t_end, initial=(p0 / sim.c0_i**2, u0))
    e_end, _ = sim.energy(sim.dt)
    vol = sim.particles.volume
    e_start = np.sum(vol * (0.5 * sim.rho0_i * u0[:, 0] ** 2 + p0**2 / (2.0 * sim.rho0_i * sim.c0_i**2)))
    assert e_end == pytest.approx(e_start, rel=1e-3)


@pytest.mark.parametrize("structure", ["lattice", "csr"])
def test_several_media_of_one_medium_equal_the_single_medium_run(structure):
    ps = box_lattice(cube(2, 2.0, periodic=True), 0.1)
    r = np.linalg.norm(ps.x, axis=1)
    p0 = np.exp(-(r / 0.3) ** 2)
    med = Medium(340.0, 1.2)
    cfg = SolverConfig(dx=0.1, h_ratio=1.3, cfl=1.0, formulation="linear", structure=structure)
    one = Simulation(ps, med, cfg).run(2e-3, initial=(p0 / 340.0**2, np.zeros((ps.n, 2))))
    for form in ("paper", "colagrossi", "hu_adams", "riemann"):
        sim = Simulation(ps, med, cfg, regions=[(med, lambda x: x[:, 0] > 0.0)],
                           interface_form=form)
        two = sim.run(2e-3, initial=(p0 / 340.0**2, np.zeros((ps.n, 2))))
        np.testing.assert_allclose(two.p, one.p, rtol=0, atol=1e-12)
        np.testing.assert_allclose(two.u, one.u, rtol=0, atol=1e-14)


def test_refraction_follows_snells_law():
    m = refraction.run(ppw=24).metrics
    assert abs(m["theta2_measured_deg"] - m["theta2_snell_deg"]) <= 0.5
    assert m["transmitted_energy_fraction"] > 0.8


def test_total_internal_reflection_past_the_critical_angle():
    # exact: nothing transmitted; the scheme leaks 1.8 % at 16 points per wavelength (0.4 % at 32), against
    # 87 % transmitted below the critical angle
    m = refraction.run(ppw=16, theta1=60.0).metrics
    assert m["total_internal_reflection_expected"]
    assert m["transmitted_energy_fraction_beyond_1_wavelength"] < 0.03
    assert m["reflected_energy_fraction"] > 0.97


def _cli(module, argv):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cli.main(module.NAME, "", module.add_arguments, module.build,
                        argv=argv + ["--no-figures", "--out", "/nonexistent/never"],
                        kind="field", method_defaults=module.method_defaults)
    return code, err.getvalue().strip().splitlines()


@pytest.mark.parametrize("argv, parameter", [
    (["--rho2", "0"], "--rho2"), (["--rho1", "-1.2"], "--rho1"), (["--c2", "nan"], "--c2"), (["--c1", "inf"], "--c1"),
    (["--x-source", "-2"], "--x-interface (x_interface)"),         # inside the source zone
    (["--domain", "1,40"], "--x-interface (x_interface)"),         # the interface outside the domain
    (["--domain=-8,8"], "--domain"),                                  # too short for the run
    (["--interface-form", "mean"], "--interface-form (interface_form)"),
])
def test_bad_interface_input_is_one_line_naming_the_parameter(argv, parameter):
    code, lines = _cli(iface, argv)
    assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {parameter}:")


def test_bad_refraction_input_is_one_line_naming_the_parameter():
    for argv, parameter in ((["--theta1", "90"], "--theta1"), (["--c2", "0"], "--c2")):
        code, lines = _cli(refraction, argv)
        assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {parameter}:")


def test_solver_refuses_bad_regions():
    ps = box_lattice(Box((0.0,), (2.0,), (False,)), 0.05)
    cfg = SolverConfig(dx=0.05)
    with pytest.raises(ConfigError, match="^rho0"):
        Simulation(ps, Medium(340.0, 1.0), cfg, regions=[(Medium(340.0, 0.0), lambda x: x[:, 0] > 1.0)])
    with pytest.raises(ConfigError, match="^interface_form"):
        Simulation(ps, Medium(340.0, 1.0), cfg, regions=[(Medium(340.0, 2.0), lambda x: x[:, 0] > 1.0)],
                     interface_form="mean")
    with pytest.raises(ConfigError, match="^regions"):
        Simulation(ps, Medium(340.0, 1.0), cfg, regions=[(Medium(340.0, 2.0), lambda x: x[:5, 0] > 1.0)])


def _point_source_field(x, t, src, weights, xs_particles, vol, x_i, rho1, c1, rho2, c2):
    """Exact 1D field of the injected distribution of a source in medium 2 (x > x_I), with the interface:
    direct + R21 x reflected on the right, T21 x transmitted on the left; p = rho c Q(t - r/c) / 2 per point."""
    z1, z2 = rho1 * c1, rho2 * c2
    r21, t21 = (z1 - z2) / (z1 + z2), 2.0 * z1 / (z1 + z2)
    p = np.zeros_like(x)
    right = x > x_i
    idx, w = weights
    for k, wk in zip(idx, w):
        xk, a = xs_particles[k], vol[k] * wk
        assert xk > x_i
        q = lambda tau: a * src.q(tau)  # noqa: E731
        d = xk - x_i
        p[right] += 0.5 * z2 * (q(t - np.abs(x[right] - xk) / c2) + r21 * q(t - (d + x[right] - x_i) / c2))
        p[~right] += 0.5 * z2 * t21 * q(t - d / c2 - (x_i - x[~right]) / c1)
    return p


def test_a_point_source_in_the_second_medium_against_the_exact_field():
    from warp_acoustics.model.point_sources import PointSource

    dx, x_i = 0.05, 0.025
    ps = box_lattice(Box((-12.0,), (20.0,), (False,)), dx)
    m1, m2 = Medium(343.0, 1.2), Medium(514.5, 4.8)
    src = PointSource((3.0,), 1e-3, "ricker", 100.0, delay=0.012)
    cfg = SolverConfig(dx=dx, h_ratio=1.2, correction="kgc", formulation="linear", cfl=1.0)
    sim = Simulation(ps, m1, cfg, sources=[src], regions=[(m2, lambda x: x[:, 0] > x_i)])
    snap = sim.run(0.03)
    x = ps.x[:, 0]
    exact = _point_source_field(x, snap.t, src, sim.source_weights()[0], x, ps.volume, x_i, 1.2, 343.0, 4.8, 514.5)
    peak = np.abs(exact).max()
    far = np.abs(x - 3.0) > 0.5  # outside the source's core
    assert np.abs(exact[x < -2.0]).max() > 0.1 * peak  # the transmitted wave is in the domain
    rms = np.sqrt(np.mean((snap.p - exact)[far] ** 2)) / peak
    assert rms < 1e-2, rms  # measured 5.8e-3: the Ricker's upper band at about 23 points per wavelength


def test_refraction_measures_against_the_incident_packet_it_starts_from():
    # the start is the scene's initial field: its k_y mode carries the incident angle, and the scheme (linear,
    # lossless) ends with the energy it started with
    m = refraction.run(ppw=16).metrics
    assert abs(m["theta1_measured_deg"] - m["theta1_deg"]) < 0.1
    assert abs(m["energy_ratio_end_over_start"] - 1.0) < 1e-3
