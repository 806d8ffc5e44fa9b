"""3D shaped domains: the sphere and closed meshes (model/shapes.py, model/meshes.py), their filling and ghost
mirror at d = 3 (model/filling.py), the spherical room's modes (physics/modes.py) and scenarios/sphere_room.py.

Exact references from physics: sd = |x| - R for the sphere; the zeros of j_l and j_l' from their closed forms
(j_0 = sin x / x: rigid l = 0 is tan x = x, as is release l = 1; rigid l = 1 is tan x = 2 x / (2 - x^2); release
l = 0 is x = n π); the mirror of a ghost across the sphere's tangent plane, x_m = x_g (2 R / |x_g| - 1), and the
interpolated field there (first-order MLS reproduces linear fields); a coarse rigid spherical room's lowest lines
near c0 x'_ln / (2 π R).
"""

import json
import math

import numpy as np
import pytest
import trimesh

from scenarios import sphere_room
from warp_acoustics.errors import ConfigError
from warp_acoustics.model import filling, meshes, shapes
from warp_acoustics.physics import modes
from warp_acoustics.physics.kernels import get_kernel


def _points(n, lo, hi, seed=0):
    return np.random.default_rng(seed).uniform(lo, hi, (n, 3))


def test_the_sphere_answers_inside_distance_closest_point_and_normal_exactly():
    s = shapes.sphere((0.1, -0.2, 0.3), 0.7)
    x = _points(2000, -1.0, 1.0)
    v = x - np.array([0.1, -0.2, 0.3])
    r = np.linalg.norm(v, axis=1)
    np.testing.assert_allclose(s.signed_distance(x), r - 0.7, atol=1e-15)
    np.testing.assert_array_equal(s.contains(x), r <= 0.7)
    np.testing.assert_allclose(s.closest_point(x), np.array([0.1, -0.2, 0.3]) + 0.7 * v / r[:, None], atol=1e-15)
    np.testing.assert_allclose(s.normal(x), v / r[:, None], atol=1e-15)
    assert s.dim == 3
    with pytest.raises(ConfigError, match="centre"):
        shapes.sphere((0.0, 0.0), 1.0)


def test_a_mesh_of_a_sphere_answers_as_the_sphere_within_its_chord_error(tmp_path):
    """An icosphere (5120 faces, read from an STL file): its vertices on the sphere, its faces at most
    R (1 - cos θ) inside it, θ the largest vertex-centroid angle; inside and outside agree beyond that."""
    ico = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    path = tmp_path / "ball.stl"
    path.write_bytes(trimesh.exchange.stl.export_stl(ico))
    m = meshes.mesh(path)
    tri = ico.vertices[ico.faces]
    cen = tri.mean(axis=1)
    sag = 1.0 - np.linalg.norm(cen, axis=1).min()            # the deepest face point: a centroid
    x = _points(4000, -1.3, 1.3, seed=1)
    r = np.linalg.norm(x, axis=1)
    sd = m.signed_distance(x)
    assert np.all(np.abs(sd - (r - 1.0)) <= sag + 1e-12)
    clear = np.abs(r - 1.0) > sag
    np.testing.assert_array_equal(m.contains(x)[clear], r[clear] < 1.0)
    n = m.normal(x[clear & (np.abs(r - 1.0) < 0.3)])
    u = x[clear & (np.abs(r - 1.0) < 0.3)]
    cosang = np.sum(n * u / np.linalg.norm(u, axis=1)[:, None], axis=1)
    assert cosang.min() > math.cos(math.radians(6.0))         # the faces' normals: within a face's angle
    np.testing.assert_allclose(np.linalg.norm(m.closest_point(x), axis=1), 1.0, atol=sag + 1e-12)
    assert m.volume == pytest.approx(ico.volume)


def test_an_open_mesh_and_a_bad_file_are_refused_in_one_line_naming_the_file(tmp_path):
    b = trimesh.creation.box(extents=(1, 1, 1))
    b.update_faces(np.arange(len(b.faces)) != 3)
    path = tmp_path / "open.stl"
    path.write_text(trimesh.exchange.stl.export_stl_ascii(b))
    with pytest.raises(ConfigError) as e:
        meshes.mesh(path)
    assert e.value.parameter == str(path) and "not a closed mesh" in e.value.message
    assert "\n" not in str(e.value)
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nthis is not obj\n")
    with pytest.raises(ConfigError) as e:
        meshes.mesh(bad)
    assert e.value.parameter == str(bad) and "\n" not in str(e.value)
    with pytest.raises(ConfigError, match="no such mesh file"):
        meshes.mesh(tmp_path / "none.ply")


