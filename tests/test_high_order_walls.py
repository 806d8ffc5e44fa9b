"""Order 4 (physics/high_order.py) with plane mirror walls: the room is the periodic box of its images.

With mirror ghosts reaching one kernel support beyond each wall (ghosts of ghosts at edges and
corners), the particle set near a wall on a lattice plane or half-way between two is the lattice
continued: every fitted stencil is the interior's, so the closed room at order 4 is, to round-off,
the periodic box of twice its size at order 4 holding the field and its mirror images, and its
modes ring at the frequencies of the fourth-order symbol through leapfrog — well within what order
2 reaches at the same spacing. A wall off the lattice (a one-sided stencil) is refused.
"""

import dataclasses

import numpy as np
import pytest

from scenarios import room_modes
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.boundaries import Layer, Wall
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.model.geometry import Box, ParticleSet
from warp_acoustics.solver.simulation import Simulation

C0 = 340.0
DX = 0.05


def _cell_lattice(lo, counts, dx=DX, periodic=False):
    """Particles at cell centres lo + (i + 1/2) dx, axis 0 fastest (geometry.box_lattice's order): a wall on
    each face lies half-way between two planes."""
    d = len(counts)
    axes = [lo[a] + (np.arange(counts[a]) + 0.5) * dx for a in range(d)]
    grids = np.meshgrid(*axes, indexing="ij")
    x = np.stack([g.transpose(tuple(range(d))[::-1]).reshape(-1) for g in grids], axis=1)
    hi = tuple(lo[a] + counts[a] * dx for a in range(d))
    return ParticleSet(x, np.full(x.shape[0], dx**d), Box(tuple(lo), hi, (periodic,) * d),
                       tuple(counts) + (1,) * (3 - d), dx)


def _node_lattice(counts, doubled=False, dx=DX):
    """Particles on the nodes i dx, i = 0 .. n, of the room [0, n dx] (a wall on each face through a plane of
    particles, its own mirror), or (``doubled``) the nodes -n + 1 .. n of the periodic box of twice its size."""
    d = len(counts)
    first = [-(n - 1) if doubled else 0 for n in counts]
    num = [2 * n if doubled else n + 1 for n in counts]
    axes = [(first[a] + np.arange(num[a])) * dx for a in range(d)]
    grids = np.meshgrid(*axes, indexing="ij")
    x = np.stack([g.transpose(tuple(range(d))[::-1]).reshape(-1) for g in grids], axis=1)
    lo = tuple((first[a] - (0.5 if doubled else 0.0)) * dx for a in range(d))
    hi = tuple(lo[a] + (2 * counts[a] if doubled else counts[a]) * dx for a in range(d))
    return ParticleSet(x, np.full(x.shape[0], dx**d), Box(lo, hi, (doubled,) * d), tuple(num) + (1,) * (3 - d), dx)


def _walls(kind, lengths):
    d = len(lengths)
    return [Wall(kind, 0.0, "low", a) for a in range(d)] + [Wall(kind, float(lengths[a]), "high", a) for a in range(d)]


def _images(x, centre, kind, sigma):
    """The pulse at ``centre`` and its mirror images through the planes x_a = 0 (odd for release)."""
    p = np.zeros(x.shape[0])
    d = x.shape[1]
    for signs in range(2**d):
        flips = [(signs >> a) & 1 for a in range(d)]
        c = np.array([-centre[a] if flips[a] else centre[a] for a in range(d)])
        p += ((-1.0) ** sum(flips) if kind == "release" else 1.0) * np.exp(-np.sum((x - c) ** 2, axis=1) / (2 * sigma**2))
    return p


