"""The cells of the composition table (tests/test_composition.py): how to build each feature; a covering array.

A cell is one value of each feature of :data:`FACTORS` in one dimension d: a tiny
scene (a few hundred particles, :data:`STEPS` steps) with the fluid along an open
axis 0 from 0 to ``LENGTH[d]`` m (the other axes periodic: a duct), the source at
its low end (a point source inside, fixed or moving towards x = 0; a plane-wave zone x < 0; or the piston, a
moving rigid wall half a spacing below x = 0 with ``PISTON_BACK[d]`` m of particles behind it), the boundary at
its high end (a wall, rigid, release or impedance, half a spacing past the last particle, a layer of the last
``THICKNESS[d]`` m, or none: the particles end), a second medium (faster, denser) beyond the middle, the option,
the order (at order 4 a rigid wall closes a point source's open low end: order 4 takes no open face), the
output, the rank count and the checkpoint.

How each feature value is built on each solver is the table :data:`HOW` (one
function per value and solver, which fills in a :class:`Plan`; None where the
solver has no such feature, with the reason in :data:`ABSENT`). A feature that
lands later changes only that table (and the test's list of known refusals).
Which solvers a dimension may use, in order, is :data:`SOLVERS`: the one solver
(solver.Simulation, DistributedSimulation on ranks) in every d, whose structure
``auto`` chooses (the table records the one that ran); the first that has every
feature of the cell and accepts it runs the cell.

:func:`pairwise` builds a covering array greedily and deterministically: rows that
together hold every allowed pair of feature values. :func:`run_cell` runs one
cell in this process, or as one rank of an MPI run (``comm``); the test's MPI driver
imports this module.
"""

from __future__ import annotations

import copy
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

import numpy as np

FACTORS = {
    "source": ("point source", "driven zone", "transparent zone", "moving point source", "piston"),
    "boundary": ("rigid wall", "release wall", "impedance wall", "damping layer", "PML", "open end"),
    "media": ("one medium", "several media"),
    "option": ("KGC", "linear", "diffusion"),
    "order": ("2", "4"),  # strings: the ranks' 2 is another value
    "output": ("probes", "field files", "animation"),
    "ranks": (1, 2),
    "checkpoint": ("none", "checkpoint/resume"),
}
DIMS = (1, 2, 3)
SHORT = {"point source": "point", "driven zone": "driven", "transparent zone": "transp.",
         "moving point source": "moving", "piston": "piston", "rigid wall": "rigid", "release wall": "release",
         "impedance wall": "imped.", "damping layer": "damping", "PML": "PML", "open end": "open",
         "one medium": "1 med.", "several media": "2 med.", "KGC": "KGC", "linear": "linear", "diffusion": "diffus.",
         "2": "order 2", "4": "order 4", "probes": "probes", "field files": "fields", "animation": "anim.",
         1: "1 rank", 2: "2 ranks", "none": "no ckpt", "checkpoint/resume": "ckpt"}

DX = 0.05  # m
LENGTH = {1: 3.0, 2: 2.0, 3: 1.2}  # m, the fluid along axis 0
WIDTH = {2: 0.4, 3: 0.3}  # m, the periodic cross-section (more than two kernel supports)
THICKNESS = {1: 0.5, 2: 0.5, 3: 0.3}  # m, a layer's
SOURCE_AT = {1: 0.8, 2: 0.6, 3: 0.35}  # m, a point source's (and a probe's) place on axis 0
H_RATIO = {1: 2.0, 2: 1.3, 3: 1.3}  # the 1D and the 2D/3D defaults
ZONE_WIDTH = 0.85  # m: one wavelength at FREQUENCY
FREQUENCY = 400.0  # Hz
STEPS = 40
CHECK = 10  # steps between checks (field files, animation frames and checkpoints fall there)
C0, RHO0 = 340.0, 1.0
SECOND = (510.0, 1.5)  # c0 m/s, rho0 kg/m^3 of the second medium
SOURCE_VELOCITY = -17.0  # m/s along axis 0 (Mach 0.05): a moving point source heads for the low end
IMPEDANCE = 2.0  # units of rho0 c0 (R = 1/3 at normal incidence)
PISTON_BACK = {1: 0.35, 2: 0.3, 3: 0.3}  # m of particles behind the piston (its ghosts: a support and a spacing)
PISTON = (34.0, 2.5e-3)  # peak velocity m/s (Mach 0.1), duration s: it moves 42.5 mm (covers one particle), stops


