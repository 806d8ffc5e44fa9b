"""Fitted orders of convergence of the 2D periodic pulse: the paper's scheme against the corrected one.

    python -m benchmarks.convergence_nd [--out docs/data]

Runs scenarios.periodic_pulse in 2D at fixed h/dx and CFL 1.0 for several dx and
fits the order of the rms error (analysis/convergence.py). The uncorrected cubic spline
at h = 1.3 dx carries its lattice moment M1 != 1 (a phase-speed error no
refinement removes), so its error stalls; the correction restores second order.
"""

from __future__ import annotations

import sys

from benchmarks import harness

NAME = "convergence_nd"
FAMILIES = {
    "cubic h=1.3dx, paper (uncorrected)": dict(h_ratio=1.3, correction="none", formulation="paper"),
    "cubic h=1.3dx, KGC + linear": dict(h_ratio=1.3, correction="kgc", formulation="linear"),
    "cubic h=2dx, paper": dict(h_ratio=2.0, correction="none", formulation="paper"),
}
DXS = (0.125, 0.1, 0.0625, 0.05, 0.04)


def main(argv=None) -> int:
    from scenarios import periodic_pulse
    from warp_acoustics.analysis.convergence import fit_order

    ap = harness.parser(NAME, __doc__)
    ap.add_argument("--out", default=None, help="folder of convergence_nd.json (default: print only)")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    if args.out:
        harness.output_dir(args.out)
    rows = []
    print("| configuration | " + " | ".join(f"dx = {dx:g} m" for dx in DXS) + " | fitted order |")
    print("|---|" + "---|" * (len(DXS) + 1))
    for label, fields in FAMILIES.items():
        errs = [periodic_pulse.run(dim=2, dx=dx, cfl=1.0, **fields).metrics["rms_error_rel"] for dx in DXS]
        order = fit_order(DXS, errs)["slope"]
        rows.append(dict(family=label, dx=list(DXS), rms_error_rel=errs, order=order, **fields))
        print(f"| {label} | " + " | ".join(f"{e:.3e}" for e in errs) + f" | {order:.2f} |", flush=True)
    if args.out:
        harness.write_json(f"{args.out}/convergence_nd.json", dict(rows=rows),
                           harness.header(NAME, argv, precision="float64"))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
