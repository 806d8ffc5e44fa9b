"""Runs on several MPI ranks (the scenes on ranks.DistributedSimulation, warp_acoustics/parallel/distributed.py's
world, agree and abort) against the single process.

Each test starts the real command line under ``mpiexec -n R`` in a subprocess
with a timeout, and compares its result.npz, bit for bit, with the same command
run in this process. Skipped, with the reason, where mpi4py or mpiexec (the
``[mpi]`` extra) is missing. The ranks oversubscribe this machine's cores.
"""

import importlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import DEVICES
from warp_acoustics import cli
from warp_acoustics.parallel import distributed

ROOT = Path(__file__).resolve().parents[1]


def _mpiexec():
    here = Path(sys.executable).parent / "mpiexec"  # the mpich wheel's, next to this interpreter
    return str(here) if here.exists() else shutil.which("mpiexec")


try:
    import mpi4py  # noqa: F401
    MISSING = None if _mpiexec() else "no mpiexec found (install the extra: pip install -e '.[mpi]')"
except ImportError:
    MISSING = "mpi4py is not installed (install the extra: pip install -e '.[mpi]')"

pytestmark = pytest.mark.skipif(MISSING is not None, reason=MISSING or "")
TIMEOUT = 120  # s: a hang fails the test instead of the suite


def _env():
    env = dict(os.environ)
    for name in (*distributed.LAUNCHER_SIZE, *distributed.LAUNCHER_RANK):
        env.pop(name, None)
    return env


def _ours(stderr: str) -> list:
    """The lines the program wrote to stderr: Open MPI's mpiexec appends its own report (a block between lines
    of dashes) after a rank's non-zero exit, which MPICH's does not."""
    return stderr.split("\n" + "-" * 20)[0].strip().splitlines()


def _mpi(n, scene, args, **kw):
    cmd = [_mpiexec(), "-n", str(n), sys.executable, "-m", f"scenarios.{scene}", *args]
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=TIMEOUT, env=_env(), **kw)


def _single(scene, args, out):
    mod = importlib.import_module(f"scenarios.{scene}")
    rc = cli.main(mod.NAME, "single process", mod.add_arguments, mod.build,
                  argv=[*args, "--out", str(out), "--no-figures", "--quiet"])
    assert rc == 0
    return np.load(out / "result.npz")


def _same(a, b):
    assert sorted(a.files) == sorted(b.files)
    for k in a.files:
        assert a[k].dtype == b[k].dtype and a[k].shape == b[k].shape, k
        assert a[k].tobytes() == b[k].tobytes(), f"{k} differs"


CASES = [
    ("one_way", [], 2),
    ("one_way", [], 3),
    ("counter_propagating", [], 2),  # transparent zones: relaxed particles on both end ranks
    ("counter_propagating", [], 3),
    ("one_way", ["--preset", "accurate"], 2),  # gradient correction, linear rates
    ("one_way", ["--correction", "kgc", "--formulation", "linear", "--diffusion", "0.1"], 3),  # Antuono's G_j
    ("counter_propagating", ["--zones", "driven", "--diffusion", "0.1", "--diffusion-form", "molteni"], 2),
    ("tube_reflection", [], 2),  # a rigid wall's ghosts
    ("one_way", ["--end", "absorbing", "--t-end", "0.3", "--precision", "float32"], 2),  # a layer, float32
]


@pytest.mark.parametrize("scene, args, ranks", CASES, ids=[f"{s}{''.join(a)}-{r}" for s, a, r in CASES])
def test_ranks_give_the_single_process_result_bit_for_bit(tmp_path, scene, args, ranks):
    ref = _single(scene, args, tmp_path / "one")
    proc = _mpi(ranks, scene, [*args, "--out", str(tmp_path / "many"), "--no-figures", "--quiet"])
    assert proc.returncode == 0, proc.stderr
    _same(ref, np.load(tmp_path / "many" / "result.npz"))
    assert json.loads((tmp_path / "many" / "metrics.json").read_text())["ranks"] == ranks
    assert json.loads((tmp_path / "one" / "metrics.json").read_text())["ranks"] == 1


