#!/usr/bin/env bash
# Everything measured on a CUDA machine, in one go: device tests, CPU-vs-GPU agreement of both
# scenes, and the throughput benchmark on the GPU. Results go to ${1:-results/gpu}.
#   bash benchmarks/gpu_suite.sh results/gpu
set -uo pipefail
out=${1:-results/gpu}
mkdir -p "$out"
export PYTHONUNBUFFERED=1
python3 -c 'import warp as wp; wp.init(); d = wp.get_device("cuda:0"); print("device:", d.name, "arch", d.arch, "warp", wp.__version__)' 2>&1 | tee "$out/device.txt"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader >> "$out/device.txt" 2>&1
python3 -m pytest -p no:cacheprovider tests/test_devices.py tests/test_reference.py tests/test_one_way.py 2>&1 | tail -4 | tee "$out/pytest.txt"
python3 -m benchmarks.cpu_gpu_agreement --device cuda:0 --out "$out" 2>&1 | tee "$out/agreement.txt"
python3 -m benchmarks.step_breakdown --device cuda:0 --n 1e3 1e4 1e5 1e6 1e7 --out "$out" 2>&1 | tee "$out/breakdown.txt"
python3 -m benchmarks.performance --device cuda:0 --methods fast hashgrid allpairs \
  --n 1e3 1e4 1e5 1e6 1e7 3e7 --repeats 5 --target-seconds 0.2 --max-seconds 20 --out "$out" 2>&1 | tee "$out/performance.txt"
