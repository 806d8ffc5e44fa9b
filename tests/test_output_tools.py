"""Probes, ParaView fields, animations, scene files and the warp-acoustics command (issue 13).

The probe tests compare p(t) recorded at three points of the one-way scene with
the exact wave p = pA sin(omega t - k x) behind its front; the field test reads a
.vtu back with meshio; the scene-file test runs the shipped examples and compares
their result.npz and metrics.json with the modules' runs.
"""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from scenarios import one_way
from warp_acoustics import ConfigError, cli, run_scene
from warp_acoustics.model import presets
from warp_acoustics.command import main as command
from warp_acoustics.model.probes import ProbeSpec, parse_positions, read_csv

ROOT = Path(__file__).resolve().parents[1]
# between particles (10.025, 30.0125) and on one (60): the interpolation is tested off the lattice
POSITIONS = np.array([[10.025], [30.0125], [60.0]])
C0, OMEGA, PA = 340.0, 50.0, 50.0


@pytest.fixture(scope="module")
def runs():
    sc = one_way.scene()
    cfg = presets.solver_config(None)
    plain = run_scene(sc, cfg)
    sph = run_scene(sc, cfg, probes=ProbeSpec(POSITIONS, 1, "sph"))
    nearest = run_scene(sc, cfg, probes=ProbeSpec(POSITIONS, 1, "nearest"))
    return plain, sph, nearest


def _behind_front_errors(samples, margin=4.0):
    """rms |p - p_exact| / pA per probe over the samples once the front is ``margin`` m past the probe."""
    out = []
    for k, (x,) in enumerate(samples.positions):
        sel = C0 * samples.t - x > margin
        exact = PA * np.sin(OMEGA * samples.t[sel] - OMEGA / C0 * x)
        out.append(np.sqrt(np.mean((samples.p[sel, k] - exact) ** 2)) / PA)
    return np.array(out)


def test_probes_record_the_exact_wave_at_three_positions(runs):
    _, sph, nearest = runs
    s = sph.probes
    assert s.p.shape == (681, 3) and s.t[-1] == pytest.approx(0.2, rel=1e-12)
    # behind the front the error grows with the distance travelled (phase lag, the front's dispersive
    # tail): 5e-4 pA at 10 m, 4e-3 pA at 60 m; one step of time shift (omega dt = 1.5e-2) would be 1e-2
    assert np.all(_behind_front_errors(s) < 6e-3)
    # silence before the front arrives (x / c0, less the few metres of the scheme's precursor)
    for k, (x,) in enumerate(s.positions):
        early = s.t < (x - 3.0) / C0
        assert np.max(np.abs(s.p[early, k])) < 1e-3 * PA
    # a right-going plane wave has u = p / (rho0 c0) at the same time level: 6e-4 pA here; u at the half
    # step (not synchronised to p's time) would be off by omega dt / 2 = 7e-3
    for k, (x,) in enumerate(s.positions):
        sel = C0 * s.t - x > 4.0
        assert np.max(np.abs(s.u[sel, k, 0] * C0 - s.p[sel, k])) < 2e-3 * PA
    # the nearest particle to 10.025 m is 0.025 m off: a nearest probe records that particle (and says where it
    # stands); taken for the wave at 10.025 m its record has a phase error k dx / 2 that SPH interpolation removes
    near = nearest.probes
    assert abs(near.positions[0, 0] - 10.025) == pytest.approx(0.025, rel=1e-9)
    asked = dataclasses.replace(near, positions=POSITIONS)
    e_sph, e_near = _behind_front_errors(s), _behind_front_errors(asked)
    assert e_near[0] > 3 * e_sph[0]
    assert _behind_front_errors(near)[0] < 3 * e_sph[0]  # where it was recorded, it is the wave there


def test_probes_leave_the_fields_bit_identical_and_nearest_is_the_particle_value(runs):
    plain, sph, nearest = runs
    for r in (sph, nearest):
        assert r.p.tobytes() == plain.p.tobytes() and r.u.tobytes() == plain.u.tobytes()
    for k, (x,) in enumerate(POSITIONS):
        j = int(np.argmin(np.abs(plain.x - x)))
        assert nearest.probes.p[-1, k] == plain.p[j] and nearest.probes.u[-1, k, 0] == plain.u[j]


