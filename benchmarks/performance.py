"""Throughput of the solver paths against N: fast band path, per-step hash grid, all-pair, NumPy.

The 1D one-way scene (paper defaults) at shrinking dx, so that N spans
``--n`` (default 1e3 ... 1e7), on the one solver at d = 1 (Simulation on
geometry.tube, the scene's driven zone). For each method and N: the median over
``--repeats`` of the stepping wall time of ``steps`` steps (compilation, graph
capture and neighbour set-up excluded and reported separately), from which
particle-steps per second = N * steps / time and time per step. Methods:

* ``fast``      — neighbours searched once through wp.HashGrid into the band of
                  pair weights (structure ``band``: the 1D fast path); graph-captured steps;
* ``hashgrid``  — the search structure (``update="every_step"``): wp.HashGrid queried
                  and ∂W/∂x evaluated in every rate call;
* ``allpairs``  — the same with the paper's all-pair search, O(N^2);
* ``numpy``     — the plain-NumPy reference of the same scheme (CPU, float64).

A method stops at the first N whose predicted run would exceed ``--max-seconds``.
Writes ``performance_<device>.json`` and two charts (throughput vs N, time per
step vs N with the fitted growth exponent) into ``--out``.

    python -m benchmarks.performance --out results/performance
    python -m benchmarks.performance --device cuda --out results/performance_gpu
"""

from __future__ import annotations

import json
import math
import resource
import sys
import time

import numpy as np

from benchmarks import harness
from scenarios import one_way
from warp_acoustics.model.geometry import tube
from warp_acoustics.model.config import SolverConfig
from warp_acoustics.solver.simulation import Simulation

NAME = "performance"

METHODS = {
    "fast": dict(search="hashgrid", update="once", structure="band"),
    "hashgrid": dict(search="hashgrid", update="every_step"),
    "allpairs": dict(search="allpairs", update="every_step"),
    "numpy": None,
}


def _scene_particles(n_target: int):
    sc = one_way.scene()
    dx = (sc.x_max - sc.x_min) / (n_target - 1)
    return sc, dx, tube(sc.x_min, sc.x_max, dx)


def measure(method: str, n_target: int, precision: str, device: str, repeats: int, target_s: float,
            steps_hint=None) -> dict:
    """Time one method at one N; returns a row of the benchmark table."""
    sc, dx, particles = _scene_particles(n_target)
    cfg_kw = dict(dx=dx, precision=precision, device=device)
    row = dict(method=method, n=particles.n, dx=dx, precision=precision, device=device, dim=1)
    t0 = time.perf_counter()
    if method == "numpy":
        from warp_acoustics.solver.reference import Scheme

        cfg = SolverConfig(**cfg_kw)
        scheme = Scheme(particles.x, particles.volume, sc.medium.rho0, sc.medium.c0, cfg.kernel, cfg.h_ratio * dx,
                        zones=sc.zones)
        row["setup_s"] = time.perf_counter() - t0
        row["neighbours_per_particle"] = float(np.median(np.bincount(scheme.i, minlength=particles.n)[~scheme.driven]))
        row["precision"] = "float64"
        dt = cfg.cfl * cfg.h_ratio * dx / sc.medium.c0

        def run_steps(k):
            t = time.perf_counter()
            scheme.run(dt, k)
            return time.perf_counter() - t

        row["compile_s"] = 0.0
        row["bytes_per_particle"] = None
    else:
        cfg = SolverConfig(**cfg_kw, **METHODS[method], check_interval=0)
        sim = Simulation(particles, sc.medium, cfg, zones=sc.zones)
        row["structure"] = sim.structure.kind
        row["setup_s"] = sim.neighbour_time_s
        row["neighbours_per_particle"] = float(np.median(sim.neighbour_counts[sim.zone_of < 0]))
        row["bytes_per_particle"] = sim.memory_bytes() / particles.n
        dt_cfl = cfg.cfl * sim.h / sc.medium.c0

        def run_steps(k):
            sim.config.check_interval = k  # one guard check at the end: time the steps
            sim.run(k * dt_cfl)
            return sim.wall_time_s

        run_steps(2)
        row["compile_s"] = sim.compile_time_s + sim.load_time_s
    # pick the number of steps so that one repeat lasts about target_s
    probe = steps_hint or 4
    t_probe = run_steps(probe)
    steps = int(min(20000, max(4, math.ceil(target_s / max(t_probe / probe, 1e-9)))))
    steps += steps % 2
    times = [run_steps(steps) for _ in range(repeats)]
    t = float(np.median(times))
    row.update(steps=steps, repeats=repeats, wall_s_median=t, time_per_step_s=t / steps,
               particle_steps_per_s=particles.n * steps / t, steps_per_s=steps / t,
               wall_s_all=times, peak_rss_mb=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0)
    return row


