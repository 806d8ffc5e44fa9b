"""A staircase finite-difference room: the velocity-pressure scheme on a staggered grid, walls as grid cells.

The finite-difference codes' way with a curved wall, the comparison of issue 22 item 5. The linear equations
∂p/∂t = -ρ0 c0² ∇·u, ∂u/∂t = -∇p / ρ0 on a square grid of spacing h (m): p at the nodes x_ij = o + (i, j) h,
u_x at the faces (x_i + h/2, y_j), u_y at (x_i, y_j + h/2) (Yee's staggering, second order in space), leapfrog in
time (u at half steps):

    u_x^{n+1/2}_ij = M^x_ij (u_x^{n-1/2}_ij - dt / (ρ0 h) (p^n_{i+1,j} - p^n_ij))
    p^{n+1}_ij     = M^p_ij (p^n_ij - dt ρ0 c0² / h (u_x^{n+1/2}_ij - u_x^{n+1/2}_{i-1,j}
                                                  + u_y^{n+1/2}_ij - u_y^{n+1/2}_{i,j-1}))

The room is the set of nodes inside the shape (M^p = 1 there, 0 outside: the staircase). A rigid wall holds
u·n = 0 on every face between a fluid node and an outside one (M^x = 1 only between two fluid nodes); a release
wall holds p = 0 at the outside nodes (M^x = 1 on a face beside a fluid node). Stable for c0 dt / h ≤ 1/√2.
Probes: p bilinear in the nodes, every step (the samples at t = n dt, n = 0 .. n_steps).

Two implementations of the same update: :func:`run_numpy` (NumPy, the reference) and :func:`run_devito` (the
Devito code, staggered TimeFunctions with space order 2: p.dx at the faces is the two-point difference above).
This file imports NumPy only (Devito inside :func:`run_devito`), so that another Python with Devito installed runs
it as a script on a JSON spec, without this package (benchmarks/disc_fd.py):

    python warp_acoustics/analysis/staircase_fd.py SPEC.json OUT.npz

The spec (SI units): ``shape`` ({"disc": R} centred at the origin, or {"box": [x0, x1, y0, y1]}), ``wall``
("rigid" | "release"), ``h``, ``c0``, ``rho0``, ``courant`` (c0 dt / h), ``t_end``, ``pulse``
({"centre": [x, y], "sigma": s, "amplitude": a}: p(0) = a exp(-|x - centre|² / 2 s²) on the fluid nodes, u = 0)
or ``p0`` (a list, the nodes' initial p, shape (n, n)), ``probes`` ((P, 2) positions), ``backend``
("numpy" | "devito"). OUT.npz: ``t`` (T,) s, ``p`` (T, P) Pa, ``p_end`` (n, n), ``cpu_time_s`` and ``wall_time_s``
of the stepping (Devito's compilation excluded), ``n_fluid``, ``n_steps``, ``dt``.
"""

from __future__ import annotations

import json
import math
import sys
import time

import numpy as np

WALLS = ("rigid", "release")


def grid_of(shape: dict, h: float):
    """(origin o (m), n): the square grid of nodes o + (i, j) h, i, j < n, that holds ``shape`` with one outside
    node beyond it on every side."""
    if "disc" in shape:
        m = int(math.ceil(shape["disc"] / h)) + 1
        return -m * h, 2 * m + 1
    x0, x1, y0, y1 = shape["box"]
    size = max(x1 - x0, y1 - y0)
    return min(x0, y0) - 1.5 * h, int(math.ceil(size / h)) + 3


def fluid_mask(shape: dict, origin: float, n: int, h: float) -> np.ndarray:
    """(n, n) bool: the nodes inside ``shape`` (the staircase)."""
    x = origin + h * np.arange(n)
    gx, gy = np.meshgrid(x, x, indexing="ij")
    if "disc" in shape:
        return gx**2 + gy**2 < shape["disc"] ** 2
    x0, x1, y0, y1 = shape["box"]
    return (gx > x0) & (gx < x1) & (gy > y0) & (gy < y1)


