"""The order of order 4's derivative on jittered particle sets (benchmarks/high_order_jitter.py, docs/high_order.md).

:func:`errors` measures, on one jittered periodic 2D set, four derivative variants against the exact gradient
of f = sin(2π x) sin(2π y): order 4's fitted (MLS) weights g_ij in the difference form Σ g_ij (f_j - f_i) and
in the pair form Σ g_ij (f_i + f_j) that eq. (5) sums, and order 2's corrected (kgc) weights in both forms.
The pair form adds 2 f_i Σ_{j≠i} g_ij = -2 f_i g_ii, the self weight that is 0 on a lattice (g odd) and of
size 1/dx on disorder: why order 4 refuses jittered sets. Errors: rms over the particles of
|D f - ∇f| / max|∇f| (dimensionless).
"""

from __future__ import annotations

import numpy as np

from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.physics import high_order
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.solver import reference

#: h / dx of the measurement (cubic kernel)
H_RATIO = 1.3


def errors(dx: float, jitter: float, seed: int = 1) -> dict:
    """The four variants' rms errors (module docstring) on one set."""
    kernel = get_kernel("cubic")
    ps = box_lattice(Box((0.0, 0.0), (1.0, 1.0), (True, True)), dx, jitter=jitter, seed=seed)
    x, v = ps.x, ps.volume
    h = H_RATIO * dx
    period = np.array([1.0, 1.0])
    k = 2.0 * np.pi
    f = np.sin(k * x[:, 0]) * np.sin(k * x[:, 1])
    grad = np.stack([k * np.cos(k * x[:, 0]) * np.sin(k * x[:, 1]), k * np.sin(k * x[:, 0]) * np.cos(k * x[:, 1])], 1)
    scale = k
    i, j, rv = reference.pairs(x, kernel.radius(h), period)  # rv = x_i - x_j
    r = np.sqrt((rv**2).sum(axis=1))
    g = high_order.mls_gradient(i, ps.n, -rv / h, v[j] * kernel.w(r, h, dim=2), v * kernel.w(np.zeros(1), h, dim=2), h)
    out = {}

    def rms(d):
        return float(np.sqrt(np.mean(((d - grad) ** 2).sum(axis=1))) / scale)

    def summed(w, vals):
        s = np.zeros((ps.n, 2))
        np.add.at(s, i, w * vals[:, None])
        return s

    out["order 4, difference form"] = rms(summed(g, f[j] - f[i]))
    out["order 4, pair form"] = rms(summed(g, f[i] + f[j]))
    _, _, w2 = reference.weights(x, v, 1.0, kernel, h, period, correction="kgc")
    out["order 2 (kgc), difference form"] = rms(summed(w2, f[j] - f[i]))  # the corrected weights: Σ_j w_ij x_j = I
    out["order 2 (kgc), pair form"] = rms(summed(w2, f[i] + f[j]))
    self_weight = np.zeros((ps.n, 2))
    np.add.at(self_weight, i, g)
    out["order 4, largest |g_ii| dx"] = float(np.abs(self_weight).sum(axis=1).max() * dx)
    return out
