"""Walls, absorbing layers and probes of the d-dimensional solver with several media, against physics.

A plane wave at normal incidence in a 2D duct (periodic across) meets the plane
x = X_I between medium 1 (Z1 = ρ1 c1) and medium 2 (Z2 = ρ2 c2), and then a wall
at x = L in medium 2. Continuity of p and u at the interface gives, in pressure,
R = (Z2 - Z1)/(Z2 + Z1), T = 2 Z2/(Z1 + Z2) from side 1 and r21 = -R,
t21 = 2 Z1/(Z1 + Z2) from side 2; the wall reflects with Rw = +1 (rigid, u = 0)
or -1 (pressure release, p = 0). With the incident signal s(t) at the interface
(s(t) = f(X_I - c1 t) for an incident field f(x - c1 t)), ξ = x - X_I,
D = L - X_I and τ2 = D / c2 the exact layered field is the sum over the bounces

    ξ < 0:      s(t - ξ/c1) + R s(t + ξ/c1) + Σ_k t21 T Rw (Rw r21)^k s(t + ξ/c1 - 2 (k + 1) τ2)
    0 < ξ < D:  Σ_k T (Rw r21)^k [s(t - ξ/c2 - 2 k τ2) + Rw s(t - (2 D - ξ)/c2 - 2 k τ2)]

(:func:`layered`). With an absorbing layer in place of the wall the field is that
of Rw = 0, and what comes back from the layer is its reflection. The tolerances
are the measured errors of the riemann form (kgc, linear rates, h = 1.2 dx, the
interface scene's method) with a margin; a ghost with the wrong medium or a
probe reading p with the wrong medium's c0 breaks them by a large factor.
"""

import math

import numpy as np
import pytest

from warp_acoustics.solver import boundary_kernels as bnd
from warp_acoustics.model.boundaries import Layer, Profile, Wall
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.geometry import Box, ParticleSet, box_lattice
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation

DX = 0.05
M1, M2 = Medium(343.0, 1.2), Medium(514.5, 2.4)   # Z2 / Z1 = 3: R = 0.5, T = 1.5
X_I = 0.5 * DX                                      # half-way between two planes of particles
L = 5.0 + 0.5 * DX                                  # the wall, half-way beyond the last plane
X_LO, WIDTH = -9.0, 8 * DX
X_C, SIGMA = -2.5, 0.5                              # the incident Gaussian's centre and width (10 dx), m
T_END = 20e-3                                       # the wall's reflection is back in medium 2
CFG = SolverConfig(dx=DX, h_ratio=1.2, correction="kgc", formulation="linear", cfl=1.0)


def _in_medium2(x):
    return x[:, 0] > X_I


def layered(x, t, rw, m1=M1, m2=M2, x_i=X_I, wall=L, x_c=X_C, sigma=SIGMA, bounces=4):
    """The exact pressure (module doc) of the incident Gaussian f(x - c1 t) = exp(-(x - c1 t - x_c)^2 / (2 σ^2))."""
    c1, c2 = m1.c0, m2.c0
    z1, z2 = m1.rho0 * c1, m2.rho0 * c2
    r, t12 = (z2 - z1) / (z2 + z1), 2.0 * z2 / (z1 + z2)
    r21, t21 = -r, 2.0 * z1 / (z1 + z2)

    def s(tau):
        return np.exp(-((x_i - c1 * tau) - x_c) ** 2 / (2.0 * sigma**2))

    xi = np.asarray(x, dtype=np.float64) - x_i
    d, tau2 = wall - x_i, (wall - x_i) / c2
    p = np.zeros_like(xi)
    one, two = xi <= 0.0, xi > 0.0
    p[one] = s(t - xi[one] / c1) + r * s(t + xi[one] / c1)
    for k in range(bounces):
        p[one] += t21 * t12 * rw * (rw * r21) ** k * s(t + xi[one] / c1 - 2 * (k + 1) * tau2)
        p[two] += t12 * (rw * r21) ** k * (s(t - xi[two] / c2 - 2 * k * tau2)
                                          + rw * s(t - (2 * d - xi[two]) / c2 - 2 * k * tau2))
    return p


