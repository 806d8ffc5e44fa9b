"""Walls, absorbing layers and probes of the d-dimensional solver against physics.

A room closed by rigid (pressure-release) walls is, by the image principle, the
periodic box of twice its size holding the field and its even (odd) mirror
images; the mirrored particle set is that box's lattice, so the two runs agree
to round-off. The modes of the room oscillate at the frequencies the lattice
symbol and leapfrog give them (stability.symbol_nd), near
f = (c0/2) |(m/Lx, n/Ly)|. A closed room keeps its energy within leapfrog's
bound; absorbing layers take it out.
"""

import dataclasses
import math

import numpy as np
import pytest

from scenarios import room_modes
from warp_acoustics.model.boundaries import Layer, Profile, Wall
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.geometry import Box, ParticleSet, box_lattice
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.physics.stability import gradient_moment_nd, symbol_nd

C0 = 340.0
DX = 0.05


def _cell_lattice(lo, counts, dx=DX, periodic=False):
    """Particles at cell centres lo + (i + 1/2) dx: a wall on each face lies half-way between two planes."""
    axes = [lo[a] + (np.arange(counts[a]) + 0.5) * dx for a in range(len(counts))]
    grids = np.meshgrid(*axes, indexing="ij")
    x = np.stack([g.ravel() for g in grids], axis=1)
    hi = tuple(lo[a] + counts[a] * dx for a in range(len(counts)))
    box = Box(tuple(lo), hi, (periodic,) * len(counts))
    return ParticleSet(x, np.full(x.shape[0], dx ** len(counts)), box, None, dx)


def _room_walls(kind, lengths):
    d = len(lengths)
    return ([Wall(kind, 0.0, "low", a) for a in range(d)] + [Wall(kind, float(lengths[a]), "high", a)
                                                              for a in range(d)])


def _images(x, centres, kind, sigma):
    """The pulse at ``centres[0]`` and its mirror images through the planes x_a = 0 (odd for release)."""
    p = np.zeros(x.shape[0])
    d = x.shape[1]
    for signs in range(2**d):
        flips = [(signs >> a) & 1 for a in range(d)]
        c = np.array([-centres[a] if flips[a] else centres[a] for a in range(d)])
        weight = (-1.0) ** sum(flips) if kind == "release" else 1.0
        p += weight * np.exp(-np.sum((x - c) ** 2, axis=1) / (2 * sigma**2))
    return p


def _as_room(xa, xb, values_b):
    """values_b (on the doubled box) at the positions xa of the room, matched by position."""
    key = lambda x: [tuple(v) for v in np.round(x / DX * 2).astype(np.int64)]  # noqa: E731
    where = {k: i for i, k in enumerate(key(xb))}
    return values_b[[where[k] for k in key(xa)]]


ROOMS = [("rigid", (12, 9), "kgc"), ("release", (12, 9), "kgc"), ("rigid", (12, 9), "none"),
         ("rigid", (6, 5, 5), "kgc"), ("release", (6, 5, 5), "none")]


@pytest.mark.parametrize("kind, counts, correction", ROOMS, ids=[f"{r[0]}-{len(r[1])}D-{r[2]}" for r in ROOMS])
def test_closed_room_is_the_periodic_box_of_its_images(kind, counts, correction):
    d = len(counts)
    lengths = [n * DX for n in counts]
    room = _cell_lattice([0.0] * d, counts)
    doubled = _cell_lattice([-a for a in lengths], [2 * n for n in counts], periodic=True)
    cfg = SolverConfig(dx=DX, h_ratio=1.3, correction=correction, formulation="linear", cfl=1.5)
    centre, sigma = [0.31 * a for a in lengths], 2.0 * DX
    t_end = 1.5 * max(lengths) / C0  # the pulse has met every wall and corner
    a = Simulation(room, Medium(C0, 1.0), cfg, walls=_room_walls(kind, lengths))
    sa = a.run(t_end, initial=(_images(room.x, centre, kind, sigma) / C0**2, np.zeros((room.n, d))))
    b = Simulation(doubled, Medium(C0, 1.0), dataclasses.replace(cfg, structure="csr"))
    sb = b.run(t_end, initial=(_images(doubled.x, centre, kind, sigma) / C0**2, np.zeros((doubled.n, d))))
    scale = np.abs(sb.p).max()
    assert scale > 0.05  # something is left to compare
    assert np.abs(sa.p - _as_room(room.x, doubled.x, sb.p)).max() < 1e-11 * scale
    assert np.abs(sa.u - _as_room(room.x, doubled.x, sb.u)).max() < 1e-11 * scale / C0
    # every ghost mirrors a real particle and no real particle lies beyond a wall
    assert a.boundary.partner.max() < room.n and a.particles.n == room.n


