"""R and T errors of each interface form against the impedance ratio Z2/Z1 and against the resolution.

Runs scenarios.interface (1D tone burst from air into medium 2) for every form
in step_kernels.INTERFACE_FORMS:

* impedance sweep: Z2/Z1 from 1e-3 to 1e4 by ρ2 (c2 = c1, so the wavelength is
  the same on both sides), at ``--ppw`` points per wavelength;
* resolution sweep: points per wavelength ``--ppw-sweep`` at Z2/Z1 = 4 and 0.1;
* air -> water: ρ2 = 1000 kg/m^3, c2 = 1480 m/s (Z2/Z1 = 3596), at ``--ppw`` in air.

Each row has the free least-squares fit (R, T; packet delay and carrier phase
free) and the fit against the scheme's own incident wave (the same run with
medium 1 everywhere: "vs scheme", which removes the propagation error both
share; T that way only where c2 = c1). A run the energy guard stops is listed
as diverged. Writes ``interface_study.json`` (rows, command, commit, device) to
``--out`` and the chart ``interface_study.png`` to ``--figure``.

    python -m benchmarks.interface_study --out docs/data --figure docs/figures/interface_study.png
"""

from __future__ import annotations

import sys
import time

import numpy as np

from benchmarks import harness
from scenarios import interface as scene_mod
from warp_acoustics.solver.step_kernels import INTERFACE_FORMS
from warp_acoustics.errors import SimulationDiverged

NAME = "interface_study"
KEYS = ("reflection_coefficient", "transmission_coefficient", "R_exact", "T_exact", "R_error", "T_error",
        "reflection_coefficient_vs_scheme", "transmission_coefficient_vs_scheme", "R_error_vs_scheme",
        "T_error_vs_scheme", "rms_error_rel_left", "rms_error_rel_right", "max_error_near_interface_rel",
        "max_error_near_interface_rel_end", "max_error_near_interface_vs_scheme_rel", "n_particles", "n_steps",
        "wall_time_s")


def one(form, rho2, c2, ppw, sweep):
    kw = dict(interface_form=form, rho2=rho2, c2=c2, ppw=ppw)
    row = dict(sweep=sweep, interface_form=form, rho2=rho2, c2=c2, ppw=ppw,
               impedance_ratio=rho2 * c2 / (scene_mod.DEFAULTS["rho1"] * scene_mod.DEFAULTS["c1"]))
    try:
        m = scene_mod.run(**kw).metrics
        row.update(status="ok", **{k: m.get(k) for k in KEYS})
    except SimulationDiverged as e:
        row.update(status="diverged", failure=str(e))
    return row


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/interface_study")
    ap.add_argument("--figure", default=None, help="chart path (default: OUT/interface_study.png)")
    ap.add_argument("--forms", nargs="+", default=list(INTERFACE_FORMS))
    ap.add_argument("--ppw", type=float, default=40.0)
    ap.add_argument("--ratios", type=float, nargs="+", default=list(np.logspace(-3, 4, 15)))
    ap.add_argument("--ppw-sweep", type=float, nargs="+", default=[10.0, 20.0, 40.0, 80.0])
    args = ap.parse_args(argv)
    harness.quiet_warp()
    out = harness.output_dir(args.out)
    rho1, c1 = scene_mod.DEFAULTS["rho1"], scene_mod.DEFAULTS["c1"]
    rows = []
    t0 = time.perf_counter()

    def show(r):
        if r["status"] != "ok":
            print(f"{r['sweep']:>10} {r['interface_form']:>10} Z2/Z1 {r['impedance_ratio']:9.3g} ppw {r['ppw']:5.0f}  "
                  f"diverged", flush=True)
            return
        vs = lambda v: f"{v:9.2e}" if v is not None else "        -"  # noqa: E731
        print(f"{r['sweep']:>10} {r['interface_form']:>10} Z2/Z1 {r['impedance_ratio']:9.3g} ppw {r['ppw']:5.0f}  "
              f"|dR| {r['R_error']:9.2e} |dT| {r['T_error']:9.2e}  vs scheme {vs(r['R_error_vs_scheme'])} "
              f"{vs(r['T_error_vs_scheme'])}  near {r['max_error_near_interface_rel']:9.2e} "
              f"(vs scheme {r['max_error_near_interface_vs_scheme_rel']:9.2e})", flush=True)

    for form in args.forms:
        for z in args.ratios:
            rows.append(one(form, rho1 * z, c1, args.ppw, "impedance"))
            show(rows[-1])
        for z in (4.0, 0.1):
            for ppw in args.ppw_sweep:
                rows.append(one(form, rho1 * z, c1, ppw, f"ppw_Z{z:g}"))
                show(rows[-1])
        rows.append(one(form, 1000.0, 1480.0, args.ppw, "air_water"))
        show(rows[-1])
    head = harness.header(NAME, argv)
    meta = dict(method=dict(scene_mod.METHOD_DEFAULTS), wall_time_s=time.perf_counter() - t0)
    harness.write_json(out / "interface_study.json", dict(meta, rows=rows), head)
    chart(rows, dict(meta, commit=head["commit"]), args.figure or str(out / "interface_study.png"), args.ppw)
    return 0


