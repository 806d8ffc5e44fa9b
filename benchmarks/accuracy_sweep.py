"""Accuracy against cost: sweep the method's options on the scenes and chart error vs stepping wall time.

Every *family* below fixes kernel, h/dx, correction, formulation, diffusion,
CFL, precision and neighbour path, and is run at each spacing dx on each scene
(``one_way``, and ``counter_propagating`` when it can be imported). Each point
prints one progress line; all points go to JSON and CSV; the chart plots the
rms error (log) and the front overshoot (log) against the stepping wall time
(log), highlights and labels the Pareto front (no point is both cheaper and
more accurate), and marks the targets (rms <= 1e-3 pA, overshoot <= 1 % pA,
<= 1 s). Peers on the same chart: the paper's configuration (all-pair search
evaluated in every step, cubic spline, h = 1.3 dx: Simulation's search structure,
``update="every_step"``), and the plain-NumPy implementation of the scheme,
``warp_acoustics.solver.reference``, on the same particles (geometry.tube). The Warp points run
through scene.run_scene: the one solver (Simulation) at d = 1.

A CFL given as ``("limit", f)`` is f times the von Neumann limit of the
family's options (stability.max_stable_cfl). Timings: the stepping wall time of
the run (``wall_time_s``: no set-up, no compilation), the best of up to three
runs when a run takes under 0.2 s.

    python -m benchmarks.accuracy_sweep            # a few minutes on one CPU core
    python -m benchmarks.accuracy_sweep --quick    # smoke run, two spacings
"""

from __future__ import annotations

import csv
import importlib
import math
import sys
import time
from io import StringIO
from pathlib import Path

from benchmarks import harness
from warp_acoustics import SolverConfig, get_kernel, run_scene
from warp_acoustics.physics import stability
from warp_acoustics.analysis.metrics import relative_errors, wave_metrics

NAME = "accuracy_sweep"
SCENES = ("one_way", "counter_propagating")
DX_FULL = (0.8, 0.4, 0.2, 0.1, 0.05, 0.025, 0.0125)
DX_QUICK = (0.2, 0.1)
TARGET_RMS, TARGET_FRONT, TARGET_WALL = 1e-3, 1e-2, 1.0
FAST_RMS = 1e-2
# Presets are chosen among h >= 1.2 dx: h = dx is the nearest-neighbour stencil (the
# two-point central difference), the most accurate family on the exact lattice of
# these scenes but no SPH smoothing at all; 1 % of positional disorder takes its rms
# error to 0.33 pA, against 0.022 pA at h = 2 dx (docs/accuracy.md).
PRESET_MIN_H_RATIO = 1.2
ALLPAIRS_BUDGET = 1.2e10   # skip all-pair points with more than N^2 * steps pair tests (quick: 1e9)

