"""A/B speed in one run: a base commit (A) against the working tree (B), seconds per step and bytes per particle.

The cases: the 1D fast path on a one_way-like set (a driven zone x < 0 and free
particles up to 80 m, the 1D defaults, h = 2 dx): on B the one solver's band at d = 1
(Simulation, structure ``band``, on geometry.tube), on A the base's own 1D fast path
(the 1D stack's ``Simulation`` on ``particles.lattice`` where its tree has that stack,
else the band as on B); and the 2D and
3D solver on a periodic square / cubic lattice (cubic spline, h = 1.3 dx, the
gradient correction and linear rates, a Gaussian pulse as the initial state:
benchmarks/performance_nd.py's set-up) with the ``lattice`` and the ``csr``
structures, each at N about ``--sizes`` (1D: N particles; 2D: round(N^(1/2))^2;
3D: round(N^(1/3))^3).

Each side runs in its own Python process with its own checkout first on
``sys.path`` (A: ``git worktree add`` of ``--base`` into a temporary folder, removed
afterwards; B: this checkout), so the two codes never mix. The processes stay up
for the whole run and take one command per line on stdin (build a case, time one
repeat, free it); both build the same case, then the repeats alternate A B B A A
B ... so that a drift of the machine's speed falls on both sides alike. A repeat
is one ``run`` of ``--steps`` steps (0: about 5e6 / N, at least 5) with one guard
check at its end, after a warm-up run (compilation, the graph's capture); its
time is the solver's ``wall_time_s`` (stepping and the check) over the steps, and
the process's CPU time over the same span (the solver's ``cpu_time_s`` where it
has one, else around ``run``): one core's work, which other load on a shared
machine inflates much less than the wall time (the CPU kernels run on one thread).
Memory per particle is the solver's ``memory_bytes()`` / N. The driver looks the
solver's names up instead of assuming them (the 1D and d-dimensional solvers,
the neighbour search's field ``neighbours`` or ``search``, the structure as an
argument or a configuration field), so it runs on either side of a rename.

    python -m benchmarks.ab_speed --base a395afe --sizes 1e4 1e5 1e6 --out results/ab_speed
    python -m benchmarks.ab_speed --sizes 1e4 --repeats 3              # a quick look
    python -m benchmarks.ab_speed --skip 3d-csr-1e6                    # leave the heaviest case out
    python -m benchmarks.ab_speed --base-dir ab_base --base a395afe     # A from a folder (a machine without git)

Writes ``ab_speed_<device>.json`` (rows: side, commit, dim, structure, the solver class built, N, median
and every repeat's seconds per step, wall and CPU, bytes per particle; and per
case the ratios B/A) and ``ab_speed_<device>.png`` (B/A per case with the ±5 % band) into ``--out``.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from benchmarks import harness

NAME = "ab_speed"
TAG = "@@ab "  # the driver's replies start with it (Warp and the library may print other lines)
BAND = 0.05

# The driver: ``python DRIVER ROOT MODE``; ROOT's checkout goes first on sys.path; MODE says what the
# 1D case builds: ``own`` (A: the checkout's 1D stack where it has one, else the one solver's band) or
# ``band`` (B: the one solver's band). One JSON command per line on stdin, one TAG-prefixed JSON reply
# per command on stdout. It looks names up, because the code it measures is being renamed (see the
# module doc).
DRIVER = r'''
import dataclasses, gc, importlib, inspect, json, math, pkgutil, sys, time, traceback
ROOT = sys.argv[1]
MODE_1D = sys.argv[2]
sys.path.insert(0, ROOT)
import numpy as np
import warp as wp
wp.config.quiet = True
wp.config.log_level = 30
import warp_acoustics as wa

TAG = "@@ab "


def reply(obj):
    sys.stdout.write(TAG + json.dumps(obj) + "\n")
    sys.stdout.flush()


_walked = None


def find(name, prefer=()):
    """The attribute ``name`` of the first module in ``prefer`` that has it, else of any module of the package."""
    global _walked
    for mod in prefer:
        try:
            m = importlib.import_module(mod)
        except ImportError:
            continue
        if hasattr(m, name):
            return getattr(m, name)
    if _walked is None:
        _walked = []
        for info in pkgutil.walk_packages(wa.__path__, "warp_acoustics."):
            try:
                _walked.append(importlib.import_module(info.name))
            except Exception:
                pass
    for m in _walked:
        if hasattr(m, name):
            return getattr(m, name)
    raise LookupError(f"no {name} in warp_acoustics")


def config(**kw):
    """A SolverConfig with the fields of ``kw`` that it has (``search`` written to the field that holds it)."""
    cls = find("SolverConfig", ("warp_acoustics", "warp_acoustics.solver", "warp_acoustics.model.config"))
    fields = {f.name for f in dataclasses.fields(cls)}
    search = kw.pop("search", None)
    structure = kw.pop("structure", None)
    if search is not None:
        for key in ("search", "neighbours"):
            if key in fields:
                kw[key] = search
                break
    if structure is not None and "structure" in fields:
        kw["structure"] = structure
    return cls(**{k: v for k, v in kw.items() if k in fields}), fields


def takes(cls, name):
    try:
        return name in inspect.signature(cls).parameters
    except (TypeError, ValueError):
        return False


def nd_solver():
    """The d-dimensional solver: the one Simulation where it exists, else a base's SimulationND."""
    # a base's d-dimensional solver (before the 1D stack's deletion: solver_nd) first, then this tree's: a base's
    # names go first everywhere here, as an editable install's finder would hand a base this tree's new modules
    for mod, name in (("warp_acoustics.solver_nd", "SimulationND"), ("warp_acoustics.solver.simulation", "Simulation")):
        try:
            return getattr(importlib.import_module(mod), name)
        except (ImportError, AttributeError):
            pass
    return find("Simulation", ("warp_acoustics",))


