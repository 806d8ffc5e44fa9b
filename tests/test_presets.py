"""Presets: explicit settings override them, and each meets the accuracy it is chosen for, on both scenes.

The promises are the issue's targets, not numbers from the sweep: ``accurate``
has rms error <= 1e-3 p_ref and front overshoot <= 1e-2 p_ref on both scenes at
their paper end times, ``fast`` rms <= 1e-2. (Their stepping time, <= 1 s, is
measured by the sweep; a shared test machine cannot time it reliably.)
"""

from __future__ import annotations

import json
import math

import pytest
import warp as wp

from scenarios import counter_propagating as cp
from scenarios import one_way
from warp_acoustics import SolverConfig, cli
from warp_acoustics.model import presets

wp.config.log_level = 30
SCENES = (one_way, cp)


def _config(scene_module, argv):
    parser = cli.make_parser("test", "test")
    scene_module.add_arguments(parser)
    return cli.config_from_args(parser.parse_args(argv))


@pytest.mark.parametrize("scene_module", SCENES)
def test_no_flags_give_the_solver_defaults(scene_module):
    """Flags that are not given leave SolverConfig's defaults: 'not given' is told apart from a default."""
    c = _config(scene_module, ["--quiet"])
    d = SolverConfig()
    for field in ("dx", "h_ratio", "kernel", "cfl", "search", "structure", "update", "precision", "device", "correction",
                  "formulation", "diffusion", "diffusion_form"):
        assert getattr(c, field) == getattr(d, field), field


@pytest.mark.parametrize("name", sorted(presets.PRESETS))
def test_explicit_flags_override_the_preset(name):
    fields = presets.preset_fields(name)
    c = _config(one_way, ["--preset", name, "--dx", "0.3", "--precision", "float32"])
    assert c.dx == 0.3 and c.precision == "float32"
    for field, value in fields.items():
        if field != "dx":
            assert getattr(c, field) == value, field
    # a flag equal to SolverConfig's default still overrides the preset's value
    c = _config(one_way, ["--preset", name, "--h-ratio", str(SolverConfig.h_ratio)])
    assert c.h_ratio == SolverConfig.h_ratio


def test_run_api_takes_a_preset_and_overrides(device):
    r = one_way.run(preset="fast", dx=0.4, precision="float32", device=device)
    assert r.config.dx == 0.4 and r.config.precision == "float32"
    assert r.config.formulation == presets.preset_fields("fast")["formulation"]


@pytest.mark.parametrize("scene_module", SCENES)
def test_fast_preset_meets_its_target(scene_module, device):
    m = scene_module.run(preset="fast", device=device).metrics
    assert m["status"] == "ok"
    assert m["rms_error_rel"] <= 1e-2, m["rms_error_rel"]


@pytest.mark.parametrize("scene_module", SCENES)
def test_accurate_preset_meets_the_targets(scene_module, device):
    m = scene_module.run(preset="accurate", device=device).metrics
    assert m["rms_error_rel"] <= 1e-3, m["rms_error_rel"]
    assert m["front_overshoot_rel"] <= 1e-2, m["front_overshoot_rel"]


def test_paper_preset_is_the_papers_scheme(device):
    """All pairs searched in every step, the cubic spline at h = 1.3 dx: the 2.2 % phase-speed error shows.

    On the lattice the long wave runs at M1 c0, M1 = (4 / (3 r^2)) (3/r - (9/4)/r^2 + (3/2)(2 - 2/r)^2)
    at r = h/dx = 1.3 (the cubic spline's F' summed over m = 1, 2); its phase then leads the exact one
    by k x (1 - 1/M1), which the fit over the smooth region reports at its middle x.
    """
    r = one_way.run(preset="paper", dx=0.4, device=device)
    assert (r.config.search, r.config.update, r.config.kernel, r.config.h_ratio) == ("allpairs", "every_step",
                                                                                          "cubic", 1.3)
    h = 1.3
    m1 = 4 / (3 * h**2) * (3 / h - 2.25 / h**2 + 1.5 * (2 - 2 / h) ** 2)
    k, t = 50.0 / 340.0, 0.2
    x_mid = 0.5 * (math.pi / (4 * k) + 340.0 * t - math.pi / (2 * k))  # middle of [lambda/8, c0 t - lambda/4]
    assert r.metrics["phase_error_rad"] == pytest.approx(k * x_mid * (1 - 1 / m1), rel=0.05)


