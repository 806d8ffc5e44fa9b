"""Exact disc modes (physics/modes.py) against tabulated Bessel zeros (Abramowitz & Stegun, tables 9.5)."""

import math

import pytest

from warp_acoustics.errors import ConfigError
from warp_acoustics.physics import modes

# (m, n, zero) to 4 decimals, lowest first
RIGID = [(1, 1, 1.8412), (2, 1, 3.0542), (0, 1, 3.8317), (3, 1, 4.2012), (4, 1, 5.3176), (1, 2, 5.3314),
         (5, 1, 6.4156), (2, 2, 6.7061), (0, 2, 7.0156), (6, 1, 7.5013)]
RELEASE = [(0, 1, 2.4048), (1, 1, 3.8317), (2, 1, 5.1356), (0, 2, 5.5201), (3, 1, 6.3802), (1, 2, 7.0156),
           (4, 1, 7.5883), (2, 2, 8.4172), (0, 3, 8.6537), (5, 1, 8.7715)]


@pytest.mark.parametrize("wall, table", [("rigid", RIGID), ("release", RELEASE)])
def test_ten_lowest_disc_modes_are_the_tabulated_zeros(wall, table):
    got = modes.disc_mode_frequencies(1.0, 10, c0=340.0, wall=wall)
    assert [(r["m"], r["n"]) for r in got] == [(m, n) for m, n, _ in table]
    for r, (m, n, z) in zip(got, table):
        assert abs(r["z"] - z) < 6e-5
        assert r["f_hz"] == pytest.approx(340.0 * z / (2 * math.pi), abs=1e-2)
        assert r["multiplicity"] == (1 if m == 0 else 2)


def test_frequencies_scale_as_c0_over_radius_and_the_constant_mode_is_excluded():
    a = modes.disc_mode_frequencies(2.0, 3, c0=340.0, wall="rigid")
    b = modes.disc_mode_frequencies(1.0, 3, c0=170.0, wall="rigid")
    assert [r["f_hz"] for r in a] == pytest.approx([r["f_hz"] for r in b], rel=1e-14)
    assert min(r["z"] for r in a) > 1.8                      # no f = 0 line


@pytest.mark.parametrize("kw, field", [(dict(wall="soft"), "wall"), (dict(n_modes=0), "n_modes"),
                                       (dict(radius=-1.0), "radius")])
def test_bad_input_names_the_parameter(kw, field):
    args = dict(radius=1.0, n_modes=10, c0=340.0, wall="rigid")
    args.update(kw)
    with pytest.raises(ConfigError) as e:
        modes.disc_mode_frequencies(**args)
    assert e.value.parameter == field
