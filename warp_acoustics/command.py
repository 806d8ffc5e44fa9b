"""The ``warp-acoustics`` command: ``run``, ``scenes``, ``info``.

    warp-acoustics run one_way --out results/one_way        # a scene module, its flags after the name
    warp-acoustics run examples/one_way.toml --out DIR       # a scene file (io/scene_file.py)
    warp-acoustics scenes                                    # the scene modules, one line each
    warp-acoustics info                                      # versions, devices, kernel cache, optional tools

``run NAME`` runs ``scenarios/NAME.py`` exactly as ``python -m scenarios.NAME``
does (same flags, files and exit status); ``run FILE.toml`` reads the file and
runs it through the same command line, the file's [method] and [output] tables
giving the flags' defaults; a 2D/3D file's run takes ``--rir`` (its probes' room
impulse responses: scenes/room_response.py).
"""

from __future__ import annotations

import ast
import shlex
import sys
from pathlib import Path
from typing import Optional, Sequence

from warp_acoustics import _warp_init, cli
from warp_acoustics.cli import program  # noqa: F401 (this command as a shell types it: command.program too)

from warp_acoustics.scenes import field_scene, modal, room_response
from warp_acoustics.errors import ConfigError
from warp_acoustics.scenes.field_scene import FieldScene
from warp_acoustics.io.scene_file import load

USAGE = """usage: warp-acoustics run SCENE|FILE.toml [flags]   (flags: warp-acoustics run SCENE --help)
       warp-acoustics scenes
       warp-acoustics info"""


def usage() -> str:
    """:data:`USAGE` with the command spelled as this shell can type it again (:func:`program`)."""
    return USAGE.replace("warp-acoustics", program())


def _run_help() -> str:
    """The help of ``warp-acoustics run``: what it takes, and where each scene's flags are told."""
    names = ", ".join(n for n, _ in scene_modules())
    return (f"usage: {program()} run SCENE|FILE.toml [flags]\n\n"
            f"Run the scene module scenarios/SCENE.py (as python -m scenarios.SCENE does) or the scene file\n"
            f"FILE.toml (its [method] and [output] tables give the flags' defaults).\n\n"
            f"scenes: {names}\n"
            f"flags:  {program()} run SCENE --help   (or: {program()} run FILE.toml --help)")


def scene_modules() -> list:
    """[(name, first docstring line)] of the scene modules, read without importing them."""
    import scenarios

    out = []
    for folder in scenarios.__path__:
        for path in sorted(Path(folder).glob("*.py")):
            if path.name.startswith("_"):
                continue
            try:
                doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
            except (OSError, SyntaxError):
                doc = ""
            if "__main__" in path.read_text(encoding="utf-8"):
                out.append((path.stem, doc.splitlines()[0] if doc else ""))
    return out


def _scenes(argv) -> int:
    mods = scene_modules()
    width = max(len(n) for n, _ in mods)
    for name, line in mods:
        print(f"{name:<{width}}  {line}")
    return 0


def _info(argv) -> int:
    import platform

    import numpy as np

    _warp_init.init_quietly()
    import warp as wp

    print(f"warp-acoustics {__import__('warp_acoustics').__version__}, Python {platform.python_version()}, "
          f"warp {wp.__version__}, numpy {np.__version__}")
    for d in wp.get_devices():
        extra = f", {d.total_memory / 2**30:.1f} GiB" if d.is_cuda else ""
        print(f"device {d}: {d.name}{extra}")
    print(f"kernel cache: {wp.config.kernel_cache_dir}")
    for mod, what in (("meshio", "ParaView fields (--fields-every)"), ("imageio_ffmpeg", "MP4 with --animate"),
                      ("PIL", "GIF with --animate"), ("tqdm", "progress bars")):
        try:
            m = __import__(mod)
            print(f"{mod} {getattr(m, '__version__', '')}: {what}")
        except ImportError:
            print(f"{mod}: not installed ({what} unavailable)")
    return 0


