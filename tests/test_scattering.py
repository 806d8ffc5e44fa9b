"""The exact rigid-cylinder scattering series (physics/scattering.py) against physics: the rigid wall's condition,
the series' convergence, the long- and short-wave limits, and the incident wave's own expansion."""

import numpy as np
import pytest
from scipy.special import jv

from warp_acoustics.errors import ConfigError
from warp_acoustics.physics import scattering

THETA = np.linspace(0.0, np.pi, 13)


@pytest.mark.parametrize("ka", [0.3, 2.0, 7.5])
def test_the_total_field_has_no_normal_velocity_on_the_cylinder(ka):
    a = 0.1
    k = ka / a
    dps = scattering.rigid_cylinder_scattered_radial_derivative(a, THETA, ka, a, amplitude=2.0)
    dpi = 2.0 * 1j * k * np.cos(THETA) * np.exp(1j * ka * np.cos(THETA))      # ∂/∂r of p0 e^{i k r cos θ}
    assert np.abs(dps + dpi).max() < 1e-10 * np.abs(dpi).max()
    # the derivative is that of the field (central differences)
    e = 1e-6 * a
    fd = (scattering.rigid_cylinder_scattered(1.3 * a + e, THETA, ka, a, 2.0)
          - scattering.rigid_cylinder_scattered(1.3 * a - e, THETA, ka, a, 2.0)) / (2 * e)
    np.testing.assert_allclose(fd, scattering.rigid_cylinder_scattered_radial_derivative(1.3 * a, THETA, ka, a, 2.0),
                               rtol=0, atol=1e-6 * np.abs(fd).max())


def test_the_series_has_converged_with_its_default_terms():
    r = np.array([1.0, 1.5, 4.0])[:, None]
    for ka in (0.5, 2.0, 20.0):
        default = scattering.rigid_cylinder_scattered(r, THETA[None, :], ka)
        more = scattering.rigid_cylinder_scattered(r, THETA[None, :], ka,
                                                   n_terms=2 * scattering.terms_needed(ka * 4.0))
        assert np.abs(default - more).max() < 1e-12
        fewer = scattering.rigid_cylinder_scattered(r, THETA[None, :], ka, n_terms=max(1, int(ka) - 1))
        assert np.abs(fewer - default).max() > 1e-3        # the terms near n = k r matter


def test_the_jacobi_anger_expansion_the_series_rests_on():
    # e^{i x cos θ} = Σ ε_n i^n J_n(x) cos nθ: the incident wave the coefficients are matched to
    x = 3.0
    n = np.arange(60)
    eps = np.where(n == 0, 1.0, 2.0)
    s = np.sum(eps[:, None] * (1j ** n)[:, None] * jv(n, x)[:, None] * np.cos(n[:, None] * THETA[None, :]), axis=0)
    np.testing.assert_allclose(s, np.exp(1j * x * np.cos(THETA)), rtol=0, atol=1e-13)


def test_the_long_wave_limit_is_the_dipole_i_ka_cos_theta_on_the_surface():
    ka = 1e-3
    ps = scattering.rigid_cylinder_scattered(1.0, np.array([0.0, np.pi]), ka)
    np.testing.assert_allclose(ps / (1j * ka * np.array([1.0, -1.0])), 1.0, rtol=1e-2)


def test_the_short_wave_limit_reflects_at_the_lit_point_and_cancels_in_the_shadow():
    lit = [abs(scattering.rigid_cylinder_scattered(1.0, np.pi, ka) * np.exp(1j * ka) - 1.0) for ka in (20.0, 100.0)]
    dark = [abs(scattering.rigid_cylinder_scattered(1.0, 0.0, ka) + np.exp(1j * ka)) for ka in (20.0, 100.0)]
    assert lit[1] < 0.02 and lit[1] < 0.5 * lit[0]      # specular reflection: p_s = p0 e^{-ika} at θ = π
    assert dark[1] < 0.05 and dark[1] < 0.5 * dark[0]   # the shadow: p_s -> -p_i at θ = 0


def test_bad_input_is_refused_naming_the_parameter():
    for kw, name in ((dict(ka=0.0), "ka"), (dict(ka=-1.0), "ka"), (dict(radius=0.0), "radius")):
        args = {**dict(ka=2.0, radius=1.0), **kw}
        with pytest.raises(ConfigError) as e:
            scattering.rigid_cylinder_scattered(1.5, 0.0, args["ka"], args["radius"])
        assert e.value.parameter == name
    with pytest.raises(ConfigError) as e:
        scattering.rigid_cylinder_scattered(0.5, 0.0, 2.0, 1.0)
    assert e.value.parameter == "r"
