"""The one command line of every scene module, plane-wave and field scenes alike.

Each scene module supplies ``add_arguments(parser)`` for its own physical
parameters and ``build(args, config)`` returning its scene (a plane_wave.Scene
or a model/domain.FieldScene); :func:`main` builds the parser (:func:`make_parser`:
the method, output and run flags), runs, writes the files and prints a summary.
Before the scene is built, an ``--out`` that cannot be written is refused, and so
is a folder holding a finished run unless ``--overwrite`` is given. User errors end in one line on
stderr and exit status 2 (the parameter spelt as its flag, with its Python name
where that differs: ``--t-end (t_end): ...``), and nothing is written; a diverged
run writes what it had and exits 3; SIGINT/SIGTERM stop the run at the next
check, write that state and a checkpoint, and exit 4. ``--checkpoint-every
STEPS`` writes checkpoints as it goes, and ``--resume DIR`` alone continues the
run recorded in DIR, into DIR, bit-identically to a run never stopped.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shlex
import signal
import sys
import threading
import time
from dataclasses import replace
from pathlib import Path
from typing import Callable, Optional, Sequence

import numpy as np

from warp_acoustics import validation

from warp_acoustics.physics import accuracy

from warp_acoustics.parallel import distributed

from warp_acoustics.io import files
from warp_acoustics.io import progress as report

from warp_acoustics.io import output

from warp_acoustics.model import presets
from warp_acoustics.scenes import plane_wave as scenes  # run_scene, check_limits looked up at call time (tests replace run_scene)
from warp_acoustics.scenes import field_scene
from warp_acoustics._warp_init import init_quietly
from warp_acoustics.errors import ConfigError, SimulationDiverged, SimulationInterrupted, WarpAcousticsError
from warp_acoustics.physics.kernels import KERNELS
from warp_acoustics.model.probes import METHODS, ProbeSpec, check_every, parse_positions
from warp_acoustics.scenes.plane_wave import DIMS, METHOD_BY_DIM
from warp_acoustics.model.config import PRECISIONS, SEARCHES, STRUCTURES, UPDATES, SolverConfig, check_config

# flag attribute -> SolverConfig field, for the flags a preset may set. Their
# argparse default is None ("not given"): the preset's value, else the scene's, else SolverConfig's.
METHOD_FLAGS = ("dx", "h_ratio", "kernel", "cfl", "search", "structure", "update", "precision", "device",
                "correction", "formulation", "diffusion", "diffusion_form", "order",
                "time_correction", "start_correction")


def _default_text(name: str, table: Optional[dict]) -> str:
    """How the help states the default of SolverConfig field ``name`` in the scene's ``table``
    ({case label: fields over SolverConfig's}, e.g. {"2D": {...}, "3D": {...}}; a value may be a text
    saying what it follows from): "default 1.8", or "default 0.0625 in 2D, 0.1 in 3D"."""
    table = table or {"": {}}
    values = {}
    for label, fields in table.items():
        v = fields.get(name, getattr(SolverConfig, name))
        values.setdefault(v if isinstance(v, str) else f"{v:g}" if isinstance(v, float) else str(v), []).append(label)
    if len(values) == 1:
        return f"default {next(iter(values))}"
    return "default " + ", ".join(f"{v} in {'/'.join(labels)}" for v, labels in values.items())


class _RenamedFlag(argparse.Action):
    def __call__(self, parser, namespace, values, option_string=None):
        parser.error(f"{option_string} is now two flags: --search {'|'.join(SEARCHES)} (how neighbours are found) "
                     f"and --structure {'|'.join(STRUCTURES)} (what the solver builds)")


class _Parser(argparse.ArgumentParser):
    """The scenes' parser: one-line errors, and ``actions``, every argument added (directly or through a
    group, in order: argparse keeps no public list of them)."""

    def __init__(self, *args, **kwargs):
        self.actions = []
        super().__init__(*args, **kwargs)

    def add_argument(self, *args, **kwargs):
        action = super().add_argument(*args, **kwargs)
        self.actions.append(action)
        return action

    def add_argument_group(self, *args, **kwargs):
        group = super().add_argument_group(*args, **kwargs)
        add = group.add_argument

        def add_argument(*a, **k):
            action = add(*a, **k)
            self.actions.append(action)
            return action

        group.add_argument = add_argument
        return group

    def error(self, message):  # one line, no usage dump
        self.exit(2, f"{self.prog}: error: {message}\n")


def make_parser(prog: str, description: str, add_arguments: Optional[Callable] = None, *,
                method_table: Optional[dict] = None, defaults: Optional[dict] = None,
                kind: str = "plane_wave") -> argparse.ArgumentParser:
    """The parser of a scene's command line, for every scene: ``--out`` and ``--overwrite``, the runs'
    flags (checkpoints, resume), the method and execution flags, the output flags (probes, fields,
    animation), then the scene's own (``add_arguments(parser)``), with ``defaults`` replacing the
    parser's (a scene file's [method] and [output]: flags given still win).

    ``method_table``: the scene's method defaults as ``{case: SolverConfig fields}`` (cases such as
    "2D", "3D"; None: SolverConfig's own), which the help of each method flag states. ``kind``
    (:data:`KINDS`): "plane_wave" scenes (scenes/plane_wave.Scene) also take the flags that force
    their duration check and ``--probe-method``; "field" scenes (model/domain.FieldScene) have neither, and
    are not offered flags they would ignore; both have the resolution check's ``--allow-under-resolved``.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    d = lambda name: _default_text(name, method_table)  # noqa: E731
    p = _Parser(prog=prog, description=description, epilog=EXIT_CODES)
    p.add_argument("--out", default=None, help="output directory (default: results/<scene>)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the files of a finished run (metrics.json with status \"ok\") in --out; without "
                        "it such a folder is refused")
    add_checkpoint_flags(p)
    # every scene's sources are held to the points per wavelength the method carries (model/resolution.py)
    p.add_argument("--allow-under-resolved", action="store_true",
                   help="run even with fewer points per wavelength than the method carries (a warning; marked in "
                        "metrics.json where the scene records it)")
    if KINDS[kind]["limits"]:
        p.add_argument("--allow-long-run", action="store_true",
                       help="run even past the time the scene's exact solution holds (marked in metrics.json)")
    m = p.add_argument_group("method (explicit flags override --preset, which overrides the scene's defaults)")
    m.add_argument("--preset", default=None,
                   help=f"named method: {', '.join(presets.PRESETS)}, valid in every dimension ("
                        + "; ".join(f"{k}: only {v}" for k, v in presets.SCENE_LIMITED.items())
                        + "; see warp_acoustics/model/presets.py)")
    m.add_argument("--dx", type=float, default=None, help=f"particle spacing, m ({d('dx')})")
    m.add_argument("--h-ratio", type=float, default=None,
                   help=f"smoothing length over spacing h/dx ({d('h_ratio')})")
    m.add_argument("--kernel", default=None, help=f"one of {', '.join(KERNELS)} ({d('kernel')})")
    m.add_argument("--cfl", type=float, default=None, help=f"c0 dt / h ({d('cfl')})")
    m.add_argument("--structure", default=None,
                   help=f"neighbour structure built: {', '.join(STRUCTURES)} (auto: the band in 1D, the lattice "
                        f"on an exact lattice in 2D/3D where it applies, else csr; {d('structure')})")
    m.add_argument("--search", default=None,
                   help=f"how neighbours are found: {', '.join(SEARCHES)} (the lattice searches nothing; "
                        f"{d('search')})")
    m.add_argument("--neighbours", nargs="?", action=_RenamedFlag, help=argparse.SUPPRESS)
    m.add_argument("--update", default=None,
                   help=f"neighbour update: {', '.join(UPDATES)} ({d('update')})")
    m.add_argument("--correction", default=None,
                   help=f"kernel gradient correction: {', '.join(accuracy.CORRECTIONS)} ({d('correction')})")
    m.add_argument("--formulation", default=None,
                   help=f"rates with rho0 + drho as printed or linearised: {', '.join(accuracy.FORMULATIONS)} "
                        f"({d('formulation')})")
    m.add_argument("--diffusion", type=float, default=None,
                   help=f"delta-SPH density diffusion coefficient delta (0: none; {d('diffusion')})")
    m.add_argument("--diffusion-form", default=None,
                   help=f"{', '.join(accuracy.DIFFUSION_FORMS)} ({d('diffusion_form')})")
    m.add_argument("--order", type=int, default=None,
                   help=f"order of the spatial derivative: 2 (SPH) or 4 (fitted to cubics, exact lattice in a "
                        f"periodic box or one closed by plane mirror walls; physics/high_order.py; {d('order')})")
    m.add_argument("--no-time-correction", dest="time_correction", action="store_false", default=None,
                   help="order 4 without the leapfrog term (c0 dt)^2/24 grad Laplacian in its weights (then second "
                        "order in time)")
    m.add_argument("--no-start-correction", dest="start_correction", action="store_false", default=None,
                   help="order 4 with the plain opening half-kick u^0 + dt/2 a^0 (without its (dt^2/8) a(D(u^0)) "
                        "term)")
    m.add_argument("--allow-unstable", action="store_true", help="run even above the predicted CFL limit")
    e = p.add_argument_group("execution")
    e.add_argument("--device", default=None, help=f"Warp device: cpu or cuda[:n] ({d('device')})")
    e.add_argument("--precision", default=None, help=f"{', '.join(PRECISIONS)} ({d('precision')})")
    e.add_argument("--no-graph", action="store_true", help="launch kernels one by one instead of a graph")
    e.add_argument("--no-figures", action="store_true", help="skip the PNG figure")
    e.add_argument("--quiet", action="store_true", help="print nothing but errors (no start line, no progress)")
    add_output_flags(p, probe_method=KINDS[kind]["probe_method"])
    if add_arguments is not None:
        add_arguments(p)
    if defaults:
        p.set_defaults(**defaults)
    return p


