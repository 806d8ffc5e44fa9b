"""Scene files with a [geometry] polygon (io/scene_file.py, scenes/modal.py, ``warp-acoustics run FILE --modes N``).

The file is data: a polygon, its holes and its wall are read and checked, and bad geometry is refused in one line
naming the file and the key. A polygon that is a box runs as the box file with four mirror walls (to round-off).
A short run of the rigid L-shaped room finds its lowest lines near the tabulated Neumann eigenvalues
(physics/modes.py), and the release room's lowest line near the Dirichlet one: a sign flipped in the ghosts, the
walls swapped, or a wrong map at the corners moves them by far more than the scheme's own error at this coarse
spacing.
"""

import json

import numpy as np
import pytest

from warp_acoustics.command import run_file
from warp_acoustics.io.scene_file import load
from warp_acoustics.model.config import SolverConfig
from warp_acoustics.model.filling import GhostWall
from warp_acoustics.physics import modes

HEAD = '[scene]\nname = "g"\ndimension = 2\nt_end = 0.01\n'
L_POLYGON = "[[0.0, 0.0], [0.0, -1.0], [-1.0, -1.0], [-1.0, 1.0], [1.0, 1.0], [1.0, 0.0]]"
PULSE = '[[pulses]]\ncenter = [-0.5, 0.5]\nsigma = 0.12\namplitude = 1.0\n'


def _geometry(body):
    return HEAD + "[geometry]\n" + body + PULSE


def test_the_example_l_rooms_parse_into_a_shaped_room_built_at_the_runs_spacing():
    for wall in ("rigid", "release"):
        f = load(f"examples/l_room_{wall}.toml")
        assert f.scene is None and f.build is not None and f.dim == 2 and f.name == f"l_room_{wall}"
        sc = f.build(SolverConfig(dx=0.1, h_ratio=1.3), n_modes=5)
        (gw,) = sc.walls
        assert isinstance(gw, GhostWall) and gw.kind == wall
        # the lattice points of the closed L at 0.1 m (those on the walls are fluid): 21^2 less the cut 10^2
        assert sc.particles.n == 21**2 - 10**2
        assert not np.any((sc.particles.x[:, 0] > 1e-9) & (sc.particles.x[:, 1] < -1e-9))   # the cut quadrant
        # the L is recognised in the file's orientation: its tabulated lines are the exact ones
        assert sc.params["exact_modes"] == modes.l_shape_mode_frequencies(2.0, 340.0, wall)
        assert len(sc.probes) == 24


BAD = [
    ("bow-tie (self-intersecting)", _geometry('polygon = [[0, 0], [1, 1], [1, 0], [0, 1]]\nwall = "rigid"\n'),
     "geometry.polygon"),
    ("two vertices", _geometry('polygon = [[0, 0], [1, 1]]\nwall = "rigid"\n'), "geometry.polygon"),
    ("a vertex with three numbers", _geometry('polygon = [[0, 0], [1, 0, 2], [1, 1]]\nwall = "rigid"\n'),
     "geometry.polygon"),
    ("a boolean coordinate", _geometry('polygon = [[0, 0], [1, true], [1, 1]]\nwall = "rigid"\n'),
     "geometry.polygon"),
    ("a string for the polygon", _geometry('polygon = "L"\nwall = "rigid"\n'), "geometry.polygon"),
    ("a hole of two points", _geometry(f'polygon = {L_POLYGON}\nholes = [[[0.5, 0.5], [0.6, 0.6]]]\n'
                                       'wall = "rigid"\n'), "geometry.holes"),
    ("an unknown wall", _geometry(f'polygon = {L_POLYGON}\nwall = "soft"\n'), "geometry.wall"),
    ("no wall", _geometry(f'polygon = {L_POLYGON}\n'), "geometry.wall"),
    ("no polygon", _geometry('wall = "rigid"\n'), "geometry.polygon"),
    ("a mesh key (3D, not read here)", _geometry(f'polygon = {L_POLYGON}\nwall = "rigid"\nmesh = "room.stl"\n'),
     "geometry.mesh"),
    ("dimension 3", HEAD.replace("dimension = 2", "dimension = 3") + f'[geometry]\npolygon = {L_POLYGON}\n'
     'wall = "rigid"\n', "scene.dimension"),
    ("a [domain] beside it", _geometry(f'polygon = {L_POLYGON}\nwall = "rigid"\n')
     + "[domain]\nlo = [0.0, 0.0]\nhi = [1.0, 1.0]\n", "domain"),
    ("a pulse in the cut quadrant", HEAD + f'[geometry]\npolygon = {L_POLYGON}\nwall = "rigid"\n'
     '[[pulses]]\ncenter = [0.5, -0.5]\nsigma = 0.1\namplitude = 1.0\n', "pulses[0].center"),
    ("a room thinner than a kernel support at the file's dx",
     _geometry('polygon = [[0, 0], [2, 0], [2, 0.05], [0, 0.05]]\nwall = "rigid"\n').replace(
         "center = [-0.5, 0.5]", "center = [1.0, 0.025]") + "[method]\ndx = 0.02\n", "geometry.polygon"),
    ("two rooms joined by a passage narrower than a kernel support", _geometry(
        'polygon = [[0, 0], [1, 0], [1, 0.48], [2, 0.48], [2, 0], [3, 0], [3, 1], [2, 1], [2, 0.52], [1, 0.52], '
        '[1, 1], [0, 1]]\nwall = "rigid"\n').replace("center = [-0.5, 0.5]", "center = [0.5, 0.5]")
     + "[method]\ndx = 0.05\n", "geometry.polygon"),
]


