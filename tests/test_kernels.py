"""Smoothing kernels: the continuous properties every SPH kernel must have, the device
function against the host formulas, and the discrete lattice gradient moment.

Expected values come from the definitions, not from the code under test: a kernel
W(r, h) must integrate to 1 over R^d, dW/dr must be the derivative of W, and
integrating by parts, -∫ x_a ∂W/∂x_a dV = ∫ W dV = 1 (the SPH gradient of f = x
is exact in the continuum).
"""

from typing import Any

import numpy as np
import pytest
import warp as wp

from warp_acoustics.physics import stability
from warp_acoustics.physics.kernels import KERNELS, dshape_dq
from warp_acoustics.model.geometry import tube

DIMS = (1, 2, 3)
KERNEL_NAMES = sorted(KERNELS)
H_VALUES = (0.37, 1.9)  # not 1, so that a wrong power of h cannot hide


def surface(r, dim):
    """Measure of the sphere of radius r in R^dim: 2, 2 pi r, 4 pi r^2."""
    return {1: 2.0 * np.ones_like(r), 2: 2.0 * np.pi * r, 3: 4.0 * np.pi * r**2}[dim]


def radial_nodes(kernel, h, per_unit=12):
    """Gauss-Legendre nodes and weights on [0, support h], one panel per unit of q.

    All four kernels are polynomials in q between consecutive integers, of degree
    at most 11 (times r^2 from the 3D surface factor), so 12 nodes per panel
    integrate them exactly up to round-off.
    """
    g, w = np.polynomial.legendre.leggauss(per_unit)
    edges = np.arange(0.0, np.ceil(kernel.support) + 1.0)
    edges = edges[edges <= kernel.support]
    r, wt = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        r.append(h * (a + (b - a) * (g + 1.0) / 2.0))
        wt.append(h * (b - a) / 2.0 * w)
    return np.concatenate(r), np.concatenate(wt)


@pytest.mark.parametrize("h", H_VALUES)
@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("name", KERNEL_NAMES)
def test_normalisation(name, dim, h):
    """∫ W dV = ∫_0^{support h} S_d(r) W(r, h) dr = 1 (guards sigma_d and the h^-d factor)."""
    k = KERNELS[name]
    r, wt = radial_nodes(k, h)
    integral = np.sum(wt * surface(r, dim) * k.w(r, h, dim))
    assert integral == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("h", H_VALUES)
@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("name", KERNEL_NAMES)
def test_derivative_matches_finite_difference(name, dim, h):
    """dW/dr equals the central difference of W (guards F' and its sigma_d / h^(d+1) scale)."""
    k = KERNELS[name]
    r = h * np.linspace(0.0, k.support, 403)[1:-1]
    e = 1e-6 * h
    fd = (k.w(r + e, h, dim) - k.w(r - e, h, dim)) / (2.0 * e)
    exact = k.dw_dr(r, h, dim)
    scale = np.max(np.abs(exact))
    assert scale > 0.0
    np.testing.assert_allclose(exact, fd, rtol=0.0, atol=1e-7 * scale)


@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("name", KERNEL_NAMES)
def test_positive_and_decreasing_on_support(name, dim):
    """W > 0 and dW/dr < 0 inside the support, dW/dr(0) = 0: pressure pushes outward.

    A positive dW/dr anywhere would reverse the sign of the SPH gradient there.
    """
    k, h = KERNELS[name], 0.8
    r = h * np.linspace(0.0, k.support, 601)
    interior = r[1:-1]
    assert np.all(k.w(r[:-1], h, dim) > 0.0)
    assert np.all(k.dw_dr(interior, h, dim) < 0.0)
    assert np.all(k.dw_dr(r, h, dim) <= 0.0)
    assert abs(k.dw_dr(0.0, h, dim)) <= 1e-14 * np.max(np.abs(k.dw_dr(interior, h, dim)))