#: what each kind of scene's command line offers beyond the flags every scene has (:func:`make_parser`)
KINDS = {"plane_wave": dict(limits=True, probe_method=True), "field": dict(limits=False, probe_method=False)}


def add_output_flags(p, probe_method: bool = True) -> None:
    """--probes, --probe-every, --probe-method (``probe_method``), --fields-every, --animate (see model/probes.py,
    io/output.py)."""
    o = p.add_argument_group("output (probes, ParaView fields, animation)")
    o.add_argument("--probes", default=None, metavar="'X1[,Y1[,Z1]];X2...'",
                   help="record p(t), u(t) at these positions, m (probes.csv, probes.npz, probes.png)"
                   if probe_method else "record p(t), u(t) at the particles nearest these positions, m (probes.csv, "
                                        "probes.npz, probes.png)")
    o.add_argument("--probe-every", type=int, default=1, metavar="STEPS",
                   help="steps between probe samples (default %(default)s)")
    if probe_method:
        o.add_argument("--probe-method", default="sph",
                       help=f"{', '.join(METHODS)}: SPH interpolation at the probe or the nearest particle "
                            "(default %(default)s)")
    o.add_argument("--fields-every", type=int, default=0, metavar="STEPS",
                   help="write the fields for ParaView (fields/*.vtu, fields.pvd) at the first check at least "
                        "STEPS steps after the last, and at the end (default 0: none)")
    o.add_argument("--animate", action="store_true",
                   help="write <scene>.gif (and .mp4 with imageio-ffmpeg) of the field at every check (3D: the "
                        "mid-plane z)")


