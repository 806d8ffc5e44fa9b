"""The 1D structures of the one solver: seconds per step of Simulation's band, lattice and CSR at d = 1.

The set is ab_speed.py's 1D case, a one_way-like set: particles x = j dx from
-10 m to 80 m (geometry.tube, N of ``--sizes``), a driven zone x < 0 (amplitude 50 Pa,
ω = 50 rad/s) and free particles beyond, the 1D defaults (cubic spline, h = 2 dx, the
default CFL, no correction, the paper's rates). Simulation steps it with each of
``--structures`` (default ``band``: the 1D fast path, rows of implicit contiguous
neighbours; ``lattice``: fixed offsets; ``csr``: the list searched once through
wp.HashGrid); the driven zone is zone_kernels's in all three. (Before the 1D stack was
deleted this benchmark also stepped its solver.Simulation; it now compares the one
solver's structures only.) Each is built and warmed up (compilation, the graph's
capture) once; the repeats then alternate them in a rotating order, so that a drift of
the shared machine's speed falls on all alike. A repeat is one ``run`` of ``--steps``
steps (0: about 5e6 / N, at least 20) with one guard check at its end; its time is the
solver's ``wall_time_s`` and ``cpu_time_s`` (stepping and the check; the process's CPU
time: one core's work, which other load inflates less) over the steps.

    python -m benchmarks.band_nd_speed --sizes 1e4 1e5 1e6 --repeats 5

Writes ``band_nd_speed.json`` (per size and structure, ``solver`` naming it: the median
and every repeat's seconds per step, wall and CPU, and bytes per particle) into
``--out``; prints the table, with each structure's CPU time over the band's.
"""

from __future__ import annotations

import gc
import sys

import numpy as np

from benchmarks import harness

NAME = "band_nd_speed"
STRUCTURES = ("band", "lattice", "csr")


def build(structure: str, n_target: int, steps: int, device: str, precision: str):
    """(Simulation of the one_way-like set with ``structure``, t_end of ``steps`` steps)."""
    from warp_acoustics.model.geometry import tube
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.solver.simulation import Simulation
    from warp_acoustics.model.sources import left_zone

    x_min, x_max = -10.0, 80.0
    dx = (x_max - x_min) / (n_target - 1)
    medium = Medium(340.0, 1.0)
    cfg = SolverConfig(dx=dx, device=device, precision=precision, check_interval=steps, structure=structure)
    sim = Simulation(tube(x_min, x_max, dx), medium, cfg, zones=[left_zone(x_min, 0.0, 50.0, 50.0)])
    if sim.structure.kind != structure:
        raise RuntimeError(f"asked for the {structure} structure, the solver built {sim.structure.kind}")
    return sim, steps * cfg.cfl * sim.h / medium.c0


def time_one(sim, t_end):
    """(wall, CPU) seconds per step of one run to ``t_end``."""
    sim.run(t_end)
    return sim.wall_time_s / sim.n_steps, sim.cpu_time_s / sim.n_steps


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/band_nd_speed", device="cpu", precision="float64")
    ap.add_argument("--sizes", nargs="+", type=float, default=[1e4, 1e5, 1e6])
    ap.add_argument("--structures", nargs="+", default=list(STRUCTURES), choices=STRUCTURES)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=0)
    args = ap.parse_args(argv)
    if args.repeats < 1:
        raise harness.ConfigError("--repeats", f"must be an integer >= 1, got {args.repeats}")
    harness.check_device(args.device)
    harness.quiet_warp()
    out = harness.output_dir(args.out)
    kinds = tuple(dict.fromkeys(args.structures))
    rows = []
    for size in args.sizes:
        n = int(size)
        steps = args.steps or max(20, int(5e6 / n))
        sims = {k: build(k, n, steps, args.device, args.precision) for k in kinds}
        for sim, t_end in sims.values():
            time_one(sim, t_end)  # warm-up
        times = {k: [] for k in kinds}
        for r in range(args.repeats):
            order = kinds[r % len(kinds):] + kinds[:r % len(kinds)]
            for k in order:
                times[k].append(time_one(*sims[k]))
        for k in kinds:
            wall = [t[0] for t in times[k]]
            cpu = [t[1] for t in times[k]]
            sim = sims[k][0]
            rows.append(dict(n=sim.particles.n, solver=k, steps=steps, wall_s=float(np.median(wall)),
                             cpu_s=float(np.median(cpu)), wall_repeats=wall, cpu_repeats=cpu,
                             bytes_per_particle=sim.memory_bytes() / sim.particles.n))
        del sims
        gc.collect()
    harness.write_json(out / "band_nd_speed.json", dict(rows=rows),
                       harness.header(NAME, argv, device=args.device, precision=args.precision))
    first = kinds[0]
    print(f"{'N':>9} {'structure':>9} {'wall s/step':>12} {'cpu s/step':>12} {'cpu / ' + first:>11} {'B/particle':>10}")
    base = {r["n"]: r["cpu_s"] for r in rows if r["solver"] == first}
    for r in rows:
        print(f"{r['n']:>9} {r['solver']:>9} {r['wall_s']:>12.4g} {r['cpu_s']:>12.4g} "
              f"{r['cpu_s'] / base[r['n']]:>11.3f} {r['bytes_per_particle']:>10.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
