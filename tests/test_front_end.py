"""The one front end of every scene (cli.main): what it refuses before the set-up, and what it says at the end.

Issue 25: an ``--out`` that cannot be written is refused in one line before the scene is built or a
step is taken, for every kind of scene and for scene files; a finished run's folder is not overwritten
without ``--overwrite``; the summary leaves out an error line with nothing measured; the resume hint
is spelled as a fresh shell types it.
"""

from __future__ import annotations

import contextlib
import io
import json
from types import SimpleNamespace

import numpy as np
import pytest

from scenarios import one_way, periodic_pulse
from warp_acoustics import cli, command
from warp_acoustics.io import files

FAST_1D = ["--t-end", "0.01", "--quiet", "--no-figures"]
FAST_2D = ["--dim", "2", "--dx", "0.1", "--t-end", "0.001", "--quiet", "--no-figures"]


def _unwritable(tmp_path, how: str) -> str:
    if how == "proc":
        return "/proc/warp_acoustics_out/run"  # root may write almost anywhere, but not there
    path = tmp_path / "a_file"
    path.write_text("x")
    return str(path) if how == "file" else str(path / "sub")


def _main(kind, argv):
    """(status, stderr lines, how many times the scene was built) of a command-line run."""
    built = []
    module = one_way if kind == "plane_wave" else periodic_pulse

    def build(args, config):
        built.append(1)
        return module.build(args, config)

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = cli.main(module.NAME, "test", module.add_arguments, build, argv, kind=kind,
                          method_defaults=getattr(module, "method_defaults", None))
    return status, err.getvalue().strip().splitlines(), len(built)


@pytest.mark.parametrize("kind", ["plane_wave", "field"])
@pytest.mark.parametrize("how", ["proc", "file", "below_file"])
def test_an_out_that_cannot_be_written_is_refused_before_the_scene_is_built(kind, how, tmp_path):
    out = _unwritable(tmp_path, how)
    status, lines, built = _main(kind, (FAST_1D if kind == "plane_wave" else FAST_2D) + ["--out", out])
    assert status == cli.EXIT_BAD_INPUT and len(lines) == 1, lines
    assert lines[0].startswith("error: --out: cannot write to"), lines
    assert built == 0  # refused before the set-up (and so before the first step)


@pytest.mark.parametrize("path", ["examples/one_way.toml", "examples/room_2d.toml"])
def test_a_scene_file_with_an_out_that_cannot_be_written_is_refused(path, monkeypatch):
    def no_set_up(*args, **kwargs):
        raise AssertionError("the scene was set up before --out was checked")

    monkeypatch.setattr(cli, "configure", no_set_up)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = command.main(["run", path, "--out", "/proc/warp_acoustics_out", "--quiet"])
    lines = err.getvalue().strip().splitlines()
    assert status == cli.EXIT_BAD_INPUT and len(lines) == 1, lines
    assert lines[0].startswith("error: --out: cannot write to"), lines


@pytest.mark.parametrize("kind", ["plane_wave", "field"])
def test_a_finished_run_is_not_overwritten_without_the_flag(kind, tmp_path):
    out = tmp_path / "run"
    fast = FAST_1D if kind == "plane_wave" else FAST_2D
    assert _main(kind, fast + ["--out", str(out)])[0] == cli.EXIT_OK
    stamp = (out / "metrics.json").read_bytes()
    status, lines, built = _main(kind, fast + ["--out", str(out)])
    assert status == cli.EXIT_BAD_INPUT and len(lines) == 1, lines
    assert lines[0].startswith("error: --out:") and str(out) in lines[0] and "--overwrite" in lines[0], lines
    assert built == 0 and (out / "metrics.json").read_bytes() == stamp  # nothing built, nothing touched
    assert _main(kind, fast + ["--out", str(out), "--overwrite"])[0] == cli.EXIT_OK