# name: (short label, SolverConfig fields, cfl)
FAMILIES = {
    "paper_allpairs": ("paper: cubic 1.3, all pairs every step",
                       dict(kernel="cubic", h_ratio=1.3, search="allpairs", update="every_step"), 1.0),
    "paper_fast": ("paper scheme, fast path", dict(kernel="cubic", h_ratio=1.3), 1.0),
    "default": ("cubic 2.0 (library default)", dict(kernel="cubic", h_ratio=2.0), 1.0),
    "c20_lin": ("cubic 2.0 linear", dict(kernel="cubic", h_ratio=2.0, formulation="linear"), 1.0),
    "c20_lin_lim": ("cubic 2.0 linear, CFL near limit", dict(kernel="cubic", h_ratio=2.0, formulation="linear"),
                    ("limit", 0.98)),
    "c13_kgc_paper_lim": ("cubic 1.3 KGC paper rates, CFL near limit",
                          dict(kernel="cubic", h_ratio=1.3, correction="kgc"), ("limit", 0.98)),
    "c13_kgc_lin": ("cubic 1.3 KGC linear", dict(kernel="cubic", h_ratio=1.3, correction="kgc",
                                                 formulation="linear"), 1.0),
    "c13_kgc_lin_lim": ("cubic 1.3 KGC linear, CFL near limit",
                        dict(kernel="cubic", h_ratio=1.3, correction="kgc", formulation="linear"), ("limit", 0.98)),
    "c12_kgc_lin_lim": ("cubic 1.2 KGC linear, CFL near limit",
                        dict(kernel="cubic", h_ratio=1.2, correction="kgc", formulation="linear"), ("limit", 0.98)),
    "c13_kgc_lin_lim_f32": ("same, float32", dict(kernel="cubic", h_ratio=1.3, correction="kgc",
                                                  formulation="linear", precision="float32"), ("limit", 0.98)),
    "c13_kgc_lin_lim_diff": ("cubic 1.3 KGC linear + Antuono diffusion 0.05",
                             dict(kernel="cubic", h_ratio=1.3, correction="kgc", formulation="linear",
                                  diffusion=0.05), ("limit", 0.98)),
    "c20_lin_lim_molteni": ("cubic 2.0 linear + Molteni diffusion 0.05",
                            dict(kernel="cubic", h_ratio=2.0, formulation="linear", diffusion=0.05,
                                 diffusion_form="molteni"), ("limit", 0.98)),
    "c10_lin_lim": ("cubic h = dx linear, CFL near limit (exact lattice only)", dict(kernel="cubic", h_ratio=1.0, formulation="linear"),
                    ("limit", 0.98)),
    "q20_lin_lim": ("quintic 2.0 linear, CFL near limit",
                    dict(kernel="quintic", h_ratio=2.0, formulation="linear"), ("limit", 0.98)),
    "wc2_kgc_lin_lim": ("Wendland C2 2.0 KGC linear, CFL near limit",
                        dict(kernel="wendland_c2", h_ratio=2.0, correction="kgc", formulation="linear"),
                        ("limit", 0.98)),
    "wc4_kgc_lin_lim": ("Wendland C4 2.0 KGC linear, CFL near limit",
                        dict(kernel="wendland_c4", h_ratio=2.0, correction="kgc", formulation="linear"),
                        ("limit", 0.98)),
}
REFERENCE_FAMILY = ("numpy_reference", "NumPy reference (paper scheme, cubic 1.3)",
                    dict(kernel="cubic", h_ratio=1.3), 1.0)
REFERENCE_DX = (0.2, 0.1, 0.05)


def resolve_cfl(fields: dict, cfl) -> float:
    """A CFL number, or ("limit", f): f times the stability limit of the options in ``fields``."""
    if not isinstance(cfl, tuple):
        return float(cfl)
    c = SolverConfig(**fields)
    limit = stability.max_stable_cfl(get_kernel(c.kernel), c.h_ratio, 1, c.correction, c.diffusion, c.diffusion_form)
    return round(cfl[1] * limit, 3)


def paper_scene(mod):
    """The scene of ``mod`` as the paper sets it up: counter_propagating with its driven zones, which the
    published sweep used for every family, the NumPy reference's too (the scene's default is transparent zones)."""
    return mod.scene(zones="driven") if mod.NAME == "counter_propagating" else mod.scene()


def load_scenes(names):
    """The importable scene modules among ``names`` (a missing one is reported and skipped)."""
    mods = {}
    for name in names:
        try:
            mods[name] = importlib.import_module(f"scenarios.{name}")
        except ImportError as e:
            print(f"note: scene {name} not available ({e}); skipped", flush=True)
    return mods


def _row(scene_name, family, label, config: SolverConfig, m: dict) -> dict:
    keys = ("rms_error_rel", "max_error_rel", "rms_error_rel_smooth", "front_overshoot_rel", "amplitude_error_rel",
            "phase_error_rad", "wall_time_s", "n_particles", "n_steps", "dt")
    row = dict(scene=scene_name, family=family, label=label, dx=config.dx, h_ratio=config.h_ratio,
               kernel=config.kernel, correction=config.correction, formulation=config.formulation,
               diffusion=config.diffusion, diffusion_form=config.diffusion_form if config.diffusion else "",
               cfl=config.cfl, precision=config.precision, search=config.search, update=config.update,
               implementation="numpy" if family == REFERENCE_FAMILY[0] else "warp")
    row.update({k: m.get(k) for k in keys})
    row["status"] = m.get("status", "ok")
    return row


def run_warp_point(mod, config: SolverConfig, repeat_below_s=0.2, max_runs=3):
    """Run the scene with ``config``; repeat cheap runs and keep the fastest stepping time."""
    best = None
    for _ in range(max_runs):
        m = run_scene(paper_scene(mod), config).metrics
        if best is None or m["wall_time_s"] < best["wall_time_s"]:
            best = m
        if m["wall_time_s"] >= repeat_below_s:
            break
    return best


