"""Transparent source zones: the counter-propagating scene's error at t = 0.3 s and 3 s against the zones' grading.

The issue-10 goal: with transparent zones the rms error at t = 3 s (seven
crossings of the domain) is no more than twice the error at t = 0.3 s. Runs the
scene at dx = 0.1 m with the default method for zone profiles (order, strength)
and widths (wavelengths), and the default zones at dx = 0.05 m. Writes --data
(default under results/transparent_zones/; the docs' file: --data docs/data/transparent_zones.json), with
the command, commit and device.

    .venv/bin/python -m benchmarks.transparent_zones --data docs/data/transparent_zones.json
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import replace
from pathlib import Path

from benchmarks import harness
from scenarios import counter_propagating as cp
from warp_acoustics import run_scene
from warp_acoustics.model import presets
from warp_acoustics.model.boundaries import Boundaries, Profile

NAME = "transparent_zones"
PROFILES = ((1.0, 4.0, 1.0), (1.0, 6.0, 1.0), (2.0, 3.0, 1.0), (2.0, 4.0, 1.0), (2.0, 6.0, 1.0), (2.0, 8.0, 1.0),
            (2.0, 12.0, 1.0), (2.0, 6.0, 1.5), (3.0, 4.0, 1.5))
TIMES = (0.3, 3.0)


def errors(dx, profile=None, width=None) -> dict:
    out = {}
    for t in TIMES:
        sc = cp.scene(t_end=t, zone_width=width)
        if profile is not None:
            sc = replace(sc, boundaries=Boundaries(transparent=profile))
        m = run_scene(sc, presets.solver_config(None, dx=dx)).metrics
        out[f"rms_error_rel_t{t:g}"] = m["rms_error_rel"]
        out[f"max_error_rel_t{t:g}"] = m["max_error_rel"]
    out["ratio"] = out["rms_error_rel_t3"] / out["rms_error_rel_t0.3"]
    return out


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__)
    ap.add_argument("--data", default="results/transparent_zones/transparent_zones.json")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    harness.output_dir(Path(args.data).parent)  # before the runs
    t0 = time.perf_counter()
    lam = 2 * math.pi * cp.DEFAULTS["c0"] / cp.DEFAULTS["omega"]
    rows = []
    for order, strength, width in PROFILES:
        r = dict(order=order, strength=strength, width_wavelengths=width, dx=0.1,
                 **errors(0.1, Profile(order, strength), width * lam))
        rows.append(r)
        print(f"order {order:g} strength {strength:g} width {width:g}: t=0.3 {r['rms_error_rel_t0.3']:.3e}, "
              f"t=3 {r['rms_error_rel_t3']:.3e}, ratio {r['ratio']:.2f}")
    default = dict(dx=0.05, **errors(0.05))
    print(f"default zones, dx = 0.05: t=0.3 {default['rms_error_rel_t0.3']:.3e}, t=3 {default['rms_error_rel_t3']:.3e}, "
          f"ratio {default['ratio']:.2f}")
    data = {"method": {"kernel": "cubic", "h_ratio": 2.0, "cfl": 1.0, "precision": "float64"},
            "profiles": rows, "default_dx_0.05": default, "elapsed_s": time.perf_counter() - t0}
    harness.write_json(args.data, data, harness.header(NAME, argv, precision="float64"))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
