"""The error floor of the paper's scheme: what it is, and that the linearised rates remove it.

With the cubic spline and the gradient correction (h = 1.3 dx), the error of
the one-way scene stops falling as dx shrinks. This study shows the error field
p - p_exact for several dx with the paper's rates and with ``formulation=linear``,
the rms against dx for both, and the floor against the amplitude pA, next to the
second harmonic predicted for a wave speed c0 (1 - 2 drho/rho0), the continuum
limit of eq. (5) on fixed particles:

    p - p_lin = -(pA^2 / (rho0 c0^2)) k x sin 2(omega t - k x).

Writes --figure and --data (default under results/error_floor/; the docs' files: --figure
docs/figures/error_floor.png --data docs/data/error_floor.json) (bounded:
about half a minute on one CPU core).

    python -m benchmarks.error_floor [--quick]
"""

from __future__ import annotations

import sys

import numpy as np

from benchmarks import harness
from scenarios import one_way
from warp_acoustics.analysis.metrics import wave_regions

NAME = "error_floor"

C0, RHO0, OMEGA, T = 340.0, 1.0, 50.0, 0.2
K = OMEGA / C0


def harmonic_fit(x, err, pa):
    """Least-squares coefficient c of err/pA = c k x sin 2 psi (+ cos, + constant) and the theory's value."""
    psi = OMEGA * T - K * x
    basis = np.stack([K * x * np.sin(2 * psi), K * x * np.cos(2 * psi), np.ones_like(x)], axis=1)
    coef, *_ = np.linalg.lstsq(basis, err / pa, rcond=None)
    return float(coef[0]), -pa / (RHO0 * C0**2)


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, quick="three coarse spacings only")
    ap.add_argument("--figure", default="results/error_floor/error_floor.png")
    ap.add_argument("--data", default="results/error_floor/error_floor.json")
    args = ap.parse_args(argv)
    plt = harness.pyplot()
    harness.quiet_warp()
    dxs = [0.2, 0.1, 0.05] if args.quick else [0.1, 0.05, 0.025, 0.0125]
    base = dict(h_ratio=1.3, correction="kgc")
    rows, fields = [], {}
    for formulation in ("paper", "linear"):
        for cfl in (1.0, 1.9):
            for dx in dxs:
                r = one_way.run(dx=dx, cfl=cfl, formulation=formulation, **base)
                m = r.metrics
                smooth = wave_regions(r.x, T, r.scene.zones, C0, r.scene.physical)["smooth"]
                c, theory = harmonic_fit(r.x[smooth], (r.p - r.p_exact)[smooth], 50.0)
                rows.append(dict(formulation=formulation, cfl=cfl, dx=dx, amplitude=50.0,
                                 rms_error_rel=m["rms_error_rel"], rms_error_rel_smooth=m["rms_error_rel_smooth"],
                                 front_overshoot_rel=m["front_overshoot_rel"], harmonic_coef=c,
                                 harmonic_theory=theory, wall_time_s=m["wall_time_s"]))
                print(f"{formulation:6s} cfl {cfl:3.1f} dx {dx:7.4f}: rms {m['rms_error_rel']:.3e}  smooth "
                      f"{m['rms_error_rel_smooth']:.3e}  front {m['front_overshoot_rel']:.3e}  2nd-harmonic coef "
                      f"{c:+.3e} (theory {theory:+.3e})", flush=True)
                if cfl == 1.0:
                    fields[(formulation, dx)] = (r.x, (r.p - r.p_exact) / 50.0)
    amp_rows = []
    dx_amp = dxs[-2]
    for pa in (5.0, 50.0, 500.0):
        for formulation in ("paper", "linear"):
            r = one_way.run(dx=dx_amp, amplitude=pa, formulation=formulation, **base)
            m = r.metrics
            amp_rows.append(dict(formulation=formulation, amplitude=pa, dx=dx_amp,
                                 rms_error_rel_smooth=m["rms_error_rel_smooth"], rms_error_rel=m["rms_error_rel"]))
            print(f"pA {pa:5.0f} Pa {formulation:6s} dx {dx_amp}: rms {m['rms_error_rel']:.3e}  smooth "
                  f"{m['rms_error_rel_smooth']:.3e}", flush=True)

    fig, ax = plt.subplots(2, 2, figsize=(12, 8))
    lam = 2 * np.pi / K
    x_env = np.linspace(0, C0 * T, 200)
    for col, formulation in enumerate(("paper", "linear")):
        a = ax[0, col]
        for dx in dxs:
            x, e = fields[(formulation, dx)]
            a.plot(x, e, lw=0.8, label=f"dx = {dx:g} m")
        a.plot(x_env, K * x_env * 50.0 / (RHO0 * C0**2), "k--", lw=0.8, label="± k x pA/(ρ0 c0²)")
        a.plot(x_env, -K * x_env * 50.0 / (RHO0 * C0**2), "k--", lw=0.8)
        a.axvspan(C0 * T - lam / 4, C0 * T + lam / 4, color="0.92", zorder=0)
        a.axvspan(0, lam / 8, color="0.92", zorder=0)
        a.set_ylim(-6e-3, 6e-3)
        a.set_xlim(-2, 80)
        a.set_xlabel("x (m)")
        a.set_ylabel("(p − p_exact) / pA")
        a.set_title(f"({'ab'[col]}) error field, {formulation} rates, cubic h = 1.3 dx + KGC, CFL 1", fontsize=9)
        a.grid(alpha=0.3)
        a.legend(fontsize=7, loc="lower left")
    a = ax[1, 0]
    for formulation, style in (("paper", "-"), ("linear", "--")):
        for cfl, colour in ((1.0, "tab:blue"), (1.9, "tab:red")):
            sel = [r for r in rows if r["formulation"] == formulation and r["cfl"] == cfl]
            a.loglog([r["dx"] for r in sel], [r["rms_error_rel"] for r in sel], style + "o", color=colour, ms=4,
                     label=f"{formulation}, CFL {cfl:g}, whole domain")
            a.loglog([r["dx"] for r in sel], [r["rms_error_rel_smooth"] for r in sel], style + "s", color=colour,
                     ms=4, mfc="none", label=f"{formulation}, CFL {cfl:g}, smooth region")
    a.set_xlabel("dx (m)")
    a.set_ylabel("rms error / pA")
    a.set_title("(c) rms error against dx (h = 1.3 dx, KGC)", fontsize=9)
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=6, ncol=2, loc="lower right")
    a = ax[1, 1]
    for formulation, marker in (("paper", "o"), ("linear", "s")):
        sel = [r for r in amp_rows if r["formulation"] == formulation]
        a.loglog([r["amplitude"] for r in sel], [r["rms_error_rel_smooth"] for r in sel], marker + "-",
                 label=f"{formulation} rates")
    pas = np.array([5.0, 500.0])
    # rms over the smooth region of (pA/(rho0 c0^2)) k x sin 2psi, x uniform on the region
    xs = np.linspace(lam / 8, C0 * T - lam / 4, 4001)
    rms_theory = np.sqrt(np.mean((K * xs) ** 2) / 2) * pas / (RHO0 * C0**2)
    a.loglog(pas, rms_theory, "k--", lw=0.8, label="second harmonic, theory")
    a.set_xlabel("pA (Pa)")
    a.set_ylabel("smooth-region rms error / pA")
    a.set_title(f"(d) the floor grows with the amplitude (dx = {dx_amp:g} m)", fontsize=9)
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=7)
    fig.tight_layout()
    harness.save_figure(fig, args.figure, dpi=120)
    harness.write_json(args.data, {"config": dict(base, kernel="cubic", scene="one_way"), "rows": rows,
                                   "amplitude_rows": amp_rows}, harness.header(NAME, argv, precision="float64"))
    print(f"wrote {args.figure}, {args.data}")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
