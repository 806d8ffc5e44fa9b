"""Rigid walls off the half-spacing position: the fixed mirror wall against the moving wall's machinery at rest (1D).

A Gaussian pulse A exp(-((x - c0 t - x_c)/w)²) runs right along a tube of particles x_j = j dx (x <= L) into a
rigid wall at X = L + (1/2 + f) dx, f = ``--offsets`` (0: the wall half a spacing beyond the last particle,
where a fixed wall's mirror particles 2X - x_j fall on the lattice continued; 0.5: a whole spacing beyond it).
Two walls at the same X: ``fixed``, the mirror wall of model/boundaries.Wall (mirror particles at 2X - x_j, the
state copied from their partners), and ``still``, a model/wall_paths.MovingWall at rest (LineMotion(0): covered
lattice particles holding the fluid's state continued across the wall by the cubic through the nearest nodes
and their images, solver/moving_walls.py). Exact (image principle, tube_reflection.py's): p = f(x, t) +
f(2X - x, t). Measured, relative to A: ``mid_rms``/``mid_max``: at t_mid (the pulse's centre on the wall) over
the 4 w in front of it; ``end_rms``: at t_end (the reflected pulse's centre 5 w in front of the wall) over 10 w
in front of it; ``reflection``: Σ p s / Σ s² at t_end (s the exact reflected pulse; exact 1).

Prints a table; ``--out DIR`` writes wall_offset.json.

    python -m benchmarks.wall_offset --out docs/data/moving_walls
"""

import argparse
import json
import sys
from pathlib import Path

import numpy as np
from dataclasses import replace

from warp_acoustics.model.boundaries import Wall
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.model.wall_paths import LineMotion, MovingWall
from warp_acoustics.solver.simulation import Simulation

C0, RHO0, A = 340.0, 1.0, 1.0
KINDS = ("fixed", "still")
#: the methods: the solver's defaults, and the moving walls' scenes' (scenarios/piston.py)
METHODS = {"default": {}, "piston": dict(h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.0)}


def case(kind: str, f: float, dx: float, width: float, method: str) -> dict:
    """One wall at offset ``f`` (module doc): the errors at t_mid and t_end."""
    length = 20.0 * width
    X = length + (0.5 + f) * dx
    xc = X - 10.0 * width  # the pulse starts 10 w in front of the wall
    config = SolverConfig(dx=dx, progress=False, **METHODS[method])
    # the moving wall's covered particles (its ghosts, one support and more behind it) are lattice particles
    beyond = -1e-9 * dx if kind == "fixed" else (3.0 * config.h_ratio + 4.0) * dx
    parts = box_lattice(Box((-8.0 * width,), (X + beyond,), (False,)), dx)
    wall = Wall("rigid", X, "high") if kind == "fixed" else MovingWall(X, "high", LineMotion(0.0))

    def exact(x, t):
        def g(y):
            return A * np.exp(-(((y - C0 * t - xc) / width) ** 2))
        return g(x) + g(2.0 * X - x), g(2.0 * X - x)

    out = {}
    for label, t in (("mid", 10.0 * width / C0), ("end", 15.0 * width / C0)):
        sim = Simulation(parts, Medium(C0, RHO0), config, walls=[wall])
        x = sim.particles.x[:, 0]
        p0 = A * np.exp(-(((x - xc) / width) ** 2)) * (x < X)
        snap = sim.run(t, initial=(p0 / C0**2, (p0 / (RHO0 * C0))[:, None]))
        fluid = x < X
        x, snap = x[fluid], replace(snap, p=snap.p[fluid])
        pe, refl = exact(x, snap.t)
        if label == "mid":
            sel = x >= X - 4.0 * width
            err = (snap.p - pe)[sel]
            out.update(mid_rms=float(np.sqrt(np.mean(err**2)) / A), mid_max=float(np.max(np.abs(err)) / A))
        else:
            sel = x >= X - 10.0 * width
            err = (snap.p - pe)[sel]
            p, s = snap.p[sel], refl[sel]
            out.update(end_rms=float(np.sqrt(np.mean(err**2)) / A), reflection=float(np.sum(p * s) / np.sum(s * s)))
    return dict(kind=kind, offset=f, wall=X, **out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--offsets", type=float, nargs="+", default=[0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    ap.add_argument("--dx", type=float, default=0.1)
    ap.add_argument("--width", type=float, default=1.0, help="the pulse's width w, m")
    ap.add_argument("--method", choices=tuple(METHODS), default="default")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    rows = []
    print(f"{'kind':6} {'offset':>6} {'mid_rms':>9} {'mid_max':>9} {'end_rms':>9} {'R':>8}")
    for f in a.offsets:
        for kind in KINDS:
            r = case(kind, f, a.dx, a.width, a.method)
            rows.append(r)
            print(f"{kind:6} {f:6.2f} {r['mid_rms']:9.3e} {r['mid_max']:9.3e} {r['end_rms']:9.3e} "
                  f"{r['reflection']:8.5f}")
    if a.out:
        d = Path(a.out)
        d.mkdir(parents=True, exist_ok=True)
        (d / f"wall_offset_{a.method}.json").write_text(json.dumps(dict(
            command="python -m benchmarks.wall_offset " + " ".join(argv if argv is not None else sys.argv[1:]),
            dx=a.dx, width=a.width, method=a.method, rows=rows), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
