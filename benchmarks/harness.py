"""What every benchmark script shares: its command line, its output folders and the header of its JSON.

A script builds its parser with :func:`parser` (the flags it shares with the
others: ``--out``, ``--device``, ``--precision``, ``--quick``, ``--replot``, each
only where the script has it, with the script's own default), runs under
:func:`main` (bad input, such as an unknown device or an unwritable folder, ends
in one line naming the flag and exit status 2, not a traceback), creates its
folders with :func:`output_dir` and writes through :func:`write_json`,
:func:`write_text` and :func:`save_figure`, which write atomically (a temporary
file renamed into place: warp_acoustics.io.files) and put :func:`header` first in
every JSON: commit, date, command line, device, precision, Warp/NumPy/Python
versions, CPU count and load average, so that a file says what produced it.

Benchmarks run from the repository root (``python -m benchmarks.NAME``); tests
never import them. With no flags a benchmark writes under ``results/NAME/`` (ignored by git): the
tracked files of docs/data and docs/figures are rewritten only where a command names them
(``--out docs/data``, ``--data docs/data/...``, ``--figure docs/figures/...``), as the docs' commands do.
"""

from __future__ import annotations

import argparse
import os
import platform
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable, Optional, Sequence

from warp_acoustics.io import files
from warp_acoustics.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
PRECISIONS = ("float32", "float64")


def parser(name: str, doc: str, *, out: Optional[str] = None, device: Optional[str] = None,
           precision=None, quick: Optional[str] = None, replot: Optional[str] = None,
           replot_path: bool = False) -> argparse.ArgumentParser:
    """The parser of ``python -m benchmarks.NAME`` (``name``: the script's module name, e.g. ``"performance"``).

    Each shared flag is added only when its default (``out``, ``device``, ``precision``)
    or help text (``quick``, ``replot``) is given. ``precision`` given as a list takes
    several values; ``replot_path`` makes ``--replot`` take a JSON file instead of a flag.
    """
    prog = f"python -m {name}" if name.startswith("benchmarks.") else f"python -m benchmarks.{name}"
    ap = argparse.ArgumentParser(prog=prog, description=(doc or "").strip().splitlines()[0] if doc else None)
    if out is not None:
        ap.add_argument("--out", default=out, help="output folder (default %(default)s)")
    if device is not None:
        ap.add_argument("--device", default=device, help="Warp device: cpu, cuda, cuda:N (default %(default)s)")
    if precision is not None:
        many = isinstance(precision, (list, tuple))
        ap.add_argument("--precision", default=list(precision) if many else precision, choices=PRECISIONS,
                        nargs="+" if many else None, help="floating-point precision of the state (default %(default)s)")
    if quick is not None:
        ap.add_argument("--quick", action="store_true", help=quick)
    if replot is not None:
        if replot_path:
            ap.add_argument("--replot", default=None, metavar="JSON", help=replot)
        else:
            ap.add_argument("--replot", action="store_true", help=replot)
    return ap


def quiet_warp():
    """Import Warp without its banner and module-load lines; return the module."""
    import warp as wp

    wp.config.quiet = True
    wp.config.log_level = 30
    return wp


def check_device(device: str) -> str:
    """``device`` if Warp has it here, else ConfigError naming ``--device`` (one line from :func:`main`)."""
    from warp_acoustics.model.config import resolve_device

    quiet_warp()
    try:
        resolve_device(device)
    except ConfigError as e:
        raise ConfigError("--device", e.message) from None
    return device


def main(run: Callable[[Optional[Sequence[str]]], int], argv: Optional[Sequence[str]] = None) -> int:
    """``run(argv)``, with a ConfigError turned into one line ``error: PARAMETER: message`` and exit status 2."""
    try:
        return run(argv)
    except ConfigError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2