def chart(rows, meta, path, ppw):
    plt = harness.pyplot()
    forms = list(dict.fromkeys(r["interface_form"] for r in rows))
    colours = dict(zip(INTERFACE_FORMS, ["tab:grey", "tab:orange", "tab:blue", "tab:red"]))
    fig, ax = plt.subplots(2, 2, figsize=(13, 9))
    for form in forms:
        c = colours.get(form, "k")
        imp = [r for r in rows if r["sweep"] == "impedance" and r["interface_form"] == form]
        for k, key in enumerate(("R", "T")):
            ok = [r for r in imp if r["status"] == "ok"]
            z = [r["impedance_ratio"] for r in ok]
            ax[0, k].loglog(z, [max(r[f"{key}_error"], 1e-7) for r in ok], "o-", color=c, label=f"{form}: free fit")
            zv = [r["impedance_ratio"] for r in ok if r[f"{key}_error_vs_scheme"] is not None]
            ax[0, k].loglog(zv, [max(r[f"{key}_error_vs_scheme"], 1e-7) for r in ok
                                 if r[f"{key}_error_vs_scheme"] is not None], "s--", ms=4, color=c, mfc="none",
                            label=f"{form}: vs scheme")
            bad = [r["impedance_ratio"] for r in imp if r["status"] != "ok"]
            if bad:
                ax[0, k].loglog(bad, [3.0] * len(bad), "x", color=c, ms=9, mew=2, label=f"{form}: diverged")
        for k, zt in enumerate(("4", "0.1")):
            res = [r for r in rows if r["sweep"] == f"ppw_Z{zt}" and r["interface_form"] == form and r["status"] == "ok"]
            if res:
                ax[1, k].loglog([r["ppw"] for r in res], [max(r["R_error_vs_scheme"], 1e-12) for r in res], "o-",
                                color=c, label=f"{form}: |R - R_exact| vs scheme")
                ax[1, k].loglog([r["ppw"] for r in res], [max(r["T_error_vs_scheme"], 1e-12) for r in res], "s--",
                                color=c, mfc="none", label=f"{form}: |T - T_exact| vs scheme")
    for k, key in enumerate(("R", "T")):
        ax[0, k].axhline(1e-3, color="k", lw=0.8, ls=":")
        ax[0, k].axvspan(0.1, 10.0, color="tab:green", alpha=0.08)
        ax[0, k].set_ylim(1e-7, 10.0)  # Z2/Z1 = 1 (no interface) gives round-off: drawn at the floor
        ax[0, k].set_xlabel("Z2 / Z1 (by rho2; c2 = c1)")
        ax[0, k].set_ylabel(f"|{key} - {key}_exact|")
        ax[0, k].set_title(f"({'ab'[k]}) {key} error at {ppw:g} points per wavelength (x: diverged)")
        ax[0, k].legend(fontsize=7, ncol=2)
    for k, zt in enumerate(("4", "0.1")):
        ax[1, k].axhline(1e-3, color="k", lw=0.8, ls=":")
        ax[1, k].set_xlabel("points per wavelength")
        ax[1, k].set_ylabel("error")
        ax[1, k].set_title(f"({'cd'[k]}) against resolution, Z2/Z1 = {zt}")
        ax[1, k].legend(fontsize=7)
    m = meta["method"]
    fig.suptitle(f"Interface forms: cubic, h = {m['h_ratio']:g} dx, correction {m['correction']}, CFL {m['cfl']:g} "
                 f"(of the faster medium), commit {meta['commit']}")
    fig.tight_layout()
    harness.save_figure(fig, path, dpi=110)


if __name__ == "__main__":
    sys.exit(harness.main(main))
