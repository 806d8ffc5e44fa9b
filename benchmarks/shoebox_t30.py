"""An absorbing 3D shoebox: the SPH room's T30, T20 and EDT against image sources and Sabine / Eyring.

The room [0, L_x] x [0, L_y] x [0, L_z] is closed by impedance walls of one real specific impedance Z (units of
rho0 c0; --absorption gives it as the normal-incidence absorption coefficient α_n = 1 - R(0)^2), on all six
faces (--walls all) or on the two x faces only, the others rigid (--walls x). A ricker pulse (f0 = --f0, default
0.6 of the resolved frequency c0 / (20 dx)) sounds it; receivers at particles record p(t), deconvolved in
the band [--band-lo, --band-hi] (defaults: the 500 Hz octave's lower edge, 354 Hz, above the room's lowest modes,
and the resolved frequency) and their decay times taken by analysis/rir.decay_times (ISO 3382-1). The references go through the same
deconvolution and decay code (analysis/absorbing_shoebox.py): the image sum with the plane-wave R(θ) of the
locally reacting wall per image, pyroomacoustics' image sources with the energy absorption coefficient at random
incidence α_st (Paris) and at normal incidence α_n (six absorbing walls only), Sabine and Eyring with α_st.

Writes shoebox_t30.json (the decay times of every model per receiver, the relative differences of SPH's, the
room's figures), shoebox_t30.npz (``h_<model>`` (M, L) float32 at ``fs``, the SPH record ``t_record``, ``p_sph``)
and shoebox_t30.png (the energy decay curves, T30's fit range marked) into --out.

    python -m benchmarks.shoebox_t30 --out results/shoebox_t30
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from benchmarks import harness

NAME = "shoebox_t30"
SOURCE_AT = (0.31, 0.37, 0.43)   # fractions of the room's lengths (then the nearest particle)
RECEIVERS_AT = ((0.71, 0.62, 0.55), (0.22, 0.78, 0.30), (0.83, 0.25, 0.70))
KEYS = ("t30_s", "t20_s", "edt_s")
LABELS = {"sph": "SPH", "images_angle": "image sum, R(θ) of Z", "peer_statistical": "pyroomacoustics, α_st",
          "peer_normal": "pyroomacoustics, α_n"}


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/shoebox_t30", device="cpu", precision="float64")
    ap.add_argument("--lx", type=float, default=1.3, help="room length along x, m (default %(default)s)")
    ap.add_argument("--ly", type=float, default=1.1, help="along y, m (default %(default)s)")
    ap.add_argument("--lz", type=float, default=0.9, help="along z, m (default %(default)s)")
    ap.add_argument("--dx", type=float, default=0.025, help="particle spacing, m; L / dx whole (default %(default)s)")
    ap.add_argument("--absorption", type=float, default=0.5,
                    help="the walls' normal-incidence absorption coefficient α_n, (0, 1] (default %(default)s)")
    ap.add_argument("--walls", default="all", choices=("all", "x"),
                    help="impedance walls on all six faces or on the two x faces only (default %(default)s)")
    ap.add_argument("--t-end", type=float, default=0.06, help="the record's length, s (default %(default)s)")
    ap.add_argument("--f0", type=float, default=None, help="the ricker's f0, Hz (default 0.6 c0 / (20 dx))")
    ap.add_argument("--band-lo", type=float, default=354.0, help="the band's lower edge, Hz (default %(default)s)")
    ap.add_argument("--band-hi", type=float, default=None,
                    help="the band's upper edge, Hz, at most the resolved frequency (default: that frequency)")
    ap.add_argument("--probe-method", default="sph", choices=("nearest", "sph"),
                    help="the receivers' rule: the Shepard average over the kernel's support (its spread factor "
                         "divided out) or the nearest particle's value, which also records a component of the lattice's scale "
                         "that the walls do not absorb (default %(default)s)")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    from warp_acoustics.analysis import absorbing_shoebox as ab
    from warp_acoustics.analysis import rir
    from warp_acoustics.model.boundaries import wall_impedance
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.model.point_sources import PointSource
    from warp_acoustics.scenes.field_scene import METHOD_DEFAULTS
    from scenarios.room_modes import default_cfl

    medium = Medium(340.0, 1.2)
    lengths = [args.lx, args.ly, args.lz]
    dx = args.dx
    z = wall_impedance(absorption=args.absorption)
    walls = z if args.walls == "all" else {(0, "low"): z, (0, "high"): z}
    f_res = rir.resolved_frequency_hz(medium.c0, dx)
    f0 = args.f0 if args.f0 is not None else 0.6 * f_res
    band = (args.band_lo, f_res if args.band_hi is None else args.band_hi)
    source = PointSource(tuple(ab.on_particles([f * a for f, a in zip(SOURCE_AT, lengths)], dx)), 1e-4, "ricker",
                         f0, delay=1.5 / f0)
    receivers = ab.on_particles([[f * a for f, a in zip(r, lengths)] for r in RECEIVERS_AT], dx)
    config = SolverConfig(dx=dx, **dict(METHOD_DEFAULTS, cfl=default_cfl(3)), device=args.device,
                          precision=args.precision, progress=False)
    t0 = time.perf_counter()
    sph = ab.run_sph(lengths, source, receivers, config, args.t_end, walls, medium, band=band,
                     probe_method=args.probe_method)
    t_sph = time.perf_counter() - t0
    table = sph["table"]
    refs = ab.reference_decays(lengths, source, sph["positions"], sph["t"], table, medium, sph["band_hz"])
    models = {"sph": sph["rr"], **refs}
    decays = {name: [{k: d[k] for k in KEYS} for d in rr["decay"]] for name, rr in models.items()}
    reasons = {name: [d["reasons"] for d in rr["decay"]] for name, rr in models.items()}

    def rel(a, b):
        return None if a is None or b is None else (a - b) / b

    diffs = {ref: [{k: rel(s[k], r[k]) for k in KEYS} for s, r in zip(decays["sph"], decays[ref])] for ref in refs}
    vol, s_abs, surf = ab.room_figures(lengths, table)
    estimates = {"sabine_s": ab.sabine(lengths, table, medium.c0), "eyring_s": ab.eyring(lengths, table, medium.c0)}
    t_est = estimates["eyring_s"]
    m = sph["metrics"]
    data = {"room_m": lengths, "dx": dx, "walls": args.walls, "impedance": z, "absorption_normal": args.absorption,
            "probe_method": args.probe_method,
            "absorption_statistical": float(ab.statistical_absorption(z)), "f0_hz": f0, "band_hz": sph["band_hz"],
            "resolved_hz": f_res, "t_end_s": args.t_end, "source_m": list(map(float, source.position)),
            "receivers_m": sph["positions"].tolist(), "volume_m3": vol, "absorbing_area_m2": s_abs,
            "surface_m2": surf, **estimates,
            "schroeder_hz": 2000.0 * math.sqrt(t_est / vol) if math.isfinite(t_est) else None,
            "decay": decays, "null_reasons": reasons, "sph_minus_ref_rel": diffs, "goal_t30_rel": 0.10,
            "n_particles": m["n_particles"], "n_steps": m["n_steps"], "dt_s": m["dt"], "config": m["config"],
            "sph_elapsed_s": t_sph, "elapsed_s": time.perf_counter() - t0}
    head = harness.header(NAME, argv, device=args.device, precision=args.precision)
    path = harness.write_json(f"{args.out}/{NAME}.json", data, head)
    from warp_acoustics.io import files

    files.write_npz(f"{args.out}/{NAME}.npz", fs=np.int64(sph["rr"]["fs"]), t_record=sph["t"], p_sph=sph["p"],
                    **{f"h_{name}": rr["h"].astype(np.float32) for name, rr in models.items()})

    plt = harness.pyplot()
    k = len(receivers)
    fig, ax = plt.subplots(1, k, figsize=(5.2 * k, 4.4), squeeze=False)
    colors = {"sph": "tab:red", "images_angle": "k", "peer_statistical": "tab:blue", "peer_normal": "tab:green"}
    for j in range(k):
        a = ax[0, j]
        for name, rr in models.items():
            te, edc = rir.schroeder_db(rr["h"][j], rr["fs"])
            t30 = decays[name][j]["t30_s"]
            a.plot(te * 1e3, edc, "-", color=colors[name], lw=2.2 if name == "images_angle" else 1.2,
                   label=f"{LABELS[name]}: T30 " + (f"{t30 * 1e3:.1f} ms" if t30 else "n/a"))
            fit = rr["decay"][j]["edc_fits"].get("t30_s")
            if fit:
                fa, fb, f_from, f_to = fit
                tt = np.array([f_from, f_to])
                a.plot(tt * 1e3, fa + fb * tt, "--", color=colors[name], lw=1.0)
                a.plot(tt * 1e3, fa + fb * tt, "|", color=colors[name], ms=12)
        a.axhline(-5.0, color="0.7", lw=0.6)
        a.axhline(-35.0, color="0.7", lw=0.6)
        a.set_ylim(-60, 2)
        a.set_xlabel("t from the onset (ms)")
        a.set_ylabel("EDC (dB)")
        a.set_title(f"receiver {j + 1} at ({', '.join(f'{c:.3g}' for c in sph['positions'][j])}) m", fontsize=9)
        a.legend(fontsize=7, loc="lower left")
    fig.suptitle(f"shoebox {' x '.join(f'{a:g}' for a in lengths)} m, Z = {z:.3g} (α_n = {args.absorption:g}, "
                 f"α_st = {data['absorption_statistical']:.3f}) on {args.walls} walls, dx = {dx:g} m, "
                 f"{args.probe_method} probes, band "
                 f"{band[0]:.0f} to {band[1]:.0f} Hz; Sabine {estimates['sabine_s'] * 1e3:.1f} ms, Eyring "
                 f"{estimates['eyring_s'] * 1e3:.1f} ms; dashed: T30's fit (-5 to -35 dB)", fontsize=9)
    fig.tight_layout()
    fig_path = harness.save_figure(fig, f"{args.out}/{NAME}.png")
    for name in models:
        print(f"{name:18s}" + "  ".join(" ".join("n/a " if d[key] is None else f"{d[key] * 1e3:5.1f}" for key in KEYS)
                                       for d in decays[name]) + "   (T30 T20 EDT ms per receiver)")
    print(f"Sabine {estimates['sabine_s'] * 1e3:.1f} ms, Eyring {estimates['eyring_s'] * 1e3:.1f} ms; N = "
          f"{m['n_particles']}, steps = {m['n_steps']}, SPH {t_sph:.0f} s; wrote {path}, {fig_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