# a scene's command line with every rank's halo exchange staged (device and host buffers), as on a GPU
STAGED = r"""
import functools, runpy, sys
from warp_acoustics.parallel import halo
halo.Halo.__init__ = functools.partialmethod(halo.Halo.__init__, staged=True)
scene = sys.argv.pop(1)
sys.argv[0] = scene
runpy.run_module("scenarios." + scene, run_name="__main__", alter_sys=True)
"""


def test_the_staged_exchange_on_cpu_ranks_gives_the_single_process_result_bit_for_bit(tmp_path):
    """The 1D scene's slabs (DistributedSimulation at d = 1) with their halo through halo.Halo's staged path (kernels
    gather and scatter the index runs, host buffers in between) on 3 CPU ranks, the middle one with a peer on
    each side, Antuono's diffusion reading the halo's outer half (G_j): the single process's result, bit
    for bit."""
    args = ["--correction", "kgc", "--diffusion", "0.1", "--dx", "0.1"]
    ref = _single("one_way", args, tmp_path / "one")
    cmd = [_mpiexec(), "-n", "3", sys.executable, "-c", STAGED, "one_way", *args, "--out", str(tmp_path / "many"),
           "--no-figures", "--quiet"]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=TIMEOUT, env=_env())
    assert proc.returncode == 0, proc.stderr
    _same(ref, np.load(tmp_path / "many" / "result.npz"))
    assert json.loads((tmp_path / "many" / "metrics.json").read_text())["ranks"] == 3


CUDA = [d for d in DEVICES if d.startswith("cuda")]


@pytest.mark.skipif(not CUDA, reason="no CUDA device here")
@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_cuda_ranks_give_the_single_process_cuda_result_bit_for_bit(tmp_path, precision):
    """2 ranks on this node's GPUs (sharing one where there is one), the halo staged through pinned host buffers."""
    args = ["--device", "cuda", "--precision", precision, "--dx", "0.005"]
    ref = _single("one_way", args, tmp_path / "one")
    proc = _mpi(2, "one_way", [*args, "--out", str(tmp_path / "many"), "--no-figures", "--quiet"])
    assert proc.returncode == 0, proc.stderr
    _same(ref, np.load(tmp_path / "many" / "result.npz"))
    metrics = json.loads((tmp_path / "many" / "metrics.json").read_text())
    assert metrics["ranks"] == 2 and metrics["device"].startswith("cuda")


def test_slabs_narrower_than_a_kernel_support_give_the_single_process_result(tmp_path):
    """11 particles on 3 ranks: each slab (3 or 4 particles) is narrower than the halo it needs (one kernel
    support, 4 spacings, each side), so the middle rank's halo reaches past its neighbours' slabs."""
    args = ["--length", "0.5", "--x-min", "-0.5", "--t-end", "0.001", "--dx", "0.1"]
    ref = _single("one_way", args, tmp_path / "one")
    proc = _mpi(3, "one_way", [*args, "--out", str(tmp_path / "many"), "--no-figures", "--quiet"])
    assert proc.returncode == 0, proc.stderr
    _same(ref, np.load(tmp_path / "many" / "result.npz"))


@pytest.mark.parametrize("args, ranks, says", [
    (["--dx", "-1"], 2, "error: --dx: must be a finite number > 0"),
    (["--probes", "1;100"], 2, "error: --probes: probe 2 at (100) m lies outside the domain"),
])
def test_bad_input_is_one_line_from_rank_0_and_a_nonzero_exit(tmp_path, args, ranks, says):
    proc = _mpi(ranks, "one_way", [*args, "--out", str(tmp_path / "out"), "--quiet"])
    assert proc.returncode == 2
    lines = _ours(proc.stderr)
    assert len(lines) == 1 and lines[0].startswith(says), proc.stderr
    assert not (tmp_path / "out").exists()


