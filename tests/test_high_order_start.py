"""Order 4's start (SolverConfig.start_correction, solver/stepper.Stepper.start): a moving initial state starts
on the scheme's own wave.

Leapfrog keeps u at half steps; the plain opening half-kick u^{1/2} = u^0 + dt/2 a^0 misses the (dt^2/8) ü term
of u(dt/2). On a mode of the scheme with X = sin(ω̃ dt/2) the exact discrete start is
u^{1/2} = sqrt(1 - X^2) u^0 + dt/2 a^0, so the plain one is X^2/2 u^0 off: a right-going wave sends X^2/4 of its
amplitude to the left and runs X^2/4 too large. The default start takes the series to X^4 (error X^6/16).
"""

import numpy as np
import pytest

from warp_acoustics.model.boundaries import Wall
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.model.geometry import Box, ParticleSet, box_lattice
from warp_acoustics.model.presets import solver_config
from warp_acoustics.solver.simulation import Simulation

C0, RHO0 = 340.0, 1.2
K = 2.0 * np.pi  # λ = 1 m


def _burst(s, centre=10.0):
    return np.exp(-0.5 * (s - centre) ** 2) * np.sin(K * s)


def _burst_run(start_correction, ppw=20):
    """The tone burst (λ = 1 m, σ = 1 m) moving right, 10 m across a periodic 30 m box at order 4's default CFL;
    returns (p, x, t, dt)."""
    dx = 1.0 / ppw
    ps = box_lattice(Box((0.0,), (30.0,), (True,)), dx)
    x = ps.x[:, 0]
    cfg = solver_config(dx=dx, h_ratio=1.2, order=4, formulation="linear", start_correction=start_correction)
    sim = Simulation(ps, Medium(C0, RHO0), cfg)
    p0 = _burst(x)
    snap = sim.run(10.0 / C0, initial=(p0 / C0**2, (p0 / (RHO0 * C0))[:, None]))
    return snap.p, x, snap.t, sim.dt


def test_a_right_going_burst_sends_no_wave_to_the_left():
    """The plain start's left-going wave is X^2/4 of the burst (X = sin(c0 k dt/2): the time-corrected scheme's
    ω̃ is c0 k), and the burst arrives X^2/4 too large; the default start leaves neither above 2e-4."""
    p, x, t, dt = _burst_run(True)
    ex = _burst(x - C0 * t)
    left = x < 7.0  # the left-going wave is centred at x = 0 (= 30 m) by then; the burst at 20 m
    assert np.abs(p[left]).max() < 2e-4
    assert abs(np.dot(p, ex) / np.dot(ex, ex) - 1.0) < 2e-4
    assert np.sqrt(np.mean((p - ex) ** 2) / np.mean(ex**2)) < 3e-3

    p, x, t, dt = _burst_run(False)
    quarter = np.sin(0.5 * C0 * K * dt) ** 2 / 4.0
    assert np.abs(p[left]).max() == pytest.approx(quarter, rel=0.1)
    assert np.dot(p, ex) / np.dot(ex, ex) - 1.0 == pytest.approx(quarter, rel=0.1)


def _harmonic(periods, start_correction, ppw=20):
    dx = 1.0 / ppw
    ps = box_lattice(Box((0.0,), (1.0,), (True,)), dx)
    x = ps.x[:, 0]
    cfg = solver_config(dx=dx, h_ratio=1.3, correction="kgc", formulation="linear", order=4,
                        start_correction=start_correction)
    sim = Simulation(ps, Medium(C0, RHO0), cfg)
    p0 = np.sin(K * x)
    snap = sim.run(periods / C0, initial=(p0 / C0**2, (p0 / (RHO0 * C0))[:, None]))
    return float(np.sqrt(np.mean((snap.p - np.sin(K * (x - C0 * snap.t))) ** 2) / 0.5))