def run_reference_point(mod, config: SolverConfig, max_runs=3, repeat_below_s=0.2) -> dict:
    """The NumPy reference on the scene: same metrics as run_scene, stepping time of its loop alone."""
    from warp_acoustics.model.geometry import tube
    from warp_acoustics.solver.reference import Scheme, time_step

    scene = paper_scene(mod)
    parts = tube(scene.x_min, scene.x_max, config.dx)  # the particles run_scene gives the solver at d = 1
    best = None
    for _ in range(max_runs):
        scheme = Scheme(parts.x, parts.volume, scene.medium.rho0, scene.medium.c0, config.kernel,
                        config.h_ratio * config.dx, zones=scene.zones)
        dt, n = time_step(scene.t_end, config.h_ratio * config.dx, scene.medium.c0, config.cfl)
        t0 = time.perf_counter()
        out = scheme.run(dt, n)
        x, p = out["x"][:, 0], out["p"]
        wall = time.perf_counter() - t0
        if best is None or wall < best[0]:
            best = (wall, x, p, dt, n)
        if wall >= repeat_below_s:
            break
    wall, x, p, dt, n = best
    pe = scene.exact_pressure(x, scene.t_end)
    lo, hi = scene.physical
    m = relative_errors(p, pe, (x >= lo) & (x <= hi), scene.p_ref)
    m.update(wave_metrics(x, p, pe, scene.t_end, scene.zones, scene.medium.c0, scene.physical, scene.p_ref))
    m.update(wall_time_s=wall, n_particles=parts.n, n_steps=n, dt=dt, status="ok")
    return m


def plan(mods, quick: bool) -> list:
    """(scene, family, label, SolverConfig) for every point of the sweep, cheapest first within a family."""
    dxs = DX_QUICK if quick else DX_FULL
    points = []
    families = dict(FAMILIES)
    name, label, fields, cfl = REFERENCE_FAMILY
    families[name] = (label, fields, cfl)
    for scene_name, mod in mods.items():
        for family, (label, fields, cfl) in families.items():
            fam_dx = dxs
            if family == REFERENCE_FAMILY[0]:
                fam_dx = tuple(d for d in REFERENCE_DX if not quick or d in DX_QUICK)
            for dx in fam_dx:
                config = SolverConfig(dx=dx, cfl=resolve_cfl(fields, cfl), **fields)
                if config.search == "allpairs" and config.update == "every_step":
                    sc = paper_scene(mod)
                    n = (sc.x_max - sc.x_min) / dx
                    steps = sc.t_end * sc.medium.c0 / (config.cfl * config.h_ratio * dx)
                    if n * n * steps > (1e9 if quick else ALLPAIRS_BUDGET):
                        print(f"note: {scene_name} {family} dx={dx:g} skipped (~{n * n * steps:.1e} pair tests)")
                        continue
                points.append((scene_name, family, label, config))
    return points


def pareto(rows, key: str) -> list:
    """Rows on the Pareto front of (wall_time_s, key): each is more accurate than every cheaper row."""
    ok = [r for r in rows if r["status"] == "ok" and r.get(key) is not None and math.isfinite(r[key])]
    front, best = [], float("inf")
    for r in sorted(ok, key=lambda r: (r["wall_time_s"], r[key])):
        if r[key] < best:
            front.append(r)
            best = r[key]
    return front


def config_key(r) -> tuple:
    return (r["family"], r["dx"])