def growth_exponent(rows, method: str, n_min: float = 1e4):
    """Slope of log(time per step) against log N over N >= n_min (None if < 2 points)."""
    pts = [(r["n"], r["time_per_step_s"]) for r in rows if r["method"] == method and r["n"] >= n_min]
    if len(pts) < 2:
        return None
    n, t = np.array(pts).T
    return float(np.polyfit(np.log(n), np.log(t), 1)[0])


def charts(rows, out, device: str) -> None:
    plt = harness.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for method in METHODS:
        for prec, style in (("float32", "--"), ("float64", "-")):
            rs = sorted((r for r in rows if r["method"] == method and r["precision"] == prec), key=lambda r: r["n"])
            if not rs:
                continue
            n = [r["n"] for r in rs]
            label = f"{method} ({prec})"
            axes[0].loglog(n, [r["particle_steps_per_s"] for r in rs], style, marker="o", ms=4, label=label)
            slope = growth_exponent(rs, method)
            axes[1].loglog(n, [r["time_per_step_s"] for r in rs], style, marker="o", ms=4,
                           label=label + (f", t ~ N^{slope:.2f}" if slope is not None else ""))
    axes[0].set_ylabel("particle-steps per second")
    axes[1].set_ylabel("wall time per step (s)")
    for ax in axes:
        ax.set_xlabel("N particles (1D one-way scene)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.suptitle(f"warp-acoustics throughput on {device}: median of repeats, stepping only", fontsize=10)
    fig.tight_layout()
    harness.save_figure(fig, out / f"performance_{device.replace(':', '')}.png")


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/performance", device="cpu", precision=["float32", "float64"])
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=list(METHODS))
    ap.add_argument("--n", nargs="+", type=float, default=[1e3, 3e3, 1e4, 3e4, 1e5, 3e5, 1e6, 3e6, 1e7])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--target-seconds", type=float, default=0.3, help="wall time of one repeat")
    ap.add_argument("--max-seconds", type=float, default=60.0, help="skip larger N of a method beyond this")
    args = ap.parse_args(argv)
    harness.check_device(args.device)
    out = harness.output_dir(args.out)
    rows = []
    print(f"{'method':>9} {'prec':>7} {'N':>9} {'nbrs':>5} {'steps':>6} {'s/step':>10} {'p-steps/s':>10} "
          f"{'B/part':>7} {'setup s':>8} {'compile s':>9}", flush=True)
    for method in args.methods:
        for prec in (["float64"] if method == "numpy" else args.precision):
            if method == "numpy" and args.device != "cpu":
                continue
            per_particle_step, last_n = None, None
            for n in sorted(int(v) for v in args.n):
                if per_particle_step is not None:
                    growth = (n / last_n) ** (2 if method == "allpairs" else 1)
                    predicted = per_particle_step * last_n * growth * 4 * (args.repeats + 2)
                    if predicted > args.max_seconds * 20:
                        print(f"{method:>9} {prec:>7} {n:>9} skipped: predicted beyond --max-seconds", flush=True)
                        break
                r = measure(method, n, prec, args.device, args.repeats, args.target_seconds)
                rows.append(r)
                per_particle_step, last_n = r["time_per_step_s"] / r["n"], r["n"]
                bpp = f"{r['bytes_per_particle']:.0f}" if r["bytes_per_particle"] else "-"
                print(f"{method:>9} {prec:>7} {r['n']:>9} {r['neighbours_per_particle'] or '-':>5} {r['steps']:>6} "
                      f"{r['time_per_step_s']:10.3e} {r['particle_steps_per_s']:10.3e} {bpp:>7} "
                      f"{r['setup_s']:8.3f} {r['compile_s']:9.2f}", flush=True)
                if r["wall_s_median"] * r["repeats"] > args.max_seconds:
                    print(f"{method:>9} {prec:>7}: stopping, one point took {r['wall_s_median']:.1f} s", flush=True)
                    break
    summary = {f"{m} {p}": growth_exponent([r for r in rows if r["precision"] == p], m)
               for m in args.methods for p in args.precision}
    head = harness.header(NAME, argv, device=args.device, precision=args.precision)
    harness.write_json(out / f"performance_{args.device.replace(':', '')}.json",
                       {"device": head["device"], "rows": rows, "growth_exponent_n_ge_1e4": summary}, head)
    charts(rows, out, args.device)
    print("growth exponents (time per step ~ N^a, N >= 1e4):", json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