def test_harmonic_wave_between_whole_periods():
    """After 10.25 periods (the left-going part of a wrong start a quarter period out of phase, not back in
    phase as after 10) the default start's error at 20 points per wavelength stays what it is after 10
    periods (below 1e-3 of the amplitude: the dispersion's); the plain start's is more than 20 times that."""
    whole, off = _harmonic(10.0, True), _harmonic(10.25, True)
    assert off < 1e-3 and off < 1.5 * whole, (whole, off)
    assert _harmonic(10.25, False) > 20.0 * off


def test_oblique_wave_in_2d_on_the_lattice_and_the_csr():
    """A plane wave along (1, 1) in a periodic 1 m square, 3.3 periods: the start's ∇(∇·u) term in 2D, on both
    structures (about 17 points per wavelength along the wave); the plain start is more than 10 times worse."""
    dx = 1.0 / 24
    ps = box_lattice(Box((0.0, 0.0), (1.0, 1.0), (True, True)), dx)
    k = K * np.array([1.0, 1.0])
    n = k / np.linalg.norm(k)
    omega = C0 * np.linalg.norm(k)

    def error(structure, start_correction):
        cfg = solver_config(dim=2, dx=dx, h_ratio=1.3, correction="kgc", formulation="linear", order=4,
                            structure=structure, start_correction=start_correction)
        sim = Simulation(ps, Medium(C0, RHO0), cfg)
        p0 = np.sin(ps.x @ k)
        snap = sim.run(3.3 * 2 * np.pi / omega, initial=(p0 / C0**2, (p0 / (RHO0 * C0))[:, None] * n[None, :]))
        return float(np.sqrt(np.mean((snap.p - np.sin(ps.x @ k - omega * snap.t)) ** 2) / 0.5))

    lattice, csr = error("lattice", True), error("csr", True)
    assert lattice < 1.5e-3 and csr == pytest.approx(lattice, rel=1e-6)
    assert error("lattice", False) > 10.0 * lattice


def _cells(lo, count, dx, periodic):
    x = lo + (np.arange(count) + 0.5) * dx
    return ParticleSet(x[:, None], np.full(count, dx), Box((lo,), (lo + count * dx,), (periodic,)), (count, 1, 1), dx)


def test_closed_room_is_the_periodic_box_of_its_images():
    """A moving burst in a 1D rigid room (walls half-way between particles): the room at order 4 is, to round-off,
    the periodic box of twice its size holding the burst and its mirror image (p even, u odd) — the start's
    extra rates take the walls' ghosts."""
    dx, n = 0.05, 40
    cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=1.4, correction="kgc", formulation="linear", order=4)
    room = _cells(0.0, n, dx, False)
    box = _cells(-n * dx, 2 * n, dx, True)
    shape = lambda s: np.exp(-0.5 * ((s - 0.8) / 0.2) ** 2) * np.cos(2 * K * s)  # noqa: E731
    xr, xb = room.x[:, 0], box.x[:, 0]
    p_room, p_box = shape(xr), shape(np.abs(xb))
    u_room, u_box = p_room / (RHO0 * C0), np.sign(xb) * p_box / (RHO0 * C0)
    walls = [Wall("rigid", 0.0, "low", 0), Wall("rigid", n * dx, "high", 0)]
    a = Simulation(room, Medium(C0, RHO0), cfg, walls=walls).run(0.002, initial=(p_room / C0**2, u_room[:, None]))
    b = Simulation(box, Medium(C0, RHO0), cfg).run(0.002, initial=(p_box / C0**2, u_box[:, None]))
    order = np.argsort(a.x[:, 0])
    np.testing.assert_allclose(a.p[order], b.p[n:], rtol=0, atol=1e-11)
    np.testing.assert_allclose(a.u[order, 0], b.u[n:, 0], rtol=0, atol=1e-11 / (RHO0 * C0))


