"""The table of the plane-wave scenes (docs/scenes.md) with each structure: errors and stepping time per command.

Runs each scene command (with --no-figures --quiet) the number of times its row says and prints the
table's rows: structure, N, rms / max error and the median stepping time (min-max) from metrics.json.

    python -m benchmarks.scene_table
"""

import json
import statistics
import subprocess
import sys
from pathlib import Path

rows = [("one_way", ["--structure", "band"], 5), ("one_way", ["--structure", "lattice"], 5),
        ("counter_propagating", ["--structure", "band"], 3), ("counter_propagating", ["--structure", "lattice"], 3),
        ("counter_propagating", ["--zones", "driven", "--structure", "band"], 3),
        ("counter_propagating", ["--zones", "driven", "--structure", "lattice"], 3),
        ("one_way", "--h-ratio 1.3 --correction kgc --formulation linear --cfl 1.8".split(), 1),
        ("one_way", ["--dim", "2"], 1),
        ("counter_propagating", "--h-ratio 1.3 --correction kgc --formulation linear --cfl 1.8".split(), 1),
        ("counter_propagating", ["--dim", "2"], 1)]
table = []
for name, args, reps in rows:
    times = []
    for r in range(reps):
        out = f"results/scene_table/{name}_{'_'.join(args)}_{r}"
        subprocess.run([sys.executable, "-m", f"scenarios.{name}", *args, "--out", out, "--overwrite", "--no-figures", "--quiet"], check=True)
        m = json.load(open(out + "/metrics.json"))
        times.append(m["wall_time_s"])
    extra = f"; overlap {m['rms_error_rel_overlap']:.4g}" if "rms_error_rel_overlap" in m else ""
    table.append(dict(command=f"{name} {' '.join(args)}", structure=m["structure"], n_particles=m["n_particles"],
                      rms_error_rel=m["rms_error_rel"], max_error_rel=m["max_error_rel"], wall_time_s=times))
    print(f"| `{name} {' '.join(args)}` | {m['structure']} | {m['n_particles']} | {m['rms_error_rel']:.7g} / {m['max_error_rel']:.7g}{extra} | {statistics.median(times):.3f} s ({min(times):.3f}-{max(times):.3f}) n={reps} |", flush=True)
Path("results/scene_table").mkdir(parents=True, exist_ok=True)
Path("results/scene_table/table.json").write_text(json.dumps(table, indent=1) + "\n")
