"""Particle-steps per second of the 2D and 3D solver against N: lattice and CSR structures, and NumPy.

Each point: a periodic square/cubic lattice (cubic spline, h = 1.3 dx: 20
neighbours in 2D, 80 in 3D), the correction and linear rates on, a Gaussian
pulse as the initial state; the median of ``--repeats`` runs of ``--steps``
steps, stepping only (set-up and compilation excluded), with bytes per particle
from the solver. On the CPU device the process's CPU time over the same span is
recorded too (``particle_steps_per_cpu_s``): one core's work, which other load
on a shared machine inflates much less than the wall time. The NumPy reference is the same scheme on the same CSR pairs
(precomputed once) with np.bincount sums, timed in the same run.

    python -m benchmarks.performance_nd --out docs/data [--device cuda:0 --precision float32]

Writes ``performance_nd_<device>.json`` and ``performance_nd_<device>.png``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from benchmarks import harness

NAME = "performance_nd"


def numpy_steps(offsets, nbr, w, volume, rho0, c0, dt, steps, dim):
    """(wall, CPU) seconds for ``steps`` leapfrog steps of the linear scheme on precomputed pairs (float64).

    NumPy's bincount and einsum run on one thread, so its CPU seconds compare with one core's."""
    n = offsets.shape[0] - 1
    rows = np.repeat(np.arange(n), np.diff(offsets))
    rng = np.random.default_rng(0)
    drho = 1e-6 * rng.standard_normal(n)
    u = np.zeros((n, dim))
    t0, c0_ = time.perf_counter(), time.process_time()
    for _ in range(steps):
        rate = np.bincount(rows, weights=np.einsum("kd,kd->k", u[rows] - u[nbr], w), minlength=n)
        drho = drho + dt * rate
        pr = c0**2 * drho / rho0**2
        s = pr[rows] + pr[nbr]
        acc = -np.stack([np.bincount(rows, weights=s * w[:, a], minlength=n) for a in range(dim)], axis=1)
        u = u + dt * acc
    return time.perf_counter() - t0, time.process_time() - c0_


def _copy_kernel():
    import warp as wp

    @wp.kernel
    def copy(src: wp.array(dtype=Any), dst: wp.array(dtype=Any)):
        i = wp.tid()
        dst[i] = src[i]

    return copy


def copy_bandwidth(device: str, n: int, scalar, repeats: int = 5) -> float:
    """Bytes per second of a plain copy kernel (read + write) over ``n`` values: the roofline."""
    import warp as wp

    copy = _copy_kernel()
    a = wp.zeros(n, dtype=scalar, device=device)
    b = wp.zeros(n, dtype=scalar, device=device)
    wp.launch(copy, n, inputs=[a], outputs=[b], device=device)
    wp.synchronize_device(device)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        wp.launch(copy, n, inputs=[a], outputs=[b], device=device)
        wp.synchronize_device(device)
        times.append(time.perf_counter() - t0)
    return 2.0 * n * wp.types.type_size_in_bytes(scalar) / float(np.median(times))


def bytes_per_particle_step(dim: int, size: int, linear: bool) -> int:
    """Bytes a leapfrog step must move per particle if every neighbour read hits the cache.

    drift: reads δρ, u (and 1/ρ unless linear), writes δρ, 1/ρ, p/ρ^2; kick: reads p/ρ^2, u, writes u, du/dt.
    """
    drift = size * (1 + dim + (0 if linear else 1) + 3)
    kick = size * (1 + dim + 2 * dim)
    return drift + kick


def plot(data: dict, path) -> None:
    """Throughput against N (per CPU second on the CPU device, per wall second on a GPU) with the rooflines."""
    plt = harness.pyplot()
    meta, rows = data["meta"], data["rows"]
    cpu = meta["device"] == "cpu"
    key, np_key = (("particle_steps_per_cpu_s", "numpy_particle_steps_per_cpu_s") if cpu else
                   ("particle_steps_per_s", "numpy_particle_steps_per_s"))
    roofline = {int(d): v for d, v in meta["roofline_particle_steps_per_s"].items()}  # str keys once read from JSON
    moved = {int(d): v for d, v in meta["bytes_per_particle_step"].items()}
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for dim, mk in ((2, "o"), (3, "s")):
        for structure, ls in (("lattice", "-"), ("csr", "--")):
            pts = [r for r in rows if r["dim"] == dim and r.get("structure") == structure and key in r]
            if pts:
                ax.loglog([r["n"] for r in pts], [r[key] for r in pts], ls, marker=mk, label=f"{dim}D {structure}")
        pts = [r for r in rows if r["dim"] == dim and np_key in r]
        if pts:
            ax.loglog([r["n"] for r in pts], [r[np_key] for r in pts], ":", marker=mk, color="grey",
                      label=f"{dim}D NumPy reference")
    for dim, color in ((2, "tab:blue"), (3, "tab:orange")):
        ax.axhline(roofline[dim], color=color, lw=1, ls="-.", alpha=0.6,
                   label=f"{dim}D roofline: copy bandwidth / {moved[dim]} B")
    ax.set_xlabel("N particles")
    ax.set_ylabel("particle-steps per CPU second (one core)" if cpu else "particle-steps per second")
    ax.set_title(f"{meta['device_name']}, {meta['precision']}, commit {harness.of(data, 'commit')}")
    ax.legend(fontsize=8)
    fig.tight_layout()
    harness.save_figure(fig, path, dpi=110)


def main(argv=None) -> int:
    from warp_acoustics.model.geometry import box_lattice, cube
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.solver.simulation import Simulation

    ap = harness.parser(NAME, __doc__, out="results/performance_nd", device="cpu", precision="float64",
                        replot="redraw the chart of this JSON and exit", replot_path=True)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--sizes-2d", default="100,316,1000", help="lattice points per axis in 2D")
    ap.add_argument("--sizes-3d", default="22,46,100", help="lattice points per axis in 3D")
    ap.add_argument("--numpy-max", type=float, default=2e5, help="largest N timed with NumPy")
    args = ap.parse_args(argv)
    if args.replot:
        plot(json.loads(Path(args.replot).read_text()), Path(args.replot).with_suffix(".png"))
        return 0
    wp = harness.quiet_warp()
    harness.check_device(args.device)
    out = harness.output_dir(args.out)
    rows = []
    for dim, sizes in ((2, args.sizes_2d), (3, args.sizes_3d)):
        for m in (int(v) for v in sizes.split(",")):
            dx = 0.1
            ps = box_lattice(cube(dim, m * dx), dx)
            r2 = (ps.x**2).sum(axis=1)
            p0 = np.exp(-r2 / (2 * (0.1 * m * dx) ** 2))
            for structure in ("lattice", "csr"):
                cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=1.0, correction="kgc", formulation="linear",
                                   device=args.device, precision=args.precision, check_interval=args.steps,
                                   structure=structure)
                try:
                    sim = Simulation(ps, Medium(340.0, 1.0), cfg)
                except Exception as e:  # noqa: BLE001 (a size that does not fit is recorded, not fatal)
                    rows.append(dict(dim=dim, n=ps.n, structure=structure, error=str(e)))
                    continue
                dt = cfg.cfl * sim.h / 340.0
                times, cpu = [], []
                for _ in range(args.repeats):
                    sim.run(args.steps * dt, initial=(p0 / 340.0**2, np.zeros((ps.n, dim))))
                    times.append(sim.wall_time_s)
                    cpu.append(sim.cpu_time_s)
                med = float(np.median(times))
                row = dict(dim=dim, n=ps.n, structure=structure, neighbours=float(np.median(sim.neighbour_counts)),
                           steps=args.steps, median_s=med, particle_steps_per_s=ps.n * args.steps / med,
                           median_cpu_s=float(np.median(cpu)), bytes_per_particle=sim.memory_bytes() / ps.n)
                if not wp.get_device(args.device).is_cuda:
                    row["particle_steps_per_cpu_s"] = ps.n * args.steps / row["median_cpu_s"]
                if structure == "csr" and ps.n <= args.numpy_max:
                    o, nb, w = sim.structure.host_lists()
                    tn = [numpy_steps(o, nb, w, ps.volume, 1.0, 340.0, dt, args.steps, dim) for _ in range(args.repeats)]
                    row["numpy_particle_steps_per_s"] = ps.n * args.steps / float(np.median([t for t, _ in tn]))
                    row["numpy_particle_steps_per_cpu_s"] = ps.n * args.steps / float(np.median([c for _, c in tn]))
                rows.append(row)
                print(json.dumps(row), flush=True)
                del sim
    device = str(wp.get_device(args.device))
    name = wp.get_device(args.device).name
    scalar = {"float32": wp.float32, "float64": wp.float64}[args.precision]
    bandwidth = copy_bandwidth(args.device, int(1e7 if wp.get_device(args.device).is_cuda else 4e6), scalar)
    size = wp.types.type_size_in_bytes(scalar)
    roofline = {d: bandwidth / bytes_per_particle_step(d, size, True) for d in (2, 3)}
    meta = dict(device=device, device_name=name, precision=args.precision, kernel="cubic", h_ratio=1.3, correction="kgc", formulation="linear",
                copy_bandwidth_bytes_per_s=bandwidth,
                bytes_per_particle_step={d: bytes_per_particle_step(d, size, True) for d in (2, 3)},
                roofline_particle_steps_per_s=roofline)
    tag = device.replace(":", "")
    head = harness.header(NAME, argv, device=args.device, precision=args.precision)
    harness.write_json(out / f"performance_nd_{tag}.json", dict(meta=meta, rows=rows), head)
    plot(dict(header=head, meta=meta, rows=rows), out / f"performance_nd_{tag}.png")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
