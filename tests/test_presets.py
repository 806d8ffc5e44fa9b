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
from warp_acoustics import SolverConfig, cli, presets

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
