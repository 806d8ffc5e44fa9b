"""Reflection coefficient of the absorbing layer in 2D against incidence angle, points per wavelength and thickness.

Runs ``scenarios/absorbing_layer.py --dim 2`` (a plane-wave packet, periodic
along the layer; the reflection measured against a layer-free long run of the
same method) with the method of the 1D study (cubic spline, h = 2 dx, CFL 1,
float64, dx = 0.05 m) over

* angle 0 ... 75 degrees at 20 points per wavelength, for the graded damping
  layer (``--absorber damping``: the default 1.5 wavelengths, order 3, strength
  4, and a thicker, weaker one) and the split-field PML (``--absorber pml``);
* points per wavelength 10 ... 40 at 45 degrees;
* thickness 1 ... 4 wavelengths at 45 degrees and 20 points per wavelength;
* the angle sweep of the default damping layer and PML again with the 2D scenes'
  method (h = 1.3 dx, gradient correction, linear rates; CFL 1.0: at 1.5 both
  absorbers diverged at 60 and 75 degrees in this tube), the tube closed
  by rigid walls outside the layer (``--closed``: a cut open end is unstable with
  the correction).

Writes --data (command, commit, every point) and --figure (default under results/absorbing_layer_angle_study/;
the docs' files: --data docs/data/absorbing_layer_2d.json --figure docs/figures/absorbing_layer_2d.png) (a few minutes on one loaded CPU core).

    python -m benchmarks.absorbing_layer_angle_study
"""

import sys
import time

from benchmarks import harness
from scenarios import absorbing_layer

NAME = "absorbing_layer_angle_study"

DX = 0.05
ANGLES = (0.0, 15.0, 30.0, 45.0, 60.0, 75.0)
PPWS = (10.0, 15.0, 20.0, 30.0, 40.0)
THICKNESSES = (1.0, 1.5, 2.0, 3.0, 4.0)
#: (absorber, thickness in wavelengths, order, strength)
LAYERS = (("damping", 1.5, 3.0, 4.0), ("damping", 3.0, 3.0, 2.0), ("pml", 1.5, 3.0, 4.0), ("pml", 1.5, 3.0, 6.0),
          ("pml", 1.0, 3.0, 6.0))
KGC = dict(h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.0, closed=True)