def stack_1d():
    """(lattice, Simulation) of the checkout's 1D stack (particles.lattice, solver.Simulation), or None without it."""
    try:
        lattice = importlib.import_module("warp_acoustics.particles").lattice
        simulation = importlib.import_module("warp_acoustics.solver").Simulation  # a base before the layout
    except (ImportError, AttributeError):
        return None
    return lattice, simulation


def build(case):
    dev, prec, dim, n_target = case["device"], case["precision"], case["dim"], case["n"]
    if dim == 1:  # the 1D fast path on a one_way-like set
        left_zone = find("left_zone", ("warp_acoustics", "warp_acoustics.sources", "warp_acoustics.model.sources"))
        Medium = find("Medium", ("warp_acoustics", "warp_acoustics.solver", "warp_acoustics.model.config"))
        x_min, x_max = -10.0, 80.0
        dx = (x_max - x_min) / (n_target - 1)
        zones = [left_zone(x_min, 0.0, 50.0, 50.0)]
        stack = stack_1d() if MODE_1D == "own" else None
        if stack is not None:  # the 1D stack's Simulation: its band, the zone in its particles
            lattice, Simulation = stack
            parts = lattice(x_min, x_max, dx, zones)
            cfg, _ = config(dx=dx, device=dev, precision=prec, check_interval=case["steps"])
            sim = Simulation(parts, Medium(340.0, 1.0), cfg)
            n, solver = parts.n, "Simulation (1D stack)"
        else:  # the one solver's band at d = 1, the zone driven by zone_kernels
            tube = find("tube", ("warp_acoustics.geometry", "warp_acoustics.model.geometry"))
            ps = tube(x_min, x_max, dx)
            cfg, _ = config(dx=dx, device=dev, precision=prec, check_interval=case["steps"], structure="band")
            Sim = nd_solver()
            kw = {"structure": "band"} if takes(Sim, "structure") else {}
            sim = Sim(ps, Medium(340.0, 1.0), cfg, zones=zones, **kw)
            n, solver = ps.n, type(sim).__name__ + " (d = 1)"
        initial = None
        kind = getattr(getattr(sim, "structure", None), "kind", None) or type(getattr(sim, "structure", None)).__name__
        if stack is None and kind != "band":
            raise RuntimeError(f"asked for the band structure, the solver built {kind}")
    else:
        box_lattice = find("box_lattice", ("warp_acoustics.geometry", "warp_acoustics.model.geometry"))
        cube = find("cube", ("warp_acoustics.geometry", "warp_acoustics.model.geometry"))
        Medium = find("Medium", ("warp_acoustics", "warp_acoustics.solver", "warp_acoustics.model.config"))
        m = int(round(n_target ** (1.0 / dim)))
        dx = 0.1
        ps = box_lattice(cube(dim, m * dx), dx)
        r2 = (ps.x**2).sum(axis=1)
        p0 = np.exp(-r2 / (2 * (0.1 * m * dx) ** 2))
        cfg, fields = config(dx=dx, h_ratio=1.3, cfl=1.0, correction="kgc", formulation="linear", device=dev,
                             precision=prec, check_interval=case["steps"], search="hashgrid",
                             structure=case["structure"])
        Sim = nd_solver()
        kw = {"structure": case["structure"]} if takes(Sim, "structure") else {}
        sim = Sim(ps, Medium(340.0, 1.0), cfg, **kw)
        n, initial = ps.n, (p0 / 340.0**2, np.zeros((ps.n, dim)))
        solver = type(sim).__name__
        kind = getattr(sim.structure, "kind", None)
        if kind is not None and kind != case["structure"]:
            raise RuntimeError(f"asked for the {case['structure']} structure, the solver built {kind}")
    h = getattr(sim, "h", None) or cfg.h_ratio * cfg.dx
    dt = cfg.cfl * h / 340.0
    return dict(sim=sim, n=n, initial=initial, t_end=case["steps"] * dt, kind=kind, solver=solver)


