"""Which method could bring the room's ten lowest modes within 0.05 % at 20 points per wavelength (2D)?

The room_modes scene's measured frequencies agree with the scheme's own mode
frequencies — the lattice symbol of the SPH gradient (divided by M1 with the
correction) through leapfrog, room_modes.scheme_frequency — to 2e-8
(docs/boundaries.md), so the error of a method can be predicted without a run.
This scans, for the 1 x 0.7 m room at its default dx (20.07 points per
wavelength of the tenth mode), every kernel (cubic, quintic, Wendland C2 and
C4), h = 0.8 ... 3.0 dx in steps of 0.05, with and without the gradient
correction, and CFL from 0.30 to 0.98 of the method's 2D stability limit
(stability.max_stable_cfl); it records the largest |f_scheme / f_exact - 1| of
the ten modes for each, and runs the best method once to confirm the prediction.

Writes --data (default under results/room_modes_methods/; the docs' file: --data
docs/data/room_modes_methods.json) (about half a minute on one loaded core).

    python -m benchmarks.room_modes_methods
"""

import math
import sys
import time

import numpy as np

from benchmarks import harness
from scenarios import room_modes
from warp_acoustics.physics import analytic
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.physics.stability import gradient_moment_nd, max_stable_cfl, symbol_nd

NAME = "room_modes_methods"
LENGTHS = (1.0, 0.7)
C0 = 340.0
KERNELS = ("cubic", "quintic", "wendland_c2", "wendland_c4")
H_RATIOS = tuple(round(0.8 + 0.05 * k, 2) for k in range(45))
FRACTIONS = tuple(round(0.30 + 0.01 * k, 2) for k in range(69))
GOAL = 5e-4


def predicted(kernel: str, h_ratio: float, correction: str, cfl: float, dx: float) -> np.ndarray:
    """f_scheme / f_exact - 1 of the ten lowest modes (room_modes.scheme_frequency, vectorised)."""
    k = get_kernel(kernel)
    modes = analytic.room_mode_frequencies(list(LENGTHS), room_modes.N_MODES, c0=C0)
    theta = np.array([[m["m"] * math.pi / LENGTHS[0] * dx, m["n"] * math.pi / LENGTHS[1] * dx] for m in modes])
    g = np.linalg.norm(symbol_nd(k, h_ratio, 2, theta), axis=1)
    if correction == "kgc":
        g = g / float(gradient_moment_nd(k, h_ratio, 2)[0, 0])
    dt = cfl * h_ratio * dx / C0
    f = 2.0 / dt * np.arcsin(np.minimum(1.0, C0 * dt * g / (2.0 * dx))) / (2 * math.pi)
    return f / np.array([m["f_hz"] for m in modes]) - 1.0


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__)
    ap.add_argument("--data", default="results/room_modes_methods/room_modes_methods.json")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    t0 = time.perf_counter()
    dx = room_modes.room_dx(list(LENGTHS), C0, 20.0)
    rows = []
    for kernel in KERNELS:
        for hr in H_RATIOS:
            for corr in ("none", "kgc"):
                lim = max_stable_cfl(get_kernel(kernel), hr, 2, corr)
                if not (np.isfinite(lim) and lim > 0):
                    continue
                best = min((float(np.max(np.abs(predicted(kernel, hr, corr, f * lim, dx)))), f) for f in FRACTIONS)
                rows.append({"kernel": kernel, "h_ratio": hr, "correction": corr, "cfl_limit": lim,
                             "best_fraction_of_limit": best[1], "best_cfl": best[1] * lim,
                             "max_rel_error_predicted": best[0]})
    rows.sort(key=lambda r: r["max_rel_error_predicted"])
    top = rows[0]
    scene_method = {"kernel": "cubic", "h_ratio": 1.3, "correction": "kgc", "cfl": room_modes.default_cfl(2)}
    check = {}
    for name, m in (("best", dict(kernel=top["kernel"], h_ratio=top["h_ratio"], correction=top["correction"],
                                  cfl=math.floor(1000 * top["best_cfl"]) / 1000)), ("scene", scene_method)):
        r = room_modes.run(formulation="linear", **m)
        check[name] = {**m, "predicted_max_rel_error": float(np.max(np.abs(predicted(
            m["kernel"], m["h_ratio"], m["correction"], m["cfl"], dx)))),
            "measured_max_rel_error": r.metrics["max_mode_rel_error"],
            "measured_vs_scheme": r.metrics["max_mode_scheme_rel_error"], "n_particles": r.metrics["n_particles"]}
    data = {"room": LENGTHS, "dx": dx, "goal": GOAL, "n_methods": len(rows),
            "n_meeting_goal": sum(r["max_rel_error_predicted"] <= GOAL for r in rows),
            "best_per_kernel": {k: next(r for r in rows if r["kernel"] == k) for k in KERNELS},
            "top": rows[:20], "checked_runs": check, "elapsed_s": time.perf_counter() - t0}
    harness.write_json(args.data, data, harness.header(NAME, argv, precision="float64"))
    print(f"wrote {args.data} in {data['elapsed_s']:.1f} s; {data['n_meeting_goal']} of {len(rows)} methods "
          f"predicted within {GOAL:g}")
    for k, r in data["best_per_kernel"].items():
        print(f"  best {k}: h = {r['h_ratio']:g} dx, {r['correction']}, CFL {r['best_cfl']:.4g} "
              f"({r['best_fraction_of_limit']:g} of the limit): {r['max_rel_error_predicted']:.3e}")
    for name, c in check.items():
        print(f"  run ({name}): predicted {c['predicted_max_rel_error']:.4e}, measured "
              f"{c['measured_max_rel_error']:.4e} (vs scheme {c['measured_vs_scheme']:.1e})")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