def test_the_zeros_of_j_l_and_j_l_prime_satisfy_their_closed_forms():
    x = modes.spherical_bessel_zeros(0, 4, derivative=True)       # j_0' = -j_1: tan x = x
    np.testing.assert_allclose(np.tan(x), x, rtol=1e-10)
    assert x[0] == pytest.approx(4.493409457909064, rel=1e-13)
    np.testing.assert_allclose(modes.spherical_bessel_zeros(1, 4), x, rtol=1e-13)     # j_1 = 0: the same
    x = modes.spherical_bessel_zeros(1, 4, derivative=True)       # j_1' = 0: tan x = 2 x / (2 - x^2)
    np.testing.assert_allclose(np.tan(x), 2 * x / (2 - x**2), rtol=1e-9)
    assert x[0] == pytest.approx(2.0815759778, rel=1e-9)
    np.testing.assert_allclose(modes.spherical_bessel_zeros(0, 4), np.pi * np.arange(1, 5), rtol=1e-13)
    rows = modes.sphere_mode_frequencies(2.0, 10, c0=340.0, wall="rigid")
    assert [(r["l"], r["n"]) for r in rows] == [(1, 1), (2, 1), (0, 1), (3, 1), (4, 1), (1, 2), (5, 1), (2, 2),
                                                (0, 2), (6, 1)]
    assert [r["multiplicity"] for r in rows] == [2 * r["l"] + 1 for r in rows]
    assert rows[2]["f_hz"] == pytest.approx(340.0 * 4.493409457909064 / (2 * math.pi * 2.0), rel=1e-13)
    rel = modes.sphere_mode_frequencies(1.0, 10, c0=340.0, wall="release")
    assert [(r["l"], r["n"]) for r in rel][:4] == [(0, 1), (1, 1), (2, 1), (0, 2)]
    assert rel[0]["f_hz"] == pytest.approx(170.0, rel=1e-13)      # x = π


@pytest.mark.parametrize("kind", ["rigid", "release"])
def test_the_sphere_ghosts_mirror_across_the_tangent_plane_and_carry_linear_fields(kind):
    """Every ghost's mirror is x_g (2 R / |x_g| - 1), inside the fluid; the ghost wall's A reproduces a linear
    pressure at the mirror, and its maps give, for a rigid wall, u_g = -x_m for the radial u = x and ω × x_m for
    the tangential u = ω × x (normal component odd, tangential even); a release wall the opposite, p odd."""
    radius, dx = 0.5, 0.05
    kern = get_kernel("cubic")
    h = 1.3 * dx
    f = filling.fill(shapes.sphere((0.0, 0.0, 0.0), radius), dx, kern.radius(h))
    gw = filling.ghost_wall(f, kind, kern, h, model="mirror")
    rg = np.linalg.norm(gw.x, axis=1)
    xm = gw.x * (2 * radius / rg - 1.0)[:, None]
    assert gw.x.shape[0] > 1000 and np.all(rg > radius) and np.all(rg < radius + kern.radius(h))
    np.testing.assert_allclose(gw.mirror, xm, atol=1e-12)
    a = gw.matrix(f.x.shape[0])
    grad = np.array([0.3, -0.7, 0.5])
    p = 2.0 + f.x @ grad
    sign = 1.0 if kind == "rigid" else -1.0
    np.testing.assert_allclose(gw.scalar(a, p), sign * (2.0 + xm @ grad), atol=1e-10)
    omega = np.array([0.2, 0.9, -0.4])
    np.testing.assert_allclose(gw.vector(a, f.x), -sign * xm, atol=1e-10)
    np.testing.assert_allclose(gw.vector(a, np.cross(omega, f.x)), sign * np.cross(omega, xm), atol=1e-10)


def test_a_coarse_rigid_spherical_room_finds_its_lowest_lines_near_the_exact_ones(tmp_path):
    """8 points per wavelength of the tenth line, R = 0.5 m, a 0.06 s record: the three lowest lines (l, n) =
    (1, 1), (2, 1), (0, 1) within 3 % (the scheme's dispersion makes them low, most the highest); a release wall's
    lines, a rigid wall's velocity map that ignores the normal, or a flipped normal move them farther or refuse
    the filling."""
    out = tmp_path / "rigid"
    rc = sphere_room.main(["--radius", "0.5", "--c0", "340", "--wall", "rigid", "--ppw", "8", "--t-end", "0.06",
                           "--out", str(out), "--quiet", "--no-figures"])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    exact = modes.sphere_mode_frequencies(0.5, 10, c0=340.0, wall="rigid")
    assert [(r["l"], r["n"]) for r in m["modes"]] == [(e["l"], e["n"]) for e in exact]
    np.testing.assert_allclose([r["f_exact_hz"] for r in m["modes"]], [e["f_hz"] for e in exact], rtol=1e-12)
    errors = [abs(r["f_measured_hz"] / r["f_exact_hz"] - 1.0) for r in m["modes"]]
    assert m["worst_mode_error_rel"] == pytest.approx(max(errors))
    assert max(errors[:3]) < 0.03, errors
