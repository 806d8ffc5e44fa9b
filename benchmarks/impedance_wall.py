"""Plane-wave reflection from an impedance wall against angle and impedance: measured R(θ) and the exact one.

Runs ``scenarios/impedance_wall.py`` (a plane-wave packet at 20 points per wavelength; R the ratio of the
reflected packet's carrier amplitude to a rigid-wall run's) for Z = 0.2, 0.5, 1, 2, 5, 20 (units of ρ0 c0) and
θ = 0, 30, 45, 60 degrees: at normal incidence a 1D tube with the tube's method (cubic spline, h = 2 dx,
CFL 1, linear rates), at an angle the 2D lattice periodic along the wall with the 2D scenes' method (h = 1.3 dx,
gradient correction, CFL 1.8). Exact: R(θ) = (Z cos θ - 1)/(Z cos θ + 1). Each point is run with the wall as
built (``final``: in 1D the characteristic ghosts of solver/characteristic_walls.py; in 2D the moving mirror
of solver/impedance_walls.py and its release dual, with the wall's slope in the ghosts and the wall value from
three time levels) and, for the record of the choice, with the characteristic ghosts in 2D too
(``characteristic``), with their delay at c0 instead of the scheme's phase speed (``characteristic_c0``, 1D),
with the moving mirror and its release dual for every Z (``moving_mirror``, the wall as first built), with the plain mirrors and the trapezoidal wall value (``plain``: the moving rigid
mirror u_g,n = 2 v_w - u_m,n with p mirrored evenly, and its release dual), and with the slope but the
trapezoid (``slope_trapezoid``).

Writes OUT/impedance_wall.json (command, commit, every point) and the chart --figure (default
OUT/impedance_wall.png): (a) measured and exact R against θ, one line per Z; (b) |R - R_exact| with the goals
(1e-3 at normal incidence, 5e-3 up to 60 degrees).

    python -m benchmarks.impedance_wall --out docs/data/impedance_wall --figure docs/figures/impedance_wall.png
"""

import sys
import time

from benchmarks import harness
from scenarios import impedance_wall
from warp_acoustics.model.boundaries import reflection_exact
from warp_acoustics.solver import characteristic_walls, impedance_walls

NAME = "impedance_wall"
IMPEDANCES = (0.2, 0.5, 1.0, 2.0, 5.0, 20.0)
ANGLES = (0.0, 30.0, 45.0, 60.0)
GOAL_NORMAL, GOAL_OBLIQUE = 1e-3, 5e-3
INF = float("inf")
CHAR, MOVING, BUILT = {1: INF, 2: INF}, {1: 0.0, 2: 0.0}, {1: INF, 2: 0.0}
QUADRATIC, TRAPEZOID = (0.375, 0.75, -0.125), (0.5, 0.5, 0.0)
#: (name, CHARACTERISTIC_UP_TO in 1D and 2D, SLOPE, TIME_WEIGHTS of solver/impedance_walls.py, DELAY_PPW of
#: solver/characteristic_walls.py, the angles run)
VARIANTS = (("final", BUILT, True, QUADRATIC, 20.0, ANGLES),
            ("characteristic", CHAR, True, QUADRATIC, 20.0, ANGLES[1:]),
            ("characteristic_c0", CHAR, True, QUADRATIC, None, ANGLES[:1]),
            ("moving_mirror", MOVING, True, QUADRATIC, 20.0, ANGLES),
            ("plain", MOVING, False, TRAPEZOID, 20.0, ANGLES),
            ("slope_trapezoid", MOVING, True, TRAPEZOID, 20.0, ANGLES))


def point(z: float, angle: float) -> dict:
    m = impedance_wall.run(impedance=z, angle=angle, progress=False).metrics
    return {"impedance": z, "angle_deg": angle, "reflection_coefficient": m["reflection_coefficient"],
            "reflection_exact": m["reflection_exact"], "reflection_error": m["reflection_error"],
            "reflection_phase_rad": m["reflection_phase_rad"], "ppw_actual": m["ppw_actual"], "dim": m["dim"],
            "n_particles": m["n_particles"], "n_steps": m["n_steps"]}


