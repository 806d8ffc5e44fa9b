"""Stepping cost of plane-wave source zones in a 2D duct: none, driven, transparent.

Times Simulation.run (stepping only, seconds per step: cpu_time_s on the CPU, whose
wall-clock time on a shared machine follows its load, wall_time_s on a GPU) on a 2D duct
open along x and periodic across, with no zone, two driven zones and two
transparent zones (solver/zone_kernels.py) of ``--zone-wavelengths`` wavelengths at the two
ends; the duct is the same set of particles in all three (without zones its end
particles are free). The zones' launches run over their own particles only, so
the extra time over "none" should follow their share of the particles. Median of
``--repeats`` runs. Writes ``zones_nd_cost.json`` to ``--out``.

``--scene counter_propagating``: instead, the 1D counter_propagating scene at the
``accurate`` preset (driven zones 10 m wide, transparent ones a wavelength: more particles)
on Simulation with d = 1 (geometry.tube), each kind, seconds per run (the process's CPU
time on the CPU, wall-clock on a GPU); the issue that asked for zones in any d measured
1.20 s against 0.38 s for it on the 1D solver, which this benchmark also ran until the
1D stack was deleted.

    python -m benchmarks.zones_nd_cost --out results/zones_nd_cost
"""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np

from benchmarks import harness

NAME = "zones_nd_cost"


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/zones_nd_cost", device="cpu", precision="float64")
    ap.add_argument("--wavelengths", type=float, default=20.0, help="duct length between the zones, wavelengths")
    ap.add_argument("--width", type=float, default=1.0, help="duct width, m")
    ap.add_argument("--zone-wavelengths", type=float, default=1.0, help="zone width, wavelengths")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--structure", default="lattice")
    ap.add_argument("--scene", default="duct", choices=("duct", "counter_propagating"))
    ap.add_argument("--graph", type=int, default=1, help="capture the steps into a graph (1) or not (0)")
    args = ap.parse_args(argv)
    harness.check_device(args.device)
    out = harness.output_dir(args.out)
    if args.scene == "counter_propagating":
        return _counter_1d(args, out, argv)
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.solver.simulation import Simulation
    from warp_acoustics.model.sources import left_zone, right_zone
    from warp_acoustics.solver.zone_kernels import TransparentZone

    c0, rho0, lam, dx = 340.0, 1.0, 2.0, 0.05
    omega = 2 * math.pi * c0 / lam
    length, zw = args.wavelengths * lam, args.zone_wavelengths * lam
    ps = box_lattice(Box((-zw, 0.0), (length + zw, args.width), (False, True)), dx)
    zones = [left_zone(-zw, 0.0, 4.0, omega), right_zone(length, length + zw, 6.0, omega)]
    cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=1.0, precision=args.precision, device=args.device,
                       check_interval=50, graph=bool(args.graph))
    t_end = args.steps * cfg.cfl * cfg.h_ratio * dx / c0
    # a standing wave everywhere at the start: no run steps through a field of exact zeros or of the
    # subnormal numbers ahead of a front, whose arithmetic is slow on CPUs and would bias one kind
    x = ps.x[:, 0]
    initial = (np.cos(2 * math.pi * x / lam) / c0**2, np.zeros((ps.n, 2)))
    kinds = (("none", []), ("driven", zones), ("transparent", [TransparentZone(z) for z in zones]))
    sims = {kind: Simulation(ps, Medium(c0, rho0), dataclasses.replace(cfg, structure=args.structure), zones=zs) for kind, zs in kinds}
    times = {kind: [] for kind in sims}
    for _ in range(args.repeats):  # interleaved, so that a busy machine slows every kind alike
        for kind, sim in sims.items():
            sim.run(t_end, initial=initial)
            # on the CPU the process's CPU time: the wall-clock time of a shared machine varies with its load
            spent = sim.cpu_time_s if args.device == "cpu" else sim.wall_time_s
            times[kind].append(spent / sim.n_steps)
    rows = []
    for kind, sim in sims.items():
        share = 0.0
        if sim.zones is not None:
            p = sim.zones.prepared
            share = (p.driven.size + p.relaxed.size) / ps.n
        rows.append(dict(zones=kind, n_particles=ps.n, zone_share=share, n_steps=sim.n_steps,
                         s_per_step_median=float(np.median(times[kind])), s_per_step_min=float(np.min(times[kind])),
                         s_per_step_all=times[kind]))
        print(f"{kind:>12}  N {ps.n}  zone share {share:.3f}  steps {sim.n_steps}  median "
              f"{rows[-1]['s_per_step_median'] * 1e3:.3f} ms/step (min {rows[-1]['s_per_step_min'] * 1e3:.3f})",
              flush=True)
    for r in rows[1:]:
        print(f"{r['zones']:>12}  {r['s_per_step_median'] / rows[0]['s_per_step_median']:.3f} x (median), "
              f"{r['s_per_step_min'] / rows[0]['s_per_step_min']:.3f} x (min) the time without zones", flush=True)
    harness.write_json(out / "zones_nd_cost.json", dict(rows=rows),
                       harness.header(NAME, argv, device=args.device, precision=args.precision))
    return 0


def _counter_1d(args, out, argv) -> int:
    from scenarios import counter_propagating
    from warp_acoustics.model import presets
    from warp_acoustics.model.geometry import tube
    from warp_acoustics.solver.simulation import Simulation
    from warp_acoustics.solver.zone_kernels import TransparentZone

    cfg = presets.solver_config("accurate", device=args.device, precision=args.precision)
    rows, runs = [], []
    for kind in ("driven", "transparent"):
        sc = counter_propagating.scene(zones=kind)
        if kind == "driven":
            sc.t_end = min(sc.t_end, sc.t_valid)  # the scene's own limit for driven zones
        ps = tube(sc.x_min, sc.x_max, cfg.dx)
        zones = [TransparentZone(z) for z in sc.zones] if kind == "transparent" else list(sc.zones)
        nd = Simulation(ps, sc.medium, cfg, zones=zones)
        runs.append((kind, "Simulation (d = 1)", nd, sc.t_end))
    times = {i: [] for i in range(len(runs))}
    for _ in range(args.repeats):
        for i, (_, _, sim, t_end) in enumerate(runs):
            sim.run(t_end)
            times[i].append(sim.cpu_time_s if args.device == "cpu" else sim.wall_time_s)
    for i, (kind, solver, sim, t_end) in enumerate(runs):
        rows.append(dict(zones=kind, solver=solver, n_particles=int(sim.particles.n), n_steps=int(sim.n_steps),
                         s_median=float(np.median(times[i])), s_min=float(np.min(times[i])), s_all=times[i]))
        print(f"{kind:>12}  {solver:>22}  N {sim.particles.n}  steps {sim.n_steps}  median "
              f"{rows[-1]['s_median']:.3f} s (min {rows[-1]['s_min']:.3f})  "
              f"{rows[-1]['s_min'] / sim.n_steps * 1e3:.3f} ms/step", flush=True)
    harness.write_json(out / "zones_nd_cost.json", dict(rows=rows),
                       harness.header(NAME, argv, device=args.device, precision=args.precision))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