def _ranks_of(proc, n, timeout=60.0):
    """{rank: pid} of the python processes mpiexec started (read from their PMI_RANK, MPICH's, or
    OMPI_COMM_WORLD_RANK, Open MPI's)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        found = {}
        for pid in os.listdir("/proc"):
            if not pid.isdigit():
                continue
            try:
                env = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
            except OSError:
                continue
            if b"scenarios.counter_propagating" in cmd:
                tag = f"--out\0{proc.args[-1]}".encode()
                if tag in cmd:
                    for e in env:
                        for name in distributed.LAUNCHER_RANK:
                            if e.startswith(name.encode() + b"="):
                                found[int(e[len(name) + 1:])] = int(pid)
        if len(found) == n:
            return found
        time.sleep(0.1)
    raise AssertionError("the ranks did not start")


def _long(out):
    cmd = [_mpiexec(), "-n", "2", sys.executable, "-m", "scenarios.counter_propagating", "--t-end", "1.5",
           "--no-figures", "--out", str(out)]
    return subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())


def _wait_for_start_line(proc):
    for line in proc.stdout:  # rank 0 says the start line once every rank is past its set-up
        if "MPI ranks" in line:
            time.sleep(0.5)
            return
    raise AssertionError("no start line")


def test_sigterm_to_one_rank_stops_all_at_a_check_and_resumes_bit_identically(tmp_path):
    ref = _single("counter_propagating", ["--t-end", "1.5"], tmp_path / "one")
    out = tmp_path / "many"
    proc = _long(out)
    try:
        _wait_for_start_line(proc)
        os.kill(_ranks_of(proc, 2)[1], signal.SIGTERM)  # rank 1 only: rank 0 hears of it at the next check
        _, err = proc.communicate(timeout=TIMEOUT)
    finally:
        proc.kill()
    assert proc.returncode == 4, err
    assert "interrupted by SIGTERM" in err and len(_ours(err)) == 1, err
    assert (out / "checkpoint.json").exists()
    alone = tmp_path / "alone"
    shutil.copytree(out, alone)
    resumed = _mpi(2, "counter_propagating", ["--resume", str(out), "--quiet"])
    assert resumed.returncode == 0, resumed.stderr
    _same(ref, np.load(out / "result.npz"))
    mod = importlib.import_module("scenarios.counter_propagating")  # the 2 ranks' checkpoint, one process
    assert cli.main(mod.NAME, "single", mod.add_arguments, mod.build, argv=["--resume", str(alone), "--quiet"]) == 0
    _same(ref, np.load(alone / "result.npz"))


def test_divergence_stops_every_rank_at_the_same_check_with_the_single_process_partial_result(tmp_path):
    args = ["--cfl", "2.2", "--allow-unstable"]  # above the leapfrog limit 1.93: blows up within 12 steps
    mod = importlib.import_module("scenarios.one_way")
    assert cli.main(mod.NAME, "single", mod.add_arguments, mod.build,
                    argv=[*args, "--out", str(tmp_path / "one"), "--no-figures", "--quiet"]) == cli.EXIT_DIVERGED
    proc = _mpi(2, "one_way", [*args, "--out", str(tmp_path / "many"), "--no-figures", "--quiet"])
    assert proc.returncode == cli.EXIT_DIVERGED, proc.stderr
    assert len(_ours(proc.stderr)) == 1 and "diverged at step 12" in proc.stderr, proc.stderr
    _same(np.load(tmp_path / "one" / "result.npz"), np.load(tmp_path / "many" / "result.npz"))


def test_a_killed_rank_takes_the_job_down_without_a_hang(tmp_path):
    out = tmp_path / "many"
    proc = _long(out)
    try:
        _wait_for_start_line(proc)
        os.kill(_ranks_of(proc, 2)[1], signal.SIGKILL)
        proc.communicate(timeout=TIMEOUT)
    finally:
        proc.kill()
    assert proc.returncode != 0
    assert not (out / "result.npz").exists()


def test_an_exception_on_one_rank_is_one_line_and_aborts_the_others(tmp_path):
    code = ("from warp_acoustics.parallel import distributed as d\n"
            "comm = d.world()\n"
            "d.agree(comm, lambda: 1 / 0 if comm.Get_rank() == 1 else None)\n"  # rank 0 waits in the gather
            "print('rank', comm.Get_rank(), 'went on')\n")
    proc = subprocess.run([_mpiexec(), "-n", "2", sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=TIMEOUT, env=_env())
    assert proc.returncode != 0
    assert "went on" not in proc.stdout
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("error:")]
    assert lines == ["error: rank 1 of 2 failed (ZeroDivisionError: division by zero); stopping all ranks"], proc.stderr


def test_a_single_process_never_starts_mpi(tmp_path):
    code = ("import sys\nfrom scenarios import one_way\nr = one_way.run(t_end=0.01)\n"
            "print(r.metrics['ranks'], 'mpi4py.MPI' in sys.modules)\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=TIMEOUT,
                          env=_env())
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["1", "False"]


# -- probes, field files and animation on ranks ---------------------------------------------

# one process per rank count runs every case in a row (run_cases, the command line of each scene);
# ["api", out] runs a checkpoint and a resume with probes through run_scene (checkpoint_and_resume)
DRIVER = r"""
import json, sys
sys.path.insert(0, "tests")
import test_distributed as t
from warp_acoustics.parallel import distributed
codes = t.run_cases(json.loads(sys.argv[1]))
every = distributed.world().allgather(codes) if distributed.world_size() > 1 else [codes]
if distributed.rank() == 0:
    print(json.dumps(every), file=sys.__stdout__, flush=True)
