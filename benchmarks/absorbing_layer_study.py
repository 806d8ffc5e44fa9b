"""Reflection coefficient of the absorbing layer against points per wavelength, thickness and profile.

Runs scenarios/absorbing_layer.py (a tone burst at normal incidence, 1D; the
reflection measured against a long-tube run of the same method) with the
default method (cubic spline, h = 2 dx, CFL 1.0, float64) over

* profile: order 1, 2, 3 x strength 2, 3, 4, 6, 8 at 20 points per wavelength
  and thicknesses 1 and 2 wavelengths;
* points per wavelength 10 ... 40 x thickness 0.5 ... 2 wavelengths with the
  default profile;
* the same ppw sweep at one wavelength with h = 1.3 dx (the paper's ratio).

Writes --data (with the command, commit and device) and --figure (default under results/absorbing_layer_study/;
the docs' files: --data docs/data/absorbing_layer.json --figure docs/figures/absorbing_layer.png) (well under a minute on one CPU core).

    python -m benchmarks.absorbing_layer_study
"""

from __future__ import annotations

import sys
import time

import numpy as np

from benchmarks import harness
from scenarios import absorbing_layer
from warp_acoustics.model.boundaries import DEFAULT_ORDER, DEFAULT_STRENGTH, DEFAULT_THICKNESS_WAVELENGTHS

ORDERS = (1.0, 2.0, 3.0)
STRENGTHS = (2.0, 3.0, 4.0, 5.0, 6.0, 8.0)
PPWS = (10.0, 15.0, 20.0, 30.0, 40.0)
THICKNESSES = (0.5, 1.0, 1.5, 2.0)
DX = 0.05
NAME = "absorbing_layer_study"


def point(**kw) -> dict:
    # the sweep goes down to 10 points per wavelength, below run_scene's resolution limit, on purpose
    m = absorbing_layer.run(dx=DX, allow_under_resolved=True, **kw).metrics
    return {**kw, "reflection_coefficient": m["reflection_coefficient"], "reflection_rms_rel": m["reflection_rms_rel"],
            "n_particles": m["n_particles"], "n_steps": m["n_steps"]}


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__)
    ap.add_argument("--figure", default="results/absorbing_layer_study/absorbing_layer.png")
    ap.add_argument("--data", default="results/absorbing_layer_study/absorbing_layer.json")
    args = ap.parse_args(argv)
    plt = harness.pyplot()
    harness.quiet_warp()
    t0 = time.perf_counter()
    profile = [point(ppw=20.0, thickness=th, order=o, strength=s) for th in (1.0, 1.5, 2.0) for o in ORDERS
               for s in STRENGTHS]
    resolution = [point(ppw=n, thickness=th) for th in THICKNESSES for n in PPWS]
    paper_h = [point(ppw=n, thickness=1.0, h_ratio=1.3) for n in PPWS]
    data = {
        "method": {"kernel": "cubic", "h_ratio": 2.0, "cfl": 1.0, "precision": "float64", "dx": DX},
        "defaults": {"order": DEFAULT_ORDER, "strength": DEFAULT_STRENGTH,
                     "thickness_wavelengths": DEFAULT_THICKNESS_WAVELENGTHS},
        "profile_sweep": profile, "resolution_sweep": resolution, "paper_h_ratio_sweep": paper_h,
        "elapsed_s": time.perf_counter() - t0,
    }
    harness.write_json(args.data, data, harness.header(NAME, argv, precision="float64"))

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for th, ls in ((1.0, "-"), (1.5, "--"), (2.0, ":")):
        for o, color in zip(ORDERS, ("tab:blue", "tab:orange", "tab:green")):
            rows = [r for r in profile if r["thickness"] == th and r["order"] == o]
            a.semilogy([r["strength"] for r in rows], [r["reflection_coefficient"] for r in rows], ls, marker="o",
                       color=color, label=f"order {o:g}, {th:g} wavelength(s)")
    a.semilogy(STRENGTHS, np.exp(-2 * np.asarray(STRENGTHS)), color="k", lw=0.8, label="exp(-2 strength)")
    a.axhline(1e-3, color="0.5", lw=0.8)
    a.set_xlabel("strength (one-way attenuation exponent)")
    a.set_ylabel("reflection coefficient")
    a.set_title("(a) profile, 20 points per wavelength", fontsize=10)
    a.legend(fontsize=7)
    a.grid(alpha=0.3, which="both")
    for th in THICKNESSES:
        rows = [r for r in resolution if r["thickness"] == th]
        b.loglog([r["ppw"] for r in rows], [r["reflection_coefficient"] for r in rows], marker="o",
                 label=f"{th:g} wavelength(s)")
    b.loglog(PPWS, [r["reflection_coefficient"] for r in paper_h], "k--", marker="s",
             label="1 wavelength, h = 1.3 dx")
    b.axhline(1e-3, color="0.5", lw=0.8)
    b.set_xlabel("points per wavelength")
    b.set_ylabel("reflection coefficient")
    b.set_title(f"(b) default profile (order {DEFAULT_ORDER:g}, strength {DEFAULT_STRENGTH:g})", fontsize=10)
    b.legend(fontsize=7)
    b.grid(alpha=0.3, which="both")
    fig.suptitle("absorbing layer at normal incidence (1D): cubic spline, h = 2 dx, CFL 1", fontsize=10)
    fig.tight_layout()
    harness.save_figure(fig, args.figure)
    print(f"wrote {args.data} and {args.figure} in {data['elapsed_s']:.1f} s")
    for th in THICKNESSES:
        rows = [r for r in resolution if r["thickness"] == th]
        print(f"thickness {th:g}: " + ", ".join(f"{r['ppw']:g} ppw {r['reflection_coefficient']:.2e}" for r in rows))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
