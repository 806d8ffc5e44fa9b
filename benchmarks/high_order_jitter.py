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
from warp_acoustics.analysis.jitter_order import H_RATIO, errors

NAME = "high_order_jitter"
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
