"""Stepping cost of several media against one: the per-particle ρ0, c0, Z arrays and the interface forms.

Times SimulationND.run (stepping only: wall_time_s) on a 2D periodic lattice
(lattice and CSR structures) with one medium, and with two media (half the box,
x > 0, a second medium) for each interface form; median of ``--repeats`` runs.
Run it on another checkout (PYTHONPATH) to compare the one-medium path before and
after a change: without ``regions`` support the two-media rows are skipped.
Writes ``media_cost.json`` (rows, command, commit, device) to ``--out``.

    python -m benchmarks.media_cost --out docs/data
"""

from __future__ import annotations

import argparse
import inspect
import subprocess
import sys

import numpy as np


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/media_cost")
    ap.add_argument("--n", type=int, default=200, help="lattice points per axis (N = n^2)")
    ap.add_argument("--t-end", type=float, default=0.02)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--precision", default="float32")
    args = ap.parse_args(argv)
    import warp as wp

    wp.config.log_level = 30
    from warp_acoustics import io
    from warp_acoustics.errors import SimulationDiverged
    from warp_acoustics.geometry import box_lattice, cube
    from warp_acoustics.solver import Medium, SolverConfig
    from warp_acoustics.solver_nd import SimulationND

    has_regions = "regions" in inspect.signature(SimulationND.__init__).parameters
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
            sim = SimulationND(ps, med, cfg, structure=structure, **kw)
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
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    except OSError:
        commit = "unknown"
    meta = dict(command="python -m benchmarks.media_cost " + " ".join(sys.argv[1:] if argv is None else argv),
                commit=commit, device=args.device, precision=args.precision, versions=io.versions(),
                note="CPU timings on a shared 2-core machine under load from other work")
    out = io.prepare_output_dir(args.out)
    io.write_json(out / "media_cost.json", dict(meta, rows=rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