state = {}


def time_one(st):
    sim = st["sim"]
    t0, c0 = time.perf_counter(), time.process_time()
    if st["initial"] is None:
        sim.run(st["t_end"])
    else:
        sim.run(st["t_end"], initial=st["initial"])
    outer, outer_cpu = time.perf_counter() - t0, time.process_time() - c0
    steps = int(getattr(sim, "n_steps", 0) or 0)
    wall, cpu = getattr(sim, "wall_time_s", None), getattr(sim, "cpu_time_s", None)
    return dict(seconds=float(wall if wall is not None else outer), outer_seconds=outer,
                cpu_seconds=float(cpu if cpu is not None else outer_cpu), steps=steps)


for line in sys.stdin:
    line = line.strip()
    if not line:
        continue
    cmd = json.loads(line)
    try:
        op = cmd["op"]
        if op == "build":
            state.clear()
            gc.collect()
            t0 = time.perf_counter()
            st = build(cmd["case"])
            warm = time_one(st)  # compilation, the graph's capture
            state.update(st)
            mem = getattr(st["sim"], "memory_bytes", None)
            reply(dict(ok=True, n=st["n"], structure=st["kind"], solver=st["solver"], setup_s=time.perf_counter() - t0,
                       warm_up=warm, memory_bytes=int(mem()) if mem else None, package=wa.__file__))
        elif op == "time":
            r = time_one(state)
            reply(dict(ok=True, **r))
        elif op == "free":
            state.clear()
            gc.collect()
            reply(dict(ok=True))
        elif op == "quit":
            reply(dict(ok=True))
            break
        else:
            reply(dict(ok=False, error=f"unknown op {op!r}"))
    except Exception as e:
        state.clear()
        reply(dict(ok=False, error=f"{type(e).__name__}: {e}".splitlines()[0],
                   trace=traceback.format_exc()[-2000:]))