@pytest.mark.parametrize("status", ["interrupted", "diverged"])
def test_a_folder_of_a_run_that_did_not_finish_is_not_refused(status, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "metrics.json").write_text(json.dumps({"status": status}))
    assert _main("plane_wave", FAST_1D + ["--out", str(out)])[0] == cli.EXIT_OK


def _result(rms, n_points, max_error=None):
    metrics = dict(n_particles=10, n_steps=1, dt=1e-3, neighbours_per_particle=4.0, structure="band", search="allpairs",
                   rms_error_rel=rms, max_error_rel=rms if max_error is None else max_error, wall_time_s=0.1,
                   particle_steps_per_s=100.0, compile_time_s=0.0, setup_time_s=0.0, n_error_points=n_points,
                   error_region="none: no exact solution")
    return SimpleNamespace(metrics=metrics, scene=SimpleNamespace(p_ref=1.0), probes=None)


@pytest.mark.parametrize("rms, n_points, shown", [
    (float("nan"), 0, False),    # refraction: no error region
    (float("nan"), 12, False),   # nothing measured
    (None, 5, False),            # null in metrics.json
    (2.5e-3, 12, True),
    (float("inf"), 12, True),    # a blown-up error is said
])
def test_the_summary_leaves_out_an_error_with_nothing_measured(rms, n_points, shown, tmp_path):
    lines = cli.summary_lines("s", _result(rms, n_points), tmp_path, [], figures=False)
    assert any("rms error" in line for line in lines) == shown, lines
    assert not any("nan" in line for line in lines), lines


@pytest.mark.parametrize("key", ["worst_mode_error_rel", "max_mode_rel_error"])  # disc_room's, room_modes'
def test_a_modal_scene_s_summary_says_its_worst_mode_error(key, tmp_path):
    res = _result(float("nan"), 0)
    res.metrics.update({"modes": [{"rel_error": -3.4e-3}, {"rel_error": 1.0e-3}], key: 3.4e-3})
    lines = cli.summary_lines("s", res, tmp_path, [], figures=False)
    assert any(line.strip() == "modes: the 2 lowest within 3.400e-03 of the exact frequencies (worst, relative; "
               "each in metrics.json's modes)" for line in lines), lines
    plain = cli.summary_lines("s", _result(2.5e-3, 12), tmp_path, [], figures=False)
    assert not any("modes:" in line for line in plain), plain
    modal = _result(2.5e-3, 12)
    modal.metrics.update({"modes": [{"rel_error": 1e-3}], key: 1e-3})  # its headline, not a field's rms
    assert not any("rms error" in line for line in cli.summary_lines("s", modal, tmp_path, [], figures=False))


@pytest.mark.parametrize("kind", ["plane_wave", "field"])
def test_the_start_line_estimates_every_phase_and_metrics_time_each(kind, tmp_path):
    """The start line adds the exact solution's and the output's estimates to the stepping's and says the
    whole command's; metrics.json times the four phases of every kind of scene."""
    fast = [a for a in (FAST_1D if kind == "plane_wave" else FAST_2D) if a != "--quiet"]
    module = one_way if kind == "plane_wave" else periodic_pulse
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        status = cli.main(module.NAME, "test", module.add_arguments, module.build, [*fast, "--out", str(tmp_path)],
                          kind=kind, method_defaults=getattr(module, "method_defaults", None))
    assert status == 0
    start = [line for line in out.getvalue().splitlines() if "of stepping (from a warm-up)" in line]
    assert len(start) == 1 and all(w in start[0] for w in ("of exact solution", "of output", "to go", "in all")), start
    timing = json.loads((tmp_path / "metrics.json").read_text())["timing"]
    assert set(timing) == {"setup_s", "stepping_s", "exact_solution_s", "output_s"}, timing
    assert all(v >= 0.0 for v in timing.values()), timing