@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("name", KERNEL_NAMES)
def test_vanishes_beyond_support(name, dim):
    """W = dW/dr = 0 exactly for r > support h, and both reach 0 continuously at the cutoff."""
    k, h = KERNELS[name], 0.8
    cut = k.support * h
    beyond = cut * np.array([1.0 + 1e-12, 1.0 + 1e-6, 1.001, 1.5, 10.0, 1e6])
    assert np.all(k.w(beyond, h, dim) == 0.0)
    assert np.all(k.dw_dr(beyond, h, dim) == 0.0)
    w0 = k.w(0.0, h, dim)
    g = np.max(np.abs(k.dw_dr(h * np.linspace(0, k.support, 101), h, dim)))
    # just inside the cutoff: at most a few times (1e-6)^2 of the scale (C1 or smoother at the edge)
    inside = cut * (1.0 - 1e-6)
    assert 0.0 <= k.w(inside, h, dim) <= 1e-10 * w0
    assert abs(k.dw_dr(inside, h, dim)) <= 1e-9 * g


@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("name", KERNEL_NAMES)
def test_gradient_first_moment_continuous(name, dim):
    """-∫ x_a ∂W/∂x_a dV = 1 (no sum over a): the continuous SPH gradient of f = x_a is 1.

    With ∂W/∂x_a = dW/dr x_a / r and the angular mean of x_a^2 equal to r^2 / d, this is
    -(1/d) ∫ S_d(r) r dW/dr dr; in 1D it is -∫ x ∂W/∂x dx = -2 ∫_0^∞ r dW/dr dr.
    """
    k, h = KERNELS[name], 0.6
    r, wt = radial_nodes(k, h)
    moment = -np.sum(wt * surface(r, dim) * r * k.dw_dr(r, h, dim)) / dim
    assert moment == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("name", KERNEL_NAMES)
def test_gradient_first_moment_1d_on_the_line(name):
    """The 1D moment as a plain integral over x in (-support h, support h), no radial reduction."""
    k, h = KERNELS[name], 0.45
    g, w = np.polynomial.legendre.leggauss(12)
    edges = h * np.arange(-k.support, k.support + 0.5)
    x = np.concatenate([a + (b - a) * (g + 1) / 2 for a, b in zip(edges[:-1], edges[1:])])
    wt = np.concatenate([(b - a) / 2 * w for a, b in zip(edges[:-1], edges[1:])])
    dwdx = k.dw_dr(np.abs(x), h, 1) * np.sign(x)
    assert -np.sum(wt * x * dwdx) == pytest.approx(1.0, abs=1e-12)


# ---------------------------------------------------------------------------
# The device function against the host shape
# ---------------------------------------------------------------------------


@wp.kernel
def _eval_dshape(kind: int, dim: int, q: wp.array(dtype=Any), out: wp.array(dtype=Any)):
    i = wp.tid()
    out[i] = dshape_dq(kind, dim, q[i])


def _device_dshape(kernel, dim, q, dtype, device):
    qa = wp.array(q, dtype=dtype, device=device)
    out = wp.zeros(q.size, dtype=dtype, device=device)
    wp.launch(_eval_dshape, q.size, inputs=[kernel.kind, dim, qa], outputs=[out], device=device)
    return out.numpy().astype(np.float64)