def suggest_presets(rows, scene_names) -> dict:
    """From configurations run on every scene: ``fast`` and ``accurate`` (rules in docs/accuracy.md).

    fast: the smallest worst-scene stepping time with worst-scene rms <= 1e-2.
    accurate: among configurations meeting the targets on every scene (rms <= 1e-3,
    front overshoot <= 1e-2, stepping <= 1 s), the lowest worst-scene rms whose
    worst-scene stepping time is at most half the 1 s budget.
    Both only among h >= PRESET_MIN_H_RATIO dx (see there).
    """
    by_key = {}
    for r in rows:
        if r["status"] == "ok" and r["implementation"] == "warp" and r["h_ratio"] >= PRESET_MIN_H_RATIO:
            by_key.setdefault(config_key(r), {})[r["scene"]] = r
    summary = []
    for key, per in by_key.items():
        if set(per) != set(scene_names):
            continue
        summary.append(dict(family=key[0], dx=key[1], rms=max(p["rms_error_rel"] for p in per.values()),
                            front=max(p["front_overshoot_rel"] for p in per.values()),
                            wall=max(p["wall_time_s"] for p in per.values()), per_scene=per))
    fast = [s for s in summary if s["rms"] <= FAST_RMS]
    meets = [s for s in summary if s["rms"] <= TARGET_RMS and s["front"] <= TARGET_FRONT and s["wall"] <= TARGET_WALL]
    out = {"n_configurations_on_all_scenes": len(summary),
           "meeting_targets": sorted(((s["family"], s["dx"], s["rms"], s["front"], s["wall"]) for s in meets),
                                     key=lambda t: t[4])}
    if fast:
        f = min(fast, key=lambda s: s["wall"])
        out["fast"] = {k: f[k] for k in ("family", "dx", "rms", "front", "wall")}
    budget = [s for s in meets if s["wall"] <= 0.5 * TARGET_WALL]
    if budget:
        a = min(budget, key=lambda s: s["rms"])
        out["accurate"] = {k: a[k] for k in ("family", "dx", "rms", "front", "wall")}
    return out


def write_tables(rows, json_path: Path, csv_path: Path, extra: dict, head: dict) -> None:
    harness.write_json(json_path, dict(extra, rows=rows), head)
    fields = list(rows[0].keys()) if rows else []
    text = StringIO()
    w = csv.DictWriter(text, fieldnames=fields)
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    harness.write_text(csv_path, text.getvalue())


def short(r) -> str:
    """A point's label on the chart."""
    if r["family"] == "paper_allpairs":
        return f"paper dx={r['dx']:g}"
    if r["implementation"] == "numpy":
        return f"NumPy dx={r['dx']:g}"
    names = {"cubic": "c", "quintic": "q", "wendland_c2": "wc2-", "wendland_c4": "wc4-"}
    bits = [f"{names.get(r['kernel'], r['kernel'])}{r['h_ratio']:g}"]
    if r["correction"] == "kgc":
        bits.append("kgc")
    bits.append("lin" if r["formulation"] == "linear" else "pap")
    if r["diffusion"]:
        bits.append(f"{r['diffusion_form'][0]}{r['diffusion']:g}")
    bits.append(f"cfl{r['cfl']:.2f}")
    if r["precision"] == "float32":
        bits.append("f32")
    bits.append(f"dx{r['dx']:g}")
    return " ".join(bits)


def preset_rows(rows) -> dict:
    """The rows of ``rows`` run with a preset's configuration, by preset name."""
    from warp_acoustics.model import presets

    out = {}
    for name in ("accurate", "fast"):
        want = presets.solver_config(name)
        for r in rows:
            if r["implementation"] == "warp" and all(
                    r[f] == getattr(want, f) for f in ("dx", "h_ratio", "kernel", "correction", "formulation",
                                                       "diffusion", "cfl", "precision", "search", "update")):
                out[name] = r
    return out


