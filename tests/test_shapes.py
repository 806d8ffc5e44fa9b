"""Shaped domains (model/shapes.py) and their filling with interpolated wall ghosts (model/filling.py).

Against geometry worked by hand: the distances, closest points and normals of a disc, an L-shaped
room and a room with a hole; the filling's cover of every fluid particle's support, the mirror
points at the ghosts' depth across the local surface, the mirror wall on a straight lattice wall,
and the interpolated ghosts of an exact disc mode.
"""

import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from warp_acoustics.errors import ConfigError
from warp_acoustics.model import filling, shapes
from warp_acoustics.physics import modes

DX, H = 0.05, 1.3 * 0.05
RADIUS = 2.0 * H            # cubic spline support
L_SHAPE = [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]


def l_room():
    return shapes.polygon(np.array(L_SHAPE, dtype=float) * 0.5)


def wedge():
    """A triangle with a 16.7 degree corner at the origin (sharper than a right angle)."""
    return shapes.polygon([[0.0, 0.0], [2.0, 0.0], [2.0, 0.6]])


def test_disc_distance_closest_point_and_normal_are_exact():
    d = shapes.disc((0.2, -0.1), 1.0)
    x = np.array([[0.2, 0.9], [1.7, -0.1], [0.2 + 0.6, -0.1 + 0.8], [0.5, 0.3]])
    np.testing.assert_allclose(d.signed_distance(x), [0.0, 0.5, 0.0, 0.5 - 1.0], atol=1e-15)
    np.testing.assert_allclose(d.closest_point(x)[1], [1.2, -0.1], atol=1e-15)
    np.testing.assert_allclose(d.normal(x)[2], [0.6, 0.8], atol=1e-15)
    np.testing.assert_allclose(d.normal(x)[3], [0.6, 0.8], atol=1e-15)
    assert d.contains(x).tolist() == [True, False, True, True]


def test_polygon_with_a_re_entrant_corner_and_a_hole():
    lr = l_room()
    x = np.array([[0.6, 0.9], [0.2, 0.3], [0.25, 1.2], [1.2, 0.25], [0.45, 0.45]])
    # in the notch beside the re-entrant corner (0.5, 0.5), and the others' nearest walls, by hand
    np.testing.assert_allclose(lr.signed_distance(x), [0.1, -0.2, 0.2, 0.2, -math.sqrt(0.005)], atol=1e-14)
    np.testing.assert_allclose(lr.closest_point(x[:1]), [[0.5, 0.9]], atol=1e-14)
    np.testing.assert_allclose(lr.normal(x[:4]), [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [1.0, 0.0]], atol=1e-14)
    np.testing.assert_allclose(lr.normal(x[4:]), [[math.sqrt(0.5)] * 2], atol=1e-14)      # towards the corner
    holed = shapes.polygon([[0, 0], [1, 0], [1, 1], [0, 1]], holes=[[[0.4, 0.4], [0.6, 0.4], [0.6, 0.6], [0.4, 0.6]]])
    y = np.array([[0.5, 0.5], [0.5, 0.35], [0.3, 0.5]])
    np.testing.assert_allclose(holed.signed_distance(y), [0.1, -0.05, -0.1], atol=1e-14)
    np.testing.assert_allclose(holed.normal(y[1:2]), [[0.0, 1.0]], atol=1e-14)    # outward = into the hole
    corners = {tuple(np.round(c, 12)) for c in lr.corners()[0]}
    assert corners == {(0, 0), (1, 0), (1, 0.5), (0.5, 1), (0, 1)}                   # not the re-entrant (0.5, 0.5)


def test_a_disc_in_a_union_is_the_exact_disc_to_its_sagitta():
    exact = shapes.disc((0.0, 0.0), 1.0)
    poly = shapes.union(exact, segments=1024)
    rng = np.random.default_rng(1)
    x = rng.uniform(-1.2, 1.2, (400, 2))
    sag = 1.0 - math.cos(math.pi / 1024)
    assert np.abs(poly.signed_distance(x) - exact.signed_distance(x)).max() < 1.01 * sag
    far = np.abs(exact.signed_distance(x)) > 0.05
    assert np.abs(poly.normal(x[far]) - exact.normal(x[far])).max() < 1.01 * math.pi / 1024    # a chord's tilt
    room = shapes.difference(shapes.box((-1, -1), (1, 1)), shapes.disc((0, 0), 0.3))
    assert room.signed_distance(np.array([[0.0, 0.0], [0.0, 0.5]])) == pytest.approx([0.3, -0.2], abs=1e-5)


