"""The paper's two scenes in every dimension and on both solvers (scene.run_scene's routing).

Yardsticks: the exact one-way wave A sin(ωt - k x) on x <= c0 t (silence beyond) and the
exact superposition of the two counter-propagating waves, written out here from the
paper's description (not taken from the scene), evaluated at each particle's position
along the duct's axis; and the 1D scheme's own error at the same dx and method, since a
plane wave in a duct or a pipe is the 1D problem: the 2D/3D run must do as well within
1.2x (as tests/test_zones_nd.py), and every row across the duct must hold the same wave.
In 1D the d-dimensional solver at d = 1 (``--structure lattice|csr``) must give the 1D
fast path's result to round-off (the two differ only in the order of their sums).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from scenarios import counter_propagating as cp
from scenarios import one_way
from warp_acoustics.scenes.plane_wave import METHOD_BY_DIM

A, OMEGA, C0, RHO0 = 50.0, 50.0, 340.0, 1.0
K = OMEGA / C0
SHORT = dict(length=40.0, t_end=0.1)   # the one-way scene, shortened: the front at 34 m of 40
DX = 0.2                               # 213 spacings per wavelength
FACTOR = 1.2                           # 2D/3D error over the 1D scheme's at the same dx and method
PL, PR, L = 40.0, 60.0, 150.0


def one_way_exact(x, t):
    """p of the paper's one-way wave at positions ``x`` along the axis, Pa."""
    return np.where(x <= C0 * t, A * np.sin(OMEGA * t - K * x), 0.0)


def counter_exact(x, t):
    left = np.where(x <= C0 * t, PL * np.sin(OMEGA * t - K * x), 0.0)
    right = np.where(L - x <= C0 * t, PR * np.sin(OMEGA * t - K * (L - x)), 0.0)
    return left + right


def max_rel(p, exact, mask, p_ref):
    return float(np.max(np.abs(p[mask] - exact[mask])) / p_ref)


@pytest.fixture(scope="module")
def one_way_1d_same_method():
    """The 1D fast path with the 2D/3D scenes' method (h = 1.3 dx, gradient correction, linear rates, CFL 1.8)."""
    return one_way.run(dx=DX, **SHORT, **METHOD_BY_DIM[2])


@pytest.mark.parametrize("dim", [2, 3])
def test_one_way_in_a_duct_and_a_pipe_is_the_exact_wave_in_every_row(dim, one_way_1d_same_method):
    r = one_way.run(dx=DX, dim=dim, **SHORT)
    ref = one_way_1d_same_method
    assert r.status == "ok" and r.metrics["dim"] == dim
    assert r.positions.shape == (r.p.size, dim) and np.array_equal(r.x, r.positions[:, 0])
    # the 2D/3D method runs where the run does not say
    for field, value in METHOD_BY_DIM[dim].items():
        assert getattr(r.config, field) == value, field
    # the exact solution is the wave along the duct's axis, at every particle
    np.testing.assert_allclose(r.p_exact, one_way_exact(r.positions[:, 0], r.t), rtol=0, atol=1e-12 * A)
    # a plane wave: every row alike, no velocity across
    assert r.metrics["row_spread_rel"] <= 1e-12
    assert np.max(np.abs(r.velocity[:, 1:])) <= 1e-12 * A / (RHO0 * C0)
    assert r.metrics["n_rows"] == r.metrics["across"] ** (dim - 1)
    # as exact as the 1D scheme at the same resolution (errors over every row of 0 <= x <= length)
    inside = (r.x >= 0.0) & (r.x <= SHORT["length"])
    err = max_rel(r.p, one_way_exact(r.x, r.t), inside, A)
    inside_1d = (ref.x >= 0.0) & (ref.x <= SHORT["length"])
    err_1d = max_rel(ref.p, one_way_exact(ref.x, ref.t), inside_1d, A)
    assert err <= FACTOR * err_1d, (err, err_1d)
    assert r.metrics["max_error_rel"] == pytest.approx(err, rel=1e-9)
    assert r.metrics["rms_error_rel"] <= FACTOR * ref.metrics["rms_error_rel"]