@pytest.mark.parametrize("what, body, key", BAD, ids=[b[0] for b in BAD])
def test_bad_geometry_is_refused_in_one_line_naming_the_file_and_key(tmp_path, capsys, what, body, key):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    assert run_file(str(path), ["--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {path}: {key}:"), err
    assert "Traceback" not in err[0] and not (tmp_path / "o" / "metrics.json").exists()


def test_modes_below_one_are_refused_naming_the_flag(tmp_path, capsys):
    assert run_file("examples/l_room_rigid.toml", ["--modes", "0", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --modes: must be an integer >= 1"), err


BOX_METHOD = ('[method]\ndx = 0.05\nh_ratio = 1.3\ncorrection = "kgc"\nformulation = "linear"\ndiffusion = 0.1\n'
              'diffusion_form = "antuono"\ncfl = 1.2\nprecision = "float64"\ndevice = "cpu"\n')


def run_sorted(tmp_path, name: str, body: str) -> tuple:
    """(positions, p, velocity) of the scene file ``body`` run into tmp_path/name, its particles sorted by position
    (two files that fill the same set in another order compare element by element)."""
    path = tmp_path / f"{name}.toml"
    path.write_text(body)
    assert run_file(str(path), ["--out", str(tmp_path / name), "--quiet", "--no-figures"]) == 0
    r = np.load(tmp_path / name / "result.npz")
    order = np.lexsort(r["positions"].T)
    return r["positions"][order], r["p"][order], r["velocity"][order]


@pytest.mark.parametrize("kind", ["rigid", "release"])
def test_a_polygon_that_is_a_box_runs_as_the_box_file_with_mirror_walls(tmp_path, kind):
    """x = 0.475 m half-way between lattice lines, the other walls on them: the interpolated ghosts are the
    mirror walls' images, so the two files' runs agree to round-off."""
    lx, ly = 0.475, 0.35
    head = HEAD.replace("t_end = 0.01", "t_end = 0.006")
    pulse = '[[pulses]]\ncenter = [0.21, 0.16]\nsigma = 0.06\namplitude = 1.0\n'
    poly = head + f'[geometry]\npolygon = [[0, 0], [{lx}, 0], [{lx}, {ly}], [0, {ly}]]\nwall = "{kind}"\n' + pulse
    walls = "".join(f'[[boundaries.walls]]\nkind = "{kind}"\nposition = {pos}\nside = "{side}"\naxis = "{axis}"\n'
                    for pos, side, axis in ((0.0, "low", "x"), (lx, "high", "x"), (0.0, "low", "y"),
                                            (ly, "high", "y")))
    box = head + f"[domain]\nlo = [0.0, 0.0]\nhi = [{lx}, {ly}]\n" + pulse + "[boundaries]\n" + walls
    out = {name: run_sorted(tmp_path, name, body + BOX_METHOD) for name, body in (("poly", poly), ("box", box))}
    np.testing.assert_array_equal(out["poly"][0], out["box"][0])
    p_box = out["box"][1]
    assert np.abs(p_box).max() > 0.05                          # the pulse has moved and reflected
    np.testing.assert_allclose(out["poly"][1], p_box, rtol=0, atol=1e-12 * np.abs(p_box).max())
    np.testing.assert_allclose(out["poly"][2], out["box"][2], rtol=0, atol=1e-12 * np.abs(out["box"][2]).max())


def _l_room(tmp_path, wall, argv):
    out = tmp_path / wall
    assert run_file(f"examples/l_room_{wall}.toml", [*argv, "--out", str(out), "--quiet", "--no-figures"]) == 0
    return json.loads((out / "metrics.json").read_text())


def test_a_coarse_rigid_l_room_finds_its_lowest_lines_near_the_tabulated_ones(tmp_path):
    """dx = 0.09 m (about 21 points per wavelength of the fifth eigenvalue, 56 of the first), a 0.6 s record: the
    four lowest lines within 3 % (the scheme's dispersion and the re-entrant corner's error at this spacing are
    below 2 %); a flipped ghost sign, release ghosts or a wrong corner map move the lowest ones by far more."""
    m = _l_room(tmp_path, "rigid", ["--modes", "6", "--t-end", "0.6"])
    rows = m["modes"]
    assert len(rows) == 6 and all("f_exact_hz" in r for r in rows[:4]) and "f_exact_hz" not in rows[4]
    exact = modes.l_shape_mode_frequencies(2.0, 340.0, "rigid")
    assert [r["f_exact_hz"] for r in rows[:4]] == pytest.approx([e["f_hz"] for e in exact], rel=1e-12)
    errors = [abs(r["f_measured_hz"] / r["f_exact_hz"] - 1.0) for r in rows[:4]]
    assert m["worst_mode_error_rel"] == pytest.approx(max(errors))
    assert max(errors) < 0.03, rows
    assert not any("line_of" in r for r in rows[:4])                    # each known line has a line of its own
    assert rows[3]["f_measured_hz"] < rows[4]["f_measured_hz"] < rows[5]["f_measured_hz"]   # counted from below
    assert m["status"] == "ok"


@pytest.fixture(scope="module")
def release_room(tmp_path_factory):
    return _l_room(tmp_path_factory.mktemp("release"), "release", ["--modes", "3", "--t-end", "0.4"])


def test_a_coarse_release_l_room_finds_its_second_and_third_lines_near_the_tabulated_ones(release_room):
    """dx = 0.055 m, a 0.4 s record: the second and third Dirichlet lines (eigenfunctions regular at the re-entrant
    corner) within 2 %; a flipped ghost sign (rigid ghosts) or a wrong corner map moves them by more."""
    rows = release_room["modes"]
    assert [r["n"] for r in rows] == [1, 2, 3] and release_room["status"] == "ok"
    errors = [abs(r["f_measured_hz"] / r["f_exact_hz"] - 1.0) for r in rows]
    assert max(errors[1:]) < 0.02, rows


@pytest.mark.xfail(strict=True, reason="the release wall's re-entrant corner damps the lowest Dirichlet mode "
                   "(singular there) out of the record: docs/shaped_domains.md")
def test_a_coarse_release_l_room_finds_its_lowest_line_near_the_tabulated_one(release_room):
    row = release_room["modes"][0]
    assert abs(row["f_measured_hz"] / row["f_exact_hz"] - 1.0) < 0.04, row


def test_a_room_without_known_lines_gets_its_lowest_lines_counted_from_below(tmp_path):
    """A pentagon: no exact values, so the rows are measured lines only, lowest first, and no worst error."""
    path = tmp_path / "pentagon.toml"
    path.write_text(HEAD.replace("t_end = 0.01", "t_end = 0.3") + "[geometry]\npolygon = [[0, 0], [2, 0], [2.3, 1.2], "
                    '[1, 2], [-0.3, 1.2]]\nwall = "rigid"\n' + PULSE.replace("[-0.5, 0.5]", "[0.6, 0.7]")
                    + "[method]\ndx = 0.1\n")
    out = tmp_path / "o"
    assert run_file(str(path), ["--modes", "4", "--out", str(out), "--quiet", "--no-figures"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    f = [r["f_measured_hz"] for r in m["modes"]]
    assert [set(r) for r in m["modes"]] == [{"f_measured_hz"}] * 4 and "worst_mode_error_rel" not in m
    # the lowest rigid line of a room about 2 m across lies near c0 / (2 x 2 m) = 85 Hz: not below 40, not above 170
    assert f == sorted(f) and 40.0 < f[0] < 170.0 and len(set(f)) == 4
