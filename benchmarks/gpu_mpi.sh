#!/usr/bin/env bash
# The MPI path on a CUDA machine: ranks on GPUs with the halo staged through pinned host buffers.
# On a one-GPU host every rank shares cuda:0 (parallel/distributed.py maps local rank modulo the GPUs), which
# checks the staging path and the bit-identity; on a multi-GPU host it is one rank per GPU.
# Needs mpi4py and an MPI (the mpich wheel) importable. Results go to ${1:-results/gpu_mpi}.
# SECTIONS picks what runs (default both): "1d" the one-way scene's identity and throughput on 1-3 ranks;
# "nd" the 2D/3D periodic pulse on 1 and 2 ranks (benchmarks.distributed_scaling --nd --device cuda:
# identity checked by it, the staged exchange's seconds per rank); ND_ARGS replaces its sizes and steps.
#   COMMIT=$(git rev-parse --short HEAD) bash benchmarks/gpu_mpi.sh results/gpu_mpi
set -uo pipefail
out=${1:-results/gpu_mpi}
mkdir -p "$out"
export PYTHONUNBUFFERED=1
export COMMIT=${COMMIT:-$(git rev-parse --short HEAD 2>/dev/null || echo unknown)}
# MPIEXEC may carry flags, e.g. "mpiexec --allow-run-as-root --oversubscribe" for Open MPI as root
MPIEXEC=${MPIEXEC:-mpiexec}
export MPIEXEC
SECTIONS=${SECTIONS:-1d nd}
ND_ARGS=${ND_ARGS:---n2 4e6 --n3 1e6 --steps 100 --repeats 3}
{ echo "commit: $COMMIT"; echo "host: $(hostname)"; nvidia-smi --query-gpu=name,memory.total --format=csv,noheader
  python3 -c "from mpi4py import MPI; print(MPI.Get_library_version().splitlines()[0])"; } | tee "$out/device.txt"
if [[ " $SECTIONS " == *" 1d "* ]]; then
for prec in float64 float32; do
  for n in 1 2 3; do
    # the default one-way scene at a finer spacing: 1.8e4 particles, 6800 steps
    $MPIEXEC -n $n python3 -m scenarios.one_way --device cuda --precision $prec --dx 0.005 --quiet --no-figures \
      --out "$out/one_way_${prec}_n$n" > "$out/one_way_${prec}_n$n.log" 2>&1
    echo "one_way $prec ranks=$n rc=$?"
  done
  for n in 2 3; do
    if [[ ! -f "$out/one_way_${prec}_n1/result.npz" || ! -f "$out/one_way_${prec}_n$n/result.npz" ]]; then
      echo "one_way $prec: no result.npz to compare (see the .log files)"
    elif cmp -s "$out/one_way_${prec}_n1/result.npz" "$out/one_way_${prec}_n$n/result.npz"; then
      echo "one_way $prec: result.npz of $n ranks == 1 rank (bytes)"
    else
      echo "one_way $prec: result.npz of $n ranks DIFFERS from 1 rank"
    fi
  done
done 2>&1 | tee "$out/identity.txt"
fi
python3 - "$out" <<'PY' | tee "$out/throughput.txt"
import json, sys, pathlib
for m in sorted(pathlib.Path(sys.argv[1]).glob("one_way_*/metrics.json")):
    d = json.loads(m.read_text())
    print(m.parent.name, "ranks", d.get("ranks", 1), "N", d.get("n_particles"),
          "particle_steps_per_s %.3g" % d.get("particle_steps_per_s", float("nan")), "wall_s %.3g" % d.get("wall_time_s", 0))
PY
if [[ " $SECTIONS " == *" nd "* ]]; then
  # shellcheck disable=SC2086
  python3 -m benchmarks.distributed_scaling --nd --device cuda $ND_ARGS --out "$out/nd" --figure "$out/nd" 2>&1 \
    | tee "$out/nd.txt"
fi
