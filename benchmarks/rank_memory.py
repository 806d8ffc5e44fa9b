"""Set-up memory per MPI rank against the number of ranks (warp_acoustics/parallel/ranks.py).

Each problem is set up (not run) as DistributedSimulation under ``mpiexec -n R`` for R in ``--ranks``
(R = 1: the single process's Simulation, no MPI), on the CPU: every rank builds only its slab
and halo. Per rank it records ``setup_memory_bytes`` (the most device bytes the rank held at
once while setting up: its slab's run, and before it the CSR of the window of the set it
searched (at d = 1 the band of its window), or the whole lattice's offsets), the bytes its slab's
run keeps (``memory_bytes``), its particles (owned, halo, walls' ghosts) and the process's peak
resident set (getrusage; it includes the interpreter, Warp, MPI and the whole host particle set, the caller's input, which
every rank holds). Before slabs were built per rank, every rank held at least the single
process's ``memory_bytes`` while setting up (it built the whole set's run first). Writes
``rank_memory.json`` into ``--out`` and its chart into ``--figure``. ``--baseline DIR``: also
the ranks' peak resident set on an earlier commit's tree. Needs the ``[mpi]`` extra.

    git archive dd42eb7 | tar -x -C /tmp/before
    python -m benchmarks.rank_memory --out docs/data --figure docs/figures --baseline /tmp/before
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from benchmarks import harness

NAME = "rank_memory"
ROOT = harness.ROOT

#: problem: dimension, the periodic box's axes (m: 1 each), the jitter (of dx), the gradient correction
PROBLEMS = {
    "1d_band": dict(dim=1, lengths=[1.0], jitter=0.0, correction="kgc"),  # d = 1: the band's rows, across the wrap
    "2d_csr": dict(dim=2, lengths=[1.0, 1.0], jitter=0.2, correction="kgc"),  # a jittered set: CSR rows
    "2d_lattice": dict(dim=2, lengths=[1.0, 1.0], jitter=0.0, correction="kgc"),  # the lattice's planes
    "3d_csr": dict(dim=3, lengths=[1.0, 1.0, 1.0], jitter=0.2, correction="kgc"),
}

WORKER = r"""
import json, resource, sys
import numpy as np
from warp_acoustics.parallel import distributed
from warp_acoustics.parallel.ranks import DistributedSimulation
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation
job = json.loads(sys.argv[1])
peak_rss_bytes = lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024  # Linux: KiB
lengths = job["lengths"]
box = Box(tuple(0.0 for _ in lengths), tuple(lengths), tuple(True for _ in lengths))
ps = box_lattice(box, job["dx"], jitter=job["jitter"], seed=1)
config = SolverConfig(dx=job["dx"], h_ratio=1.3, cfl=1.0, correction=job["correction"], formulation="linear",
                      precision="float64", device="cpu")
if job["single"]:
    sim = Simulation(ps, Medium(), config)
    print(json.dumps(dict(n=ps.n, memory_bytes=sim.memory_bytes(), structure=sim.structure.kind,
                          rss_bytes=peak_rss_bytes())), flush=True)
else:
    comm = distributed.world()
    sim = DistributedSimulation(ps, Medium(), config, comm=comm)
    loc = sim.local
    mine = dict(rank=sim.rank, owned=int(sim.counts[sim.rank]), held=int(loc.n_all),
                halo=int(sim.halo_sizes[sim.rank]), setup_memory_bytes=getattr(sim, "setup_memory_bytes", None),
                memory_bytes=sim.memory_bytes())  # a baseline tree (--baseline) has no setup_memory_bytes
    every = comm.gather(mine)
    rss = comm.gather(peak_rss_bytes())
    if sim.rank == 0:
        print(json.dumps(dict(n=ps.n, ranks=sim.ranks, mode=sim.mode, structure=sim.structure.kind,
                              whole_build=getattr(sim, "whole_build", True), per_rank=every,
                              rss_bytes_per_rank=rss)), flush=True)
