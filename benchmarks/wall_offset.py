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
import sys
from pathlib import Path

from benchmarks import harness
from warp_acoustics.analysis.wall_offset import KINDS, METHODS, case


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
        harness.write_json(Path(a.out) / f"wall_offset_{a.method}.json",
                           dict(dx=a.dx, width=a.width, method=a.method, rows=rows), harness.header("wall_offset", argv))
    return 0


if __name__ == "__main__":
    sys.exit(main())
