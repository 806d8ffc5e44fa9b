"""The disc room: SPH with a curved interpolated-ghost wall against a staircase finite-difference code (Devito).

Issue 22 item 5. Both codes solve the same problem and are measured the same way: the room of radius 1 m
(c0 = 340 m/s), a Gaussian pulse (width 0.12 R) at 0.68 R, 25 degrees, the air at rest, a record of 1 s at three
rings of 16 probes, and the worst relative error of the ten lowest distinct mode frequencies against the exact
zeros of J'_m (rigid) or J_m (release), each mode's line picked as scenarios/disc_room.py picks it
(``disc_room.measured_frequencies``: azimuthal projections, analysis/mode_lines.py). The spacing of both is
dx = c0 / (f_10 ppw), ppw points per wavelength of the tenth mode.

- SPH: ``scenarios.disc_room`` in this Python, its method (cubic spline, h = 1.3 dx, gradient correction, linear
  rates, δ = 0.1, CFL 1.4), float64 on the CPU; probes SPH-interpolated.
- FD: the velocity-pressure staircase (``warp_acoustics/analysis/staircase_fd.py``: Yee's staggered grid, second
  order, leapfrog, the room the grid nodes inside the disc, rigid faces at zero velocity or release nodes at
  p = 0), run by ``--fd-python`` (a Python with Devito installed, as a subprocess on that file alone), Devito's
  code in C on one thread (DEVITO_LANGUAGE=C, OMP_NUM_THREADS=1), float64, c0 dt / h = ``--courant``; probes
  bilinear. Where that Python lacks Devito, the same scheme in NumPy (``backend: numpy`` in the JSON, labelled on
  the chart). The first FD resolution also runs in NumPy, and the JSON keeps the largest difference of the two
  records (the Devito code is the scheme).

The cost is the stepping's CPU time (the process's CPU seconds over the stepping, one core; Devito's
compilation excluded): ``metrics['cpu_time_s']`` of the SPH run. The JSON gives each point, the order of each
(least-squares slope of log error against log ppw, and between neighbours) and where the two lines of error
against CPU time cross (analysis/convergence.py ``loglog_crossing``).

    python -m benchmarks.disc_fd --fd-python devito-venv/bin/python --out results/disc_fd

Writes ``disc_fd.json`` and ``disc_fd.png`` (error against stepping CPU time; error against ppw) into ``--out``
(``--figures`` for the chart, default the same); ``--replot JSON`` redraws the chart of a JSON.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from benchmarks import harness

NAME = "disc_fd"
SPH_PPW = (10.0, 20.0, 40.0)
FD_PPW = (10.0, 20.0, 40.0, 80.0, 160.0)


def probe_record_modes(t, p, prm):
    """The ten lowest modes of a probe record (t (T,) s, p (T, 48) Pa at disc_room's probes) as disc_room
    measures them: [{m, n, f_exact_hz, f_measured_hz, rel_error}], and the worst |rel_error|."""
    from scenarios import disc_room
    from warp_acoustics.physics import modes as disc_modes

    exact = disc_modes.disc_mode_frequencies(prm["radius"], disc_room.N_MODES, c0=prm["c0"], wall=prm["wall"])
    _, theta = disc_room.probe_positions(prm["radius"])
    rows = [dict(m=e["m"], n=e["n"], f_exact_hz=e["f_hz"], f_measured_hz=float(f),
                 rel_error=float(f / e["f_hz"] - 1.0))
            for e, f in zip(exact, disc_room.measured_frequencies(t, p, theta, exact))]
    errs = [abs(r["rel_error"]) for r in rows]
    return rows, float(max(errs)) if np.all(np.isfinite(errs)) else float("nan")


def fd_spec(radius, c0, rho0, wall, ppw, courant, t_end, backend):
    """The staircase run's spec (staircase_fd module doc) of disc_room's problem at ``ppw``."""
    from scenarios import disc_room

    centre = 0.68 * radius * np.array([np.cos(np.radians(25.0)), np.sin(np.radians(25.0))])
    probes, _ = disc_room.probe_positions(radius)
    return dict(shape={"disc": radius}, wall=wall, h=disc_room.disc_dx(radius, c0, wall, ppw), c0=c0, rho0=rho0,
                courant=courant, t_end=t_end, pulse=dict(centre=centre.tolist(), sigma=0.12 * radius, amplitude=1.0),
                probes=probes.tolist(), backend=backend)


def run_fd(python: str, spec: dict) -> dict:
    """Run the staircase file in ``python`` on ``spec``; its output arrays."""
    from warp_acoustics.analysis import staircase_fd

    env = dict(os.environ, DEVITO_LANGUAGE="C", OMP_NUM_THREADS="1", DEVITO_LOGGING="ERROR")
    with tempfile.TemporaryDirectory() as tmp:
        sp, out = Path(tmp) / "spec.json", Path(tmp) / "out.npz"
        sp.write_text(json.dumps(spec))
        subprocess.run([python, staircase_fd.__file__, str(sp), str(out)], check=True, env=env)
        with np.load(out) as f:
            return {k: f[k] for k in f.files}


def devito_version(python: str):
    """Devito's version in ``python``, or None where it has none."""
    try:
        r = subprocess.run([python, "-c", "import devito; print(devito.__version__)"], capture_output=True, text=True)
    except OSError:
        return None
    return r.stdout.strip() if r.returncode == 0 else None


def fd_point(python, backend, prm, ppw, courant, t_end):
    out = run_fd(python, fd_spec(prm["radius"], prm["c0"], prm["rho0"], prm["wall"], ppw, courant, t_end, backend))
    rows, worst = probe_record_modes(out["t"], out["p"], prm)
    return dict(method="FD staircase (Devito)" if backend == "devito" else "FD staircase (NumPy)", backend=backend,
                ppw=ppw, dx=float(fd_spec(prm["radius"], prm["c0"], prm["rho0"], prm["wall"], ppw, courant, t_end,
                                          backend)["h"]),
                courant=courant, n=int(out["n_fluid"]), n_steps=int(out["n_steps"]), dt=float(out["dt"]),
                cpu_time_s=float(out["cpu_time_s"]), wall_time_s=float(out["wall_time_s"]),
                worst_mode_error_rel=worst, modes=rows), out


def sph_point(prm, ppw, t_end):
    from scenarios import disc_room

    result = disc_room.run(radius=prm["radius"], c0=prm["c0"], rho0=prm["rho0"], wall=prm["wall"], ppw=ppw,
                           t_end=t_end, progress=False)
    m = result.metrics
    return dict(method="SPH, curved ghost wall", ppw=ppw, dx=m["config"]["dx"] if "config" in m else
                result.config.dx, cfl=result.config.cfl, n=int(m["n_particles"]), n_steps=int(m["n_steps"]),
                dt=float(m["dt"]), cpu_time_s=float(m["cpu_time_s"]), wall_time_s=float(m["wall_time_s"]),
                worst_mode_error_rel=float(m["worst_mode_error_rel"]),
                modes=[{k: r[k] for k in ("m", "n", "f_exact_hz", "f_measured_hz", "rel_error")} for r in m["modes"]])


def missed_lines(modes: list) -> list:
    """The modes (m, n) that showed no line of their own: no peak (NaN), or the peak nearest their exact frequency
    is another mode's (the same measured line, nearer that mode's exact frequency); the error of such a mode
    measures nothing of the scheme's accuracy."""
    out = []
    for k, r in enumerate(modes):
        f = r["f_measured_hz"]
        taken = any(j != k and abs(o["f_measured_hz"] - f) <= 1e-9 * abs(f) and abs(o["rel_error"]) < abs(r["rel_error"])
                    for j, o in enumerate(modes))
        if not np.isfinite(f) or taken:
            out.append([r["m"], r["n"]])
    return out


def summary(points: list) -> dict:
    """Per method: the order of the worst error in ppw (error ~ ppw^-order; least-squares over the points where
    every line was found, and between neighbours) and in CPU time (error ~ time^-slope); the points with a missed
    line; and the crossings of SPH's and FD's error against CPU time over all points (analysis/convergence.py)."""
    from warp_acoustics.analysis import convergence

    out, lines = {"orders": {}, "missed_lines": {}}, {}
    for method in dict.fromkeys(p["method"] for p in points):
        pts = sorted([p for p in points if p["method"] == method and np.isfinite(p["worst_mode_error_rel"])],
                     key=lambda p: p["ppw"])
        for p in pts:
            if missed_lines(p["modes"]):
                out["missed_lines"][f"{method}, ppw {p['ppw']:g}"] = missed_lines(p["modes"])
        if len(pts) >= 2:
            lines[method] = ([p["cpu_time_s"] for p in pts], [p["worst_mode_error_rel"] for p in pts])
        good = [p for p in pts if not missed_lines(p["modes"])]
        if len(good) < 2:
            continue
        ppw = [p["ppw"] for p in good]
        err = [p["worst_mode_error_rel"] for p in good]
        cpu = [p["cpu_time_s"] for p in good]
        out["orders"][method] = dict(
            ppw=ppw, order_fit=-convergence.fit_order(ppw, err)["slope"],
            order_pairs=[float(-np.log(err[k + 1] / err[k]) / np.log(ppw[k + 1] / ppw[k])) for k in range(len(good) - 1)],
            time_slope_fit=-convergence.fit_order(cpu, err)["slope"])
    sph = [m for m in lines if m.startswith("SPH")]
    fd = [m for m in lines if m.startswith("FD")]
    if sph and fd:
        cross = convergence.loglog_crossing(*lines[sph[0]], *lines[fd[0]])
        out["crossings"] = [dict(cpu_time_s=c["x"], worst_mode_error_rel=c["y"],
                                 lower_after="SPH" if c["below_after"] == "a" else "FD") for c in cross]
        lo = max(min(lines[sph[0]][0]), min(lines[fd[0]][0]))
        hi = min(max(lines[sph[0]][0]), max(lines[fd[0]][0]))
        out["common_cpu_range_s"] = [lo, hi] if lo < hi else None
    return out


def plot(data: dict, path) -> None:
    """(a) worst mode error against stepping CPU time, both codes, ppw beside each point, the crossings;
    (b) worst mode error against ppw with each code's fitted order."""
    plt = harness.pyplot()
    pts = [p for p in data["points"] if np.isfinite(p.get("worst_mode_error_rel", np.nan))]
    methods = list(dict.fromkeys(p["method"] for p in pts))
    colours = {m: ("tab:red" if m.startswith("SPH") else "tab:blue") for m in methods}
    fig, ax = plt.subplots(1, 2, figsize=(13, 5.4))
    orders = data.get("summary", {}).get("orders", {})
    for m in methods:
        mp = sorted([p for p in pts if p["method"] == m], key=lambda p: p["ppw"])
        style = "o-" if m.startswith("SPH") else "s--"
        ax[0].loglog([p["cpu_time_s"] for p in mp], [p["worst_mode_error_rel"] for p in mp], style, color=colours[m],
                     label=m)
        miss = [p for p in mp if missed_lines(p["modes"])]
        if miss:
            ax[0].plot([p["cpu_time_s"] for p in miss], [p["worst_mode_error_rel"] for p in miss], "o", ms=11,
                       mfc="none", color="k", label=f"{m}: a line missed (left out of the order)")
        for p in mp:
            ax[0].annotate(f"{p['ppw']:g}", (p["cpu_time_s"], p["worst_mode_error_rel"]), textcoords="offset points",
                           xytext=(4, 4), fontsize=7, color=colours[m])
        o = orders.get(m)
        ax[1].loglog([p["ppw"] for p in mp], [p["worst_mode_error_rel"] for p in mp], style, color=colours[m],
                     label=m + (f": order {o['order_fit']:.2f}" if o else ""))
    for c in data.get("summary", {}).get("crossings", []):
        ax[0].plot(c["cpu_time_s"], c["worst_mode_error_rel"], "k*", ms=12,
                   label=f"crossing: {c['cpu_time_s']:.3g} s, {c['lower_after']} lower beyond")
    for a in ax:
        a.axhline(1e-3, color="grey", lw=0.8, ls=":")
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=8)
    ax[0].set_xlabel("stepping CPU time, s (one core; points labelled by ppw)")
    ax[0].set_ylabel("worst relative error, ten lowest modes")
    ax[0].set_title("(a) error against stepping time", fontsize=10)
    ax[1].set_xlabel("points per wavelength of the tenth mode")
    ax[1].set_title("(b) error against resolution", fontsize=10)
    prm = data["problem"]
    fig.suptitle(f"Disc room R = {prm['radius']:g} m, {prm['wall']} wall, record {prm['t_end']:g} s: SPH (curved "
                 f"ghost wall) against the staircase FD (commit {harness.of(data, 'commit')})", fontsize=10)
    fig.tight_layout()
    harness.save_figure(fig, path, dpi=110)


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/disc_fd",
                        replot="redraw the chart of this JSON into --figures and exit", replot_path=True)
    ap.add_argument("--figures", default=None, help="folder of the chart (default --out)")
    ap.add_argument("--fd-python", default=sys.executable,
                    help="a Python with Devito installed, which runs the staircase (without Devito: NumPy)")
    ap.add_argument("--wall", default="rigid", choices=("rigid", "release"))
    ap.add_argument("--sph-ppw", type=float, nargs="+", default=list(SPH_PPW))
    ap.add_argument("--fd-ppw", type=float, nargs="+", default=list(FD_PPW))
    ap.add_argument("--courant", type=float, default=0.6, help="FD c0 dt / h (stable to 1/sqrt(2))")
    ap.add_argument("--t-end", type=float, default=1.0, help="record length, s")
    args = ap.parse_args(argv)
    figures = Path(args.figures or args.out)
    if args.replot:
        data = json.loads(Path(args.replot).read_text())
        data["summary"] = summary(data["points"])
        plot(data, figures / "disc_fd.png")
        return 0
    harness.quiet_warp()
    out = harness.output_dir(args.out)
    prm = dict(radius=1.0, c0=340.0, rho0=1.2, wall=args.wall, t_end=args.t_end)
    version = devito_version(args.fd_python)
    backend = "devito" if version else "numpy"
    if backend == "numpy":
        print(f"{args.fd_python} has no Devito: the staircase runs in NumPy", flush=True)
    points, check = [], None
    for k, ppw in enumerate(args.fd_ppw):
        pt, rec = fd_point(args.fd_python, backend, prm, ppw, args.courant, args.t_end)
        points.append(pt)
        print(json.dumps({k: v for k, v in pt.items() if k != "modes"}), flush=True)
        if k == 0 and backend == "devito":
            ref = run_fd(sys.executable, fd_spec(prm["radius"], prm["c0"], prm["rho0"], prm["wall"], ppw,
                                                 args.courant, args.t_end, "numpy"))
            check = dict(ppw=ppw, max_abs_diff_rel=float(np.abs(ref["p"] - rec["p"]).max() / np.abs(ref["p"]).max()),
                         numpy_cpu_time_s=float(ref["cpu_time_s"]))
            print("Devito against NumPy:", json.dumps(check), flush=True)
    for ppw in args.sph_ppw:
        pt = sph_point(prm, ppw, args.t_end)
        points.append(pt)
        print(json.dumps({k: v for k, v in pt.items() if k != "modes"}), flush=True)
    data = dict(header=harness.header(NAME, argv, precision="float64"), problem=prm, fd_backend=backend, devito_version=version,
                fd_courant=args.courant, devito_against_numpy=check, points=points)
    data["summary"] = summary(points)
    print(json.dumps(data["summary"]), flush=True)
    harness.write_json(out / "disc_fd.json", {k: v for k, v in data.items() if k != "header"}, data["header"])
    plot(data, figures / "disc_fd.png")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