def add_checkpoint_flags(p) -> None:
    """--resume, --checkpoint-every, --checkpoint-minutes."""
    p.add_argument("--resume", default=None, metavar="DIR",
                   help="continue the run whose output folder DIR holds a checkpoint, with the configuration "
                        "recorded there (no other flag but --quiet; not for scenes that measure through several "
                        "runs)")
    p.add_argument("--checkpoint-every", type=int, default=0, metavar="STEPS",
                   help="write a checkpoint into the output folder at the first check at least STEPS steps after "
                        "the last (default 0: none; an interrupted run writes one anyway)")
    p.add_argument("--checkpoint-minutes", type=float, default=0.0, metavar="MIN",
                   help="also write one at the first check MIN minutes of wall-clock time after the last "
                        "(default 0: none)")


def config_from_args(args, method_defaults: Optional[dict] = None, dim: int = 1) -> SolverConfig:
    """SolverConfig from parsed flags: SolverConfig's defaults < the scene's ``method_defaults`` <
    ``--preset`` (its CFL for ``dim`` dimensions, presets.solver_config) < flags given. Not validated:
    the solver checks it for the run's dimension (config.check_config)."""
    given = {name: getattr(args, name, None) for name in METHOD_FLAGS}
    return presets.solver_config(getattr(args, "preset", None), dim=dim, defaults=method_defaults,
                                   graph=not args.no_graph, allow_unstable=args.allow_unstable,
                                   progress=not args.quiet,
                                   allow_under_resolved=getattr(args, "allow_under_resolved", False),
                                   allow_long_run=getattr(args, "allow_long_run", False), **given)


def configure(args, build: Callable, method_defaults=None) -> tuple:
    """(scene, config) of the parsed flags ``args``, nothing run: the config (:func:`config_from_args` with
    ``method_defaults``, a dict or a callable of ``args``) gives ``build(args, config)`` the spacing; the
    preset's CFL is that of the scene's dimension (``--dim`` where the scene has it, else the one the built
    scene has). Returns the validated scene (a plane_wave.Scene or a model/domain.FieldScene) and its config."""
    defaults = method_defaults(args) if callable(method_defaults) else method_defaults
    dim = getattr(args, "dim", None)
    dim = dim if dim in DIMS else 1  # a bad --dim: the scene's build names it
    config = config_from_args(args, defaults, dim)
    scene = build(args, config).validate()
    scene_dim = scene.dim if isinstance(scene, scenes.Scene) else scene.box.dim
    if scene_dim != dim:
        config = config_from_args(args, defaults, scene_dim)
    return scene, config


