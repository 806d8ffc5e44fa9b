"""Stability map: the CFL at which runs actually blow up, against the von Neumann prediction.

For every kernel and h/dx, the closed tube (scenarios/closed_tube.py: no source, open
ends, a smooth Gaussian pulse) is run for ``--steps`` steps of dt = CFL h / c0 with
``allow_unstable=True``, and the CFL is bisected between a run that stays bounded
and one that the solver's energy guard stops (SimulationDiverged). The pulse has
no content at the unstable wavenumbers above round-off, so an unstable mode must
grow from round-off (~1e-16): leapfrog's amplification just above the limit is
|g| ~ 1 + 2.8 sqrt(CFL/CFL_limit - 1) per step, so ``--steps`` 8000 detects an
excess of ~3e-6 (37 e-foldings in 8000 steps). No random seed is needed; the pulse
sits off the middle so that round-off is not mirror-symmetric (see closed_tube.run).

Predictions beside each found limit:

* von Neumann, infinite uniform lattice: ``stability.max_stable_cfl``;
* the same operators assembled on the tube's own particles (its ends included):
  ``stability.operator_max_stable_cfl``.

Prints a table, writes ``stability_map.json`` and ``stability_map.png`` into ``--out``.

    python -m benchmarks.stability_map --out docs/figures
"""

from __future__ import annotations

import sys
import time

import numpy as np

from benchmarks import harness
from scenarios import closed_tube
from warp_acoustics import KERNELS, get_kernel
from warp_acoustics.physics import stability
from warp_acoustics.analysis.cfl_search import find_limit

NAME = "stability_map"


def chart(rows, kernels, path, steps) -> None:
    plt = harness.pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    colours = dict(zip(kernels, ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"]))
    for name in kernels:
        k = get_kernel(name)
        h_min = 1.0 / k.support
        hs = np.linspace(max(h_min * 1.02, 0.6), 2.6, 400)
        a.plot(hs, [stability.max_stable_cfl(k, h) for h in hs], "-", color=colours[name], lw=1.2,
               label=f"{name}: predicted (von Neumann)")
        mine = [r for r in rows if r["kernel"] == name]
        a.plot([r["h_ratio"] for r in mine], [r["found"] for r in mine], "o", mfc="none", ms=8,
               color=colours[name], label=f"{name}: found (runs blow up)")
        b.plot([r["h_ratio"] for r in mine], [100 * (r["found"] / r["predicted_von_neumann"] - 1) for r in mine],
               "o-", color=colours[name], label=f"{name} vs von Neumann")
        b.plot([r["h_ratio"] for r in mine], [100 * (r["found"] / r["predicted_tube"] - 1) for r in mine],
               "x--", color=colours[name], label=f"{name} vs assembled operator")
    a.set_ylim(1.0, 3.2)  # the limit grows without bound as h/dx falls towards 1/support
    a.set_xlabel("h / dx")
    a.set_ylabel("largest stable CFL = c0 dt / h")
    a.set_title("(a) stability map: predicted lines, found markers", fontsize=10)
    a.grid(alpha=0.3)
    a.legend(fontsize=6.5, ncol=2, loc="lower center")
    b.axhline(0.0, color="k", lw=0.8)
    b.set_xlabel("h / dx")
    b.set_ylabel("(found - predicted) / predicted  (%)")
    b.set_title(f"(b) found vs predicted, closed tube, {steps} steps", fontsize=10)
    b.grid(alpha=0.3)
    b.legend(fontsize=6.5, ncol=2)
    fig.tight_layout()
    harness.save_figure(fig, path)


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/stability_map", precision="float64")
    ap.add_argument("--kernels", nargs="+", default=list(KERNELS), help="kernels (default: all)")
    ap.add_argument("--h-ratio", type=float, nargs="+", default=[1.0, 1.3, 1.5, 2.0], help="h/dx values")
    ap.add_argument("--steps", type=int, default=8000, help="steps per run (default %(default)s)")
    ap.add_argument("--n", type=int, default=200, help="particles in the tube (default %(default)s)")
    ap.add_argument("--rel-tol", type=float, default=2e-5, help="bisection tolerance, relative (default %(default)s)")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    out = harness.output_dir(args.out)
    rows = []
    t_all = time.perf_counter()
    print(f"closed tube, n = {args.n}, {args.steps} steps per run, {args.precision}, bisection to {args.rel_tol:g}")
    print(f"{'kernel':>12} {'h/dx':>5} {'von Neumann':>11} {'operator':>9} {'found (bracket)':>25} "
          f"{'vs vN':>9} {'vs op':>9} {'runs':>4}")
    for name in args.kernels:
        k = get_kernel(name)
        for hr in args.h_ratio:
            t0 = time.perf_counter()
            parts = closed_tube.tube_particles(args.n, 1.0, h_ratio=hr, kernel=name)
            pred = stability.max_stable_cfl(k, hr)
            pred_tube = stability.operator_max_stable_cfl(parts.x, parts.volume, k, hr, parts.free)
            f = find_limit(closed_tube.run, args.rel_tol, kernel=name, h_ratio=hr, n_steps=args.steps, n=args.n,
                           precision=args.precision, record=False)
            row = dict(kernel=name, h_ratio=hr, predicted_von_neumann=pred, predicted_tube=pred_tube, **f,
                       rel_diff_von_neumann=f["found"] / pred - 1, rel_diff_tube=f["found"] / pred_tube - 1,
                       wall_time_s=time.perf_counter() - t0)
            rows.append(row)
            print(f"{name:>12} {hr:5.2f} {pred:11.5f} {pred_tube:9.5f} {f['found']:9.5f} "
                  f"[{f['found_lo']:.5f}, {f['found_hi']:.5f}] {100 * row['rel_diff_von_neumann']:+8.3f}% "
                  f"{100 * row['rel_diff_tube']:+8.3f}% {f['runs']:4d}", flush=True)
    worst = max(abs(r["rel_diff_von_neumann"]) for r in rows)
    print(f"largest |found - von Neumann| / von Neumann: {100 * worst:.3f} %; total {time.perf_counter() - t_all:.1f} s")
    harness.write_json(out / "stability_map.json",
                       {"setup": dict(scene="closed_tube", ends="open", initial="pulse", n=args.n, dx=1.0, c0=340.0,
                                      steps=args.steps, precision=args.precision, rel_tol=args.rel_tol,
                                      criterion="SimulationDiverged from the energy guard (energy > 4 x initial)"),
                        "rows": rows}, harness.header(NAME, argv, precision=args.precision))
    chart(rows, args.kernels, out / "stability_map.png", args.steps)
    print(f"wrote {out}/stability_map.json, {out}/stability_map.png")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
