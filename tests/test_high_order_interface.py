"""Order 4 across an interface (physics/high_order_interface.py): R and T against the exact coefficients.

With one sound speed the solution of two media meeting at a plane is, by the method of images, the incident
field plus R times its mirror image on side 1 and T times it on side 2, R = (Z2 - Z1)/(Z2 + Z1),
T = 2 Z2/(Z1 + Z2): the image correction makes the discrete interface exactly that, so R and T measured
against the scheme's own incident wave (scenarios.interface's "vs scheme" fits, and a 2D oblique wave here)
are the exact coefficients to round-off, where order 2 and order 4 without the correction miss them by
1e-4 to 1e-2 at 20 points per wavelength. One medium: nothing is added (the one-medium run is unchanged).
"""

import numpy as np
import pytest

from scenarios import interface as interface_scene
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.model.presets import solver_config
from warp_acoustics.physics.interface import coefficients
from warp_acoustics.solver import high_order_interface as image_correction
from warp_acoustics.solver.simulation import Simulation

C0, RHO1 = 343.0, 1.2
#: |R - R_exact|, |T - T_exact| against the scheme's incident wave that order 4 meets (round-off and the
#: initial packet's truncation: about 1e-9) and order 2 (1.7e-3) and order 4 without the correction
#: (2e-4 / 9e-5 at Z2/Z1 = 0.1) break, at 20 points per wavelength
TOL_VS_SCHEME = 1e-5


def _scene(z, order, **kw):
    return interface_scene.run(rho2=RHO1 * z, ppw=20, order=order, progress=False, **kw).metrics


@pytest.mark.parametrize("z", [0.1, 10.0])
def test_order4_gives_the_exact_r_and_t_where_order2_misses_them(z):
    r_exact, t_exact = coefficients(RHO1 * C0, RHO1 * z * C0)
    m4 = _scene(z, 4)
    assert m4["config"]["order"] == 4
    assert m4["R_exact"] == pytest.approx(r_exact, abs=1e-15) and m4["T_exact"] == pytest.approx(t_exact, abs=1e-15)
    assert m4["R_error_vs_scheme"] < TOL_VS_SCHEME, m4["R_error_vs_scheme"]
    assert m4["T_error_vs_scheme"] < TOL_VS_SCHEME, m4["T_error_vs_scheme"]
    assert m4["max_error_near_interface_vs_scheme_rel"] < 1e-6
    m2 = _scene(z, 2)
    assert m2["R_error_vs_scheme"] > 10 * TOL_VS_SCHEME  # the tolerance tells the orders apart
    # against the exact coefficients too: issue 26's goal, 1e-3 at 20 points per wavelength (the plain
    # half-kick start left 3.3e-2 / 4.5e-2 here: docs/high_order.md, "The start")
    assert m4["R_error"] < 1e-3 and m4["T_error"] < 1e-3, (m4["R_error"], m4["T_error"])


def test_without_the_image_correction_order4_misses_the_tolerance():
    image_correction.ENABLED = False
    try:
        m = _scene(0.1, 4)
    finally:
        image_correction.ENABLED = True
    assert max(m["R_error_vs_scheme"], m["T_error_vs_scheme"]) > 5 * TOL_VS_SCHEME


def _oblique(structure, rho2, correction=True):
    """2D: a tone burst at 30 degrees (y periodic over one trace wavelength) from medium 1 onto the plane x = dx/2,
    medium 2 (rho2, same c) up to x = 10 m; after it has half crossed: (p of the two media, p of medium 1
    everywhere, x, the mirror particle of each about the plane (-1 where none))."""
    dx, lam, theta = 1.0 / 16, 1.0, np.radians(30.0)
    ny = int(round(lam / np.sin(theta) / dx))
    ps = box_lattice(Box((-11.0, 0.0), (11.0, ny * dx), (True, True)), dx)
    x, y = ps.x[:, 0], ps.x[:, 1]
    kx, ky = 2 * np.pi * np.cos(theta) / lam, 2 * np.pi / (ny * dx)
    xs = -4.0  # the packet's tail at the plane: 2e-10
    p0 = np.exp(-0.5 * ((x - xs) / 0.6) ** 2) * np.sin(kx * (x - xs) + ky * y)
    u0 = np.stack([np.cos(theta) * p0, np.sin(theta) * p0], axis=1) / (RHO1 * C0)
    cfg = SolverConfig(dx=dx, h_ratio=1.3, order=4, structure=structure, formulation="linear")
    out = []
    image_correction.ENABLED = correction
    try:
        for regions in ([(Medium(C0, rho2), lambda q: (q[:, 0] > 0.5 * dx) & (q[:, 0] < 10.0))], []):
            sim = Simulation(ps, Medium(C0, RHO1), cfg, regions=regions)
            out.append(sim.run(5.0 / C0, initial=(p0 / C0**2, u0)).p)
    finally:
        image_correction.ENABLED = True
    ix = np.rint((x - x.min()) / dx).astype(int)
    iy = np.rint(y / dx).astype(int)
    nx = ix.max() + 1
    col = 2 * int(np.rint(-x.min() / dx)) + 1 - ix  # the column mirrored about the plane
    mirror = np.where((col >= 0) & (col < nx), col + nx * iy, -1)
    return out[0], out[1], x, mirror


@pytest.mark.parametrize("structure", ["lattice", "csr"])
def test_oblique_incidence_in_2d_is_the_image_solution(structure):
    rho2 = 12.0
    r, t = coefficients(RHO1 * C0, rho2 * C0)
    p, hom, x, mirror = _oblique(structure, rho2)
    left = (x <= 0.0) & (x > -9.0) & (mirror >= 0)  # away from the second interface (x = 10 = -12)
    right = (x > 0.0) & (x < 10.0)
    scale = np.abs(hom).max()
    assert scale > 0.5
    err_left = np.abs(p[left] - (hom[left] + r * hom[mirror[left]])).max() / scale
    err_right = np.abs(p[right] - t * hom[right]).max() / scale
    assert err_left < 1e-8 and err_right < 1e-8, (err_left, err_right)


