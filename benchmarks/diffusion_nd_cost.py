"""What the density diffusion costs in the 2D solver: stepping time without, with Molteni's and with Antuono's form.

A periodic 2D lattice (the lattice structure) or the same set jittered by 0.05 dx (CSR),
cubic spline h = 1.3 dx, linearised rates, CFL 1, a Gaussian pulse; each configuration
is run ``--repeat`` times (interleaved) and the least stepping wall time is kept. Prints
a table; nothing is written. Without diffusion the step's kernels are those of a build
without the diffusion (physics/diffusion.py adds its launches only when delta > 0).

    python -m benchmarks.diffusion_nd_cost [--n 160] [--steps 300] [--repeat 3] [--device cpu]
"""

from __future__ import annotations

import sys

import numpy as np

from benchmarks import harness

NAME = "diffusion_nd_cost"
VARIANTS = (("none", 0.0), ("molteni", 0.02), ("antuono", 0.02))


def _simulation(structure, n, delta, form, device):
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.solver.simulation import Simulation

    dx = 0.01
    ps = box_lattice(Box((0.0, 0.0), (n * dx, n * dx), (True, True)), dx,
                     jitter=0.0 if structure == "lattice" else 0.05, seed=1)
    extra = {"diffusion": delta, "diffusion_form": form} if delta > 0 else {}
    cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=1.0, formulation="linear", check_interval=100, device=device,
                       structure=structure, **extra)
    sim = Simulation(ps, Medium(340.0, 1.2), cfg)
    centre = 0.5 * n * dx
    drho0 = 1e-3 * np.exp(-((ps.x - centre) ** 2).sum(axis=1) / (10 * dx) ** 2)
    return sim, (drho0, np.zeros((ps.n, 2))), dx


def run(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, device="cpu")
    ap.add_argument("--n", type=int, default=160, help="particles per axis (default %(default)s)")
    ap.add_argument("--steps", type=int, default=300, help="steps per run (default %(default)s)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per configuration (default %(default)s)")
    args = ap.parse_args(argv)
    print(f"| structure | diffusion | N | steps | stepping s (least of {args.repeat}) | over none |")
    print("|---|---|---|---|---|---|")
    for structure in ("lattice", "csr"):
        sims = {name: _simulation(structure, args.n, delta, name, args.device) for name, delta in VARIANTS}
        best = {name: np.inf for name in sims}
        for _ in range(args.repeat):
            for name, (sim, initial, dx) in sims.items():
                sim.run(args.steps * 1.3 * dx / 340.0, initial=initial)
                best[name] = min(best[name], sim.wall_time_s)
        for name, _ in VARIANTS:
            sim = sims[name][0]
            print(f"| {structure} | {name} | {sim.particles.n} | {sim.n_steps} | {best[name]:.3f} | "
                  f"{best[name] / best['none']:.2f} |")
    return 0


def main(argv=None) -> int:
    return harness.main(run, argv)


if __name__ == "__main__":
    sys.exit(main())
