"""The front overshoot against the Airy law of a dispersed kink, for the points of the accuracy sweep.

The exact solution has a kink at each front (dp/dx jumps by k pA). With a
long-wave phase speed c0 (1 - b (k h)^2), b = beta - CFL^2/24 (beta of the SPH
operator from accuracy.leading_dispersion, CFL^2/24 from leapfrog), a kink that
has travelled a distance L becomes an Airy profile of width w = (3 b h^2 L)^(1/3),
whose error at the front point is -Ai'(0) k pA w (-Ai'(0) = 0.2588). Reads
docs/data/accuracy_sweep.json (run nothing) and prints predicted against
measured front overshoot for the linearised, diffusion-free, float64 families.

    python -m benchmarks.front_law [--dx 0.1 0.025]
"""

from __future__ import annotations

import json
import sys

from benchmarks import harness
from warp_acoustics import get_kernel
from warp_acoustics.physics import accuracy

NAME = "front_law"

MINUS_AI_PRIME_0 = 0.258819403792807
# per scene: distance travelled by the front at the end time (m), and the largest
# front's amplitude over p_ref (one_way: pA / pA; counter_propagating: 60 / (40 + 60))
SCENE_FRONTS = {"one_way": (68.0, 1.0), "counter_propagating": (102.0, 0.6)}


def predicted(row, k: float = 50.0 / 340.0) -> float:
    d = accuracy.leading_dispersion(get_kernel(row["kernel"]), row["h_ratio"], row["correction"])
    b = d["beta"] - row["cfl"] ** 2 / 24.0
    travel, frac = SCENE_FRONTS[row["scene"]]
    h = row["h_ratio"] * row["dx"]
    return frac * MINUS_AI_PRIME_0 * k * (3.0 * b * h * h * travel) ** (1.0 / 3.0)


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__)
    ap.add_argument("--data", default="docs/data/accuracy_sweep.json")
    ap.add_argument("--dx", type=float, nargs="+", default=[0.1, 0.025])
    args = ap.parse_args(argv)
    with open(args.data) as f:
        rows = json.load(f)["rows"]
    print("| family | scene | dx (m) | CFL | beta - CFL^2/24 | predicted | measured | ratio |")
    print("|---|---|---|---|---|---|---|---|")
    ratios = []
    for r in rows:
        if (r["implementation"] != "warp" or r["formulation"] != "linear" or r["diffusion"]
                or r["precision"] != "float64" or r["dx"] not in args.dx or r["status"] != "ok"):
            continue
        p = predicted(r)
        b = accuracy.leading_dispersion(get_kernel(r["kernel"]), r["h_ratio"], r["correction"])["beta"]
        ratios.append(r["front_overshoot_rel"] / p)
        print(f"| {r['family']} | {r['scene']} | {r['dx']:g} | {r['cfl']:g} | {b - r['cfl'] ** 2 / 24:.4f} | "
              f"{p:.3e} | {r['front_overshoot_rel']:.3e} | {ratios[-1]:.2f} |")
    print(f"measured / predicted: {min(ratios):.2f} ... {max(ratios):.2f} over {len(ratios)} points")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