@pytest.mark.parametrize("scene_module", SCENES)
def test_cli_preset_writes_the_wave_metrics(scene_module, tmp_path):
    """metrics.json of both scenes carries the four accuracy metrics and the preset's configuration."""
    argv = ["--preset", "fast", "--out", str(tmp_path), "--no-figures", "--quiet"]
    assert cli.main(scene_module.NAME, "test", scene_module.add_arguments, scene_module.build, argv) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    for key in ("rms_error_rel_smooth", "front_overshoot_rel", "phase_error_rad", "amplitude_error_rel"):
        assert isinstance(m[key], float), key
    assert 0 < m["rms_error_rel_smooth"] < 1 and 0 < m["front_overshoot_rel"] < 1
    assert abs(m["phase_error_rad"]) < 0.1 and abs(m["amplitude_error_rel"]) < 0.1
    for field, value in presets.preset_fields("fast").items():
        assert m["config"][field] == value, field


# -- every scene: --help states the defaults it runs, and every preset is valid on it ------------------------

import contextlib  # noqa: E402
import importlib  # noqa: E402
import io as _io  # noqa: E402
import re  # noqa: E402

from warp_acoustics.scenes import plane_wave  # noqa: E402
from warp_acoustics.scenes.field_scene import FieldScene  # noqa: E402
from warp_acoustics.model.config import check_config  # noqa: E402

#: (scene module, argv of the case, the case's label in the help: "" where the scene has one case)
SCENE_CASES = [
    ("one_way", [], "1D"), ("one_way", ["--dim", "2"], "2D"), ("one_way", ["--dim", "3"], "3D"),
    ("counter_propagating", [], "1D"), ("counter_propagating", ["--dim", "2"], "2D"),
    ("counter_propagating", ["--dim", "3"], "3D"), ("tube_reflection", [], ""), ("closed_tube", [], ""),
    ("absorbing_layer", [], "1D"), ("absorbing_layer", ["--dim", "2"], "2D"),
    ("periodic_pulse", ["--dim", "2"], "2D"), ("periodic_pulse", ["--dim", "3"], "3D"),
    ("room_modes", [], "2D"), ("room_modes", ["--lz", "0.55"], "3D"),
    ("point_source_3d", [], ""), ("two_sources", [], ""), ("wall_source", [], ""),
    ("interface", [], ""), ("refraction", [], ""),
]
FLAGS = {"dx": "dx", "h-ratio": "h_ratio", "kernel": "kernel", "cfl": "cfl", "structure": "structure",
         "search": "search", "update": "update", "correction": "correction", "formulation": "formulation",
         "diffusion": "diffusion", "diffusion-form": "diffusion_form", "device": "device", "precision": "precision"}


def _module(name):
    return importlib.import_module(f"scenarios.{name}")


def _help(main, argv) -> str:
    out = _io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit):
        main(argv + ["--help"])
    return out.getvalue()


def help_defaults(text: str, label: str) -> dict:
    """{flag: the default the help states for the case ``label``} from a --help text."""
    blocks, current = {}, None
    for line in text.splitlines():
        m = re.match(r"^  --([a-z0-9-]+)", line)
        if m:
            current = m.group(1)
            blocks[current] = line
        elif current is not None and line.startswith("    "):
            blocks[current] += " " + line.strip()
        else:
            current = None
    out = {}
    for flag in FLAGS:
        words = re.sub(r"\s+", " ", blocks[flag])
        stated = re.findall(r"default ([^()]*?)\)\s*$", words)
        assert stated, (flag, words)
        parts = re.findall(r"(.+?) in (\d+D(?:/\d+D)*)(?:, |$)", stated[0])
        if ", ".join(f"{v} in {c}" for v, c in parts) != stated[0]:
            out[flag] = stated[0]  # one value for every case
        else:  # "0.0625 in 2D, 0.1 in 3D": the value of this case
            cases = {case: value for value, labels in parts for case in labels.split("/")}
            assert label in cases, (flag, label, stated[0])
            out[flag] = cases[label]
    return out