def test_probe_every_k_takes_the_same_samples_from_the_graph_chunks(runs):
    _, sph, _ = runs
    sc, cfg = one_way.scene(), presets.solver_config(None)
    for every in (7, 20):  # 7 shares no factor with the 14-step chunks, 20 shares 2
        r = run_scene(sc, cfg, probes=ProbeSpec(POSITIONS, every, "sph"))
        assert r.probes.p.shape == (680 // every + 1, 3)
        np.testing.assert_array_equal(r.probes.p, sph.probes.p[::every])
        np.testing.assert_array_equal(r.probes.t, sph.probes.t[::every])


def test_resume_with_probes_is_bit_identical():
    sc, cfg = one_way.scene(), presets.solver_config(None)
    spec = ProbeSpec(POSITIONS, 3, "sph")
    whole = run_scene(sc, cfg, probes=spec)
    states = []
    run_scene(sc, cfg, probes=spec, checkpoint_every=200, on_checkpoint=states.append)
    assert states and "probe_p" in states[0]
    resumed = run_scene(sc, cfg, probes=spec, resume=states[0])
    assert resumed.p.tobytes() == whole.p.tobytes()
    assert resumed.probes.p.tobytes() == whole.probes.p.tobytes()
    assert resumed.probes.u.tobytes() == whole.probes.u.tobytes()
    with pytest.raises(ConfigError, match="resume"):  # a state without the probes' samples is refused
        run_scene(sc, cfg, probes=spec, resume={k: v for k, v in states[0].items() if not k.startswith("probe")})


def test_a_diverged_runs_probes_end_at_the_state_it_kept(tmp_path):
    """The partial result of a run that blows up (CFL above the limit) holds the probes' samples up to its state,
    not the steps past it, and writes them: the last sample is the kept field at the nearest probe's particle."""
    from warp_acoustics import SimulationDiverged, SolverConfig, get_kernel, stability

    cfl = 1.2 * stability.max_stable_cfl(get_kernel("cubic"), 2.0)
    cfg = SolverConfig(dx=0.5, cfl=cfl, allow_unstable=True, check_interval=4, allow_long_run=True)
    with pytest.raises(SimulationDiverged) as info:
        run_scene(one_way.scene(t_end=0.5, length=200.0), cfg, probes=ProbeSpec(np.array([[20.0]]), 1, "nearest"))
    part = info.value.partial
    s = part.probes
    assert s.t.size == part.metrics["n_steps"] + 1 and s.t[-1] == pytest.approx(part.t, rel=1e-12)
    assert s.p[-1, 0] == part.p[int(s.index[0])] and np.all(np.isfinite(s.p))
    part.save(tmp_path, figures=False)
    with np.load(tmp_path / "probes.npz") as f:
        assert f["t"].size == s.t.size and f["p"][-1, 0] == s.p[-1, 0]


def test_command_line_output_files(tmp_path):
    """--probes, --fields-every, --animate: probes.csv rows, a .vtu read back with meshio, the GIF's frames."""
    import meshio
    from PIL import Image

    from warp_acoustics.io.output import read_pvd

    out = tmp_path / "ow"
    rc = cli.main("one_way", "", one_way.add_arguments, one_way.build,
                  ["--out", str(out), "--quiet", "--probes", "10.025;30.0125;60", "--probe-every", "10",
                   "--fields-every", "200", "--animate"])
    assert rc == 0
    res = np.load(out / "result.npz")
    csv = read_csv(out / "probes.csv")
    assert list(csv) == ["t", "probe", "x", "p", "u"]
    assert len(csv["t"]) == 3 * (680 // 10 + 1)
    npz = np.load(out / "probes.npz")
    np.testing.assert_array_equal(csv["p"].reshape(-1, 3), npz["p"])
    entries = read_pvd(out / "fields.pvd")
    assert entries[-1][0] == pytest.approx(0.2) and len(entries) >= 3
    assert all((out / f).exists() for _, f in entries)
    mesh = meshio.read(out / entries[-1][1])
    np.testing.assert_array_equal(mesh.points[:, 0], res["x"])
    np.testing.assert_array_equal(mesh.point_data["p"], res["p"])
    np.testing.assert_array_equal(mesh.point_data["u"][:, 0], res["u"])
    np.testing.assert_allclose(mesh.point_data["drho"], res["p"] / C0**2, rtol=1e-15, atol=0)
    np.testing.assert_array_equal(mesh.point_data["driven"].astype(bool), res["driven"])
    gif = Image.open(out / "one_way.gif")
    assert gif.n_frames == 680 // 14 + 1  # a frame at every check (every 14 steps) and at the end
    gif.seek(0)
    first = np.asarray(gif.convert("L"), dtype=float)
    gif.seek(gif.n_frames - 1)
    last = np.asarray(gif.convert("L"), dtype=float)
    assert np.mean(np.abs(first - last)) > 1.0  # the wave moved
    for name in ("probes.png", "one_way.png"):
        assert (out / name).stat().st_size > 1000


@pytest.mark.parametrize("name, extra", [("one_way", []), ("counter_propagating", [])])
def test_example_scene_files_give_the_modules_numbers(tmp_path, name, extra):
    a, b = tmp_path / "file", tmp_path / "module"
    assert command(["run", str(ROOT / "examples" / f"{name}.toml"), "--out", str(a), "--quiet", "--no-figures"]) == 0
    assert command(["run", name, "--out", str(b), "--quiet", "--no-figures", *extra]) == 0
    ra, rb = np.load(a / "result.npz"), np.load(b / "result.npz")
    assert ra.files == rb.files
    for k in rb.files:
        assert ra[k].tobytes() == rb[k].tobytes(), k
    ma, mb = json.loads((a / "metrics.json").read_text()), json.loads((b / "metrics.json").read_text())
    timing = {"wall_time_s", "cpu_time_s", "particle_steps_per_s", "setup_time_s", "compile_time_s", "created",
              "scene_params", "timing",
              "memory_bytes", "setup_memory_bytes"}  # the file's probes hold their record on the device
    for key in mb:
        if key not in timing:
            assert ma[key] == mb[key], key


BAD = [
    ("[scene]\nname = 'x'\nt_end = 0.1\n[domain]\nx_min = 0\nx_max = 10\n[medium]\nc0 = -3\n", "medium.c0",
     "line 8"),
    ("[scene]\nname = 'x'\nt_end = 0.1\ncolour = 3\n[domain]\nx_min = 0\nx_max = 1\n", "scene.colour", "line 4"),
    ("[scene]\nname = 'x'\nt_end = 0.1\n[domain]\nx_min = 0\nx_max = 1\n[[zones]]\nside = 'left'\nx_min = -1\n"
     "x_max = 0\namplitude = 1\nomega = 1\n[[zones]]\nside = 'up'\n", "zones[1].side", "line 14"),
    ("[scene]\nname = 'x'\nt_end = 0.1\n[domain]\nx_min = 0\nx_max = 1\n[[zones]]\nside = 'left'\nx_min = 1\n"
     "x_max = 0\namplitude = 1\nomega = 1\n", "zones[0].", "x_max"),
    ("[scene]\nname = 'x'\nt_end = 0.1\n[domain\nx_min = 0\n", "not valid TOML", "line 4"),
    ("[scene]\nname = 'x'\nt_end = 0.1\np_ref = 1\n[domain]\nx_min = 0\nx_max = 1\n[method]\n"
     "dx = '__import__(\"os\")'\n", "method.dx", "line 9"),
    ("[scene]\nname = 'x'\nt_end = 0.1\n", "domain", "needs a [domain]"),
]


@pytest.mark.parametrize("text, key, where", BAD)
def test_a_bad_scene_file_is_refused_in_one_line_naming_the_key(tmp_path, capsys, text, key, where):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert command(["run", str(path), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and str(path) in err and key in err and where in err, err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("text, dim", [("1,2", 1), ("abc", 1), ("", 1), ("1;2,3", 2), ("nan", 1)])
def test_bad_probe_positions_are_refused(text, dim):
    with pytest.raises(ConfigError, match="probes"):
        parse_positions(text, dim)


def test_a_probe_outside_the_domain_is_refused(capsys, tmp_path):
    rc = cli.main("one_way", "", one_way.add_arguments, one_way.build,
                  ["--out", str(tmp_path / "o"), "--quiet", "--probes", "10;500"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err and "--probes" in err and "probe 2" in err


def test_command_lists_scenes_and_tells_info(capsys):
    assert command(["scenes"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    names = [line.split()[0] for line in lines]
    assert {"one_way", "counter_propagating", "closed_tube"} <= set(names)
    assert command(["info"]) == 0
    out = capsys.readouterr().out
    assert "warp" in out and "kernel cache" in out and "device cpu" in out
    assert command(["run", "no_such_scene"]) == 2


def test_a_2d_scene_writes_fields_and_an_animation(tmp_path):
    import meshio
    from PIL import Image

    from scenarios import periodic_pulse
    from warp_acoustics.io.output import read_pvd

    out = tmp_path / "pp"
    rc = cli.main(periodic_pulse.NAME, "", periodic_pulse.add_arguments, periodic_pulse.build,
                  ["--out", str(out), "--quiet", "--no-figures", "--box", "4", "--dx", "0.1",
                   "--fields-every", "1", "--animate"], kind="field", method_defaults=periodic_pulse.method_defaults)
    assert rc == 0
    res = np.load(out / "result.npz")
    t, last = read_pvd(out / "fields.pvd")[-1]
    assert t == pytest.approx(float(res["t"]))
    mesh = meshio.read(out / last)
    np.testing.assert_array_equal(mesh.points[:, :2], res["positions"])
    np.testing.assert_array_equal(mesh.point_data["p"], res["p"])
    np.testing.assert_array_equal(mesh.point_data["u"][:, :2], res["velocity"])
    assert Image.open(out / "periodic_pulse.gif").n_frames == len(read_pvd(out / "fields.pvd"))


@pytest.mark.parametrize("flags, name", [(["--probes", "10", "--probe-every", "0"], "--probe-every"),
                                         (["--probes", "10", "--probe-method", "cubic"], "--probe-method"),
                                         (["--fields-every", "-1"], "--fields-every"),
                                         (["--probes", "10;x"], "--probes")])
def test_bad_output_flags_are_refused_in_one_line(tmp_path, capsys, flags, name):
    out = tmp_path / "o"
    assert cli.main("one_way", "", one_way.add_arguments, one_way.build, ["--out", str(out), "--quiet", *flags]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith(f"error: {name}") and not out.exists(), err