def add_dim_flags(group, dim: int = 1) -> None:
    """--dim and --across of the plane-wave scenes (scene.Scene.dim, .across)."""
    group.add_argument("--dim", type=int, default=dim,
                       help="1: the tube (the 1D solver; --structure lattice|csr: the d-dimensional one); 2: a duct, "
                            "3: a pipe, periodic across, on the d-dimensional solver (default %(default)s)")
    group.add_argument("--across", type=int, default=None,
                       help="particle spacings across the duct or pipe (2D/3D; default: the fewest longer than two "
                            "kernel supports, 6 at h = 1.3 dx)")


def dim_method_defaults(args) -> dict:
    """The plane-wave scenes' method of ``--dim`` (scene.METHOD_BY_DIM; a bad --dim: the 1D one, the scene
    names it)."""
    return dict(METHOD_BY_DIM.get(getattr(args, "dim", 1), {}))


#: what the help of a plane-wave scene says of its method defaults, per dimension
DIM_METHOD_TABLE = {f"{d}D": fields for d, fields in METHOD_BY_DIM.items()}


EXIT_OK, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_INTERRUPTED = 0, 2, 3, 4
EXIT_CODES = """exit status: 0 ok; 2 bad input (one line naming the parameter; nothing written); 3 diverged
(result.npz and metrics.json of the last state that passed the energy guard, status "diverged");
4 interrupted by Ctrl-C (SIGINT) or SIGTERM (the state at the next check, status "interrupted", and
a checkpoint: continue with --resume OUT)"""


def speller(parser) -> Callable[[str], str]:
    """name -> how messages spell it: the flag, with the Python name where it differs (--t-end (t_end))."""
    flags = {}
    for action in parser.actions:
        longs = [o for o in action.option_strings if o.startswith("--")]
        if longs and action.dest != "help":
            flags[action.dest] = longs[0]

    def spell(name: str) -> str:
        name = name[2:].replace("-", "_") if name.startswith("--") else name
        flag = flags.get(name, flags.get(name.replace("-", "_")))  # a scene may spell it t-end
        if flag is None:
            return name
        name = name.replace("-", "_")
        return flag if flag[2:] == name else f"{flag} ({name})"

    return spell


def spell_parameter(parser, name: str) -> str:
    """``name`` (a ConfigError's parameter) as the messages of ``parser``'s command line spell it."""
    return speller(parser)(name)


def init_warp_quietly() -> None:
    """Warp initialised without its info messages and no-driver notice (importing the package does this)."""
    init_quietly()



def _python() -> str:
    """The interpreter running this, as a user would type it again (relative if below the current folder)."""
    return _relative(sys.executable or "python")


def program() -> str:
    """The ``warp-acoustics`` command as a user types it again in a shell that has not activated the environment.

    The ``warp-acoustics`` script beside the interpreter (relative when below the current folder,
    e.g. ``.venv/bin/warp-acoustics``), else the interpreter with ``-m warp_acoustics.command``.
    """
    exe = Path(sys.executable or "python")
    script = exe.parent / "warp-acoustics"
    if script.is_file():
        return shlex.quote(_relative(str(script)))
    return f"{shlex.quote(_relative(str(exe)))} -m warp_acoustics.command"


def _relative(path: str) -> str:
    """``path`` relative to the current folder if it lies below it, else as it is."""
    rel = os.path.relpath(path)
    return rel if not rel.startswith("..") else path


def command_again(prog: str) -> str:
    """``prog`` as a user types it again (python: the interpreter that runs this)."""
    return _python() + prog[len("python"):] if prog.startswith("python ") else prog


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt


def resume_args(parser, args, name: str):
    """(the parsed flags recorded in ``args.resume``'s checkpoint, the solver state to resume from)."""
    folder = args.resume
    defaults = {a.dest: a.default for a in parser.actions if a.dest != "help"}
    spell = speller(parser)
    given = [spell(d) for d in defaults if d not in ("resume", "quiet") and getattr(args, d) != defaults[d]]
    if given:
        raise ConfigError("resume", f"continues with the configuration recorded in {folder}/{files.CHECKPOINT_JSON} and "
                          f"takes no other flag but --quiet; got {', '.join(given)}")
    meta, state = files.read_checkpoint(folder)
    scene = meta.get("scene")
    if scene != name:
        raise ConfigError("resume", f"{folder}/{files.CHECKPOINT_JSON} is a checkpoint of the {scene} scene; run "
                          f"{_python()} -m scenarios.{scene} --resume {folder} (a scene file: {program()} run FILE.toml "
                          f"--resume {folder})")
    saved = meta.get("args")
    unknown = [k for k in saved if k not in defaults] if isinstance(saved, dict) else ["(not a dict)"]
    if unknown:
        raise ConfigError("resume", f"{folder}/{files.CHECKPOINT_JSON}: flags {', '.join(map(str, unknown))} are unknown "
                          "to this version")
    ns = argparse.Namespace(**defaults)
    vars(ns).update(saved)
    ns.resume, ns.out, ns.quiet = None, str(folder), args.quiet
    return ns, state


