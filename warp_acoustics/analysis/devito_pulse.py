"""The 2D periodic pulse by finite differences in Devito, served to another process one timed run at a time.

The finite-difference side of benchmarks/high_order_devito.py (and the scheme of benchmarks/accuracy_nd.py's
``devito_point``): p_tt = c0² ∇²p on the square grid of (n + 1)² nodes x_ij = -L/2 + (i, j) h, h = L / n (m),
zero boundary values, Devito's space order ``space_order`` (2 or 4) in the Laplacian and second order in time,
nt = ceil(t_end / (courant h / c0)) steps of dt = t_end / nt. The start: u(0) = exp(-|x|² / 2σ²), u(-dt) by
Taylor with zero initial velocity, u(0) + (c0 dt)²/2 ∇²_h u(0) (the five-point Laplacian). Inside the disc
r < L/2 - c0 t_end neither the boundary nor the periodic images of the exact solution reach by t_end.

This file imports NumPy only (Devito inside the functions), so that a Python with Devito installed runs it as a
script, without this package:

    python warp_acoustics/analysis/devito_pulse.py

It reads one JSON request per line on stdin and answers each with one JSON line on stdout (everything else it
or Devito prints goes to stderr):

* ``{"info": true}``: Devito's version, language, platform, optimisation level, the compiler's class, its
  command, flags and version, and OMP_NUM_THREADS;
* ``{"space_order": s, "n": n, "box": L, "sigma": σ, "c0": c0, "t_end": t, "courant": C, "field": PATH}``: one
  timed run (the operator is built and compiled at the first request of its (s, n, ...) and run once untimed);
  the answer: ``cpu_time_s`` (process CPU seconds over ``Operator.apply``), ``wall_time_s``, ``section_time_s``
  (Devito's own timing of its loop nests, the C code alone), ``n_steps``, ``dt``, ``dx``, ``compile_s`` (at the
  first request); where ``field`` is given, the (n, n) field at t_end (the nodes i, j < n) is saved there (.npy).
"""

from __future__ import annotations

import json
import math
import os
import sys
import time

import numpy as np

_OPS: dict = {}


def info() -> dict:
    """What compiled and ran the finite-difference code."""
    import devito
    from devito import configuration

    cc = configuration["compiler"]
    return dict(devito_version=devito.__version__, language=str(configuration["language"]),
                platform=str(configuration["platform"]), opt=str(configuration["opt"]),
                compiler=type(cc).__name__, cc=getattr(cc, "cc", None), cflags=list(getattr(cc, "cflags", [])),
                ldflags=list(getattr(cc, "ldflags", [])), compiler_version=str(getattr(cc, "version", "")),
                omp_num_threads=os.environ.get("OMP_NUM_THREADS"), python=sys.executable)


def _operator(space_order: int, n: int, box: float, sigma: float, c0: float, t_end: float, courant: float):
    key = (space_order, n, box, sigma, c0, t_end, courant)
    if key in _OPS:
        return _OPS[key], 0.0
    from devito import Eq, Grid, Operator, TimeFunction, configuration, solve

    configuration["log-level"] = "ERROR"
    t0 = time.perf_counter()
    dx = box / n
    grid = Grid(shape=(n + 1, n + 1), extent=(box, box), origin=(-box / 2, -box / 2))
    u = TimeFunction(name="u", grid=grid, time_order=2, space_order=space_order)
    nt = int(math.ceil(t_end / (courant * dx / c0)))
    dt = t_end / nt
    x = np.linspace(-box / 2, box / 2, n + 1)
    gx, gy = np.meshgrid(x, x, indexing="ij")
    p0 = np.exp(-(gx**2 + gy**2) / (2 * sigma**2))
    lap = np.zeros_like(p0)
    lap[1:-1, 1:-1] = (p0[2:, 1:-1] + p0[:-2, 1:-1] + p0[1:-1, 2:] + p0[1:-1, :-2] - 4 * p0[1:-1, 1:-1]) / dx**2
    op = Operator([Eq(u.forward, solve(u.dt2 - c0**2 * u.laplace, u.forward))])
    entry = dict(u=u, op=op, p0=p0, u_prev=p0 + 0.5 * (c0 * dt) ** 2 * lap, nt=nt, dt=dt, dx=dx, n=n)
    _start(entry)
    op.apply(time_m=1, time_M=1, dt=dt)  # compiles
    _OPS[key] = entry
    return entry, time.perf_counter() - t0


def _start(e: dict) -> None:
    e["u"].data[0, :] = e["u_prev"]
    e["u"].data[1, :] = e["p0"]


def run(req: dict) -> dict:
    """One timed run of the request's operator (module doc)."""
    e, compile_s = _operator(int(req["space_order"]), int(req["n"]), float(req["box"]), float(req["sigma"]),
                             float(req["c0"]), float(req["t_end"]), float(req["courant"]))
    _start(e)
    t0, c0 = time.perf_counter(), time.process_time()
    summary = e["op"].apply(time_m=1, time_M=e["nt"], dt=e["dt"])
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    try:
        section = float(sum(v.time for v in summary.values()))
    except (AttributeError, TypeError):
        section = None
    if req.get("field"):
        n = e["n"]
        np.save(req["field"], np.array(e["u"].data[(e["nt"] + 1) % 3][:n, :n]))
    return dict(cpu_time_s=cpu, wall_time_s=wall, section_time_s=section, n_steps=e["nt"], dt=e["dt"], dx=e["dx"],
                compile_s=compile_s)


def serve(stdin=sys.stdin, stdout=None) -> None:
    out = stdout or sys.stdout
    sys.stdout = sys.stderr  # Devito's and the compiler's prints stay off the answers
    for line in stdin:
        if not line.strip():
            continue
        req = json.loads(line)
        try:
            ans = info() if req.get("info") else run(req)
        except Exception as exc:  # noqa: BLE001 - the caller reports it
            ans = dict(error=f"{type(exc).__name__}: {exc}")
        out.write(json.dumps(ans) + "\n")
        out.flush()


if __name__ == "__main__":
    serve()
