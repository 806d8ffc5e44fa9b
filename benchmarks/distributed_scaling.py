"""Strong and weak scaling of the 1D scene over MPI ranks (the one solver at d = 1: warp_acoustics/parallel/ranks.py).

The one-way scene at the dx that gives N particles, ``--steps`` steps. For each N
and R in ``--ranks``: the command line under ``mpiexec -n R`` (R = 1: the plain
single process, no MPI), its stepping wall time, particle-steps per second, and
the slowest rank's time in the halo exchange (transfers plus waiting for the
neighbour; its share of the stepping time); the median over ``--repeats`` runs.
Every multi-rank result.npz is checked bit for bit against the single-process
one. Weak scaling: N per rank fixed (``--weak``). Writes ``distributed_scaling.json``
into ``--out``. Needs the ``[mpi]`` extra.

    python -m benchmarks.distributed_scaling --out docs/data

``--nd``: the 2D and 3D solver instead (warp_acoustics/parallel/ranks.py): the
periodic_pulse scene (its default method, float64, CPU) at the particle counts
``--n2`` (2D) and ``--n3`` (3D), strong scaling over ``--ranks``, each multi-rank
result checked bit for bit; besides the wall times, every rank's CPU seconds of the
stepping (time.process_time) and its halo size. Writes ``distributed_scaling_nd.json``
into ``--out`` and its chart into ``--figure``.

    python -m benchmarks.distributed_scaling --nd --out docs/data --figure docs/figures
"""

from __future__ import annotations

import json
import os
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


def _launch(args, ranks: int, folder: Path) -> dict:
    """``python args`` alone (1 rank) or under ``mpiexec -n ranks``; its metrics.json (exit with its error)."""
    cmd = [sys.executable, *args]
    if ranks > 1:
        cmd = [*harness.mpiexec().split(), "-n", str(ranks)] + cmd
    env = {k: v for k, v in os.environ.items() if k not in ("PMI_SIZE", "PMI_RANK")}
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env=env, timeout=1800)
    if proc.returncode:
        sys.exit(f"error: {' '.join(cmd)} failed: {proc.stderr.strip()}")
    return json.loads((folder / "metrics.json").read_text())


def run_once(n: int, ranks: int, steps: int, folder: Path, device: str = "cpu") -> dict:
    dx = (LENGTH - X_MIN) / (n - 1)
    t_end = steps * 2.0 * dx / C0  # cfl 1, h = 2 dx: exactly ``steps`` steps
    args = ["-m", "scenarios.one_way", "--dx", repr(dx), "--t-end", repr(t_end), "--no-figures", "--quiet",
            "--device", device, "--out", str(folder), "--overwrite"]
    m = _launch(args, ranks, folder)
    return {"n_particles": m["n_particles"], "n_steps": m["n_steps"], "ranks": m["ranks"],
            "wall_time_s": m["wall_time_s"], "halo_time_s": m.get("halo_time_s", 0.0)}


def measure(n: int, ranks: int, steps: int, repeats: int, work: Path, reference=None, device: str = "cpu") -> dict:
    runs = []
    for k in range(repeats):
        folder = work / f"n{n}_r{ranks}_{k}"
        runs.append(run_once(n, ranks, steps, folder, device))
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


BOX = {2: 10.0, 3: 6.0}  # periodic_pulse's default boxes, m
CFL, H_RATIO, C0_ND = 1.8, 1.3, 340.0  # its default method and sound speed


def run_nd(dim: int, n: float, ranks: int, steps: int, folder: Path, device: str = "cpu") -> dict:
    """periodic_pulse in ``dim`` D on about ``n`` particles, ``steps`` steps, under ``mpiexec -n ranks``."""
    side = max(8, int(round(n ** (1.0 / dim))))
    dx = BOX[dim] / side
    t_end = steps * CFL * H_RATIO * dx / C0_ND
    args = ["-m", "scenarios.periodic_pulse", "--dim", str(dim), "--dx", repr(dx), "--t-end", repr(t_end),
            "--sigma", repr(max(BOX[dim] / 12.0, 3.0 * dx)), "--no-figures", "--quiet", "--device", device,
            "--out", str(folder), "--overwrite"]
    m = _launch(args, ranks, folder)
    cpu = m.get("cpu_time_s_per_rank") or [m["cpu_time_s"]]
    return {"dim": dim, "n_particles": m["n_particles"], "n_steps": m["n_steps"], "ranks": m["ranks"],
            "dx": dx, "wall_time_s": m["wall_time_s"], "cpu_time_s_per_rank": cpu,
            "halo_time_s": m.get("halo_time_s", 0.0), "halo_particles": m.get("halo_particles", [0]),
            "halo_time_s_per_rank": m.get("halo_time_s_per_rank"), "halo_wait_s_per_rank": m.get("halo_wait_s_per_rank"),
            "halo_stage_s_per_rank": m.get("halo_stage_s_per_rank"), "device": m.get("device"),
            "neighbours_per_particle": m["neighbours_per_particle"]}


