"""Writing results: ``result.npz`` with the fields, ``metrics.json`` with numbers, config and versions.

Every file is written atomically: into a temporary file in the same folder,
flushed to disk, then renamed over the target, so that a crash or a kill never
leaves a half-written file behind (only, at worst, a stray ``.*.tmp``).
``result.npz`` is written with fixed zip timestamps, so that equal fields give
byte-identical files. Checkpoints (:func:`write_checkpoint`) are an npz of plain
arrays plus a JSON file; they are read back with ``allow_pickle=False``.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import platform
import tempfile
import zipfile
from pathlib import Path

import numpy as np

from warp_acoustics.errors import ConfigError

CHECKPOINT_JSON = "checkpoint.json"
CHECKPOINT_FORMAT = 1


def _writable_ancestor(p: Path) -> Path:
    """The nearest existing folder at or above ``p`` (ConfigError naming ``out`` if that is a file)."""
    q = p
    while not q.exists():
        if q.parent == q:
            break
        q = q.parent
    if not q.is_dir():
        raise ConfigError("out", f"cannot write to {str(p)!r}: {str(q)!r} is not a folder")
    return q


def check_output_dir(path) -> Path:
    """Check that ``path`` exists as a writable folder or could be created: by writing there, and removing what it
    wrote (a file, and the folders it made); nothing is left.

    ConfigError naming ``out`` if not. A refused run then leaves no empty folder behind.
    """
    p = Path(path)
    q = _writable_ancestor(p)
    if not os.access(q, os.W_OK | os.X_OK):
        raise ConfigError("out", f"cannot write to {str(p)!r}: {str(q)!r} is not writable")
    made = []  # access() says yes to root everywhere (/proc too): create the folders and a file, then undo it
    try:
        for folder in reversed([p, *p.parents][:len(p.relative_to(q).parts)]):
            folder.mkdir()
            made.append(folder)
        probe = p / ".write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        where = f" ({e.filename})" if e.filename else ""
        raise ConfigError("out", f"cannot write to {str(p)!r}: {e.strerror or e}{where}") from None
    finally:
        for folder in reversed(made):
            try:
                folder.rmdir()
            except OSError:
                pass
    return p


def prepare_output_dir(path) -> Path:
    """Create ``path`` if needed and check that it is writable; ConfigError naming ``out`` if not."""
    p = Path(path)
    try:
        _writable_ancestor(p)
        p.mkdir(parents=True, exist_ok=True)
        probe = p / ".write_test"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise ConfigError("out", f"cannot write to {str(p)!r}: {e.strerror or e}") from None
    return p


def versions() -> dict:
    """Versions of the software that produced a result."""
    import warp as wp

    return {"warp": wp.__version__, "numpy": np.__version__, "python": platform.python_version(),
            "platform": platform.platform()}


def _clean(obj):
    # JSON has no NaN/inf: write them as null so the file stays standard.
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


@contextlib.contextmanager
def atomic_file(path, mode: str = "wb"):
    """Open a temporary file beside ``path``; on success flush, fsync and rename it to ``path``.

    On an exception the temporary file is removed and ``path`` is left as it was. A ``path``
    that exists and is not a regular file (``/dev/null``, a named pipe) is written in place:
    renaming onto it would replace the device or pipe with a plain file. The file gets the
    mode a plain ``open`` would give it (0666 less the umask), not the temporary file's 0600.
    """
    path = Path(path)
    if path.exists() and not path.is_file() and not path.is_dir():
        with open(path, mode) as f:
            yield f
        return
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(fd, mode) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_json(path, data: dict) -> None:
    """Write ``data`` as indented standard JSON (non-finite numbers as null), atomically."""
    with atomic_file(path, "w") as f:
        f.write(json.dumps(_clean(data), indent=2, sort_keys=False) + "\n")


def write_npz(path, **arrays) -> None:
    """Write arrays to ``path`` (compressed npz, no pickled objects), atomically and reproducibly.

    Entries carry a fixed time stamp, so equal arrays give byte-identical files.
    """
    with atomic_file(path, "wb") as f:
        with zipfile.ZipFile(f, "w", compression=zipfile.ZIP_DEFLATED) as z:
            for name, a in arrays.items():
                info = zipfile.ZipInfo(f"{name}.npy", date_time=(1980, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                with z.open(info, "w", force_zip64=True) as entry:
                    np.lib.format.write_array(entry, np.asanyarray(a), allow_pickle=False)


def _sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def write_checkpoint(out_dir, arrays: dict, meta: dict) -> Path:
    """Write ``checkpoint_<step>.npz`` (the arrays) and then ``checkpoint.json`` (``meta`` + its name and hash).

    The JSON is renamed into place last and names the npz it belongs to, so at
    every moment checkpoint.json points to a complete npz; the previous npz is
    deleted only afterwards.
    """
    out = prepare_output_dir(out_dir)
    step = int(meta["step"])
    name = f"checkpoint_{step:09d}.npz"
    write_npz(out / name, **arrays)
    old = None
    if (out / CHECKPOINT_JSON).exists():
        with contextlib.suppress(Exception):
            old = json.loads((out / CHECKPOINT_JSON).read_text()).get("arrays")
    write_json(out / CHECKPOINT_JSON, dict(meta, format=CHECKPOINT_FORMAT, arrays=name, sha256=_sha256(out / name)))
    if isinstance(old, str) and old != name and Path(old).name == old and old.startswith("checkpoint_"):
        with contextlib.suppress(OSError):
            (out / old).unlink()
    return out / CHECKPOINT_JSON


def read_checkpoint(folder) -> tuple:
    """(meta, arrays) of the checkpoint in ``folder``; ConfigError naming ``resume``, the file and the fault."""
    folder = Path(folder)
    jpath = folder / CHECKPOINT_JSON

    def bad(path, what):
        return ConfigError("resume", f"{path}: {what}")

    if not folder.is_dir():
        raise bad(folder, "no such folder")
    if not jpath.is_file():
        raise bad(jpath, "no checkpoint here (run with --checkpoint-every STEPS to write one)")
    try:
        meta = json.loads(jpath.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise bad(jpath, f"not a readable JSON file ({type(e).__name__}: {e})") from None
    if not isinstance(meta, dict) or meta.get("format") != CHECKPOINT_FORMAT:
        raise bad(jpath, f"not a checkpoint of format {CHECKPOINT_FORMAT}")
    name = meta.get("arrays")
    if not isinstance(name, str) or Path(name).name != name or not name.endswith(".npz"):
        raise bad(jpath, f"names no arrays file in this folder (arrays = {name!r})")
    npath = folder / name
    if not npath.is_file():
        raise bad(npath, "missing (checkpoint.json refers to it)")
    if _sha256(npath) != meta.get("sha256"):
        raise bad(npath, "does not match the hash recorded in checkpoint.json (truncated or changed)")
    try:
        with np.load(npath, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as e:
        raise bad(npath, f"not a readable npz of plain arrays ({type(e).__name__}: {e})") from None
    return meta, arrays


def remove_checkpoint(folder) -> None:
    """Delete the checkpoint files in ``folder`` (once the run they belong to is complete)."""
    folder = Path(folder)
    for f in [folder / CHECKPOINT_JSON] + sorted(folder.glob("checkpoint_*.npz")):
        with contextlib.suppress(OSError):
            f.unlink()