def _duct(x_hi=L):
    return box_lattice(Box((X_LO, 0.0), (x_hi, WIDTH), (False, True)), DX)


def _initial(sim):
    """The right-going incident wave at t = 0: δρ = p / c0^2 of each particle's medium, u = p / Z1."""
    x = sim.particles.x
    p0 = np.exp(-(x[:, 0] - X_C) ** 2 / (2.0 * SIGMA**2))
    u0 = np.zeros_like(x)
    u0[:, 0] = p0 / (M1.rho0 * M1.c0)
    return p0 / sim.c0_i**2, u0


def _run(walls=(), layers=(), absorber="pml", probes=(), probe_method="sph", x_hi=L, t_end=T_END, medium=M1,
         regions=None):
    ps = _duct(x_hi)
    regions = [(M2, _in_medium2)] if regions is None else regions
    sim = Simulation(ps, medium, CFG, regions=regions, walls=walls, layers=layers, absorber=absorber,
                       probes=probes, probe_method=probe_method, probe_interval=2)
    snap = sim.run(t_end, initial=_initial(sim))
    return sim, snap


#: probes in medium 1, on the interface, between particles in medium 2, and near the wall
PROBES = [(-2.0, 0.1), (X_I, 0.137), (2.2137, 0.213), (4.93, 0.05)]


@pytest.fixture(scope="module")
def rigid_run():
    return _run(walls=[Wall("rigid", L, "high", 0)], probes=PROBES)


def _field_error(snap, rw):
    exact = layered(snap.x[:, 0], snap.t, rw)
    return np.abs(snap.p - exact).max(), exact


# -- the ghosts' media (NumPy) ------------------------------------------------------------------------


def test_ghosts_take_the_medium_of_their_mirror_image_and_layers_grade_with_their_own_c0():
    """In a closed corner (walls on x = L and y = 0) each ghost's ρ0, c0 are those the regions give the
    point it mirrors (through every wall it lies beyond: ghosts of ghosts included); the layer's σ is
    the profile's with the c0 of the medium each layer particle is in."""
    ps = box_lattice(Box((-1.0, 0.0), (L, 1.0), (False, False)), DX)
    third = Medium(1480.0, 1000.0)

    def upper(x):
        return x[:, 1] > 0.5 + 0.5 * DX  # an interface normal to the y = 0 wall too

    layer = Layer(-0.5, 0.5, "low", Profile(), 0)
    walls = [Wall("rigid", L, "high", 0), Wall("release", -0.5 * DX, "low", 1)]
    sim = Simulation(ps, M1, CFG, regions=[(M2, _in_medium2), (third, upper)], walls=walls, layers=[layer])
    rho0, c0 = sim.media_with_ghosts()
    n, gx = sim.particles.n, sim.boundary.ghost_x
    assert gx.shape[0] > 0 and rho0.shape == c0.shape == (n + gx.shape[0],)
    image = gx.copy()
    for w in walls:  # mirror back through each wall the ghost lies beyond
        beyond = ~w.fluid(image, 1e-9)
        image[beyond, w.axis] = 2.0 * w.position - image[beyond, w.axis]
    want_rho0 = np.where(upper(image), third.rho0, np.where(_in_medium2(image), M2.rho0, M1.rho0))
    want_c0 = np.where(upper(image), third.c0, np.where(_in_medium2(image), M2.c0, M1.c0))
    assert len(set(want_c0)) == 3  # ghosts in all three media
    np.testing.assert_array_equal(rho0[n:], want_rho0)
    np.testing.assert_array_equal(c0[n:], want_c0)
    np.testing.assert_array_equal(rho0[:n], sim.rho0_i)
    # the layer (x < -0.5, in media 1 and 3): σ = profile.rate(depth, thickness, c0 of the particle's medium)
    x = sim.particles.x[sim.boundary.relax]
    c_here = np.where(upper(x), third.c0, M1.c0)
    assert len(set(c_here)) == 2
    np.testing.assert_allclose(sim.boundary.sigma, Profile().rate(layer.depth(x), 0.5, c_here), rtol=1e-15)