def measure_nd(dim, n, ranks, steps, repeats, work: Path, reference=None, device: str = "cpu") -> dict:
    runs = []
    for k in range(repeats):
        folder = work / f"d{dim}_n{int(n)}_r{ranks}_{k}"
        runs.append(run_nd(dim, n, ranks, steps, folder, device))
        if reference is not None:
            a, b = np.load(reference / "result.npz"), np.load(folder / "result.npz")
            if not all(a[f].tobytes() == b[f].tobytes() for f in a.files):
                sys.exit(f"error: {dim}D N = {int(n)} on {ranks} ranks differs from the single process")
    best = min(runs, key=lambda r: r["wall_time_s"])
    wall = statistics.median(r["wall_time_s"] for r in runs)
    cpu = statistics.median(max(r["cpu_time_s_per_rank"]) for r in runs)  # the busiest rank's CPU seconds
    halo = statistics.median(r["halo_time_s"] for r in runs)
    # the exchange without its wait for the peers: the copies in and out and MPI's own transfer, slowest rank
    copies = statistics.median(max(h - w for h, w in zip(r["halo_time_s_per_rank"], r["halo_wait_s_per_rank"]))
                               for r in runs) if ranks > 1 else 0.0
    nn, steps_done = best["n_particles"], best["n_steps"]
    owned = nn / ranks
    return {"dim": dim, "n_particles": nn, "ranks": ranks, "n_steps": steps_done, "repeats": repeats,
            "dx": best["dx"], "neighbours_per_particle": best["neighbours_per_particle"],
            "wall_time_s": wall, "wall_times_s": [r["wall_time_s"] for r in runs],
            "cpu_time_s_max_rank": cpu, "cpu_times_s_per_rank": [r["cpu_time_s_per_rank"] for r in runs],
            "particle_steps_per_s": nn * steps_done / wall, "particle_steps_per_cpu_s": nn * steps_done / cpu,
            "halo_time_s": halo, "halo_share": halo / wall if ranks > 1 else 0.0,
            "halo_copy_s": copies, "halo_copy_share": copies / wall if ranks > 1 else 0.0,
            "halo_runs": [{"total_s": r["halo_time_s_per_rank"], "wait_s": r["halo_wait_s_per_rank"],
                           "stage_s": r["halo_stage_s_per_rank"]} for r in runs],
            "halo_stage_s": statistics.median(max(r["halo_stage_s_per_rank"] or [0.0]) for r in runs),
            "device": best["device"],
            "halo_particles_per_rank": best["halo_particles"],
            "halo_over_owned": (max(best["halo_particles"]) / owned) if ranks > 1 else 0.0,
            "folder": str(work / f"d{dim}_n{int(n)}_r{ranks}_0")}


def figure_nd(doc: dict, path: Path) -> None:
    plt = harness.pyplot()
    rows = doc["strong"]
    cases = sorted({(r["dim"], r["n_particles"]) for r in rows})
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.5))
    width = 0.38
    for k, (dim, n) in enumerate(cases):
        for j, r in enumerate(sorted((r for r in rows if (r["dim"], r["n_particles"]) == (dim, n)),
                                     key=lambda r: r["ranks"])):
            x = k + (j - 0.5) * width
            ax[0].bar(x, r["particle_steps_per_s"], width, color=f"C{j}", label=f"{r['ranks']} rank(s), wall"
                      if k == 0 else None)
            ax[0].plot(x, r["particle_steps_per_cpu_s"] * 1.0, "k_", ms=18, mew=2,
                       label="per CPU second of the busiest rank" if k == 0 and j == 0 else None)
            if r["ranks"] > 1:
                ax[1].bar(k, 100 * r["halo_share"], 0.5, color="C1", label="waiting for the other rank"
                          if k == 0 else None)
                ax[1].bar(k, 100 * r["halo_copy_share"], 0.5, color="C3", label="copies and MPI calls"
                          if k == 0 else None)
                ax[1].text(k, 100 * r["halo_share"], f"{100 * r['halo_share']:.1f} % ({100 * r['halo_copy_share']:.1f}"
                           f" % without the wait)\nhalo/owned {100 * r['halo_over_owned']:.1f} %", ha="center",
                           va="bottom", fontsize=8)
    ax[1].set_ylim(0, 1.3 * max([100 * r["halo_share"] for r in rows] + [1.0]))
    ax[1].legend(fontsize=8, loc="upper left")
    labels = [f"{d}D, N = {n:.3g}" for d, n in cases]
    for a in ax:
        a.set_xticks(range(len(cases)))
        a.set_xticklabels(labels)
    ax[0].set_ylabel("particle-steps / s")
    ax[0].set_title("(a) throughput, 1 and 2 ranks (bars: wall time; marks: CPU time)")
    ax[0].legend(fontsize=8)
    ax[1].set_ylabel("halo exchange, % of the stepping (2 ranks)")
    ax[1].set_title("(b) the slowest rank's time in the exchange")
    where = "2-core machine shared with other work" if doc.get("device", "cpu") == "cpu" else doc["device"]
    fig.suptitle(f"periodic_pulse on MPI ranks ({where})")
    fig.tight_layout()
    harness.save_figure(fig, path, dpi=110)


