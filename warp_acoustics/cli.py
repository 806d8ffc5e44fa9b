"""The command line shared by the scene modules.

Each scene module supplies ``add_arguments(parser)`` for its own physical
parameters and ``build(args) -> Scene``; :func:`main` adds the method flags,
runs, writes the files and prints a summary. User errors end in one line on
stderr and exit status 2; a diverged run writes what it had and exits 3.
"""

from __future__ import annotations

import argparse
import sys
from typing import Callable, Optional, Sequence

from .errors import ConfigError, SimulationDiverged, WarpAcousticsError
from .kernels import KERNELS
from .neighbours import SEARCHES
from .solver import DEFAULT_CFL, PRECISIONS, UPDATES, SolverConfig


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def make_parser(prog: str, description: str) -> argparse.ArgumentParser:
    """Parser with the method and execution flags every scene shares."""
    p = _Parser(prog=prog, description=description)
    p.add_argument("--out", default=None, help="output directory (default: results/<scene>)")
    m = p.add_argument_group("method")
    m.add_argument("--dx", type=float, default=SolverConfig.dx, help="particle spacing, m (default %(default)s)")
    m.add_argument("--h-ratio", type=float, default=SolverConfig.h_ratio,
                   help="smoothing length over spacing h/dx (default %(default)s)")
    m.add_argument("--kernel", default=SolverConfig.kernel, help=f"one of {', '.join(KERNELS)} (default %(default)s)")
    m.add_argument("--cfl", type=float, default=DEFAULT_CFL, help="c0 dt / h (default %(default)s)")
    m.add_argument("--neighbours", default="hashgrid", help=f"neighbour search: {', '.join(SEARCHES)}")
    m.add_argument("--update", default="once", help=f"neighbour update: {', '.join(UPDATES)} (default once)")
    m.add_argument("--allow-unstable", action="store_true", help="run even above the predicted CFL limit")
    e = p.add_argument_group("execution")
    e.add_argument("--device", default="cpu", help="Warp device: cpu or cuda[:n] (default cpu)")
    e.add_argument("--precision", default="float64", help=f"{', '.join(PRECISIONS)} (default float64)")
    e.add_argument("--no-graph", action="store_true", help="launch kernels one by one instead of a graph")
    e.add_argument("--no-figures", action="store_true", help="skip the PNG figure")
    e.add_argument("--quiet", action="store_true", help="print nothing but errors")
    return p


def config_from_args(args) -> SolverConfig:
    """SolverConfig from parsed flags (validated)."""
    return SolverConfig(dx=args.dx, h_ratio=args.h_ratio, kernel=args.kernel, cfl=args.cfl,
                        neighbours=args.neighbours, update=args.update, precision=args.precision,
                        device=args.device, graph=not args.no_graph, allow_unstable=args.allow_unstable,
                        progress=not args.quiet).validate()


def _init_warp_quietly() -> None:
    """wp.init() with the native library's stderr caught, dropping its "no CUDA driver" notice.

    A CPU run needs no driver, and ``--device cuda`` on such a machine fails with
    its own one-line error; everything else Warp prints at start-up is passed on.
    """
    import os
    import tempfile

    import warp as wp

    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):
        wp.init()
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            wp.init()
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        tmp.seek(0)
        text = tmp.read().decode(errors="replace")
    for line in text.splitlines():
        if line.strip() and "Could not find or load the NVIDIA CUDA driver" not in line:
            print(line, file=sys.stderr)


def main(name: str, description: str, add_arguments: Callable, build: Callable,
         argv: Optional[Sequence[str]] = None) -> int:
    """Run a scene from the command line; returns the exit status."""
    import warp as wp

    from .scene import run_scene

    wp.config.log_level = 30  # warnings and errors only: keep stdout for our summary
    _init_warp_quietly()
    parser = make_parser(f"python -m scenarios.{name}", description)
    add_arguments(parser)
    args = parser.parse_args(argv)
    say = (lambda *a: None) if args.quiet else print
    try:
        scene = build(args).validate()
        config = config_from_args(args)
        from .io import prepare_output_dir

        out = prepare_output_dir(args.out or f"results/{name}")
        say(f"{name}: dx = {config.dx:g} m, h/dx = {config.h_ratio:g}, kernel {config.kernel}, cfl {config.cfl:g}, "
            f"{config.neighbours}/{config.update}, {config.precision} on {config.device}")
        result = run_scene(scene, config)
    except SimulationDiverged as e:
        if e.partial is not None:
            e.partial.save(out, figures=not args.no_figures)
            print(f"error: {e}; the last state that passed the check (t = {e.partial.t:.6g} s) is in {out}",
                  file=sys.stderr)
        else:
            print(f"error: {e}", file=sys.stderr)
        return 3
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except WarpAcousticsError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except MemoryError:
        print(f"error: dx: {args.dx} m needs more memory than this machine has; use a larger dx",
              file=sys.stderr)
        return 2
    result.save(out, figures=not args.no_figures)
    m = result.metrics
    say(f"  N = {m['n_particles']}, steps = {m['n_steps']}, dt = {m['dt']:.4g} s, "
        f"neighbours/particle = {m['neighbours_per_particle']}")
    say(f"  rms error = {m['rms_error_rel']:.3e} p_ref, max error = {m['max_error_rel']:.3e} p_ref")
    for key in m:
        if key.startswith("rms_error_rel_"):
            region = key[len("rms_error_rel_"):]
            say(f"  [{region}] rms error = {m[key]:.3e} p_ref, max error = {m['max_error_rel_' + region]:.3e} p_ref")
    say(f"  stepping {m['wall_time_s']:.3f} s ({m['particle_steps_per_s']:.3g} particle-steps/s), "
        f"compile {m['compile_time_s']:.2f} s, setup {m['setup_time_s']:.3f} s")
    say(f"  wrote {out}/result.npz, {out}/metrics.json" + ("" if args.no_figures else f", {out}/{name}.png"))
    return 0