@pytest.mark.parametrize("make, field", [
    (lambda: shapes.polygon([[0, 0], [1, 1], [1, 0], [0, 1]]), "polygon"),          # a bow tie crosses itself
    (lambda: shapes.polygon([[0, 0], [1, 0]]), "polygon"),
    (lambda: shapes.polygon([[0, 0], [1, 0], [1, 1]], holes=[[[2, 2], [3, 2], [3, 3]]]), "polygon"),
    (lambda: filling.fill(shapes.box((0, 0), (1, 0.1)), DX, RADIUS), "dx"),          # thinner than a support
    (lambda: filling.fill(shapes.union(shapes.box((0, 0), (0.5, 0.5)), shapes.box((0.5, 0.2), (1.0, 0.3)),
                                       shapes.box((1.0, 0), (1.5, 0.5))), DX, RADIUS), "dx"),   # a thin neck
    (lambda: shapes.disc((0, 0), 0.0), "radius"),
])
def test_bad_geometry_is_refused_naming_the_parameter(make, field):
    with pytest.raises(ConfigError) as e:
        make()
    assert e.value.parameter == field
    assert "\n" not in str(e.value)


def _all_lattice(dom, margin):
    lo, hi = dom.bounds()
    return filling.lattice(np.asarray(lo) - margin, np.asarray(hi) + margin, DX)


@pytest.mark.parametrize("make", [lambda: shapes.disc((0.013, -0.007), 0.6), l_room, wedge])
def test_every_fluid_particle_sees_fluid_or_ghosts_in_its_whole_support(make):
    """No gap: each lattice point within one support of a fluid particle is a fluid particle or a ghost."""
    dom = make()
    f = filling.fill(dom, DX, RADIUS)
    grid = _all_lattice(dom, 2 * RADIUS)
    near = cKDTree(grid).query_ball_point(f.x, RADIUS * (1 - 1e-9))
    need = np.unique(np.concatenate([np.asarray(a) for a in near]))
    have = cKDTree(np.concatenate([f.x, f.ghost_x]))
    dist, _ = have.query(grid[need])
    assert dist.max() < 1e-9 * DX
    assert f.x.shape[0] == np.count_nonzero(dom.signed_distance(grid) <= 1e-7 * RADIUS)


@pytest.mark.parametrize("make", [lambda: shapes.disc((0.013, -0.007), 0.6), l_room, wedge])
def test_every_ghost_has_a_mirror_in_the_fluid_at_its_depth(make):
    """Each mirror point lies in the fluid, no farther from the ghost's surface point than the ghost; on a face
    (away from corners) it is the ghost reflected in the local tangent: x_m = x_g - 2 sd n with n the surface
    normal at the closest point, so sd(x_m) = -sd(x_g) and the closest points agree."""
    dom = make()
    f = filling.fill(dom, DX, RADIUS)
    sd_m = dom.signed_distance(f.mirror)
    assert sd_m.max() <= 1e-7 * RADIUS
    r_g = np.linalg.norm(f.ghost_x - f.closest, axis=1)
    r_m = np.linalg.norm(f.mirror - f.closest, axis=1)
    assert np.all(r_m <= r_g * (1 + 1e-12))
    far = ~f.at_corner
    for c in dom.corners()[0]:
        far &= np.linalg.norm(f.ghost_x - c, axis=1) > 2 * RADIUS
    if make is wedge:     # where the wedge is thicker than a support: its width is 0.3 times the distance to the tip
        far &= np.linalg.norm(f.ghost_x, axis=1) > 2 * RADIUS / 0.3
    assert np.count_nonzero(far) > 50
    np.testing.assert_allclose(sd_m[far], -f.ghost_sd[far], atol=1e-12)
    np.testing.assert_allclose(dom.closest_point(f.mirror[far]), f.closest[far], atol=1e-12)


def test_corner_ghosts_are_mirrored_through_the_corner_and_sharp_ones_stay_inside():
    f = filling.fill(l_room(), DX, RADIUS)
    assert np.count_nonzero(f.at_corner) > 0
    np.testing.assert_allclose(f.mirror[f.at_corner], 2 * f.closest[f.at_corner] - f.ghost_x[f.at_corner], atol=1e-14)
    np.testing.assert_array_equal(f.maps[f.at_corner], -np.eye(2)[None].repeat(np.count_nonzero(f.at_corner), 0))
    w = filling.fill(wedge(), 0.02, 2.6 * 0.02)
    tip = np.linalg.norm(w.closest, axis=1) < 0.1
    assert np.count_nonzero(tip) > 0
    assert w.domain.signed_distance(w.mirror[tip]).max() <= 0.0
    rows = filling.ghost_wall(w, "rigid", "cubic", 1.3 * 0.02)
    assert np.all(np.diff(rows.indptr) > 0)


