"""Order 2 against order 4 (physics/high_order.py): error against points per wavelength and against stepping time.

    python -m benchmarks.high_order [--out results/high_order] [--figures DIR] [--quick]

Three studies, of five variants: order 2 (cubic, h = 1.3 dx, gradient correction, linear rates)
and order 4 without its time correction (the fitted fourth-order gradient on the same support),
each at 0.98 of its own leapfrog limit (the CFL a run would use) and at CFL 0.05 (leapfrog's
O(dt^2) error below the spatial one, which shows the spatial order), and order 4 with the time
correction (the default: the leapfrog term in the weights) at 0.98 of its limit:

* 1D harmonic wave: one wavelength λ = 1 m in a periodic box of 1 m, travelling 10 λ to the
  right (u = p / (ρ0 c0) at t = 0); the rms error of p over the amplitude against the exact
  sin(k (x - c0 t)), for points per wavelength λ/dx = 8 .. 64;
* 2D periodic pulse (scenarios.periodic_pulse: box 10 m, σ = 0.5 m, t = 0.01 s): the rms error
  over the amplitude against dx and against the stepping's CPU time (one core, the lattice
  structure), with the fitted order over the spacings;
* the 2D pulse's error over the disc r < 4 m (benchmarks.accuracy_nd's metric, its ``sph_point``: median CPU
  time of 3 runs) for order 2 and order 4 with the time correction at dx = 0.2, 0.125, 0.1 m, beside the
  finite-difference (Devito) points recorded in docs/data/accuracy_nd.json (another run: Devito is
  not installed here, so not side by side);
* the leapfrog limits, predicted (high_order.max_stable_cfl, stability.max_stable_cfl) against
  found: the largest CFL (bisection to 0.2 %) at which a random δρ on a 1D lattice of 96 and a
  2D lattice of 32^2 particles does not grow 4-fold in energy over 3000 steps.

Writes high_order.json in ``--out`` and high_order.png in ``--figures`` (default: ``--out``).
"""

from __future__ import annotations

import sys

import numpy as np

from benchmarks import harness

NAME = "high_order"
PPW = (8, 10, 12, 16, 20, 24, 32, 48, 64)
DXS_2D = (0.2, 0.125, 0.1, 0.0625, 0.05)
C0, RHO0 = 340.0, 1.0
_BASE = dict(h_ratio=1.3, kernel="cubic", correction="kgc", formulation="linear")
#: variant -> (method fields, CFL: "limit" for 0.98 of the variant's own limit, else the number)
VARIANTS = {
    "order 2": (dict(_BASE, order=2), "limit"),
    "order 2, CFL 0.05": (dict(_BASE, order=2), 0.05),
    "order 4 plain": (dict(_BASE, order=4, time_correction=False), "limit"),
    "order 4 plain, CFL 0.05": (dict(_BASE, order=4, time_correction=False), 0.05),
    "order 4 + time correction": (dict(_BASE, order=4, time_correction=True), "limit"),
}
COLOURS = {"order 2": "tab:blue", "order 4 plain": "tab:orange", "order 4 + time correction": "tab:red"}


def _limit(method: dict, dim: int) -> float:
    from warp_acoustics.physics.high_order import cfl_limit
    from warp_acoustics.physics.kernels import get_kernel

    return cfl_limit(get_kernel(method["kernel"]), method["h_ratio"], dim, method["correction"], 0.0, "antuono",
                     method["order"], method.get("time_correction", False))


def _cfl(variant: str, dim: int) -> float:
    method, rule = VARIANTS[variant]
    return round(0.98 * _limit(method, dim), 3) if rule == "limit" else float(rule)


def harmonic_1d(ppw: int, method: dict, cfl: float) -> dict:
    """rms error / amplitude of one wavelength travelling 10 wavelengths in a periodic 1 m box."""
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.solver.simulation import Simulation

    dx = 1.0 / ppw
    ps = box_lattice(Box((0.0,), (1.0,), (True,)), dx)
    k = 2.0 * np.pi
    x = ps.x[:, 0]
    t_end = 10.0 / C0
    sim = Simulation(ps, Medium(C0, RHO0), SolverConfig(dx=dx, cfl=cfl, **method))
    p0 = np.sin(k * x)
    snap = sim.run(t_end, initial=(p0 / C0**2, (p0 / (RHO0 * C0))[:, None]))
    err = float(np.sqrt(np.mean((snap.p - np.sin(k * (x - C0 * snap.t))) ** 2)) / np.sqrt(0.5))
    return dict(ppw=ppw, dx=dx, rms_error_rel=err, n_steps=sim.n_steps, wall_time_s=sim.wall_time_s)


def pulse_2d(dx: float, method: dict, cfl: float) -> dict:
    from scenarios import periodic_pulse

    r = periodic_pulse.run(dim=2, dx=dx, cfl=cfl, progress=False, **method)
    m = r.metrics
    return dict(dx=dx, sigma_over_dx=0.5 / dx, rms_error_rel=m["rms_error_rel"], n_steps=m["n_steps"],
                n_particles=m["n_particles"], wall_time_s=m["wall_time_s"], cpu_time_s=m.get("cpu_time_s"),
                particle_steps_per_s=m.get("particle_steps_per_s"), structure=m.get("structure"))


