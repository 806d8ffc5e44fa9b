"""Where a step's time goes: each launch of the fast path timed alone, inside a captured graph.

The 1D one-way scene on the one solver at d = 1 (Simulation on geometry.tube, the
band structure: the 1D fast path, the scene's driven zone). For each N: the time per
launch of an empty kernel (the device's floor for a graph node), of the drift kernel
(eq. 4) and of the kick kernel (eq. 5) over every particle (step_kernels.make_step_kernels
for the solver's structure, on arrays of this benchmark's own: the kernel alone, without
the zone's launches), and of a whole step (Simulation.step: both kernels and the
zone's), each replayed ``--reps`` times in one captured graph, median of ``--repeats``; and
the bandwidth of a plain copy kernel over N float32 (read + write bytes / time),
the memory roofline the step is compared with.
Prints a table and writes ``step_breakdown_<device>.json`` into ``--out``.

    python -m benchmarks.step_breakdown --device cuda:0 --out results/breakdown
"""

from __future__ import annotations

import sys
import time

import numpy as np
import warp as wp

from benchmarks import harness
from scenarios import one_way
from warp_acoustics.solver.step_kernels import make_step_kernels
from warp_acoustics.model.geometry import tube
from warp_acoustics.model.config import SolverConfig
from warp_acoustics.solver.simulation import Simulation

NAME = "step_breakdown"


@wp.kernel
def _empty(a: wp.array(dtype=wp.float32)):
    i = wp.tid()
    if i < 0:
        a[0] = 1.0


@wp.kernel
def _copy(a: wp.array(dtype=wp.float32), b: wp.array(dtype=wp.float32)):
    i = wp.tid()
    b[i] = a[i]


def _per_launch(fn, reps, repeats, device):
    with wp.ScopedCapture(device=device) as cap:
        for _ in range(reps):
            fn()
    wp.capture_launch(cap.graph)
    wp.synchronize_device(device)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        wp.capture_launch(cap.graph)
        wp.synchronize_device(device)
        times.append(time.perf_counter() - t)
    return float(np.median(times)) / reps


def _state(n, scalar, rho0, device) -> dict:
    """The arrays the drift and kick kernels read and write, for ``n`` particles at rest (δρ = 0, u = 0,
    1/ρ = 1/ρ0): two δρ and 1/ρ (the drift reads one, writes the other), p/ρ², u, du/dt (d = 1), the clock."""
    vec = wp.types.vector(1, scalar)
    return dict(drho=[wp.zeros(n, dtype=scalar, device=device) for _ in range(2)],
                inv_rho=[wp.full(n, 1.0 / rho0, dtype=scalar, device=device) for _ in range(2)],
                pr=wp.zeros(n, dtype=scalar, device=device), u=wp.zeros(n, dtype=vec, device=device),
                du_dt=wp.zeros(n, dtype=vec, device=device), clock=wp.zeros(2, dtype=wp.int32, device=device))


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/breakdown", device="cpu", precision="float32")
    ap.add_argument("--n", nargs="+", type=float, default=[1e3, 1e4, 1e5, 1e6, 1e7])
    ap.add_argument("--reps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    harness.check_device(args.device)
    out = harness.output_dir(args.out)
    rows = []
    print(f"{'N':>9} {'empty us':>9} {'drift us':>9} {'kick us':>9} {'step us':>9} {'p-steps/s':>10} "
          f"{'copy GB/s':>9}")
    for n_target in sorted(int(v) for v in args.n):
        sc = one_way.scene()
        dx = (sc.x_max - sc.x_min) / (n_target - 1)
        cfg = SolverConfig(dx=dx, precision=args.precision, device=args.device, structure="band")
        sim = Simulation(tube(sc.x_min, sc.x_max, dx), sc.medium, cfg, zones=sc.zones)
        dt = sim.schedule(sc.t_end)[0]
        sim.start(dt)
        dummy = wp.zeros(1, dtype=wp.float32, device=args.device)
        n = sim.particles.n
        empty = _per_launch(lambda: wp.launch(_empty, n, inputs=[dummy], device=args.device), args.reps,
                            args.repeats, args.device)
        drift_k, kick_k = make_step_kernels(sim.structure, cfg.formulation == "linear")
        st = _state(n, sim.scalar, sim.medium.rho0, args.device)
        s, nb = sim.scalar, sim.structure.arrays

        def drift_once(src, dst):
            wp.launch(drift_k, n, inputs=[nb, st["drho"][src], st["inv_rho"][src], st["u"], st["clock"],
                                          s(sim.medium.rho0), s(sim.medium.c0), s(dt)],
                      outputs=[st["drho"][dst], st["inv_rho"][dst], st["pr"]], device=args.device)

        drift = _per_launch(lambda: (drift_once(0, 1), drift_once(1, 0)), args.reps // 2, args.repeats,
                            args.device) / 2
        kick = _per_launch(lambda: wp.launch(kick_k, n, inputs=[nb, st["pr"], st["clock"], s(dt)],
                                             outputs=[st["u"], st["du_dt"]], device=args.device),
                           args.reps, args.repeats, args.device)
        step = _per_launch(lambda: (sim.step(dt), sim.step(dt)), args.reps // 2, args.repeats, args.device) / 2
        a = wp.ones(n, dtype=wp.float32, device=args.device)
        b = wp.zeros(n, dtype=wp.float32, device=args.device)
        copy = _per_launch(lambda: wp.launch(_copy, n, inputs=[a], outputs=[b], device=args.device), args.reps,
                           args.repeats, args.device)
        row = dict(n=n, empty_s=empty, drift_s=drift, kick_s=kick, step_s=step, particle_steps_per_s=n / step,
                   copy_bandwidth_bytes_per_s=8.0 * n / copy, precision=args.precision, device=str(sim.device))
        rows.append(row)
        print(f"{n:>9} {empty * 1e6:9.2f} {drift * 1e6:9.2f} {kick * 1e6:9.2f} {step * 1e6:9.2f} {n / step:10.3e} "
              f"{8.0 * n / copy / 1e9:9.2f}", flush=True)
    harness.write_json(out / f"step_breakdown_{args.device.replace(':', '')}.json", {"rows": rows},
                       harness.header(NAME, argv, device=args.device, precision=args.precision))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
