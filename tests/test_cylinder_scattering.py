"""scenarios/cylinder_scattering.py: a coarse, short run's scattered field on the ring r = 1.5 a against the exact
series (physics/scattering.py, evaluated here where each probe's particle is), the driven ghosts' rule on the device
(model/incidence.py, solver/ghost_walls.py) against its NumPy statement at the time levels of the leapfrog, and bad
input refused in one line."""

import json

import numpy as np
import pytest

from scenarios import cylinder_scattering as cs
from warp_acoustics.model import incidence
from warp_acoustics.model.config import SolverConfig
from warp_acoustics.physics import scattering
from warp_acoustics.scenes import field_scene

COARSE = ["--radius", "0.1", "--ka", "2", "--ppw", "15", "--periods", "7", "--ramp", "1", "--fit", "2", "--layer", "1"]


def test_a_coarse_run_scatters_the_exact_field_on_the_ring(tmp_path):
    rc = cs.main(COARSE + ["--out", str(tmp_path), "--quiet", "--no-figures"])
    assert rc == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    ring = m["ring"]
    r, th = np.asarray(ring["r"]), np.asarray(ring["theta"])
    dx = 2 * np.pi * 0.1 / 2.0 / 15
    assert np.all(np.abs(r - 0.15) <= dx / np.sqrt(2) + 1e-12)                     # the particles nearest the ring
    measured = np.asarray(ring["measured_re"]) + 1j * np.asarray(ring["measured_im"])
    exact = scattering.rigid_cylinder_scattered(r, th, 2.0, 0.1, 1.0)
    err = np.sqrt(np.mean(np.abs(measured - exact) ** 2))
    assert m["rms_error_rel"] == pytest.approx(err, rel=1e-9)
    # 15 points per wavelength: a correct scheme lands near 0.07 (of a scattered field of rms 0.56 p0); a
    # pressure-release cylinder, a drive of the wrong sign or one half a step off in time do not
    assert err < 0.1
    assert m["steady_drift_rel"] < 0.01                                           # the field is steady
    assert m["field_rms_error_rel"] < 0.1


def test_the_driven_ghosts_hold_the_ghost_of_the_total_field_minus_the_incident_wave():
    config = SolverConfig(dx=cs.wavelength(0.1, 2.0) / 15, precision="float64", device="cpu",
                          **cs.METHOD_DEFAULTS)
    sc = cs.scene(config, radius=0.1, ka=2.0, ppw=15, periods=7, ramp=1, fit=2, layer=1)
    wall = sc.walls[0]
    sim = field_scene.build(sc, config)
    period = 1.0 / sc.params["frequency_hz"]
    steps = 23
    dt, _ = sim.time_step(period)                     # one period's dt, stepped 23 times (into the ramp and past it)
    sim.schedule(period)
    sim.start(dt)
    for _ in range(steps):
        sim.step(dt)
    n = sim.particles.n
    drho = sim.state.current_drho.numpy()
    u = sim.state.u.numpy().reshape(-1, 2)
    a = wall.matrix(n)
    b_rho, _, _ = incidence.drive_values(wall.drive, steps * dt)               # δρ at step n
    _, b_u, _ = incidence.drive_values(wall.drive, (steps + 0.5) * dt)         # u at step n + 1/2
    assert np.abs(b_rho).max() > 0.1 * np.abs(wall.drive.drho).max()
    np.testing.assert_allclose(drho[n:], wall.drho_sign * (a @ drho[:n]) + b_rho, rtol=0,
                               atol=1e-12 * np.abs(drho[n:]).max())
    np.testing.assert_allclose(u[n:], np.einsum("gab,gb->ga", wall.u_map, a @ u[:n]) + b_u, rtol=0,
                               atol=1e-12 * np.abs(u[n:]).max())


def test_the_drive_is_the_total_fields_ghost_rule_applied_to_the_incident_wave():
    config = SolverConfig(dx=cs.wavelength(0.1, 2.0) / 15, device="cpu", **cs.METHOD_DEFAULTS)
    sc = cs.scene(config, radius=0.1, ka=2.0, ppw=15, periods=7, ramp=1, fit=2, layer=1)
    wall, x = sc.walls[0], sc.particles.x
    wave = incidence.PlaneWave(1.0, sc.params["frequency_hz"], 340.0, 1.2)
    # on the rigid wall the ghost of a field even across the surface: B^ρ_g ≈ δρ_i(mirror) - δρ_i(x_g), and the
    # total field's ghost (scattered ghost + incident there) is the mirror image of the total field
    a = wall.matrix(x.shape[0])
    rho_i = wave.density(x)
    total_ghost = wall.drho_sign * (a @ rho_i.real + 1j * (a @ rho_i.imag))
    np.testing.assert_allclose(wall.drive.drho + wave.density(wall.x), total_ghost, rtol=0, atol=1e-15)
    mirror = wave.density(wall.mirror)
    # first-order MLS at the mirror point: exact for a linear field, smoothed by about (k h)^2 / 5 for a wave (5 %
    # at 15 points per wavelength); a ghost read at its own position instead would be out by k 2 sd_g, up to 100 %
    assert np.abs(total_ghost - mirror).max() < 0.08 * np.abs(mirror).max()


@pytest.mark.parametrize("argv, flag", [
    (["--ka", "0"], "--ka"),
    (["--ka", "-2"], "--ka"),
    (["--radius", "0.1", "--ka", "2", "--dx", "0.05"], "--radius"),     # the support 2.6 dx exceeds a
    (["--margin", "0.1"], "--margin"),                                   # the box too small
    (["--periods", "4"], "--periods"),
])
def test_bad_input_is_refused_in_one_line(tmp_path, capsys, argv, flag):
    rc = cs.main(argv + ["--out", str(tmp_path / "o"), "--quiet", "--no-figures"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and flag in err[0], err
    assert not (tmp_path / "o" / "metrics.json").exists()
