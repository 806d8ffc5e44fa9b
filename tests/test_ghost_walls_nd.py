"""Interpolated-ghost walls (solver/ghost_walls.py) in the Warp solver against the NumPy reference.

The same filling and the same GhostWall (model/filling.py) run by Simulation (walls=[GhostWall]) and by
solver/reference.py's Scheme(ghosts=GhostWall), from one random state, float64, must agree to round-off:
a disc and an L-shaped room (a re-entrant corner and convex ones), rigid and release, with the gradient
correction and Antuono's diffusion (whose G the ghosts carry) or with the paper's rates. A box given as a
polygon, filled on the lattice of the box's mirror walls, runs in Warp as the box closed by mirror walls.
"""

import numpy as np
import pytest

from warp_acoustics.errors import ConfigError
from warp_acoustics.model import filling, shapes
from warp_acoustics.model.boundaries import Wall
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.model.geometry import Box, ParticleSet
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.solver import reference as rn
from warp_acoustics.solver.simulation import Simulation

C0, RHO0 = 340.0, 1.2
DX = 0.05
H_RATIO = 1.3


def _domain(name):
    if name == "disc":
        return shapes.disc((0.0, 0.0), 0.4)
    return shapes.polygon([[0, 0], [0.8, 0], [0.8, 0.4], [0.4, 0.4], [0.4, 0.8], [0, 0.8]])


def _particles(f, domain):
    lo, hi = domain.bounds()
    return ParticleSet(f.x, f.volume, Box(tuple(lo), tuple(hi), (False, False)), None, f.dx)


def _state(n, seed):
    rng = np.random.default_rng(seed)
    return 1e-4 * rng.standard_normal(n), 1e-3 * rng.standard_normal((n, 2))


CASES = [("disc", "rigid", "kgc", "linear", 0.1), ("disc", "release", "kgc", "linear", 0.1),
         ("lshape", "rigid", "kgc", "linear", 0.1), ("lshape", "release", "kgc", "linear", 0.1),
         ("lshape", "rigid", "none", "paper", 0.0)]


@pytest.mark.parametrize("name, kind, correction, formulation, diffusion", CASES,
                         ids=["-".join(map(str, c)) for c in CASES])
def test_warp_ghost_wall_is_the_reference_ghost_wall(name, kind, correction, formulation, diffusion):
    dom = _domain(name)
    h = H_RATIO * DX
    kern = get_kernel("cubic")
    f = filling.fill(dom, DX, kern.radius(h))
    gw = filling.ghost_wall(f, kind, kern, h, model="mirror")
    n = f.x.shape[0]
    drho, u = _state(n, 11)
    cfg = SolverConfig(dx=DX, h_ratio=H_RATIO, correction=correction, formulation=formulation, diffusion=diffusion,
                       cfl=1.2, precision="float64", device="cpu")
    sim = Simulation(_particles(f, dom), Medium(C0, RHO0), cfg, walls=[gw])
    assert sim.n_all == n + gw.x.shape[0] and sim.structure.kind == "csr"
    t_end = 30 * cfg.cfl * h / C0
    dt, steps = sim.time_step(t_end)
    snap = sim.run(t_end, initial=(drho, u))
    ref = rn.run(f.x, f.volume, RHO0, C0, kern, h, dt, steps, initial=(drho, u), ghosts=gw, correction=correction,
                 formulation=formulation, diffusion=diffusion)
    assert np.abs(ref["drho"] - drho).max() > 0.1 * np.abs(drho).max()  # the state moved
    np.testing.assert_allclose(snap.p / C0**2, ref["drho"], rtol=0, atol=1e-12 * np.abs(ref["drho"]).max())
    np.testing.assert_allclose(snap.u, ref["u"], rtol=0, atol=1e-12 * np.abs(ref["u"]).max())
    # the energy guard sums the fluid particles only
    e, bad = sim.energy(dt)
    e_np = 0.5 * np.sum(f.volume * (C0**2 * (snap.p / C0**2) ** 2 / RHO0 + RHO0 * np.sum(snap.u**2, axis=1)))
    assert bad == 0 and abs(e - e_np) < 1e-9 * e_np


@pytest.mark.parametrize("kind", ["rigid", "release"])
def test_a_polygon_that_is_a_box_runs_as_the_box_with_mirror_walls(kind):
    lx, ly = 0.475, 0.35                     # x = lx half-way between lattice lines, the other walls on them
    h = H_RATIO * DX
    kern = get_kernel("cubic")
    dom = shapes.polygon([[0, 0], [lx, 0], [lx, ly], [0, ly]])
    f = filling.fill(dom, DX, kern.radius(h))
    gw = filling.ghost_wall(f, kind, kern, h, model="mirror")
    walls = [Wall(kind, 0.0, "low", 0), Wall(kind, 0.0, "low", 1), Wall(kind, lx, "high", 0), Wall(kind, ly, "high", 1)]
    n = f.x.shape[0]
    drho, u = _state(n, 5)
    cfg = SolverConfig(dx=DX, h_ratio=H_RATIO, correction="kgc", formulation="linear", diffusion=0.1, cfl=1.2,
                       precision="float64", device="cpu")
    ps = ParticleSet(f.x, f.volume, Box((0.0, 0.0), (lx, ly), (False, False)), None, DX)
    t_end = 25 * cfg.cfl * h / C0
    a = Simulation(ps, Medium(C0, RHO0), cfg, walls=walls).run(t_end, initial=(drho, u))
    b = Simulation(ps, Medium(C0, RHO0), cfg, walls=[gw]).run(t_end, initial=(drho, u))
    assert np.abs(a.p / C0**2 - drho).max() > 0.1 * np.abs(drho).max()
    np.testing.assert_allclose(b.p, a.p, rtol=0, atol=1e-12 * np.abs(a.p).max())
    np.testing.assert_allclose(b.u, a.u, rtol=0, atol=1e-12 * np.abs(a.u).max())


def test_bad_ghost_walls_are_refused_naming_the_parameter():
    h = H_RATIO * DX
    kern = get_kernel("cubic")
    dom = _domain("disc")
    f = filling.fill(dom, DX, kern.radius(h))
    gw = filling.ghost_wall(f, "rigid", kern, h)
    ps = _particles(f, dom)
    cfg = SolverConfig(dx=DX, h_ratio=H_RATIO, correction="kgc", formulation="linear", cfl=1.2, device="cpu")
    few = ParticleSet(f.x[: f.x.shape[0] // 2], f.volume[: f.x.shape[0] // 2], ps.box, None, DX)
    cases = [(dict(walls=[gw, Wall("rigid", -0.4, "low", 0)]), "walls"),
             (dict(walls=[gw, gw]), "walls"),
             (dict(walls=[gw], regions=[(Medium(1500.0, 1000.0), lambda x: x[:, 0] > 0.2)]), "regions")]
    for kw, param in cases:
        with pytest.raises(ConfigError) as e:
            Simulation(ps, Medium(C0, RHO0), cfg, **kw)
        assert e.value.parameter == param, kw
    with pytest.raises(ConfigError) as e:
        Simulation(few, Medium(C0, RHO0), cfg, walls=[gw])
    assert e.value.parameter == "walls"