@pytest.mark.parametrize("dtype, tol", [(wp.float64, 1e-13), (wp.float32, 1e-5)])
@pytest.mark.parametrize("dim", DIMS)
@pytest.mark.parametrize("name", KERNEL_NAMES)
def test_device_dshape_matches_host(name, dim, dtype, tol, device):
    """dshape_dq(kind, dim, q) on the device = F'(q) = dW/dr(q, h=1) / sigma_d on the host.

    Covers q = 0, the breakpoints 1, 2, 3, and q beyond the support (must be 0).
    Tolerances are relative to the largest |F'|: 1e-13 in float64 (round-off; a
    constant folded in float32 would show as ~3e-8); 1e-5 in float32, because the
    quintic spline sums terms up to 5 * 3^4 = 405, eight times its largest |F'| of
    50, so near q = 0 cancellation costs a few float32 epsilons of 405.
    """
    k = KERNELS[name]
    q = np.unique(np.concatenate([np.linspace(0.0, k.support + 1.0, 997), [0.0, 1.0, 2.0, 3.0, 1e3]]))
    if dtype is wp.float32:
        q = q.astype(np.float32).astype(np.float64)  # compare at the q the device actually sees
    host = k.dw_dr(q, 1.0, dim) / k.norm(dim)
    dev = _device_dshape(k, dim, q, dtype, device)
    scale = np.max(np.abs(host))
    np.testing.assert_allclose(dev, host, rtol=0.0, atol=tol * scale)
    assert np.all(dev[q >= k.support] == 0.0)


# ---------------------------------------------------------------------------
# The discrete gradient moment on a lattice
# ---------------------------------------------------------------------------


def lattice_moment(kernel, h_ratio, dx=0.1):
    """Σ_j V_j (x_j - x_i) ∂W_ij/∂x_i at an interior particle of a uniform lattice.

    This is the SPH derivative of f = x computed the way eqs. (4)-(5) compute it
    (volumes from the lattice, ∂W/∂x from dW/dr); the exact derivative is 1.
    """
    p = tube(-10 * dx, 10 * dx, dx)
    x = p.x[:, 0]
    assert x.size == 21  # j dx for j = -10 .. 10
    i = int(np.argmin(np.abs(x)))
    xj = np.delete(x, i)
    vj = np.delete(p.volume, i)
    d = x[i] - xj
    grad = kernel.dw_dr(np.abs(d), h_ratio * dx, 1) * np.sign(d)
    return float(np.sum(vj * (xj - x[i]) * grad))


@pytest.mark.parametrize("name", KERNEL_NAMES)
@pytest.mark.parametrize("h_ratio", [1.3, 2.0])
def test_gradient_moment_is_the_lattice_sum(name, h_ratio):
    """stability.gradient_moment equals the SPH derivative of f = x summed over a real lattice."""
    k = KERNELS[name]
    assert stability.gradient_moment(k, h_ratio) == pytest.approx(lattice_moment(k, h_ratio), abs=1e-12)


def test_cubic_lattice_gradient_moment():
    """The cubic spline's discrete gradient moment M1 is 1 at h/dx = 2 but not at h/dx = 1.3.

    M1 = -2 dx Σ_m (m dx) dW/dr(m dx) is the long-wave phase speed over c0 of the scheme
    on a uniform lattice. With F'(q) = -3 q + 9/4 q^2 (q < 1), -3/4 (2 - q)^2 (1 <= q < 2)
    and sigma_1 = 2/3, M1 = -(4 / (3 r^2)) sum_m m F'(m / r) at r = h/dx. At r = 2 the
    terms m = 1, 2, 3 give F' = -15/16, -3/4, -3/16 and M1 = (1/3)(15/16 + 3/2 + 9/16) = 1
    exactly; at r = 1.3 only m = 1, 2 contribute and M1 = 1.02237...: a 2.2 % phase-speed
    error that refinement at fixed h/dx cannot remove.
    """
    k = KERNELS["cubic"]
    r = 1.3
    m1_13 = 4 / (3 * r**2) * (3 / r - 2.25 / r**2 + 2 * 0.75 * (2 - 2 / r) ** 2)
    for m1 in (stability.gradient_moment(k, 2.0), lattice_moment(k, 2.0)):
        assert m1 == pytest.approx(1.0, abs=1e-13)
    for m1 in (stability.gradient_moment(k, 1.3), lattice_moment(k, 1.3)):
        assert m1 == pytest.approx(m1_13, rel=1e-12)
    assert m1_13 == pytest.approx(1.022373, abs=5e-7)  # the six digits docs/scenes.md and docs/multidimensional.md quote
