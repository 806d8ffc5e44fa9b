"""What probes, field files and animation frames cost a run: stepping wall time with and without them.

The one-way scene at ``--dx`` values (default 0.05 m: 1801 particles, 680 steps;
0.01 m: 9001 particles, 3400 steps), each configuration run ``--repeats`` times,
median and minimum of the stepping wall time (the cases run round robin) (metrics.json's ``wall_time_s``: the steps, the
checks and whatever runs at the checks — the field writer's snapshot and file, the
animator's snapshot; compilation and graph capture excluded):

* none — the plain run;
* probes 3 / 30, every 1 step; probes 3 every 10 steps (SPH interpolation);
* fields at every check (about 50 .vtu files; ``--fields-every 1``; written by a
  background thread, waited for after the run);
* animation frames at every check (copy only; the GIF is drawn after the run,
  its drawing time reported apart).

Also checks that every configuration leaves result.npz's p bit-identical to the
plain run. The wall times are those of a shared machine: the process CPU time of
the whole run_scene call (set-up, stepping, the writer thread) is less disturbed by
other processes, and its differences are the cost. Writes ``output_cost.json`` into ``--out``.

    python -m benchmarks.output_cost --out docs/data
"""

from __future__ import annotations

import sys
import tempfile
import time

import numpy as np

from benchmarks import harness
from scenarios import one_way
from warp_acoustics import run_scene
from warp_acoustics.model import presets
from warp_acoustics.io.output import Animator, FieldWriter
from warp_acoustics.model.probes import ProbeSpec


NAME = "output_cost"


def _probes(n, every, length):
    return ProbeSpec(np.linspace(1.0, length - 1.0, n)[:, None] + 0.0125, every, "sph")


def measure(dx: float, repeats: int, device: str) -> dict:
    sc = one_way.scene()
    cfg = presets.solver_config(None, dx=dx, device=device)
    cases = {
        "none": {},
        "probes_3_every_1": {"probes": _probes(3, 1, 80.0)},
        "probes_30_every_1": {"probes": _probes(30, 1, 80.0)},
        "probes_3_every_10": {"probes": _probes(3, 10, 80.0)},
        "fields_every_check": {"fields": True},
        "animation_frames": {"animate": True},
    }
    runs = {name: {"wall": [], "cpu": [], "extra": [], "draw": [], "close": []} for name in cases}
    ref, files = None, None
    for _ in range(repeats):  # round robin: a change of the machine's load hits every case alike
        for name, case in cases.items():
            with tempfile.TemporaryDirectory() as tmp:
                writer = FieldWriter(tmp, sc.name, 1) if case.get("fields") else None
                anim = Animator(sc.name, sc.exact_pressure, sc.physical) if case.get("animate") else None
                hook = writer or anim
                c0 = time.process_time()
                r = run_scene(sc, cfg, probes=case.get("probes"),
                              on_check=None if hook is None else hook.on_check)
                if writer is not None:
                    writer.close()
                    files = len(writer.entries)
                    runs[name]["close"].append(writer.close_seconds)
                runs[name]["cpu"].append(time.process_time() - c0)
                runs[name]["wall"].append(r.metrics["wall_time_s"])
                if hook is not None:
                    runs[name]["extra"].append(hook.seconds)
                if anim is not None:
                    t0 = time.perf_counter()
                    anim.save(tmp)
                    runs[name]["draw"].append(time.perf_counter() - t0)
            if ref is None:
                ref = r.p.tobytes()
            assert r.p.tobytes() == ref, f"{name} changed the fields"
    out = {}
    for name, case in cases.items():
        walls = runs[name]["wall"]
        row = {"wall_time_s_median": float(np.median(walls)), "wall_time_s_min": float(np.min(walls)),
               "wall_time_s": walls, "cpu_time_s_median": float(np.median(runs[name]["cpu"]))}
        if runs[name]["close"]:
            row["close_wait_s_median"] = float(np.median(runs[name]["close"]))
        if runs[name]["extra"]:
            row["at_checks_s_median"] = float(np.median(runs[name]["extra"]))
        if runs[name]["draw"]:
            row["gif_drawing_s_median"] = float(np.median(runs[name]["draw"]))
        if case.get("fields"):
            row["files"] = files
        out[name] = row
    base, low = out["none"]["wall_time_s_median"], out["none"]["wall_time_s_min"]
    for row in out.values():
        row["relative_to_none"] = row["wall_time_s_median"] / base
        row["min_relative_to_none"] = row["wall_time_s_min"] / low
        row["cpu_relative_to_none"] = row["cpu_time_s_median"] / out["none"]["cpu_time_s_median"]
    return {"dx": dx, "n_particles": int(r.metrics["n_particles"]), "n_steps": int(r.metrics["n_steps"]),
            "cases": out}


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/output_cost", device="cpu")
    ap.add_argument("--dx", type=float, nargs="+", default=[0.05, 0.01])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    harness.check_device(args.device)
    out = harness.output_dir(args.out)
    rows = [measure(dx, args.repeats, args.device) for dx in args.dx]
    for r in rows:
        print(f"dx = {r['dx']:g} m: N = {r['n_particles']}, {r['n_steps']} steps")
        for name, c in r["cases"].items():
            more = (f", waiting for the files after the run {c['close_wait_s_median']:.3f} s"
                    if "close_wait_s_median" in c else "") + (f", at checks {c['at_checks_s_median']:.3f} s" if "at_checks_s_median" in c else "") + (
                f", GIF drawn in {c['gif_drawing_s_median']:.2f} s after the run" if "gif_drawing_s_median" in c
                else "")
            print(f"  {name:<20} median {c['wall_time_s_median']:.4f} s ({c['relative_to_none']:.2f}x), "
                  f"min {c['wall_time_s_min']:.4f} s ({c['min_relative_to_none']:.2f}x); process CPU time of the "
                  f"whole run {c['cpu_time_s_median']:.3f} s ({c['cpu_relative_to_none']:.2f}x){more}")
    harness.write_json(out / "output_cost.json", {"repeats": args.repeats, "results": rows},
                       harness.header(NAME, argv, device=args.device))
    print(f"wrote {out}/output_cost.json")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