def run_file(path: str, argv: Sequence[str], setup_only: bool = False):
    """Run the scene file ``path`` with the command-line flags ``argv`` (``setup_only``: return the
    (scene, config) it would run, nothing run)."""
    try:
        f = load(path)
    except ConfigError as e:
        print(f"error: {e.parameter}: {e.message}", file=sys.stderr)
        return cli.EXIT_BAD_INPUT
    method = {k: v for k, v in f.method.items() if k != "preset"}  # the file's [method]: as flags given
    if f.build is not None:  # a shaped room ([geometry]): filled at the run's spacing, its modes on --modes
        return _run_shaped(path, f, argv, method, setup_only)
    if isinstance(f.scene, FieldScene):  # a 2D/3D file: on the 2D/3D scenes' method
        kind, defaults = "field", dict(f.output, **f.method)
        method_defaults = dict(field_scene.METHOD_DEFAULTS)
        table = {f"{f.scene.box.dim}D": dict(field_scene.METHOD_DEFAULTS, **method)}
        held = {}
        code = cli.main(f.scene.name, f.description or f"the scene file {path}", room_response.add_flags,
                        lambda args, config: room_response.checked(args, config, f.scene, held), list(argv),
                        kind=kind, prog=f"{program()} run {shlex.quote(path)}", defaults=defaults,
                        method_defaults=method_defaults, method_table=table, setup_only=setup_only)
        return code if setup_only or code != cli.EXIT_OK else room_response.finish(held, f.scene.name)
    kind, defaults, method_defaults, table = "plane_wave", dict(f.method), None, {"1D": method}
    defaults.update(f.output)
    if f.scene.probes is not None:
        defaults.pop("probe_every", None)  # the file's probes carry their own
        defaults.pop("probe_method", None)
    return cli.main(f.scene.name, f.description or f"the scene file {path}", lambda parser: None,
                    lambda args, config: f.scene, list(argv), kind=kind, prog=f"{program()} run {shlex.quote(path)}",
                    defaults=defaults, method_defaults=method_defaults, method_table=table, setup_only=setup_only)


def _add_modes_flag(parser) -> None:
    g = parser.add_argument_group("modes (a [geometry] room)")
    g.add_argument("--modes", type=int, default=None, metavar="N",
                   help="measure the N lowest spectral lines of the room's probes and write them to metrics.json "
                        "(modes, and worst_mode_error_rel where the room's exact lines are known: scenes/modal.py)")
    g.add_argument("--t-end", type=float, default=None, metavar="S",
                   help="end time, s: the record the lines are measured from (default: the file's t_end)")


def _run_shaped(path: str, f, argv: Sequence[str], method: dict, setup_only: bool):
    """A [geometry] file: its scene built at the run's config; with ``--modes N`` its lowest N lines measured."""
    argv = list(argv)
    with_modes = any(a == "--modes" or a.startswith("--modes=") for a in argv)

    held = {}

    def build(args, config):
        if args.modes is not None and args.modes < 1:
            raise ConfigError("modes", f"must be an integer >= 1 (spectral lines to measure), got {args.modes}")
        return room_response.checked(args, config, f.build(config, n_modes=args.modes, t_end=args.t_end), held)

    def flags(parser):
        _add_modes_flag(parser)
        room_response.add_flags(parser)

    table = {f"{f.dim}D": dict(modal.METHOD_DEFAULTS, **method)}
    code = cli.main(f.name, f.description or f"the scene file {path}", flags, build, argv, kind="field",
                    prog=f"{program()} run {shlex.quote(path)}", defaults=dict(f.output, **f.method),
                    method_defaults=dict(modal.METHOD_DEFAULTS), method_table=table,
                    runner=modal.run_polygon_modes if with_modes else None, setup_only=setup_only)
    return code if setup_only or code != cli.EXIT_OK else room_response.finish(held, f.name)


def run_module(name: str, argv: Sequence[str]) -> int:
    """Run ``scenarios.<name>`` as ``python -m scenarios.<name> argv`` would."""
    import runpy

    names = [n for n, _ in scene_modules()]
    if name not in names:
        print(f"error: run: no scene {name!r} (not a .toml file either); scenes: {', '.join(names)}",
              file=sys.stderr)
        return 2
    old, module = sys.argv, sys.modules.pop(f"scenarios.{name}", None)  # run afresh as __main__, as -m does
    sys.argv = [f"python -m scenarios.{name}", *argv]
    try:
        runpy.run_module(f"scenarios.{name}", run_name="__main__", alter_sys=True)
    except SystemExit as e:
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
    finally:
        sys.argv = old
        if module is not None:
            sys.modules[f"scenarios.{name}"] = module
    return 0


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(usage() + "\n\n" + __doc__.split("\n\n")[2])
        return 0 if argv else 2
    cmd, rest = argv[0], argv[1:]
    if cmd == "scenes":
        return _scenes(rest)
    if cmd == "info":
        return _info(rest)
    if cmd == "run":
        if not rest:
            print(f"error: run: name a scene or a .toml file\n{usage()}", file=sys.stderr)
            return 2
        target = rest[0]
        if target in ("-h", "--help", "help"):
            print(_run_help())
            return 0
        if target.endswith(".toml") or Path(target).is_file():
            return run_file(target, rest[1:])
        return run_module(target, rest[1:])
    print(f"error: unknown command {cmd!r}; commands: run, scenes, info\n{usage()}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
