"""Filling a 3D room read from an STL file against stepping it: wall-clock seconds on this machine.

The room: an icosphere of radius 1 m (``--subdivisions`` 5: 20480 faces) written as a binary STL,
read back (meshes.mesh), filled at the dx that gives about ``--particles`` fluid particles
(filling.fill: the lattice split by the mesh's signed distance, the wall ghosts and their mirrors),
and closed by a rigid wall of interpolated ghosts (filling.ghost_wall: the first-order MLS weights).
Then the same mesh filled for ``--step-particles`` fluid particles (a room that fits this machine's
memory: the solver's memory check counts the bounding box's lattice) is stepped ``--steps`` steps by
the Warp solver (scenes/modal.shaped_room_scene, the shaped rooms' method, float64 on the CPU, a pulse
at rest; field_scene.run_field_scene), and its CPU seconds per particle-step (fluid and ghosts)
scaled to the big room's particles give the CPU time of ``--steps`` steps there. Each phase is timed
in wall-clock and in process CPU seconds (time.process_time: what a loaded, shared machine inflates
least). Written: results/mesh_fill/metrics.json.

    python -m benchmarks.mesh_fill --particles 1e6 --step-particles 1e5 --steps 20
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=float, default=1e6, help="fluid particles wanted (default %(default)s)")
    ap.add_argument("--steps", type=int, default=20, help="steps timed (default %(default)s; 0: no stepping)")
    ap.add_argument("--step-particles", type=float, default=1e5, help="fluid particles of the stepped room "
                    "(default %(default)s)")
    ap.add_argument("--subdivisions", type=int, default=5, help="icosphere subdivisions (default %(default)s)")
    ap.add_argument("--out", default="results/mesh_fill", help="output folder (default %(default)s)")
    args = ap.parse_args(argv)

    import numpy as np
    import trimesh

    from warp_acoustics.model import filling, meshes
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.physics.kernels import get_kernel
    from warp_acoustics.scenes import field_scene, modal

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ico = trimesh.creation.icosphere(subdivisions=args.subdivisions, radius=1.0)
    stl = out / "ball.stl"
    stl.write_bytes(trimesh.exchange.stl.export_stl(ico))
    dx = (ico.volume / args.particles) ** (1.0 / 3.0)
    kern = get_kernel("cubic")
    h = 1.3 * dx
    row = dict(faces=int(len(ico.faces)), dx=dx)

    def timed(name, fn):
        w, c = time.perf_counter(), time.process_time()
        value = fn()
        row[name + "_s"], row[name + "_cpu_s"] = time.perf_counter() - w, time.process_time() - c
        return value

    dom = timed("read", lambda: meshes.mesh(stl))
    fill = timed("fill", lambda: filling.fill(dom, dx, kern.radius(h)))
    gw = timed("ghost_weights", lambda: filling.ghost_wall(fill, "rigid", kern, h))
    row.update(n_fluid=int(fill.x.shape[0]), n_ghosts=int(gw.x.shape[0]))
    print(json.dumps(row), flush=True)
    if args.steps > 0:
        sdx = (ico.volume / args.step_particles) ** (1.0 / 3.0)
        cfg = SolverConfig(dx=sdx, device="cpu", precision="float64", progress=False, **modal.METHOD_DEFAULTS)
        dt = cfg.cfl * 1.3 * sdx / 340.0
        sc = modal.shaped_room_scene("mesh_fill", dom, "rigid", Medium(340.0, 1.2), args.steps * dt * (1 - 1e-9),
                                     cfg, pulses=[((0.1, 0.2, 0.15), 0.2, 1.0)], probes=np.zeros((0, 3)))
        c0 = time.process_time()
        res = timed("run", lambda: field_scene.run_field_scene(sc, cfg))
        n_steps = int(res.metrics["n_steps"])
        n_step = sc.params["n_fluid"] + sc.params["n_ghosts"]
        cpu_total = time.process_time() - c0
        # the stepping's share of the run's CPU time: its wall-clock share of the run (metrics' timing)
        share = res.metrics["timing"]["stepping_s"] / max(1e-12, row["run_s"])
        cpu_per = cpu_total * share / (n_steps * n_step)
        row.update(step_dx=sdx, step_n_fluid=sc.params["n_fluid"], step_n_ghosts=sc.params["n_ghosts"], n_steps=n_steps,
                   timing=res.metrics["timing"], cpu_s_per_particle_step=cpu_per,
                   steps_cpu_s_at_fill_size=cpu_per * args.steps * (row["n_fluid"] + row["n_ghosts"]),
                   hundred_steps_cpu_s_at_fill_size=cpu_per * 100 * (row["n_fluid"] + row["n_ghosts"]))
    (out / "metrics.json").write_text(json.dumps(row, indent=1))
    print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
