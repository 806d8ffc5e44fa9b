"""A rigid shoebox against the image-source method (exact for rigid walls: Allen & Berkley): the SPH receiver signal
against pyroomacoustics' image sources and against the image sum of the project's Green's function
(analysis/shoebox.py, physics/images.py), in a small room over a short window at a low band."""

import math

import numpy as np
import pytest

from warp_acoustics.analysis import rir, shoebox
from warp_acoustics.model.config import SolverConfig
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.physics import analytic, images
from warp_acoustics.scenes.field_scene import METHOD_DEFAULTS

pra = pytest.importorskip("pyroomacoustics")

ROOM = (0.6, 0.5, 0.4)
DX = 0.025
F0 = rir.resolved_frequency_hz(340.0, DX) / 3.0  # the pulse's spectrum within the resolved band
WINDOW = 0.01
SOURCE = PointSource((0.2, 0.2, 0.175), 1e-4, "gaussian", F0, delay=1.5 / F0)
RECEIVERS = [[0.425, 0.3, 0.225], [0.125, 0.375, 0.125]]


def _config():
    return SolverConfig(dx=DX, **dict(METHOD_DEFAULTS, cfl=1.78), progress=False)


@pytest.fixture(scope="module")
def rigid():
    return shoebox.compare(ROOM, SOURCE, RECEIVERS, _config(), WINDOW, walls="rigid")


def test_image_sum_of_one_wall_is_the_free_field_and_its_mirror():
    """Only the low x wall reflecting (the others R = 0): the direct sound plus one image at (-x_s, y_s, z_s)."""
    walls = {(a, s): 0.0 for a in range(3) for s in ("low", "high")}
    walls[(0, "low")] = 1.0
    xr = np.array([[0.4, 0.3, 0.2]])
    t = np.linspace(0.0, 0.02, 41)
    p = images.image_pressure(xr, t, SOURCE, ROOM, 1.2, 340.0, walls)[:, 0]
    direct = np.linalg.norm(xr[0] - SOURCE.position)
    mirror = np.linalg.norm(xr[0] - np.array([-SOURCE.position[0], *SOURCE.position[1:]]))
    exact = [analytic.monopole_pressure(np.array([direct, mirror]), ti, SOURCE, 1.2, 340.0, 3).sum() for ti in t]
    np.testing.assert_allclose(p, exact, rtol=1e-12, atol=1e-15)


def test_the_peer_is_the_image_sum(rigid):
    """pyroomacoustics' response (its amplitude convention, filter delay and fractional delays) against the exact
    image sum: the check that the peer is used right."""
    assert np.all(rigid["nrms_peer_images"] <= 2e-3)


def test_sph_in_a_rigid_shoebox_agrees_with_the_image_sources(rigid):
    assert np.all(rigid["nrms_sph_peer"] <= 2e-2)
    assert np.all(rigid["nrms_sph_images"] <= 2e-2)


def test_sph_probes_agree_closer(rigid):
    """SPH probes (the Shepard average, its spread factor on the references) leave out what the nearest particle
    records beyond the field (docs/room_acoustics.md, which probes): a tolerance four times tighter."""
    sph = shoebox.compare(ROOM, SOURCE, RECEIVERS, _config(), WINDOW, walls="rigid", probe_method="sph")
    assert np.all(sph["nrms_sph_peer"] <= 5e-3)
    assert np.all(sph["nrms_sph_images"] <= 5e-3)


def test_a_wrong_wall_is_far_outside_the_tolerance(rigid):
    """The same room with pressure-release walls (R = -1) against the rigid room's peer: the tolerance above tells
    the walls apart by far."""
    release = shoebox.compare(ROOM, SOURCE, RECEIVERS, _config(), WINDOW, walls="release", peer=False)
    assert release["p_peer"] is None
    assert np.all(shoebox.nrms(release["p_sph"], rigid["p_peer"]) > 0.3)


def test_pyroomacoustics_amplitude_convention_is_measured():
    """The direct sound's taps sum to its amplitude at 1 m: 1 / (4 pi) or 1, the two conventions it has had."""
    a = shoebox.peer_amplitude()
    assert min(abs(a - 1.0), abs(a - 1.0 / (4.0 * math.pi))) < 5e-3