def main_nd(a, argv) -> int:
    out = harness.output_dir(a.out)
    strong = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for dim, counts in ((2, a.n2), (3, a.n3)):
            for n in counts:
                base = None
                for r in a.ranks:
                    row = measure_nd(dim, n, r, a.steps, a.repeats, work,
                                     reference=None if r == 1 else Path(base["folder"]), device=a.device)
                    if r == 1:
                        base = row
                    row["speedup_wall"] = base["wall_time_s"] / row["wall_time_s"]
                    row["speedup_cpu"] = base["cpu_time_s_max_rank"] / row["cpu_time_s_max_rank"]
                    strong.append(row)
                    print(f"{dim}D N = {row['n_particles']:>8} R = {r}: {row['particle_steps_per_s']:.3g} "
                          f"particle-steps/s (wall), speed-up {row['speedup_wall']:.2f} wall, "
                          f"{row['speedup_cpu']:.2f} CPU; halo {100 * row['halo_share']:.1f} % of the stepping "
                          f"({100 * row['halo_copy_share']:.1f} % without the wait), "
                          f"halo/owned {100 * row['halo_over_owned']:.1f} %", flush=True)
    for row in strong:
        row.pop("folder")
    doc = {"scene": "periodic_pulse (its default method: h = 1.3 dx, kgc on the lattice, linear rates, cfl 1.8), "
                    f"float64, device {a.device} (cuda: local rank k on cuda:<k modulo the GPUs>)",
           "note": ("measured on a 2-core machine shared with other work while it ran (the header's load average, "
                    "at the end): wall times carry its load; cpu_time_s is the busiest rank's time.process_time over "
                    "the stepping") if a.device == "cpu" else (
                    "ranks on the node's GPUs (several ranks on one GPU time-share it: the exchange's cost, not a "
                    "speed-up); halo_stage_s: the slowest rank's seconds packing, copying and unpacking the staged "
                    "halo, halo_time_s with MPI and the wait"),
           "device": a.device, "strong": strong}
    harness.write_json(out / "distributed_scaling_nd.json", doc,
                       harness.header(NAME, argv, device=a.device, precision="float64"))
    print(f"wrote {out / 'distributed_scaling_nd.json'}")
    if a.figure:
        fig = harness.output_dir(a.figure)
        figure_nd(doc, fig / "distributed_scaling_nd.png")
        print(f"wrote {fig / 'distributed_scaling_nd.png'}")
    return 0


def main(argv=None) -> int:
    p = harness.parser(NAME, __doc__, out="results/distributed_scaling", device="cpu")
    p.add_argument("--nd", action="store_true", help="the 2D/3D solver (periodic_pulse) instead of the 1D one")
    p.add_argument("--n2", type=float, nargs="+", default=[1e6], help="--nd: 2D particle counts")
    p.add_argument("--n3", type=float, nargs="+", default=[2.6e5], help="--nd: 3D particle counts")
    p.add_argument("--figure", default=None, help="--nd: folder for the chart (default: none)")
    p.add_argument("--n", type=float, nargs="+", default=[1e5, 1e6, 3e6], help="strong scaling: particle counts")
    p.add_argument("--weak", type=float, default=1e6, help="weak scaling: particles per rank (0: skip)")
    p.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args(argv)
    if a.nd:
        return main_nd(a, argv)
    out = harness.output_dir(a.out)
    strong, weak = [], []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        for n in (int(v) for v in a.n):
            base = None
            for r in a.ranks:
                row = measure(n, r, a.steps, a.repeats, work, reference=None if r == 1 else Path(base["folder"]),
                              device=a.device)
                if r == 1:
                    base = row
                row["speedup"] = base["wall_time_s"] / row["wall_time_s"]
                strong.append(row)
                print(f"N = {row['n_particles']:>9} R = {r}: {row['particle_steps_per_s']:.3g} particle-steps/s, "
                      f"speed-up {row['speedup']:.2f}, halo {100 * row['halo_share']:.1f} % of the stepping",
                      flush=True)
        if a.weak:
            for r in a.ranks:
                row = measure(int(a.weak * r), r, a.steps, a.repeats, work, device=a.device)
                weak.append(row)
                print(f"weak: N = {row['n_particles']:>9} R = {r}: {row['particle_steps_per_s']:.3g} particle-steps/s, "
                      f"{row['wall_time_s']:.3f} s, halo {100 * row['halo_share']:.1f} %", flush=True)
    for row in strong + weak:
        row.pop("folder")
    doc = {"scene": f"one_way (paper defaults but dx and t_end), float64, device {a.device} (cuda: local rank k on "
                    "cuda:<k modulo the GPUs>)",
           "note": "the header's load average (at the end) says how loaded the machine was: the numbers carry it",
           "strong": strong, "weak": weak}
    harness.write_json(out / "distributed_scaling.json", doc,
                       harness.header(NAME, argv, device=a.device, precision="float64"))
    print(f"wrote {out / 'distributed_scaling.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
