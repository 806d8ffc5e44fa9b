"""Writing results: ``result.npz`` with the fields, ``metrics.json`` with numbers, config and versions."""

from __future__ import annotations

import json
import math
import os
import platform
from pathlib import Path

import numpy as np

from .errors import ConfigError


def prepare_output_dir(path) -> Path:
    """Create ``path`` if needed and check that it is writable; ConfigError naming ``out`` if not."""
    p = Path(path)
    try:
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
    return obj


def write_json(path, data: dict) -> None:
    """Write ``data`` as indented standard JSON (non-finite numbers as null)."""
    tmp = Path(str(path) + ".tmp")
    tmp.write_text(json.dumps(_clean(data), indent=2, sort_keys=False) + "\n")
    os.replace(tmp, path)


def write_npz(path, **arrays) -> None:
    """Write arrays to ``path`` (compressed npz), atomically."""
    tmp = Path(str(path) + ".tmp.npz")
    np.savez_compressed(tmp, **arrays)
    os.replace(tmp, path)