def test_ghosts_of_a_corner_carry_both_walls_signs():
    room = _cell_lattice([0.0, 0.0], (10, 10))
    walls = [Wall("rigid", 0.0, "low", 0), Wall("release", 0.0, "low", 1)]
    sim = Simulation(room, Medium(C0, 1.0), SolverConfig(dx=DX, h_ratio=1.3, formulation="linear", cfl=1.5),
                       walls=walls)
    b = sim.boundary
    corner = (b.ghost_x[:, 0] < 0) & (b.ghost_x[:, 1] < 0)
    assert corner.any()
    # beyond the rigid x-wall and the release y-wall the image is the field turned by 180 degrees about
    # the corner (u -> -u) with p's sign flipped once (release), u's with it: δρ odd, u even
    assert np.all(b.drho_sign[corner] == -1.0)
    assert np.all(b.u_sign[corner] == [1.0, 1.0])
    # one wall's ghosts: the rigid one flips u_x only, the release one flips δρ and u_x (tangential)
    beyond_x = (b.ghost_x[:, 0] < 0) & (b.ghost_x[:, 1] > 0)
    beyond_y = (b.ghost_x[:, 0] > 0) & (b.ghost_x[:, 1] < 0)
    assert np.all(b.drho_sign[beyond_x] == 1.0) and np.all(b.u_sign[beyond_x] == [-1.0, 1.0])
    assert np.all(b.drho_sign[beyond_y] == -1.0) and np.all(b.u_sign[beyond_y] == [-1.0, 1.0])
    assert np.allclose(b.ghost_x[corner], -room.x[b.partner[corner]])


def _mode_frequency(kernel, h_ratio, correction, theta, dt):
    g = np.linalg.norm(symbol_nd(kernel, h_ratio, len(theta), np.asarray(theta)[None, :])[0])
    if correction == "kgc":
        g /= gradient_moment_nd(kernel, h_ratio, len(theta))[0, 0]
    return 2.0 / dt * math.asin(C0 * dt * g / (2 * DX))


@pytest.mark.parametrize("kind", ["rigid", "release"])
def test_closed_room_conserves_energy_over_1000_periods(kind):
    counts = (12, 9)
    lengths = [n * DX for n in counts]
    room = _cell_lattice([0.0, 0.0], counts)
    cfg = SolverConfig(dx=DX, h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.5, check_interval=6)
    sim = Simulation(room, Medium(C0, 1.0), cfg, walls=_room_walls(kind, lengths))
    # the (1, 1) mode: cos cos between rigid walls, sin sin between release walls
    f = np.cos if kind == "rigid" else np.sin
    p0 = f(np.pi * room.x[:, 0] / lengths[0]) * f(np.pi * room.x[:, 1] / lengths[1])
    dt_guess = cfg.cfl * 1.3 * DX / C0
    omega = _mode_frequency(get_kernel("cubic"), 1.3, "kgc", [np.pi * DX / lengths[0], np.pi * DX / lengths[1]],
                            dt_guess)
    t_end = 1000 * 2 * np.pi / omega
    energies = []
    sim.run(t_end, initial=(p0 / C0**2, np.zeros((room.n, 2))),
            on_check=lambda *a: energies.append(sim.energy(sim.dt)[0]))
    e = np.array(energies) / sim.initial_energy
    omega = _mode_frequency(get_kernel("cubic"), 1.3, "kgc", [np.pi * DX / lengths[0], np.pi * DX / lengths[1]],
                            sim.dt)
    eps = (omega * sim.dt / 2) ** 2
    assert len(energies) > 1000  # many checks per oscillation of the energy
    assert e.max() <= 1.0 + 1e-9
    assert e.min() >= 1.0 - eps * (1 + 1e-6) - 1e-9
    assert e.min() <= 1.0 - 0.5 * eps  # the band is visited: the check sees leapfrog's oscillation


