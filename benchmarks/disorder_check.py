"""How the accurate configurations fare off the exact lattice: one-way scene, dx = 0.05 m, positions jittered.

Every configuration of the accuracy sweep runs on the scenes' uniform lattice.
This check jitters each particle by a uniform random fraction of dx in
[-jitter, jitter] (volumes follow; particles.lattice) and reports the errors, to
show which choices rely on the lattice. A diverged run is reported as such.

    python -m benchmarks.disorder_check
"""

from __future__ import annotations

import sys

from benchmarks import harness
from scenarios import one_way
from warp_acoustics import SimulationDiverged, SolverConfig, run_scene

NAME = "disorder_check"

CONFIGS = {
    "cubic h = dx, linear, CFL 1.96": dict(h_ratio=1.0, formulation="linear", cfl=1.96),
    "cubic 1.2 KGC, linear, CFL 1.895 (accurate)": dict(h_ratio=1.2, correction="kgc", formulation="linear",
                                                        cfl=1.895),
    "cubic 2.0, linear, CFL 1.89": dict(h_ratio=2.0, formulation="linear", cfl=1.89),
    "cubic 2.0, paper rates, CFL 1 (library default)": dict(h_ratio=2.0),
}


def main(argv=None) -> int:
    harness.parser(NAME, __doc__).parse_args(argv)
    harness.quiet_warp()
    print("| configuration | jitter (of dx) | rms / pA | front overshoot / pA |")
    print("|---|---|---|---|")
    for name, kw in CONFIGS.items():
        for jitter in (0.0, 0.01):
            try:
                m = run_scene(one_way.scene(), SolverConfig(dx=0.05, **kw), jitter=jitter, seed=1).metrics
                print(f"| {name} | {jitter:g} | {m['rms_error_rel']:.2e} | {m['front_overshoot_rel']:.2e} |",
                      flush=True)
            except SimulationDiverged as e:
                print(f"| {name} | {jitter:g} | diverged at step {e.step} | |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
