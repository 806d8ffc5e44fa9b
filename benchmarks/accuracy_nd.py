"""Accuracy against cost for the 2D periodic pulse: SPH configurations and finite differences (Devito).

Each SPH point is ``scenarios.periodic_pulse`` in 2D (box 10 m, sigma 0.5 m,
t = 0.01 s) with one method configuration; its error is the rms of p - p_exact
over the disc r < 4 m (relative to the amplitude) and its cost the median
stepping CPU time of ``--repeats`` runs on one core (``TIME``). The finite-difference
points solve p_tt = c0^2 lap p with Devito (space orders 2 and 4, second order
in time, CFL 0.7 / sqrt(2)) on the same box with zero boundary values, timed
the same way (operator apply, compilation excluded); inside r < 4 m neither the
periodic images of the exact solution nor the boundary reach by t = 0.01 s, so
both methods are compared with the same exact field there. Devito is optional
(``pip install devito``); without it only the SPH points are measured.

    python -m benchmarks.accuracy_nd --out docs/data --figures docs/figures

Writes ``accuracy_nd.json`` (every point, the Pareto front, command, commit,
machine) and ``accuracy_nd.png`` (error against stepping time).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks import harness

NAME = "accuracy_nd"
BOX, SIGMA, C0, T_END, R_MAX = 10.0, 0.5, 340.0, 0.01, 4.0

SPH_FAMILIES = {
    # label: SolverConfig fields (dx and cfl swept)
    "cubic h=1.3dx, paper": dict(kernel="cubic", h_ratio=1.3, correction="none", formulation="paper"),
    "cubic h=2dx, paper": dict(kernel="cubic", h_ratio=2.0, correction="none", formulation="paper"),
    "cubic h=1.3dx, KGC+linear": dict(kernel="cubic", h_ratio=1.3, correction="kgc", formulation="linear"),
    "cubic h=1.5dx, KGC+linear": dict(kernel="cubic", h_ratio=1.5, correction="kgc", formulation="linear"),
    "wendland_c2 h=1.5dx, KGC+linear": dict(kernel="wendland_c2", h_ratio=1.5, correction="kgc",
                                            formulation="linear"),
}
DXS = (0.125, 0.1, 0.0625, 0.05)
#: the cost axis: the process's CPU seconds over the stepping (one core's work; both codes run on one
#: thread), which other load on a shared machine inflates much less than the wall time (also recorded)
TIME = "cpu_time_s"
CFLS = (1.0, 1.8, 1.85)


def sph_point(fields, dx, cfl, repeats):
    from scenarios import periodic_pulse

    walls, cpus, result = [], [], None
    for _ in range(repeats):
        result = periodic_pulse.run(dim=2, dx=dx, cfl=cfl, **fields)
        walls.append(result.metrics["wall_time_s"])
        cpus.append(result.metrics["cpu_time_s"])
    r = np.linalg.norm(result.positions, axis=1)
    disc = r < R_MAX
    err = float(np.sqrt(np.mean((result.p[disc] - result.p_exact[disc]) ** 2)))
    return dict(method="SPH", dx=dx, cfl=cfl, **fields, rms_error_rel=err,
                rms_error_rel_all=result.metrics["rms_error_rel"], wall_time_s=float(np.median(walls)),
                cpu_time_s=float(np.median(cpus)),
                n=result.metrics["n_particles"], n_steps=result.metrics["n_steps"],
                neighbours=result.metrics["neighbours_per_particle"])


def devito_point(space_order, n, repeats):
    from devito import Eq, Grid, Operator, TimeFunction, configuration, solve

    from warp_acoustics.physics import analytic

    configuration["log-level"] = "ERROR"
    dx = BOX / n
    grid = Grid(shape=(n + 1, n + 1), extent=(BOX, BOX), origin=(-BOX / 2, -BOX / 2))
    u = TimeFunction(name="u", grid=grid, time_order=2, space_order=space_order)
    nt = int(np.ceil(T_END / (0.7 * dx / (C0 * np.sqrt(2.0)))))
    dt = T_END / nt
    x = np.linspace(-BOX / 2, BOX / 2, n + 1)
    gx, gy = np.meshgrid(x, x, indexing="ij")
    p0 = np.exp(-(gx**2 + gy**2) / (2 * SIGMA**2))
    lap = np.zeros_like(p0)
    lap[1:-1, 1:-1] = (p0[2:, 1:-1] + p0[:-2, 1:-1] + p0[1:-1, 2:] + p0[1:-1, :-2] - 4 * p0[1:-1, 1:-1]) / dx**2
    op = Operator([Eq(u.forward, solve(u.dt2 - C0**2 * u.laplace, u.forward))])

    def start():  # u(-dt) by Taylor (zero initial velocity), u(0) = p0
        u.data[0, :] = p0 + 0.5 * (C0 * dt) ** 2 * lap
        u.data[1, :] = p0

    start()
    op.apply(time_m=1, time_M=1, dt=dt)  # compiles
    walls, cpus = [], []
    for _ in range(repeats):
        start()
        t0, c0 = time.perf_counter(), time.process_time()
        op.apply(time_m=1, time_M=nt, dt=dt)
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    field = u.data[(nt + 1) % 3][:n, :n]
    pe, _ = analytic.periodic_gaussian((n, n), (-BOX / 2, -BOX / 2), dx, (0.0, 0.0), SIGMA, 1.0, C0, 1.0, T_END)
    pe = pe.reshape(n, n, order="F")
    disc = gx[:n, :n] ** 2 + gy[:n, :n] ** 2 < R_MAX**2
    err = float(np.sqrt(np.mean((field[disc] - pe[disc]) ** 2)))
    return dict(method=f"FD (Devito) space order {space_order}", dx=dx, n=(n + 1) ** 2, n_steps=nt,
                rms_error_rel=err, wall_time_s=float(np.median(walls)), cpu_time_s=float(np.median(cpus)))


def pareto(points):
    """Points not beaten on both error and time by another point."""
    out = []
    for p in points:
        if not any(q["rms_error_rel"] <= p["rms_error_rel"] and q[TIME] < p[TIME] or
                   q["rms_error_rel"] < p["rms_error_rel"] and q[TIME] <= p[TIME] for q in points):
            out.append(p)
    return sorted(out, key=lambda p: p[TIME])


def plot(data: dict, path) -> None:
    """Error against stepping CPU time: a colour per method family, a line style per CFL, both Pareto fronts."""
    plt = harness.pyplot()
    ok = [p for p in data["points"] if "error" not in p]
    families = list(dict.fromkeys(p.get("family", p["method"]) for p in ok))
    colours = dict(zip(families, plt.cm.tab10.colors))
    styles = {1.0: ":", 1.8: "-", 1.85: "-."}
    fig, ax = plt.subplots(figsize=(8.5, 5.8))
    for fam in families:
        for cfl in sorted({p.get("cfl") for p in ok if p.get("family", p["method"]) == fam}, key=lambda c: c or 0):
            pts = sorted([p for p in ok if p.get("family", p["method"]) == fam and p.get("cfl") == cfl],
                         key=lambda p: p[TIME])
            fd = fam.startswith("FD")
            ax.loglog([p[TIME] for p in pts], [p["rms_error_rel"] for p in pts], "s--" if fd else "o" + styles[cfl],
                      ms=5, color=colours[fam], label=fam + ("" if fd else f", CFL {cfl:g}"))
    for key, colour, label in (("pareto", "k", "Pareto front, all"), ("pareto_sph", "r", "Pareto front, SPH")):
        front = data[key]
        ax.loglog([p[TIME] for p in front], [p["rms_error_rel"] for p in front], "-", color=colour, lw=4, alpha=0.2,
                  label=label)
    ax.axhline(1e-3, color="grey", lw=1, ls=":")
    ax.set_xlabel("stepping CPU time on one core, s (median)")
    ax.set_ylabel("rms error / amplitude, r < 4 m")
    ax.set_title(f"2D Gaussian pulse, t = {T_END} s: SPH against finite differences (commit {harness.of(data, 'commit')})")
    ax.legend(fontsize=6.5, ncol=2)
    fig.tight_layout()
    harness.save_figure(fig, path, dpi=110)


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/accuracy_nd",
                        replot="redraw the chart of this JSON into --figures and exit", replot_path=True)
    ap.add_argument("--figures", default="results/accuracy_nd")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    if args.replot:
        plot(json.loads(Path(args.replot).read_text()), Path(args.figures) / "accuracy_nd.png")
        return 0
    harness.quiet_warp()
    out = harness.output_dir(args.out)
    points = []
    for label, fields in SPH_FAMILIES.items():
        for dx in DXS:
            for cfl in CFLS:
                try:
                    pt = sph_point(fields, dx, cfl, args.repeats)
                except Exception as e:  # noqa: BLE001 (e.g. a CFL above this family's limit: recorded)
                    pt = dict(method="SPH", family=label, dx=dx, cfl=cfl, error=str(e))
                    print(json.dumps(pt), flush=True)
                    points.append(pt)
                    continue
                pt["family"] = label
                points.append(pt)
                print(json.dumps(pt), flush=True)
    try:
        import devito  # noqa: F401

        for so in (2, 4):
            for n in (50, 80, 100, 160, 200):
                pt = devito_point(so, n, args.repeats)
                points.append(pt)
                print(json.dumps(pt), flush=True)
    except ImportError:
        print("devito not installed: finite-difference points skipped", flush=True)
    ok = [p for p in points if "error" not in p]
    front = pareto(ok)
    sph_front = pareto([p for p in ok if p["method"] == "SPH"])
    data = dict(header=harness.header(NAME, argv, precision="float64"),
                meta=dict(problem=dict(box=BOX, sigma=SIGMA, c0=C0, t_end=T_END, error_disc_radius=R_MAX)),
                points=points, pareto=front, pareto_sph=sph_front)
    harness.write_json(out / "accuracy_nd.json", {k: v for k, v in data.items() if k != "header"}, data["header"])
    plot(data, Path(args.figures) / "accuracy_nd.png")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