"""


def _launch(job: dict, ranks: int, tree: str = None) -> dict:
    """The worker (alone, or under ``mpiexec -n ranks``) on this tree's package, or on ``tree``'s."""
    cmd = [sys.executable, "-c", WORKER, json.dumps(job)]
    if ranks:
        cmd = [*harness.mpiexec().split(), "-n", str(ranks)] + cmd
    env = {k: v for k, v in os.environ.items() if k not in ("PMI_SIZE", "PMI_RANK")}
    env["PYTHONPATH"] = os.pathsep.join([str(tree or ROOT)] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    proc = subprocess.run(cmd, cwd=tree or ROOT, capture_output=True, text=True, env=env, timeout=1800)
    if proc.returncode:
        sys.exit(f"error: {' '.join(cmd[:4])} ... failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _figure(rows: list, path: Path) -> None:
    plt = harness.pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11.0, 4.0))
    for row in rows:
        ranks = [r["ranks"] for r in row["runs"]]
        peak = [max(p["setup_memory_bytes"] for p in r["per_rank"]) / 2**20 for r in row["runs"]]
        line, = ax.plot(ranks, peak, "o-", label=f"{row['problem']} (N = {row['n']})")
        ax.axhline(row["single"]["memory_bytes"] / 2**20, color=line.get_color(), ls=":", lw=1)
        if row.get("baseline"):  # the earlier tree's peak resident set per rank, against this tree's
            rss = [max(r["rss_bytes_per_rank"]) / 2**20 for r in row["runs"] if r["ranks"] > 1]
            old = [max(r["rss_bytes_per_rank"]) / 2**20 for r in row["baseline"]]
            at = [r["ranks"] for r in row["runs"] if r["ranks"] > 1]
            ax2.plot(at, rss, "o-", color=line.get_color())
            ax2.plot(at, old, "x--", color=line.get_color())
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("MPI ranks")
    ax.set_ylabel("set-up device memory per rank, MiB (largest rank)")
    ax.set_title("each rank builds its slab and halo (dotted: one process)")
    ax.legend(fontsize=8)
    ax2.set_xscale("log", base=2)
    ax2.set_xlabel("MPI ranks")
    ax2.set_ylabel("peak resident set per rank, MiB (largest rank)")
    ax2.set_title("process memory: this tree (o) against --baseline (x)")
    fig.tight_layout()
    harness.save_figure(fig, path)


def run(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/rank_memory")
    ap.add_argument("--figure", default="results/rank_memory", help="chart folder (default %(default)s)")
    ap.add_argument("--ranks", type=int, nargs="+", default=[1, 2, 4])
    ap.add_argument("--problems", nargs="+", default=list(PROBLEMS), choices=list(PROBLEMS))
    ap.add_argument("--n1", type=int, default=1_000_000, help="particles of the 1D problem")
    ap.add_argument("--n2", type=int, default=100_000, help="particles of the 2D problems (about)")
    ap.add_argument("--n3", type=int, default=30_000, help="particles of the 3D problem (about)")
    ap.add_argument("--baseline", default=None, metavar="DIR",
                    help="a source tree of an earlier commit (git archive COMMIT | tar -x -C DIR): its ranks' peak "
                         "resident set too, on the same problems")
    args = ap.parse_args(argv)
    rows = []
    for name in args.problems:
        spec = dict(PROBLEMS[name])
        n = {1: args.n1, 2: args.n2, 3: args.n3}[spec["dim"]]
        per_axis = max(8, round(n ** (1.0 / spec["dim"])))  # a whole number of spacings along each 1 m axis
        job = dict(spec, dx=1.0 / per_axis)
        single = _launch(dict(job, single=True), 0)
        runs = []
        for r in args.ranks:
            if r == 1:  # one rank is the single process (no MPI): it holds the whole set
                runs.append(dict(n=single["n"], ranks=1, mode="single process", structure=single["structure"],
                                 whole_build=True, rss_bytes_per_rank=[single["rss_bytes"]],
                                 per_rank=[dict(rank=0, owned=single["n"], held=single["n"], halo=0,
                                                setup_memory_bytes=single["memory_bytes"],
                                                memory_bytes=single["memory_bytes"])]))
            else:
                runs.append(_launch(dict(job, single=False), r))
        baseline = [_launch(dict(job, single=False), r, args.baseline) for r in args.ranks if r > 1] if args.baseline \
            else None
        rows.append(dict(problem=name, n=single["n"], dx=job["dx"], single=single, runs=runs, baseline=baseline))
        for r in runs:
            peak = max(p["setup_memory_bytes"] for p in r["per_rank"])
            print(f"{name}: N = {single['n']}, {r['ranks']} ranks ({r['mode']}): set-up {peak / 2**20:.2f} MiB per "
                  f"rank at most (one process: {single['memory_bytes'] / 2**20:.2f} MiB), peak RSS "
                  f"{max(r['rss_bytes_per_rank']) / 2**20:.0f} MiB", flush=True)
        for r in baseline or []:
            print(f"{name}: baseline, {r['ranks']} ranks: peak RSS {max(r['rss_bytes_per_rank']) / 2**20:.0f} MiB",
                  flush=True)
    out = Path(args.out) / f"{NAME}.json"
    harness.write_json(out, dict(problems=rows), harness.header(NAME, argv, "cpu", "float64"))
    _figure(rows, Path(args.figure) / f"{NAME}.png")
    print(f"wrote {out} and {Path(args.figure) / f'{NAME}.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(run))