def chart(rows, scene_names, path: Path, title_extra: str = "") -> None:
    plt = harness.pyplot()
    families = list(dict.fromkeys(r["family"] for r in rows))
    cmap = plt.get_cmap("tab20")
    markers = "os^vD<>phH*Xd8P"
    style = {}
    for n, fam in enumerate(families):
        style[fam] = dict(color=cmap(n % 20), marker=markers[n % len(markers)])
    style["paper_allpairs"] = dict(color="black", marker="X")
    if REFERENCE_FAMILY[0] in style:
        style[REFERENCE_FAMILY[0]] = dict(color="0.45", marker="P")
    fig, axes = plt.subplots(2, len(scene_names), figsize=(8.5 * len(scene_names), 12), squeeze=False)
    for col, scene_name in enumerate(scene_names):
        srows = [r for r in rows if r["scene"] == scene_name and r["status"] == "ok"]
        for row_i, (key, target, ylabel) in enumerate((("rms_error_rel", TARGET_RMS, "rms error / p_ref"),
                                                      ("front_overshoot_rel", TARGET_FRONT,
                                                       "front overshoot / p_ref"))):
            ax = axes[row_i, col]
            for fam in families:
                fr = sorted((r for r in srows if r["family"] == fam), key=lambda r: r["dx"], reverse=True)
                if not fr:
                    continue
                ax.plot([r["wall_time_s"] for r in fr], [r[key] for r in fr], "-", lw=0.7, ms=5,
                        mfc="none", label=fr[0]["label"], **style[fam])
            front = pareto(srows, key)
            ax.plot([r["wall_time_s"] for r in front], [r[key] for r in front], "-", color="crimson", lw=2.2,
                    alpha=0.35, zorder=0, label="Pareto front")
            ax.plot([r["wall_time_s"] for r in front], [r[key] for r in front], "o", ms=9, mfc="none",
                    mec="crimson", mew=1.5, zorder=5)
            last = 0.0
            for r in front:  # label the relevant part of the front, one label per factor 1.6 in time
                if r[key] <= 10 * target and r["wall_time_s"] > 1.6 * last:
                    ax.annotate(short(r), (r["wall_time_s"], r[key]), fontsize=6, xytext=(4, 3),
                                textcoords="offset points", color="crimson")
                    last = r["wall_time_s"]
            for name, pr in preset_rows(srows).items():
                ax.plot([pr["wall_time_s"]], [pr[key]], "*", color="gold", mec="k", ms=15, zorder=6)
                ax.annotate(f"preset {name}", (pr["wall_time_s"], pr[key]), fontsize=7, xytext=(-10, -14),
                            textcoords="offset points", fontweight="bold")
            ax.axhline(target, color="green", ls="--", lw=0.9)
            ax.axvline(TARGET_WALL, color="green", ls="--", lw=0.9)
            ax.set_xscale("log")
            ax.set_yscale("log")
            vals = [r[key] for r in srows if r.get(key) is not None and r[key] > 0]
            ylo = min(min(vals) / 2, target / 2) if vals else target / 10
            xlo = min(r["wall_time_s"] for r in srows) / 1.5
            ax.fill_between([xlo, TARGET_WALL], [ylo, ylo], [target, target], color="green", alpha=0.07,
                            zorder=0, label="targets met" if row_i == 0 and col == 0 else None)
            ax.set_xlim(left=xlo)
            ax.set_ylim(bottom=ylo)
            ax.set_xlabel("stepping wall time (s), CPU device")
            ax.set_ylabel(ylabel)
            ax.set_title(f"{scene_name}: {key}", fontsize=10)
            ax.grid(alpha=0.3, which="both")
            if row_i == 0 and col == 0:
                handles, labels = ax.get_legend_handles_labels()
    fig.suptitle("Accuracy vs stepping wall time (each line: one family over dx; red circles: Pareto front; "
                 "green: targets; gold stars: presets)" + title_extra, fontsize=11)
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=7, frameon=False)
    fig.tight_layout(rect=(0, 0.09, 1, 0.98))
    harness.save_figure(fig, path, dpi=110)


