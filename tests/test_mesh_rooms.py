"""3D shaped rooms from closed triangle meshes (model/meshes.py, io/scene_file.py's [geometry] mesh, scenes/modal.py).

A mesh that is a box runs as the box file with six mirror walls (to round-off): its edges and vertices take the
two and three mirrors in turn (model/filling.py's kink rule), its faces the mirror. The example box room's lowest
lines lie near the box's exact ones. Bad meshes are refused in one line naming the file and the key.
"""

import json

import numpy as np
import pytest
import trimesh

from test_scene_file_geometry import BOX_METHOD, run_sorted
from warp_acoustics.command import run_file
from warp_acoustics.physics import modes

HEAD = '[scene]\nname = "m"\ndimension = 3\nt_end = 0.004\n'


def _box_stl(path, size):
    b = trimesh.creation.box(extents=size)
    b.apply_translation(np.asarray(size) / 2.0)
    path.write_text(trimesh.exchange.stl.export_stl_ascii(b))


@pytest.mark.parametrize("kind", ["rigid", "release"])
def test_a_mesh_that_is_a_box_runs_as_the_box_file_with_mirror_walls(tmp_path, kind):
    """x = 0.275 m half-way between lattice lines, the other walls on them: every ghost is a mirror image (faces:
    one mirror, edges: two, vertices: three), so the two files' runs agree to round-off."""
    size = (0.275, 0.25, 0.2)
    _box_stl(tmp_path / "box.stl", size)
    pulse = '[[pulses]]\ncenter = [0.12, 0.11, 0.085]\nsigma = 0.05\namplitude = 1.0\n'
    mesh = HEAD + f'[geometry]\nmesh = "box.stl"\nwall = "{kind}"\n' + pulse
    walls = "".join(f'[[boundaries.walls]]\nkind = "{kind}"\nposition = {pos}\nside = "{side}"\naxis = "{axis}"\n'
                    for axis, length in zip("xyz", size) for pos, side in ((0.0, "low"), (length, "high")))
    box = HEAD + f"[domain]\nlo = [0.0, 0.0, 0.0]\nhi = {list(size)}\n" + pulse + "[boundaries]\n" + walls
    out = {name: run_sorted(tmp_path, name, body + BOX_METHOD) for name, body in (("mesh", mesh), ("box", box))}
    np.testing.assert_array_equal(out["mesh"][0], out["box"][0])
    p_box = out["box"][1]
    assert np.abs(p_box).max() > 0.05                          # the pulse has moved and reached the walls
    np.testing.assert_allclose(out["mesh"][1], p_box, rtol=0, atol=1e-12 * np.abs(p_box).max())
    np.testing.assert_allclose(out["mesh"][2], out["box"][2], rtol=0, atol=1e-12 * np.abs(out["box"][2]).max())


def test_the_example_box_room_finds_its_lowest_lines_near_the_boxs(tmp_path):
    """examples/room_box.toml (1.2 x 0.9 x 0.7 m, rigid) at its coarse dx and a short record: the three lowest
    lines (141.7, 188.9, 236.1 Hz) within 3 %; a flipped sign (release for rigid) or an axis mixed up moves them
    by 20 % and more."""
    out = tmp_path / "box"
    argv = ["--modes", "3", "--t-end", "0.06", "--out", str(out), "--quiet", "--no-figures"]
    assert run_file("examples/room_box.toml", argv) == 0
    m = json.loads((out / "metrics.json").read_text())
    exact = modes.rectangle_mode_frequencies((1.2, 0.9, 0.7), 3, c0=340.0, wall="rigid")
    assert [(r["m"], r["n"], r["q"]) for r in m["modes"]] == [(1, 0, 0), (0, 1, 0), (1, 1, 0)]
    np.testing.assert_allclose([r["f_exact_hz"] for r in m["modes"]], [e["f_hz"] for e in exact], rtol=1e-12)
    errors = [abs(r["f_measured_hz"] / r["f_exact_hz"] - 1.0) for r in m["modes"]]
    assert max(errors) < 0.03, errors


BAD = [
    ("an open mesh", "open", "is not a closed mesh"),
    ("a file that is no mesh", "garbage", "is not a readable triangle mesh"),
    ("a missing file", "missing", "no such mesh file"),
    ("a room thinner than a kernel support", "thin", "nowhere thicker than the kernel support"),
]


@pytest.mark.parametrize("what, how, says", BAD, ids=[b[0] for b in BAD])
def test_bad_meshes_are_refused_in_one_line_naming_the_file_and_key(tmp_path, capsys, what, how, says):
    stl = tmp_path / "room.stl"
    if how == "open":
        b = trimesh.creation.box(extents=(1, 1, 1))
        b.update_faces(np.arange(len(b.faces)) != 0)
        stl.write_text(trimesh.exchange.stl.export_stl_ascii(b))
    elif how == "garbage":
        stl.write_text("solid nothing\nthis is not a facet\n")
    elif how == "thin":
        _box_stl(stl, (1.0, 1.0, 0.04))
    body = HEAD + '[geometry]\nmesh = "room.stl"\nwall = "rigid"\n' + BOX_METHOD
    path = tmp_path / "bad.toml"
    path.write_text(body)
    assert run_file(str(path), ["--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {path}: geometry.mesh:"), err
    assert says in err[0] and "room.stl" in err[0], err
    assert "Traceback" not in err[0] and not (tmp_path / "o" / "metrics.json").exists()
