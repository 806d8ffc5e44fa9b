"""Test set-up: the repository root on sys.path, a quiet Warp, and the devices every device-agnostic test runs on.

``device`` (a fixture) is parametrised over every device Warp finds here, as
Warp's own suite does: "cpu" and each CUDA device (``wp.get_cuda_devices()``).
A test that takes it runs once per device; on a machine without a GPU only the
cpu parameter exists.
"""

import sys
from pathlib import Path

import pytest
import warp as wp

ROOT = str(Path(__file__).resolve().parents[1])
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

# no start-up banner or module-load lines in test output: Warp >= 1.20 prints them at log level
# INFO and below, older versions unless quiet is set
wp.config.quiet = True
wp.config.log_level = 30


def _devices():
    """["cpu", "cuda:0", ...]: Warp initialised without its "no CUDA driver" notice on CPU-only machines."""
    from warp_acoustics.cli import init_warp_quietly

    init_warp_quietly()
    return ["cpu"] + [str(d) for d in wp.get_cuda_devices()]


DEVICES = _devices()


@pytest.fixture(scope="module", params=DEVICES)
def device(request):
    """A Warp device name; the test runs once on each available device."""
    return request.param
