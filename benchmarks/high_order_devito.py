"""SPH orders 2 and 4 against Devito space orders 2 and 4 on the 2D pulse, side by side in one run.

Issue 26's cost goal: the CPU time to reach rms 1e-3 on the 2D periodic pulse (box 10 m, σ = 0.5 m,
t = 0.01 s), SPH at order 4 against Devito at space order 4, on the same machine and one thread each.

- SPH: ``scenarios.periodic_pulse`` in 2D in this Python (cubic, h = 1.3 dx, gradient correction, linear
  rates, the lattice structure, float64 on the CPU device: Warp's CPU kernels on one thread), order 2 and
  order 4 (with its time correction and start), each at 0.98 of its own leapfrog limit (presets.cfl_limit).
- FD: warp_acoustics/analysis/devito_pulse.py (accuracy_nd's ``devito_point`` scheme: (n + 1)² nodes, zero
  boundary values, space order 2 or 4, second order in time, c0 dt / dx = 0.7 / √2) run by ``--fd-python``
  (a Python with Devito installed) as one long-lived subprocess, DEVITO_LANGUAGE=C (no OpenMP: one thread)
  and OMP_NUM_THREADS=1; each operator is compiled and run once before it is timed.

Both are measured with the same metric (accuracy_nd's): the rms of p - p_exact over the nodes / particles in
the disc r < 4 m, over the amplitude, p_exact the spectral solution (physics/analytic.periodic_gaussian), and
the same cost: the process's CPU seconds over the stepping (SPH: metrics['cpu_time_s'], the run loop; FD:
over ``Operator.apply``, Devito's argument processing included; Devito's own timing of its C loop nests alone
is recorded too, ``section_time_s``). Each point is the median of ``--repeats`` runs; the repeats are
interleaved — one round runs every SPH and FD point once, SPH and FD alternating — so that a change of the
shared machine's load hits both sides alike; the load average is recorded at every round.

The cost at rms 1e-3 of each line is interpolated in log-log between the two spacings that bracket it, and
the JSON gives the ratios SPH order 4 / Devito SO4 and SPH order 2 / Devito SO2 (and against the C time).

    python -m benchmarks.high_order_devito --fd-python devito-venv/bin/python --out results/high_order_devito

Writes ``high_order_devito.json`` into ``--out`` and ``high_order_devito.png`` (CPU seconds per run against
rms error, four lines; error against dx) into ``--figures`` (default ``--out``); ``--replot JSON`` redraws it.
"""

from __future__ import annotations

import itertools
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks import harness

NAME = "high_order_devito"
BOX, SIGMA, C0, T_END, R_MAX = 10.0, 0.5, 340.0, 0.01, 4.0
COURANT_FD = 0.7 / math.sqrt(2.0)
TARGET = 1e-3
_BASE = dict(kernel="cubic", h_ratio=1.3, correction="kgc", formulation="linear", structure="lattice")
#: the spacings (m; 10 m / an integer), finer about rms 1e-3 (the pulse needs dx <= 0.2 m: periodic_pulse)
SPH_DXS = {2: (0.125, 0.1, 0.08, 0.0625, 0.05), 4: (0.2, 0.15625, 0.125, 0.1)}
#: the FD grids: n intervals of 10 m / n
FD_NS = {2: (50, 80, 100, 128, 160, 200), 4: (50, 64, 80, 100, 160)}
LINES = ("SPH order 2", "SPH order 4", "Devito SO2", "Devito SO4")
COLOURS = dict(zip(LINES, ("tab:blue", "tab:red", "tab:cyan", "tab:orange")))


def sph_cfl(order: int) -> float:
    """0.98 of the leapfrog limit of the SPH method at ``order`` in 2D (presets' rule), rounded to 3 digits."""
    from warp_acoustics.model import presets

    config = presets.solver_config(dim=2, defaults=dict(_BASE, order=order))
    return round(presets.CFL_OF_LIMIT * presets.cfl_limit(config, 2), 3)