def test_counter_propagating_in_a_duct_matches_the_superposition():
    """Transparent zones (the default) in a 2D duct: the overlap error within 1.2x of the 1D scheme's."""
    r = cp.run(dx=0.25, dim=2)
    ref = cp.run(dx=0.25, **METHOD_BY_DIM[2])
    assert r.metrics["structure"] in ("lattice", "csr") and r.metrics["dim"] == 2
    assert r.metrics["row_spread_rel"] <= 1e-12
    np.testing.assert_allclose(r.p_exact, counter_exact(r.positions[:, 0], r.t), rtol=0, atol=1e-12 * (PL + PR))
    m = (r.x >= 48.0) & (r.x <= 102.0)
    m1 = (ref.x >= 48.0) & (ref.x <= 102.0)
    err = max_rel(r.p, counter_exact(r.x, r.t), m, PL + PR)
    err_1d = max_rel(ref.p, counter_exact(ref.x, ref.t), m1, PL + PR)
    assert err <= FACTOR * err_1d, (err, err_1d)
    assert r.metrics["rms_error_rel_overlap"] <= FACTOR * ref.metrics["rms_error_rel_overlap"]


# -- 1D on both solvers ----------------------------------------------------------------------


@pytest.mark.parametrize("structure", ["lattice", "csr"])
@pytest.mark.parametrize("kwargs", [dict(), dict(end="absorbing", t_end=0.4)], ids=["open", "absorbing"])
def test_one_way_on_the_d_dimensional_solver_at_d1_is_the_fast_path(structure, kwargs):
    band = one_way.run(dx=DX, structure="band", **kwargs)
    nd = one_way.run(dx=DX, structure=structure, **kwargs)
    assert (band.metrics["structure"], nd.metrics["structure"]) == ("band", structure)
    assert nd.metrics["search"] == ("none" if structure == "lattice" else "hashgrid")
    assert np.array_equal(band.x, nd.x) and np.array_equal(nd.positions, nd.x[:, None])
    assert np.max(np.abs(nd.p - band.p)) <= 1e-12 * A
    assert np.max(np.abs(nd.u - band.u)) <= 1e-12 * A / (RHO0 * C0)
    for key in ("rms_error_rel", "max_error_rel", "rms_error_rel_smooth", "front_overshoot_rel", "phase_error_rad"):
        assert nd.metrics[key] == pytest.approx(band.metrics[key], rel=1e-9, abs=1e-13, nan_ok=True), key
    assert nd.metrics["n_steps"] == band.metrics["n_steps"] and nd.metrics["dt"] == band.metrics["dt"]


@pytest.mark.parametrize("zones", ["transparent", "driven"])
def test_counter_propagating_zones_on_the_lattice_are_the_fast_paths(zones):
    band = cp.run(dx=0.25, zones=zones)
    nd = cp.run(dx=0.25, zones=zones, structure="lattice")
    assert nd.metrics["structure"] == "lattice"
    assert np.max(np.abs(nd.p - band.p)) <= 1e-12 * (PL + PR)
    assert nd.metrics["rms_error_rel_overlap"] == pytest.approx(band.metrics["rms_error_rel_overlap"], rel=1e-9)


def test_probes_on_the_lattice_record_what_the_fast_path_records():
    from warp_acoustics import SolverConfig
    from warp_acoustics.model.probes import ProbeSpec
    from warp_acoustics.scenes.plane_wave import run_scene

    sc = one_way.scene(**SHORT)
    runs = [run_scene(sc, SolverConfig(dx=DX, structure=s), probes=ProbeSpec(np.array([[10.0], [20.3]]), 2, "sph"))
            for s in ("band", "lattice")]
    assert runs[0].probes.p.shape == runs[1].probes.p.shape
    assert np.max(np.abs(runs[0].probes.p - runs[1].probes.p)) <= 1e-12 * A
    assert np.max(np.abs(runs[1].probes.p)) > 0.5 * A


