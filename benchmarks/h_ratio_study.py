"""Error of the one-way scene at three spacings for h/dx = 1.3 and 2.0, and against CFL (cubic spline).

Prints two tables and writes ``h_ratio_study.json`` into ``--out``. The lattice
gradient moment M1 (stability.gradient_moment) is listed beside: it sets the
long-wave phase speed M1 c0, so an M1 != 1 is an error that refining dx at
fixed h/dx cannot remove.

    python -m benchmarks.h_ratio_study --out results/h_ratio_study
"""

from __future__ import annotations

import sys

from benchmarks import harness
from scenarios import one_way
from warp_acoustics import get_kernel
from warp_acoustics.physics import stability

NAME = "h_ratio_study"


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/h_ratio_study")
    ap.add_argument("--kernel", default="cubic")
    ap.add_argument("--dx", type=float, nargs="+", default=[0.2, 0.1, 0.05])
    ap.add_argument("--h-ratio", type=float, nargs="+", default=[1.3, 2.0])
    ap.add_argument("--cfl", type=float, nargs="+", default=[0.1, 0.25, 0.5, 1.0, 1.5, 1.9],
                    help="CFL numbers of the second table (dx = the last --dx, h/dx = 2)")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    out = harness.output_dir(args.out)
    rows = []
    print(f"{'h/dx':>5} {'M1':>9} {'dx (m)':>7} {'N':>6} {'steps':>6} {'rms/pA':>10} {'max/pA':>10}")
    for hr in args.h_ratio:
        m1 = stability.gradient_moment(get_kernel(args.kernel), hr)
        for dx in args.dx:
            m = one_way.run(dx=dx, h_ratio=hr, kernel=args.kernel).metrics
            rows.append(dict(h_ratio=hr, gradient_moment=m1, dx=dx, n_particles=m["n_particles"],
                             n_steps=m["n_steps"], rms_error_rel=m["rms_error_rel"],
                             max_error_rel=m["max_error_rel"], wall_time_s=m["wall_time_s"]))
            print(f"{hr:5.2f} {m1:9.6f} {dx:7.3f} {m['n_particles']:6d} {m['n_steps']:6d} "
                  f"{m['rms_error_rel']:10.3e} {m['max_error_rel']:10.3e}", flush=True)
    cfl_rows = []
    dx = args.dx[-1]
    print(f"\n{'CFL':>5} {'dx (m)':>7} {'steps':>6} {'rms/pA':>10} {'max/pA':>10}   (h/dx = 2)")
    for cfl in args.cfl:
        m = one_way.run(dx=dx, h_ratio=2.0, kernel=args.kernel, cfl=cfl).metrics
        cfl_rows.append(dict(cfl=cfl, dx=dx, n_steps=m["n_steps"], rms_error_rel=m["rms_error_rel"],
                             max_error_rel=m["max_error_rel"]))
        print(f"{cfl:5.2f} {dx:7.3f} {m['n_steps']:6d} {m['rms_error_rel']:10.3e} {m['max_error_rel']:10.3e}",
              flush=True)
    harness.write_json(out / "h_ratio_study.json", {"kernel": args.kernel, "rows": rows, "cfl_rows": cfl_rows},
                       harness.header(NAME, argv, precision="float64"))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