def _text(value) -> str:
    return f"{value:g}" if isinstance(value, float) else str(value)


@pytest.mark.parametrize("name, argv, label", SCENE_CASES, ids=[f"{n} {' '.join(a)}" for n, a, _ in SCENE_CASES])
def test_help_states_the_defaults_the_scene_runs(name, argv, label):
    """Each method flag's help states the value the scene's SolverConfig takes when the flag is not given
    (a default that follows from the scene, such as dx from --ppw, is stated in words naming the flag)."""
    main = _module(name).main
    stated = help_defaults(_help(main, argv), label)
    _, config = main(argv + ["--quiet"], setup_only=True)
    for flag, field in FLAGS.items():
        if " " in stated[flag]:  # words: what the default follows from
            assert "--" in stated[flag], (flag, stated[flag])
            continue
        assert stated[flag] == _text(getattr(config, field)), (flag, stated[flag], getattr(config, field))


def _dim(scene) -> int:
    """The dimension the scene runs in: a FieldScene's box's, a plane-wave Scene's own (tube, duct, pipe)."""
    return scene.box.dim if isinstance(scene, FieldScene) else scene.dim


def _valid(scene, config):
    """The checks a run makes before stepping, in the scene's dimension."""
    check_config(config, _dim(scene))
    if not isinstance(scene, FieldScene):
        plane_wave.check_limits(scene, config)


#: the presets that run on every scene; fourth-order only on those order 4 takes (tested below)
EVERY_SCENE = ("accurate", "fast", "paper")


def test_every_preset_is_classified():
    assert set(presets.PRESETS) == {*EVERY_SCENE, "fourth-order"}
    assert set(presets.SCENE_LIMITED) == {"fourth-order"}


@pytest.mark.parametrize("preset", EVERY_SCENE)
@pytest.mark.parametrize("name, argv, label", SCENE_CASES, ids=[f"{n} {' '.join(a)}" for n, a, _ in SCENE_CASES])
def test_every_preset_is_valid_on_every_scene(name, argv, label, preset):
    """No preset is refused by any scene in any dimension: the scene builds and the config passes the solver's
    checks (the CFL limit of the scene's dimension among them); the preset's method is what runs."""
    scene, config = _module(name).main(argv + ["--preset", preset, "--quiet"], setup_only=True)
    _valid(scene, config)
    dim = _dim(scene)
    for field, value in presets.preset_fields(preset, dim).items():
        if field != "dx":
            assert getattr(config, field) == value, field
    assert config.cfl <= presets.cfl_limit(config, dim)


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_preset_cfl_is_the_fraction_of_the_limit_of_its_dimension(dim):
    """accurate and fast: CFL = 0.98 of the limit of the run's own dimension (the 1D values of the sweep:
    1.895 and 1.91); an explicit cfl or h_ratio is honoured, the CFL following h_ratio."""
    from warp_acoustics.physics import stability
    from warp_acoustics.physics.kernels import get_kernel

    for name, h in (("accurate", 1.2), ("fast", 1.3)):
        limit = stability.max_stable_cfl(get_kernel("cubic"), h, dim=dim, correction="kgc")  # the lattice analysis, any d
        c = presets.solver_config(name, dim=dim)
        assert c.cfl == pytest.approx(0.98 * limit, abs=5e-4) and c.cfl < limit
        assert presets.solver_config(name, dim=dim, cfl=1.0).cfl == 1.0
        other = presets.solver_config(name, dim=dim, h_ratio=1.5)
        assert other.cfl == pytest.approx(0.98 * stability.max_stable_cfl(get_kernel("cubic"), 1.5, dim=dim, correction="kgc"),
                                          abs=5e-4)
    assert presets.solver_config("accurate").cfl == 1.895 and presets.solver_config("fast").cfl == 1.91


