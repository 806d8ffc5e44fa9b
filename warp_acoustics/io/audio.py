"""WAV files of impulse responses: float32 samples at a stated rate, written and read with soundfile.

A WAV of subtype FLOAT holds IEEE float32 samples, so a response written and read back is the same float32
array (no quantisation, no clipping at 1); the rate is the file's integer sample rate, Hz.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from warp_acoustics.errors import ConfigError
from warp_acoustics.io import files


def check_rate(fs) -> int:
    """``fs`` as a whole number of samples per second >= 1 (a WAV's rate); ConfigError naming ``rir_fs``."""
    if isinstance(fs, (bool, np.bool_)) or not isinstance(fs, (int, np.integer, float)) or not np.isfinite(fs) \
            or fs < 1 or float(fs) != int(fs):
        raise ConfigError("rir_fs", f"must be a whole number of samples per second >= 1 (Hz), got {fs!r}")
    return int(fs)


def write_wav(path, samples, fs) -> Path:
    """Write ``samples`` (S,) or (S, channels) as float32 at ``fs`` Hz to ``path`` (atomically); return the path."""
    import soundfile

    fs = check_rate(fs)
    data = np.asarray(samples, dtype=np.float32)
    path = Path(path)
    with files.atomic_file(path, "wb") as f:
        soundfile.write(f, data, fs, subtype="FLOAT", format="WAV")
    return path


def read_wav(path) -> tuple:
    """(samples float32 (S,) or (S, channels), fs Hz int) of a WAV file."""
    import soundfile

    data, fs = soundfile.read(str(path), dtype="float32", always_2d=False)
    return data, int(fs)