@dataclass
class Plan:
    """What a cell asks of a solver, filled in by the :data:`HOW` functions."""

    dim: int
    config: dict = field(default_factory=dict)
    sources: list = field(default_factory=list)
    zones: list = field(default_factory=list)
    transparent: bool = False
    walls: list = field(default_factory=list)
    layers: list = field(default_factory=list)
    absorber: Optional[str] = None
    regions: list = field(default_factory=list)
    probes: Optional[np.ndarray] = None
    output: Optional[str] = None
    piston: bool = False  # the low end is a moving wall (in walls), with PISTON_BACK of particles behind it
    closed_low: bool = False  # order 4: a rigid wall closes an open low end (order 4 takes no open face)
    source_h_ratio: Optional[float] = None  # the point sources' smoothing length over dx (None: the solver's)

    @property
    def x_lo(self) -> float:
        return -ZONE_WIDTH if self.zones else -PISTON_BACK[self.dim] if self.piston else 0.0


def _centre(d, at):
    return np.array([at] + [0.0] * (d - 1))


# -- how to build each feature value -------------------------------------------------------------


def _point_source(p: Plan):
    from warp_acoustics.model.point_sources import PointSource

    p.sources.append(PointSource(tuple(_centre(p.dim, SOURCE_AT[p.dim])), 1e-3, "ricker", FREQUENCY,
                                 delay=1.2 / FREQUENCY))


def _moving_point_source(p: Plan):
    from warp_acoustics.model.point_sources import PointSource
    from warp_acoustics.model.source_paths import LinePath

    p.sources.append(PointSource(tuple(_centre(p.dim, SOURCE_AT[p.dim])), 1e-3, "ricker", FREQUENCY,
                                 delay=1.2 / FREQUENCY, path=LinePath(_centre(p.dim, SOURCE_VELOCITY))))
    # spread over the kernel's h, not the solver's default 3 dx: a moving source needs a periodic axis longer than
    # two of its supports, and the duct's cross-section holds two kernel supports
    p.source_h_ratio = H_RATIO[p.dim]


def _piston(p: Plan):
    from warp_acoustics.model.wall_paths import MovingWall, PulseMotion

    # half a spacing below the particle at x = 0, PISTON_BACK of particles behind it (its covered band)
    p.walls.append(MovingWall(-0.5 * DX, "low", PulseMotion(*PISTON)))
    p.piston = True


def _zone(p: Plan):
    from warp_acoustics import left_zone

    # from half a spacing below the first particle: every particle below x = 0 is driven
    p.zones.append(left_zone(-ZONE_WIDTH - 0.5 * DX, 0.0, 1.0, 2 * math.pi * FREQUENCY))


def _transparent_zone(p: Plan):
    _zone(p)
    p.transparent = True


def _wall(kind):
    def build(p: Plan):
        from warp_acoustics.model.boundaries import Wall

        p.walls.append(Wall(kind, LENGTH[p.dim] + 0.5 * DX, "high", 0))

    return build


def _impedance_wall(p: Plan):
    from warp_acoustics.model.boundaries import impedance_wall

    p.walls.append(impedance_wall(LENGTH[p.dim] + 0.5 * DX, "high", 0, impedance=IMPEDANCE))


def _order4(p: Plan):
    p.config["order"] = 4
    p.closed_low = True


def _layer(absorber):
    def build(p: Plan):
        from warp_acoustics.model.boundaries import Layer

        p.layers.append(Layer(LENGTH[p.dim] - THICKNESS[p.dim], THICKNESS[p.dim], "high", axis=0))
        p.absorber = absorber

    return build


def _one_medium(p: Plan):
    pass


def _several_media(p: Plan):
    from warp_acoustics import Medium

    half = 0.5 * LENGTH[p.dim]
    p.regions.append((Medium(*SECOND), lambda x: np.asarray(x).reshape(len(x), -1)[:, 0] > half))


def _config(**kw):
    def build(p: Plan):
        p.config.update(kw)

    return build


def _output(kind):
    def build(p: Plan):
        p.output = kind
        if kind == "probes":
            p.probes = _centre(p.dim, 0.5 * LENGTH[p.dim] - 0.2)[None, :]

    return build


def _nothing(p: Plan):
    pass


