"""The mirror model's quadratic MLS (model/filling.py, ``order=2``): exact for every quadratic field at the ghosts'
mirror points, where the first-order weights are not, and where its moments are singular the first-order weights."""

import numpy as np
import pytest

from warp_acoustics.errors import ConfigError
from warp_acoustics.model import filling, obstacles, shapes
from warp_acoustics.physics.kernels import get_kernel

DX = 0.02
H = 1.3 * DX


def _quadratic(x):
    return 0.3 + 2.0 * x[:, 0] - 1.5 * x[:, 1] + 7.0 * x[:, 0] ** 2 - 4.0 * x[:, 0] * x[:, 1] + 5.0 * x[:, 1] ** 2


@pytest.mark.parametrize("where", ["disc room", "cylinder"])
def test_quadratic_mls_reproduces_a_quadratic_field_at_the_mirror_points(where):
    kern = get_kernel("cubic")
    if where == "disc room":
        dom = shapes.disc((0.013, -0.007), 0.3)
        f = filling.fill(dom, DX, kern.radius(H))
    else:
        dom = obstacles.DiscObstacle((0.0, 0.0), 0.1, (-0.3, -0.3), (0.3, 0.3))
        f = obstacles.fill_around(dom, DX, kern.radius(H))
    field = _quadratic(f.x)
    exact = _quadratic(f.mirror)
    errors = {}
    for order in (1, 2):
        gw = filling.ghost_wall(f, "rigid", kern, H, order=order)
        a = gw.matrix(f.x.shape[0])
        np.testing.assert_allclose(np.asarray(a.sum(axis=1)).ravel(), 1.0, rtol=0, atol=1e-10)
        errors[order] = np.abs(a @ field - exact).max()
    scale = np.abs(exact).max()
    assert errors[2] < 1e-9 * scale
    assert errors[1] > 1e-4 * scale             # the first-order weights miss the curvature of the field


def test_quadratic_mls_falls_back_to_first_order_where_its_moments_are_singular():
    # two collinear rows of particles: the quadratic moments across them are singular, the linear ones along not
    x = np.array([[i * DX, j * DX] for i in range(-3, 4) for j in (0, 1)], dtype=float)
    pts = np.array([[0.3 * DX, 0.5 * DX]])
    kern = get_kernel("cubic")
    w1 = filling.interpolation_weights(pts, x, np.full(len(x), DX**2), kern, H, order=1)
    w2 = filling.interpolation_weights(pts, x, np.full(len(x), DX**2), kern, H, order=2)
    np.testing.assert_allclose(w2[2], w1[2], rtol=0, atol=1e-12)


def test_a_bad_order_is_refused_naming_it():
    kern = get_kernel("cubic")
    f = filling.fill(shapes.disc((0.0, 0.0), 0.3), DX, kern.radius(H))
    for kw in (dict(order=3), dict(order=0), dict(model="dummy", order=2)):
        with pytest.raises(ConfigError) as e:
            filling.ghost_wall(f, "rigid", kern, H, **kw)
        assert e.value.parameter == "order"