def test_u_at_t0_is_u0_and_a_start_at_rest_is_unchanged():
    """After the start, u at δρ's time level is u^0 and p is c0^2 δρ^0; a start at rest gives the same bits with
    either setting, and order 2 reads the setting not (a moving start, the same bits)."""
    dx = 0.05
    ps = box_lattice(Box((0.0,), (10.0,), (True,)), dx)
    x = ps.x[:, 0]
    drho0 = 1e-3 * np.exp(-0.5 * ((x - 5.0) / 0.5) ** 2)
    u0 = (C0 / RHO0 * drho0)[:, None]
    sim = Simulation(ps, Medium(C0, RHO0), solver_config(dx=dx, order=4, formulation="linear"))
    dt = sim.schedule(0.01)[0]
    sim.start(dt, (drho0, u0))
    snap = sim.snapshot(dt)
    np.testing.assert_allclose(snap.u, u0, rtol=0, atol=1e-15 * np.abs(u0).max())
    np.testing.assert_array_equal(snap.p, C0**2 * drho0)

    def final(order, start_correction, u):
        cfg = solver_config(dx=dx, order=order, formulation="linear", start_correction=start_correction)
        return Simulation(ps, Medium(C0, RHO0), cfg).run(0.005, initial=(drho0, u)).p

    rest = np.zeros_like(u0)
    np.testing.assert_array_equal(final(4, True, rest), final(4, False, rest))
    np.testing.assert_array_equal(final(2, True, u0), final(2, False, u0))
    assert not np.array_equal(final(4, True, u0), final(4, False, u0))


def test_a_burst_on_an_interface_starts_as_the_image_solution():
    """A right-going burst centred on the plane between two media of one sound speed (Z2/Z1 = 10), started as the
    image solution (side 1: P + R P∘M, u = U - R U∘M; side 2: T P, u = T (ρ1/ρ2) U): the two-media run stays, to
    round-off, the image solution of the one-medium run from (P, U) — the start's extra rates take the
    interface's image correction (physics/high_order_interface.py)."""
    from warp_acoustics.physics.interface import coefficients

    dx, rho2 = 1.0 / 20, 10.0 * RHO0
    ps = box_lattice(Box((-11.0,), (11.0,), (True,)), dx)
    x = ps.x[:, 0]
    ix = np.rint((x - x.min()) / dx).astype(int)
    mirror = 2 * int(np.rint(-x.min() / dx)) + 1 - ix  # the particle mirrored about the plane x = dx/2
    assert np.all(np.diff(x) > 0)
    r, t = coefficients(RHO0 * C0, rho2 * C0)
    p_h = np.exp(-0.5 * ((x - 0.5 * dx) / 0.6) ** 2) * np.sin(K * x)
    u_h = p_h / (RHO0 * C0)
    side1, valid = x < 0.5 * dx, (mirror >= 0) & (mirror < x.size)
    m = np.where(valid, mirror, 0)
    p2 = np.where(side1, p_h + r * np.where(valid, p_h[m], 0.0), t * p_h)
    u2 = np.where(side1, u_h - r * np.where(valid, u_h[m], 0.0), t * (RHO0 / rho2) * u_h)
    cfg = solver_config(dx=dx, h_ratio=1.3, order=4, formulation="linear")
    regions = [(Medium(C0, rho2), lambda q: (q[:, 0] > 0.5 * dx) & (q[:, 0] < 10.0))]
    two = Simulation(ps, Medium(C0, RHO0), cfg, regions=regions).run(3.0 / C0, initial=(p2 / C0**2, u2[:, None])).p
    hom = Simulation(ps, Medium(C0, RHO0), cfg).run(3.0 / C0, initial=(p_h / C0**2, u_h[:, None])).p
    left, right = side1 & (x > -9.0) & valid, ~side1 & (x < 10.0)
    err_left = np.abs(two[left] - (hom[left] + r * hom[m[left]])).max()
    err_right = np.abs(two[right] - t * hom[right]).max()
    assert err_left < 1e-9 and err_right < 1e-9, (err_left, err_right)
