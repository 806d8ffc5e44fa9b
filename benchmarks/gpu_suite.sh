#!/usr/bin/env bash
# Everything measured on a CUDA machine, in one go: the test suite on every device (CPU and CUDA),
# CPU-vs-GPU agreement of both scenes, the step breakdown and the throughput benchmark on the GPU.
# Results go to ${1:-results/gpu}; device.txt and the head of each text file record the commit,
# the host and the command, so that the files say what they measured.
#   bash benchmarks/gpu_suite.sh results/gpu
set -uo pipefail
out=${1:-results/gpu}
mkdir -p "$out"
export PYTHONUNBUFFERED=1
commit=$(git rev-parse HEAD 2>/dev/null || echo unknown)
dirty=$(git status --porcelain --untracked-files=no 2>/dev/null | head -1)
{
  echo "commit: $commit${dirty:+ (with uncommitted changes)}"
  echo "host: $(hostname)"
  python3 -c 'import warp as wp; wp.init(); d = wp.get_device("cuda:0"); print("device:", d.name, "arch", d.arch, "warp", wp.__version__)' 2>&1
  nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv,noheader 2>&1
} | tee "$out/device.txt"
run() {  # run NAME CMD...: the command's output in $out/NAME, after a header naming it, the commit and the host
  local name=$1; shift
  { echo "# $* (commit $commit, host $(hostname))"; "$@" 2>&1; } | tee "$out/$name"
}
run pytest.txt python3 -m pytest -p no:cacheprovider -q
run agreement.txt python3 -m benchmarks.cpu_gpu_agreement --device cuda:0 --out "$out"
run breakdown.txt python3 -m benchmarks.step_breakdown --device cuda:0 --n 1e3 1e4 1e5 1e6 1e7 --out "$out"
run performance.txt python3 -m benchmarks.performance --device cuda:0 --methods fast hashgrid allpairs \
  --n 1e3 1e4 1e5 1e6 1e7 3e7 --repeats 5 --target-seconds 0.2 --max-seconds 20 --out "$out"
