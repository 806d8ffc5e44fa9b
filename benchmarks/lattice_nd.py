"""The lattice facts of the d-dimensional scheme: gradient moment M1 and leapfrog CFL limit per kernel, h/dx, d.

    python -m benchmarks.lattice_nd [--out docs/data]

M1 (stability.gradient_moment_nd) is the long-wave phase speed over c0 of the
uncorrected scheme on the square/cubic lattice; the limits come from the
d-dimensional von Neumann symbol (stability.max_stable_cfl), without and
with the gradient correction. Prints a Markdown table and writes lattice_nd.json.
"""

from __future__ import annotations

import sys

from benchmarks import harness

NAME = "lattice_nd"


def main(argv=None) -> int:
    from warp_acoustics.physics.kernels import KERNELS, get_kernel
    from warp_acoustics.physics.stability import gradient_moment_nd, max_stable_cfl

    ap = harness.parser(NAME, __doc__)
    ap.add_argument("--out", default=None, help="folder of lattice_nd.json (default: print only)")
    args = ap.parse_args(argv)
    if args.out:
        harness.output_dir(args.out)
    rows = []
    print("| kernel | h/dx | d | M1 | CFL limit | CFL limit with KGC |")
    print("|---|---|---|---|---|---|")
    for name in KERNELS:
        k = get_kernel(name)
        for hr in (1.3, 1.5, 2.0):
            for d in (1, 2, 3):
                m1 = float(gradient_moment_nd(k, hr, d)[0, 0]) if d > 1 else None
                if d == 1:
                    from warp_acoustics.physics.stability import gradient_moment

                    m1 = gradient_moment(k, hr)
                row = dict(kernel=name, h_ratio=hr, dim=d, m1=m1, cfl=max_stable_cfl(k, hr, d),
                           cfl_kgc=max_stable_cfl(k, hr, d, "kgc"))
                rows.append(row)
                print(f"| {name} | {hr:g} | {d} | {m1:.6f} | {row['cfl']:.4f} | {row['cfl_kgc']:.4f} |")
    if args.out:
        harness.write_json(f"{args.out}/lattice_nd.json", dict(rows=rows), harness.header(NAME, argv, device=None))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