# -- the command line ------------------------------------------------------------------------


def test_cli_dim_2_writes_the_duct_result(tmp_path, capsys):
    out = tmp_path / "o"
    argv = ["--dim", "2", "--dx", "0.4", "--length", "40", "--t-end", "0.1", "--quiet", "--out", str(out)]
    assert one_way.main(argv) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["dim"] == 2 and m["scene_params"]["dim"] == 2 and m["config"]["correction"] == "kgc"
    with np.load(out / "result.npz") as f:
        assert f["positions"].shape == (f["x"].size, 2) and f["velocity"].shape == (f["x"].size, 2)
        np.testing.assert_allclose(f["p_exact"], one_way_exact(f["positions"][:, 0], float(f["t"])), atol=1e-12 * A)
    assert (out / "one_way.png").stat().st_size > 10_000


def test_cli_structure_lattice_in_1d_runs_on_the_d_dimensional_solver(tmp_path):
    for s in ("band", "lattice"):
        assert one_way.main(["--structure", s, "--dx", "0.4", "--quiet", "--no-figures", "--out",
                             str(tmp_path / s)]) == 0
    a, b = (json.loads((tmp_path / s / "metrics.json").read_text()) for s in ("band", "lattice"))
    assert (a["structure"], b["structure"], b["search"]) == ("band", "lattice", "none")
    assert b["rms_error_rel"] == pytest.approx(a["rms_error_rel"], rel=1e-9)


