"""Order 4 with a shaped domain's interpolated-ghost wall: its CFL limit found by bisection, and the disc's modes.

    python -m benchmarks.high_order_walls [--out results/high_order_walls] [--ppw 20 40] [--walls rigid release]
        [--ghost-order 2]

The disc room (scenarios.disc_room: R = 1 m, c0 = 340 m/s, the ten lowest modes) at order 4 with quadratic ghosts
(``--ghost-order``, default 2) and Antuono's density diffusion δ = 0.1, as disc_room's order 2 runs: without
diffusion the interpolated ghosts let grid-scale modes grow at every CFL, at order 2 as at order 4. Order 4's
leapfrog limit (physics/high_order.max_stable_cfl) is that of the periodic lattice without diffusion; with the
ghost wall and diffusion no symbol applies, so the limit is found: per wall and ppw, the largest CFL (bisection
between 0.2, tried first, and 1.4, taken as unstable, to 0.02) at which a run of ``--t-probe`` s passes the energy
guard (energy within 4 times the initial), then one whole run (1 s) at ``--margin`` of it measures the worst
relative error of the ten modes. The runs take ``allow_unstable`` (order 4 with diffusion has no derived limit).

Writes high_order_walls.json in ``--out`` (after every row): per wall and ppw the bisection's tries (cfl, stable),
the limit found, the CFL of the whole run, its worst mode error and its status.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from scenarios import disc_room
from warp_acoustics.errors import SimulationDiverged

LO, HI, TOL = 0.2, 1.4, 0.02


def _run(wall: str, ppw: float, cfl: float, t_end: float, ghost_order: int = 2):
    """disc_room at order 4, ghosts of ``ghost_order``, δ = 0.1; (status, worst mode error or None)."""
    try:
        r = disc_room.run(order=4, ghost_order=ghost_order, diffusion=0.1, allow_unstable=True, cfl=cfl, ppw=ppw, wall=wall,
                          t_end=t_end, progress=False)
    except SimulationDiverged:
        return "diverged", None
    return "ok", float(r.metrics["worst_mode_error_rel"])


def limit(wall: str, ppw: float, t_probe: float, ghost_order: int = 2) -> tuple:
    """(largest stable CFL found, [(cfl, stable)]): bisection on [LO, HI] with runs of ``t_probe`` s."""
    tries = []
    if _run(wall, ppw, LO, t_probe, ghost_order)[0] != "ok":
        return 0.0, [(LO, False)]
    lo, hi = LO, HI
    tries.append((LO, True))
    while hi - lo > TOL:
        mid = 0.5 * (lo + hi)
        ok = _run(wall, ppw, mid, t_probe, ghost_order)[0] == "ok"
        tries.append((round(mid, 4), ok))
        lo, hi = (mid, hi) if ok else (lo, mid)
    return lo, tries


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/high_order_walls")
    ap.add_argument("--ppw", type=float, nargs="+", default=[20.0, 40.0])
    ap.add_argument("--walls", nargs="+", default=["rigid", "release"], choices=("rigid", "release"))
    ap.add_argument("--t-probe", type=float, default=0.3, help="length of each bisection run, s (default 0.3)")
    ap.add_argument("--margin", type=float, default=0.9, help="the whole run's CFL over the limit (default 0.9)")
    ap.add_argument("--ghost-order", type=int, default=2, choices=(1, 2), help="the ghosts' MLS order (default 2)")
    args = ap.parse_args(argv)
    rows = []
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for wall in args.walls:
        for ppw in args.ppw:
            found, tries = limit(wall, ppw, args.t_probe, args.ghost_order)
            cfl = round(args.margin * found, 3)
            status, worst = _run(wall, ppw, cfl, 1.0, args.ghost_order) if found > 0.0 else ("no stable cfl", None)
            row = dict(wall=wall, ppw=ppw, ghost_order=args.ghost_order, tries=tries, cfl_limit_found=found, cfl=cfl, status=status,
                       worst_mode_error_rel=worst)
            rows.append(row)
            print(json.dumps(row), flush=True)
            # after every row: a long study stopped part-way keeps what it found
            (out / "high_order_walls.json").write_text(json.dumps(dict(rows=rows, t_probe=args.t_probe,
                                                                       margin=args.margin), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
