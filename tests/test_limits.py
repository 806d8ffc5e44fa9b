"""The resolution and duration checks: refused runs name the limit; forced ones run and are marked.

The resolution limit is tied to measurement: just below it even the best
measured configuration (the accurate preset) misses 10 % of pA over 4
wavelengths, just above it that configuration meets it. The duration limit is
where the exact solution stops holding: past it the wave reflects at the open
far end and the run no longer matches the incoming wave.
"""

import math

import numpy as np
import pytest

from scenarios import counter_propagating, one_way
from warp_acoustics import ConfigError, Medium, SolverConfig
from warp_acoustics.model.domain import FieldScene
from warp_acoustics.model.geometry import Box
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.scenes.field_scene import run_field_scene
from warp_acoustics.scenes import plane_wave as scene_mod
from warp_acoustics.analysis.resolution import resolution_point

LIMIT = scene_mod.MIN_POINTS_PER_WAVELENGTH


def test_the_resolution_limit_is_where_the_best_method_stops_carrying_the_wave():
    below = resolution_point(one_way, "accurate", 0.8 * LIMIT, 0.05, 4.0)
    above = resolution_point(one_way, "accurate", 1.2 * LIMIT, 0.05, 4.0)
    assert below["rms_error_rel"] > 0.1, below   # the refusal is justified
    assert above["rms_error_rel"] <= 0.1, above  # and not stricter than the best method needs


def test_under_resolved_run_is_refused_naming_dx_and_the_limit_and_forced_is_marked():
    with pytest.raises(ConfigError) as e:
        one_way.run(dx=0.05, omega=1e6)
    assert e.value.parameter == "dx" and f"{LIMIT:g}" in str(e.value) and "0.0427 points per wavelength" in str(e.value)
    r = one_way.run(dx=0.05, omega=1e6, t_end=0.01, allow_under_resolved=True)
    assert r.metrics["forced"] == ["under_resolved"] and "points per wavelength" in r.metrics["warnings"][0]
    assert "forced" not in one_way.run(dx=0.5, t_end=0.05).metrics


def test_past_the_front_reaching_the_end_the_exact_solution_stops_holding():
    length, c0 = 80.0, 340.0
    t_valid = length / c0
    ok = one_way.run(dx=0.1, t_end=0.98 * t_valid)
    assert "forced" not in ok.metrics and ok.metrics["rms_error_rel"] < 1e-2
    with pytest.raises(ConfigError) as e:
        one_way.run(dx=0.1, t_end=1.3 * t_valid)
    assert e.value.parameter == "t_end" and f"{t_valid:.6g}" in str(e.value)
    # forced: it runs, is marked, and the reflected wave makes it disagree with the incoming one
    late = one_way.run(dx=0.1, t_end=1.3 * t_valid, allow_long_run=True)
    assert late.metrics["forced"] == ["long_run"]
    assert late.metrics["rms_error_rel"] > 10 * ok.metrics["rms_error_rel"]


def test_counter_propagating_driven_zones_past_length_over_c0_are_refused_unless_forced():
    t_valid = 150.0 / 340.0
    with pytest.raises(ConfigError) as e:
        counter_propagating.run(dx=0.5, t_end=1.02 * t_valid, zones="driven")
    assert e.value.parameter == "t_end" and f"{t_valid:.6g}" in str(e.value)
    r = counter_propagating.run(dx=0.5, t_end=1.02 * t_valid, zones="driven", allow_long_run=True)
    assert r.metrics["forced"] == ["long_run"] and r.status == "ok"
    # transparent zones (the default) absorb the arriving wave: no limit
    assert "forced" not in counter_propagating.run(dx=0.5, t_end=1.02 * t_valid).metrics


def test_domain_shorter_than_the_support_names_the_real_domain():
    with pytest.raises(ConfigError) as e:
        one_way.run(dx=50.0, allow_under_resolved=True)
    # the default domain is -10 m to 80 m: 90 m, of which two particles at 0 and 50 m span 50 m
    assert e.value.parameter == "dx" and "90 m domain [-10, 80] m" in str(e.value) and "spanning 50 m" in str(e.value)


def test_a_method_without_a_threshold_says_what_its_finest_point_measured():
    """No ppw from which on the error holds (an error floor above the tolerance, as the paper's method has):
    the line names the finest point's error and where it held, never 'nan points per wavelength'."""
    from warp_acoustics.analysis.resolution import threshold, threshold_text

    rows = [dict(points_per_wavelength=p, status="ok", rms_error_rel=e)
            for p, e in ((10, 0.6), (20, 0.09), (40, 0.15), (80, 0.2))]
    limit = threshold(rows, 0.1)
    text = threshold_text("paper", limit, rows, 0.1)
    assert math.isnan(limit) and "nan" not in text
    assert "finest 80 points per wavelength the rms error is 0.2 pA" in text and "only at 20" in text
    good = [dict(r, rms_error_rel=r["rms_error_rel"] / 10) for r in rows]
    assert threshold_text("x", threshold(good, 0.1), good, 0.1).endswith("from 10 points per wavelength on")


def test_a_forced_run_warns_once_and_records_it_in_every_dimension(capsys):
    """One resolution check for every scene: a forced 1D plane-wave run says its warning once and
    metrics.json records it; a forced 2D point-source run records it too."""
    r = one_way.run(dx=0.05, omega=1e6, t_end=0.002, allow_under_resolved=True, progress=True)
    said = capsys.readouterr()
    assert (said.out + said.err).count("points per wavelength") == 1, said
    assert r.metrics["forced"] == ["under_resolved"] and len(r.metrics["warnings"]) == 1
    box = Box((0.0, 0.0), (1.0, 0.48), (True, True))
    tone = PointSource((0.5, 0.24), 1e-3, "harmonic", 1000.0)  # 343 / 1000 / 0.04 = 8.6 points per wavelength
    sc = FieldScene("room", box, Medium(343.0, 1.2), 2e-4, 1.0, exact=lambda x, t, s: (np.zeros(len(x)), None),
                    sources=[tone])
    res = run_field_scene(sc, SolverConfig(dx=0.04, h_ratio=1.3, cfl=1.5, allow_under_resolved=True))
    assert res.metrics["forced"] == ["under_resolved"] and "8.58 points per wavelength" in res.metrics["warnings"][0]
    with pytest.raises(ConfigError) as e:
        run_field_scene(sc, SolverConfig(dx=0.04, h_ratio=1.3, cfl=1.5))
    assert e.value.parameter == "dx"
