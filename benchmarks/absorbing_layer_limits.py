"""What a one-wavelength absorbing layer at 20 points per wavelength reflects, and how far its profile can take it (1D).

The 1D scene (scenarios/absorbing_layer.py: tone burst, h = 2 dx, cubic spline,
CFL 1, dx = 0.05 m) with the layer one wavelength thick, measured as the scene
measures it (max |p - p_ref| over the domain once the burst has gone), and
taken apart:

* where the reflection sits: the largest |p - p_ref| in the middle third of the
  domain (where a wave sent back at c0 would be by t_end) and near the layer, and
  the wavelength (in spacings) of what is near the layer; beside it, from the
  lattice symbol (stability.symbol), the SPH derivative's second branch at the
  burst's frequency: its wavelength and group velocity, for h = 2 dx and 1.3 dx;
* the time step: CFL 1, 0.5, 0.25 (a semi-discrete effect does not change);
* the layer's end: open (the particle set ends), closed by a rigid or a
  pressure-release wall half a spacing beyond the last particle;
* the profile: order 1 ... 4 x strength 2 ... 6, and a profile graded in three
  stages (Profile(2.5, 2.0, terms=((9.3, 1.6), (30.0, 3.0))): a gentle start, a
  steep end), the best found by a search over sums of power laws; the staged
  profile also at later measurement times (domain 15, 18, 24 wavelengths) and
  over points per wavelength x thickness against the default profile.

Writes --data (default results/absorbing_layer_limits/; the docs' file: --data
docs/data/absorbing_layer_limits.json) (about a minute on one loaded core).

    python -m benchmarks.absorbing_layer_limits
"""

import math
import sys
import time

import numpy as np

from benchmarks import harness
from scenarios import absorbing_layer
from warp_acoustics import get_kernel, run_scene
from warp_acoustics.model import presets
from warp_acoustics.model.boundaries import Boundaries, Layer, Profile, Wall
from warp_acoustics.physics.stability import symbol

NAME = "absorbing_layer_limits"
DX = 0.05
STAGED = Profile(2.5, 2.0, terms=((9.3, 1.6), (30.0, 3.0)))
PPWS = (10.0, 15.0, 20.0, 30.0, 40.0)
THICKNESSES = (1.0, 1.5, 2.0)


def measure(profile=None, end="open", cfl=1.0, ppw=20.0, thickness=1.0, domain=12.0) -> dict:
    """The scene's reflection with ``profile`` (None: the default) and the layer's ``end``; its parts."""
    config = presets.solver_config(None, dx=DX, cfl=cfl, allow_under_resolved=True)
    sc = absorbing_layer.scene(DX, ppw=ppw, thickness=thickness, domain=domain)
    lam = ppw * DX
    big_d, d = domain * lam, thickness * lam
    walls = ()
    if end != "open":
        walls = (Wall("rigid" if end == "rigid" else "release", math.floor((big_d + d) / DX + 1e-9) * DX + 0.5 * DX,
                      "high"),)
    sc.boundaries = Boundaries(walls=walls, layers=(Layer(big_d, d, "high", profile or Profile()),))
    sc.x_max = big_d + d
    res = run_scene(sc, config)
    ref = run_scene(absorbing_layer.scene(DX, ppw=ppw, thickness=thickness, domain=domain, layer=False), config)
    inside = (res.x >= 0.0) & (res.x <= big_d)
    x = res.x[inside]
    diff = res.p[inside] - np.interp(x, ref.x, ref.p)
    middle = (x > big_d / 3) & (x < 2 * big_d / 3)
    near = x > big_d - 3 * lam
    seg = diff[near] * np.hanning(int(near.sum()))
    k = np.fft.rfftfreq(seg.size, DX)
    peak = k[1 + int(np.argmax(np.abs(np.fft.rfft(seg))[1:]))]
    return {"reflection_coefficient": float(np.max(np.abs(diff))), "max_in_middle_third": float(np.max(np.abs(
        diff[middle]))), "max_near_layer": float(np.max(np.abs(diff[near]))),
        "wavelength_near_layer_spacings": float(1.0 / peak / DX), "x_of_max_wavelengths": float(
            x[int(np.argmax(np.abs(diff)))] / lam), "n_steps": res.metrics["n_steps"]}


