"""Energy of a pulse between two impedance walls over many crossings: does a form of the wall let it grow?

A Gaussian pulse (p at rest, width 0.1 m) in a channel 1 m long between two impedance walls of Z (units of
ρ0 c0) on x; in 2D the channel is periodic along y (0.6 m), so no edge or corner is involved. 1D runs with the
tube's method (cubic spline, h = 2 dx, CFL 1, linear rates), 2D with the 2D scenes' (h = 1.3 dx, gradient
correction, CFL 1.8); dx = 0.05 m. The discrete energy (solver's ``energy``) divided by its start is recorded at
every check; ``--form characteristic`` puts every wall on the characteristic ghosts
(solver/characteristic_walls.py), ``built`` keeps the forms as built (impedance_walls.CHARACTERISTIC_UP_TO).
A stable wall gives a ratio that never exceeds 1 and falls as the walls absorb. Writes OUT/impedance_stability.json.

    python -m benchmarks.impedance_stability --dim 2 --impedance 0.5 --form characteristic --out results/impedance_stability
"""

import math
import sys

import numpy as np

from benchmarks import harness

NAME = "impedance_stability"


def energies(dim: int, z: float, crossings: float, form: str) -> list:
    from warp_acoustics import Medium, SolverConfig
    from warp_acoustics.errors import SimulationDiverged
    from warp_acoustics.model.boundaries import impedance_wall
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.solver import impedance_walls
    from warp_acoustics.solver.simulation import Simulation

    kept = impedance_walls.CHARACTERISTIC_UP_TO
    if form == "characteristic":
        impedance_walls.CHARACTERISTIC_UP_TO = {1: math.inf, 2: math.inf, 3: math.inf}
    try:
        dx, lx = 0.05, 1.0
        box = Box((0.0,) * dim, (lx,) + (0.6,) * (dim - 1), (False,) + (True,) * (dim - 1))
        walls = [impedance_wall(-0.5 * dx, "low", 0, impedance=z),
                 impedance_wall(lx + 0.5 * dx, "high", 0, impedance=z)]
        cfg = (SolverConfig(dx=dx, formulation="linear", allow_unstable=True) if dim == 1 else
               SolverConfig(dx=dx, structure="csr", h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.8,
                            allow_unstable=True))
        sim = Simulation(box_lattice(box, dx), Medium(340.0, 1.0), cfg, walls=walls)
        x = sim.particles.x
        p0 = np.exp(-np.sum((x - 0.37) ** 2, axis=1) / 0.1**2)
        out = []
        try:
            sim.run(crossings * lx / 340.0, initial=(p0 / 340.0**2, np.zeros((x.shape[0], dim))),
                    on_check=lambda step, n: out.append(sim.energy(sim.dt)[0]))
        except SimulationDiverged:
            out.append(math.inf)
        return [v / sim.initial_energy for v in out]
    finally:
        impedance_walls.CHARACTERISTIC_UP_TO = kept


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/impedance_stability")
    ap.add_argument("--dim", type=int, default=2, choices=(1, 2), help="1 or 2 (default %(default)s)")
    ap.add_argument("--impedance", type=float, default=0.5, help="Z of both walls, units of rho0 c0 (default %(default)s)")
    ap.add_argument("--crossings", type=float, default=10.0, help="run length in crossings of the channel "
                    "(default %(default)s)")
    ap.add_argument("--form", default="characteristic", choices=("characteristic", "built"),
                    help="the walls' form (default %(default)s)")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    e = energies(args.dim, args.impedance, args.crossings, args.form)
    finite = [v for v in e if math.isfinite(v)]
    data = {"dim": args.dim, "impedance": args.impedance, "crossings": args.crossings, "form": args.form,
            "energy_ratio": [v if math.isfinite(v) else "diverged" for v in e],
            "max_after_first_crossing": max(finite[len(finite) // 10:], default=None),
            "diverged": not math.isfinite(e[-1])}
    out = harness.output_dir(args.out)
    harness.write_json(out / "impedance_stability.json", data, harness.header(NAME, argv, precision="float64"))
    print(f"energy / start at the checks: {', '.join(f'{v:.2f}' for v in finite)}"
          + (" then diverged" if data["diverged"] else ""))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