def face_masks(fluid: np.ndarray, wall: str):
    """(M^x, M^y) (n, n) float: 1 on the faces whose velocity is updated (module doc), the last row / column 0."""
    if wall not in WALLS:
        raise ValueError(f"wall: {wall!r}, expected one of {WALLS}")
    join = np.logical_and if wall == "rigid" else np.logical_or
    mx = np.zeros(fluid.shape)
    my = np.zeros(fluid.shape)
    mx[:-1, :] = join(fluid[:-1, :], fluid[1:, :])
    my[:, :-1] = join(fluid[:, :-1], fluid[:, 1:])
    return mx, my


def bilinear(origin: float, n: int, h: float, probes: np.ndarray):
    """(index (P, 4) into the flattened (n, n) nodes, weights (P, 4)): p at ``probes`` bilinear in the nodes."""
    s = (np.asarray(probes, dtype=float) - origin) / h
    i0 = np.floor(s).astype(int)
    f = s - i0
    if (i0 < 0).any() or (i0 + 1 >= n).any():
        raise ValueError("probes: a probe lies outside the grid")
    idx, wts = [], []
    for di, dj in ((0, 0), (1, 0), (0, 1), (1, 1)):
        idx.append((i0[:, 0] + di) * n + i0[:, 1] + dj)
        wts.append((f[:, 0] if di else 1 - f[:, 0]) * (f[:, 1] if dj else 1 - f[:, 1]))
    return np.stack(idx, 1), np.stack(wts, 1)


def setup(spec: dict) -> dict:
    """The grid, masks, initial field, time step and probe weights of ``spec`` (module doc)."""
    h, c0 = float(spec["h"]), float(spec["c0"])
    courant = float(spec.get("courant", 0.6))
    if not 0.0 < courant <= 1.0 / math.sqrt(2.0):
        raise ValueError(f"courant: {courant}, expected in (0, 1/sqrt(2)] (the scheme's stability limit)")
    origin, n = grid_of(spec["shape"], h)
    fluid = fluid_mask(spec["shape"], origin, n, h)
    mx, my = face_masks(fluid, spec["wall"])
    x = origin + h * np.arange(n)
    gx, gy = np.meshgrid(x, x, indexing="ij")
    if "p0" in spec:
        p0 = np.asarray(spec["p0"], dtype=float).reshape(n, n)
    else:
        pl = spec["pulse"]
        p0 = pl["amplitude"] * np.exp(-((gx - pl["centre"][0]) ** 2 + (gy - pl["centre"][1]) ** 2)
                                      / (2 * pl["sigma"] ** 2))
    p0 = p0 * fluid
    n_steps = int(math.ceil(float(spec["t_end"]) * c0 / (courant * h)))
    dt = float(spec["t_end"]) / n_steps
    idx, wts = bilinear(origin, n, h, np.asarray(spec["probes"], dtype=float).reshape(-1, 2))
    return dict(h=h, c0=c0, rho0=float(spec["rho0"]), origin=origin, n=n, fluid=fluid, mx=mx, my=my, p0=p0,
                dt=dt, n_steps=n_steps, idx=idx, wts=wts, probes=np.asarray(spec["probes"], float).reshape(-1, 2))


def run_numpy(spec: dict) -> dict:
    """The scheme in NumPy: {t, p (T, P), p_end, cpu_time_s, wall_time_s, n_fluid, n_steps, dt} (module doc)."""
    s = setup(spec)
    n, dt, h = s["n"], s["dt"], s["h"]
    a, b = dt / (s["rho0"] * h), dt * s["rho0"] * s["c0"] ** 2 / h
    mx, my, mc = s["mx"], s["my"], s["fluid"].astype(float)
    p = s["p0"].copy()
    ux, uy = np.zeros((n, n)), np.zeros((n, n))
    div = np.zeros((n, n))
    rec = np.empty((s["n_steps"] + 1, s["idx"].shape[0]))
    t0, c0 = time.perf_counter(), time.process_time()
    for k in range(s["n_steps"]):
        rec[k] = (p.ravel()[s["idx"]] * s["wts"]).sum(1)
        ux[:-1, :] -= a * (p[1:, :] - p[:-1, :])
        ux *= mx
        uy[:, :-1] -= a * (p[:, 1:] - p[:, :-1])
        uy *= my
        div[:] = ux + uy
        div[1:, :] -= ux[:-1, :]
        div[:, 1:] -= uy[:, :-1]
        p -= b * div
        p *= mc
    rec[-1] = (p.ravel()[s["idx"]] * s["wts"]).sum(1)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return dict(t=dt * np.arange(s["n_steps"] + 1), p=rec, p_end=p, cpu_time_s=cpu, wall_time_s=wall,
                n_fluid=int(s["fluid"].sum()), n_steps=s["n_steps"], dt=dt, backend="numpy")


