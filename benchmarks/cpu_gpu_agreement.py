"""CPU and CUDA runs of both scenes with the same configuration: how far apart are the fields?

For each scene (one_way, counter_propagating) and precision (float64, float32)
runs the default configuration on ``cpu`` and on ``--device`` and reports
max |p_device - p_cpu| / p_ref and the rms of the same, plus each run's error
against theory. Writes ``cpu_gpu_agreement.json`` into ``--out``.

    python -m benchmarks.cpu_gpu_agreement --device cuda:0 --out results/agreement
"""

from __future__ import annotations

import argparse
import importlib
import sys

import numpy as np

from warp_acoustics import io


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="cuda:0")
    ap.add_argument("--out", default="results/agreement")
    ap.add_argument("--dx", type=float, default=0.05)
    ap.add_argument("--scenes", nargs="+", default=["one_way", "counter_propagating"])
    args = ap.parse_args(argv)
    import warp as wp

    wp.config.log_level = 30
    from warp_acoustics.errors import ConfigError
    from warp_acoustics.solver import resolve_device

    try:
        resolve_device(args.device)
    except ConfigError as e:  # a GPU benchmark on a machine without one: one line, not a traceback
        print(f"error: --{e}", file=sys.stderr)
        return 2
    out = io.prepare_output_dir(args.out)
    rows = []
    print(f"{'scene':>20} {'precision':>9} {'max|dp|/p_ref':>14} {'rms dp/p_ref':>13} {'cpu rms err':>12} "
          f"{'dev rms err':>12}")
    for name in args.scenes:
        scene_mod = importlib.import_module(f"scenarios.{name}")
        for prec in ("float64", "float32"):
            zones = dict(zones="driven") if name == "counter_propagating" else {}  # the paper's, as published
            cpu = scene_mod.run(dx=args.dx, precision=prec, device="cpu", **zones)
            dev = scene_mod.run(dx=args.dx, precision=prec, device=args.device, **zones)
            p_ref = cpu.scene.p_ref
            d = dev.p - cpu.p
            row = dict(scene=name, precision=prec, n=int(cpu.x.size), steps=cpu.metrics["n_steps"],
                       max_abs_diff_rel=float(np.max(np.abs(d)) / p_ref),
                       rms_diff_rel=float(np.sqrt(np.mean(d**2)) / p_ref),
                       cpu_rms_error_rel=cpu.metrics["rms_error_rel"], dev_rms_error_rel=dev.metrics["rms_error_rel"],
                       cpu_wall_s=cpu.metrics["wall_time_s"], dev_wall_s=dev.metrics["wall_time_s"],
                       device=dev.metrics["device"])
            rows.append(row)
            print(f"{name:>20} {prec:>9} {row['max_abs_diff_rel']:14.3e} {row['rms_diff_rel']:13.3e} "
                  f"{row['cpu_rms_error_rel']:12.4e} {row['dev_rms_error_rel']:12.4e}", flush=True)
    io.write_json(out / "cpu_gpu_agreement.json", {"device": args.device, "dx": args.dx, "rows": rows,
                                                   "versions": io.versions()})
    return 0


if __name__ == "__main__":
    sys.exit(main())
