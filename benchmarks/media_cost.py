"""Stepping cost of several media against one: the per-particle ρ0, c0, Z arrays and the interface forms.

Times Simulation.run (stepping only: wall_time_s) on a 2D periodic lattice
(lattice and CSR structures) with one medium, and with two media (half the box,
x > 0, a second medium) for each interface form; median of ``--repeats`` runs.
Run it on another checkout (PYTHONPATH) to compare the one-medium path before and
after a change: without ``regions`` support the two-media rows are skipped.
Writes ``media_cost.json`` (rows, command, commit, device) to ``--out``.

    python -m benchmarks.media_cost --out docs/data
"""

from __future__ import annotations

import dataclasses
import inspect
import sys

import numpy as np

from benchmarks import harness

NAME = "media_cost"


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/media_cost", device="cpu", precision="float32")
    ap.add_argument("--n", type=int, default=200, help="lattice points per axis (N = n^2)")
    ap.add_argument("--t-end", type=float, default=0.02)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    harness.check_device(args.device)
    out = harness.output_dir(args.out)
    from warp_acoustics.errors import SimulationDiverged
    from warp_acoustics.model.geometry import box_lattice, cube
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.solver.simulation import Simulation

    has_regions = "regions" in inspect.signature(Simulation.__init__).parameters
    forms = ["paper", "colagrossi", "hu_adams", "riemann"] if has_regions else []
    dx = 0.05
    ps = box_lattice(cube(2, args.n * dx, periodic=True), dx)
    r = np.linalg.norm(ps.x, axis=1)
    p0 = np.exp(-(r / 0.5) ** 2)
    med, med2 = Medium(343.0, 1.2), Medium(343.0, 4.8)
    cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=1.0, formulation="linear", precision=args.precision,
                       device=args.device)
    rows = []
    for structure in ("lattice", "csr"):
        for form in [None] + forms:
            kw = {} if form is None else dict(regions=[(med2, lambda x: x[:, 0] > 0.0)], interface_form=form)
            sim = Simulation(ps, med, dataclasses.replace(cfg, structure=structure), **kw)
            c0 = getattr(sim, "c0_i", np.full(ps.n, med.c0))
            init = (p0 / c0**2, np.zeros((ps.n, 2)))
            times = []
            try:
                for _ in range(args.repeats):
                    sim.run(args.t_end, initial=init)
                    times.append(sim.wall_time_s)
            except SimulationDiverged:  # the paper's form at a density jump: nothing to time
                rows.append(dict(structure=structure, media="two", interface_form=form, status="diverged"))
                print(f"{structure:>8}  two {form:>10}  diverged", flush=True)
                continue
            rows.append(dict(structure=structure, media="one" if form is None else "two", interface_form=form,
                             n_particles=ps.n, n_steps=sim.n_steps, wall_time_s_median=float(np.median(times)),
                             wall_time_s_all=times,
                             particle_steps_per_s=ps.n * sim.n_steps / float(np.median(times))))
            print(f"{structure:>8} {rows[-1]['media']:>4} {str(form):>10}  N {ps.n}  steps {sim.n_steps}  "
                  f"median {rows[-1]['wall_time_s_median']:.4f} s  ({rows[-1]['particle_steps_per_s']:.3g} "
                  f"particle-steps/s)", flush=True)
    harness.write_json(out / "media_cost.json", dict(rows=rows),
                       harness.header(NAME, argv, device=args.device, precision=args.precision))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