@pytest.mark.parametrize("module, argv, flag, words", [
    (one_way, ["--dim", "4"], "--dim", "must be 1 (a tube), 2 (a duct) or 3 (a pipe)"),
    (one_way, ["--across", "8"], "--across", "the 1D tube has no cross-section"),
    (one_way, ["--dim", "2", "--across", "3"], "--across", "allowed: across >= 6"),
    (one_way, ["--dim", "2", "--structure", "band"], "--structure", "band holds d = 1 rows"),
    (cp, ["--dim", "3", "--across", "0"], "--across", "whole number of particle spacings >= 1"),
    (cp, ["--dim", "0"], "--dim", "must be 1 (a tube)"),
])
def test_bad_dimension_input_is_one_line_naming_the_flag(module, argv, flag, words, tmp_path, capsys):
    assert module.main(argv + ["--dx", "0.5", "--quiet", "--no-figures", "--out", str(tmp_path / "o")]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith(f"error: {flag}") and words in err[0], err
    assert not (tmp_path / "o" / "metrics.json").exists()


def test_a_field_scene_with_the_same_zone_runs_the_same_duct():
    """FieldScene.zones: the 2D/3D scene layer given the one-way scene's zone and box gives its result."""
    from warp_acoustics.scenes.field_scene import FieldScene, run_field_scene
    from warp_acoustics.scenes.plane_wave import duct_box, run_config

    sc = one_way.scene(dim=2, **SHORT)
    config = run_config(sc, dx=DX, progress=False)
    plane = one_way.run(dx=DX, dim=2, **SHORT)
    fs = FieldScene(name="duct", box=duct_box(sc, config), medium=sc.medium, t_end=sc.t_end, p_ref=A,
                    exact=lambda x, t, sim: (one_way_exact(x[:, 0], t), None), zones=sc.zones)
    r = run_field_scene(fs, config)
    assert type(r) is type(plane) and np.array_equal(r.positions, plane.positions)
    assert np.array_equal(r.driven, plane.driven) and r.driven.any()  # the zone's particles, in both
    assert np.max(np.abs(r.p - plane.p)) <= 1e-12 * A and np.max(np.abs(r.p)) > 0.5 * A


def test_a_field_scene_and_a_plane_wave_scene_write_one_result_file(tmp_path):
    """One Result, one save(): the duct run as a plane-wave scene and as a field scene write result.npz with the
    same arrays, each field where the exact wave says (x along the axis, the vectors (N, d), the error region)."""
    from warp_acoustics.model.probes import ProbeSpec
    from warp_acoustics.scenes.field_scene import FieldScene, run_field_scene
    from warp_acoustics.scenes.plane_wave import duct_box, run_config, run_scene

    sc = one_way.scene(dim=2, **SHORT)
    config = run_config(sc, dx=DX, progress=False)
    plane = run_scene(sc, config, probes=ProbeSpec(np.array([[10.0]]), 1, "nearest"))
    fs = FieldScene(name="duct", box=duct_box(sc, config), medium=sc.medium, t_end=sc.t_end, p_ref=A,
                    exact=lambda x, t, sim: (one_way_exact(x[:, 0], t), None), zones=sc.zones,
                    probes=np.array([[10.0, 0.0]]))
    field = run_field_scene(fs, config)
    files = {}
    for name, r in (("plane", plane), ("field", field)):
        r.save(tmp_path / name, figures=False)
        with np.load(tmp_path / name / "result.npz") as f:
            files[name] = {k: f[k] for k in f.files}
    a, b = files["plane"], files["field"]
    assert set(a) - {"u_exact", "velocity_exact"} == set(b)  # the field scene knows no exact velocity
    for f in (a, b):
        n = f["p"].size
        assert f["x"].shape == f["u"].shape == (n,) and f["positions"].shape == f["velocity"].shape == (n, 2)
        assert np.array_equal(f["x"], f["positions"][:, 0]) and np.array_equal(f["u"], f["velocity"][:, 0])
        np.testing.assert_allclose(f["p_exact"], one_way_exact(f["x"], float(f["t"])), rtol=0, atol=1e-12 * A)
        assert np.max(np.abs(f["p"] - f["p_exact"])) <= 0.05 * A < np.max(np.abs(f["p"]))
        assert f["driven"].any() and not f["driven"].all()
    assert np.array_equal(a["driven"], b["driven"]) and np.array_equal(a["positions"], b["positions"])
    np.testing.assert_allclose(a["u_exact"], one_way_exact(a["x"], float(a["t"])) / (RHO0 * C0), rtol=0,
                               atol=1e-12 * A / (RHO0 * C0))
    # the plane-wave scene measures over its physical domain [0, length], the field scene everywhere
    assert np.array_equal(a["mask"], (a["x"] >= 0.0) & (a["x"] <= SHORT["length"])) and b["mask"].all()
    for name in ("plane", "field"):
        with np.load(tmp_path / name / "probes.npz") as f:  # the nearest particle at x = 10 m, on the first row
            assert f["positions"].shape == (1, 2) and abs(f["positions"][0, 0] - 10.0) <= 0.5 * DX
            assert f["p"].shape == (plane.metrics["n_steps"] + 1, 1) and f["t"][-1] == pytest.approx(plane.t)
            k = int(f["index"][0])
            assert f["p"][-1, 0] == a["p"][k]  # the last sample is the final field at that particle


def test_a_resumed_duct_run_is_bit_identical():
    """Checkpoints pass through the scene layer to Simulation: resuming gives the run never stopped."""
    from warp_acoustics import SolverConfig
    from warp_acoustics.scenes.plane_wave import run_scene

    sc = one_way.scene(dim=2, **SHORT)
    cfg = SolverConfig(dx=0.4, check_interval=10, **METHOD_BY_DIM[2])
    states = []
    whole = run_scene(sc, cfg, checkpoint_every=20, on_checkpoint=states.append)
    assert states
    again = run_scene(sc, cfg, resume=states[0])
    assert np.array_equal(whole.p, again.p) and np.array_equal(whole.velocity, again.velocity)
    assert again.metrics["resumed_from_step"] == int(states[0]["step"])
