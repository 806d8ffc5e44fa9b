"""Strong and weak scaling of the 1D solver over MPI ranks (warp_acoustics/distributed.py).

The one-way scene at the dx that gives N particles, ``--steps`` steps. For each N
and R in ``--ranks``: the command line under ``mpiexec -n R`` (R = 1: the plain
single process, no MPI), its stepping wall time, particle-steps per second, and
the slowest rank's time in the halo exchange (transfers plus waiting for the
neighbour; its share of the stepping time); the median over ``--repeats`` runs.
Every multi-rank result.npz is checked bit for bit against the single-process
one. Weak scaling: N per rank fixed (``--weak``). Writes ``distributed_scaling.json``
into ``--out``. Needs the ``[mpi]`` extra.

    python -m benchmarks.distributed_scaling --out docs/data
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from benchmarks import harness

NAME = "distributed_scaling"
ROOT = harness.ROOT
X_MIN, LENGTH, C0 = -10.0, 80.0, 340.0


def _mpiexec() -> str:
    here = Path(sys.executable).parent / "mpiexec"
    found = str(here) if here.exists() else shutil.which("mpiexec")
    if not found:
        sys.exit("error: no mpiexec: install the extra, pip install -e '.[mpi]'")
    return found


def run_once(n: int, ranks: int, steps: int, folder: Path) -> dict:
    dx = (LENGTH - X_MIN) / (n - 1)
    t_end = steps * 2.0 * dx / C0  # cfl 1, h = 2 dx: exactly ``steps`` steps
    args = ["-m", "scenarios.one_way", "--dx", repr(dx), "--t-end", repr(t_end), "--no-figures", "--quiet",
            "--out", str(folder)]
    cmd = [sys.executable, *args] if ranks == 1 else [_mpiexec(), "-n", str(ranks), sys.executable, *args]
    env = {k: v for k, v in os.environ.items() if k not in ("PMI_SIZE", "PMI_RANK")}
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env, timeout=1800)
    if proc.returncode:
        sys.exit(f"error: {' '.join(cmd)} failed: {proc.stderr.strip()}")
    m = json.loads((folder / "metrics.json").read_text())
    return {"n_particles": m["n_particles"], "n_steps": m["n_steps"], "ranks": m["ranks"],
            "wall_time_s": m["wall_time_s"], "halo_time_s": m.get("halo_time_s", 0.0)}


def measure(n: int, ranks: int, steps: int, repeats: int, work: Path, reference=None) -> dict:
    runs = []
    for k in range(repeats):
        folder = work / f"n{n}_r{ranks}_{k}"
        runs.append(run_once(n, ranks, steps, folder))
        if reference is not None:
            a, b = np.load(reference / "result.npz"), np.load(folder / "result.npz")
            if not all(a[f].tobytes() == b[f].tobytes() for f in a.files):
                sys.exit(f"error: N = {n} on {ranks} ranks differs from the single process")
    wall = statistics.median(r["wall_time_s"] for r in runs)
    halo = statistics.median(r["halo_time_s"] for r in runs)
    n_real, n_steps = runs[0]["n_particles"], runs[0]["n_steps"]
    return {"n_particles": n_real, "ranks": ranks, "n_steps": n_steps, "repeats": repeats,
            "wall_time_s": wall, "wall_times_s": [r["wall_time_s"] for r in runs],
            "particle_steps_per_s": n_real * n_steps / wall, "halo_time_s": halo,
            "halo_share": halo / wall if ranks > 1 else 0.0,
            "halo_s_per_step": halo / n_steps if ranks > 1 else 0.0,
            "folder": str(work / f"n{n}_r{ranks}_0")}


def main(argv=None) -> int:
    p = harness.parser(NAME, __doc__, out="results/distributed_scaling")
    p.add_argument("--n", type=float, nargs="+", default=[1e5, 1e6, 3e6], help="strong scaling: particle counts")
    p.add_argument("--weak", type=float, default=1e6, help="weak scaling: particles per rank (0: skip)")
    p.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args(argv)
    out = harness.output_dir(a.out)
    strong, weak = [], []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for n in (int(v) for v in a.n):
            base = None
            for r in a.ranks:
                row = measure(n, r, a.steps, a.repeats, work, reference=None if r == 1 else Path(base["folder"]))
                if r == 1:
                    base = row
                row["speedup"] = base["wall_time_s"] / row["wall_time_s"]
                strong.append(row)
                print(f"N = {row['n_particles']:>9} R = {r}: {row['particle_steps_per_s']:.3g} particle-steps/s, "
                      f"speed-up {row['speedup']:.2f}, halo {100 * row['halo_share']:.1f} % of the stepping",
                      flush=True)
        if a.weak:
            for r in a.ranks:
                row = measure(int(a.weak * r), r, a.steps, a.repeats, work)
                weak.append(row)
                print(f"weak: N = {row['n_particles']:>9} R = {r}: {row['particle_steps_per_s']:.3g} particle-steps/s, "
                      f"{row['wall_time_s']:.3f} s, halo {100 * row['halo_share']:.1f} %", flush=True)
    for row in strong + weak:
        row.pop("folder")
    doc = {"scene": "one_way (paper defaults but dx and t_end), float64, CPU, one Warp CPU device per rank",
           "note": "the header's load average (at the end) says how loaded the machine was: the numbers carry it",
           "strong": strong, "weak": weak}
    harness.write_json(out / "distributed_scaling.json", doc, harness.header(NAME, argv, precision="float64"))
    print(f"wrote {out / 'distributed_scaling.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
