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

from . import accuracy, presets
from .errors import SimulationDiverged, WarpAcousticsError
from .kernels import KERNELS
from .neighbours import SEARCHES
from .solver import DEFAULT_CFL, PRECISIONS, UPDATES, SolverConfig

# flag attribute -> SolverConfig field, for the flags a preset may set. Their
# argparse default is None ("not given"): the preset's value, else SolverConfig's.
_METHOD_FLAGS = ("dx", "h_ratio", "kernel", "cfl", "neighbours", "update", "precision", "device", "correction",
                 "formulation", "diffusion", "diffusion_form")


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def make_parser(prog: str, description: str) -> argparse.ArgumentParser:
    """Parser with the method and execution flags every scene shares."""
    p = _Parser(prog=prog, description=description)
    p.add_argument("--out", default=None, help="output directory (default: results/<scene>)")
    m = p.add_argument_group("method (explicit flags override --preset)")
    m.add_argument("--preset", default=None,
                   help=f"named configuration: {', '.join(presets.PRESETS)} (see warp_acoustics/presets.py)")
    m.add_argument("--dx", type=float, default=None, help=f"particle spacing, m (default {SolverConfig.dx})")
    m.add_argument("--h-ratio", type=float, default=None,
                   help=f"smoothing length over spacing h/dx (default {SolverConfig.h_ratio})")
    m.add_argument("--kernel", default=None, help=f"one of {', '.join(KERNELS)} (default {SolverConfig.kernel})")
    m.add_argument("--cfl", type=float, default=None, help=f"c0 dt / h (default {DEFAULT_CFL})")
    m.add_argument("--neighbours", default=None,
                   help=f"neighbour search: {', '.join(SEARCHES)} (default {SolverConfig.neighbours})")
    m.add_argument("--update", default=None,
                   help=f"neighbour update: {', '.join(UPDATES)} (default {SolverConfig.update})")
    m.add_argument("--correction", default=None,
                   help=f"kernel gradient correction: {', '.join(accuracy.CORRECTIONS)} (default none)")
    m.add_argument("--formulation", default=None,
                   help=f"rates with rho0 + drho as printed or linearised: {', '.join(accuracy.FORMULATIONS)} "
                        "(default paper)")
    m.add_argument("--diffusion", type=float, default=None,
                   help="delta-SPH density diffusion coefficient delta (default 0: none)")
    m.add_argument("--diffusion-form", default=None,
                   help=f"{', '.join(accuracy.DIFFUSION_FORMS)} (default {SolverConfig.diffusion_form})")
    m.add_argument("--allow-unstable", action="store_true", help="run even above the predicted CFL limit")
    e = p.add_argument_group("execution")
    e.add_argument("--device", default=None, help="Warp device: cpu or cuda[:n] (default cpu)")
    e.add_argument("--precision", default=None, help=f"{', '.join(PRECISIONS)} (default float64)")
    e.add_argument("--no-graph", action="store_true", help="launch kernels one by one instead of a graph")
    e.add_argument("--no-figures", action="store_true", help="skip the PNG figure")
    e.add_argument("--quiet", action="store_true", help="print nothing but errors")
    return p


def config_from_args(args) -> SolverConfig:
    """SolverConfig from parsed flags on top of ``--preset`` (validated)."""
    given = {name: getattr(args, name, None) for name in _METHOD_FLAGS}
    return presets.solver_config(getattr(args, "preset", None), graph=not args.no_graph,
                                 allow_unstable=args.allow_unstable, progress=not args.quiet, **given).validate()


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
    config = None
    try:
        scene = build(args).validate()
        config = config_from_args(args)
        from .io import prepare_output_dir

        out = prepare_output_dir(args.out or f"results/{name}")
        options = "" if accuracy.is_plain(config) else (
            f", correction {config.correction}, {config.formulation} rates, diffusion {config.diffusion:g}"
            + (f" ({config.diffusion_form})" if config.diffusion else ""))
        say(f"{name}: " + (f"preset {args.preset}, " if args.preset else "")
            + f"dx = {config.dx:g} m, h/dx = {config.h_ratio:g}, kernel {config.kernel}, cfl {config.cfl:g}, "
            f"{config.neighbours}/{config.update}, {config.precision} on {config.device}{options}")
        result = run_scene(scene, config)
    except SimulationDiverged as e:
        if e.partial is not None:
            e.partial.save(out, figures=not args.no_figures)
            print(f"error: {e}; the last state that passed the check (t = {e.partial.t:.6g} s) is in {out}",
                  file=sys.stderr)
        else:
            print(f"error: {e}", file=sys.stderr)
        return 3
    except WarpAcousticsError as e:  # ConfigError and every other error raised on purpose
        print(f"error: {e}", file=sys.stderr)
        return 2
    except MemoryError:
        dx = f"{config.dx:g} m" if config is not None else "the spacing"  # --dx, a preset's or the default
        print(f"error: dx: {dx} needs more memory than this machine has; use a larger dx", file=sys.stderr)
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
    if "reflection_coefficient" in m:  # tube_reflection, absorbing_layer
        say(f"  reflection coefficient = {m['reflection_coefficient']:.6g}")
    say(f"  stepping {m['wall_time_s']:.3f} s ({m['particle_steps_per_s']:.3g} particle-steps/s), "
        f"compile {m['compile_time_s']:.2f} s, setup {m['setup_time_s']:.3f} s")
    say(f"  wrote {out}/result.npz, {out}/metrics.json" + ("" if args.no_figures else f", {out}/{name}.png"))
    return 0