def disc_error(p, p_exact, positions) -> float:
    """accuracy_nd's metric: rms of p - p_exact over r < R_MAX, amplitude 1."""
    disc = np.linalg.norm(positions, axis=1) < R_MAX
    return float(np.sqrt(np.mean((p[disc] - p_exact[disc]) ** 2)))


def sph_run(order: int, dx: float, cfl: float) -> dict:
    from scenarios import periodic_pulse

    r = periodic_pulse.run(dim=2, dx=dx, cfl=cfl, order=order, progress=False, **_BASE)
    m = r.metrics
    return dict(rms_error_rel=disc_error(r.p, r.p_exact, r.positions), rms_error_rel_all=m["rms_error_rel"],
                cpu_time_s=float(m["cpu_time_s"]), wall_time_s=float(m["wall_time_s"]), n=int(m["n_particles"]),
                n_steps=int(m["n_steps"]), cfl=r.config.cfl, order=r.config.order, structure=m.get("structure"))


class DevitoWorker:
    """warp_acoustics/analysis/devito_pulse.py served by ``python`` (one JSON line per request)."""

    def __init__(self, python: str):
        from warp_acoustics.analysis import devito_pulse

        env = dict(os.environ, DEVITO_LANGUAGE="C", OMP_NUM_THREADS="1", DEVITO_LOGGING="ERROR")
        self.proc = subprocess.Popen([python, devito_pulse.__file__], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, env=env)

    def ask(self, req: dict) -> dict:
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise RuntimeError(f"the Devito process ended (exit {self.proc.poll()})")
        ans = json.loads(line)
        if "error" in ans:
            raise RuntimeError(ans["error"])
        return ans

    def close(self):
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


def fd_error(field_path: str, n: int) -> float:
    """The disc metric of a Devito field (n, n) at the nodes -L/2 + (i, j) dx, i, j < n."""
    from warp_acoustics.physics import analytic

    dx = BOX / n
    field = np.load(field_path)
    pe, _ = analytic.periodic_gaussian((n, n), (-BOX / 2, -BOX / 2), dx, (0.0, 0.0), SIGMA, 1.0, C0, 1.0, T_END)
    pe = pe.reshape(n, n, order="F")
    x = -BOX / 2 + dx * np.arange(n)
    gx, gy = np.meshgrid(x, x, indexing="ij")
    disc = gx**2 + gy**2 < R_MAX**2
    return float(np.sqrt(np.mean((field[disc] - pe[disc]) ** 2)))


def fd_request(so: int, n: int, field=None) -> dict:
    return dict(space_order=so, n=n, box=BOX, sigma=SIGMA, c0=C0, t_end=T_END, courant=COURANT_FD, field=field)


def cost_at(points: list, target: float = TARGET, key: str = "cpu_time_s"):
    """The cost ``key`` at rms ``target``: log-log interpolation between the consecutive spacings (coarse to
    fine) whose errors bracket it; None where none do."""
    pts = sorted(points, key=lambda p: -p["dx"])
    for a, b in zip(pts, pts[1:]):
        ea, eb = a["rms_error_rel"], b["rms_error_rel"]
        if (ea - target) * (eb - target) <= 0 and ea != eb:
            w = math.log(target / ea) / math.log(eb / ea)
            return float(math.exp(math.log(a[key]) + w * math.log(b[key] / a[key])))
    return None


def summary(points: list) -> dict:
    from warp_acoustics.analysis.convergence import fit_order

    out = {}
    for line in LINES:
        pts = sorted([p for p in points if p["line"] == line], key=lambda p: -p["dx"])
        if not pts:
            continue
        out[line] = dict(
            cost_at_target_cpu_s=cost_at(pts),
            cost_at_target_section_s=cost_at(pts, key="section_time_s") if line.startswith("Devito") else None,
            order_fit=fit_order([p["dx"] for p in pts], [p["rms_error_rel"] for p in pts])["slope"])
    ratios = {}
    for sph, fd in (("SPH order 4", "Devito SO4"), ("SPH order 2", "Devito SO2"), ("SPH order 4", "Devito SO2")):
        a, b = out.get(sph, {}).get("cost_at_target_cpu_s"), out.get(fd, {}).get("cost_at_target_cpu_s")
        c = out.get(fd, {}).get("cost_at_target_section_s")
        ratios[f"{sph} / {fd}"] = dict(against_apply=a / b if a and b else None,
                                       against_c_loops=a / c if a and c else None)
    return dict(target_rms=TARGET, lines=out, ratios=ratios)


