"""The band of Simulation (d = 1) with walls' ghosts against the band without: CPU time per step.

A tube of N particles x = (j + 1/2) dx in [0, 1] m (h = 1.3 dx, CFL 1, float64, the paper's
rates), run on the CPU from rest with a small random δρ: ``open`` (no wall), ``high`` (a
release wall at the high end: the ghosts follow the particles, the open band's loop),
``low`` (a rigid wall at the low end: its ghosts are the last indices, the loop that wraps
the rows next to it), ``both``, and for scale ``csr`` (both walls on the CSR). (The table in
docs/performance.md also has a column for the 1D stack's band with its ghosts sorted among the
particles, measured before that stack was deleted.) Each is built and
started once; then blocks of 10 steps alternate over the cases, and each case's time is the
least process CPU time per step over ``--blocks`` blocks (the shared machine's other load
inflates a block, never shortens it).

    python -m benchmarks.band_walls_speed --sizes 1e5 3e5 --blocks 40
"""

from __future__ import annotations

import argparse
import time

import numpy as np

CASES = ("open", "high", "low", "both", "csr")


def build(case: str, n: int):
    from warp_acoustics.model.boundaries import Wall
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.solver.simulation import Simulation

    dx = 1.0 / n
    lo, hi = 0.0, 1.0
    low, high = Wall("rigid", lo, "low"), Wall("release", hi, "high")
    walls = {"open": [], "high": [high], "low": [low], "both": [low, high], "csr": [low, high]}[case]
    cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=1.0, device="cpu", progress=False,
                       structure="csr" if case == "csr" else "band")
    medium = Medium(340.0, 1.0)
    sim = Simulation(box_lattice(Box((lo,), (hi,), (False,)), dx), medium, cfg, walls=walls)
    n_all = sim.n_all
    dt, *_ = sim.schedule(100 * 1.3 * dx / 340.0)
    rng = np.random.default_rng(1)
    sim.start(dt, (1e-6 * rng.standard_normal(sim.particles.n), np.zeros((sim.particles.n, 1))))
    return (lambda: sim.step(dt)), n_all


def main(argv=None) -> int:
    import warp as wp

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=float, nargs="+", default=[1e5, 3e5])
    ap.add_argument("--blocks", type=int, default=40)
    args = ap.parse_args(argv)
    print("| N | " + " | ".join(f"{c} us/step" for c in CASES) + " | low / open | both / open |")
    print("|---|" + "---|" * (len(CASES) + 2))
    for size in args.sizes:
        n = int(size)
        sims = {c: build(c, n) for c in CASES}
        best = {c: np.inf for c in CASES}
        for _ in range(args.blocks):
            for c, (step, _) in sims.items():
                t = time.process_time()
                for _ in range(10):
                    step()
                wp.synchronize_device("cpu")
                best[c] = min(best[c], (time.process_time() - t) / 10)
        cells = " | ".join(f"{1e6 * best[c]:.0f}" for c in CASES)
        print(f"| {n:.0e} | {cells} | {best['low'] / best['open']:.3f} | {best['both'] / best['open']:.3f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
