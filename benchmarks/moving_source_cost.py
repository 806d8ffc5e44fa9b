"""The cost of a moving point source against the same source fixed: seconds per step, same scene, same machine.

The scene: scenarios/moving_source.py's (a harmonic monopole in an open box closed by the PML, the scene's
method), built once per side: ``fixed`` the source at its start (no path), ``moving`` on its line at Mach
``--mach``. Each side runs ``--steps`` steps after a warm-up run (compilation, a graph's capture on CUDA); the
repeats alternate fixed, moving, moving, fixed, ... so that a drift of the machine's speed falls on both alike.
A repeat's time is the solver's ``wall_time_s`` over its steps (stepping and one guard check) and its
``cpu_time_s`` (one core's work on the CPU). Prints one line per side (median over ``--repeats``) and the
ratio moving / fixed; ``--out``: writes moving_source_cost_<device>.json.

    python -m benchmarks.moving_source_cost --dim 2 --ppw 20 --steps 100 --repeats 5
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from scenarios import moving_source
from warp_acoustics.model import domain
from warp_acoustics.model.config import SolverConfig


def build(dim: int, mach: float, ppw: float, device: str, moving: bool):
    """(Simulation, scene) of the scene, its source moving or not (a coarse ``ppw`` allowed: only the cost is
    measured)."""
    method = moving_source.method_defaults_of(dict(dim=dim, mach=mach, ppw=ppw))
    config = SolverConfig(device=device, progress=False, check_interval=10**9, allow_under_resolved=True, **method)
    sc = moving_source.scene(config, dim=dim, mach=mach, ppw=ppw)
    if not moving:
        sc = replace(sc, sources=[replace(sc.sources[0], path=None)])
    return domain.build(sc, config), sc


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dim", type=int, default=2, choices=(2, 3))
    ap.add_argument("--mach", type=float, default=0.3)
    ap.add_argument("--ppw", type=float, default=20.0)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    sims = {}
    for name in ("fixed", "moving"):
        sim, sc = build(a.dim, a.mach, a.ppw, a.device, name == "moving")
        dt = sim.time_step(sc.t_end)[0]
        t_run = dt * a.steps  # the path stays inside the box over the first steps
        sim.run(t_run)  # warm-up
        sims[name] = (sim, t_run)
    times = {"fixed": [], "moving": []}
    cpu = {"fixed": [], "moving": []}
    order = ["fixed", "moving", "moving", "fixed"]
    for r in range(a.repeats):
        for name in order if r % 2 == 0 else order[::-1]:
            sim, t_run = sims[name]
            sim.run(t_run)
            times[name].append(sim.wall_time_s / sim.n_steps)
            cpu[name].append(sim.cpu_time_s / sim.n_steps)
    rows = {}
    for name in ("fixed", "moving"):
        sim = sims[name][0]
        rows[name] = dict(n_particles=int(sim.particles.n), steps=int(sim.n_steps),
                          wall_s_per_step=float(np.median(times[name])), cpu_s_per_step=float(np.median(cpu[name])),
                          wall_all=times[name], cpu_all=cpu[name])
        print(f"{name:7s} N = {sim.particles.n}, {sim.n_steps} steps: {rows[name]['wall_s_per_step'] * 1e3:.3f} ms "
              f"wall, {rows[name]['cpu_s_per_step'] * 1e3:.3f} ms CPU per step ({a.device}, {a.dim}D)")
    ratio = rows["moving"]["wall_s_per_step"] / rows["fixed"]["wall_s_per_step"]
    ratio_cpu = rows["moving"]["cpu_s_per_step"] / rows["fixed"]["cpu_s_per_step"]
    print(f"moving / fixed: {ratio:.3f} wall, {ratio_cpu:.3f} CPU")
    if a.out:
        out = Path(a.out)
        out.mkdir(parents=True, exist_ok=True)
        dev = a.device.replace(":", "")
        (out / f"moving_source_cost_{dev}.json").write_text(json.dumps(dict(
            args=vars(a), rows=rows, ratio_wall=ratio, ratio_cpu=ratio_cpu), indent=1))
    return 0 if math.isfinite(ratio) else 1


if __name__ == "__main__":
    sys.exit(main())