def run_devito(spec: dict) -> dict:
    """The scheme in Devito (one thread unless the environment says otherwise): as :func:`run_numpy`."""
    from devito import NODE, Eq, Function, Grid, Operator, SparseTimeFunction, TimeFunction, configuration

    configuration["log-level"] = "ERROR"
    s = setup(spec)
    n, dt, h = s["n"], s["dt"], s["h"]
    ext = (n - 1) * h
    grid = Grid(shape=(n, n), extent=(ext, ext), origin=(s["origin"], s["origin"]), dtype=np.float64)
    x, y = grid.dimensions
    p = TimeFunction(name="p", grid=grid, staggered=NODE, space_order=2, time_order=1)
    ux = TimeFunction(name="ux", grid=grid, staggered=x, space_order=2, time_order=1)
    uy = TimeFunction(name="uy", grid=grid, staggered=y, space_order=2, time_order=1)
    mc = Function(name="mc", grid=grid, staggered=NODE)
    mx = Function(name="mx", grid=grid, staggered=x)
    my = Function(name="my", grid=grid, staggered=y)
    mc.data[:] = s["fluid"]
    mx.data[:] = s["mx"]
    my.data[:] = s["my"]
    n_rec = s["n_steps"] + 1
    rec = SparseTimeFunction(name="rec", grid=grid, npoint=s["probes"].shape[0], nt=n_rec,
                             coordinates=s["probes"])
    rho0, c0 = s["rho0"], s["c0"]
    eqs = [Eq(ux.forward, mx * (ux - dt / rho0 * p.dx)),
           Eq(uy.forward, my * (uy - dt / rho0 * p.dy)),
           Eq(p.forward, mc * (p - dt * rho0 * c0**2 * (ux.forward.dx + uy.forward.dy)))]
    op = Operator(eqs + rec.interpolate(expr=p))

    def start():
        for f in (p, ux, uy):
            f.data[:] = 0.0
        p.data[0, :] = s["p0"]

    start()
    op.apply(time_m=0, time_M=0, dt=dt)  # compiles
    start()
    t0, cpu0 = time.perf_counter(), time.process_time()
    op.apply(time_m=0, time_M=s["n_steps"] - 1, dt=dt)
    wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
    p_end = np.array(p.data[s["n_steps"] % 2])
    out = np.array(rec.data)
    # the last sample: p at t_end (the operator recorded time levels 0 .. n_steps - 1)
    out[-1] = (p_end.ravel()[s["idx"]] * s["wts"]).sum(1)
    return dict(t=dt * np.arange(n_rec), p=out, p_end=p_end, cpu_time_s=cpu, wall_time_s=wall,
                n_fluid=int(s["fluid"].sum()), n_steps=s["n_steps"], dt=dt, backend="devito")


def run(spec: dict) -> dict:
    """:func:`run_devito` or :func:`run_numpy` as ``spec["backend"]`` says."""
    backend = spec.get("backend", "numpy")
    if backend not in ("numpy", "devito"):
        raise ValueError(f"backend: {backend!r}, expected 'numpy' or 'devito'")
    return run_devito(spec) if backend == "devito" else run_numpy(spec)


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2:
        print("usage: staircase_fd.py SPEC.json OUT.npz", file=sys.stderr)
        return 2
    with open(argv[0]) as f:
        spec = json.load(f)
    out = run(spec)
    np.savez(argv[1], **{k: np.asarray(v) for k, v in out.items()})
    return 0


if __name__ == "__main__":
    sys.exit(main())
