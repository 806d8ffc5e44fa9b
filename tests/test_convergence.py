"""Order of convergence of the scheme, fitted on log-log axes (warp_acoustics.analysis.convergence).

Expected orders, from the analysis of the scheme (docs/accuracy.md): the bulk
wave's phase error is that of a second-order operator, (k h)^2 k x; the front is
a kink that the operator's dispersion widens as (beta h^2 c0 t)^(1/3), so the
error there falls as h^(2/3) and the whole-domain rms, front-dominated, as h.
``python -m benchmarks.convergence_slopes`` prints the fitted slopes. Prescribing
the driven particles' velocity at whole instead of half steps (a first-order
staggering error at the zone boundary) puts the phase and smooth-rms slopes
outside their bands.
"""

from __future__ import annotations

import numpy as np
import pytest
import warp as wp

from scenarios import one_way
from warp_acoustics import ConfigError
from warp_acoustics.analysis.convergence import convergence_study, fit_order

wp.config.log_level = 30


def test_fit_order_recovers_a_power_law():
    dx = np.array([0.4, 0.2, 0.1, 0.05])
    f = fit_order(dx, 3.0 * dx**2)
    assert f["slope"] == pytest.approx(2.0, abs=1e-12)
    assert f["prefactor"] == pytest.approx(3.0, rel=1e-12)
    assert f["max_log_residual"] < 1e-12


@pytest.mark.parametrize("dx, err", [([0.1], [1e-3]), ([0.1, 0.1], [1e-3, 2e-3]), ([0.2, 0.1], [1e-3, 0.0]),
                                     ([0.2, 0.1], [1e-3, float("nan")])])
def test_fit_order_refuses_what_has_no_slope(dx, err):
    with pytest.raises(ConfigError):
        fit_order(dx, err)


@pytest.fixture(scope="module")
def study(device):
    return convergence_study(one_way, [0.4, 0.2, 0.1], formulation="linear", device=device)


def test_bulk_wave_converges_at_second_order(study):
    assert 1.7 <= study["slopes"]["phase_error_rad"] <= 2.4, study["slopes"]
    assert 1.4 <= study["slopes"]["rms_error_rel_smooth"] <= 2.0, study["slopes"]


def test_front_limits_the_whole_domain_to_first_order(study):
    assert 0.85 <= study["slopes"]["rms_error_rel"] <= 1.35, study["slopes"]
    assert 0.55 <= study["slopes"]["front_overshoot_rel"] <= 0.95, study["slopes"]


def test_uncorrected_h_1_3_does_not_converge(device):
    """M1 = 1.0224 at h = 1.3 dx: a fixed phase-speed error, slope ~ 0 at any dx."""
    s = convergence_study(one_way, [0.4, 0.2], keys=("rms_error_rel_smooth",), h_ratio=1.3, formulation="linear",
                          device=device)
    assert abs(s["slopes"]["rms_error_rel_smooth"]) < 0.2
