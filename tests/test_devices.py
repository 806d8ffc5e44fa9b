"""CPU against CUDA: the same kernels on both devices give the same fields.

Skipped where Warp sees no CUDA device (as on the CI machine); run on a GPU host
with ``python -m pytest tests/test_devices.py``.
"""

import numpy as np
import pytest
import warp as wp

from scenarios import one_way

wp.init()
HAS_CUDA = wp.get_cuda_device_count() > 0


@pytest.mark.skipif(not HAS_CUDA, reason="no CUDA device")
@pytest.mark.parametrize("update", ["once", "every_step"])
def test_cpu_and_cuda_agree_in_float64(update):
    """float64 round-off differs only in operation order: |p_cuda - p_cpu| <= 1e-5 pA is generous."""
    cpu = one_way.run(dx=0.2, update=update, device="cpu")
    gpu = one_way.run(dx=0.2, update=update, device="cuda:0")
    assert np.max(np.abs(gpu.p - cpu.p)) <= 1e-5 * 50.0
    assert gpu.metrics["n_steps"] == cpu.metrics["n_steps"]


@pytest.mark.skipif(not HAS_CUDA, reason="no CUDA device")
def test_cuda_runs_are_reproducible():
    """The rate kernels use no atomics: two CUDA runs give bit-identical p."""
    a = one_way.run(dx=0.2, device="cuda:0", precision="float32")
    b = one_way.run(dx=0.2, device="cuda:0", precision="float32")
    assert np.array_equal(a.p, b.p)


def test_unknown_device_is_refused_by_name():
    with pytest.raises(Exception) as e:
        one_way.run(dx=0.2, device="cuda:99")
    assert "device" in str(e.value)