def plot(data: dict, path) -> None:
    plt = harness.pyplot()
    fig, ax = plt.subplots(1, 2, figsize=(13, 5.4))
    s = data["summary"]
    for line in LINES:
        pts = sorted([p for p in data["points"] if p["line"] == line], key=lambda p: -p["dx"])
        if not pts:
            continue
        style = "o-" if line.startswith("SPH") else "s--"
        ax[0].loglog([p["cpu_time_s"] for p in pts], [p["rms_error_rel"] for p in pts], style, color=COLOURS[line],
                     label=line)
        for p in pts:
            ax[0].annotate(f"{p['dx']:g}", (p["cpu_time_s"], p["rms_error_rel"]), textcoords="offset points",
                           xytext=(4, 4), fontsize=7, color=COLOURS[line])
        c = s["lines"][line]["cost_at_target_cpu_s"]
        if c:
            ax[0].plot(c, TARGET, "*", ms=12, color=COLOURS[line])
        if line.startswith("Devito"):
            ax[0].loglog([p["section_time_s"] for p in pts], [p["rms_error_rel"] for p in pts], ":", lw=1,
                         color=COLOURS[line], label=f"{line}, its C loops alone")
        ax[1].loglog([p["dx"] for p in pts], [p["rms_error_rel"] for p in pts], style, color=COLOURS[line],
                     label=f"{line}: order {s['lines'][line]['order_fit']:.2f}")
    r = s["ratios"]
    ax[0].axhline(TARGET, color="grey", lw=0.8, ls=":")
    ax[0].set_xlabel("CPU seconds per run, one thread (median; points labelled by dx, m)")
    ax[0].set_ylabel("rms error / amplitude, r < 4 m")
    ax[0].set_title(f"(a) at rms 1e-3: SPH 4 / SO4 = {_fmt(r['SPH order 4 / Devito SO4']['against_apply'])}, "
                    f"SPH 2 / SO2 = {_fmt(r['SPH order 2 / Devito SO2']['against_apply'])}", fontsize=10)
    ax[1].axhline(TARGET, color="grey", lw=0.8, ls=":")
    ax[1].set_xlabel("dx, m")
    ax[1].set_title("(b) error against spacing", fontsize=10)
    for a in ax:
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=8)
    load = data.get("load_average_rounds") or []
    fig.suptitle(f"2D pulse, t = {T_END} s: SPH against Devito, side by side (commit {harness.of(data, 'commit')}, "
                 f"load average {min(l[0] for l in load):.1f}-{max(l[0] for l in load):.1f})" if load else
                 "2D pulse: SPH against Devito", fontsize=10)
    fig.tight_layout()
    harness.save_figure(fig, path, dpi=110)