def _grows(method: dict, dim: int, cfl: float) -> bool:
    from warp_acoustics.errors import SimulationDiverged
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.model.geometry import box_lattice, cube
    from warp_acoustics.solver.simulation import Simulation

    n = 96 if dim == 1 else 32
    ps = box_lattice(cube(dim, n * 0.1, periodic=True), 0.1)
    cfg = SolverConfig(dx=0.1, cfl=cfl, allow_unstable=True, check_interval=100, graph=False, **method)
    sim = Simulation(ps, Medium(C0, RHO0), cfg)
    drho0 = 1e-6 * np.random.default_rng(0).standard_normal(ps.n)
    try:
        sim.run(3000 * cfl * sim.h / C0, initial=(drho0, np.zeros((ps.n, dim))))
    except SimulationDiverged:
        return True
    return False


def found_limit(method: dict, dim: int) -> float:
    lo, hi = 0.8 * _limit(method, dim), 1.2 * _limit(method, dim)
    while hi - lo > 2e-3 * lo:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if _grows(method, dim, mid) else (mid, hi)
    return lo


def step_cost(order: int, n: int = 160, steps: int = 200, structure: str = "lattice") -> float:
    """Particle-steps per CPU second of ``steps`` steps on an n^2 periodic lattice (dx = 0.0625 m), stepping only."""
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.model.geometry import box_lattice, cube
    from warp_acoustics.solver.simulation import Simulation

    ps = box_lattice(cube(2, n * 0.0625, periodic=True), 0.0625)
    method = dict(_BASE, order=order)
    cfg = SolverConfig(dx=0.0625, cfl=0.9 * _limit(method, 2), structure=structure, **method)
    sim = Simulation(ps, Medium(C0, RHO0), cfg)
    drho0 = 1e-6 * np.random.default_rng(0).standard_normal(ps.n)
    sim.run(steps * cfg.cfl * sim.h / C0, initial=(drho0, np.zeros((ps.n, 2))))
    return ps.n * sim.n_steps / sim.cpu_time_s


def _style(variant: str) -> tuple:
    base = variant.split(",")[0]
    return COLOURS[base], ("--" if "0.05" in variant else "-")


def figure(data: dict, path) -> None:
    plt = harness.pyplot()
    fig, ax = plt.subplots(1, 4, figsize=(22, 5))
    for row in data["harmonic_1d"]:
        colour, ls = _style(row["variant"])
        ax[0].loglog(row["ppw"], row["rms_error_rel"], "o" + ls, color=colour,
                     label=f"{row['variant'].split(',')[0]}, CFL {row['cfl']:g}")
    ax[0].set_xlabel("points per wavelength")
    ax[0].set_ylabel("rms error / amplitude after 10 wavelengths")
    ax[0].set_title("(a) 1D harmonic wave")
    for row in data["pulse_2d"]:
        colour, ls = _style(row["variant"])
        lab = f"{row['variant'].split(',')[0]}, CFL {row['cfl']:g}"
        ax[1].loglog(row["dx"], row["rms_error_rel"], "o" + ls, color=colour, label=lab + f" (slope {row['order_fit']:.2f})")
        ax[2].loglog(row["cpu_time_s"], row["rms_error_rel"], "o" + ls, color=colour, label=lab)
    ax[1].set_xlabel("dx (m)")
    ax[1].set_ylabel("rms error / amplitude")
    ax[1].set_title("(b) 2D periodic pulse (σ = 0.5 m, t = 0.01 s)")
    ax[2].set_xlabel("stepping CPU time (s, one core)")
    ax[2].set_ylabel("rms error / amplitude")
    ax[2].set_title("(c) 2D pulse: error against cost")
    for variant in ("order 2", "order 4 + time correction"):
        pts = [p for p in data.get("disc_2d", []) if p["variant"] == variant]
        if pts:
            ax[3].loglog([p["cpu_time_s"] for p in pts], [p["rms_error_rel"] for p in pts], "o-",
                         color=COLOURS[variant], label=f"SPH {variant}, CFL {pts[0]['cfl']:g}")
    fd = data.get("devito_recorded", {}).get("points", [])
    for method, colour in (("FD (Devito) space order 2", "0.5"), ("FD (Devito) space order 4", "k")):
        pts = [p for p in fd if p["method"] == method]
        if pts:
            ax[3].loglog([p["cpu_time_s"] for p in pts], [p["rms_error_rel"] for p in pts], "s:", color=colour,
                         label=method + " (recorded, another run)")
    ax[3].set_xlabel("stepping CPU time (s, one core)")
    ax[3].set_ylabel("rms error / amplitude over r < 4 m")
    ax[3].set_title("(d) 2D pulse beside finite differences")
    for a in ax:
        a.axhline(1e-3, color="0.6", lw=0.8)
        a.legend(fontsize=7)
        a.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    harness.save_figure(fig, path)


