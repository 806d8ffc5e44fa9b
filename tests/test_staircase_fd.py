"""The staircase finite-difference room (analysis/staircase_fd.py) against the exact solution of its own scheme,
and the log-log crossing of two error lines (analysis/convergence.py).

On a square room whose walls lie on the grid's faces (rigid) or whose outside nodes carry p = 0 (release), the
room's standing waves are exact eigenvectors of the staggered scheme: p_ij = cos(k_x x_i) cos(k_y y_j) (rigid,
k = π a / L) or sin(π a (i + 1) / (m + 1)) sin(...) over the m fluid nodes and the outside ones (release), with
Ω² = (2 c0 / h)² (sin²(k_x h / 2) + sin²(k_y h / 2)). From u^(-1/2) = 0 leapfrog gives
p^n = p^0 [cos nθ + (cos θ - 1) / sin θ sin nθ], cos θ = 1 - (Ω dt)² / 2: the run must match to round-off.
"""

import math

import numpy as np
import pytest

from warp_acoustics.analysis import staircase_fd
from warp_acoustics.analysis.convergence import loglog_crossing
from warp_acoustics.errors import ConfigError

C0, RHO0 = 340.0, 1.2


def square_spec(wall, m, h, a, b, courant=0.6, t_end=0.01):
    L = m * h
    origin, n = staircase_fd.grid_of({"box": [0.0, L, 0.0, L]}, h)
    x = origin + h * np.arange(n)
    if wall == "rigid":
        kx, ky = math.pi * a / L, math.pi * b / L
        px, py = np.cos(kx * x), np.cos(ky * x)
    else:  # the nodes inside are those with 0 < x < L; the outside neighbours at -h/2 and L + h/2 hold p = 0
        kx, ky = math.pi * a / (L + h), math.pi * b / (L + h)
        px, py = np.sin(kx * (x + 0.5 * h)), np.sin(ky * (x + 0.5 * h))
    p0 = np.outer(px, py)
    spec = dict(shape={"box": [0.0, L, 0.0, L]}, wall=wall, h=h, c0=C0, rho0=RHO0, courant=courant, t_end=t_end,
                p0=p0.tolist(), probes=[[0.31 * L, 0.52 * L], [0.77 * L, 0.2 * L]], backend="numpy")
    omega = 2 * C0 / h * math.sqrt(math.sin(kx * h / 2) ** 2 + math.sin(ky * h / 2) ** 2)
    return spec, p0, omega


def discrete_factor(omega, dt, n):
    theta = math.acos(1.0 - 0.5 * (omega * dt) ** 2)
    return math.cos(n * theta) + (math.cos(theta) - 1.0) / math.sin(theta) * math.sin(n * theta)


@pytest.mark.parametrize("wall", ["rigid", "release"])
@pytest.mark.parametrize("a,b", [(1, 0), (2, 3)])
def test_a_square_rooms_standing_wave_is_the_schemes_eigenvector(wall, a, b):
    if wall == "release" and b == 0:
        b = 1
    spec, p0, omega = square_spec(wall, 12, 0.05, a, b)
    out = staircase_fd.run_numpy(spec)
    s = staircase_fd.setup(spec)
    expect = p0 * s["fluid"] * discrete_factor(omega, out["dt"], out["n_steps"])
    assert out["n_fluid"] == 144
    assert np.abs(out["p_end"] - expect).max() < 1e-11 * np.abs(p0).max()
    # the probes record the same field, bilinear in the nodes, at every step
    k = out["n_steps"] // 3
    idx, wts = s["idx"], s["wts"]
    np.testing.assert_allclose(out["p"][k], (p0.ravel()[idx] * wts).sum(1) * discrete_factor(omega, out["dt"], k),
                               atol=1e-11)
    assert out["t"][-1] == pytest.approx(spec["t_end"], rel=1e-12)


def test_the_frequency_converges_to_the_rooms_at_second_order():
    """Ω → c0 |k| as h → 0 (the scheme's dispersion, second order): the exact room's frequency in the limit."""
    errs = []
    for m in (8, 16, 32):
        L = 1.0
        _, _, omega = square_spec("rigid", m, L / m, 2, 1)
        errs.append(abs(omega / (C0 * math.pi * math.sqrt(5.0)) - 1.0))
    assert 3.8 < errs[0] / errs[1] < 4.2 and 3.8 < errs[1] / errs[2] < 4.2


def test_the_disc_staircase_masks():
    """Rigid faces move only between two fluid nodes; release faces beside any; the disc's nodes inside R."""
    spec = dict(shape={"disc": 1.0}, wall="rigid", h=0.1, c0=C0, rho0=RHO0, t_end=0.001,
                pulse=dict(centre=[0.0, 0.0], sigma=0.2, amplitude=1.0), probes=[[0.0, 0.0]])
    s = staircase_fd.setup(spec)
    x = s["origin"] + s["h"] * np.arange(s["n"])
    r = np.hypot(*np.meshgrid(x, x, indexing="ij"))
    assert np.array_equal(s["fluid"], r < 1.0)
    f = s["fluid"]
    assert np.array_equal(s["mx"][:-1] > 0, f[:-1] & f[1:])
    rel = staircase_fd.face_masks(f, "release")
    assert np.array_equal(rel[1][:, :-1] > 0, f[:, :-1] | f[:, 1:])
    assert not f[0].any() and not f[-1].any() and not f[:, 0].any()  # an outside node beyond every side


def test_bad_spec_refused():
    spec, _, _ = square_spec("rigid", 6, 0.1, 1, 0, courant=0.75)
    with pytest.raises(ValueError, match="courant"):
        staircase_fd.setup(spec)
    spec["courant"] = 0.5
    spec["probes"] = [[5.0, 5.0]]
    with pytest.raises(ValueError, match="probes"):
        staircase_fd.setup(spec)
    with pytest.raises(ValueError, match="wall"):
        staircase_fd.face_masks(np.ones((3, 3), bool), "soft")


def test_loglog_crossing():
    """y = 1/x and y = 10/x² (both straight on log-log axes) cross at x = 10, y = 0.1; beyond it the second is
    lower. Lines that do not cross, or ranges that do not overlap, give no crossing."""
    xa = [1.0, 3.0, 100.0]
    xb = [2.0, 50.0, 1000.0]
    cross = loglog_crossing(xa, [1 / x for x in xa], xb, [10 / x**2 for x in xb])
    assert len(cross) == 1
    assert cross[0]["x"] == pytest.approx(10.0, rel=1e-12)
    assert cross[0]["y"] == pytest.approx(0.1, rel=1e-12)
    assert cross[0]["below_after"] == "b"
    assert loglog_crossing(xb, [10 / x**2 for x in xb], xa, [1 / x for x in xa])[0]["below_after"] == "a"
    assert loglog_crossing(xa, [1 / x for x in xa], xb, [0.1 / x for x in xb]) == []
    assert loglog_crossing([1, 2], [1, 1], [3, 4], [2, 0.1]) == []
    with pytest.raises(ConfigError, match="positive"):
        loglog_crossing([1, 2], [1, 0], [1, 2], [1, 1])
