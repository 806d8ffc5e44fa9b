"""Start Warp without printing: a library that is imported prints nothing unless asked.

Warp prints a banner and one line per module load at its default log level
(INFO), and its native library writes "Could not find or load the NVIDIA CUDA
driver" to stderr on a machine without a driver, which a CPU run does not need
(``--device cuda`` there fails with the solver's own one-line error). On import,
warp_acoustics lowers Warp's log level to warnings (unless it was changed
already) and initialises Warp with that one notice filtered out of stderr;
everything else the native library writes is passed on. To see Warp's messages
again: ``warp.config.log_level = warp.LOG_INFO`` after importing warp_acoustics.
"""

from __future__ import annotations

import os
import sys
import tempfile

_DRIVER_NOTICE = "Could not find or load the NVIDIA CUDA driver"


def init_quietly() -> None:
    """wp.init() with Warp's info messages off and the no-driver notice dropped from stderr."""
    import warp as wp

    if wp.config.log_level == wp.LOG_INFO:  # Warp's default: nobody asked for its messages
        wp.config.log_level = wp.LOG_WARNING
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError, AttributeError):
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
        if line.strip() and _DRIVER_NOTICE not in line:
            print(line, file=sys.stderr)
