"""2D ducts with plane-wave source zones and SPH probes, in one process or on MPI ranks (tests/test_distributed_nd.py).

    python tests/duct_cases.py NAME --out DIR [--resume FILE] [--quiet] [--no-figures]

runs case NAME of :data:`CASES` with solver.Simulation, or with ranks.DistributedSimulation
under ``mpiexec`` (more than one rank), and writes (rank 0) DIR/result.npz (the final δρ, p and
u), DIR/probes.npz (the probe record: t, p, u, x, requested, moved) and DIR/checkpoint.npz (the
whole set's checkpoint at the first check :data:`CHECKPOINT_AT` steps in or later: step 12);
``--resume FILE`` continues from such a checkpoint (written on any number of ranks). ``--quiet``
and ``--no-figures`` are accepted and ignored (the test driver passes them to every case).

Both ducts run along the open axis x with a driven zone (left_zone) at the low end and a
transparent one (zone_kernels.TransparentZone of a right_zone) at the high end, a wave of each
entering, and SPH-interpolated probes: near the slabs' cuts on 2 and 3 ranks, across the periodic
wrap, inside each zone, next to a wall (its support holding the wall's ghosts).

* ``zones_lattice``: periodic across (y, the longest axis), no walls: the lattice structure,
  cut in whole lattice planes along y (every rank holds a part of both zones, and zone
  particles in its halo); correction none, the paper's rates.
* ``zones_rows``: rigid walls at both sides across: the CSR structure, cut in rows along x
  (the driven zone in one rank's halo on 2 ranks, the transparent one split between two ranks
  on 3); the gradient correction with linear rates.
* ``zones_guard``: ``zones_rows`` above the leapfrog limit: the energy guard, whose bound holds
  the zones' supply once, stops it (exit status 3, result.npz the last state that passed).

DIR/metrics.json records ``ranks``, ``status`` (ok, diverged), ``step`` and, on ranks, the
``decomposition``.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

C0, RHO0 = 340.0, 1.0
DX = 0.1
T_END = 0.008  # s: 21 steps at CFL 1
CHECK = 5  # steps between checks
CHECKPOINT_AT = 10  # checkpoint_every
OMEGA = 2 * math.pi * C0 / 0.8  # rad/s: a wavelength of 0.8 m
CASES = {
    "zones_lattice": dict(
        lo=(-0.6, 0.0), hi=(1.2, 2.0), periodic=(False, True), walls=(), method=dict(correction="none"),
        left=(-0.65, 0.0), right=(0.55, 1.25),
        # the 2-rank cut between y = 0.9 and 1.0, the 3-rank ones between 0.5/0.6 and 1.2/1.3; the wrap at y = 0
        probes=[(0.3, 0.95), (0.05, 0.55), (0.45, 0.01), (-0.3, 1.25), (0.9, 1.96), (1.15, 0.5)]),
    "zones_rows": dict(
        lo=(-0.9, 0.0), hi=(1.2, 0.5), periodic=(False, False),
        walls=(("rigid", -0.05, "low"), ("rigid", 0.55, "high")),
        method=dict(correction="kgc", formulation="linear"),
        left=(-0.95, 0.15), right=(0.45, 1.25),
        # the 2-rank cut between x = 0.1 and 0.2, the 3-rank ones near -0.2 and 0.5; one next to the low wall
        probes=[(0.3, 0.02), (0.15, 0.25), (-0.25, 0.45), (-0.5, 0.2), (0.75, 0.3), (0.52, 0.5)]),
}
# above the leapfrog limit, checked every 2 steps: the energy grows past 8 x (the initial energy and the zones'
# bound) at step 10 (11 x), where twice the zones' bound would hold it until step 12 (6 x at step 10)
CASES["zones_guard"] = dict(CASES["zones_rows"], t_end=0.04, check=2,
                            method=dict(CASES["zones_rows"]["method"], cfl=2.2, allow_unstable=True,
                                        energy_growth_limit=8.0))


def build(name: str):
    """The case's simulation: Simulation in one process, DistributedSimulation on several MPI ranks."""
    from warp_acoustics.parallel import distributed
    from warp_acoustics.model.boundaries import Wall
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.model.config import Medium, SolverConfig
    from warp_acoustics.model.sources import left_zone, right_zone
    from warp_acoustics.solver.zone_kernels import TransparentZone

    c = CASES[name]
    particles = box_lattice(Box(c["lo"], c["hi"], c["periodic"]), DX)
    config = SolverConfig(**{**dict(dx=DX, h_ratio=1.3, cfl=1.0, check_interval=c.get("check", CHECK),
                                    progress=False), **c["method"]})
    zones = [left_zone(c["left"][0], c["left"][1], 1.0, OMEGA),
             TransparentZone(right_zone(c["right"][0], c["right"][1], 0.5, 1.5 * OMEGA))]
    kw = dict(zones=zones, walls=[Wall(kind, at, side, 1) for kind, at, side in c["walls"]],
              probes=np.array(c["probes"]), probe_interval=2, probe_method="sph")
    if distributed.world_size() > 1:
        from warp_acoustics.parallel.ranks import DistributedSimulation

        return DistributedSimulation(particles, Medium(C0, RHO0), config, **kw)
    from warp_acoustics.solver.simulation import Simulation

    return Simulation(particles, Medium(C0, RHO0), config, **kw)


def run(name: str, out: Path, resume=None) -> int:
    """Run case ``name`` to its end and write its files into ``out`` (rank 0); 0, or 3 where it diverged."""
    import json

    from warp_acoustics.parallel import distributed
    from warp_acoustics.errors import SimulationDiverged

    sim = build(name)
    kept = []
    state = None if resume is None else dict(np.load(resume))
    status = "ok"
    try:
        snap = sim.run(CASES[name].get("t_end", T_END), resume=state, checkpoint_every=CHECKPOINT_AT,
                       handle_signals=False, on_checkpoint=lambda s: kept.append(s) if not kept else None)
        rec = sim.probe_record()
    except SimulationDiverged as e:
        status, snap, rec = "diverged", e.partial, sim.probe_record(e.partial.step)
        if distributed.rank() == 0:
            print(f"diverged at step {e.step}: {e.reason}", file=sys.stderr, flush=True)
    if distributed.rank() == 0:
        out.mkdir(parents=True, exist_ok=True)
        np.savez(out / "result.npz", drho=snap.drho, p=snap.p, u=snap.u, t=np.float64(snap.t))
        np.savez(out / "probes.npz", **{k: np.asarray(v) for k, v in rec.items() if k != "method"})
        if kept:
            np.savez(out / "checkpoint.npz", **kept[0])
        metrics = dict(ranks=distributed.world_size(), status=status, step=int(snap.step))
        if distributed.world_size() > 1:
            metrics["decomposition"] = sim.mode
        (out / "metrics.json").write_text(json.dumps(metrics))
    return 0 if status == "ok" else 3


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("name", choices=sorted(CASES))
    ap.add_argument("--out", required=True)
    ap.add_argument("--resume", default=None)
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--no-figures", action="store_true")
    args = ap.parse_args(argv)
    return run(args.name, Path(args.out), args.resume)


if __name__ == "__main__":
    sys.exit(main())
