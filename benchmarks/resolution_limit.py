"""How many particles per wavelength the method needs: the threshold behind the resolution check.

One-way scene at a fixed spacing dx with the frequency set so that a wavelength
spans ``ppw`` particle spacings (omega = 2 pi c0 / (ppw dx)); the wave enters
through a source zone one wavelength (at least 8 dx) wide and travels ``--wavelengths`` wavelengths
(t_end = that many periods, the domain just long enough). Everything in 1D
scales with ppw, CFL and the travelled distance alone, so dx does not matter.
For each method (the default configuration and the presets) it records the
errors, and the threshold: the smallest ppw from which on the rms error stays
at or below ``--tolerance`` of pA. ``warp_acoustics.scenes.plane_wave.MIN_POINTS_PER_WAVELENGTH``
is the default method's threshold from this study.

    python -m benchmarks.resolution_limit --out docs/data
"""

from __future__ import annotations

import sys
import time

from benchmarks import harness
from scenarios import one_way
from warp_acoustics.analysis.resolution import resolution_point, threshold, threshold_text

NAME = "resolution_limit"
PPW = (1.5, 2, 2.5, 3, 4, 5, 6, 7, 8, 10, 12, 14, 16, 20, 24, 32, 48, 64, 128)
METHODS = {"default": None, "paper": "paper", "accurate": "accurate", "fast": "fast"}


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/resolution_limit")
    ap.add_argument("--dx", type=float, default=0.05)
    ap.add_argument("--wavelengths", type=float, default=4.0, help="distance the wave travels, in wavelengths")
    ap.add_argument("--tolerance", type=float, default=0.1, help="largest acceptable rms error / pA")
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=list(METHODS))
    args = ap.parse_args(argv)
    harness.quiet_warp()
    out = harness.output_dir(args.out)
    t0 = time.perf_counter()
    rows = []
    print(f"{'method':>9} {'ppw':>6} {'rms/pA':>10} {'smooth/pA':>10} {'phase rad':>10} {'status':>8}")
    for method in args.methods:
        for ppw in PPW:
            r = resolution_point(one_way, METHODS[method], ppw, args.dx, args.wavelengths)
            rows.append(r)
            f = (lambda v: f"{v:10.3e}" if isinstance(v, float) else f"{str(v):>10}")
            print(f"{method:>9} {ppw:6g} {f(r['rms_error_rel'])} {f(r['rms_error_rel_smooth'])} "
                  f"{f(r['phase_error_rad'])} {r['status']:>8}", flush=True)
    limits = {m: threshold([r for r in rows if r["method"] == m], args.tolerance) for m in args.methods}
    for m, v in limits.items():
        print(threshold_text(m, v, [r for r in rows if r["method"] == m], args.tolerance))
    harness.write_json(out / "resolution_limit.json", {
        "dx": args.dx, "wavelengths": args.wavelengths, "tolerance": args.tolerance, "thresholds": limits,
        "rows": rows, "wall_s": time.perf_counter() - t0}, harness.header(NAME, argv, precision="float64"))
    print(f"wrote {out / 'resolution_limit.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