def test_a_2d_scene_file_without_method_gets_the_2d_method(tmp_path):
    """A 2D/3D scene file without [method] runs the 2D/3D scenes' method, not SolverConfig's 1D defaults;
    its [method] keys act as flags, over the preset."""
    from warp_acoustics import command
    from warp_acoustics.scenes import field_scene

    path = tmp_path / "s.toml"
    base = ('[scene]\nname = "s"\ndimension = 2\nt_end = 0.001\n[domain]\nlo = [0, 0]\nhi = [2, 2]\n'
            'periodic = [true, true]\n[[pulses]]\ncenter = [1, 1]\nsigma = 0.3\namplitude = 1\n')
    path.write_text(base)
    _, config = command.run_file(str(path), ["--quiet"], setup_only=True)
    for field, value in field_scene.METHOD_DEFAULTS.items():
        assert getattr(config, field) == value, field
    stated = help_defaults(_help(lambda a: command.run_file(str(path), a), []), "2D")
    assert stated["cfl"] == _text(config.cfl) and stated["correction"] == config.correction
    path.write_text(base + '[method]\npreset = "paper"\nh_ratio = 1.5\n')
    _, config = command.run_file(str(path), ["--quiet"], setup_only=True)
    assert (config.h_ratio, config.correction, config.structure, config.search) == (1.5, "none", "csr", "hashgrid")


