"""What density diffusion costs: amplitude loss, front overshoot and time against its coefficient delta.

Cubic spline h = 1.3 dx with the gradient correction and linearised rates at
dx = 0.05 m and CFL 1.5 (stable for every delta here in both forms), on both
scenes, for delta in 0 ... 0.2 and both forms. The Laplacian (Molteni) form is
predicted to damp the one-way wave as exp(-alpha x), alpha = delta h M1 k^2 / 2
(M1 = 1 with the correction); the fitted amplitude over the smooth region is
then the mean of exp(-alpha x) over it. Writes --data and --figure (default under
results/diffusion_cost/; the docs' files: --data docs/data/diffusion_cost.json --figure docs/figures/diffusion_cost.png) (about half a minute).

    python -m benchmarks.diffusion_cost
"""

from __future__ import annotations

import sys

import numpy as np

from benchmarks import harness
from scenarios import counter_propagating, one_way
from warp_acoustics.analysis.metrics import wave_regions

NAME = "diffusion_cost"

DELTAS = (0.0, 0.01, 0.02, 0.05, 0.1, 0.2)
BASE = dict(kernel="cubic", h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.5, dx=0.05)


def predicted_laplacian_loss(delta: float) -> float:
    """1 - mean exp(-alpha x) over the one-way scene's smooth region, alpha = delta h k^2 / 2."""
    sc = one_way.scene()
    k = sc.zones[0].omega / sc.medium.c0
    alpha = delta * BASE["h_ratio"] * BASE["dx"] * k**2 / 2
    x = np.linspace(0, sc.x_max, 20001)
    smooth = wave_regions(x, sc.t_end, sc.zones, sc.medium.c0, sc.physical)["smooth"]
    return float(1.0 - np.mean(np.exp(-alpha * x[smooth])))


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__)
    ap.add_argument("--figure", default="results/diffusion_cost/diffusion_cost.png")
    ap.add_argument("--data", default="results/diffusion_cost/diffusion_cost.json")
    args = ap.parse_args(argv)
    plt = harness.pyplot()
    harness.quiet_warp()
    rows = []
    for mod in (one_way, counter_propagating):
        for form in ("antuono", "molteni"):
            for delta in DELTAS:
                if delta == 0.0 and form == "molteni":
                    continue
                walls = []
                for _ in range(3):
                    zones = dict(zones="driven") if mod is counter_propagating else {}  # the paper's, as published
                    m = mod.run(diffusion=delta, diffusion_form=form, **BASE, **zones).metrics
                    walls.append(m["wall_time_s"])
                row = dict(scene=mod.NAME, form=form if delta else "none", delta=delta,
                           amplitude_error_rel=m["amplitude_error_rel"], phase_error_rad=m["phase_error_rad"],
                           rms_error_rel=m["rms_error_rel"], rms_error_rel_smooth=m["rms_error_rel_smooth"],
                           front_overshoot_rel=m["front_overshoot_rel"], wall_time_s=min(walls),
                           predicted_laplacian_loss=predicted_laplacian_loss(delta) if mod is one_way else None)
                rows.append(row)
                print(f"{mod.NAME:19s} {row['form']:8s} delta {delta:5.2f}: amplitude {row['amplitude_error_rel']:+.2e}"
                      f"  smooth rms {row['rms_error_rel_smooth']:.2e}  rms {row['rms_error_rel']:.2e}  front "
                      f"{row['front_overshoot_rel']:.2e}  wall {row['wall_time_s']:.3f} s"
                      + (f"  (Laplacian loss predicted {row['predicted_laplacian_loss']:.2e})"
                         if mod is one_way and delta else ""), flush=True)
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.2))
    for scene, ls in (("one_way", "-"), ("counter_propagating", "--")):
        for form, colour in (("antuono", "tab:blue"), ("molteni", "tab:red")):
            sel = [r for r in rows if r["scene"] == scene and r["form"] == form]
            d = [r["delta"] for r in sel]
            ax[0].loglog(d, [abs(r["amplitude_error_rel"]) for r in sel], ls + "o", color=colour, ms=4,
                         label=f"{scene}, {form}")
            ax[1].loglog(d, [r["rms_error_rel_smooth"] for r in sel], ls + "o", color=colour, ms=4,
                         label=f"{scene}, {form}")
            ax[2].semilogx(d, [r["front_overshoot_rel"] for r in sel], ls + "o", color=colour, ms=4,
                           label=f"{scene}, {form}")
        base = [r for r in rows if r["scene"] == scene and r["form"] == "none"][0]
        ax[1].axhline(base["rms_error_rel_smooth"], color="0.4", ls=ls, lw=0.8, label=f"{scene}, no diffusion")
        ax[2].axhline(base["front_overshoot_rel"], color="0.4", ls=ls, lw=0.8, label=f"{scene}, no diffusion")
    d = np.array([x for x in DELTAS if x > 0])
    ax[0].loglog(d, [predicted_laplacian_loss(x) for x in d], "k:", label="Laplacian, predicted (one_way)")
    ax[0].set_ylabel("|fitted amplitude / pA - 1|")
    ax[1].set_ylabel("smooth-region rms error / p_ref")
    ax[2].set_ylabel("front overshoot / p_ref")
    for a, t in zip(ax, ("(a) amplitude loss", "(b) error away from the fronts", "(c) front overshoot")):
        a.set_xlabel("diffusion coefficient delta")
        a.set_title(t + " (cubic 1.3 KGC linear, dx 0.05, CFL 1.5)", fontsize=9)
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=6)
    fig.tight_layout()
    harness.save_figure(fig, args.figure, dpi=110)
    harness.write_json(args.data, {"base": BASE, "rows": rows}, harness.header(NAME, argv, precision="float64"))
    print(f"wrote {args.figure}, {args.data}")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
