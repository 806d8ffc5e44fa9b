"""Probes against the exact wave of the one-way scene: SPH interpolation against the nearest particle.

Three probes — half-way between two particles (10.025 m), a quarter of dx off one
(30.0125 m) and on one (60 m) at the default dx = 0.05 m — record p(t) at every step
of the default one-way run, once with ``--probe-method sph`` and once with
``nearest``. For each: the rms of p − pA sin(omega t − k x) over the samples once the
front is ``--margin`` m past the probe, and the rms and max over all samples, relative
to pA. Prints a table and writes ``probe_accuracy.json`` into ``--out``.

    python -m benchmarks.probe_accuracy --out docs/data
"""

from __future__ import annotations

import sys

import numpy as np

from benchmarks import harness
from scenarios import one_way
from warp_acoustics import run_scene
from warp_acoustics.model import presets
from warp_acoustics.model.probes import ProbeSpec

NAME = "probe_accuracy"
POSITIONS = (10.025, 30.0125, 60.0)


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/probe_accuracy")
    ap.add_argument("--dx", type=float, default=0.05)
    ap.add_argument("--margin", type=float, default=4.0, help="m behind the front (default %(default)s)")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    out = harness.output_dir(args.out)
    sc = one_way.scene()
    c0, omega, pa = sc.medium.c0, sc.zones[0].omega, sc.zones[0].amplitude
    cfg = presets.solver_config(None, dx=args.dx)
    rows = []
    for method in ("sph", "nearest"):
        s = run_scene(sc, cfg, probes=ProbeSpec(np.array(POSITIONS)[:, None], 1, method)).probes
        for k, x in enumerate(POSITIONS):
            exact = np.array([sc.exact_pressure(np.array([x]), t)[0] for t in s.t])
            err = (s.p[:, k] - exact) / pa
            behind = c0 * s.t - x > args.margin
            wave = pa * np.sin(omega * s.t[behind] - omega / c0 * x)
            rows.append({"method": method, "x": x,
                         "rms_behind_front": float(np.sqrt(np.mean((s.p[behind, k] - wave) ** 2)) / pa),
                         "rms_all": float(np.sqrt(np.mean(err**2))), "max_all": float(np.max(np.abs(err)))})
    print(f"dx = {args.dx:g} m; errors / pA; behind the front: once it is {args.margin:g} m past the probe")
    print(f"{'probe x (m)':>12} {'method':>8} {'rms behind':>11} {'rms all':>9} {'max all':>9}")
    for r in rows:
        print(f"{r['x']:>12g} {r['method']:>8} {r['rms_behind_front']:>11.2e} {r['rms_all']:>9.2e} {r['max_all']:>9.2e}")
    harness.write_json(out / "probe_accuracy.json", {"dx": args.dx, "margin_m": args.margin, "rows": rows},
                       harness.header(NAME, argv, precision="float64"))
    print(f"wrote {out}/probe_accuracy.json")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
