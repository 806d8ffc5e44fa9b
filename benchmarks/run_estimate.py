"""The start line's estimate against the measured wall time of every scene's default run.

Each scene module runs its default command (``python -m scenarios.NAME --out DIR --overwrite``,
figures included) in its own process, one at a time, into a folder of its own under ``--runs`` (default: a
temporary folder, removed afterwards). From its output the first start line's
``about T in all`` (the command so far plus the estimate of stepping, exact solution and output:
solver/simulation.py's start line) and the number of start lines (runs the scene makes);
measured: the process's wall time from start to exit, and metrics.json's ``timing`` (set-up,
stepping, exact solution, output). Also the fit of the output phase's fixed and per-particle
seconds over the scenes (scenes/result.output_estimate_s takes its constants from it).

Writes ``run_estimate.json``, ``run_estimate.txt`` and ``run_estimate.png`` into ``--out``.

    .venv/bin/python -m benchmarks.run_estimate
"""

from __future__ import annotations

import contextlib
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks import harness

NAME = "run_estimate"
SCENES = ("one_way", "counter_propagating", "closed_tube", "tube_reflection", "interface", "absorbing_layer",
          "refraction", "periodic_pulse", "room_modes", "disc_room", "two_sources", "wall_source", "point_source_3d")
UNITS = {"s": 1.0, "min": 60.0, "h": 3600.0}
IN_ALL = re.compile(r"about [^:]*: about ([0-9.e+-]+) (s|min|h) to go, ([0-9.e+-]+) (s|min|h) in all")


def seconds(value: str, unit: str) -> float:
    return float(value) * UNITS[unit]


def run_scene(name: str, out: Path, timeout: float) -> dict:
    """One default run of ``scenarios.name`` into ``out``: its estimate, its wall time and its timing."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", f"scenarios.{name}", "--out", str(out), "--overwrite"],
                          cwd=harness.ROOT, capture_output=True, text=True, timeout=timeout)
    wall = time.perf_counter() - t0
    lines = [m for m in (IN_ALL.search(line) for line in proc.stdout.splitlines()) if m]
    row = {"scene": name, "returncode": proc.returncode, "measured_s": wall, "runs": len(lines)}
    if lines:
        row.update(estimate_s=seconds(lines[0].group(3), lines[0].group(4)),
                   estimates_s=[seconds(m.group(3), m.group(4)) for m in lines])
    try:
        m = json.loads((out / "metrics.json").read_text())
        row.update(timing=m.get("timing", {}), n_particles=m.get("n_particles"), dim=m.get("dim"))
    except (OSError, ValueError):
        row["error"] = (proc.stderr.strip().splitlines() or ["no metrics.json"])[-1]
    return row


def output_fit(rows) -> dict:
    """Least-squares fixed + per-particle seconds of the output phase over the rows that have one."""
    have = [(r["n_particles"], r["timing"]["output_s"]) for r in rows
            if r.get("n_particles") and "output_s" in r.get("timing", {})]
    if len(have) < 2:
        return {}
    n, t = np.array(have, dtype=float).T
    a = np.vstack([np.ones_like(n), n]).T
    (fixed, per), *_ = np.linalg.lstsq(a, t, rcond=None)
    return {"fixed_s": float(fixed), "per_particle_s": float(per), "points": len(have)}


def table(rows, fit) -> str:
    out = [f"{'scene':22s} {'N':>9s} {'runs':>4s} {'estimate':>9s} {'measured':>9s} {'ratio':>6s}  "
           f"{'setup':>6s} {'stepping':>8s} {'exact':>7s} {'output':>6s}"]
    for r in rows:
        tm = r.get("timing", {})
        est = r.get("estimate_s")
        ratio = est / r["measured_s"] if est else float("nan")
        cell = (lambda k: f"{tm[k]:.3g}" if k in tm else "-")
        out.append(f"{r['scene']:22s} {r.get('n_particles') or 0:9d} {r['runs']:4d} "
                   f"{est if est is not None else float('nan'):9.3g} {r['measured_s']:9.3g} {ratio:6.2f}  "
                   f"{cell('setup_s'):>6s} {cell('stepping_s'):>8s} {cell('exact_solution_s'):>7s} "
                   f"{cell('output_s'):>6s}" + (f"  error: {r['error']}" if "error" in r else ""))
    if fit:
        out.append(f"output phase fit over {fit['points']} scenes: {fit['fixed_s']:.3g} s + "
                   f"{fit['per_particle_s']:.3g} s per particle")
    return "\n".join(out) + "\n"


def figure(rows, path):
    plt = harness.pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 5.0))
    have = [r for r in rows if r.get("estimate_s")]
    lo = min(min(r["measured_s"], r["estimate_s"]) for r in have) / 2
    hi = max(max(r["measured_s"], r["estimate_s"]) for r in have) * 2
    line = np.array([lo, hi])
    ax.fill_between(line, line / 2, line * 2, color="0.9", label="within a factor of 2")
    ax.plot(line, line, "k-", lw=0.8)
    for r in have:
        ax.loglog(r["measured_s"], r["estimate_s"], "o" if r["runs"] <= 1 else "s", color="C0" if r["runs"] <= 1
                  else "C3")
        ax.annotate(r["scene"], (r["measured_s"], r["estimate_s"]), fontsize=7, xytext=(3, 3),
                    textcoords="offset points")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_xlabel("measured wall time of the default run, s")
    ax.set_ylabel("the first start line's estimate (in all), s")
    ax.set_title("start-line estimate against the run (squares: several runs)", fontsize=9)
    ax.legend(fontsize=8, loc="upper left")
    harness.save_figure(fig, path)


def run(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/run_estimate")
    ap.add_argument("--scenes", nargs="+", choices=SCENES, default=list(SCENES))
    ap.add_argument("--timeout", type=float, default=900.0, help="seconds a run may take (default %(default)s)")
    ap.add_argument("--runs", default=None, help="folder for the scenes' own output folders (default: a temporary "
                    "folder, removed at the end; --out gets the table, the JSON and the chart only)")
    args = ap.parse_args(argv)
    out = harness.output_dir(args.out)
    with contextlib.ExitStack() as stack:
        runs = (harness.output_dir(args.runs) if args.runs is not None else
                Path(stack.enter_context(tempfile.TemporaryDirectory(prefix="run_estimate_"))))
        return _measure(args, out, runs, argv)


def _measure(args, out: Path, runs: Path, argv) -> int:
    rows = []
    for name in args.scenes:
        rows.append(run_scene(name, runs / name, args.timeout))
        r = rows[-1]
        print(f"{name}: estimate {r.get('estimate_s', float('nan')):.3g} s, measured {r['measured_s']:.3g} s, "
              f"{r['runs']} start lines", flush=True)
    fit = output_fit(rows)
    harness.write_json(out / f"{NAME}.json", {"rows": rows, "output_fit": fit}, harness.header(NAME, argv))
    text = table(rows, fit)
    harness.write_text(out / f"{NAME}.txt", text)
    figure(rows, out / f"{NAME}.png")
    print(text, end="")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(run))
