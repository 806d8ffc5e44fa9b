#!/usr/bin/env bash
# The 2D/3D measurements on a CUDA machine, in one go: throughput of the lattice and CSR structures
# against N in float32 and float64, CPU-vs-GPU agreement of the 2D/3D pulse, and the test suite on
# every device. Results go to ${1:-results/gpu_nd}; every JSON records the commit (COMMIT, or git),
# the device and the command.
#   COMMIT=$(git rev-parse --short HEAD) bash benchmarks/gpu_nd.sh results/gpu_nd
set -uo pipefail
out=${1:-results/gpu_nd}
mkdir -p "$out"
export PYTHONUNBUFFERED=1
export COMMIT=${COMMIT:-$(git rev-parse --short HEAD 2>/dev/null || echo unknown)}
{ echo "commit: $COMMIT"; echo "host: $(hostname)"; nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader; } \
  | tee "$out/device.txt"
python3 -m benchmarks.performance_nd --device cuda:0 --precision float32 --out "$out/float32" \
  --sizes-2d 1000,3162,4472 --sizes-3d 100,216,271 --steps 20 --repeats 3 --numpy-max 0 2>&1 | tee "$out/performance_float32.txt"
python3 -m benchmarks.performance_nd --device cuda:0 --precision float64 --out "$out/float64" \
  --sizes-2d 1000,3162 --sizes-3d 100,216 --steps 20 --repeats 3 --numpy-max 0 2>&1 | tee "$out/performance_float64.txt"
python3 -m benchmarks.cpu_gpu_agreement --device cuda:0 --scenes periodic_pulse_2d periodic_pulse_3d --out "$out" 2>&1 \
  | tee "$out/agreement.txt"
if python3 -c "import pytest" 2>/dev/null; then
  { echo "# python3 -m pytest -q -p no:cacheprovider (commit $COMMIT, host $(hostname))"
    python3 -m pytest -q -p no:cacheprovider 2>&1 | tail -15; } | tee "$out/pytest.txt"
fi