def output_dir(path) -> Path:
    """Create the folder ``path`` if needed and check it is writable (ConfigError naming ``--out`` if not)."""
    try:
        return files.prepare_output_dir(path)
    except ConfigError as e:
        raise ConfigError("--out", e.message) from None


def commit() -> str:
    """The commit of the checkout (``COMMIT`` from the environment first), with ``+uncommitted`` if it is dirty."""
    if os.environ.get("COMMIT"):
        return os.environ["COMMIT"]
    try:
        head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                              check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT,
                               capture_output=True, text=True).stdout.strip()
        return head + ("+uncommitted" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def command(name: str, argv: Optional[Sequence[str]] = None) -> str:
    """The command line that ran ``name``: ``python -m benchmarks.NAME ARGS`` (``sys.argv`` when ``argv`` is None)."""
    args = list(sys.argv[1:] if argv is None else argv)
    mod = name if name.startswith("benchmarks.") else f"benchmarks.{name}"
    return " ".join(["python", "-m", mod] + [shlex.quote(str(a)) for a in args])


def device_name(device: str) -> str:
    """``cuda:0 (NVIDIA H100 80GB HBM3)`` or ``cpu (the processor's model)``."""
    wp = quiet_warp()
    try:
        d = wp.get_device(device)
    except Exception:  # noqa: BLE001 - an unknown device is reported by name
        return str(device)
    label = d.name
    if not d.is_cuda:
        try:
            with open("/proc/cpuinfo") as f:
                label = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
        except (OSError, StopIteration):
            label = platform.processor() or platform.machine()
    return f"{d} ({label})"


def header(name: str, argv: Optional[Sequence[str]] = None, device: Optional[str] = "cpu",
           precision=None) -> dict:
    """What every JSON starts with: commit, date, command, device, precision, versions, CPU count, load."""
    try:
        load = list(os.getloadavg())
    except OSError:
        load = None
    return {"commit": commit(), "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "command": command(name, argv),
            "device": device_name(device) if device else None, "precision": precision,
            **files.versions(), "cpu_count": os.cpu_count(), "load_average": load, "host": platform.node()}


def _readable(path: Path) -> Path:
    """Give a file written through a temporary file (mode 0600) the mode a plain open() would have."""
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(path, 0o666 & ~mask)
    return path


def write_json(path, data: dict, head: dict) -> Path:
    """Write ``{"header": head, **data}`` to ``path`` atomically (its folder created); return the path."""
    path = Path(path)
    output_dir(path.parent)
    files.write_json(path, {"header": head, **data})
    return _readable(path)


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (its folder created)."""
    path = Path(path)
    output_dir(path.parent)
    with files.atomic_file(path, "w") as f:
        f.write(text)
    return _readable(path)


def save_figure(fig, path, dpi: int = 130) -> Path:
    """Save a matplotlib figure to ``path`` atomically (its folder created) and close it."""
    import matplotlib.pyplot as plt

    path = Path(path)
    output_dir(path.parent)
    with files.atomic_file(path, "wb") as f:
        fig.savefig(f, format=path.suffix.lstrip(".") or "png", dpi=dpi)
    plt.close(fig)
    return _readable(path)


def pyplot():
    """matplotlib.pyplot on the file-only Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def of(data: dict, key: str, default=None):
    """``key`` of a JSON's header, or of an older file's ``meta`` block or top level (files written before it)."""
    for block in (data.get("header"), data.get("meta"), data):
        if isinstance(block, dict) and key in block:
            return block[key]
    return default


def mpiexec() -> str:
    """The launcher: $MPIEXEC (may carry flags, e.g. Open MPI's as root), else the mpich wheel's, else PATH's."""
    if os.environ.get("MPIEXEC"):
        return os.environ["MPIEXEC"]
    here = Path(sys.executable).parent / "mpiexec"
    found = str(here) if here.exists() else shutil.which("mpiexec")
    if not found:
        sys.exit("error: no mpiexec: install the extra, pip install -e '.[mpi]'")
    return found