'''


def parse_reply(line: str):
    """The driver's reply on ``line`` (a dict), or None for a line that is not one (other output)."""
    if not line.startswith(TAG):
        return None
    return json.loads(line[len(TAG):])


class Side:
    """One side's driver process: its checkout first on sys.path, one command and one reply at a time."""

    def __init__(self, label: str, root: Path, commit: str, driver: Path, timeout: float, mode_1d: str):
        self.label, self.root, self.commit, self.timeout = label, Path(root), commit, timeout
        env = dict(os.environ)
        # the checkout goes first on sys.path in the driver; keep what the environment adds beside it (a
        # device machine's Warp outside site-packages), but not this or another checkout of the project
        keep = [p for p in env.get("PYTHONPATH", "").split(os.pathsep)
                if p and not (Path(p).resolve() / "warp_acoustics").is_dir()]
        env["PYTHONPATH"] = os.pathsep.join(keep)
        self.proc = subprocess.Popen([sys.executable, str(driver), str(self.root), mode_1d], cwd=str(self.root),
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env, bufsize=1)

    def ask(self, **cmd) -> dict:
        self.proc.stdin.write(json.dumps(cmd) + "\n")
        self.proc.stdin.flush()
        while True:
            line = self.proc.stdout.readline()
            if not line:
                raise RuntimeError(f"side {self.label}: the driver ended (exit {self.proc.poll()})")
            rep = parse_reply(line.rstrip("\n"))
            if rep is not None:
                return rep

    def close(self):
        try:
            if self.proc.poll() is None:
                self.ask(op="quit")
                self.proc.wait(timeout=30)
        except Exception:  # noqa: BLE001 - a driver that will not quit is ended
            self.proc.kill()


def _git(*args, cwd=harness.ROOT) -> str:
    return subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, check=True).stdout.strip()


def cases(sizes, dims, structures, skip, steps, device, precision):
    out = []
    for dim in dims:
        for structure in (("band",) if dim == 1 else structures):
            for n in sizes:
                name = f"{dim}d-{structure}-{n:.0e}".replace("+0", "").replace("+", "")
                if name in skip:
                    continue
                s = steps if steps > 0 else max(5, int(round(5e6 / n)))
                out.append(dict(name=name, dim=dim, structure=structure, n=int(n), steps=s, device=device,
                                precision=precision))
    return out


def plot(data: dict, path) -> None:
    """B/A seconds per step per case, the ±5 % band shaded."""
    plt = harness.pyplot()
    ratios = [r for r in data["ratios"] if r.get("ratio") is not None]
    fig, ax = plt.subplots(figsize=(max(5.0, 0.6 * len(ratios) + 2), 4))
    x = np.arange(len(ratios))
    ax.axhspan(1 - BAND, 1 + BAND, color="tab:green", alpha=0.15, label="±5 %")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.bar(x, [r["ratio"] for r in ratios], color=["tab:blue" if abs(r["ratio"] - 1) <= BAND else "tab:red"
                                                   for r in ratios])
    for xi, r in zip(x, ratios):
        ax.text(xi, r["ratio"], f"{r['ratio']:.3f}", ha="center", va="bottom", fontsize=7)
    ax.set_xticks(x)
    ax.set_xticklabels([r["case"] for r in ratios], rotation=45, ha="right", fontsize=8)
    ax.set_ylabel("seconds per step, B / A (median)")
    m = data["meta"]
    ax.set_title(f"A {m['base'][:9]} vs B {m['head'][:9]}, {m['device']}, {m['precision']}", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    harness.save_figure(fig, path, dpi=110)


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/ab_speed", device="cpu", precision="float64",
                        replot="redraw the chart of this JSON and exit", replot_path=True)
    ap.add_argument("--base", default="a395afe", help="the commit A (default %(default)s: before issue 21)")
    ap.add_argument("--sizes", nargs="+", type=float, default=[1e4, 1e5, 1e6], help="N per case")
    ap.add_argument("--dims", nargs="+", type=int, default=[1, 2, 3], choices=(1, 2, 3))
    ap.add_argument("--structures", nargs="+", default=["lattice", "csr"], choices=("lattice", "csr"),
                    help="2D/3D structures")
    ap.add_argument("--skip", nargs="*", default=[], metavar="CASE",
                    help="cases to leave out, e.g. 3d-csr-1e6 (names: DIMd-STRUCTURE-SIZE, 1D: 1d-band-SIZE)")
    ap.add_argument("--base-dir", default=None, help="a folder holding the base's warp_acoustics/ (e.g. `git archive "
                    "a395afe warp_acoustics | tar -x -C DIR`), for a machine without the repository's history; "
                    "--base then only names it")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=0, help="steps per repeat (0: about 5e6 / N, at least 5)")
    ap.add_argument("--timeout", type=float, default=3600.0, help="seconds a side may take for one command")
    args = ap.parse_args(argv)
    if args.replot:
        plot(json.loads(Path(args.replot).read_text()), Path(args.replot).with_suffix(".png"))
        return 0
    if args.repeats < 1:
        raise harness.ConfigError("--repeats", f"must be an integer >= 1, got {args.repeats}")
    harness.check_device(args.device)
    out = harness.output_dir(args.out)
    base_dir = None if args.base_dir is None else Path(args.base_dir).resolve()
    if base_dir is not None:
        if not (base_dir / "warp_acoustics" / "__init__.py").is_file():
            raise harness.ConfigError("--base-dir", f"{args.base_dir} holds no warp_acoustics/ package")
        base = args.base
    else:
        try:
            base = _git("rev-parse", "--verify", args.base + "^{commit}")
        except subprocess.CalledProcessError:
            raise harness.ConfigError("--base", f"{args.base!r} is not a commit of this repository") from None
    head = harness.commit()
    todo = cases(sorted(args.sizes), sorted(set(args.dims)), args.structures, set(args.skip), args.steps,
                 args.device, args.precision)
    tmp = Path(tempfile.mkdtemp(prefix="ab_speed_"))
    tree = tmp / "base" if base_dir is None else base_dir
    rows, ratios, sides = [], [], []
    try:
        if base_dir is None:
            _git("worktree", "add", "--detach", str(tree), base)
        driver = tmp / "driver.py"
        driver.write_text(DRIVER)
        sides = [Side("A", tree, base, driver, args.timeout, "own"),
                 Side("B", harness.ROOT, head, driver, args.timeout, "band")]
        print(f"A = {base[:12]} ({tree}), B = {head[:12]} ({harness.ROOT}); {len(todo)} cases, "
              f"{args.repeats} repeats each, {args.device} {args.precision}", flush=True)
        print(f"{'case':>16} {'N':>8} {'steps':>5} {'A s/step':>10} {'B s/step':>10} {'B/A':>6} {'cpu B/A':>7} "
              f"{'A B/part':>9} {'B B/part':>9}", flush=True)
        for case in todo:
            built = [s.ask(op="build", case=case) for s in sides]
            for s, b in zip(sides, built):  # each side measures its own checkout, never the installed package
                if b.get("ok") and not Path(b["package"]).resolve().is_relative_to(s.root.resolve()):
                    raise RuntimeError(f"side {s.label} imported {b['package']}, not its checkout {s.root}")
            results = {s.label: dict(build=b, seconds=[], cpu=[], steps=None) for s, b in zip(sides, built)}
            if all(b.get("ok") for b in built):
                for r in range(args.repeats):
                    order = sides if r % 2 == 0 else sides[::-1]  # A B, B A, A B, ...
                    for s in order:
                        rep = s.ask(op="time")
                        if not rep.get("ok"):
                            results[s.label]["error"] = rep.get("error")
                            break
                        results[s.label]["seconds"].append(rep["seconds"] / max(rep["steps"], 1))
                        results[s.label]["cpu"].append(rep["cpu_seconds"] / max(rep["steps"], 1))
                        results[s.label]["steps"] = rep["steps"]
            for s in sides:
                s.ask(op="free")
            med = {}
            for s in sides:
                res, b = results[s.label], results[s.label]["build"]
                row = dict(side=s.label, commit=s.commit, case=case["name"], dim=case["dim"],
                           structure=case["structure"], n_target=case["n"], n=b.get("n"), steps=res["steps"],
                           structure_built=b.get("structure"), solver=b.get("solver"), device=args.device,
                           precision=args.precision,
                           repeats=len(res["seconds"]), seconds_per_step=res["seconds"],
                           median_seconds_per_step=float(np.median(res["seconds"])) if res["seconds"] else None,
                           cpu_seconds_per_step=res["cpu"],
                           median_cpu_seconds_per_step=float(np.median(res["cpu"])) if res["cpu"] else None,
                           bytes_per_particle=(b["memory_bytes"] / b["n"] if b.get("memory_bytes") and b.get("n")
                                               else None),
                           setup_s=b.get("setup_s"), error=res.get("error") or (None if b.get("ok") else b.get("error")))
                rows.append(row)
                med[s.label] = row
            a, b = med["A"], med["B"]
            ratio = (b["median_seconds_per_step"] / a["median_seconds_per_step"]
                     if a["median_seconds_per_step"] and b["median_seconds_per_step"] else None)
            cpu_ratio = (b["median_cpu_seconds_per_step"] / a["median_cpu_seconds_per_step"]
                         if a["median_cpu_seconds_per_step"] and b["median_cpu_seconds_per_step"] else None)
            mem_ratio = (b["bytes_per_particle"] / a["bytes_per_particle"]
                         if a["bytes_per_particle"] and b["bytes_per_particle"] else None)
            ratios.append(dict(case=case["name"], dim=case["dim"], structure=case["structure"], n=b["n"] or a["n"],
                               ratio=ratio, cpu_ratio=cpu_ratio, memory_ratio=mem_ratio, within_band=None if ratio is None else
                               abs(ratio - 1.0) <= BAND, errors={k: v["error"] for k, v in med.items() if v["error"]}))

            def f(v, fmt):
                return format(v, fmt) if v is not None else "-"

            print(f"{case['name']:>16} {f(b['n'] or a['n'], 'd'):>8} {f(b['steps'] or a['steps'], 'd'):>5} "
                  f"{f(a['median_seconds_per_step'], '.4e'):>10} {f(b['median_seconds_per_step'], '.4e'):>10} "
                  f"{f(ratio, '.3f'):>6} {f(cpu_ratio, '.3f'):>7} {f(a['bytes_per_particle'], '.1f'):>9} "
                  f"{f(b['bytes_per_particle'], '.1f'):>9}"
                  + (f"  errors: {ratios[-1]['errors']}" if ratios[-1]["errors"] else ""), flush=True)
    finally:
        for s in sides:
            s.close()
        if base_dir is None:
            try:
                _git("worktree", "remove", "--force", str(tree))
            except subprocess.CalledProcessError:
                pass
            subprocess.run(["git", "worktree", "prune"], cwd=harness.ROOT, capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)
    meta = dict(base=base, head=head, device=args.device, precision=args.precision, repeats=args.repeats,
                band=BAND, order="repeats alternate A B, B A, ... after one warm-up run per side and case")
    tag = args.device.replace(":", "")
    head_block = harness.header(NAME, argv, device=args.device, precision=args.precision)
    data = dict(meta=meta, rows=rows, ratios=ratios)
    harness.write_json(out / f"ab_speed_{tag}.json", data, head_block)
    plot(dict(header=head_block, **data), out / f"ab_speed_{tag}.png")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
