"""Release ghosts a small fraction of a spacing outside the wall (model/filling.py, "Release ghosts at the wall").

At dx = 0.0556 m the walls x, y = ±1 m of the square [-1, 1]^2 lie 0.986 dx beyond a lattice line: a row of
ghosts sits 0.014 dx outside them, with mirror points about one spacing past the fluid. Those ghosts take the
odd extension through the wall's zero from a point half a spacing inside (p and tangential u odd, normal u even):
exact for fields linear along the normal, against the exact extensions here. The release square at that spacing
then runs to its end with the energy guard quiet and finds its lowest line (the rectangle's exact (1, 1) mode).
"""

import json

import numpy as np
import pytest

from warp_acoustics.command import run_file
from warp_acoustics.model import filling, shapes
from warp_acoustics.physics import modes
from warp_acoustics.physics.kernels import get_kernel

DX = 0.0556
SQUARE = """[scene]
name = "square_release"
dimension = 2
t_end = 0.4

[medium]
c0 = 340.0
rho0 = 1.2

[geometry]
polygon = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]]
wall = "release"

[[pulses]]
center = [-0.62, 0.28]
sigma = 0.12
amplitude = 1.0
"""


def _square(kind, **kw):
    kern = get_kernel("cubic")
    f = filling.fill(shapes.box([-1.0, -1.0], [1.0, 1.0]), DX, kern.radius(1.3 * DX))
    return f, filling.ghost_wall(f, kind, kern, 1.3 * DX, **kw)


def test_release_ghosts_at_the_wall_carry_the_exact_odd_and_even_extensions():
    """Ghosts 0.014 dx beyond x = 1: p = x - 1 (zero on the wall) and u = (0.7, x - 1) extend to p_g = x_g - 1,
    u_g = (0.7, x_g - 1) exactly; the mirror rule's weights there sum to more than 2.5 in absolute value (its
    extrapolation), the new rows' to at most 1 + 2 q."""
    f, gw = _square("release")
    _, old = _square("release", near=0.0)
    a, a_old = gw.matrix(f.x.shape[0]), old.matrix(f.x.shape[0])
    sel = (np.abs(f.normal[:, 0] - 1.0) < 1e-12) & (f.ghost_sd < 0.1 * DX) & ~f.at_corner
    assert sel.sum() >= 10
    p = f.x[:, 0] - 1.0
    u = np.stack([np.full(f.x.shape[0], 0.7), f.x[:, 0] - 1.0], axis=1)
    np.testing.assert_allclose(gw.scalar(a, p)[sel], f.ghost_x[sel, 0] - 1.0, rtol=0, atol=1e-12)
    ug = gw.vector(a, u)[sel]
    np.testing.assert_allclose(ug[:, 0], 0.7, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ug[:, 1], f.ghost_x[sel, 0] - 1.0, rtol=0, atol=1e-12)
    gain_old = np.asarray(abs(a_old).sum(axis=1)).ravel()[sel]
    gain_new = np.asarray(abs(a).sum(axis=1)).ravel()[sel] * np.abs(gw.drho_sign[sel])
    assert gain_old.min() > 2.5 and gain_new.max() < 0.1
    far = f.ghost_sd >= 0.1 * DX                                  # every other ghost keeps the mirror rule
    np.testing.assert_array_equal(gw.drho_sign[far], old.drho_sign[far])
    np.testing.assert_array_equal((a - a_old).tocsr()[np.nonzero(far)[0]].toarray(), 0.0)


def test_rigid_ghosts_are_untouched():
    f, gw = _square("rigid")
    _, old = _square("rigid", near=0.0)
    for name in ("indptr", "indices", "weights", "drho_sign", "u_map", "mirror"):
        np.testing.assert_array_equal(getattr(gw, name), getattr(old, name))


def test_the_near_distance_is_refused_outside_its_range():
    f, _ = _square("rigid")
    with pytest.raises(Exception, match="near"):
        filling.ghost_wall(f, "release", "cubic", 1.3 * DX, near=1.5)


def test_the_release_square_at_the_bad_spacing_runs_and_finds_its_lowest_line(tmp_path):
    """1345 steps (the mirror rule diverged at step 204): bounded, and the (1, 1) line within 5e-3 of the exact
    c0 sqrt(2) / 4 (the scheme's dispersion at 17 points per wavelength of it is about 2e-3)."""
    path = tmp_path / "square.toml"
    path.write_text(SQUARE)
    out = tmp_path / "o"
    assert run_file(str(path), ["--modes", "1", "--dx", str(DX), "--out", str(out), "--quiet", "--no-figures"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "ok"
    exact = modes.rectangle_mode_frequencies((2.0, 2.0), 1, c0=340.0, wall="release")[0]["f_hz"]
    row = m["modes"][0]
    assert row["f_exact_hz"] == pytest.approx(exact, rel=1e-12)
    assert abs(row["f_measured_hz"] / exact - 1.0) < 5e-3, row


def test_the_release_l_room_at_twenty_points_per_wavelength_runs_past_where_it_diverged(tmp_path):
    """examples/l_room_release.toml at dx = 0.05561 m (walls 0.02 dx beyond the ghost row), a 0.2 s record (672
    steps; the mirror rule diverged at step 340): bounded, and the second Dirichlet line (regular at the
    re-entrant corner) within 2 % of the tabulated one."""
    out = tmp_path / "l"
    argv = ["--modes", "2", "--dx", "0.05561", "--t-end", "0.2", "--out", str(out), "--quiet", "--no-figures"]
    assert run_file("examples/l_room_release.toml", argv) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "ok"
    row = m["modes"][1]
    assert row["n"] == 2 and abs(row["f_measured_hz"] / row["f_exact_hz"] - 1.0) < 0.02, row