def sweep(forms: tuple, slope: bool, weights: tuple, delay_ppw, angles: tuple) -> list:
    kept = (impedance_walls.CHARACTERISTIC_UP_TO, impedance_walls.SLOPE, impedance_walls.TIME_WEIGHTS,
            characteristic_walls.DELAY_PPW)
    impedance_walls.CHARACTERISTIC_UP_TO = {1: forms[1], 2: forms[2], 3: forms[2]}
    impedance_walls.SLOPE, impedance_walls.TIME_WEIGHTS, characteristic_walls.DELAY_PPW = slope, weights, delay_ppw
    try:
        rows = []
        for z in IMPEDANCES:
            for a in angles:
                try:
                    rows.append(point(z, a))
                except Exception as e:  # noqa: BLE001 - a variant that diverges is a result
                    rows.append({"impedance": z, "angle_deg": a, "failed": f"{type(e).__name__}: {e}"})
        return rows
    finally:
        (impedance_walls.CHARACTERISTIC_UP_TO, impedance_walls.SLOPE, impedance_walls.TIME_WEIGHTS,
         characteristic_walls.DELAY_PPW) = kept


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/impedance_wall")
    ap.add_argument("--figure", default=None, help="the chart (default OUT/impedance_wall.png)")
    args = ap.parse_args(argv)
    plt = harness.pyplot()
    harness.quiet_warp()
    t0 = time.perf_counter()
    results = {v[0]: sweep(*v[1:]) for v in VARIANTS}
    final = results["final"]
    worst_normal = max(abs(r["reflection_error"]) for r in final if r["angle_deg"] == 0.0 and "failed" not in r)
    worst_oblique = max(abs(r["reflection_error"]) for r in final if "failed" not in r)
    data = {"impedances": IMPEDANCES, "angles_deg": ANGLES, "goals": {"normal": GOAL_NORMAL, "oblique": GOAL_OBLIQUE},
            "methods": {"1D": impedance_wall.METHOD_DEFAULTS_1D, "2D": impedance_wall.METHOD_DEFAULTS_2D},
            "variants": {name: {"characteristic_up_to_z_1d_2d": {str(k): (v if v < INF else "every Z")
                                                                   for k, v in f.items()}, "slope": slope, "time_weights": w, "delay_ppw": ppw,
                                "angles_deg": angles} for name, f, slope, w, ppw, angles in VARIANTS},
            "points": results, "worst_error_normal": worst_normal, "worst_error_up_to_60deg": worst_oblique,
            "elapsed_s": time.perf_counter() - t0}
    out = harness.output_dir(args.out)
    harness.write_json(out / "impedance_wall.json", data, harness.header(NAME, argv, precision="float64"))

    import numpy as np

    fig, ax = plt.subplots(1, 2, figsize=(15, 5), gridspec_kw={"width_ratios": [1.0, 1.0], "wspace": 0.45})
    theta = np.linspace(0.0, 60.0, 121)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, z in enumerate(IMPEDANCES):
        c = colors[k % len(colors)]
        ax[0].plot(theta, [reflection_exact(z, t) for t in theta], "-", color=c, lw=1, label=f"Z = {z:g}: exact")
        rows = [r for r in final if r["impedance"] == z and "failed" not in r]
        ax[0].plot([r["angle_deg"] for r in rows], [r["reflection_coefficient"] for r in rows], "o", color=c,
                   ms=6, label=f"Z = {z:g}: SPH")
        ax[1].semilogy([r["angle_deg"] for r in rows], [max(abs(r["reflection_error"]), 1e-7) for r in rows], "o-",
                       color=c, label=f"Z = {z:g}")
        before = [r for r in results["moving_mirror"] if r["impedance"] == z and "failed" not in r]
        ax[1].semilogy([r["angle_deg"] for r in before], [max(abs(r["reflection_error"]), 1e-7) for r in before], "x",
                       color=c, ms=8, alpha=0.7)
        ch = [r for r in results["characteristic"] if r["impedance"] == z and "failed" not in r]
        ax[1].semilogy([r["angle_deg"] for r in ch], [max(abs(r["reflection_error"]), 1e-7) for r in ch], "s:",
                       color=c, ms=3, alpha=0.5)
    ax[0].set_xlabel("incidence angle θ (degrees)")
    ax[0].set_ylabel("R")
    ax[0].set_title("(a) measured (dots) and exact (lines) R(θ) = (Z cos θ - 1)/(Z cos θ + 1)", fontsize=10)
    ax[0].legend(fontsize=7, ncol=1, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax[1].axhline(GOAL_NORMAL, color="0.3", ls="--", lw=0.8)
    ax[1].axhline(GOAL_OBLIQUE, color="0.5", ls="--", lw=0.8)
    ax[1].set_xlabel("incidence angle θ (degrees)")
    ax[1].set_ylabel("|R - R_exact|")
    ax[1].set_title("(b) |error|: as built (o), moving mirror (x), characteristic (s); goals dashed",
                    fontsize=10)
    ax[1].legend(fontsize=7)
    for a in ax:
        a.grid(alpha=0.3, which="both")
    fig.suptitle("impedance wall, 20 points per wavelength: 0 degrees a 1D tube (h = 2 dx, CFL 1), oblique 2D "
                 "(h = 1.3 dx, correction, CFL 1.8)", fontsize=10)
    fig.subplots_adjust(left=0.05, right=0.98, top=0.86, bottom=0.11)
    figure = args.figure or str(out / "impedance_wall.png")
    harness.save_figure(fig, figure)
    print(f"wrote {out / 'impedance_wall.json'} and {figure} in {data['elapsed_s']:.1f} s")
    for name in results:
        print(name)
        for z in IMPEDANCES:
            print(f"  Z = {z:g}: " + ", ".join(
                f"{r['angle_deg']:g} deg " + (f"{r['reflection_error']:+.2e}" if "failed" not in r else "diverged")
                for r in results[name] if r["impedance"] == z))
    print(f"worst |R - R_exact|: {worst_normal:.2e} at normal incidence (goal {GOAL_NORMAL:g}), {worst_oblique:.2e} "
          f"up to 60 degrees (goal {GOAL_OBLIQUE:g})")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
