"""A rigid 3D shoebox: the SPH receiver signal against pyroomacoustics' image sources and the exact image sum.

For a rigid shoebox the image-source method is exact (Allen & Berkley 1979). One gaussian-pulse monopole
(Q = Q0 exp(-pi^2 f0^2 (t - t0)^2)) sounds the room [0, L_x] x [0, L_y] x [0, L_z] closed by six rigid mirror
walls; receivers at lattice points record p(t). The run's signal is compared over the first --window seconds
with pyroomacoustics' image-source response (its fractional-delay RIR at --peer-fs, max_order enough for the
window, absorption 0, its high-pass filter off) convolved with the same source, s = rho0 Q', and with the image
sum of the project's free-space Green's function (physics/images.py); both references through the source's
spread factor D(f) (analysis/shoebox.py). The default f0 is a third of the frequency the run resolves,
c0 / (20 dx): the pulse's radiated spectrum is below 1e-3 of its peak above that frequency, so the whole
signal lies in the resolved band.

The measure: rms(p_sph - p_peer) / rms(p_peer) per receiver over [0, --window] (goal <= 2e-2 in a
1.3 x 1.1 x 0.9 m room over 30 ms); also SPH against the image sum, and the peer against the image sum (a
check of the peer's use: its convention, its delay and its filter). Writes shoebox_peer.json and
shoebox_peer.png (SPH and peer signals, and their difference) into --out. ``--lz 0`` runs a 2D room against
the image sum alone; ``--source``, ``--receivers`` place them (m, moved to the nearest lattice point).

    python -m benchmarks.shoebox_peer --out results/shoebox_peer
"""

from __future__ import annotations

import sys
import time

import numpy as np

from benchmarks import harness

