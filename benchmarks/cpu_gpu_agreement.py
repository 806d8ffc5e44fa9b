"""CPU and CUDA runs of the scenes with the same configuration: how far apart are the fields?

For each scene and precision (float64, float32) runs the default configuration
on ``cpu`` and on ``--device`` and reports max |p_device - p_cpu| / p_ref and
the rms of the same, plus each run's error against the exact solution. Scenes
(``--scenes``): the 1D ``one_way`` and ``counter_propagating`` (at ``--dx``;
the default), and the 2D/3D ``periodic_pulse_2d``, ``periodic_pulse_3d`` (at
the scene's own defaults; benchmarks/gpu_nd.sh); and the features of the one solver:
``one_way_lattice`` (the 1D scene on the d-dimensional solver), ``one_way_duct`` (a driven
zone into a 2D duct), ``counter_propagating_duct`` (transparent zones, 2D) and ``room_diffusion``
(a rigid 2D room with Antuono's density diffusion: walls' ghosts and the gradient pass; see
FEATURES). Writes ``cpu_gpu_agreement.json`` into ``--out``.

    python -m benchmarks.cpu_gpu_agreement --device cuda:0 --out results/agreement
    python -m benchmarks.cpu_gpu_agreement --device cuda:0 --scenes periodic_pulse_2d periodic_pulse_3d
"""

from __future__ import annotations

import importlib
import sys

import numpy as np

from benchmarks import harness

NAME = "cpu_gpu_agreement"
SCENES_1D = ("one_way", "counter_propagating")
SCENES_ND = {"periodic_pulse_2d": 2, "periodic_pulse_3d": 3}
# the one solver's features, each a scene module's run() with its keywords (the scene's own exact solution)
FEATURES = {
    "one_way_lattice": ("one_way", dict(structure="lattice")),
    "one_way_duct": ("one_way", dict(dim=2, dx=0.1)),
    "counter_propagating_duct": ("counter_propagating", dict(dim=2, dx=0.25)),
    "room_diffusion": ("room_modes", dict(dx=0.05, t_end=0.05, diffusion=0.02)),
}


def run(name: str, dx: float, precision: str, device: str):
    if name in FEATURES:
        module, kw = FEATURES[name]
        kw = dict(kw)
        kw.setdefault("dx", dx)
        return importlib.import_module(f"scenarios.{module}").run(precision=precision, device=device, **kw)
    if name in SCENES_ND:
        from scenarios import periodic_pulse

        return periodic_pulse.run(dim=SCENES_ND[name], precision=precision, device=device)
    zones = dict(zones="driven") if name == "counter_propagating" else {}  # the paper's, as published
    return importlib.import_module(f"scenarios.{name}").run(dx=dx, precision=precision, device=device, **zones)


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/agreement", device="cuda:0")
    ap.add_argument("--dx", type=float, default=0.05, help="spacing of the 1D scenes, m (default %(default)s)")
    ap.add_argument("--scenes", nargs="+", default=list(SCENES_1D), choices=list(SCENES_1D) + list(SCENES_ND) + list(FEATURES))
    args = ap.parse_args(argv)
    harness.check_device(args.device)  # a GPU benchmark on a machine without one: one line, not a traceback
    out = harness.output_dir(args.out)
    rows = []
    print(f"{'scene':>24} {'precision':>9} {'max|dp|/p_ref':>14} {'rms dp/p_ref':>13} {'cpu rms err':>12} "
          f"{'dev rms err':>12}")
    for name in args.scenes:
        for prec in ("float64", "float32"):
            cpu = run(name, args.dx, prec, "cpu")
            dev = run(name, args.dx, prec, args.device)
            p_ref = cpu.scene.p_ref if hasattr(cpu.scene, "p_ref") else float(np.max(np.abs(cpu.p)))
            d = dev.p - cpu.p
            row = dict(scene=name, precision=prec, n=int(cpu.p.size), steps=cpu.metrics["n_steps"],
                       max_abs_diff_rel=float(np.max(np.abs(d)) / p_ref),
                       rms_diff_rel=float(np.sqrt(np.mean(d**2)) / p_ref),
                       cpu_rms_error_rel=cpu.metrics.get("rms_error_rel"),
                       dev_rms_error_rel=dev.metrics.get("rms_error_rel"),
                       cpu_wall_s=cpu.metrics["wall_time_s"], dev_wall_s=dev.metrics["wall_time_s"],
                       device=dev.metrics["device"])
            if "structure" in cpu.metrics:
                row["structure"] = cpu.metrics["structure"]
            rows.append(row)
            err = lambda v: f"{v:12.4e}" if v is not None else f"{'-':>12}"  # noqa: E731
            print(f"{name:>24} {prec:>9} {row['max_abs_diff_rel']:14.3e} {row['rms_diff_rel']:13.3e} "
                  f"{err(row['cpu_rms_error_rel'])} {err(row['dev_rms_error_rel'])}", flush=True)
    harness.write_json(out / "cpu_gpu_agreement.json", {"device": args.device, "dx": args.dx, "rows": rows},
                       harness.header(NAME, argv, device=args.device, precision=["float64", "float32"]))
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