def main(name: str, description: str, add_arguments: Callable, build: Callable,
         argv: Optional[Sequence[str]] = None, *, kind: str = "plane_wave", prog: Optional[str] = None,
         defaults: Optional[dict] = None, method_defaults=None, method_table: Optional[dict] = None,
         runner: Optional[Callable] = None, setup_only: bool = False):
    """Run a scene from the command line, any kind and any d; returns the exit status (see EXIT_CODES).

    ``add_arguments(parser)`` adds the scene's own flags; ``build(args, config)`` returns its scene: a
    plane-wave scene (scenes/plane_wave.Scene, run by plane_wave.run_scene) or a field scene
    (model/domain.FieldScene, run by field_scene.run_field_scene), ``kind`` saying which flags the parser
    offers (:func:`make_parser`). ``prog``: the command as messages spell it (default ``python -m
    scenarios.<name>``); ``defaults``: flag defaults replacing the parser's (a scene file's [method],
    [output]); ``method_defaults``: SolverConfig fields the scene prefers over SolverConfig's own (below the
    preset), a dict or a callable of the parsed flags (per ``--dim``); ``method_table``: what the help says
    of them (None: ``method_defaults`` where a dict). ``runner(scene, config) -> Result`` replaces the run
    for scenes that measure through several runs of their own (no resume, checkpoints or writers).
    ``setup_only``: parse and build, run nothing, and return (scene, config) (:func:`configure`).
    """
    if method_table is None:
        method_table = {"": dict(method_defaults)} if isinstance(method_defaults, dict) else None
    parser = make_parser(prog or f"python -m scenarios.{name}", description, add_arguments,
                         method_table=method_table, defaults=defaults, kind=kind)
    args = parser.parse_args(argv)
    if setup_only:
        return configure(args, build, method_defaults)
    silence_other_ranks()
    init_warp_quietly()
    return as_command(lambda: _run(name, args, parser, build, method_defaults, runner))


def snapshots_taken(writers, done: int, n_steps: int) -> int:
    """How many snapshots rank 0's writers take at this check (the field writer's spacing; the animation: one):
    what the other ranks, which write nothing, take part in."""
    count = int("animation" in writers)
    fields = writers.get("fields")
    if fields is not None and (fields.last is None or done >= n_steps or done - fields.last >= fields.every):
        fields.last = done
        count += 1
    return count


def silence_other_ranks() -> None:
    """Under mpiexec, rank 0 speaks and writes: every other rank's stdout and stderr go to the null device."""
    if distributed.rank() != 0:
        sys.stdout = sys.stderr = open(os.devnull, "w")


def as_command(body: Callable[[], int]) -> int:
    """``body()``, the command line's run, with the stop and failure handling every scene shares.

    SIGTERM acts as Ctrl-C until the run loop takes the signals over; a stop before the
    run's first check writes nothing and exits EXIT_INTERRUPTED with one line. On several
    MPI ranks, one rank's stop outside the loop's agreed checks, or its failure, aborts the
    job: the others must not wait for it.
    """
    old_term = None
    if threading.current_thread() is threading.main_thread():
        old_term = signal.signal(signal.SIGTERM, _raise_interrupt)
    try:
        return body()
    except KeyboardInterrupt as e:
        if distributed.world_size() > 1:
            distributed.abort(e)
        print("error: interrupted before the first check of the run; nothing was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as e:
        if distributed.world_size() > 1:
            distributed.abort(e)
        raise
    finally:
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)


