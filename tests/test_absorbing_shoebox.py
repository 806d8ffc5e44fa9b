"""An absorbing shoebox (issue 24, item 3): the SPH room's energy decay against the image sum with the plane-wave
R(θ) of its locally reacting walls, in a band above the room's lowest modes (analysis/absorbing_shoebox.py), and
the statistical absorption coefficient against its defining integral."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from warp_acoustics.analysis import absorbing_shoebox as ab
from warp_acoustics.analysis import rir
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.boundaries import wall_impedance
from warp_acoustics.model.config import SolverConfig
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.scenes.field_scene import METHOD_DEFAULTS

ROOM = (0.6, 0.5, 0.4)
DX = 0.025
F_RES = rir.resolved_frequency_hz(340.0, DX)
BAND = (354.0, F_RES)
F0 = 0.6 * F_RES
SOURCE = PointSource(tuple(ab.on_particles([0.19, 0.19, 0.17], DX)), 1e-4, "ricker", F0, delay=1.5 / F0)
RECEIVERS = ab.on_particles([[0.43, 0.31, 0.22], [0.13, 0.39, 0.12]], DX)
Z = wall_impedance(absorption=0.5)
T_END = 0.06
LEVELS = (-5.0, -25.0)  # the decay's range, dB (T20's): the EDC's slope between them
PROBES = "sph"  # the Shepard average (the nearest particle also records a component the walls do not absorb)


def _config():
    return SolverConfig(dx=DX, **dict(METHOD_DEFAULTS, cfl=1.78), progress=False)


def _slope(h, fs, levels=LEVELS):
    """The EDC's decay rate, dB/s, by least squares between ``levels`` (dB)."""
    t, edc = rir.schroeder_db(h, fs)
    i0, i1 = int(np.flatnonzero(edc <= levels[0])[0]), int(np.flatnonzero(edc <= levels[1])[0])
    return float(np.polyfit(t[i0:i1 + 1], edc[i0:i1 + 1], 1)[0])


@pytest.fixture(scope="module")
def absorbing():
    sph = ab.run_sph(ROOM, SOURCE, RECEIVERS, _config(), T_END, Z, band=BAND, probe_method=PROBES)
    refs = ab.reference_decays(ROOM, SOURCE, sph["positions"], sph["t"], sph["table"], band=sph["band_hz"],
                               peer=False)
    return sph, refs


@pytest.mark.parametrize("z", [0.3, 1.0, 1.567, 5.83, 20.0])
def test_statistical_absorption_is_the_paris_integral(z):
    """α_st = ∫ α(θ) sin 2θ dθ, α(θ) = 1 - R(θ)^2: the closed form against quadrature of reflection_exact's
    plane-wave R(θ)."""
    from warp_acoustics.model.boundaries import reflection_exact

    integral = quad(lambda th: (1.0 - reflection_exact(z, math.degrees(th)) ** 2) * math.sin(2.0 * th),
                    0.0, 0.5 * math.pi, epsabs=1e-13)[0]
    assert abs(float(ab.statistical_absorption(z)) - integral) < 1e-10
    assert abs(float(ab.normal_absorption(z)) - (1.0 - reflection_exact(z, 0.0) ** 2)) < 1e-14


def test_statistical_absorption_peaks_near_0_95():
    """Its maximum, about 0.951 at ζ about 1.567 (Vigran, Building Acoustics, fig. 3.14: 0.95 at 1.6)."""
    z = np.linspace(1.0, 2.5, 3001)
    a = ab.statistical_absorption(z)
    assert abs(a.max() - 0.951) < 1e-3 and abs(z[np.argmax(a)] - 1.567) < 0.01


def test_the_blocked_image_sum_is_physics_images():
    """analysis/absorbing_shoebox.image_sum (blocks of times, the images near each block) against
    physics/images.image_pressure (every image at every time), with R(θ) on every wall."""
    from warp_acoustics.physics import images

    walls = {k: ab.reflection(Z) for k in ab.wall_impedances(Z)}
    t = np.arange(0.0, 0.012, 1.3e-4)
    fast = ab.image_sum(RECEIVERS, t, SOURCE, ROOM, 1.2, 340.0, walls)
    full = images.image_pressure(RECEIVERS, t, SOURCE, ROOM, 1.2, 340.0, walls)
    assert np.max(np.abs(fast - full)) <= 1e-12 * np.max(np.abs(full))


def test_sph_decay_rate_agrees_with_the_angle_dependent_image_sum(absorbing):
    """The decay (EDC from -5 to -25 dB, T20's range) of the SPH receivers in the band against the image sum with
    R(θ) of the same Z: within 10 % at each receiver."""
    sph, refs = absorbing
    for k in range(len(RECEIVERS)):
        s = _slope(sph["rr"]["h"][k], sph["rr"]["fs"])
        r = _slope(refs["images_angle"]["h"][k], refs["images_angle"]["fs"])
        assert s < 0 and r < 0
        assert abs(s / r - 1.0) < 0.10, (k, s, r)


def test_rigid_walls_break_the_decay_rate(absorbing):
    """The same room with rigid walls keeps its energy in the band: where the absorbing room's image sum has fallen
    from -5 to -25 dB, the rigid room's EDC (which falls only as the record's end nears) is still above -22 dB."""
    _, refs = absorbing
    rigid = ab.run_sph(ROOM, SOURCE, RECEIVERS, _config(), T_END, "rigid", band=BAND, probe_method=PROBES)
    for k in range(len(RECEIVERS)):
        _, edc = rir.schroeder_db(rigid["rr"]["h"][k], rigid["rr"]["fs"])
        r = _slope(refs["images_angle"]["h"][k], refs["images_angle"]["fs"])
        i0 = int(np.flatnonzero(edc <= LEVELS[0])[0])
        t_ref = (LEVELS[1] - LEVELS[0]) / -r  # the absorbing room's time from -5 to -25 dB
        j = min(i0 + int(round(t_ref * rigid["rr"]["fs"])), edc.size - 1)
        assert edc[j] > LEVELS[1] + 3.0, (k, edc[j])


def test_bad_walls_and_bands_are_refused():
    with pytest.raises(ConfigError, match="walls"):
        ab.wall_impedances({(0, "low"): -1.0})
    with pytest.raises(ConfigError, match="band"):
        ab.octave_band_within((354.0, 2.0 * F_RES), SOURCE, 340.0, DX)
    with pytest.raises(ConfigError, match="dx"):
        ab.solver_walls(ab.wall_impedances(Z), (0.61, 0.5, 0.4), DX)