# HOW[(feature, value)][solver]: a function filling in the Plan, or None (the solver lacks it: ABSENT says why).
# A feature that lands fills in its None (and deletes its ABSENT line). The zones: plan.zones holds the
# SourceZones and plan.transparent says they relax (each wrapped in zone_kernels.TransparentZone by build); the
# box then starts at x_lo < 0.
HOW = {
    ("source", "point source"): {"nd": _point_source},
    ("source", "driven zone"): {"nd": _zone},
    ("source", "transparent zone"): {"nd": _transparent_zone},
    ("source", "moving point source"): {"nd": _moving_point_source},
    ("source", "piston"): {"nd": _piston},  # a moving wall closing the low end: the wall's motion is the source
    ("boundary", "rigid wall"): {"nd": _wall("rigid")},
    ("boundary", "release wall"): {"nd": _wall("release")},
    ("boundary", "impedance wall"): {"nd": _impedance_wall},
    ("boundary", "damping layer"): {"nd": _layer("damping")},
    ("boundary", "PML"): {"nd": _layer("pml")},
    ("boundary", "open end"): {"nd": _nothing},  # the particles just end
    ("media", "one medium"): {"nd": _one_medium},
    ("media", "several media"): {"nd": _several_media},
    ("option", "KGC"): {"nd": _config(correction="kgc")},
    ("option", "linear"): {"nd": _config(formulation="linear")},
    ("option", "diffusion"): {"nd": _config(diffusion=0.1)},
    ("order", "2"): {"nd": _nothing},
    ("order", "4"): {"nd": _order4},  # and a rigid wall closes the low end where nothing else does
    ("output", "probes"): {"nd": _output("probes")},
    ("output", "field files"): {"nd": _output("field files")},
    ("output", "animation"): {"nd": _output("animation")},
    ("ranks", 1): {"nd": _nothing},
    ("ranks", 2): {"nd": _nothing},  # run_cell with an MPI communicator
    ("checkpoint", "none"): {"nd": _nothing},
    ("checkpoint", "checkpoint/resume"): {"nd": _nothing},  # run_cell checkpoints and resumes
}
SOLVER_NAMES = {"nd": "solver.Simulation"}
ABSENT: dict = {}  # why a None in HOW: (solver, value) -> reason; none today
SOLVERS = {1: ("nd",), 2: ("nd",), 3: ("nd",)}  # which solvers a dimension may use, in order


# -- a pairwise covering array --------------------------------------------------------------------


def pairs_of(row: dict, names) -> set:
    """The pairs ((feature, value), (feature, value)) of ``row`` over the features ``names`` (in their order)."""
    return {((a, row[a]), (b, row[b])) for a, b in itertools.combinations(names, 2)}


def pairwise(factors: dict, allowed: Callable[[dict], bool]) -> tuple:
    """(rows, unreachable): a covering array of ``factors`` ({feature: values}) and the pairs it cannot hold.

    Every pair of values of two features that ``allowed`` accepts (``allowed(partial row) -> bool``,
    monotone: a row that contains a refused part is refused) lies in some row. Greedy and
    deterministic: a row starts from the first pair not yet held (features and values in their
    given order), then each other feature takes the allowed value that holds most new pairs
    (the first such value on ties).
    """
    names = list(factors)
    order = {(a, v): (i, j) for i, a in enumerate(names) for j, v in enumerate(factors[a])}
    todo = {((a, va), (b, vb)) for a, b in itertools.combinations(names, 2) for va in factors[a]
            for vb in factors[b] if allowed({a: va, b: vb})}
    rows, unreachable = [], set()
    while todo:
        first = min(todo, key=lambda pr: (order[pr[0]], order[pr[1]]))
        row = dict(first)
        ok = True
        for c in names:
            if c in row:
                continue
            best, gain = None, -1
            for v in factors[c]:
                trial = {**row, c: v}
                if not allowed(trial):
                    continue
                g = sum(1 for a in row if (tuple(sorted([(a, row[a]), (c, v)], key=order.get))) in todo)
                if g > gain:
                    best, gain = v, g
            if best is None:
                ok = False
                break
            row[c] = best
        if not ok:
            unreachable.add(first)
            todo.discard(first)
            continue
        rows.append({a: row[a] for a in names})
        todo -= pairs_of(row, names)
    return rows, unreachable


