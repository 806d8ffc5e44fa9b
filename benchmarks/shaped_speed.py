"""Particle-steps per second of a shaped room against the box of the same N (issue 22 item 6).

At each size, four runs of the one solver with the disc room's method (cubic spline, h = 1.3 dx, gradient
correction, linear rates, Antuono's δ = 0.1), a Gaussian pulse as the initial state:

- ``disc``: the disc room of radius 1 m at ``--ppw`` points per wavelength of its tenth rigid mode
  (scenarios/disc_room.py's filling: the lattice clipped to the disc, its rigid interpolated-ghost wall;
  CSR over fluid and ghosts, the ghosts refreshed by one launch after every drift and kick);
- ``box lattice`` and ``box csr``: the periodic square of the lattice spacing with the nearest square number of
  particles to the disc's N, on the lattice structure (geometric weights from the lattice offsets, no stored rows)
  and on the CSR (stored rows);
- ``box walls csr``: that square closed by four rigid mirror walls (the box room's walls, CSR: walls need it).

Each point: the median of ``--repeats`` runs of ``--steps`` steps, stepping only (set-up and compilation excluded),
particle-steps counted over the fluid particles (the ghosts are the wall's cost), on the CPU per CPU second of the
process (one core's work, which other load inflates much less than the wall time, also recorded); bytes per
particle from the solver (``memory_bytes() / N``).

    python -m benchmarks.shaped_speed --out results/shaped_speed

Writes ``shaped_speed.json`` and ``shaped_speed.png``; ``--replot JSON`` redraws the chart.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from benchmarks import harness

NAME = "shaped_speed"
KINDS = ("disc", "box lattice", "box csr", "box walls csr")


def config_of(dx, structure, device, precision, steps):
    from scenarios import disc_room
    from warp_acoustics.model.config import SolverConfig

    m = disc_room.METHOD_DEFAULTS
    return SolverConfig(dx=dx, h_ratio=m["h_ratio"], cfl=1.0, correction=m["correction"], formulation=m["formulation"],
                        diffusion=m["diffusion"], diffusion_form=m["diffusion_form"], device=device,
                        precision=precision, check_interval=steps, structure=structure, progress=False)


def disc_sim(dx, cfg):
    from warp_acoustics.model import filling, shapes
    from warp_acoustics.model.config import Medium
    from warp_acoustics.model.geometry import Box, ParticleSet
    from warp_acoustics.physics.kernels import get_kernel
    from warp_acoustics.solver.simulation import Simulation

    kern = get_kernel(cfg.kernel)
    h = cfg.h_ratio * dx
    fill = filling.fill(shapes.disc((0.0, 0.0), 1.0), dx, kern.radius(h))
    gw = filling.ghost_wall(fill, "rigid", kern, h, model="mirror")
    ps = ParticleSet(fill.x, fill.volume, Box((-1.0, -1.0), (1.0, 1.0), (False, False)), None, dx)
    return Simulation(ps, Medium(340.0, 1.2), cfg, walls=[gw]), ps, int(gw.x.shape[0])


def box_sim(n_side, dx, cfg, walls):
    from warp_acoustics.model.boundaries import Wall
    from warp_acoustics.model.config import Medium
    from warp_acoustics.model.geometry import box_lattice, cube
    from warp_acoustics.solver.simulation import Simulation

    length = n_side * dx
    box = cube(2, length, periodic=not walls)
    ps = box_lattice(box, dx)
    ws = [Wall("rigid", box.lo[a], "low", a) for a in range(2)] + [Wall("rigid", box.hi[a], "high", a)
                                                                    for a in range(2)] if walls else []
    return Simulation(ps, Medium(340.0, 1.2), cfg, walls=ws), ps


def time_sim(sim, ps, steps, repeats):
    """(median wall s, median CPU s) of ``steps`` steps from a pulse."""
    dt = sim.config.cfl * sim.h / 340.0
    r2 = (ps.x**2).sum(axis=1)
    p0 = np.exp(-r2 / (2 * 0.12**2))
    walls, cpus = [], []
    sim.run(2 * dt, initial=(p0 / 340.0**2, np.zeros_like(ps.x)))  # warm-up: compiles
    for _ in range(repeats):
        sim.run(steps * dt, initial=(p0 / 340.0**2, np.zeros_like(ps.x)))
        walls.append(sim.wall_time_s)
        cpus.append(sim.cpu_time_s)
    return float(np.median(walls)), float(np.median(cpus))


def point(kind, ppw, steps, repeats, device, precision):
    from scenarios import disc_room

    dx = disc_room.disc_dx(1.0, 340.0, "rigid", ppw)
    n_ghosts = 0
    if kind == "disc":
        sim, ps, n_ghosts = disc_sim(dx, config_of(dx, "auto", device, precision, steps))
    else:
        n_disc = point.n_disc[ppw]
        side = int(round(np.sqrt(n_disc)))
        structure = "lattice" if kind == "box lattice" else "csr"
        sim, ps = box_sim(side, dx, config_of(dx, structure, device, precision, steps), kind == "box walls csr")
    wall, cpu = time_sim(sim, ps, steps, repeats)
    if kind == "disc":
        point.n_disc[ppw] = ps.n
    row = dict(kind=kind, ppw=ppw, dx=dx, n=ps.n, n_ghosts=n_ghosts, structure=sim.structure.kind, steps=steps,
               neighbours=float(np.median(sim.neighbour_counts)), median_s=wall, median_cpu_s=cpu,
               particle_steps_per_s=ps.n * steps / wall, particle_steps_per_cpu_s=ps.n * steps / cpu,
               bytes_per_particle=sim.memory_bytes() / ps.n)
    del sim
    return row


point.n_disc = {}


def ratios(rows: list) -> list:
    """Per ppw: the disc's particle-steps per CPU second over each box's (same N within a square number)."""
    out = []
    for ppw in dict.fromkeys(r["ppw"] for r in rows):
        by = {r["kind"]: r for r in rows if r["ppw"] == ppw}
        if "disc" not in by:
            continue
        d = by["disc"]["particle_steps_per_cpu_s"]
        out.append(dict(ppw=ppw, n=by["disc"]["n"], **{f"disc_over_{k.replace(' ', '_')}":
                                                       d / by[k]["particle_steps_per_cpu_s"]
                                                       for k in KINDS[1:] if k in by}))
    return out


def plot(data: dict, path) -> None:
    """(a) particle-steps per CPU second against N for each kind; (b) bytes per particle."""
    plt = harness.pyplot()
    rows = data["rows"]
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.8))
    styles = {"disc": "o-", "box lattice": "s-", "box csr": "^--", "box walls csr": "v:"}
    for kind in KINDS:
        pts = sorted([r for r in rows if r["kind"] == kind], key=lambda r: r["n"])
        if not pts:
            continue
        ax[0].loglog([r["n"] for r in pts], [r["particle_steps_per_cpu_s"] for r in pts], styles[kind], label=kind)
        ax[1].semilogx([r["n"] for r in pts], [r["bytes_per_particle"] for r in pts], styles[kind], label=kind)
    ax[0].set_ylabel("particle-steps per CPU second (one core)")
    ax[1].set_ylabel("device bytes per particle")
    for a in ax:
        a.set_xlabel("N fluid particles")
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=8)
    ax[0].set_title("(a) stepping speed", fontsize=10)
    ax[1].set_title("(b) memory", fontsize=10)
    fig.suptitle(f"Disc room (ghost walls, CSR) against the box of the same N, {data['meta']['device']}, "
                 f"{data['meta']['precision']} (commit {harness.of(data, 'commit')})", fontsize=10)
    fig.tight_layout()
    harness.save_figure(fig, path, dpi=110)


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/shaped_speed", device="cpu", precision="float64",
                        replot="redraw the chart of this JSON into --out and exit", replot_path=True)
    ap.add_argument("--ppw", type=float, nargs="+", default=[20.0, 40.0, 80.0, 160.0],
                    help="the disc's points per wavelength of its tenth mode (sets dx and N)")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    if args.replot:
        data = json.loads(Path(args.replot).read_text())
        plot(data, Path(args.out) / "shaped_speed.png")
        return 0
    harness.quiet_warp()
    harness.check_device(args.device)
    out = harness.output_dir(args.out)
    rows = []
    for ppw in args.ppw:
        for kind in KINDS:
            row = point(kind, ppw, args.steps, args.repeats, args.device, args.precision)
            rows.append(row)
            print(json.dumps(row), flush=True)
    meta = dict(device=args.device, precision=args.precision, method="disc_room's (cubic, h = 1.3 dx, kgc, linear, "
                "antuono 0.1)", counted="fluid particles")
    head = harness.header(NAME, argv, device=args.device, precision=args.precision)
    data = dict(meta=meta, rows=rows, ratios=ratios(rows))
    print(json.dumps(data["ratios"]), flush=True)
    harness.write_json(out / "shaped_speed.json", data, head)
    plot(dict(header=head, **data), out / "shaped_speed.png")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