def point(**kw) -> dict:
    m = absorbing_layer.run(dx=DX, dim=2, **kw).metrics
    prm = m["scene_params"]
    return {**kw, "ppw_actual": prm["ppw_actual"], "reflection_coefficient": m["reflection_coefficient"],
            "reflection_rms_rel": m["reflection_rms_rel"], "n_particles": m["n_particles"], "n_steps": m["n_steps"]}


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__)
    ap.add_argument("--figure", default="results/absorbing_layer_angle_study/absorbing_layer_2d.png")
    ap.add_argument("--data", default="results/absorbing_layer_angle_study/absorbing_layer_2d.json")
    args = ap.parse_args(argv)
    plt = harness.pyplot()
    harness.quiet_warp()
    t0 = time.perf_counter()
    angle = [point(angle=a, absorber=ab, thickness=th, order=o, strength=s) for ab, th, o, s in LAYERS
             for a in ANGLES]
    resolution = [point(angle=45.0, ppw=n, absorber=ab, thickness=th, order=o, strength=s)
                  for ab, th, o, s in (LAYERS[0], LAYERS[2]) for n in PPWS]
    thickness = [point(angle=45.0, absorber=ab, thickness=th, order=3.0, strength=s)
                 for ab, s in (("damping", 2.0), ("damping", 4.0), ("pml", 4.0)) for th in THICKNESSES]
    kgc = [point(angle=a, absorber=ab, thickness=th, order=o, strength=s, **KGC) for ab, th, o, s in
           (LAYERS[0], LAYERS[2]) for a in ANGLES]
    data = {"method": {"kernel": "cubic", "h_ratio": 2.0, "cfl": 1.0, "precision": "float64", "dx": DX},
            "angle_sweep": angle, "resolution_sweep_45deg": resolution, "thickness_sweep_45deg": thickness,
            "angle_sweep_kgc": kgc, "kgc_method": KGC,
            "elapsed_s": time.perf_counter() - t0}
    harness.write_json(args.data, data, harness.header(NAME, argv, precision="float64"))

    fig, ax = plt.subplots(1, 3, figsize=(16, 4.8))
    for ab, th, o, s in LAYERS:
        rows = [r for r in angle if (r["absorber"], r["thickness"], r["order"], r["strength"]) == (ab, th, o, s)]
        ax[0].semilogy([r["angle"] for r in rows], [r["reflection_coefficient"] for r in rows], marker="o",
                       ls="-" if ab == "pml" else "--", label=f"{ab}: {th:g} wavelengths, order {o:g}, strength {s:g}")
    for ab, th, o, s in (LAYERS[0], LAYERS[2]):
        rows = [r for r in kgc if (r["absorber"], r["thickness"]) == (ab, th)]
        ax[0].semilogy([r["angle"] for r in rows], [r["reflection_coefficient"] for r in rows], marker="x", ls=":",
                       color="k" if ab == "pml" else "0.5",
                       label=f"{ab}: {th:g} wavelengths, h = 1.3 dx, correction, CFL 1")
    ax[0].set_xlabel("incidence angle (degrees)")
    ax[0].set_title("(a) angle, 20 points per wavelength", fontsize=10)
    for ab, th, o, s in (LAYERS[0], LAYERS[2]):
        rows = [r for r in resolution if (r["absorber"], r["thickness"], r["order"], r["strength"]) == (ab, th, o, s)]
        ax[1].loglog([r["ppw_actual"] for r in rows], [r["reflection_coefficient"] for r in rows], marker="o",
                     label=f"{ab}: {th:g} wavelengths, order {o:g}, strength {s:g}")
    ax[1].set_xlabel("points per wavelength")
    ax[1].set_title("(b) resolution at 45 degrees", fontsize=10)
    for ab, s in (("damping", 2.0), ("damping", 4.0), ("pml", 4.0)):
        rows = [r for r in thickness if r["strength"] == s and r["absorber"] == ab]
        ax[2].semilogy([r["thickness"] for r in rows], [r["reflection_coefficient"] for r in rows], marker="o",
                       label=f"{ab}: order 3, strength {s:g}")
    ax[2].set_xlabel("layer thickness (wavelengths)")
    ax[2].set_title("(c) thickness at 45 degrees, 20 points per wavelength", fontsize=10)
    for a in ax:
        a.axhline(1e-2, color="0.4", lw=0.8, ls="--")
        a.axhline(1e-3, color="0.6", lw=0.8, ls=":")
        a.set_ylabel("reflection coefficient")
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=7)
    fig.suptitle("absorbing layers in 2D (plane-wave packet): graded damping and split-field PML; cubic spline, "
                 "h = 2 dx, CFL 1; grey dashed: 1e-2, dotted: 1e-3", fontsize=10)
    fig.tight_layout()
    harness.save_figure(fig, args.figure)
    print(f"wrote {args.data} and {args.figure} in {data['elapsed_s']:.1f} s")
    for ab, th, o, s in LAYERS:
        rows = [r for r in angle if (r["absorber"], r["thickness"], r["order"], r["strength"]) == (ab, th, o, s)]
        print(f"{ab} {th:g} wl, order {o:g}, strength {s:g}: " + ", ".join(
            f"{r['angle']:g} deg {r['reflection_coefficient']:.2e}" for r in rows))
    for ab in ("damping", "pml"):
        rows = [r for r in kgc if r["absorber"] == ab]
        print(f"{ab} with the correction: " + ", ".join(
            f"{r['angle']:g} deg {r['reflection_coefficient']:.2e}" for r in rows))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