def run_command(name: str, args, parser, prepare: Callable, run: Callable, *, own_runs: bool = False) -> int:
    """A scene's command-line run, for every kind of scene: resume, output, checkpoints, the stop and failure
    handling and the exit status (EXIT_CODES). Returns the exit status.

    ``prepare(args, state, out, lead) -> (scene, config, writers, start_line)``: the scene and config of the
    flags (refusing bad input), the output writers ({"fields", "animation"}: io/output.py) and the start line;
    ``run(scene, config, on_check, resume, checkpoint_every, checkpoint_seconds, on_checkpoint) -> result``
    (scenes/result.Result, the result of every run), saved into the output folder and summed up by
    :func:`summary_lines`. ``own_runs``: the scene measures through several runs of its own: no resume, checkpoints
    or writers (refused in one line). Under mpiexec rank 0 speaks and writes; the other ranks take part
    in the writers' snapshots and write nothing.
    """
    say = (lambda *a: None) if args.quiet else print
    report.begin_command()  # the start line's estimate then counts the whole command
    lead = distributed.rank() == 0
    state = config = out = None
    writers = {}
    not_here = f"is not available for the {name} scene: it measures through several runs of its own"
    try:
        if args.resume is not None:
            if own_runs:
                raise ConfigError("resume", not_here)
            args, state = resume_args(parser, args, name)
        out = Path(args.out or f"results/{name}")
        check_output(out, lead)
        if state is None and not getattr(args, "overwrite", False):
            refuse_finished(out)
        validation.integer("checkpoint_every", args.checkpoint_every, 0)
        validation.non_negative("checkpoint_minutes", args.checkpoint_minutes)
        periodic = bool(args.checkpoint_every or args.checkpoint_minutes)
        if periodic and own_runs:
            raise ConfigError("checkpoint_every" if args.checkpoint_every else "checkpoint_minutes", not_here)
        scene, config, writers, start_line = prepare(args, state, out, lead)
        if writers and own_runs:
            raise ConfigError("fields_every" if "fields" in writers else "animate", not_here)
        on_check = (lambda sim, d, n: [w.on_check(sim, d, n) for w in writers.values()]) if writers else None
        if writers and not lead:  # the other ranks take part in the snapshots' gathers, and write nothing
            shadow, writers = writers, {}
            on_check = lambda sim, d, n: [sim.snapshot(sim.dt) for _ in range(snapshots_taken(shadow, d, n))]  # noqa: E731
        say(start_line + (f"; resuming from {out}/{files.CHECKPOINT_JSON}" if state is not None else ""))
        saved_args = {k: v for k, v in vars(args).items() if k != "resume"}

        def write_checkpoint(st):
            if lead:  # on several MPI ranks every rank has the whole set's checkpoint: rank 0 writes it
                files.write_checkpoint(out, st, {"scene": name, "args": saved_args, "step": int(st["step"]),
                                    "n_steps": int(st["n_steps"]), "t": float(st["step"] * st["dt"]),
                                    "config": config.as_dict(),
                                    "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")})

        result = run(scene, config, on_check, state, args.checkpoint_every, 60.0 * args.checkpoint_minutes,
                     write_checkpoint if periodic else None)
        if lead:
            result.save(out, figures=not args.no_figures)
        written = finish_output(writers, out, say)
    except SimulationInterrupted as e:
        if lead:
            e.partial.save(out, figures=not args.no_figures)
        finish_output(writers, out, say)
        if e.state is not None and not own_runs:
            write_checkpoint(e.state)
            print(f"error: {e}; the state there (status \"interrupted\") and a checkpoint are in {out}; continue "
                  f"with: {command_again(parser.prog)} --resume {out}", file=sys.stderr)
        else:
            print(f"error: {e}; the state there (status \"interrupted\") is in {out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SimulationDiverged as e:
        if e.partial is not None and out is not None:
            if lead:
                e.partial.save(out, figures=not args.no_figures)
            finish_output(writers, out, say)
            print(f"error: {e}; the last state that passed the check (t = {e.partial.t:.6g} s) is in {out}",
                  file=sys.stderr)
        else:
            print(f"error: {e}", file=sys.stderr)
        return EXIT_DIVERGED
    except ConfigError as e:
        e = presets.preset_refusal(getattr(args, "preset", None), getattr(args, "order", None), e)  # the preset's order
        print(f"error: {spell_parameter(parser, e.parameter)}: {e.message}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except WarpAcousticsError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        dx = f"{config.dx:g} m" if config is not None else "the spacing"  # --dx, a preset's or the default
        print(f"error: --dx: {dx} needs more memory than this machine has; use a larger dx", file=sys.stderr)
        return EXIT_BAD_INPUT
    if (periodic or state is not None) and lead:
        files.remove_checkpoint(out)  # the run is complete: its result replaces the checkpoint
    for line in summary_lines(name, result, out, written, not args.no_figures):
        say(line)
    return EXIT_OK


def check_output(out: Path, lead: bool) -> None:
    """ConfigError naming ``--out`` unless ``out`` can be written (files.check_output_dir, which writes there and
    undoes it). On several MPI ranks rank 0 checks and tells the others: two ranks making and removing the same
    folder at once would fail each other's check."""
    problem = None
    if lead:
        try:
            files.check_output_dir(out)
        except ConfigError as e:
            problem = (e.parameter, e.message)
    if distributed.world_size() > 1:
        problem = distributed.world().bcast(problem, root=0)
    if problem is not None:
        raise ConfigError(*problem)


def refuse_finished(out: Path) -> None:
    """ConfigError naming ``--out`` where ``out`` holds a finished run (its metrics.json with status "ok"): what
    ``--overwrite`` is for. A folder of an interrupted or diverged run is not refused (``--resume`` continues
    the first)."""
    try:
        status = json.loads((out / "metrics.json").read_text(encoding="utf-8")).get("status")
    except (OSError, ValueError, AttributeError):
        return  # no metrics.json there, or not one of ours: nothing finished to lose
    if status == "ok":
        raise ConfigError("out", f"{out} holds a finished run (metrics.json, status \"ok\"); choose another --out, or "
                          "pass --overwrite to replace it")


def _number(value, form: str) -> str:
    """``value`` in ``form``, or n/a where metrics.json has none (null)."""
    return "n/a" if value is None else format(value, form)


def summary_lines(name: str, result, out, written, figures: bool = True) -> list:
    """What the command line says at the end of a run (a scenes/result.Result written into ``out``; ``written``:
    the other files the writers wrote): sizes, errors (over the scene's regions too), times, forced warnings,
    the files."""
    m = result.metrics
    where = f", over {m['error_region']}" if "error_region" in m else ""
    lines = [f"  N = {m['n_particles']}, steps = {m['n_steps']}, dt = {m['dt']:.4g} s, neighbours/particle = "
             f"{_number(m['neighbours_per_particle'], 'g')}, structure {m['structure']}, search {m['search']}"]
    rms = m.get("rms_error_rel")
    modal = bool(m.get("modes"))  # its headline is the modes' errors, not a field's rms over the room
    if not (modal or rms is None or (isinstance(rms, float) and math.isnan(rms)) or m.get("n_error_points") == 0):
        lines.append(f"  rms error = {rms:.3e} p_ref, max error = {_number(m['max_error_rel'], '.3e')} p_ref "
                     f"(p_ref = {result.scene.p_ref:g} Pa{where})")  # none where the error region is empty
    for key in m:
        if key.startswith("rms_error_rel_"):
            region = key[len("rms_error_rel_"):]
            peak = m.get("max_error_rel_" + region)
            lines.append(f"  [{region}] rms error = {_number(m[key], '.3e')} p_ref"
                         + ("" if peak is None else f", max error = {peak:.3e} p_ref"))
    if "reflection_coefficient" in m:  # tube_reflection, absorbing_layer
        lines.append(f"  reflection coefficient = {m['reflection_coefficient']:.6g}")
    if m.get("max_node_error_wavelengths") is not None:  # two_sources: its headline
        lines.append(f"  nodal lines: the measured nodes within {m['max_node_error_wavelengths']:.3g} wavelengths of the "
                     "predicted ones (worst; each in metrics.json's nodes)")
    if m.get("ratio_to_free_field") is not None:  # wall_source: its headline
        lines.append(f"  rms error with the wall {m['ratio_to_free_field']:.3g} x the free-field run's "
                     f"({_number(m.get('free_field_rms_error_rel'), '.3e')} p_ref): what the wall adds")
    worst = m.get("worst_mode_error_rel", m.get("max_mode_rel_error"))  # disc_room, room_modes: their headline
    if m.get("modes") and worst is not None:
        known = sum("rel_error" in r for r in m["modes"])  # a shaped room's lines above its known ones: no exact
        lines.append(f"  modes: the {known} lowest within {_number(worst, '.3e')} of the exact frequencies "
                     "(worst, relative; each in metrics.json's modes)"
                     + (f"; {len(m['modes']) - known} more measured" if known < len(m["modes"]) else ""))
    elif m.get("modes"):
        lines.append(f"  modes: the {len(m['modes'])} lowest lines measured (no exact values known here; each in "
                     "metrics.json's modes)")
    lines.append(f"  stepping {m['wall_time_s']:.3f} s ({_number(m['particle_steps_per_s'], '.3g')} particle-steps/s), "
                 f"compile {m['compile_time_s']:.2f} s, setup {m['setup_time_s']:.3f} s"
                 + "".join(f", {what} {m.get('timing', {})[key]:.3g} s" for key, what in
                           (("exact_solution_s", "exact solution"), ("output_s", "output"))
                           if key in m.get("timing", {})))
    lines += [f"  warning (forced): {w}" for w in m.get("warnings", [])]
    lines += probe_moves(result.probes)
    if result.probes is not None:
        written = [out / "probes.csv", out / "probes.npz"] + ([out / "probes.png"] if figures else []) + list(written)
    lines.append(f"  wrote {out}/result.npz, {out}/metrics.json" + (f", {out}/{name}.png" if figures else "")
                 + "".join(f", {p}" for p in written))
    return lines


def probe_moves(probes) -> list:
    """The line that says where nearest-particle probes recorded, when that is not where they were asked
    (probes.npz's ``requested``, ``positions``, ``moved``); nothing for SPH probes or probes on particles."""
    if probes is None or probes.method != "nearest" or not np.any(probes.moved > 1e-12):
        return []
    k = int(np.argmax(probes.moved))
    fmt = lambda v: "(" + ", ".join(f"{c:.4g}" for c in v) + ")"  # noqa: E731
    return [f"  probes: {int(np.sum(probes.moved > 1e-12))} of {len(probes.moved)} recorded at the particle nearest "
            f"the position asked, up to {probes.moved[k]:.3g} m away (probe {k + 1}: asked {fmt(probes.requested[k])}, "
            f"recorded {fmt(probes.positions[k])} m; probes.npz: requested, positions, moved)"]


def method_text(config: SolverConfig) -> str:
    """The method as the start line says it: spacing, kernel, CFL, structure, precision, device, options."""
    options = "" if accuracy.is_plain(config) else (
        f", correction {config.correction}, {config.formulation} rates, diffusion {config.diffusion:g}"
        + (f" ({config.diffusion_form})" if config.diffusion else ""))
    return (f"dx = {config.dx:g} m, h/dx = {config.h_ratio:g}, kernel {config.kernel}, cfl {config.cfl:g}, "
            f"structure {config.structure}, search {config.search}, update {config.update}, "
            f"{config.precision} on {config.device}{options}"
            + (f", order {config.order}" + ("" if config.time_correction else " (no time correction)")
               if config.order != 2 else ""))


def _run(name, args, parser, build, method_defaults, runner) -> int:
    """A scene's command-line run, any kind: :func:`run_command` with its parts."""

    def prepare(args, state, out, lead):
        scene, config = configure(args, build, method_defaults)
        if isinstance(scene, scenes.Scene):
            check_config(config, scene.dim)  # the method's own checks first (a bad dx before its resolution)
            scenes.check_limits(scene, config)  # refuse before saying anything
            probes, writers = output_options(args, scene, out, state)
            scene = replace(scene, probes=probes)  # the flags' probes, else the scene's own (what run_scene records)
            where = ""
        else:
            if args.probes is not None:
                scene = replace(scene, probes=parse_positions(args.probes, scene.box.dim),
                                probe_interval=check_every(args.probe_every, "probe_every"))
            writers = output_writers(args, scene, out, state, lead)
            where = f"{scene.box.dim}D, "
        start = f"{name}: {where}" + (f"preset {args.preset}, " if args.preset else "") + method_text(config)
        return scene, config, writers, start

    def run(scene, config, on_check, resume, every, seconds, on_checkpoint):
        if runner is not None:
            return runner(scene, config)
        go = scenes.run_scene if isinstance(scene, scenes.Scene) else field_scene.run_field_scene
        return go(scene, config, on_check=on_check, resume=resume, checkpoint_every=every,
                  checkpoint_seconds=seconds, on_checkpoint=on_checkpoint)

    return run_command(name, args, parser, prepare, run, own_runs=runner is not None)


def output_options(args, scene, out, state, dim: int = 1):
    """(probes.ProbeSpec or None, {"fields": FieldWriter, "animation": Animator}) from the flags (run_command makes
    the writers' on_check)."""
    probes = None
    every = check_every(getattr(args, "probe_every", 1))
    method = getattr(args, "probe_method", "sph")
    if getattr(args, "probes", None) is not None:
        probes = ProbeSpec(parse_positions(args.probes, dim), every, method).validate(dim)
    elif getattr(scene, "probes", None) is not None:
        probes = scene.probes
    return probes, output_writers(args, scene, out, state)


def output_writers(args, scene, out, state, lead: bool = True) -> dict:
    """{"fields": io.output.FieldWriter, "animation": io.output.Animator} that ``--fields-every`` and ``--animate``
    ask for (the animation drawn against ``scene.exact_pressure`` over ``scene.physical`` where the scene has them);
    resumed (``state``): the field files written before the stop kept. ``lead``: the rank that writes (the others
    take no writer thread)."""
    writers = {}
    fields_every = output.check_every(getattr(args, "fields_every", 0))
    if fields_every:
        writers["fields"] = output.FieldWriter(out, scene.name, fields_every, background=lead)
        if state is not None:  # resumed: keep the entries written before the stop
            pvd = out / "fields.pvd"
            step = int(state["step"])
            if pvd.exists():
                kept = [(t, f, int(f.rsplit("_", 1)[-1].split(".")[0])) for t, f in output.read_pvd(pvd)]
                kept = [k for k in kept if k[2] <= step]
                writers["fields"].entries = [(t, f) for t, f, _ in kept]
                writers["fields"].last = max((n for _, _, n in kept), default=None)
    if getattr(args, "animate", False):
        lo_hi = getattr(scene, "physical", None)
        writers["animation"] = output.Animator(scene.name, getattr(scene, "exact_pressure", None), lo_hi)
    return writers


def finish_output(writers, out, say) -> list:
    """Write the .pvd and the animation; the paths written."""
    written = []
    if "fields" in writers:
        pvd = writers["fields"].close()
        if pvd is not None:
            written.append(pvd)
    if "animation" in writers:
        written += writers["animation"].save(out)
    return written
