"""Order 4 on jittered 2D particle sets: the order of convergence of its derivative, in the pair form of
eq. (5) the step sums and in the difference form, against order 2's corrected SPH gradient.

A 1 m periodic square, the lattice of spacing dx jittered by a uniform random fraction of dx in
[-jitter, jitter] per axis (geometry.box_lattice, seed 1; volumes dx^2), cubic kernel, h = 1.3 dx. The
field f = sin(2π x) sin(2π y) (1 m wavelengths: 1/dx points per wavelength); per particle, the error of

* ``order 4, difference form``: Σ_{j≠i} g_ij (f_j - f_i) = Σ_j g_ij f_j, the fitted (MLS) derivative itself
  (physics/high_order.mls_gradient, exact for cubics on any set with enough neighbours);
* ``order 4, pair form``: Σ_{j≠i} g_ij (f_i + f_j), what eq. (5)'s -(p_i + p_j) w_ij sums with the fitted
  weights: the difference form plus 2 f_i Σ_{j≠i} g_ij = -2 f_i g_ii, the self weight the pair form drops
  (0 on a lattice, where g is odd);
* ``order 2 (kgc), pair form`` and ``difference form``: the same two with the corrected SPH weights
  (solver/reference.weights, correction kgc);

as the rms over the particles of |D f - ∇f| / max |∇f|, for dx = 1/12 .. 1/48 m, with the fitted order
between successive spacings. Writes ``high_order_jitter.json`` to ``--out``.

    python -m benchmarks.high_order_jitter --out docs/data
"""

from __future__ import annotations

import sys
import time

import numpy as np

from benchmarks import harness
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.physics import high_order
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.solver import reference

NAME = "high_order_jitter"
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


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/high_order_jitter")
    ap.add_argument("--dx", type=float, nargs="+", default=[1 / 12, 1 / 16, 1 / 24, 1 / 32, 1 / 48])
    ap.add_argument("--jitter", type=float, nargs="+", default=[0.0, 0.02, 0.1, 0.25])
    args = ap.parse_args(argv)
    out = harness.output_dir(args.out)
    rows = []
    t0 = time.perf_counter()
    for jitter in args.jitter:
        for dx in args.dx:
            rows.append(dict(jitter=jitter, dx=dx, points_per_wavelength=1.0 / dx, **errors(dx, jitter)))
    variants = [k for k in rows[0] if k not in ("jitter", "dx", "points_per_wavelength")]
    orders = []
    for jitter in args.jitter:
        sub = [r for r in rows if r["jitter"] == jitter]
        for v in variants:
            if v.endswith("dx"):
                continue
            e = np.array([r[v] for r in sub])
            d = np.array([r["dx"] for r in sub])
            slopes = np.log(e[1:] / e[:-1]) / np.log(d[1:] / d[:-1])
            orders.append(dict(jitter=jitter, variant=v, orders=[float(s) for s in slopes],
                               errors=[float(a) for a in e]))
            print(f"jitter {jitter:4.2f} {v:>31}: " + " ".join(f"{a:9.2e}" for a in e) + "   orders "
                  + " ".join(f"{s:5.2f}" for s in slopes), flush=True)
    head = harness.header(NAME, argv)
    harness.write_json(out / "high_order_jitter.json", dict(h_ratio=H_RATIO, kernel="cubic", rows=rows,
                                                             orders=orders, wall_time_s=time.perf_counter() - t0), head)
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