# -- one cell ---------------------------------------------------------------------------------------


def plan_of(cell: dict, solver: str) -> Optional[Plan]:
    """The :class:`Plan` of ``cell`` on ``solver``, or None when the solver lacks one of its features."""
    plan = Plan(cell["dim"])
    for feature in FACTORS:
        how = HOW[(feature, cell[feature])][solver]
        if how is None:
            return None
        how(plan)
    return plan


def absent_reasons(cell: dict) -> list:
    """Per solver the dimension may use, why it cannot run ``cell`` (the ABSENT lines), [] if it can."""
    out = []
    for solver in SOLVERS[cell["dim"]]:
        missing = [ABSENT[(solver, cell[f])] for f in FACTORS if HOW[(f, cell[f])][solver] is None]
        if missing:
            out.append("; ".join(dict.fromkeys(missing)))
    return out


def _config_of(plan: Plan, device="cpu"):
    from warp_acoustics import SolverConfig

    return SolverConfig(dx=DX, h_ratio=H_RATIO[plan.dim], cfl=1.0, device=device, check_interval=CHECK,
                        **plan.config)


def build(plan: Plan, solver: str, comm=None):
    """The simulation of ``plan`` on ``solver``: one process (``comm`` None) or this rank's share of an MPI run."""
    from warp_acoustics import Medium

    medium = Medium(C0, RHO0)
    cfg = _config_of(plan)
    from warp_acoustics.model.geometry import Box, box_lattice

    d = plan.dim
    lo = (plan.x_lo,) + tuple(-0.5 * WIDTH[d] for _ in range(d - 1))
    hi = (LENGTH[d],) + tuple(0.5 * WIDTH[d] for _ in range(d - 1))
    ps = box_lattice(Box(lo, hi, (False,) + (True,) * (d - 1)), DX)
    kw = {}
    for key in ("sources", "walls", "layers", "regions"):
        if getattr(plan, key):
            kw[key] = list(getattr(plan, key))
    if plan.closed_low and not plan.zones and not plan.piston:  # the point sources' open low end, closed
        from warp_acoustics.model.boundaries import Wall

        kw["walls"] = [Wall("rigid", plan.x_lo - 0.5 * DX, "low", 0)] + kw.get("walls", [])
    if plan.zones:  # the box starts at x_lo < 0: the zone's particles
        from warp_acoustics.solver.zone_kernels import TransparentZone

        kw["zones"] = [TransparentZone(z) for z in plan.zones] if plan.transparent else list(plan.zones)
    if plan.absorber is not None:
        kw["absorber"] = plan.absorber
    if plan.probes is not None:
        kw.update(probes=plan.probes, probe_interval=2)
    if plan.source_h_ratio is not None:
        kw["source_h_ratio"] = plan.source_h_ratio
    if comm is None:
        from warp_acoustics.solver.simulation import Simulation

        return Simulation(ps, medium, cfg, **kw)
    from warp_acoustics.parallel.ranks import DistributedSimulation

    return DistributedSimulation(ps, medium, cfg, comm=comm, **kw)


def t_end_of(sim) -> float:
    return STEPS * sim.config.cfl * sim.h / float(max(C0, SECOND[0]) if _multi(sim) else C0)


def _multi(sim) -> bool:
    c0 = getattr(sim, "c0_i", None)
    return c0 is not None and float(np.max(c0)) > C0


def _probe_p(sim):
    rec = sim.probe_record()
    return None if rec is None else np.asarray(rec["p"], dtype=np.float64)


