"""The cost of a moving wall against the same wall fixed: seconds per step, same tube, same machine (1D).

The scene: scenarios/piston.py's tube (its method), its length set by ``--length`` m (the tube's
particles: N = length / dx), built once per side: ``fixed`` a fixed rigid mirror wall (model/boundaries.Wall,
solver/boundary_kernels.py's ghosts) at the piston's rest position, ``still`` the moving wall's machinery
with the wall at rest (LineMotion(0)), ``moving`` the piston's tone (scenarios/piston.py ``--motion harmonic``,
Mach ``--mach``, ``--displacement`` spacings: it moves in every step); and, for what fluid particles that move
(a Lagrangian formulation) would cost at least, ``search`` the fixed wall with the neighbours found in every
step (update every_step: no gradient correction, the paper's rates) against ``fixed_plain``, the same method
with the neighbours stored once. Each side runs ``--steps`` steps after a
warm-up run; the repeats alternate the sides' order so that a drift of the machine's speed falls on all alike.
A repeat's time is the solver's ``wall_time_s`` over its steps and its ``cpu_time_s``. Prints one line per side
(median over ``--repeats``) and the ratios to ``fixed``; ``--out``: writes moving_wall_cost_<device>_<N>.json.

    python -m benchmarks.moving_wall_cost --length 20 --steps 200 --repeats 3 --out docs/data/moving_walls
"""

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from benchmarks import harness
from scenarios import piston
from warp_acoustics.model import domain
from warp_acoustics.model.boundaries import Wall
from warp_acoustics.model.config import SolverConfig
from warp_acoustics.model.wall_paths import LineMotion

SIDES = ("fixed", "still", "moving", "fixed_plain", "search")
#: the sides' method over the piston's: the search side's neighbours are found in every rate call (what particles
#: that move, a Lagrangian formulation, need at least), which takes neither the gradient correction nor the linear
#: rates (their weights are stored once); ``fixed_plain`` is the fixed wall with that same method and stored neighbours
PLAIN = dict(correction="none", formulation="paper")
METHODS = dict(fixed_plain=dict(PLAIN, update="once"), search=dict(PLAIN, update="every_step"))


def build(side: str, length: float, mach: float, displacement: float, device: str):
    """(Simulation, dt) of the tube with its wall ``side`` (module doc)."""
    config = SolverConfig(device=device, progress=False, check_interval=10**9,
                          **dict(piston.METHOD_DEFAULTS, **METHODS.get(side, {})))
    sc = piston.scene(config, displacement=displacement, mach=mach, motion="harmonic", t_end=length / 340.0)
    sc = replace(sc, probes=())  # the cost of the walls, not of a probe per particle
    wall = sc.walls[0]
    if side in ("fixed", "fixed_plain", "search"):
        # the same fluid (x_j = j dx > X), closed where a mirror wall may lie: half a spacing before its first
        # particle (boundary_kernels.MIRROR_GAP_TOL; at X itself the mirror particles would leave the lattice)
        x_first = (math.floor(wall.position / config.dx) + 1) * config.dx
        sc = replace(sc, walls=[Wall("rigid", x_first - 0.5 * config.dx, "low")])
    elif side == "still":
        sc = replace(sc, walls=[replace(wall, motion=LineMotion(0.0))])
    sim = domain.build(sc, config)
    return sim, sim.time_step(sc.t_end)[0]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--length", type=float, default=20.0, help="tube length, m (N = length / dx)")
    ap.add_argument("--mach", type=float, default=0.3)
    ap.add_argument("--displacement", type=float, default=10.0)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    sims = {}
    for name in SIDES:
        sim, dt = build(name, a.length, a.mach, a.displacement, a.device)
        t_run = dt * a.steps
        sim.run(t_run)  # warm-up
        sims[name] = (sim, t_run)
    times = {k: [] for k in SIDES}
    cpu = {k: [] for k in SIDES}
    for r in range(a.repeats):
        for name in SIDES if r % 2 == 0 else SIDES[::-1]:
            sim, t_run = sims[name]
            sim.run(t_run)
            times[name].append(sim.wall_time_s / sim.n_steps)
            cpu[name].append(sim.cpu_time_s / sim.n_steps)
    rows = {}
    for name in SIDES:
        sim = sims[name][0]
        rows[name] = dict(n_particles=int(sim.particles.n), steps=int(sim.n_steps),
                          wall_s_per_step=float(np.median(times[name])), cpu_s_per_step=float(np.median(cpu[name])),
                          wall_all=times[name], cpu_all=cpu[name])
        print(f"{name:7s} N = {sim.particles.n}, {sim.n_steps} steps: {rows[name]['wall_s_per_step'] * 1e3:.4f} ms "
              f"wall, {rows[name]['cpu_s_per_step'] * 1e3:.4f} ms CPU per step ({a.device}, 1D)")
    base = dict(still="fixed", moving="fixed", search="fixed_plain")
    ratios = {name: dict(wall=rows[name]["wall_s_per_step"] / rows[b]["wall_s_per_step"],
                         cpu=rows[name]["cpu_s_per_step"] / rows[b]["cpu_s_per_step"], over=b)
              for name, b in base.items()}
    for name, r in ratios.items():
        print(f"{name} / {r['over']}: {r['wall']:.3f} wall, {r['cpu']:.3f} CPU")
    if a.out:
        dev = a.device.replace(":", "")
        n = rows["moving"]["n_particles"]
        harness.write_json(Path(a.out) / f"moving_wall_cost_{dev}_{n}.json", dict(args=vars(a), rows=rows, ratios=ratios),
                           harness.header("moving_wall_cost", argv, a.device))
    return 0 if all(math.isfinite(r["wall"]) for r in ratios.values()) else 1


if __name__ == "__main__":
    sys.exit(main())