@pytest.mark.parametrize("kind", ["rigid", "release"])
def test_on_straight_lattice_walls_each_ghost_is_its_mirror_particle_alone(kind):
    """A box with one wall on a lattice line and one half-way: every ghost row is one fluid particle, weight 1,
    the lattice point mirrored in the wall(s) (index arithmetic), with the box's mirror signs."""
    dom = shapes.box((0.0, 0.0), (0.475, 0.35))
    f = filling.fill(dom, DX, RADIUS)
    gw = filling.ghost_wall(f, kind, "cubic", H)
    assert np.all(np.diff(gw.indptr) == 1) and np.all(gw.weights == 1.0)
    k = np.rint(f.ghost_x / DX).astype(int)
    hi = np.array([9.5, 7.0])        # the walls in spacings: 0 and 9.5 along x, 0 and 7 along y
    mk = np.where(k < 0, -k, np.where(k > hi, np.rint(2 * hi - k).astype(int), k))
    got = np.rint(f.x[gw.indices] / DX).astype(int)
    np.testing.assert_array_equal(got, mk)
    outside = (k < 0) | (k > hi)
    flips = outside.sum(axis=1)
    if kind == "rigid":
        np.testing.assert_array_equal(gw.drho_sign, 1.0)
        expect_u = np.where(outside, -1.0, 1.0)
    else:
        np.testing.assert_array_equal(gw.drho_sign, (-1.0) ** flips)
        expect_u = np.where(flips[:, None] == 2, -1.0, np.where(outside, 1.0, -1.0))   # corners: (-1) (-1) per wall
    np.testing.assert_allclose(np.einsum("gaa->ga", gw.u_map), expect_u, atol=1e-14)
    np.testing.assert_allclose(gw.u_map[:, 0, 1], 0.0, atol=1e-14)     # normals from GEOS's closest points


@pytest.mark.parametrize("kind", ["rigid", "release"])
def test_ghosts_of_an_exact_disc_mode_carry_its_mirror_image(kind):
    """p = J_m(z r / R) cos m θ of a disc mode, u = ∇p (a smooth field with ∂p/∂r = 0 or p = 0 at the wall):
    the mirror model's ghosts equal the field at the mirror point with the wall's sign to O(dx^2) — against
    the exact p(x_m) and u(x_m), and the rule: rigid p_g = p(x_m), u_g·n = -u(x_m)·n; release p_g = -p(x_m)."""
    R, dx = 1.0, 0.04
    row = [r for r in modes.disc_mode_zeros(kind, 10) if r["m"] == 2][0]
    dom = shapes.disc((0.0, 0.0), R)
    f = filling.fill(dom, dx, 2.6 * dx)
    gw = filling.ghost_wall(f, kind, "cubic", 1.3 * dx)
    a = gw.matrix(f.x.shape[0])
    shape = lambda x: modes.disc_mode_shape(2, row["z"], R, x, phase=0.3)  # noqa: E731

    def grad(x, e=1e-6):
        return np.stack([(shape(x + e * np.eye(2)[k]) - shape(x - e * np.eye(2)[k])) / (2 * e) for k in range(2)], 1)

    p_g = gw.scalar(a, shape(f.x))
    u_g = gw.vector(a, grad(f.x))
    sign = 1.0 if kind == "rigid" else -1.0
    rg = np.linalg.norm(f.ghost_x, axis=1)
    x_m = f.ghost_x * ((2 * R - rg) / rg)[:, None]           # the ghost reflected in the circle's tangent, by hand
    p_m, u_m = shape(x_m), grad(x_m)
    scale = np.abs(shape(f.x)).max()
    assert np.abs(p_g - sign * p_m).max() < 0.02 * scale
    n = f.ghost_x / rg[:, None]
    un_g, un_m = np.sum(u_g * n, 1), np.sum(u_m * n, 1)
    ut_g, ut_m = u_g - un_g[:, None] * n, u_m - un_m[:, None] * n
    gscale = np.abs(grad(f.x)).max()
    assert np.abs(un_g + sign * un_m).max() < 0.05 * gscale
    assert np.abs(ut_g - sign * ut_m).max() < 0.05 * gscale
    # first-order MLS: a linear field is interpolated exactly at every mirror point
    lin = 0.3 + 1.7 * f.x[:, 0] - 0.6 * f.x[:, 1]
    np.testing.assert_allclose(a @ lin, 0.3 + 1.7 * x_m[:, 0] - 0.6 * x_m[:, 1], atol=1e-12)
    assert np.abs(p_g).max() > 0.1 * scale