def test_extend_to_ghosts_appends_each_partners_entry():
    values = np.array([1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(bnd.extend_to_ghosts(values, np.array([3, 0, 3])), [1, 2, 3, 4, 4, 1, 4])


# -- a plane wave through an interface onto a wall --------------------------------------------------


def test_plane_wave_through_an_interface_onto_a_rigid_wall_is_the_exact_layered_field(rigid_run):
    sim, snap = rigid_run
    err, exact = _field_error(snap, +1.0)
    x = snap.x[:, 0]
    # the wall's reflection is in medium 2 (peak T = 1.5 going back), the interface's in medium 1 (R = 0.5)
    assert exact[(x > 2.0) & (x < 4.5)].max() > 1.4 and exact[x < -1.0].max() == pytest.approx(0.5, abs=1e-3)
    assert err < 0.08, err


def test_plane_wave_through_an_interface_onto_a_release_wall_is_the_exact_layered_field():
    sim, snap = _run(walls=[Wall("release", L, "high", 0)])
    err, exact = _field_error(snap, -1.0)
    x = snap.x[:, 0]
    assert exact[(x > 2.0) & (x < 4.5)].min() < -1.4  # the release wall inverts the pulse
    assert err < 0.08, err


@pytest.mark.parametrize("absorber", ["pml", "damping"])
def test_an_absorbing_layer_in_the_second_medium_takes_the_transmitted_wave(absorber):
    """A layer 2 m deep (about 2.7 widths of the transmitted pulse) ending medium 2: what comes back to the
    fluid is the layer's reflection, measured against the same run in a medium 2 long enough that nothing
    returns from its end by then (the scheme's own transmitted and reflected waves: no propagation error)."""
    start = 3.0
    sim, snap = _run(layers=[Layer(start, L - start, "high", Profile(), 0)], absorber=absorber)
    _, free = _run(x_hi=L + 5.0)
    x = snap.x[:, 0]
    front = x < start
    key = {tuple(k): i for i, k in enumerate(np.round(free.x / DX).astype(int).tolist())}
    same = np.array([key[tuple(k)] for k in np.round(snap.x / DX).astype(int).tolist()])  # free's particle
    p_free = free.p[same]
    reflected = np.abs(snap.p - p_free)[front].max() / 1.5  # relative to the transmitted amplitude T
    assert reflected < 3e-3, reflected
    assert np.abs(layered(x, snap.t, 0.0) - p_free)[front].max() < 0.05  # the free run is the exact one
    # the transmitted wave (peak 1.5 in the exact field) is taken out by the layer
    assert np.abs(layered(x[x > start], snap.t, 0.0)).max() > 0.03 and np.abs(snap.p[x > start]).max() < 0.02


@pytest.mark.parametrize("form", ["riemann", "colagrossi", "hu_adams"])
@pytest.mark.parametrize("absorber", ["pml", "damping"])
def test_a_layer_across_the_interface_without_damping_is_the_run_without_it(absorber, form):
    """A layer over both media (the interface inside it) whose rate is 1e-30 of the default: the PML's split
    continuity parts, each the interface form's, sum to the drift's rate, and the layer particles store
    their densities with their own media, so the run is the one without the layer to round-off."""
    ps = _duct()
    x = ps.x[:, 0]
    p0 = np.exp(-(x + 0.4) ** 2 / (2.0 * SIGMA**2))
    runs = []
    for layers in ((), (Layer(-3.0, L + 3.0, "high", Profile(strength=1e-30), 0),)):
        sim = Simulation(ps, M1, CFG, regions=[(M2, _in_medium2)], interface_form=form, layers=layers,
                           absorber=absorber)
        u0 = np.zeros_like(ps.x)
        u0[:, 0] = p0 / (M1.rho0 * M1.c0)
        runs.append(sim.run(3e-3, initial=(p0 / sim.c0_i**2, u0)))
    assert np.abs(runs[0].p[x > X_I]).max() > 0.5  # the pulse has crossed into medium 2
    np.testing.assert_allclose(runs[1].p, runs[0].p, rtol=0, atol=1e-12)


# -- probes in two media ------------------------------------------------------------------------------


def test_sph_probes_in_two_media_record_the_exact_pressure(rigid_run):
    sim, _ = rigid_run
    rec = sim.probe_record()
    assert rec["method"] == "sph" and np.array_equal(rec["x"], np.asarray(PROBES)) and not rec["moved"].any()
    for k, pos in enumerate(PROBES):
        exact = np.array([layered(np.array([pos[0]]), t, +1.0)[0] for t in rec["t"]])
        assert np.abs(exact).max() > 0.4  # every probe sees a wave
        err = np.abs(rec["p"][:, k] - exact).max()
        assert err < 0.1, (k, err)


def test_nearest_probes_in_two_media_record_their_particles_pressure_and_say_they_moved():
    sim, snap = _run(walls=[Wall("rigid", L, "high", 0)], probes=PROBES, probe_method="nearest")
    rec = sim.probe_record()
    idx = rec["index"]
    assert rec["method"] == "nearest"
    np.testing.assert_array_equal(rec["x"], sim.particles.x[idx])
    np.testing.assert_allclose(rec["moved"], np.linalg.norm(rec["x"] - np.asarray(PROBES), axis=1), atol=1e-15)
    assert rec["moved"][2] > 0.01  # the probe between particles moved
    # the last row is the particles' own p = c0_i^2 δρ_i (the snapshot's)
    np.testing.assert_allclose(rec["p"][-1], snap.p[idx], rtol=0, atol=1e-12)
    for k in range(len(PROBES)):
        exact = np.array([layered(rec["x"][k:k + 1, 0], t, +1.0)[0] for t in rec["t"]])
        assert np.abs(rec["p"][:, k] - exact).max() < 0.1, k


def test_sph_probe_beyond_a_wall_is_refused_naming_probes():
    with pytest.raises(ConfigError) as e:
        Simulation(_duct(L + 0.5), M1, CFG, regions=[(M2, _in_medium2)], walls=[Wall("rigid", L, "high", 0)],
                     probes=[(L + 0.2, 0.1)])
    assert e.value.parameter == "probes" and "beyond wall 0" in e.value.message


# -- the interpolation's order ------------------------------------------------------------------------


def _shifted_lattice(centre, frac, dx, half=0.6):
    """A lattice of spacing dx on which ``centre`` lies at the fraction ``frac`` of a cell, in a box of ±half."""
    origin = np.asarray(centre) - np.asarray(frac) * dx
    ax = [origin[a] + dx * np.arange(math.ceil((-half - origin[a]) / dx), math.floor((half - origin[a]) / dx) + 1)
          for a in range(2)]
    gx, gy = np.meshgrid(*ax, indexing="ij")
    x = np.stack([gx.ravel(), gy.ravel()], axis=1)
    box = Box((-half - 1e-9, -half - 1e-9), (half + 1e-9, half + 1e-9), (False, False))
    return ParticleSet(x, np.full(x.shape[0], dx**2), box, None, dx)


DXS = np.array([1 / 16, 1 / 24, 1 / 32])


def _interpolation_errors(multi):
    """max(|p_probe - p|, Z |u_probe - u|) at t = 0 for each of DXS (module doc of the test below)."""
    centre = np.array([0.137, -0.093])
    errs = []
    for dx in DXS:
        ps = _shifted_lattice(centre, (0.3, 0.71), dx)
        cfg = SolverConfig(dx=dx, h_ratio=1.3, correction="none", formulation="linear", cfl=0.5)
        regions = [(M2, lambda x: x[:, 0] > centre[0] + 0.01)] if multi else []
        sim = Simulation(ps, M1, cfg, regions=regions, probes=[centre], probe_method="sph")
        f = lambda x: np.cos(2 * np.pi * x[:, 0] + 0.3) * np.cos(2 * np.pi * x[:, 1] - 0.2) + 1.0  # noqa: E731
        p0 = f(ps.x)
        u0 = np.stack([p0, -p0], axis=1) / (M1.rho0 * M1.c0)
        sim.run(1e-6, initial=(p0 / sim.c0_i**2, u0))
        rec = sim.probe_record()
        want = f(centre[None, :])[0]
        errs.append(max(abs(rec["p"][0, 0] - want), np.abs(M1.rho0 * M1.c0 * rec["u"][0, 0] - [want, -want]).max()))
    return np.array(errs), np.polyfit(np.log(DXS), np.log(errs), 1)[0]


@pytest.mark.parametrize("multi", [False, True])
def test_an_interpolated_probe_between_particles_converges_at_second_order(multi):
    """p = cos(2π x + 0.3) cos(2π y - 0.2) + 1 and u = (p, -p)/Z at t = 0, sampled at a fixed point that sits
    at the same fraction (0.3, 0.71) of a cell for dx = 1/16, 1/24, 1/32: the Shepard interpolation is
    exact for constants and its first moment vanishes but for 0.3 % of dx on the lattice, so the error
    falls as dx^2. With two media (an interface through the support; the field given in p, δρ = p / c0_i^2),
    the interpolated p is that of p, not of δρ."""
    errs, order = _interpolation_errors(multi)
    assert 1.7 < order < 2.3, (errs, order)
    assert errs[-1] < 1e-2, errs


@pytest.mark.parametrize("dim", [1, 3])
def test_sph_probes_in_one_and_three_dimensions_reproduce_a_linear_field_at_a_cell_centre(dim):
    """At the centre of a lattice cell the Shepard weights are symmetric (first moment 0): a linear p is
    recovered to round-off, here with two media whose interface crosses the probe's support."""
    dx = 0.1
    box = Box((0.0,) * dim, (1.6,) * dim, (True,) * dim)
    ps = box_lattice(box, dx)
    centre = np.full(dim, 0.8 + 0.5 * dx)
    cfg = SolverConfig(dx=dx, h_ratio=1.3, correction="none", formulation="linear", cfl=0.5)
    sim = Simulation(ps, M1, cfg, regions=[(M2, lambda x: x[:, 0] > centre[0])], probes=[centre],
                       probe_method="sph")
    p0 = 2.0 + 0.5 * (ps.x[:, 0] - 0.8) - 0.25 * (ps.x[:, -1] - 0.8)
    sim.run(1e-6, initial=(p0 / sim.c0_i**2, np.zeros((ps.n, dim))))
    want = 2.0 + 0.5 * (centre[0] - 0.8) - 0.25 * (centre[-1] - 0.8)
    assert sim.probe_record()["p"][0, 0] == pytest.approx(want, abs=1e-12)


if __name__ == "__main__":  # the numbers of docs/interface.md: .venv/bin/python tests/test_media_boundaries_nd.py
    for kind, rw in (("rigid", 1.0), ("release", -1.0)):
        sim, snap = _run(walls=[Wall(kind, L, "high", 0)], probes=PROBES)
        rec = sim.probe_record()
        probe_err = max(np.abs(rec["p"][:, k] - [layered(np.array([pos[0]]), t, rw)[0] for t in rec["t"]]).max()
                        for k, pos in enumerate(PROBES))
        print(f"{kind} wall: max |p - exact| {_field_error(snap, rw)[0]:.3g} (incident amplitude 1); "
              f"SPH probes {probe_err:.3g}")
    _, free = _run(x_hi=L + 5.0)
    key = {tuple(k): i for i, k in enumerate(np.round(free.x / DX).astype(int).tolist())}
    for absorber in ("pml", "damping"):
        sim, snap = _run(layers=[Layer(3.0, L - 3.0, "high", Profile(), 0)], absorber=absorber)
        same = np.array([key[tuple(k)] for k in np.round(snap.x / DX).astype(int).tolist()])
        front = snap.x[:, 0] < 3.0
        print(f"{absorber} layer in medium 2: reflection {np.abs(snap.p - free.p[same])[front].max() / 1.5:.3g} of T")
    for multi in (False, True):
        errs, order = _interpolation_errors(multi)
        print(f"SPH probe between particles ({'two media' if multi else 'one medium'}): errors "
              f"{', '.join(f'{e:.3g}' for e in errs)} at dx = 1/16, 1/24, 1/32; order {order:.2f}")