def test_an_estimate_of_an_exact_solution_builds_the_table_the_whole_set_will(monkeypatch):
    """A 2D point source's exact field on a subset standing for the whole set (analytic.as_if_scaled) builds the
    tabulated Green's function as the whole set does, not the direct quadrature a small set alone would choose
    (whose cost per point is far higher: the estimate would be off by that factor); the values agree."""
    from warp_acoustics.model.point_sources import PointSource
    from warp_acoustics.physics import analytic

    built = []
    table = analytic.Green2DTable
    monkeypatch.setattr(analytic, "Green2DTable", lambda *a, **k: built.append(1) or table(*a, **k))
    src = PointSource((0.0, 0.0), 1e-3, "ricker", 500.0, 3e-3)
    g = np.linspace(-2.0, 2.0, 301)
    pts = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    pts = pts[np.hypot(pts[:, 0], pts[:, 1]) > 0.05]
    whole = analytic.superpose(pts, [src], 6e-3, 1.2, 343.0, 2)
    assert len(built) == 1  # the whole set tabulates
    pick = np.linspace(0, len(pts) - 1, 200).astype(int)
    alone = analytic.superpose(pts[pick], [src], 6e-3, 1.2, 343.0, 2)
    assert len(built) == 1  # 200 points alone integrate directly
    with analytic.as_if_scaled(len(pts) / len(pick)):
        scaled = analytic.superpose(pts[pick], [src], 6e-3, 1.2, 343.0, 2)
    assert len(built) == 2  # standing for the whole set, they tabulate too
    peak = np.abs(whole).max()
    assert np.max(np.abs(scaled - whole[pick])) < 1e-6 * peak and np.max(np.abs(alone - whole[pick])) < 1e-6 * peak


def test_a_probe_recorded_away_from_where_it_was_asked_is_said(tmp_path):
    """A nearest-particle probe asked between particles records at the nearest one: the summary says how far,
    which probe and both positions; nothing for probes on particles or SPH probes (issue 25 item 6)."""
    from warp_acoustics.model.probes import ProbeSamples

    asked = np.array([[0.25, 0.35], [0.2, 0.3]])
    at = np.array([[0.2, 0.3], [0.2, 0.3]])
    moved = np.linalg.norm(at - asked, axis=1)
    s = ProbeSamples(np.zeros(1), at, np.zeros((1, 2)), np.zeros((1, 2, 2)), "nearest", 1, requested=asked,
                     moved=moved)
    assert cli.probe_moves(s) == ["  probes: 1 of 2 recorded at the particle nearest the position asked, up to 0.0707 m "
                                  "away (probe 1: asked (0.25, 0.35), recorded (0.2, 0.3) m; probes.npz: requested, "
                                  "positions, moved)"]
    on = ProbeSamples(np.zeros(1), at, np.zeros((1, 2)), np.zeros((1, 2, 2)), "nearest", 1)
    sph = ProbeSamples(np.zeros(1), asked, np.zeros((1, 2)), np.zeros((1, 2, 2)), "sph", 1)
    assert cli.probe_moves(on) == [] and cli.probe_moves(sph) == [] and cli.probe_moves(None) == []


@pytest.mark.parametrize("keys, says", [
    ({"max_node_error_wavelengths": 5.64e-3, "nodes": [{}]},
     "nodal lines: the measured nodes within 0.00564 wavelengths of the predicted ones"),  # two_sources
    ({"ratio_to_free_field": 1.02, "free_field_rms_error_rel": 7.49e-2},
     "rms error with the wall 1.02 x the free-field run's (7.490e-02 p_ref)"),  # wall_source
])
def test_each_scene_s_summary_says_its_headline(keys, says, tmp_path):
    res = _result(2.5e-3, 12)
    res.metrics.update(keys)
    lines = cli.summary_lines("s", res, tmp_path, [], figures=False)
    assert any(line.strip().startswith(says) for line in lines), lines
    assert not any(says[:12] in line for line in cli.summary_lines("s", _result(2.5e-3, 12), tmp_path, [],
                                                                     figures=False))
