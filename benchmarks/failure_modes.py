"""Where the method fails, one figure per failure mode, into ``--out`` (default results/failure_modes; the docs' figures: --out docs/figures).

Modes (``--only`` picks some):

* ``cfl``       — CFL 1 % below and 1 % above the von Neumann limit in the closed tube:
                  bounded energy below, growth from round-off and the guard's stop above;
* ``h_ratio``   — h/dx too small for the kernel to reach a neighbour: refused; just above
                  that, the long-wave phase speed M1 c0 is far off and so is the one-way error;
* ``jitter``    — particle disorder (lattice jitter as a fraction of dx): one-way error,
                  and the CFL limit, predicted on the disordered particles and found by runs;
* ``precision`` — float32 against float64 with the one-way scene moved to x + offset;
* ``long_run``  — ≥ 1000 standing-wave periods in the closed tube (no viscosity): energy
                  stays within leapfrog's bounded oscillation.

Each writes ``failure_<mode>.png`` and its numbers into ``failure_modes.json`` (merged
with what an earlier run wrote for other modes).

    python -m benchmarks.failure_modes --out docs/figures
    python -m benchmarks.failure_modes --only jitter --curve "with correction:correction=kgc"

``--curve LABEL:key=value,...`` adds a curve to the jitter study with extra
SolverConfig fields — e.g. the kernel gradient correction, ``correction=kgc``.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from benchmarks import harness
from scenarios import closed_tube, one_way
from warp_acoustics import (ConfigError, KERNELS, SimulationDiverged, SolverConfig, get_kernel, run_scene,
                            stability)
from warp_acoustics.analysis.cfl_search import find_limit
from warp_acoustics.scenes.plane_wave import shifted

NAME = "failure_modes"
MODES = ("cfl", "h_ratio", "jitter", "precision", "long_run")
# The jitter study's curves: label -> extra SolverConfig fields. Add e.g.
# "with correction": {"correction": "kgc"} once the solver has that option,
# or pass --curve on the command line.
CURVES = {"without correction": {}}


# ---------------------------------------------------------------------------


def leapfrog_amplification(theta: float) -> float:
    """Largest |g| of leapfrog for a mode with ω dt = theta: roots of g² - (2 - theta²) g + 1 = 0."""
    b = 2.0 - theta**2
    return float(max(abs(np.roots([1.0, -b, 1.0]))))


def mode_cfl(out: Path, kernel="cubic", h_ratio=2.0, steps=4000, n=200, margin=0.01) -> dict:
    plt = harness.pyplot()
    k = get_kernel(kernel)
    limit = stability.max_stable_cfl(k, h_ratio)
    theta = np.linspace(0.0, np.pi, 4097)
    k_star = float(theta[np.argmax(np.abs(stability.symbol(k, h_ratio, theta)))])  # k dx of the fastest mode
    res = {}
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    runs = ((1 - margin, 4.0, "tab:blue", "-"), (1 + margin, 4.0, "tab:red", "-"), (1 + margin, 1e30, "tab:red", ":"))
    for factor, guard, colour, ls in runs:
        # the relaxed-guard run starts at 1e-9 Pa so that the unstable mode stays linear
        # (p << rho0 c0^2) while its energy grows by 1e30
        r = closed_tube.run(kernel=kernel, h_ratio=h_ratio, cfl=factor * limit, n=n, n_steps=steps,
                            check_interval=20 if guard == 4.0 else 2, energy_growth_limit=guard,
                            amplitude=1.0 if guard == 4.0 else 1e-9)
        e = np.array(r.energy) / r.e0
        st = np.array(r.steps)
        key = f"{factor:.2f} x limit, guard {guard:g} x"
        row = dict(cfl=r.cfl, energy_growth_limit=guard, diverged=r.diverged is not None,
                   failed_step=r.diverged.step if r.diverged else None,
                   reason=r.diverged.reason if r.diverged else None,
                   energy_min=float(e.min()) if e.size else None, energy_max=float(e.max()) if e.size else None,
                   last_good_step=r.final.step)
        label = f"CFL {r.cfl:.4f} = {factor:.2f} x limit, guard {guard:g} x: "
        label += f"stopped at step {r.diverged.step}" if r.diverged else "bounded"
        if guard > 4.0:
            # growth rate per step where the unstable mode dominates but is still linear
            sel = (e > 1e4) & (e < 1e28)
            rate = float(np.polyfit(st[sel], np.log(e[sel]), 1)[0]) if sel.sum() > 3 else float("nan")
            parts = closed_tube.tube_particles(n, 1.0, h_ratio=h_ratio, kernel=kernel)
            tube_limit = stability.operator_max_stable_cfl(parts.x, parts.volume, k, h_ratio, parts.free)
            g = leapfrog_amplification(2.0 * r.cfl / tube_limit)  # ω dt of the fastest mode of this tube
            row.update(measured_energy_growth_per_step=math.exp(rate), predicted_energy_growth_per_step=g**2,
                       tube_operator_limit=tube_limit,
                       predicted_energy_growth_per_step_von_neumann=leapfrog_amplification(2.0 * r.cfl / limit) ** 2)
            label += f"\n  energy x {math.exp(rate):.4f} per step (leapfrog |g|² = {g**2:.4f})"
            p = r.final.p
            spec = np.abs(np.fft.rfft(p - p.mean()))
            kdx = 2 * np.pi * np.fft.rfftfreq(p.size, d=1.0)
            row.update(unstable_wavelength_dx=float(2 * np.pi / kdx[np.argmax(spec)]),
                       predicted_wavelength_dx=2 * np.pi / k_star)
            mid = p.size // 2
            win = slice(mid - 15, mid + 15)
            b.plot(r.final.x[win], p[win] / np.abs(p[win]).max(), "o-", color=colour, ms=3, lw=0.8,
                   label=f"{key}: p at step {r.final.step} (last that passed), normalised;\n"
                         f"  wavelength {row['unstable_wavelength_dx']:.2f} dx from its spectrum")
        res[key] = row
        a.semilogy(np.concatenate(([0], st)), np.concatenate(([1.0], e)), ls, color=colour, label=label)
    a.axhline(4.0, color="k", ls="--", lw=0.8, label="default guard: 4 x initial energy")
    below = res[f"{1 - margin:.2f} x limit, guard 4 x"]
    a.set_xlim(0, 400)
    a.text(0.98, 0.2, f"(the bounded run goes on to step {steps}: energy/initial in "
           f"[{below['energy_min']:.3f}, {below['energy_max']:.3f}])", fontsize=6.5, ha="right",
           transform=a.transAxes)
    a.set_xlabel("step")
    a.set_ylabel("acoustic energy / initial")
    a.set_title(f"(a) closed tube, {kernel}, h/dx = {h_ratio:g}: von Neumann limit {limit:.4f}", fontsize=10)
    a.legend(fontsize=6.5, loc="center right")
    a.grid(alpha=0.3)
    b.set_xlabel("x (m), dx = 1 m")
    b.set_ylabel("p / max |p| in the window")
    b.set_title(f"(b) the unstable mode: predicted wavelength 2π/k* = {2 * np.pi / k_star:.2f} dx "
                f"(σ(k) peaks at k*)", fontsize=9)
    b.set_ylim(-1.1, 1.7)
    b.legend(fontsize=6.5, loc="upper center")
    b.grid(alpha=0.3)
    fig.tight_layout()
    harness.save_figure(fig, out / "failure_cfl.png")
    return dict(kernel=kernel, h_ratio=h_ratio, predicted_limit=limit, steps=steps, n=n,
                predicted_unstable_wavelength_dx=2 * np.pi / k_star, runs=res)


def mode_h_ratio(out: Path, dx=0.2, cfl=0.5) -> dict:
    plt = harness.pyplot()
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    rows = []
    colours = dict(zip(KERNELS, ["tab:blue", "tab:orange", "tab:green", "tab:red"]))
    refused = {}
    for name, k in KERNELS.items():
        h_min = 1.0 / k.support
        hs = np.linspace(h_min * 1.001, 2.6, 300)
        a.plot(hs, [stability.gradient_moment(k, h) for h in hs], color=colours[name], label=name)
        a.axvline(h_min, color=colours[name], ls=":", lw=0.8)
        try:
            SolverConfig(dx=dx, h_ratio=0.99 * h_min, kernel=name).validate()
            refused[name] = None
        except ConfigError as e:
            refused[name] = str(e)
        for f in (1.05, 1.2, 1.5, 2.0, 2.6, 3.2, 4.0):
            hr = round(f * h_min, 4)
            if hr > 2.6:
                continue
            m = one_way.run(dx=dx, h_ratio=hr, kernel=name, cfl=cfl).metrics
            rows.append(dict(kernel=name, h_ratio=hr, gradient_moment=stability.gradient_moment(k, hr),
                             rms_error_rel=m["rms_error_rel"], max_error_rel=m["max_error_rel"],
                             neighbours=m["neighbours_per_particle"]))
        mine = [r for r in rows if r["kernel"] == name]
        b.semilogy([r["h_ratio"] for r in mine], [r["rms_error_rel"] for r in mine], "o-", color=colours[name],
                   label=name)
    lo = min(1.0 / k.support for k in KERNELS.values())
    for ax in (a, b):
        ax.axvspan(0.0, lo, color="0.85", zorder=0)
        ax.set_xlim(0.25, 2.65)
        ax.set_xlabel("h / dx")
        ax.grid(alpha=0.3)
    a.text(0.27, 0.1, "refused:\nsupport\n< dx\n(all)", fontsize=7, transform=a.get_xaxis_transform())
    a.set_ylim(0.0, 1.3)
    a.set_ylabel("M1 = long-wave phase speed / c0")
    a.set_title("(a) lattice gradient moment; dotted: each kernel's refusal bound", fontsize=10)
    a.legend(fontsize=8)
    b.set_ylabel("one-way rms error / pA")
    b.set_title(f"(b) one-way scene, dx = {dx:g} m, CFL {cfl:g}", fontsize=10)
    b.legend(fontsize=8)
    fig.tight_layout()
    harness.save_figure(fig, out / "failure_h_ratio.png")
    return dict(dx=dx, cfl=cfl, refused_message_at_0_99_bound=refused, rows=rows)


def mode_jitter(out: Path, curves=None, jitters=(0.0, 0.05, 0.1, 0.2, 0.3, 0.4), seeds=(0, 1, 2), dx=0.2,
                limit_h_ratios=(1.0, 1.3, 2.0), tube_n=200, tube_steps=4000) -> dict:
    plt = harness.pyplot()
    curves = curves or CURVES
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    err = {}
    for label, extra in curves.items():
        rows = []
        for j in jitters:
            e = [run_scene(one_way.scene(), SolverConfig(dx=dx, **extra), jitter=j, seed=s).metrics["rms_error_rel"]
                 for s in seeds]
            rows.append(dict(jitter=j, rms_error_rel=e, mean=float(np.mean(e))))
        err[label] = rows
        a.errorbar(jitters, [r["mean"] for r in rows],
                   yerr=[[r["mean"] - min(r["rms_error_rel"]) for r in rows],
                         [max(r["rms_error_rel"]) - r["mean"] for r in rows]], fmt="o-", capsize=3, label=label)
    a.set_xlabel("jitter (fraction of dx, uniform in [-j, j])")
    a.set_ylabel("one-way rms error / pA")
    a.set_title(f"(a) one-way scene, cubic, h = 2 dx, dx = {dx:g} m; mean, min-max of {len(seeds)} seeds",
                fontsize=9)
    a.grid(alpha=0.3)
    a.legend(fontsize=8)
    limits = []
    k = get_kernel("cubic")
    for hr, colour in zip(limit_h_ratios, ["tab:purple", "tab:blue", "tab:green"]):
        for j in jitters:
            for s in seeds:
                parts = closed_tube.tube_particles(tube_n, 1.0, h_ratio=hr, jitter=j, seed=s)
                pred = stability.operator_max_stable_cfl(parts.x, parts.volume, k, hr, parts.free)
                f = find_limit(closed_tube.run, 1e-4, kernel="cubic", h_ratio=hr, n_steps=tube_steps, n=tube_n,
                               jitter=j, seed=s, record=False)
                limits.append(dict(h_ratio=hr, jitter=j, seed=s, predicted_operator=pred, **f,
                                   von_neumann=stability.max_stable_cfl(k, hr)))
        mine = [r for r in limits if r["h_ratio"] == hr]
        b.plot([r["jitter"] for r in mine], [r["predicted_operator"] for r in mine], "x", color=colour, ms=7,
               label=f"h/dx = {hr:g}: predicted on the particles")
        b.plot([r["jitter"] for r in mine], [r["found"] for r in mine], "o", mfc="none", color=colour, ms=9,
               label=f"h/dx = {hr:g}: found (runs blow up)")
        b.axhline(stability.max_stable_cfl(k, hr), color=colour, ls="--", lw=0.8)
    b.set_xlabel("jitter (fraction of dx)")
    b.set_ylabel("largest stable CFL")
    b.set_title("(b) cubic: disorder lowers the limit (dashed: uniform-lattice limit)", fontsize=9)
    b.grid(alpha=0.3)
    b.legend(fontsize=6.5)
    fig.tight_layout()
    harness.save_figure(fig, out / "failure_jitter.png")
    return dict(dx=dx, seeds=list(seeds), errors=err, cfl_limits=limits, tube=dict(n=tube_n, steps=tube_steps))


# The fast path searches and builds its weights in float64 whatever the run's precision
# (positions matter only there, once); the searching paths use the run's precision per step.
PRECISION_VARIANTS = {
    "float64": dict(precision="float64"),
    "float32, fast path": dict(precision="float32"),
    "float32, search every step": dict(precision="float32", update="every_step"),
}


def mode_precision(out: Path, offsets=(0.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6), dx=0.2) -> dict:
    plt = harness.pyplot()
    rows = []
    ref = None
    for off in offsets:
        row = dict(offset=off)
        for name, kw in PRECISION_VARIANTS.items():
            try:
                r = run_scene(shifted(one_way.scene(), off), SolverConfig(dx=dx, **kw))
                row[name] = dict(rms_error_rel=r.metrics["rms_error_rel"], max_error_rel=r.metrics["max_error_rel"],
                                 p=r.p, status="ok")
            except SimulationDiverged as e:
                row[name] = dict(status="diverged", failure=str(e), p=None, rms_error_rel=None)
        if off == 0.0:
            ref = row["float64"]["p"]
        for name in PRECISION_VARIANTS:
            p = row[name]["p"]
            row[name]["rms_dev_from_float64_at_0"] = (None if p is None else
                                                      float(np.sqrt(np.mean((p - ref) ** 2)) / 50.0))
        rows.append(row)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    xs = [max(r["offset"], 1.0) for r in rows]
    for name, colour in zip(PRECISION_VARIANTS, ("tab:blue", "tab:green", "tab:red")):
        a.semilogx(xs, [r[name]["rms_error_rel"] if r[name]["rms_error_rel"] is not None else np.nan for r in rows],
                   "o-", color=colour, label=name)
        dev = [r[name]["rms_dev_from_float64_at_0"] for r in rows]
        b.loglog(xs[1:], [d if d else np.nan for d in dev[1:]], "o-", color=colour, label=name)
    ulp = np.array([np.spacing(np.float32(x)) for x in xs[1:]], dtype=np.float64)
    b.loglog(xs[1:], ulp / dx, "k:", lw=1, label="float32 spacing at x, / dx")
    a.set_xlabel("offset of the whole scene (m); 0 drawn at 1")
    a.set_ylabel("rms error / pA vs exact")
    a.set_title(f"(a) one-way scene at x + offset, dx = {dx:g} m", fontsize=10)
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=8)
    b.set_xlabel("offset (m)")
    b.set_ylabel("rms |p - p(float64, offset 0)| / pA")
    b.set_title("(b) what the offset alone changes", fontsize=10)
    b.grid(alpha=0.3, which="both")
    b.legend(fontsize=8)
    fig.tight_layout()
    harness.save_figure(fig, out / "failure_precision.png")
    for r in rows:
        for name in PRECISION_VARIANTS:
            r[name].pop("p")
    return dict(dx=dx, rows=rows)


def _envelope(t, e, width):
    """(centres, min, max) of e over windows of ``width`` in t."""
    edges = np.arange(0.0, t[-1] + width, width)
    idx = np.digitize(t, edges)
    keep = [i for i in np.unique(idx) if np.any(idx == i)]
    return (np.array([t[idx == i].mean() for i in keep]), np.array([e[idx == i].min() for i in keep]),
            np.array([e[idx == i].max() for i in keep]))


def mode_long_run(out: Path, periods=1000, n=100, mode=4, cfls=(1.0, 1.9)) -> dict:
    plt = harness.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    res = []
    for ax, ends in zip(axes, closed_tube.ENDS):
        for cfl, colour in zip(cfls, ["tab:blue", "tab:red"]):
            # steps per period = wavelength / (c0 dt) = (2 n dx / mode) / (cfl h), h = 2 dx
            steps_per_period = 2 * n / mode / (cfl * 2.0)
            theta = 2 * math.pi / steps_per_period  # ω dt of the standing wave (exact dispersion)
            low = 1 - theta**2 / 4
            for prec, ls in (("float64", "-"), ("float32", "--")):
                steps = int(math.ceil(periods * steps_per_period))
                t0 = time.perf_counter()
                r = closed_tube.run(kernel="cubic", h_ratio=2.0, cfl=cfl, n=n, n_steps=steps, initial="standing",
                                    mode=mode, ends=ends, precision=prec, allow_unstable=False,
                                    check_interval=2 * max(1, int(steps_per_period / 8)))
                e = np.array(r.energy) / r.e0
                t = np.array(r.steps) * r.sim.dt / r.period
                tenth = max(1, len(e) // 10)
                res.append(dict(ends=ends, cfl=r.cfl, precision=prec, periods=float(t[-1]), steps=r.sim.n_steps,
                                diverged=r.diverged is not None, energy_min=float(e.min()),
                                energy_max=float(e.max()), energy_last=float(e[-1]),
                                leapfrog_bound_low=low, leapfrog_bound_high=1 / low,
                                mean_last_tenth_minus_first_tenth=float(e[-tenth:].mean() - e[:tenth].mean()),
                                wall_time_s=time.perf_counter() - t0))
                c, lo_, hi_ = _envelope(t, e, 10.0)
                if prec == "float64":
                    ax.fill_between(c, lo_, hi_, color=colour, alpha=0.3, lw=0,
                                    label=f"CFL {cfl:g}, float64: min-max per 10 periods")
                else:
                    ax.plot(c, lo_, ls, color=colour, lw=0.8, label=f"CFL {cfl:g}, float32: same, min and max")
                    ax.plot(c, hi_, ls, color=colour, lw=0.8)
            ax.axhline(low, color=colour, ls=":", lw=1.0, label=f"CFL {cfl:g}: leapfrog bound 1 - (ω dt)²/4")
        ax.set_xlabel("standing-wave periods")
        ax.set_title(f"({'ab'[closed_tube.ENDS.index(ends)]}) {ends} ends, cubic, h = 2 dx, {n} particles, "
                     f"mode {mode}", fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6.5, loc="lower right")
    axes[0].set_ylabel("acoustic energy / initial")
    axes[0].set_ylim(0.9, 1.01)
    fig.suptitle(f"closed tube, no viscosity: the energy stays bounded for {periods} periods", fontsize=9)
    fig.tight_layout()
    harness.save_figure(fig, out / "failure_long_run.png")
    return dict(periods=periods, n=n, mode=mode, kernel="cubic", h_ratio=2.0, runs=res)


def _parse_curve(text: str) -> tuple:
    label, _, rest = text.partition(":")
    extra = {}
    for item in filter(None, rest.split(",")):
        key, _, value = item.partition("=")
        try:
            extra[key.strip()] = json.loads(value)
        except json.JSONDecodeError:
            extra[key.strip()] = value
    return label, extra


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/failure_modes")
    ap.add_argument("--only", nargs="+", choices=MODES, default=list(MODES), help="modes to run (default: all)")
    ap.add_argument("--curve", action="append", default=[], metavar="LABEL:key=value,...",
                    help="extra jitter-study curve with these SolverConfig fields")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    out = harness.output_dir(args.out)
    path = out / "failure_modes.json"
    data = json.loads(path.read_text()) if path.exists() else {}
    curves = dict(CURVES, **dict(_parse_curve(c) for c in args.curve))
    head = harness.header(NAME, argv)
    for m in args.only:
        t0 = time.perf_counter()
        fn = globals()[f"mode_{m}"]
        data[m] = fn(out, curves=curves) if m == "jitter" else fn(out)
        data[m]["wall_time_s"] = time.perf_counter() - t0
        data[m]["run"] = {k: head[k] for k in ("commit", "date", "command")}  # modes of earlier runs keep theirs
        print(f"{m}: {data[m]['wall_time_s']:.1f} s -> {out}/failure_{m}.png", flush=True)
    data.pop("versions", None)  # written before the header had them
    data.pop("header", None)
    harness.write_json(path, data, head)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