NAME = "shoebox_peer"
SOURCE_AT = (0.31, 0.37, 0.43)   # fractions of the room's lengths (then the nearest lattice point)
RECEIVERS_AT = ((0.71, 0.62, 0.55), (0.22, 0.78, 0.30), (0.83, 0.25, 0.70))


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/shoebox_peer", device="cpu", precision="float64")
    ap.add_argument("--lx", type=float, default=1.3, help="room length along x, m (default %(default)s)")
    ap.add_argument("--ly", type=float, default=1.1, help="along y, m (default %(default)s)")
    ap.add_argument("--lz", type=float, default=0.9, help="along z, m; 0: a 2D room, against the image sum only "
                    "(pyroomacoustics' 2D rooms are not the 2D wave equation's) (default %(default)s)")
    ap.add_argument("--dx", type=float, default=0.025, help="particle spacing, m; 2 L / dx whole (default %(default)s)")
    ap.add_argument("--f0", type=float, default=None,
                    help="the pulse's frequency f0, Hz (default: c0 / (20 dx) / 3)")
    ap.add_argument("--window", type=float, default=0.03, help="compared window, s (default %(default)s)")
    ap.add_argument("--peer-fs", type=int, default=96000, help="pyroomacoustics' sample rate, Hz (default %(default)s)")
    ap.add_argument("--source", default=None, metavar="X,Y[,Z]",
                    help="the source's position, m (default: the fractions SOURCE_AT of the room)")
    ap.add_argument("--receivers", default=None, metavar="'X,Y[,Z];...'",
                    help="the receivers' positions, m (default: the fractions RECEIVERS_AT of the room)")
    ap.add_argument("--waveform", default="gaussian", choices=("gaussian", "ricker"),
                    help="the source's pulse (default %(default)s)")
    ap.add_argument("--probe-method", default="nearest", choices=("nearest", "sph"),
                    help="the receivers' rule: the nearest particle's value, or the Shepard average over the kernel's "
                         "support (model/probes.py; its spread factor then filters the references too) "
                         "(default %(default)s)")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    from warp_acoustics.analysis import rir, shoebox
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.model.point_sources import PointSource
    from warp_acoustics.model.probes import parse_positions
    from warp_acoustics.scenes.field_scene import METHOD_DEFAULTS, parse_point
    from scenarios.room_modes import default_cfl

    medium = Medium(340.0, 1.2)
    lengths = [args.lx, args.ly] + ([args.lz] if args.lz > 0 else [])
    dim = len(lengths)
    dx = args.dx
    f0 = args.f0 if args.f0 is not None else rir.resolved_frequency_hz(medium.c0, dx) / 3.0
    spread = 6.5 * dx  # the source's distribution (radius 2 x 3 dx) stays off the walls
    if args.source is not None:
        pos = shoebox.on_lattice(parse_point(args.source, dim, "source"), dx)
    else:
        pos = shoebox.on_lattice([min(max(f * a, spread), a - spread) for f, a in zip(SOURCE_AT, lengths)], dx)
    source = PointSource(tuple(pos), 1e-4, args.waveform, f0, delay=1.5 / f0)
    if args.receivers is not None:
        receivers = shoebox.on_lattice(parse_positions(args.receivers, dim, "receivers"), dx)
    else:
        receivers = shoebox.on_lattice([[f * a for f, a in zip(r[:dim], lengths)] for r in RECEIVERS_AT], dx)
    config = SolverConfig(dx=dx, **dict(METHOD_DEFAULTS, cfl=default_cfl(dim)), device=args.device,
                          precision=args.precision, progress=False)
    t0 = time.perf_counter()
    out = shoebox.compare(lengths, source, receivers, config, args.window, walls="rigid", medium=medium,
                          peer=dim == 3, peer_fs=args.peer_fs, probe_method=args.probe_method)
    peer = out["p_peer"] is not None
    ref, ref_name = (out["p_peer"], "pyroomacoustics") if peer else (out["p_images"], "image sum")
    elapsed = time.perf_counter() - t0
    m = out["metrics"]
    data = {"room_m": lengths, "dx": dx, "f0_hz": f0, "source_m": list(map(float, pos)),
            "receivers_m": out["positions"].tolist(), "window_s": args.window, "band_hz": out["band_hz"],
            "resolved_hz": rir.resolved_frequency_hz(medium.c0, dx), "walls": "rigid",
            "waveform": args.waveform, "probe_method": args.probe_method, "nrms_sph_images": out["nrms_sph_images"].tolist(),
            **({"nrms_sph_peer": out["nrms_sph_peer"].tolist(), "nrms_peer_images": out["nrms_peer_images"].tolist()}
               if peer else {}), "goal": 2e-2,
            "peer": out["info"], "n_particles": m["n_particles"], "n_steps": m["n_steps"], "dt_s": m["dt"],
            "config": m["config"], "elapsed_s": elapsed}
    head = harness.header(NAME, argv, device=args.device, precision=args.precision)
    path = harness.write_json(f"{args.out}/{NAME}.json", data, head)

    plt = harness.pyplot()
    k = len(receivers)
    fig, ax = plt.subplots(k, 2, figsize=(13, 2.9 * k), squeeze=False)
    t_ms = out["t"] * 1e3
    for j in range(k):
        ax[j, 0].plot(t_ms, ref[:, j], "k-", lw=2.2, label="pyroomacoustics (image sources)" if peer else
                      "image sum (physics/images.py)")
        ax[j, 0].plot(t_ms, out["p_sph"][:, j], "-", color="tab:red", lw=1.0, label="SPH")
        ax[j, 0].set_ylabel("p (Pa)")
        ax[j, 0].set_title(f"receiver {j + 1} at ({', '.join(f'{c:.3g}' for c in out['positions'][j])}) m",
                           fontsize=9)
        ax[j, 1].plot(t_ms, out["p_sph"][:, j] - ref[:, j], color="tab:red", lw=1.0, label=f"SPH - {ref_name}")
        if peer:
            ax[j, 1].plot(t_ms, out["p_images"][:, j] - ref[:, j], color="tab:blue", lw=1.0,
                          label="image sum - pyroomacoustics")
            ax[j, 1].set_title(f"difference: normalised rms {out['nrms_sph_peer'][j]:.2e} (SPH), "
                               f"{out['nrms_peer_images'][j]:.2e} (image sum)", fontsize=9)
        else:
            ax[j, 1].set_title(f"difference: normalised rms {out['nrms_sph_images'][j]:.2e} (SPH)", fontsize=9)
        for a in ax[j]:
            a.set_xlabel("t (ms)")
        if j == 0:
            ax[j, 0].legend(fontsize=8)
            ax[j, 1].legend(fontsize=8)
    fig.suptitle(f"rigid shoebox {' x '.join(f'{a:g}' for a in lengths)} m, dx = {dx:g} m, {args.waveform} "
                 f"f0 = {f0:.4g} Hz (band to {out['band_hz'][1]:.4g} Hz), first {args.window * 1e3:g} ms, "
                 f"{args.probe_method} probes",
                 fontsize=10)
    fig.tight_layout()
    fig_path = harness.save_figure(fig, f"{args.out}/{NAME}.png")
    for j in range(k):
        print(f"receiver {j + 1}: normalised rms " + (f"SPH - pyroomacoustics {out['nrms_sph_peer'][j]:.3e}, " if peer
                                                      else "") + f"SPH - image sum {out['nrms_sph_images'][j]:.3e}"
              + (f", pyroomacoustics - image sum {out['nrms_peer_images'][j]:.3e}" if peer else ""))
    print(f"N = {m['n_particles']}, steps = {m['n_steps']}, {elapsed:.1f} s; wrote {path}, {fig_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
