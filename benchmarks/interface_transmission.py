"""Why |T - T_exact| is 1.8e-3 at Z2/Z1 = 10 and 40 points per wavelength (1D, riemann form).

Runs scenarios.interface (tone burst, c2 = c1, Z2/Z1 set by ρ2; the scene's
method: cubic spline, h = 1.2 dx, gradient correction, linear rates, CFL 1) and
measures T against the scheme's own incident wave (the same run with medium 1
everywhere) in two ways: the scene's projection on that wave (its phase fixed)
and a fit with the phase free (the wave and its Hilbert transform), so that a
phase shift at the interface cannot pass for an amplitude error. Then:

* Z2/Z1 = 10, 0.1 and 4: T, its signed error and its relative error T/T_exact - 1;
  R against the scheme, and the R that energy conservation implies from the
  measured T, R² + (Z1/Z2) T² = 1;
* the time step: CFL 1 and 0.5 at Z2/Z1 = 10;
* resolution: 20, 40, 80, 160 points per wavelength at Z2/Z1 = 10, and the
  observed order between successive resolutions.

Writes --data (default under results/interface_transmission/; the docs' file: --data
docs/data/interface_transmission.json) (about half a minute on one loaded core).

    python -m benchmarks.interface_transmission
"""

import dataclasses
import math
import sys
import time

import numpy as np

from benchmarks import harness
from scenarios import interface as scene_mod
from warp_acoustics.scenes import field_scene
from warp_acoustics.model.config import SolverConfig

NAME = "interface_transmission"
RHO1 = scene_mod.DEFAULTS["rho1"]


def transmission(z: float, ppw: float = 40.0, **method) -> dict:
    """T of the riemann form at Z2/Z1 = z against the scheme's incident wave, phase fixed and free; R likewise."""
    m = scene_mod.run(rho2=RHO1 * z, ppw=ppw, **method).metrics
    cfg = SolverConfig(**dict(scene_mod.METHOD_DEFAULTS, dx=scene_mod.default_dx({}, ppw), **method))
    sc = scene_mod.scene(cfg.dx, rho2=RHO1 * z, h_ratio=cfg.h_ratio)
    res = field_scene.run_field_scene(dataclasses.replace(sc, figure=None), cfg)
    hom = field_scene.run_field_scene(dataclasses.replace(sc, regions=(), figure=None), cfg)
    right = res.x > sc.params["x_interface_effective"]
    ph, pr = hom.p[right], res.p[right]
    n = ph.size
    step = np.zeros(n)
    step[0] = 1.0
    step[1:(n + 1) // 2] = 2.0
    if n % 2 == 0:
        step[n // 2] = 1.0
    quad = np.imag(np.fft.ifft(np.fft.fft(ph) * step))  # the Hilbert transform: the wave a quarter period on
    (a, b), *_ = np.linalg.lstsq(np.stack([ph, quad], 1), pr, rcond=None)
    t_ex, r_ex = m["T_exact"], m["R_exact"]
    t_fixed = m["transmission_coefficient_vs_scheme"]
    t_free = math.hypot(a, b)
    r_implied = math.copysign(math.sqrt(max(0.0, 1.0 - t_fixed**2 / z)), r_ex)
    return {"impedance_ratio": z, "ppw": ppw, **method, "T_exact": t_ex, "T_phase_fixed": t_fixed,
            "T_phase_free": t_free, "T_phase_rad": math.atan2(b, a), "T_error_signed": t_fixed - t_ex,
            "T_rel_error": t_fixed / t_ex - 1.0, "R_exact": r_ex, "R_vs_scheme": m["reflection_coefficient_vs_scheme"],
            "R_error_vs_scheme": m["R_error_vs_scheme"], "R_implied_by_energy": r_implied,
            "n_particles": m["n_particles"], "n_steps": m["n_steps"]}


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__)
    ap.add_argument("--data", default="results/interface_transmission/interface_transmission.json")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    t0 = time.perf_counter()
    ratios = [transmission(z) for z in (10.0, 0.1, 4.0)]
    cfl = [transmission(10.0, cfl=c) for c in (1.0, 0.5)]
    ppw = [transmission(10.0, ppw=n) for n in (20.0, 40.0, 80.0, 160.0)]
    orders = [math.log(abs(a["T_error_signed"]) / abs(b["T_error_signed"])) / math.log(b["ppw"] / a["ppw"])
              for a, b in zip(ppw, ppw[1:])]
    data = {"method": dict(scene_mod.METHOD_DEFAULTS), "ratios": ratios, "cfl": cfl, "resolution": ppw,
            "observed_orders": orders, "elapsed_s": time.perf_counter() - t0}
    harness.write_json(args.data, data, harness.header(NAME, argv, precision="float64"))
    print(f"wrote {args.data} in {data['elapsed_s']:.1f} s")
    for r in ratios + cfl + ppw:
        extra = f" cfl {r['cfl']:g}" if "cfl" in r else ""
        print(f"Z2/Z1 {r['impedance_ratio']:g} ppw {r['ppw']:g}{extra}: T {r['T_phase_fixed']:.6f} "
              f"(free {r['T_phase_free']:.6f}, phase {r['T_phase_rad']:.1e}) exact {r['T_exact']:.6f}: error {r['T_error_signed']:+.3e}, relative "
              f"{r['T_rel_error']:+.3e}; R {r['R_vs_scheme']:.6f} (energy: {r['R_implied_by_energy']:.6f}, exact "
              f"{r['R_exact']:.6f})")
    print("observed orders:", ", ".join(f"{o:.2f}" for o in orders))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
