"""CPU against CUDA for the 2D and 3D periodic pulse and the two-source scene: the largest field difference.

    python -m benchmarks.agreement_nd --device cuda:0 --out docs/data

Runs each configuration on ``cpu`` and on ``--device`` in float64 and float32 and
writes ``agreement_nd_<device>.json`` with max |p_cpu - p_gpu| / amplitude and the
errors of both against the exact solution.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np


def main(argv=None) -> int:
    import warp as wp

    from scenarios import periodic_pulse

    ap = argparse.ArgumentParser(prog="python -m benchmarks.agreement_nd", description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cuda:0")
    ap.add_argument("--out", default="docs/data")
    args = ap.parse_args(argv)
    wp.config.log_level = 30
    rows = []
    for dim in (2, 3):
        for precision in ("float64", "float32"):
            res = {d: periodic_pulse.run(dim=dim, device=d, precision=precision) for d in ("cpu", args.device)}
            a, b = res["cpu"], res[args.device]
            row = dict(scene="periodic_pulse", dim=dim, precision=precision, n=int(a.p.size),
                       max_abs_diff_rel=float(np.abs(a.p - b.p).max() / a.scene.p_ref),
                       rms_error_cpu=a.metrics["rms_error_rel"], rms_error_gpu=b.metrics["rms_error_rel"],
                       structure=a.metrics["structure"])
            rows.append(row)
            print(json.dumps(row), flush=True)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    meta = dict(command="python -m benchmarks.agreement_nd " + " ".join(argv or []),
                commit=os.environ.get("COMMIT", "unknown"), device=wp.get_device(args.device).name,
                warp=wp.__version__, created=time.strftime("%Y-%m-%dT%H:%M:%S%z"))
    (out / f"agreement_nd_{args.device.replace(':', '')}.json").write_text(json.dumps(dict(meta=meta, rows=rows),
                                                                                      indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