def main(argv=None) -> int:
    from warp_acoustics.analysis.convergence import fit_order

    ap = harness.parser(NAME, __doc__, out="results/high_order",
                        quick="fewer spacings (1D ppw 8, 16, 32; 2D dx 0.2, 0.1), no limit search")
    ap.add_argument("--figures", default=None, help="folder of high_order.png (default: --out)")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    out = harness.output_dir(args.out)
    figures = harness.output_dir(args.figures) if args.figures else out
    ppws = (8, 16, 32) if args.quick else PPW
    dxs = (0.2, 0.1) if args.quick else DXS_2D
    data = {"harmonic_1d": [], "pulse_2d": [], "limits": []}
    for variant, (method, _) in VARIANTS.items():
        cfl = _cfl(variant, 1)
        rows = [harmonic_1d(p, method, cfl) for p in ppws]
        errs = [r["rms_error_rel"] for r in rows]
        fit = fit_order([r["dx"] for r in rows[-3:]], errs[-3:])["slope"]
        data["harmonic_1d"].append(dict(variant=variant, cfl=cfl, method=method, ppw=list(ppws), rms_error_rel=errs,
                                        order_fit_finest3=fit, n_steps=[r["n_steps"] for r in rows]))
        print(f"1D harmonic, {variant.split(',')[0]}, CFL {cfl:g}: " + ", ".join(f"{p} ppw {e:.2e}" for p, e in zip(ppws, errs))
              + f"; slope (3 finest) {fit:.2f}", flush=True)
    for variant, (method, _) in VARIANTS.items():
        cfl = _cfl(variant, 2)
        rows = [pulse_2d(dx, method, cfl) for dx in dxs]
        errs = [r["rms_error_rel"] for r in rows]
        fit = fit_order(dxs, errs)["slope"]
        data["pulse_2d"].append(dict(variant=variant, cfl=cfl, method=method, order_fit=fit,
                                     **{k: [r[k] for r in rows] for k in rows[0]}))
        print(f"2D pulse, {variant.split(',')[0]}, CFL {cfl:g}: " + ", ".join(
            f"dx {dx:g} {e:.2e} ({r['cpu_time_s']:.3g} s, {r['particle_steps_per_s']:.3g} p-steps/s)"
            for dx, e, r in zip(dxs, errs, rows)) + f"; slope {fit:.2f}", flush=True)
    if not args.quick:
        for variant in ("order 2", "order 4 plain", "order 4 + time correction"):
            method = VARIANTS[variant][0]
            for dim in (1, 2):
                pred, found = _limit(method, dim), found_limit(method, dim)
                data["limits"].append(dict(variant=variant, dim=dim, predicted=pred, found=found))
                print(f"limit, {variant}, {dim}D: predicted {pred:.4f}, found {found:.4f}", flush=True)
    from benchmarks.accuracy_nd import sph_point

    for variant in ("order 2", "order 4 + time correction"):
        method = VARIANTS[variant][0]
        cfl = _cfl(variant, 2)
        for dx in ((0.2, 0.1) if args.quick else (0.2, 0.125, 0.1)):
            pt = sph_point(method, dx, cfl, 1 if args.quick else 3)
            data.setdefault("disc_2d", []).append(dict(variant=variant, **pt))
            print(f"2D pulse over r < 4 m, {variant}, CFL {cfl:g}, dx {dx:g}: {pt['rms_error_rel']:.2e} in "
                  f"{pt['cpu_time_s']:.3g} CPU s", flush=True)
    recorded = harness.ROOT / "docs" / "data" / "accuracy_nd.json"
    if recorded.exists():
        import json

        rec = json.loads(recorded.read_text())
        data["devito_recorded"] = dict(source=str(recorded.relative_to(harness.ROOT)), meta=rec.get("meta"),
                                       points=[p for p in rec["points"] if p["method"] != "SPH"])
    for structure in ("lattice", "csr"):
        runs = {2: [], 4: []}
        for _ in range(1 if args.quick else 3):  # alternated, so that a change of the machine's load hits both
            for order in (2, 4):
                runs[order].append(step_cost(order, structure=structure))
        med = {o: float(np.median(v)) for o, v in runs.items()}
        data.setdefault("step_cost", []).append(dict(structure=structure, n=160**2, particle_steps_per_cpu_s=runs,
                                                     median=med, ratio_4_over_2=med[2] / med[4]))
        print(f"step cost, {structure} 160^2: order 2 {med[2]:.3g}, order 4 {med[4]:.3g} particle-steps per CPU s; "
              f"order 4 / order 2 time per particle-step {med[2] / med[4]:.3f}", flush=True)
    harness.write_json(out / "high_order.json", data, harness.header(NAME, argv, precision="float64"))
    figure(data, figures / "high_order.png")
    print(f"wrote {out / 'high_order.json'} and {figures / 'high_order.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