def test_room_modes_ring_at_the_scheme_frequencies_near_the_exact_ones():
    r = room_modes.run(lx=1.0, ly=0.7, ppw=10.0, t_end=1.5)
    modes = r.metrics["modes"]
    assert len(modes) == 10
    for m in modes:
        assert abs(m["scheme_rel_error"]) < 1e-6, m
        assert abs(m["rel_error"]) < 2e-2, m
    # at 10 points per wavelength the highest mode lags by about a per cent (the scheme's dispersion)
    assert modes[-1]["rel_error"] < -1e-3


@pytest.mark.parametrize("absorber, correction, cfl, travel", [("damping", "kgc", 1.5, 6.0), ("pml", "none", 1.5, 6.0),
                                                          ("pml", "kgc", 1.8, 12.0)])
def test_absorbing_layers_take_the_energy_out_of_a_box(absorber, correction, cfl, travel):
    box = Box((-1.5, -1.5), (1.5, 1.5), (False, False))
    ps = box_lattice(box, DX)
    layers = [Layer(0.75, 0.75, "high", Profile(3.0, 4.0), axis=a) for a in (0, 1)]
    layers += [Layer(-0.75, 0.75, "low", Profile(3.0, 4.0), axis=a) for a in (0, 1)]
    cfg = SolverConfig(dx=DX, h_ratio=1.3, correction=correction, formulation="linear", cfl=cfl, check_interval=4)
    p0 = np.exp(-np.sum(ps.x**2, axis=1) / (2 * 0.15**2))
    # the ring has crossed the layers, corners included, twice over (6 m); the PML with the gradient
    # correction near the stability limit runs twice as long: its cut outer ends grew within 100 steps
    # before they were damped in every component (solver/boundary_kernels.py)
    t_end = travel / C0
    sim = Simulation(ps, Medium(C0, 1.0), cfg, layers=layers, absorber=absorber)
    energies = []
    sim.run(t_end, initial=(p0 / C0**2, np.zeros((ps.n, 2))),
            on_check=lambda *a: energies.append(sim.energy(sim.dt)[0]))
    e = np.array(energies) / sim.initial_energy
    assert e[-1] < 1e-4
    assert np.all(np.diff(e) < 1e-3)  # falls (to leapfrog's ripple)
    # rigid walls on the same faces instead keep the energy in the box
    shifted = ps.x + 1.5  # the room's walls are at 0 and 3 m: the same set, moved
    closed = Simulation(ParticleSet(shifted, ps.volume, Box((0.0, 0.0), (3.0, 3.0), (False, False)), None, DX),
                          Medium(C0, 1.0), cfg, walls=_room_walls("rigid", [3.0, 3.0]))
    closed.run(t_end, initial=(p0 / C0**2, np.zeros((ps.n, 2))))
    assert closed.energy(closed.dt)[0] > 0.9 * closed.initial_energy


def test_probes_record_the_nearest_particle_every_k_steps():
    ps = box_lattice(Box((0.0, 0.0), (1.0, 0.8), (True, True)), DX)
    cfg = SolverConfig(dx=DX, h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.5)
    probes = [(0.52, 0.41), (0.0, 0.0)]
    sim = Simulation(ps, Medium(C0, 1.0), cfg, probes=probes, probe_interval=3, probe_method="nearest")
    p0 = np.exp(-np.sum((ps.x - 0.5) ** 2, axis=1) / (2 * 0.1**2))
    snap = sim.run(30 * 3 * 1.5 * 1.3 * DX / C0, initial=(p0 / C0**2, np.zeros((ps.n, 2))))
    rec = sim.probe_record()
    assert sim.n_steps == 90 and rec["p"].shape == (31, 2) and rec["u"].shape == (31, 2, 2)
    assert np.allclose(rec["x"], [(0.5, 0.4), (0.0, 0.0)])
    # the record says that the first probe moved to its particle (by |(0.02, 0.01)| m), the second did not
    assert rec["method"] == "nearest" and np.allclose(rec["moved"], [math.hypot(0.02, 0.01), 0.0], atol=1e-12)
    assert np.allclose(rec["t"], np.arange(31) * 3 * sim.dt)
    assert np.allclose(rec["p"][0], p0[rec["index"]], rtol=1e-14, atol=0)  # (p0 / c0^2) c0^2
    assert np.allclose(rec["p"][-1], snap.p[rec["index"]], rtol=0, atol=1e-14)
    assert np.allclose(rec["u"][-1], snap.u[rec["index"]], rtol=0, atol=1e-16)
    assert Simulation(ps, Medium(C0, 1.0), cfg).probe_record() is None