def _image_field(x, centre, kind, sigma, lengths):
    """The pulse's images through every wall: :func:`_images` repeated with the period 2 L of each axis (five
    periods: the rest is below round-off), so that the field is even (rigid) or odd (release) about x_a = L_a too,
    as it must be on a particle that lies on the wall."""
    d = x.shape[1]
    out = np.zeros(x.shape[0])
    for k in np.ndindex(*(5,) * d):
        shift = np.array([2.0 * (k[a] - 2) * lengths[a] for a in range(d)])
        out += _images(x - shift, centre, kind, sigma)
    return out


def _as_room(xa, xb, values_b):
    key = lambda x: [tuple(v) for v in np.round(x / DX * 2).astype(np.int64)]  # noqa: E731
    where = {k: i for i, k in enumerate(key(xb))}
    return values_b[[where[k] for k in key(xa)]]


ROOMS = [("rigid", (40,), 1.3, "cells"), ("release", (40,), 1.3, "nodes"), ("rigid", (12, 9), 1.3, "cells"),
         ("release", (12, 9), 1.3, "cells"), ("rigid", (12, 9), 1.3, "nodes"), ("release", (11, 9), 2.0, "nodes"),
         ("release", (7, 6, 6), 1.3, "cells")]


@pytest.mark.parametrize("kind, counts, h_ratio, placement", ROOMS,
                         ids=[f"{r[0]}-{len(r[1])}D-h{r[2]}-{r[3]}" for r in ROOMS])
def test_order4_room_is_the_periodic_box_of_its_images(kind, counts, h_ratio, placement):
    """Walls half-way between two planes of particles (``cells``) or through one (``nodes``: there the ghosts
    must reach a whole support beyond the wall)."""
    d = len(counts)
    lengths = [n * DX for n in counts]
    if placement == "cells":
        room = _cell_lattice([0.0] * d, counts)
        doubled = _cell_lattice([-a for a in lengths], [2 * n for n in counts], periodic=True)
    else:
        room, doubled = _node_lattice(counts), _node_lattice(counts, doubled=True)
    cfg = SolverConfig(dx=DX, h_ratio=h_ratio, formulation="linear", order=4, cfl=0.9)
    centre, sigma = [0.31 * a for a in lengths], 2.0 * DX
    t_end = 1.5 * max(lengths) / C0  # the pulse has met every wall and corner
    a = Simulation(room, Medium(C0, 1.0), cfg, walls=_walls(kind, lengths))
    sa = a.run(t_end, initial=(_image_field(room.x, centre, kind, sigma, lengths) / C0**2, np.zeros((room.n, d))))
    b = Simulation(doubled, Medium(C0, 1.0), dataclasses.replace(cfg, structure="csr"))
    sb = b.run(t_end, initial=(_image_field(doubled.x, centre, kind, sigma, lengths) / C0**2,
                               np.zeros((doubled.n, d))))
    scale = np.abs(sb.p).max()
    assert scale > 0.05  # something is left to compare
    assert np.abs(sa.p - _as_room(room.x, doubled.x, sb.p)).max() < 1e-11 * scale
    assert np.abs(sa.u - _as_room(room.x, doubled.x, sb.u)).max() < 1e-11 * scale / C0


def test_order4_room_modes_at_10_ppw_are_within_what_order_2_misses():
    """At 10 points per wavelength of the tenth mode order 2's modes are up to about 1 % low; order 4's ten lowest
    are within 1e-3 of the exact frequencies, and each at the frequency of the fourth-order symbol through
    leapfrog (room_modes.scheme_frequency) to the peak estimate's accuracy."""
    r4 = room_modes.run(lx=1.0, ly=0.7, ppw=10.0, t_end=1.5, order=4)
    r2 = room_modes.run(lx=1.0, ly=0.7, ppw=10.0, t_end=1.5)
    m4, m2 = r4.metrics["modes"], r2.metrics["modes"]
    assert len(m4) == 10 and r4.config.order == 4
    for m in m4:
        assert abs(m["scheme_rel_error"]) < 1e-6, m
        assert abs(m["rel_error"]) < 1e-3, m
    assert max(abs(m["rel_error"]) for m in m2) > 5e-3  # the tolerance order 2 misses at this spacing


