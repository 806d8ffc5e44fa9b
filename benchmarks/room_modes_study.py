"""Room-mode frequency errors against points per wavelength and method (2D), and one 3D room.

Runs scenarios/room_modes.py (rigid room 1 x 0.7 m, 3 s record; 3D: 1 x 0.7 x
0.55 m, 1 s) and records, per run, the largest relative error of the ten
lowest modes against f = (c0/2) |(m/Lx, n/Ly[, l/Lz])| and against the scheme's
own mode frequencies (lattice symbol through leapfrog), at 20 ... 50 points per
wavelength of the highest of the ten modes (20 and 40 for the alternatives), for

* the scene's method: cubic spline, h = 1.3 dx, gradient correction, linear
  rates, CFL 1.849 (0.98 of the 2D limit 1.887);
* the same at CFL 1.0 (leapfrog's phase lead then cancels less of the SPH lag);
* cubic spline, h = dx, correction, CFL 1.878 (0.98 of its limit 1.917);
* cubic spline, h = 2 dx, no correction, CFL 1.846 (0.98 of its limit).

Writes --data and --figure (default under results/room_modes_study/; the docs' files: --data
docs/data/room_modes.json --figure docs/figures/room_modes_study.png).

    python -m benchmarks.room_modes_study
"""

import sys
import time

from benchmarks import harness
from scenarios import room_modes

NAME = "room_modes_study"

PPWS = (20.0, 30.0, 40.0, 50.0)
METHODS = (
    ("cubic, h = 1.3 dx, kgc, CFL 1.849 (the scene's)", dict(h_ratio=1.3, correction="kgc", cfl=1.849)),
    ("cubic, h = 1.3 dx, kgc, CFL 1.0", dict(h_ratio=1.3, correction="kgc", cfl=1.0)),
    ("cubic, h = dx, kgc, CFL 1.878", dict(h_ratio=1.0, correction="kgc", cfl=1.878)),
    ("cubic, h = 2 dx, no correction, CFL 1.846", dict(h_ratio=2.0, correction="none", cfl=1.846)),
)


def point(label, method, **scene) -> dict:
    r = room_modes.run(formulation="linear", **method, **scene)
    m = r.metrics
    return {"method": label, **method, **scene, "dx": m["config"]["dx"], "ppw_highest": m["scene_params"]["ppw_highest"],
            "max_mode_rel_error": m["max_mode_rel_error"], "max_mode_scheme_rel_error": m["max_mode_scheme_rel_error"],
            "modes": m["modes"], "n_particles": m["n_particles"], "n_steps": m["n_steps"],
            "wall_time_s": m["wall_time_s"]}


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__)
    ap.add_argument("--figure", default="results/room_modes_study/room_modes_study.png")
    ap.add_argument("--data", default="results/room_modes_study/room_modes.json")
    args = ap.parse_args(argv)
    plt = harness.pyplot()
    harness.quiet_warp()
    t0 = time.perf_counter()
    rows = [point(label, method, ppw=n) for k, (label, method) in enumerate(METHODS) for n in PPWS
            if k == 0 or n in (20.0, 40.0)]
    rows_3d = [point("cubic, h = 1.3 dx, kgc, CFL 1.787 (the scene's in 3D)",
                     dict(METHODS[0][1], cfl=room_modes.default_cfl(3)), lz=0.55, t_end=1.0, ppw=20.0)]
    data = {"room": {"lx": 1.0, "ly": 0.7, "lz_3d": 0.55}, "sweep_2d": rows, "room_3d": rows_3d,
            "elapsed_s": time.perf_counter() - t0}
    harness.write_json(args.data, data, harness.header(NAME, argv, precision="float64"))

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, _ in METHODS:
        sel = [r for r in rows if r["method"] == label]
        ax.loglog([r["ppw_highest"] for r in sel], [r["max_mode_rel_error"] for r in sel], marker="o", label=label)
    ax.axhline(5e-4, color="0.4", ls="--", lw=0.8, label="goal 0.05 %")
    ax.set_xlabel("points per wavelength of the highest of the ten modes")
    ax.set_ylabel("largest |f_measured / f_exact - 1| of the ten lowest modes")
    ax.set_title("rigid room 1 x 0.7 m: mode frequencies (linear rates)", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    harness.save_figure(fig, args.figure)
    print(f"wrote {args.data} and {args.figure} in {data['elapsed_s']:.1f} s")
    for r in rows + rows_3d:
        print(f"{r['method']}, {r['ppw_highest']:.1f} ppw{' (3D)' if 'lz' in r else ''}: max error "
              f"{r['max_mode_rel_error']:.3e}, vs scheme {r['max_mode_scheme_rel_error']:.1e}, N {r['n_particles']}, "
              f"{r['wall_time_s']:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