def print_tables(rows, scene_names) -> None:
    """Markdown tables of each scene's Pareto front (rms against stepping time) where rms <= 1e-2."""
    for scene in scene_names:
        print(f"\n{scene}: Pareto front of rms error against stepping wall time (points with rms <= 1e-2)\n")
        print("| configuration | rms | smooth rms | front overshoot | amplitude | phase (rad) | stepping (s) | "
              "targets met |")
        print("|---|---|---|---|---|---|---|---|")
        for r in pareto([r for r in rows if r["scene"] == scene], "rms_error_rel"):
            if r["rms_error_rel"] > FAST_RMS:
                continue
            ok = (r["rms_error_rel"] <= TARGET_RMS and r["front_overshoot_rel"] <= TARGET_FRONT
                  and r["wall_time_s"] <= TARGET_WALL)
            print(f"| {short(r)} | {r['rms_error_rel']:.2e} | {r['rms_error_rel_smooth']:.2e} | "
                  f"{r['front_overshoot_rel']:.2e} | {r['amplitude_error_rel']:+.1e} | {r['phase_error_rad']:+.1e} | "
                  f"{r['wall_time_s']:.3g} | {'yes' if ok else 'no'} |")
    p = suggest_presets(rows, scene_names)
    print(f"\npreset rules: fast {p.get('fast')}\n              accurate {p.get('accurate')}")


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, quick="smoke run: two coarse spacings",
                        replot="redraw the chart from the JSON file, run nothing")
    ap.add_argument("--scenes", nargs="+", default=list(SCENES), help="scene modules under scenarios/")
    ap.add_argument("--families", nargs="+", default=None, help=f"subset of: {', '.join(FAMILIES)}")
    ap.add_argument("--figure", default="results/accuracy_sweep/accuracy_chart.png")
    ap.add_argument("--data", default="results/accuracy_sweep/accuracy_sweep",
                    help="path stem of the .json and .csv files (default %(default)s)")
    ap.add_argument("--tables", action="store_true",
                    help="print the Pareto tables (rms <= 1e-2) and the preset rules' choice from the JSON file")
    args = ap.parse_args(argv)
    if args.replot or args.tables:
        import json

        data = json.loads(Path(args.data).with_suffix(".json").read_text())
        rows = data["rows"]
        for r in rows:  # data written before SolverConfig.neighbours became search
            if "neighbours" in r and "search" not in r:
                r["search"] = r.pop("neighbours")
        names = list(dict.fromkeys(r["scene"] for r in rows))
        if args.tables:
            print_tables(rows, names)
        if args.replot:
            chart(rows, names, Path(args.figure), " — quick" if data.get("quick") else "")
            print(f"redrew {args.figure} from {Path(args.data).with_suffix('.json')}")
        return 0
    harness.quiet_warp()
    if args.families:
        unknown = set(args.families) - set(FAMILIES)
        if unknown:
            ap.error(f"unknown families: {', '.join(sorted(unknown))}")
        for name in list(FAMILIES):
            if name not in args.families:
                del FAMILIES[name]
    mods = load_scenes(args.scenes)
    points = plan(mods, args.quick)
    stem = Path(args.data)
    harness.output_dir(stem.parent)
    harness.output_dir(Path(args.figure).parent)
    rows = []
    t_start = time.perf_counter()
    for n, (scene_name, family, label, config) in enumerate(points, 1):
        mod = mods[scene_name]
        try:
            if family == REFERENCE_FAMILY[0]:
                m = run_reference_point(mod, config)
            else:
                m = run_warp_point(mod, config)
        except Exception as e:  # a diverged or refused point is recorded, not fatal
            m = {"status": f"failed: {type(e).__name__}: {e}"}
        row = _row(scene_name, family, label, config, m)
        rows.append(row)
        if row["status"] == "ok":
            print(f"[{n:3d}/{len(points)}] {scene_name:19s} {short(row):38s} rms {row['rms_error_rel']:.2e} "
                  f"smooth {row['rms_error_rel_smooth']:.2e} front {row['front_overshoot_rel']:.2e} "
                  f"amp {row['amplitude_error_rel']:+.1e} phase {row['phase_error_rad']:+.1e} "
                  f"wall {row['wall_time_s']:.3g} s", flush=True)
        else:
            print(f"[{n:3d}/{len(points)}] {scene_name:19s} {short(row):38s} {row['status']}", flush=True)
    scene_names = list(mods)
    presets = suggest_presets(rows, scene_names)
    extra = {"quick": args.quick, "targets": dict(rms=TARGET_RMS, front=TARGET_FRONT, wall_s=TARGET_WALL),
             "families": {k: dict(label=v[0], fields=v[1], cfl=str(v[2])) for k, v in FAMILIES.items()},
             "pareto": {s: {k: [short(r) for r in pareto([r for r in rows if r["scene"] == s], k)]
                            for k in ("rms_error_rel", "front_overshoot_rel")} for s in scene_names},
             "suggested_presets": presets, "sweep_wall_s": time.perf_counter() - t_start}
    write_tables(rows, stem.with_suffix(".json"), stem.with_suffix(".csv"), extra, harness.header(NAME, argv))
    chart(rows, scene_names, Path(args.figure), " — quick" if args.quick else "")
    for s in scene_names:
        print(f"Pareto front ({s}, rms): " + "; ".join(extra["pareto"][s]["rms_error_rel"]))
    print(f"suggested presets: fast {presets.get('fast')}, accurate {presets.get('accurate')}")
    print(f"wrote {stem.with_suffix('.json')}, {stem.with_suffix('.csv')}, {args.figure} "
          f"({extra['sweep_wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