def run_cell(cell: dict, solver: str, out: Path, comm=None, render: bool = False) -> dict:
    """Run ``cell`` on ``solver`` to the end; the result's arrays and facts (ConfigError: raised).

    Returns ``drho``, ``u``, ``p`` (final, float64), ``probe_p`` (or None), ``frames`` (the
    animation's pressures at the checks, or None), ``files`` (the field files and, with ``render``,
    the animation written), ``resumed`` (the final state of a fresh simulation resumed from the
    checkpoint at step CHECK, or None), ``n``, ``steps``. With ``comm``, rank 0 writes the files.
    """
    from warp_acoustics.io.output import Animator, FieldWriter

    plan = plan_of(cell, solver)
    rank0 = comm is None or comm.Get_rank() == 0
    out = Path(out)
    sim = build(plan, solver, comm)
    t_end = t_end_of(sim)
    writer = FieldWriter(out, "cell", CHECK, background=False) if plan.output == "field files" and rank0 else None
    anim = Animator("cell") if plan.output == "animation" else None
    states = []

    def on_check(done, n_steps):
        if anim is not None:
            anim.on_check(sim, done, n_steps)  # a snapshot: a gather on every rank
        if plan.output == "field files":
            snap = sim.snapshot(sim.dt)  # every rank (a gather); rank 0 writes
            if writer is not None:
                writer.write(snap, done, sim=sim)

    ck = cell["checkpoint"] == "checkpoint/resume"
    kw = dict(on_check=on_check, handle_signals=False)
    if ck:
        kw.update(checkpoint_every=CHECK, on_checkpoint=lambda s: states.append(copy.deepcopy(s)))
    snap = sim.run(t_end, **kw)
    files = []
    if writer is not None:
        writer.close()
        files = sorted(p.name for p in (out / "fields").iterdir())
    if anim is not None and render and rank0:
        files += [p.name for p in anim.save(out, fps=4)]
    res = dict(drho=np.asarray(snap.drho, dtype=np.float64).copy(), u=np.asarray(snap.u, dtype=np.float64).copy(),
               p=np.asarray(snap.p, dtype=np.float64).copy(), probe_p=_probe_p(sim),
               frames=None if anim is None else np.array([p for _, p in anim.frames]), files=files,
               n=int(len(snap.p)), steps=int(sim.n_steps), resumed=None, checkpoints=len(states),
               structure=str(sim.structure.kind))
    if ck:
        if not states:
            raise AssertionError("no checkpoint was handed over")
        again = build(plan, solver, comm)
        snap2 = again.run(t_end, resume=states[0], handle_signals=False)
        res["resumed"] = dict(drho=np.asarray(snap2.drho, dtype=np.float64).copy(),
                              u=np.asarray(snap2.u, dtype=np.float64).copy(), probe_p=_probe_p(again),
                              step=int(np.asarray(states[0]["step"])))
    return res


def attempt(cell: dict, out: Path, comm=None, render: bool = False) -> dict:
    """Run ``cell`` on the first solver of its dimension that has its features and accepts it.

    Returns ``status`` (``ran``, ``refused``: a ConfigError from every solver that has the
    features; ``absent``: no solver has them all), ``solver``, ``messages`` ([(solver, line)]) and,
    when it ran, ``result`` (:func:`run_cell`'s).
    """
    from warp_acoustics.errors import ConfigError

    messages = []
    tried = False
    for solver in SOLVERS[cell["dim"]]:
        if plan_of(cell, solver) is None:
            continue
        tried = True
        try:
            return dict(status="ran", solver=solver, messages=messages, result=run_cell(cell, solver, out, comm, render))
        except ConfigError as e:
            messages.append((solver, str(e).splitlines()[0]))
    if not tried:
        return dict(status="absent", solver=None, messages=[("-", r) for r in absent_reasons(cell)], result=None)
    return dict(status="refused", solver=None, messages=messages, result=None)


# -- records between processes: JSON and .npz, no pickle -------------------------------------------

def save_records(records: list, path: Path) -> None:
    """``attempt``'s records written as ``path``.json (everything but arrays) and ``path``.npz (the arrays)."""
    arrays = {}

    def plain(v, key):
        if isinstance(v, np.ndarray):
            arrays[key] = v
            return {"__array__": key}
        if isinstance(v, dict):
            return {k: plain(x, f"{key}/{k}") for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [plain(x, f"{key}/{i}") for i, x in enumerate(v)]
        if isinstance(v, np.generic):
            return v.item()
        return v

    doc = [plain(r, str(i)) for i, r in enumerate(records)]
    np.savez(path.with_suffix(".npz"), **arrays)
    path.with_suffix(".json").write_text(json.dumps(doc))


def load_records(path: Path) -> list:
    """What :func:`save_records` wrote."""
    with np.load(path.with_suffix(".npz")) as z:
        arrays = {k: z[k] for k in z.files}

    def back(v):
        if isinstance(v, dict):
            return arrays[v["__array__"]] if set(v) == {"__array__"} else {k: back(x) for k, x in v.items()}
        if isinstance(v, list):
            return [back(x) for x in v]
        return v

    return [back(r) for r in json.loads(path.with_suffix(".json").read_text())]