def second_branch(h_ratio: float, ppw: float = 20.0) -> dict:
    """The short-wave root of the lattice symbol at the frequency of ``ppw``: wavelength (spacings), c_g / c0."""
    theta = np.linspace(1e-4, np.pi, 200001)
    g = symbol(get_kernel("cubic"), h_ratio, theta)
    top = int(np.argmax(g))
    target = np.interp(2 * np.pi / ppw, theta, g)
    j = top + int(np.argmin(np.abs(g[top:] - target)))
    slope = np.gradient(g, theta)
    return {"h_ratio": h_ratio, "wavelength_spacings": float(2 * np.pi / theta[j]),
            "wavenumber_over_physical": float(theta[j] / (2 * np.pi / ppw)),
            "group_velocity_over_c0": float(slope[j] / slope[0])}


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__)
    ap.add_argument("--data", default="results/absorbing_layer_limits/absorbing_layer_limits.json")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    t0 = time.perf_counter()
    default = measure()
    default["second_branch"] = [second_branch(2.0), second_branch(1.3)]
    cfl = {c: measure(cfl=c)["reflection_coefficient"] for c in (1.0, 0.5, 0.25)}
    ends = {e: measure(end=e)["reflection_coefficient"] for e in ("open", "rigid", "release")}
    grid = [{"order": o, "strength": s, "reflection_coefficient": measure(Profile(o, s))["reflection_coefficient"]}
            for o in (1.0, 2.0, 2.5, 3.0, 4.0) for s in (2.0, 3.0, 4.0, 6.0)]
    staged = {"profile": {"order": STAGED.order, "strength": STAGED.strength, "terms": STAGED.terms},
              "parts": measure(STAGED),
              "later_times": {dm: measure(STAGED, domain=dm)["reflection_coefficient"] for dm in (15.0, 18.0, 24.0)}}
    chart = [{"profile": name, "ppw": n, "thickness": th,
              "reflection_coefficient": measure(prof, ppw=n, thickness=th)["reflection_coefficient"]}
             for name, prof in (("default", None), ("staged", STAGED)) for th in THICKNESSES for n in PPWS]
    data = {"method": {"kernel": "cubic", "h_ratio": 2.0, "cfl": 1.0, "precision": "float64", "dx": DX},
            "default_layer_1wl_20ppw": default, "cfl_sweep": cfl, "end_sweep": ends, "profile_grid": grid,
            "staged": staged, "chart": chart, "elapsed_s": time.perf_counter() - t0}
    harness.write_json(args.data, data, harness.header(NAME, argv, precision="float64"))
    print(f"wrote {args.data} in {data['elapsed_s']:.1f} s")
    print("default, 1 wavelength, 20 ppw:",
          {k: (f"{v:.3g}" if isinstance(v, float) else v) for k, v in default.items()})
    print("CFL:", {k: f"{v:.3e}" for k, v in cfl.items()}, " end:", {k: f"{v:.3e}" for k, v in ends.items()})
    best = min(grid, key=lambda r: r["reflection_coefficient"])
    print(f"best power law: order {best['order']:g}, strength {best['strength']:g}: "
          f"{best['reflection_coefficient']:.3e}")
    print(f"staged: {staged['parts']['reflection_coefficient']:.3e}, later: "
          + ", ".join(f"{k:g} wl {v:.3e}" for k, v in staged["later_times"].items()))
    for name in ("default", "staged"):
        for th in THICKNESSES:
            rows = [r for r in chart if r["profile"] == name and r["thickness"] == th]
            print(f"  {name} {th:g} wl: " + ", ".join(f"{r['ppw']:g} ppw {r['reflection_coefficient']:.2e}"
                                                     for r in rows))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