BAD = [
    ("a probe outside the domain", "probes", lambda ps, cfg: Simulation(ps, Medium(), cfg, probes=[(2.0, 0.5)])),
    ("a wall on a periodic axis", "walls",
     lambda ps, cfg: Simulation(_cell_lattice([0, 0], (10, 10), periodic=True), Medium(), cfg,
                                  walls=[Wall("rigid", 0.0, "low", 0)])),
    ("a wall inside a point source's distribution", "wall position",
     lambda ps, cfg: Simulation(ps, Medium(), cfg, walls=[Wall("rigid", 0.5, "high", 0)],
                                  sources=[PointSource((0.45, 0.5), 1e-3, "harmonic", 340.0)])),
    ("a wall a spacing and a half beyond the particles", "wall position",
     lambda ps, cfg: Simulation(ps, Medium(), cfg, walls=[Wall("rigid", 1.0 + 1.5 * DX, "high", 0)])),
    ("a layer thicker than the domain", "thickness",
     lambda ps, cfg: Simulation(ps, Medium(), cfg, layers=[Layer(0.5, 1.5, "high")])),
    ("a room smaller than the kernel support", "walls",
     lambda ps, cfg: Simulation(ps, Medium(), cfg, walls=[Wall("rigid", 0.0, "low", 0),
                                                           Wall("rigid", 0.1, "high", 0)])),
    ("room_modes: a room smaller than the kernel support", "ly",
     lambda ps, cfg: room_modes.run(lx=1.0, ly=0.05, dx=0.025)),
    ("room_modes: a spacing that does not fit the room", "dx", lambda ps, cfg: room_modes.run(dx=0.03)),
]


@pytest.mark.parametrize("what, param, call", BAD, ids=[b[0] for b in BAD])
def test_bad_boundary_input_names_the_parameter(what, param, call):
    ps = box_lattice(Box((0.0, 0.0), (1.0, 1.0), (False, False)), DX)
    cfg = SolverConfig(dx=DX, h_ratio=1.3, formulation="linear", cfl=1.5)
    with pytest.raises(ConfigError) as info:
        call(ps, cfg)
    assert str(info.value).startswith(param + ":") and "\n" not in str(info.value)


def test_pml_is_matched_at_oblique_incidence_where_the_damping_layer_is_not():
    from scenarios import absorbing_layer

    # a plane-wave packet at 45 degrees on a 1.5-wavelength layer (order 3, strength 4), 20 points per
    # wavelength, h = 2 dx: damping every component of u reflects at the grading, stretching only the
    # progress into the layer does not (its round trip attenuates by exp(-2 strength cos 45) = 3.5e-3).
    # The default 2D absorber is the PML: issue 10's goal, reflection <= 1e-2 at 45 degrees, with margin.
    r = {ab: absorbing_layer.run(dx=0.05, dim=2, angle=45.0, absorber=ab).metrics["reflection_coefficient"]
         for ab in ("damping", None)}
    assert r[None] < 5e-3 < 2e-2 < r["damping"], r
    # at normal incidence the two are the same layer
    r0 = {ab: absorbing_layer.run(dx=0.05, dim=2, angle=0.0, absorber=ab).metrics["reflection_coefficient"]
          for ab in ("damping", "pml")}
    assert abs(r0["pml"] - r0["damping"]) < 1e-9 and r0["pml"] < 1e-3, r0
