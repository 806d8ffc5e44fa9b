"""The 1D fast path in the one solver: seconds per step of SimulationND's band against the 1D Simulation and the lattice.

The set is ab_speed.py's 1D case, a one_way-like set: particles x = j dx from
-10 m to 80 m (N of ``--sizes``), a driven zone x < 0 (amplitude 50 Pa, ω = 50 rad/s)
and free particles beyond, the 1D defaults (cubic spline, h = 2 dx, the default
CFL, no correction, the paper's rates). Three solvers step it: ``1d`` the 1D stack's
solver.Simulation (its band: the fast path), ``band`` and ``lattice`` SimulationND
with ``structure`` band / lattice (zones_nd's driven zone). Each is built and warmed
up (compilation, the graph's capture) once; the repeats then alternate the three in a
rotating order, so that a drift of the shared machine's speed falls on all alike. A
repeat is one ``run`` of ``--steps`` steps (0: about 5e6 / N, at least 20) with one guard
check at its end; its time is the run loop's ``wall_time_s`` and ``cpu_time_s`` (stepping and the check;
the process's CPU time: one core's work, which other load inflates less) over the steps.

    python -m benchmarks.band_nd_speed --sizes 1e4 1e5 1e6 --repeats 5

Writes ``band_nd_speed.json`` (per size and solver: the median and every repeat's
seconds per step, wall and CPU, and bytes per particle) into ``--out``; prints the table.
"""

from __future__ import annotations

import gc
import sys

import numpy as np

from benchmarks import harness

NAME = "band_nd_speed"
SOLVERS = ("1d", "band", "lattice")


def build(kind: str, n_target: int, steps: int, device: str, precision: str):
    from warp_acoustics.geometry import Box, box_lattice
    from warp_acoustics.particles import lattice
    from warp_acoustics.solver import Medium, Simulation, SolverConfig
    from warp_acoustics.solver_nd import SimulationND
    from warp_acoustics.sources import left_zone

    x_min, x_max = -10.0, 80.0
    dx = (x_max - x_min) / (n_target - 1)
    zones = [left_zone(x_min, 0.0, 50.0, 50.0)]
    medium = Medium(340.0, 1.0)
    if kind == "1d":
        cfg = SolverConfig(dx=dx, device=device, precision=precision, check_interval=steps)
        sim = Simulation(lattice(x_min, x_max, dx, zones), medium, cfg)
    else:
        cfg = SolverConfig(dx=dx, device=device, precision=precision, check_interval=steps, structure=kind)
        ps = box_lattice(Box((x_min,), (x_max,), (False,)), dx)
        sim = SimulationND(ps, medium, cfg, zones=zones)
        assert sim.structure.kind == kind
    dt = cfg.cfl * cfg.h_ratio * dx / medium.c0
    return sim, steps * dt


_LAST = []


def _record_loops():
    """Keep the last run loop (run_loop.RunLoop): its ``cpu_time_s``, which the 1D Simulation does not expose."""
    from warp_acoustics import run_loop

    plain = run_loop.RunLoop.run

    def run(self, *args, **kwargs):
        try:
            return plain(self, *args, **kwargs)
        finally:
            _LAST[:] = [self]

    run_loop.RunLoop.run = run


def time_one(sim, t_end):
    sim.run(t_end)
    loop = _LAST[0]
    return loop.wall_time_s / sim.n_steps, loop.cpu_time_s / sim.n_steps


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/band_nd_speed", device="cpu", precision="float64")
    ap.add_argument("--sizes", nargs="+", type=float, default=[1e4, 1e5, 1e6])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=0)
    args = ap.parse_args(argv)
    harness.quiet_warp()
    _record_loops()
    out = harness.output_dir(args.out)
    rows = []
    for size in args.sizes:
        n = int(size)
        steps = args.steps or max(20, int(5e6 / n))
        sims = {k: build(k, n, steps, args.device, args.precision) for k in SOLVERS}
        for sim, t_end in sims.values():
            time_one(sim, t_end)  # warm-up
        times = {k: [] for k in SOLVERS}
        for r in range(args.repeats):
            order = SOLVERS[r % 3:] + SOLVERS[:r % 3]
            for k in order:
                times[k].append(time_one(*sims[k]))
        for k in SOLVERS:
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
    print(f"{'N':>9} {'solver':>8} {'wall s/step':>12} {'cpu s/step':>12} {'cpu / 1d':>9} {'B/particle':>10}")
    base = {r["n"]: r["cpu_s"] for r in rows if r["solver"] == "1d"}
    for r in rows:
        print(f"{r['n']:>9} {r['solver']:>8} {r['wall_s']:>12.4g} {r['cpu_s']:>12.4g} "
              f"{r['cpu_s'] / base[r['n']]:>9.3f} {r['bytes_per_particle']:>10.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
