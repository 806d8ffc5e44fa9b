"""Plane rigid walls off the half-spacing position, measured (benchmarks/wall_offset.py, docs/boundaries.md).

A Gaussian pulse A exp(-((x - c0 t - x_c)/w)²) runs right along a tube of particles x_j = j dx (x <= L) into a
rigid wall at X = L + (1/2 + f) dx. Two walls at the same X: ``fixed``, the mirror wall of model/boundaries.Wall
(mirror particles at 2X - x_j, the state copied from their partners), and ``still``, a model/wall_paths.MovingWall
at rest (covered lattice particles holding the fluid's state continued across the wall, solver/moving_walls.py).
Off the half-spacing (|f| > boundary_kernels.MIRROR_GAP_TOL, and not on a particle) the solver refuses a fixed
mirror wall, whose mirror particles leave the lattice; :func:`case` lifts that refusal for its own run, to
measure what it prevents. Exact (image principle): p = g(x, t) + g(2X - x, t). Measured, relative to A:
``mid_rms``/``mid_max`` at t_mid (the pulse's centre on the wall) over the 4 w in front of it; ``end_rms`` at
t_end (the reflected pulse's centre 5 w in front of the wall) over 10 w in front of it; ``reflection``:
Σ p s / Σ s² at t_end (s the exact reflected pulse; exact 1).
"""

from dataclasses import replace

import numpy as np

from warp_acoustics.model.boundaries import Wall
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.model.wall_paths import LineMotion, MovingWall
from warp_acoustics.solver import boundary_kernels
from warp_acoustics.solver.simulation import Simulation

C0, RHO0, A = 340.0, 1.0, 1.0
KINDS = ("fixed", "still")
#: the methods: the solver's defaults, and the moving walls' scenes' (scenarios/piston.py)
METHODS = {"default": {}, "piston": dict(h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.0)}


def case(kind: str, f: float, dx: float, width: float, method: str) -> dict:
    """One wall at offset ``f`` (module doc): the errors at t_mid and t_end."""
    length = 20.0 * width
    X = length + (0.5 + f) * dx
    xc = X - 10.0 * width  # the pulse starts 10 w in front of the wall
    config = SolverConfig(dx=dx, progress=False, **METHODS[method])
    # the moving wall's covered particles (its ghosts, one support and more behind it) are lattice particles
    beyond = -1e-9 * dx if kind == "fixed" else (3.0 * config.h_ratio + 4.0) * dx
    parts = box_lattice(Box((-8.0 * width,), (X + beyond,), (False,)), dx)
    wall = Wall("rigid", X, "high") if kind == "fixed" else MovingWall(X, "high", LineMotion(0.0))

    def exact(x, t):
        def g(y):
            return A * np.exp(-(((y - C0 * t - xc) / width) ** 2))
        return g(x) + g(2.0 * X - x), g(2.0 * X - x)

    out = {}
    for label, t in (("mid", 10.0 * width / C0), ("end", 15.0 * width / C0)):
        tol = boundary_kernels.MIRROR_GAP_TOL
        boundary_kernels.MIRROR_GAP_TOL = float("inf")  # what the refusal prevents, measured
        try:
            sim = Simulation(parts, Medium(C0, RHO0), config, walls=[wall])
        finally:
            boundary_kernels.MIRROR_GAP_TOL = tol
        x = sim.particles.x[:, 0]
        p0 = A * np.exp(-(((x - xc) / width) ** 2)) * (x < X)
        snap = sim.run(t, initial=(p0 / C0**2, (p0 / (RHO0 * C0))[:, None]))
        fluid = x < X
        x, snap = x[fluid], replace(snap, p=snap.p[fluid])
        pe, refl = exact(x, snap.t)
        if label == "mid":
            sel = x >= X - 4.0 * width
            err = (snap.p - pe)[sel]
            out.update(mid_rms=float(np.sqrt(np.mean(err**2)) / A), mid_max=float(np.max(np.abs(err)) / A))
        else:
            sel = x >= X - 10.0 * width
            err = (snap.p - pe)[sel]
            p, s = snap.p[sel], refl[sel]
            out.update(end_rms=float(np.sqrt(np.mean(err**2)) / A), reflection=float(np.sum(p * s) / np.sum(s * s)))
    return dict(kind=kind, offset=f, wall=X, **out)