def _fmt(x):
    return "n/a" if x is None else f"{x:.2f}x"


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/high_order_devito",
                        replot="redraw the chart of this JSON into --figures and exit", replot_path=True)
    ap.add_argument("--figures", default=None, help="folder of the chart (default --out)")
    ap.add_argument("--fd-python", default=sys.executable, help="a Python with Devito installed")
    ap.add_argument("--repeats", type=int, default=5, help="runs per point (the median is kept; at least 3)")
    args = ap.parse_args(argv)
    figures = Path(args.figures or args.out)
    if args.replot:
        plot(json.loads(Path(args.replot).read_text()), figures / "high_order_devito.png")
        return 0
    harness.quiet_warp()
    out = harness.output_dir(args.out)
    t_start = time.perf_counter()
    fd = DevitoWorker(args.fd_python)
    info = fd.ask({"info": True})
    print("Devito:", json.dumps(info), flush=True)
    cfl = {o: sph_cfl(o) for o in (2, 4)}
    # the points: (line, key) in the interleaved order of one round, SPH and FD alternating
    sph = [(f"SPH order {o}", dict(order=o, dx=dx)) for o in (2, 4) for dx in SPH_DXS[o]]
    fds = [(f"Devito SO{so}", dict(so=so, n=n)) for so in (2, 4) for n in FD_NS[so]]
    order = [x for pair in itertools.zip_longest(sph, fds) for x in pair if x is not None]
    runs = {k: [] for k in range(len(order))}
    first = {}
    with tempfile.TemporaryDirectory() as tmp:
        for k, (line, key) in enumerate(order):  # untimed: Warp's kernels and Devito's operators compiled
            if line.startswith("SPH"):
                first[k] = sph_run(key["order"], key["dx"], cfl[key["order"]])
            else:
                path = str(Path(tmp) / f"f{k}.npy")
                first[k] = dict(fd.ask(fd_request(key["so"], key["n"], path)), rms_error_rel=fd_error(path, key["n"]))
            print(f"{line} {key}: rms {first[k]['rms_error_rel']:.3e} (warm-up)", flush=True)
    loads = []
    for rnd in range(max(3, args.repeats)):
        loads.append(list(os.getloadavg()))
        for k, (line, key) in enumerate(order):
            if line.startswith("SPH"):
                runs[k].append(sph_run(key["order"], key["dx"], cfl[key["order"]]))
            else:
                runs[k].append(fd.ask(fd_request(key["so"], key["n"])))
        print(f"round {rnd + 1}: load {loads[-1][0]:.2f}", flush=True)
    loads.append(list(os.getloadavg()))
    fd.close()
    points = []
    for k, (line, key) in enumerate(order):
        rs = runs[k]
        pt = dict(line=line, **first[k], **{f"{t}_runs": [r[t] for r in rs] for t in ("cpu_time_s", "wall_time_s")})
        for t in ("cpu_time_s", "wall_time_s") + (("section_time_s",) if line.startswith("Devito") else ()):
            pt[t] = float(np.median([r[t] for r in rs]))
        if line.startswith("SPH"):
            pt["same_error_every_run"] = all(r["rms_error_rel"] == first[k]["rms_error_rel"] for r in rs)
            pt["dx"] = key["dx"]
        else:
            pt.update(space_order=key["so"], n=(key["n"] + 1) ** 2, grid=key["n"] + 1, compile_s=first[k]["compile_s"])
        pt["point_steps_per_cpu_s"] = pt["n"] * pt["n_steps"] / pt["cpu_time_s"]
        if "section_time_s" in pt and pt["section_time_s"]:
            pt["point_steps_per_c_loop_s"] = pt["n"] * pt["n_steps"] / pt["section_time_s"]
        points.append(pt)
        print(f"{line}, dx {pt['dx']:g}: rms {pt['rms_error_rel']:.3e}, {pt['cpu_time_s'] * 1e3:.3g} ms CPU"
              + (f" ({pt['section_time_s'] * 1e3:.3g} ms in its C loops)" if "section_time_s" in pt else ""), flush=True)
    data = dict(problem=dict(box=BOX, sigma=SIGMA, c0=C0, t_end=T_END, error_disc_radius=R_MAX,
                             fd_courant=COURANT_FD, sph_method=_BASE, sph_cfl={str(o): c for o, c in cfl.items()}),
                devito=info, fd_env=dict(DEVITO_LANGUAGE="C", OMP_NUM_THREADS="1"), repeats=max(3, args.repeats),
                load_average_rounds=loads, total_wall_s=time.perf_counter() - t_start, points=points)
    data["summary"] = summary(points)
    print(json.dumps(data["summary"]), flush=True)
    head = harness.header(NAME, argv, precision="float64")
    harness.write_json(out / "high_order_devito.json", data, head)
    plot(dict(header=head, **data), figures / "high_order_devito.png")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
