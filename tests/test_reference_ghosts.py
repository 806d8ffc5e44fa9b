"""The NumPy reference's interpolated-ghost walls (solver/reference.py ``ghosts``) against its mirror walls.

A box given as a polygon, filled on the lattice of the box's mirror walls (one wall on a lattice
line, one half-way between two), with the mirror model's ghosts, must run as the same box closed
by the reference's mirror walls — to round-off, with the gradient correction and Antuono's
diffusion (whose G the ghosts carry too), rigid and release.
"""

import numpy as np
import pytest

from warp_acoustics.errors import ConfigError
from warp_acoustics.model import filling, shapes
from warp_acoustics.model.boundaries import Wall
from warp_acoustics.solver import reference as rn

C0, RHO0 = 340.0, 1.2


@pytest.mark.parametrize("kind, correction, diffusion", [("rigid", "kgc", 0.2), ("release", "kgc", 0.1),
                                                         ("release", "none", 0.0)])
def test_a_polygon_that_is_a_box_runs_as_the_box_with_mirror_walls(kind, correction, diffusion):
    dx = 0.05
    lx, ly = 0.475, 0.35                     # x = lx half-way between lattice lines, the others on them
    h = 1.3 * dx
    f = filling.fill(shapes.polygon([[0, 0], [lx, 0], [lx, ly], [0, ly]]), dx, 2.0 * h)
    gw = filling.ghost_wall(f, kind, "cubic", h, model="mirror")
    walls = [Wall(kind, 0.0, "low", 0), Wall(kind, 0.0, "low", 1), Wall(kind, lx, "high", 0), Wall(kind, ly, "high", 1)]
    rng = np.random.default_rng(3)
    n = f.x.shape[0]
    drho = 1e-4 * rng.standard_normal(n)
    u = 1e-3 * rng.standard_normal((n, 2))
    dt, steps = 0.5 * h / C0, 25
    kw = dict(correction=correction, formulation="linear", diffusion=diffusion, initial=(drho, u))
    mirror = rn.run(f.x, dx * dx, RHO0, C0, "cubic", h, dt, steps, walls=walls, **kw)
    ghosts = rn.run(f.x, dx * dx, RHO0, C0, "cubic", h, dt, steps, ghosts=gw, **kw)
    assert mirror["drho"].shape == (n,)
    np.testing.assert_allclose(ghosts["drho"], mirror["drho"], rtol=0, atol=1e-12 * np.abs(mirror["drho"]).max())
    np.testing.assert_allclose(ghosts["u"], mirror["u"], rtol=0, atol=1e-12 * np.abs(mirror["u"]).max())
    assert np.abs(mirror["drho"] - drho).max() > 0.1 * np.abs(drho).max()       # the state moved


def test_ghosts_and_mirror_walls_together_are_refused():
    f = filling.fill(shapes.box((0, 0), (0.5, 0.5)), 0.05, 0.13)
    gw = filling.ghost_wall(f, "rigid", "cubic", 0.065)
    with pytest.raises(ConfigError) as e:
        rn.Scheme(f.x, 0.0025, RHO0, C0, "cubic", 0.065, walls=[Wall("rigid", 0.0, "low", 0)], ghosts=gw)
    assert e.value.parameter == "ghosts"


@pytest.mark.parametrize("kind", ["rigid", "release"])
def test_adjoint_coupling_on_a_box_with_walls_half_way_is_the_mirror_wall(kind):
    """With every wall half-way between lattice lines (no particle on a wall) the adjoint coupling's eq. (4)
    term is the mirror wall's: the run equals the box with mirror walls to round-off."""
    dx, h = 0.05, 0.065
    lo, hi = (-0.025, -0.025), (0.475, 0.325)
    f = filling.fill(shapes.box(lo, hi), dx, 2.0 * h)
    gw = filling.ghost_wall(f, kind, "cubic", h)
    walls = [Wall(kind, lo[a], "low", a) for a in range(2)] + [Wall(kind, hi[a], "high", a) for a in range(2)]
    rng = np.random.default_rng(5)
    n = f.x.shape[0]
    kw = dict(correction="kgc", formulation="linear", initial=(1e-4 * rng.standard_normal(n),
                                                                1e-3 * rng.standard_normal((n, 2))))
    dt = 0.5 * h / C0
    mirror = rn.run(f.x, dx * dx, RHO0, C0, "cubic", h, dt, 25, walls=walls, **kw)
    adj = rn.run(f.x, dx * dx, RHO0, C0, "cubic", h, dt, 25, ghosts=gw, ghost_coupling="adjoint", **kw)
    np.testing.assert_allclose(adj["drho"], mirror["drho"], rtol=0, atol=1e-12 * np.abs(mirror["drho"]).max())
    np.testing.assert_allclose(adj["u"], mirror["u"], rtol=0, atol=1e-12 * np.abs(mirror["u"]).max())


def test_adjoint_coupling_needs_ghosts_and_linear_rates():
    f = filling.fill(shapes.box((0, 0), (0.5, 0.5)), 0.05, 0.13)
    gw = filling.ghost_wall(f, "rigid", "cubic", 0.065)
    for kw in (dict(ghosts=gw, formulation="paper"), dict(formulation="linear")):
        with pytest.raises(ConfigError) as e:
            rn.Scheme(f.x, 0.0025, RHO0, C0, "cubic", 0.065, ghost_coupling="adjoint", **kw)
        assert e.value.parameter == "ghost_coupling"