def test_a_scene_file_with_the_old_neighbours_key_is_refused_naming_the_new_ones(tmp_path, capsys):
    from warp_acoustics import command

    path = tmp_path / "s.toml"
    path.write_text('[scene]\nname = "s"\nt_end = 0.01\np_ref = 1\n[domain]\nx_min = 0\nx_max = 4\n'
                    '[method]\nneighbours = "allpairs"\n')
    assert command.run_file(str(path), ["--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "method.neighbours" in err[0] and "search" in err[0] and "structure" in err[0], err


@pytest.mark.parametrize("argv, structure, search", [
    ([], "lattice", "none"),                               # the lattice's fixed offsets: nothing searched
    (["--search", "allpairs"], "csr", "allpairs"),          # a search asked for: the CSR it fills
    (["--structure", "csr"], "csr", "hashgrid"),
])
def test_metrics_record_the_structure_and_search_that_ran_2d(argv, structure, search, tmp_path):
    from scenarios import periodic_pulse

    out = tmp_path / "o"
    argv = ["--dim", "2", "--box", "2.4", "--sigma", "0.3", "--dx", "0.1", "--t-end", "5e-4", "--quiet",
            "--no-figures", "--out", str(out)] + argv
    assert periodic_pulse.main(argv) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert (m["structure"], m["search"]) == (structure, search)
    assert m["config"]["structure"] == (argv[argv.index("--structure") + 1] if "--structure" in argv else "auto")


@pytest.mark.parametrize("argv, structure, search", [
    ([], "band", "hashgrid"),
    (["--search", "allpairs", "--structure", "band"], "band", "allpairs"),
    (["--update", "every_step", "--search", "allpairs"], "search", "allpairs"),
])
def test_metrics_record_the_structure_and_search_that_ran_1d(argv, structure, search, tmp_path):
    out = tmp_path / "o"
    argv = ["--dx", "0.5", "--quiet", "--no-figures", "--out", str(out)] + argv
    assert one_way.main(argv) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert (m["structure"], m["search"]) == (structure, search)


# -- fourth-order: order 4 where the scene takes it, refused in one line naming the preset elsewhere -----------

#: the scenes whose every face is periodic or a plane mirror wall, in one sound speed (docs/high_order.md)
ORDER4_CASES = [("periodic_pulse", ["--dim", "2"]), ("periodic_pulse", ["--dim", "3"]), ("room_modes", []),
                ("point_source_3d", []), ("interface", [])]
#: (scene, argv, a word of the scene's reason): a layer or zone, an open face, two sound speeds
REFUSED_CASES = [("one_way", [], "layers"), ("two_sources", [], "open face"), ("refraction", [], "sound speed")]


@pytest.mark.parametrize("name, argv", ORDER4_CASES, ids=[f"{n} {' '.join(a)}" for n, a in ORDER4_CASES])
def test_fourth_order_preset_builds_order_4_on_the_scenes_that_take_it(name, argv):
    """The preset's method at order 4, at 0.98 of order 4's own leapfrog limit in the scene's dimension (not the
    scene's order-2 CFL, which is above it), and the solver built from it (where order 4's scene checks run)."""
    from warp_acoustics.model.domain import build, prepare
    from warp_acoustics.physics import high_order
    from warp_acoustics.physics.kernels import get_kernel

    scene, config = _module(name).main(argv + ["--preset", "fourth-order", "--quiet"], setup_only=True)
    _valid(scene, config)
    dim = _dim(scene)
    assert (config.order, config.kernel, config.h_ratio, config.correction, config.formulation) == (
        4, "cubic", 1.3, "kgc", "linear")
    limit = high_order.max_stable_cfl(get_kernel("cubic"), 1.3, dim, time_correction=True)
    assert config.cfl == pytest.approx(0.98 * limit, abs=5e-4) and config.cfl < limit
    fs = scene if isinstance(scene, FieldScene) else plane_wave.field_scene(scene, config)
    prepare(fs, config)
    build(fs, config, prepared=True)


@pytest.mark.parametrize("name, argv, reason", REFUSED_CASES, ids=[n for n, _, _ in REFUSED_CASES])
def test_fourth_order_preset_is_refused_in_one_line_naming_it_elsewhere(name, argv, reason, tmp_path, capsys):
    main = _module(name).main
    assert main(argv + ["--preset", "fourth-order", "--quiet", "--no-figures", "--out", str(tmp_path / "a")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --preset: fourth-order sets order 4"), err
    assert reason in err[0] and "accurate" in err[0], err
    # an order given explicitly is the user's: its refusal names --order
    assert main(argv + ["--preset", "fourth-order", "--order", "4", "--quiet", "--no-figures", "--out",
                        str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: --order: 4"), err
    # and --order 2 over the preset runs its method at order 2 (nothing refused)
    _, config = main(argv + ["--preset", "fourth-order", "--order", "2", "--quiet"], setup_only=True)
    assert config.order == 2 and config.h_ratio == 1.3


def test_preset_refusal_leaves_other_errors_alone():
    from warp_acoustics.errors import ConfigError

    e = ConfigError("dx", "must be positive")
    assert presets.preset_refusal("fourth-order", None, e) is e
    o = ConfigError("order", "4 takes no layers")
    assert presets.preset_refusal("accurate", None, o) is o and presets.preset_refusal(None, None, o) is o
    assert presets.preset_refusal("fourth-order", 4, o) is o
    assert presets.preset_refusal("fourth-order", None, o).parameter == "preset"


def test_fourth_order_preset_meets_1e3_at_dx_0125_where_the_fast_preset_misses_it(device):
    """Issue 26's goal on the 2D periodic pulse (rms <= 1e-3 at dx = 0.125 m), met by the preset; the fast preset
    (the same method at order 2) misses it at that spacing (docs/high_order.md: 1.07e-4 and 4.16e-3)."""
    from scenarios import periodic_pulse

    four = periodic_pulse.run(dim=2, preset="fourth-order", dx=0.125, device=device, progress=False).metrics
    two = periodic_pulse.run(dim=2, preset="fast", dx=0.125, device=device, progress=False).metrics
    assert four["config"]["order"] == 4 and two["config"]["order"] == 2
    assert four["rms_error_rel"] <= 1e-3 < two["rms_error_rel"], (four["rms_error_rel"], two["rms_error_rel"])