def test_oblique_incidence_without_the_correction_is_not_the_image_solution():
    rho2 = 12.0
    r, t = coefficients(RHO1 * C0, rho2 * C0)
    p, hom, x, mirror = _oblique("csr", rho2, correction=False)
    right = (x > 0.0) & (x < 10.0)
    assert np.abs(p[right] - t * hom[right]).max() / np.abs(hom).max() > 1e-4


def test_noise_across_a_jump_stays_bounded_at_the_default_cfl():
    """Random δρ and u across two jumps of Z2/Z1 = 10 at order 4's default CFL (0.98 of its lattice limit): the
    energy stays within a bounded factor of the start and does not grow from 1000 to 6000 steps (the guard's
    energy, from u at δρ's time level, swings on grid-scale noise near the limit, with one medium too:
    docs/high_order.md, "Interfaces")."""
    dx = 0.05
    ps = box_lattice(Box((0.0,), (8.0,), (True,)), dx)
    cfg = solver_config(dx=dx, h_ratio=1.2, order=4, formulation="linear", energy_growth_limit=1e6)
    assert cfg.cfl > 1.6
    rng = np.random.default_rng(3)
    p0 = rng.standard_normal(ps.n)
    u0 = rng.standard_normal((ps.n, 1)) / (RHO1 * C0)
    energy = []
    for steps in (1000, 6000):
        sim = Simulation(ps, Medium(C0, RHO1), cfg, regions=[(Medium(C0, 12.0), lambda q: (q[:, 0] > 2.01)
                                                             & (q[:, 0] < 6.01))])
        sim.run(steps * cfg.cfl * sim.h / C0, initial=(p0 / C0**2, u0))
        e, bad = sim.energy(sim.dt)
        assert bad == 0 and sim.stepper.image is not None
        energy.append(e / sim.initial_energy)
    assert energy[0] < 8.0 and energy[1] < 8.0 and energy[1] < 2.0 * energy[0], energy


def test_one_medium_adds_nothing():
    """One medium (or regions of the same medium): no image pairs; the one-medium order-4 run is unchanged."""
    dx = 0.05
    ps = box_lattice(Box((0.0,), (4.0,), (True,)), dx)
    cfg = SolverConfig(dx=dx, h_ratio=1.3, order=4)
    x = ps.x[:, 0]
    p0 = np.exp(-0.5 * ((x - 2.0) / 0.3) ** 2)
    init = (p0 / C0**2, (p0 / (RHO1 * C0))[:, None])
    runs = []
    for enabled in (True, False):
        image_correction.ENABLED = enabled
        try:
            sim = Simulation(ps, Medium(C0, RHO1), cfg)
            runs.append(sim.run(0.004, initial=init).p)
        finally:
            image_correction.ENABLED = True
        assert sim.stepper.image is None
    assert np.array_equal(runs[0], runs[1])
    same = Simulation(ps, Medium(C0, RHO1), SolverConfig(dx=dx, h_ratio=1.3, order=4, formulation="linear"),
                      regions=[(Medium(C0, RHO1), lambda q: q[:, 0] > 2.01)])
    assert same.stepper.image is None
    one = Simulation(ps, Medium(C0, RHO1), SolverConfig(dx=dx, h_ratio=1.3, order=4, formulation="linear"))
    a, b = same.run(0.004, initial=init).p, one.run(0.004, initial=init).p
    assert np.abs(a - b).max() < 1e-12 * np.abs(b).max()


def test_what_order4_across_an_interface_refuses():
    dx = 0.05
    ps = box_lattice(Box((0.0,), (4.0,), (True,)), dx)
    cfg = SolverConfig(dx=dx, h_ratio=1.3, order=4, formulation="linear")
    inside = lambda q: q[:, 0] > 2.01  # noqa: E731
    with pytest.raises(ConfigError, match="order.*one sound speed"):
        Simulation(ps, Medium(C0, RHO1), cfg, regions=[(Medium(1480.0, 1000.0), inside)])
    with pytest.raises(ConfigError, match="order.*riemann"):
        Simulation(ps, Medium(C0, RHO1), cfg, regions=[(Medium(C0, 12.0), inside)], interface_form="colagrossi")
    with pytest.raises(ConfigError, match="order.*linear"):
        Simulation(ps, Medium(C0, RHO1), SolverConfig(dx=dx, h_ratio=1.3, order=4, formulation="paper"),
                   regions=[(Medium(C0, 12.0), inside)])
    with pytest.raises(ConfigError, match="order.*two"):  # two interfaces within a support
        Simulation(ps, Medium(C0, RHO1), cfg, regions=[(Medium(C0, 12.0), lambda q: np.abs(q[:, 0] - 2.0) < 0.03)])
    sq = box_lattice(Box((0.0, 0.0), (2.0, 2.0), (True, True)), 0.1)
    disc = lambda q: np.hypot(q[:, 0] - 1.0, q[:, 1] - 1.0) < 0.5  # noqa: E731
    with pytest.raises(ConfigError, match="order.*plane"):
        Simulation(sq, Medium(C0, RHO1), SolverConfig(dx=0.1, h_ratio=1.3, order=4, formulation="linear"),
                   regions=[(Medium(C0, 12.0), disc)])
    # order 2 takes them all as before
    Simulation(ps, Medium(C0, RHO1), SolverConfig(dx=dx, h_ratio=1.3), regions=[(Medium(1480.0, 1000.0), inside)])