def test_order4_refuses_a_wall_off_the_lattice_and_layers():
    counts = (12, 9)
    room = _cell_lattice([0.0, 0.0], counts)
    cfg = SolverConfig(dx=DX, h_ratio=1.3, formulation="linear", order=4, cfl=0.9)
    off = _walls("rigid", [n * DX for n in counts])
    off[3] = Wall("rigid", 9 * DX - 0.2 * DX, "high", 1)  # 0.3 dx beyond the last plane: the images are off it
    # every order refuses it: the mirror particles leave the lattice (boundary_kernels.MIRROR_GAP_TOL; order 4's
    # own "symmetric support" check came later in the set-up and is not reached)
    for c in (cfg, dataclasses.replace(cfg, order=2, cfl=1.5)):
        with pytest.raises(ConfigError, match="wall position.*half a spacing"):
            Simulation(room, Medium(C0, 1.0), c, walls=off)
    box = Box((0.0, 0.0), (0.6, 0.45), (True, False))
    lat = _cell_lattice([0.0, 0.0], counts, periodic=True)
    lat = ParticleSet(lat.x, lat.volume, box, lat.shape, DX)
    with pytest.raises(ConfigError, match="order.*layers"):
        Simulation(lat, Medium(C0, 1.0), cfg, walls=[Wall("rigid", 0.0, "low", 1)],
                   layers=[Layer(0.3, 0.15, "high", axis=1)])


def test_order4_disc_room_with_quadratic_ghosts_is_within_what_order_2_misses():
    """A shaped domain's interpolated-ghost wall (the disc, rigid) at 10 points per wavelength of the tenth mode:
    order 4 with quadratic ghosts and diffusion δ = 0.1 (allow_unstable: no derived limit; CFL 0.6, below the
    limit measured by benchmarks/high_order_walls.py at 20 ppw) has its ten lowest modes within 1e-2 of the exact
    frequencies and its five lowest within 3e-3; order 2 (disc_room's method, first-order ghosts) misses both."""
    from scenarios import disc_room

    r4 = disc_room.run(ppw=10.0, t_end=0.5, wall="rigid", order=4, ghost_order=2, allow_unstable=True, cfl=0.6,
                       progress=False)
    r2 = disc_room.run(ppw=10.0, t_end=0.5, wall="rigid", progress=False)
    e4 = [abs(m["rel_error"]) for m in r4.metrics["modes"]]
    e2 = [abs(m["rel_error"]) for m in r2.metrics["modes"]]
    assert r4.config.order == 4 and len(e4) == 10
    assert max(e4) < 1e-2 and max(e4[:5]) < 3e-3, e4
    assert max(e2) > 3e-2 and max(e2[:5]) > 1e-2, e2


def test_order4_refuses_a_ghost_wall_without_allow_unstable():
    from scenarios import disc_room

    for diffusion in (0.0, 0.1):
        with pytest.raises(ConfigError, match="order.*interpolated-ghost wall.*allow_unstable"):
            disc_room.run(ppw=8.0, t_end=0.01, order=4, diffusion=diffusion, cfl=0.6, progress=False)


def test_order4_takes_diffusion_only_with_a_ghost_wall():
    """allow_unstable lifts order 4's refusal of density diffusion for an interpolated-ghost wall only."""
    lat = _cell_lattice([0.0, 0.0], (12, 12), periodic=True)
    cfg = SolverConfig(dx=DX, h_ratio=1.3, formulation="linear", order=4, cfl=0.9, diffusion=0.1, allow_unstable=True)
    with pytest.raises(ConfigError, match="order.*diffusion only with an interpolated-ghost wall"):
        Simulation(lat, Medium(C0, 1.0), cfg)
    with pytest.raises(ConfigError, match="order.*diffusion"):
        dataclasses.replace(cfg, allow_unstable=False).validate()