"""


def run_cases(cases) -> list:
    """The exit status of each case: [scene module, flags, out] through its command line, or ["api", out]."""
    from warp_acoustics.parallel import distributed

    codes = []
    for case in cases:
        if case[0] == "api":
            checkpoint_and_resume(case[1], distributed.rank() == 0)
            codes.append(0)
            continue
        module, args, out = case
        mod = importlib.import_module(module)
        codes.append(cli.main(mod.NAME, "", mod.add_arguments, mod.build,
                              argv=[*args, "--out", out, "--quiet", "--no-figures"]))
    return codes


# a short pipe and a high frequency: 48 particles, the wave across every cut of 2 and 3 ranks (at 0.66 m,
# and 0.34 and 0.98 m; the halos are 8 particles a side) within 17 steps, 9 checks (animation frames)
SHORT = ["--omega", "1000", "--dx", "0.04", "--x-min", "-0.3", "--length", "1.6", "--t-end", "0.004"]
COMB = ";".join(f"{x:.4f}" for x in np.arange(0.0, 1.3, 0.0125))  # every quarter spacing, on and between
OUTPUT_CASES = {
    # SPH probes across every cut (sampled in a rank's halo or its own slab), fields, animation
    "outputs": ("scenarios.one_way", SHORT + ["--probes", COMB, "--probe-every", "3", "--fields-every", "6",
                                              "--animate"]),
    # the nearest particle's value (the probes from right to left: the gathered columns put back in the
    # user's order), with the options that read the halo's outer half (Antuono's G_j)
    "nearest": ("scenarios.one_way", SHORT + ["--probes", ";".join(COMB.split(";")[::-1]), "--probe-method",
                                              "nearest", "--correction", "kgc", "--formulation", "linear",
                                              "--diffusion", "0.1"]),
    # a rigid wall's ghosts in the probes' support, on the last rank
    "wall": ("scenarios.tube_reflection", ["--length", "2", "--width", "0.2", "--omega", "2000", "--dx", "0.02",
                                           "--t-end", "0.004", "--probes", "0.5;1.5;1.9;1.99", "--fields-every", "10"]),
    # above the leapfrog limit: diverged at step 8, the partial result, probes and fields of step 6 (exit 3)
    "diverged": ("scenarios.one_way", SHORT + ["--t-end", "0.02", "--allow-long-run", "--cfl", "2.2",
                                               "--allow-unstable", "--probes", COMB, "--fields-every", "2"]),
}
CODES = {"diverged": cli.EXIT_DIVERGED}


def checkpoint_and_resume(out, lead):
    """A run of the short pipe with probes, checkpointed at step 10, then resumed from that checkpoint:
    ``out``.npz holds the checkpoint's probe arrays and the resumed run's samples (on rank 0)."""
    from scenarios import one_way
    from warp_acoustics import SolverConfig, run_scene
    from warp_acoustics.model.probes import ProbeSpec

    scene = one_way.scene(omega=2000.0, x_min=-0.3, length=1.6, t_end=0.004)
    config = SolverConfig(dx=0.02, progress=False)
    spec = ProbeSpec(np.arange(0.0, 1.3, 0.05)[:, None], every=3)  # resumed at step 10: not a sample
    states = []
    run_scene(scene, config, probes=spec, checkpoint_every=10, on_checkpoint=states.append)
    resumed = run_scene(scene, config, probes=spec, resume=states[0])
    if lead:
        np.savez(out, state_p=states[0]["probe_p"], state_u=states[0]["probe_u"], p=resumed.probes.p,
                 u=resumed.probes.u, step=states[0]["step"])


def _drive(cases, ranks):
    cmd = [_mpiexec(), "-n", str(ranks), sys.executable, "-c", DRIVER, json.dumps(cases)]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=TIMEOUT, env=_env())
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _cases(folder):
    return [[m, a, str(folder / name)] for name, (m, a) in OUTPUT_CASES.items()] + [["api", str(folder / "api.npz")]]


EXPECTED = [CODES.get(name, 0) for name in OUTPUT_CASES] + [0]


@pytest.fixture(scope="module")
def outputs_alone(tmp_path_factory):
    folder = tmp_path_factory.mktemp("outputs")
    assert run_cases(_cases(folder / "one")) == EXPECTED  # in this process
    return folder


@pytest.mark.parametrize("ranks", [2, 3])
def test_probes_fields_and_animation_on_ranks_are_the_single_process_files_byte_for_byte(outputs_alone, ranks):
    folder = outputs_alone
    assert _drive(_cases(folder / f"n{ranks}"), ranks) == [EXPECTED] * ranks  # every rank, every case
    assert json.loads((folder / "one" / "diverged" / "metrics.json").read_text())["status"] == "diverged"
    for name, (_, args) in OUTPUT_CASES.items():
        one, many = folder / "one" / name, folder / f"n{ranks}" / name
        _same(np.load(one / "result.npz"), np.load(many / "result.npz"))
        _same(np.load(one / "probes.npz"), np.load(many / "probes.npz"))
        assert (one / "probes.csv").read_bytes() == (many / "probes.csv").read_bytes(), name
        if "--fields-every" not in args:
            continue
        assert (one / "fields.pvd").read_bytes() == (many / "fields.pvd").read_bytes(), name
        files = sorted(p.name for p in (one / "fields").iterdir())
        assert len(files) >= 3 and files == sorted(p.name for p in (many / "fields").iterdir())
        for f in files:
            assert (one / "fields" / f).read_bytes() == (many / "fields" / f).read_bytes(), f"{name}: {f} differs"
    gif = "one_way.gif"
    assert (folder / "one" / "outputs" / gif).read_bytes() == (folder / f"n{ranks}" / "outputs" / gif).read_bytes()
    one, many = np.load(folder / "one" / "api.npz"), np.load(folder / f"n{ranks}" / "api.npz")
    # the checkpoint: a record in progress, samples of steps 0 to 9 in it
    assert int(one["step"]) == 10 and np.all(one["state_p"][4:] == 0.0) and np.any(one["state_p"][:4] != 0.0)
    _same(one, many)  # the gathered checkpoint's probe arrays, and the samples of the run resumed from it
