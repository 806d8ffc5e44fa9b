"""Smoothing kernels W(r, h) and their radial derivatives, on the host and in Warp.

Each kernel is written as W(r, h) = sigma_d / h^d * F(q) with q = r / h, where F is
the dimensionless shape, ``support`` is the cutoff radius in units of h (F = 0 for
q >= support) and sigma_d makes the integral of W over R^d equal to 1 in d = 1, 2, 3.
The radial derivative is dW/dr = sigma_d / h^(d+1) * F'(q).

=================  =======  =====================================================
name               support  F(q)
=================  =======  =====================================================
``cubic``          2        Monaghan cubic spline (M4): 1 - 1.5 q^2 + 0.75 q^3 on
                            [0, 1), 0.25 (2 - q)^3 on [1, 2)
``quintic``        3        quintic spline (M6): (3-q)^5 - 6 (2-q)^5 + 15 (1-q)^5,
                            each bracket present only where positive
``wendland_c2``    2        Wendland C2: (1 - q/2)^3 (1.5 q + 1) in 1D,
                            (1 - q/2)^4 (2 q + 1) in 2D and 3D
``wendland_c4``    2        Wendland C4: (1 - q/2)^5 (2 q^2 + 2.5 q + 1) in 1D,
                            (1 - q/2)^6 (35/12 q^2 + 3 q + 1) in 2D and 3D
=================  =======  =====================================================

The device function :func:`dshape_dq` evaluates F'(q) inside Warp kernels; the
host classes evaluate W and dW/dr with NumPy for tests, the reference scheme and
the stability analysis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Dict

import numpy as np
import warp as wp

from warp_acoustics.errors import ConfigError

CUBIC = 0
QUINTIC = 1
WENDLAND_C2 = 2
WENDLAND_C4 = 3


@dataclass(frozen=True)
class SmoothingKernel:
    """A radial smoothing kernel with compact support.

    Attributes:
        name: name used to select it (``--kernel``).
        kind: integer id understood by the device function :func:`dshape_dq`.
        support: cutoff radius in units of h (dimensionless).
        sigma: normalisation constants sigma_d for d = 1, 2, 3 (dimensionless).
    """

    name: str
    kind: int
    support: float
    sigma: Dict[int, float]
    _shape: Callable[[np.ndarray, int], np.ndarray]
    _dshape: Callable[[np.ndarray, int], np.ndarray]

    def radius(self, h: float) -> float:
        """Cutoff radius in metres for smoothing length ``h`` (m)."""
        return self.support * h

    def norm(self, dim: int) -> float:
        """sigma_d for dimension ``dim`` (1, 2 or 3)."""
        if dim not in self.sigma:
            raise ConfigError("dim", f"must be 1, 2 or 3, got {dim!r}")
        return self.sigma[dim]

    def w(self, r, h: float, dim: int = 1) -> np.ndarray:
        """W(r, h) in 1/m^dim for distances ``r`` >= 0 (m)."""
        q = np.asarray(r, dtype=np.float64) / h
        return self.norm(dim) / h**dim * np.where(q < self.support, self._shape(q, dim), 0.0)

    def dw_dr(self, r, h: float, dim: int = 1) -> np.ndarray:
        """dW/dr in 1/m^(dim+1) for distances ``r`` >= 0 (m); <= 0 for these kernels."""
        q = np.asarray(r, dtype=np.float64) / h
        return self.norm(dim) / h ** (dim + 1) * np.where(q < self.support, self._dshape(q, dim), 0.0)


def _pos(a):
    return np.maximum(a, 0.0)


def _cubic(q, dim):
    return np.where(q < 1.0, 1.0 - 1.5 * q**2 + 0.75 * q**3, 0.25 * _pos(2.0 - q) ** 3)


def _dcubic(q, dim):
    return np.where(q < 1.0, -3.0 * q + 2.25 * q**2, -0.75 * _pos(2.0 - q) ** 2)


def _quintic(q, dim):
    return _pos(3.0 - q) ** 5 - 6.0 * _pos(2.0 - q) ** 5 + 15.0 * _pos(1.0 - q) ** 5


def _dquintic(q, dim):
    return -5.0 * (_pos(3.0 - q) ** 4 - 6.0 * _pos(2.0 - q) ** 4 + 15.0 * _pos(1.0 - q) ** 4)


def _wc2(q, dim):
    a = _pos(1.0 - 0.5 * q)
    return a**3 * (1.5 * q + 1.0) if dim == 1 else a**4 * (2.0 * q + 1.0)


def _dwc2(q, dim):
    a = _pos(1.0 - 0.5 * q)
    return -3.0 * q * a**2 if dim == 1 else -5.0 * q * a**3


def _wc4(q, dim):
    a = _pos(1.0 - 0.5 * q)
    if dim == 1:
        return a**5 * (2.0 * q**2 + 2.5 * q + 1.0)
    return a**6 * (35.0 / 12.0 * q**2 + 3.0 * q + 1.0)


def _dwc4(q, dim):
    a = _pos(1.0 - 0.5 * q)
    if dim == 1:
        return -3.5 * q * (2.0 * q + 1.0) * a**4
    return -7.0 / 3.0 * q * (5.0 * q + 2.0) * a**5


KERNELS: Dict[str, SmoothingKernel] = {
    k.name: k
    for k in (
        SmoothingKernel("cubic", CUBIC, 2.0, {1: 2.0 / 3.0, 2: 10.0 / (7.0 * math.pi), 3: 1.0 / math.pi},
                        _cubic, _dcubic),
        SmoothingKernel("quintic", QUINTIC, 3.0,
                        {1: 1.0 / 120.0, 2: 7.0 / (478.0 * math.pi), 3: 1.0 / (120.0 * math.pi)},
                        _quintic, _dquintic),
        SmoothingKernel("wendland_c2", WENDLAND_C2, 2.0,
                        {1: 5.0 / 8.0, 2: 7.0 / (4.0 * math.pi), 3: 21.0 / (16.0 * math.pi)}, _wc2, _dwc2),
        SmoothingKernel("wendland_c4", WENDLAND_C4, 2.0,
                        {1: 3.0 / 4.0, 2: 9.0 / (4.0 * math.pi), 3: 495.0 / (256.0 * math.pi)}, _wc4, _dwc4),
    )
}


def get_kernel(name: str) -> SmoothingKernel:
    """The kernel called ``name``; raises ConfigError naming ``kernel`` otherwise."""
    if not isinstance(name, str) or name not in KERNELS:
        raise ConfigError("kernel", f"must be one of {', '.join(KERNELS)}; got {name!r}")
    return KERNELS[name]


@wp.func
def dshape_dq(kind: int, dim: int, q: Any):
    """F'(q) of kernel ``kind`` in dimension ``dim``; zero outside the support.

    Multiply by sigma_d / h^(d+1) to get dW/dr. The branch on ``kind`` is uniform
    across a launch, so it costs nothing measurable.
    """
    zero = type(q)(0.0)
    one = type(q)(1.0)
    two = type(q)(2.0)
    three = type(q)(3.0)
    half = type(q)(0.5)
    if kind == 0:  # cubic spline
        if q < one:
            return type(q)(-3.0) * q + type(q)(2.25) * q * q
        if q < two:
            return type(q)(-0.75) * (two - q) * (two - q)
        return zero
    if kind == 1:  # quintic spline
        if q >= three:
            return zero
        a = three - q
        s = a * a * a * a
        if q < two:
            b = two - q
            s = s - type(q)(6.0) * b * b * b * b
        if q < one:
            c = one - q
            s = s + type(q)(15.0) * c * c * c * c
        return type(q)(-5.0) * s
    if q >= two:
        return zero
    a = one - half * q
    if kind == 2:  # Wendland C2
        if dim == 1:
            return type(q)(-3.0) * q * a * a
        return type(q)(-5.0) * q * a * a * a
    # Wendland C4
    if dim == 1:
        return type(q)(-3.5) * q * (two * q + one) * a * a * a * a
    # -7/3 divided in the run's precision: Warp folds a literal -7.0 / 3.0 in float32
    return type(q)(-7.0) / three * q * (type(q)(5.0) * q + two) * a * a * a * a * a
