"""Fitted orders of convergence (log-log slope of error vs dx) for a few configurations on both scenes.

    python -m benchmarks.convergence_slopes [--dx 0.4 0.2 0.1 0.05 0.025]

Prints a Markdown table and writes --data (default under results/convergence_slopes/; the docs'
file: --data docs/data/convergence_slopes.json) (about half a minute).
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

from benchmarks import harness
from warp_acoustics.analysis.convergence import convergence_study

NAME = "convergence_slopes"

CONFIGS = {
    "paper scheme (cubic 1.3)": dict(h_ratio=1.3),
    "library default (cubic 2.0, paper rates)": dict(h_ratio=2.0),
    "cubic 2.0, linear": dict(h_ratio=2.0, formulation="linear"),
    "cubic 1.3 KGC, paper rates, CFL 1.91": dict(h_ratio=1.3, correction="kgc", cfl=1.91),
    "cubic 1.3 KGC, linear, CFL 1.91": dict(h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.91),
    "cubic 1.2 KGC, linear, CFL 1.895 (accurate preset)": dict(h_ratio=1.2, correction="kgc", formulation="linear",
                                                               cfl=1.895),
}
KEYS = ("rms_error_rel", "rms_error_rel_smooth", "front_overshoot_rel", "phase_error_rad")


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__)
    ap.add_argument("--dx", type=float, nargs="+", default=[0.4, 0.2, 0.1, 0.05, 0.025])
    ap.add_argument("--data", default="results/convergence_slopes/convergence_slopes.json")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    harness.output_dir(Path(args.data).parent)  # before the runs
    out = []
    print("| configuration | scene | whole-domain rms | smooth-region rms | front overshoot | phase |")
    print("|---|---|---|---|---|---|")
    for name, kw in CONFIGS.items():
        for scene in ("one_way", "counter_propagating"):
            mod = importlib.import_module(f"scenarios.{scene}")
            zones = dict(zones="driven") if scene == "counter_propagating" else {}  # the paper's, as published
            s = convergence_study(mod, args.dx, keys=KEYS, **kw, **zones)
            out.append(dict(configuration=name, scene=scene, **s))
            sl = s["slopes"]
            print(f"| {name} | {scene} | {sl['rms_error_rel']:.2f} | {sl['rms_error_rel_smooth']:.2f} | "
                  f"{sl['front_overshoot_rel']:.2f} | {sl['phase_error_rad']:.2f} |", flush=True)
    harness.write_json(args.data, {"dx": args.dx, "studies": out}, harness.header(NAME, argv, precision="float64"))
    print(f"wrote {args.data}")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
