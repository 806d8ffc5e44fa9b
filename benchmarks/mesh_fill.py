"""Filling a 3D room read from an STL file against stepping it: wall-clock seconds on this machine.

The room: an icosphere of radius 1 m (``--subdivisions`` 5: 20480 faces) written as a binary STL,
read back (meshes.mesh), filled at the dx that gives about ``--particles`` fluid particles
(filling.fill: the lattice split by the mesh's signed distance, the wall ghosts and their mirrors),
and closed by a rigid wall of interpolated ghosts (filling.ghost_wall: the first-order MLS weights).
Then the room (scenes/modal.shaped_room_scene, the shaped rooms' method, float64 on the CPU, a pulse
at rest) is stepped ``--steps`` steps by the Warp solver (field_scene.run_field_scene; its setup and
stepping times from metrics['timing']). Written: results/mesh_fill/metrics.json.

    python -m benchmarks.mesh_fill --particles 1e6 --steps 100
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
    ap.add_argument("--steps", type=int, default=100, help="steps timed (default %(default)s; 0: no stepping)")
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
    t0 = time.perf_counter()
    dom = meshes.mesh(stl)
    row["read_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    fill = filling.fill(dom, dx, kern.radius(h))
    row["fill_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    gw = filling.ghost_wall(fill, "rigid", kern, h)
    row["ghost_weights_s"] = time.perf_counter() - t0
    row.update(n_fluid=int(fill.x.shape[0]), n_ghosts=int(gw.x.shape[0]))
    print(json.dumps(row), flush=True)
    if args.steps > 0:
        cfg = SolverConfig(dx=dx, device="cpu", precision="float64", progress=False, **modal.METHOD_DEFAULTS)
        dt = cfg.cfl * h / 340.0
        t0 = time.perf_counter()
        sc = modal.shaped_room_scene("mesh_fill", dom, "rigid", Medium(340.0, 1.2), args.steps * dt * (1 - 1e-9),
                                     cfg, pulses=[((0.1, 0.2, 0.15), 0.2, 1.0)], probes=np.zeros((0, 3)))
        row["scene_s"] = time.perf_counter() - t0            # the fill and the weights again, as a run makes them
        res = field_scene.run_field_scene(sc, cfg)
        row.update(n_steps=int(res.metrics["n_steps"]), timing=res.metrics["timing"])
        row["stepping_per_step_s"] = res.metrics["timing"]["stepping_s"] / max(1, res.metrics["n_steps"])
    (out / "metrics.json").write_text(json.dumps(row, indent=1))
    print(json.dumps(row), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
