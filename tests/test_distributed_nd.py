"""The 2D/3D scenes on several MPI ranks (warp_acoustics/parallel/ranks.py) against the single process.

One driver process runs several scene command lines in a row (``runpy``, as ``python -m
scenarios.X`` would): once alone, and once under ``mpiexec -n R`` for R = 2, 3, 4, each
with a timeout; every result.npz (and the probes' and field files) must be the single
process's, bit for bit. Skipped, with the reason, where mpi4py or mpiexec (the ``[mpi]``
extra) is missing; the ranks oversubscribe this machine's cores.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from test_distributed import CUDA, MISSING, ROOT, TIMEOUT, _env, _mpiexec, _ours, _same
from warp_acoustics.parallel import distributed

pytestmark = pytest.mark.skipif(MISSING is not None, reason=MISSING or "")

# each case: a scene module and its flags (the driver adds --out, --no-figures, --quiet)
DRIVER = r"""
import json, runpy, sys, warnings
import numpy as np
sys.path.insert(1, "tests")  # tests/duct_cases.py
from warp_acoustics.parallel import distributed
warnings.filterwarnings("ignore", category=RuntimeWarning)
cases = json.loads(sys.argv[1])
codes = []
for module, args, out in cases:
    if distributed.rank() == 0:
        print(f"== {out}", file=sys.__stderr__, flush=True)
    sys.argv = [module, *args, "--out", out, "--quiet"] + (["--no-figures"] if "--animate" not in args else [])
    try:
        runpy.run_module(module, run_name="__main__")
        codes.append(0)
    except SystemExit as e:
        codes.append(int(e.code or 0))
every = distributed.world().allgather(codes) if distributed.world_size() > 1 else [codes]
if distributed.rank() == 0:
    print(json.dumps(every), file=sys.__stdout__, flush=True)
"""

SCENE_FILE = """[scene]
name = "monopole_3d"
dimension = 3
t_end = 0.006
p_ref = 0.05
[domain]
lo = [-0.6, -0.6, -0.6]
hi = [0.6, 0.6, 0.6]
periodic = [true, true, true]
[[sources]]
position = [0.0, 0.03, 0.0]
amplitude = 1e-3
waveform = "gaussian"
frequency = 400.0
delay = 0.002
[[pulses]]  # with a pulse the file has no exact solution: the superposition of the source's images is not run
center = [0.3, 0.0, 0.0]
sigma = 0.25
amplitude = 0.01
[method]
dx = 0.1
h_ratio = 1.3
correction = "kgc"
formulation = "linear"
cfl = 1.8
"""

WIDE_FILE = """[scene]
name = "wide_pulse_2d"
dimension = 2
t_end = 0.006
p_ref = 1.0
[domain]
lo = [-2.0, -0.5]
hi = [2.0, 0.5]
periodic = [true, true]
[[pulses]]
center = [1.7, 0.1]
sigma = 0.3
amplitude = 1.0
[method]
dx = 0.1
h_ratio = 1.3
correction = "kgc"
formulation = "linear"
cfl = 1.8
"""

PULSE_2D = ["--dim", "2", "--dx", "0.125", "--t-end", "0.01"]
CASES = {  # name: (module, flags, exit status)
    # the main scene, periodic along the slab axis (the end ranks are neighbours), kgc on the lattice;
    # probes (on their owning ranks, gathered), field files and animation frames (gathered on rank 0)
    "pulse2d": ("scenarios.periodic_pulse", PULSE_2D + ["--probes", "0,0;1,1;-3,2;4.9,-4.9", "--probe-every", "3",
                                                       "--fields-every", "4", "--animate"], 0),
    "pulse2d_plain": ("scenarios.periodic_pulse", PULSE_2D + ["--correction", "none", "--formulation", "paper"], 0),
    "pulse3d": ("scenarios.periodic_pulse", ["--dim", "3", "--dx", "0.2", "--t-end", "0.004"], 0),
    # a 3D point source whose injection kernel spans the cut at z = 0 (a scene file)
    "monopole3d": ("warp_acoustics.command", ["run", "{scene_file}", "--allow-under-resolved"], 0),  # coarse: fast
    # a lattice whose longest axis is x, periodic: slabs along x with the lattice's rows (wrapped ones in the
    # order of its offsets), the pulse across the wrap between the first and the last rank
    "wide2d": ("warp_acoustics.command", ["run", "{wide_file}"], 0),
    "pml": ("scenarios.absorbing_layer", ["--dim", "2", "--dx", "0.1", "--absorber", "pml"], 0),
    "layer": ("scenarios.absorbing_layer", ["--dim", "2", "--dx", "0.1"], 0),
    # the density diffusion on a lattice set with a layer: CSR rows of the lattice's rows, whose diffusion pair
    # weights must be the lattice's (x_ji = offset dx), not recomputed from x_j - x_i; Antuono's gradient by the
    # damping layer, Molteni's with the PML
    "layer_diffusion": ("scenarios.absorbing_layer", ["--dim", "2", "--dx", "0.1", "--structure", "lattice",
                                                      "--absorber", "damping", "--diffusion", "0.1"], 0),
    "pml_diffusion": ("scenarios.absorbing_layer", ["--dim", "2", "--dx", "0.1", "--structure", "lattice",
                                                    "--absorber", "pml", "--diffusion", "0.1", "--diffusion-form",
                                                    "molteni"], 0),
    "room2d": ("scenarios.room_modes", ["--dx", "0.1", "--t-end", "0.01"], 0),  # walls' ghosts and corners
    "room3d": ("scenarios.room_modes", ["--dx", "0.1", "--t-end", "0.01", "--lz", "0.5"], 0),
    # a source above a rigid wall, its support across the cut at y = 0.75 m on 2 ranks
    "wall_source": ("scenarios.wall_source", ["--width", "1", "--height", "1.5", "--t-end", "0.003"], 0),
    "interface": ("scenarios.interface", ["--t-end", "0.003"], 0),  # two media
    # above the leapfrog limit: every rank stops at the same check with the single process's partial state
    "diverged": ("scenarios.periodic_pulse", PULSE_2D + ["--cfl", "2.4", "--allow-unstable"], 3),
    # 2D ducts (tests/duct_cases.py) with a driven and a transparent plane-wave zone and SPH probes near the cuts,
    # across the wrap, in the zones and by a wall: lattice planes cut across both zones, periodic across; CSR rows
    # along the duct with rigid walls, kgc; and the latter diverging, where the guard holds the zones' bound once
    "zones_lattice": ("duct_cases", ["zones_lattice"], 0),
    "zones_rows": ("duct_cases", ["zones_rows"], 0),
    "zones_guard": ("duct_cases", ["zones_guard"], 3),
}
DUCTS = ("zones_lattice", "zones_rows", "zones_guard")
RANKS = {2: ["pulse2d", "monopole3d", "pml", "wall_source", "interface", "diverged", "layer_diffusion",
             "pml_diffusion", *DUCTS],
         3: ["pulse3d", "room3d", "layer", "wide2d", "zones_lattice", "zones_rows"],
         4: ["pulse2d", "pulse2d_plain", "room2d"]}


def _cases(names, folder, scene_file):
    files = dict(scene_file=scene_file, wide_file=scene_file.with_name("wide_2d.toml"))
    return [(CASES[n][0], [a.format(**files) for a in CASES[n][1]], str(folder / n)) for n in names]


# the driver with every rank's halo exchange staged (device buffers, host buffers), as on a GPU, on the CPU
# (the 1D slabs' exchange is the same class: tests/test_distributed.py runs it staged too)
STAGED = r"""
import functools
from warp_acoustics.parallel import halo
halo.Halo.__init__ = functools.partialmethod(halo.Halo.__init__, staged=True)
""" + DRIVER


def _scene_files(folder):
    """The cases' scene files written into ``folder``; the 3D point source's path (the wide lattice's beside it)."""
    scene_file = folder / "monopole_3d.toml"
    scene_file.write_text(SCENE_FILE)
    scene_file.with_name("wide_2d.toml").write_text(WIDE_FILE)
    return scene_file


def _drive(cases, ranks=None, driver=DRIVER):
    cmd = ([_mpiexec(), "-n", str(ranks)] if ranks else []) + [sys.executable, "-c", driver, json.dumps(cases)]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=3 * TIMEOUT, env=_env())
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1]), proc.stderr


def _errors_of(stderr, out):
    """rank 0's error lines of the case writing ``out``."""
    block = ("\n" + stderr.split(f"== {out}\n", 1)[1]).split("\n== ", 1)[0]
    return [ln for ln in block.splitlines() if ln.strip()]


@pytest.fixture(scope="module")
def single(tmp_path_factory):
    folder = tmp_path_factory.mktemp("nd")
    scene_file = _scene_files(folder)
    names = sorted({n for v in RANKS.values() for n in v})
    codes, _ = _drive(_cases(names, folder / "one", scene_file))
    assert codes == [[CASES[n][2] for n in names]]
    return folder, scene_file


@pytest.mark.parametrize("ranks", sorted(RANKS))
def test_ranks_give_the_single_process_results_bit_for_bit(single, ranks):
    folder, scene_file = single
    names = RANKS[ranks]
    cases = _cases(names, folder / f"n{ranks}", scene_file)
    codes, stderr = _drive(cases, ranks)
    assert codes == [[CASES[n][2] for n in names]] * ranks  # every rank, every case
    for name, (_, _, out) in zip(names, cases):
        one, many = folder / "one" / name, folder / f"n{ranks}" / name
        _same(np.load(one / "result.npz"), np.load(many / "result.npz"))
        metrics = json.loads((many / "metrics.json").read_text())
        if name in ("pulse2d", "pulse3d", "monopole3d", "wide2d", "layer_diffusion", *DUCTS):  # which one ran
            assert metrics["decomposition"] == ("lattice" if name in ("pulse2d", "pulse3d", "monopole3d",
                                                                      "zones_lattice") else "rows")
        assert metrics["ranks"] == ranks and json.loads((one / "metrics.json").read_text())["ranks"] == 1
        if CASES[name][2] == 3:
            lines = _errors_of(stderr, out)
            assert len(lines) == 1 and "diverged at step" in lines[0], lines
            assert metrics["status"] == "diverged"
        else:
            assert _errors_of(stderr, out) == []
        if name in DUCTS:  # the SPH probes' record (and the checkpoint part-way), bit for bit
            _same(np.load(one / "probes.npz"), np.load(many / "probes.npz"))
            assert np.load(one / "probes.npz")["p"].shape == (11 if name != "zones_guard" else 5, 6)
        if (one / "checkpoint.npz").exists():
            _same_checkpoint(np.load(one / "checkpoint.npz"), np.load(many / "checkpoint.npz"))
    if "pulse2d" in names:
        one, many = folder / "one" / "pulse2d", folder / f"n{ranks}" / "pulse2d"
        _same(np.load(one / "probes.npz"), np.load(many / "probes.npz"))
        files = sorted(p.name for p in (one / "fields").iterdir())
        assert len(files) == 4 and files == sorted(p.name for p in (many / "fields").iterdir())
        for f in files:
            assert (one / "fields" / f).read_bytes() == (many / "fields" / f).read_bytes(), f
        assert (many / "periodic_pulse.gif").exists() and (many / "probes.csv").read_text() == (
            one / "probes.csv").read_text()


def _same_checkpoint(one, many):
    """A checkpoint of R ranks is the single process's bit for bit; the guard's e0 and the sources' work (energies
    summed over the ranks) to their rounding."""
    assert sorted(one.files) == sorted(many.files)
    for k in one.files:
        if k in ("e0", "work"):
            assert many[k] == pytest.approx(one[k], rel=1e-12)
        else:
            assert one[k].dtype == many[k].dtype and one[k].tobytes() == many[k].tobytes(), f"{k} differs"


def test_a_checkpoint_of_zones_and_sph_probes_on_2_ranks_resumes_on_1_and_on_3(single, tmp_path):
    """The whole set's checkpoint part-way through the zones' duct on CSR rows (walls' ghosts in the probes'
    support, the zones split between ranks), written on 2 ranks, resumed in one process and on 3 ranks:
    the result and the probes' record of the run never stopped, bit for bit."""
    folder, _ = single
    written = folder / "n2" / "zones_rows" / "checkpoint.npz"  # the 2-rank run's, where it ran before
    if not written.exists():
        assert _drive([("duct_cases", ["zones_rows"], str(tmp_path / "two"))], 2)[0] == [[0], [0]]
        written = tmp_path / "two" / "checkpoint.npz"
    ref = folder / "one" / "zones_rows"
    import duct_cases

    assert 0 < int(np.load(written)["step"]) < np.load(written)["n_steps"]  # part-way (the check at step 12)
    assert duct_cases.run("zones_rows", tmp_path / "on1", resume=written) == 0  # this process: one rank
    codes, _ = _drive([("duct_cases", ["zones_rows", "--resume", str(written)], str(tmp_path / "on3"))], 3)
    assert codes == [[0]] * 3
    for out in ("on1", "on3"):
        for f in ("result.npz", "probes.npz"):
            _same(np.load(ref / f), np.load(tmp_path / out / f))


STAGED_CASES = ["pulse2d", "pulse3d", "room2d", "pml", "monopole3d"]  # lattice planes and CSR rows, walls, a layer, a source


def _same_staged_runs(one, many):
    """Each STAGED_CASES run in ``many`` (2 ranks, staged halos) is the one in ``one``: result, probes, metrics."""
    for name in STAGED_CASES:
        _same(np.load(one / name / "result.npz"), np.load(many / name / "result.npz"))
        metrics = json.loads((many / name / "metrics.json").read_text())
        assert metrics["ranks"] == 2 and all(t > 0 for t in metrics["halo_stage_s_per_rank"]), name
    _same(np.load(one / "pulse2d" / "probes.npz"), np.load(many / "pulse2d" / "probes.npz"))


@pytest.mark.skipif(not CUDA, reason="no CUDA device here")
def test_cuda_ranks_give_the_single_process_cuda_results_bit_for_bit(tmp_path):
    """2 ranks on this node's GPUs (sharing one where there is one), the halos staged through pinned host buffers:
    result, probes and field files equal to one process on the GPU, bit for bit."""
    scene_file = _scene_files(tmp_path)

    def cases(folder):
        return [(m, [*a, "--device", "cuda"], o) for m, a, o in _cases(STAGED_CASES, folder, scene_file)]

    one, many = cases(tmp_path / "one"), cases(tmp_path / "two")
    assert _drive(one)[0] == [[0] * len(one)]
    codes, stderr = _drive(many, 2)
    assert codes == [[0] * len(many)] * 2, stderr
    _same_staged_runs(tmp_path / "one", tmp_path / "two")
    for name in STAGED_CASES:
        assert json.loads((tmp_path / "two" / name / "metrics.json").read_text())["device"].startswith("cuda"), name
    for f in sorted((tmp_path / "one" / "pulse2d" / "fields").iterdir()):
        assert f.read_bytes() == (tmp_path / "two" / "pulse2d" / "fields" / f.name).read_bytes(), f.name


def test_the_staged_exchange_on_cpu_ranks_gives_the_single_process_results_bit_for_bit(single):
    """The GPU's exchange path (gather kernel, host buffer, MPI, scatter kernel) on 2 CPU ranks: lattice planes,
    CSR rows with walls, a layer, a source across the cut."""
    folder, scene_file = single
    codes, stderr = _drive(_cases(STAGED_CASES, folder / "staged", scene_file), 2, STAGED)
    assert codes == [[0] * len(STAGED_CASES)] * 2, stderr
    _same_staged_runs(folder / "one", folder / "staged")


@pytest.mark.parametrize("args, says", [
    (["--dx", "-1"], "error: --dx: must be a finite number > 0"),
    (["--device", "cuda:99"], "error: --device: 'cuda:99' is not available here"),
])
def test_bad_input_is_one_line_from_rank_0_and_a_nonzero_exit_on_every_rank(tmp_path, args, says):
    out = str(tmp_path / "out")
    codes, stderr = _drive([("scenarios.periodic_pulse", PULSE_2D + args, out)], 2)
    assert codes == [[2], [2]]
    lines = _errors_of(stderr, out)
    assert len(lines) == 1 and lines[0].startswith(says), stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("dtype", ["float32", "float64"])
def test_the_staged_exchange_moves_the_same_bits_as_the_in_place_one(device, dtype):
    """Halo on MPI.COMM_SELF (a rank its own peer, two entries): scalar and vector arrays, in place
    (cpu) and staged through a device buffer and a host buffer (pinned on a GPU), against NumPy."""
    import warp as wp
    from mpi4py import MPI

    from warp_acoustics.parallel.halo import Halo

    rng = np.random.default_rng(3)
    n, d = 40, 3
    scalar, vec = (wp.float32, wp.vec3f) if dtype == "float32" else (wp.float64, wp.vec3d)
    # two peers' worth (both this rank): a run of consecutive indices and a scattered set
    peers = [(0, np.arange(4, 9), np.array([30, 31, 32, 33, 34])), (0, np.array([1, 17, 3]), np.array([39, 20, 25]))]
    staged_ways = [False, True] if device == "cpu" else [True]
    for staged in staged_ways:
        a = rng.standard_normal(n).astype(dtype)
        b = rng.standard_normal(n).astype(dtype)
        v = rng.standard_normal((n, d)).astype(dtype)
        arrays = [wp.array(a, dtype=scalar, device=device), wp.array(b, dtype=scalar, device=device)]
        vectors = [wp.array(v, dtype=vec, device=device)]
        halo = Halo(MPI.COMM_SELF, peers, device, staged=staged)
        assert halo.staged == staged
        for _ in range(2):  # twice: the buffers are kept between exchanges
            halo(*arrays)
            halo(*vectors)
        for send, recv in ((p[1], p[2]) for p in peers):
            a[recv], b[recv], v[recv] = a[send], b[send], v[send]
        for got, want in zip([*arrays, *vectors], [a, b, v]):
            assert got.numpy().tobytes() == want.tobytes(), (staged, device)
        assert halo.seconds > 0 and (halo.stage_seconds > 0) == staged


def test_two_entries_for_one_peer_keep_apart_by_their_tags(device):
    """Two entries naming the same peer (the two sides of a periodic pair of slabs, tagged with the direction
    of travel: 0 towards -x, 1 towards +x): what goes out through one side lands in the other side's
    halo, staged and in place. Matched by order instead of tag, each would land in its own side's halo."""
    import warp as wp
    from mpi4py import MPI

    from warp_acoustics.parallel.halo import Halo

    n, depth = 30, 3
    lo, hi = depth, n - depth  # this rank on both sides: a periodic ring of one, owning [lo, hi)
    peers = [(0, np.arange(lo, lo + depth), np.arange(lo - depth, lo), 0, 1),   # to -x: my first, from it the halo
             (0, np.arange(hi - depth, hi), np.arange(hi, hi + depth), 1, 0)]   # to +x: my last
    a = np.arange(n, dtype=np.float64) + 0.5
    want = a.copy()
    want[:depth] = a[n - 2 * depth:n - depth]  # the left halo holds the right edge's owned values
    want[n - depth:] = a[depth:2 * depth]  # and the right halo the left edge's
    for staged in ([False, True] if device == "cpu" else [True]):
        arr = wp.array(a, dtype=wp.float64, device=device)
        Halo(MPI.COMM_SELF, peers, device, staged=staged)(arr)
        assert arr.numpy().tobytes() == want.tobytes(), staged


PLANT = r"""
import sys
import numpy as np
from warp_acoustics.parallel import distributed
from warp_acoustics.scenes import field_scene
from warp_acoustics.errors import SimulationDiverged
from warp_acoustics.model.config import SolverConfig
from scenarios import periodic_pulse
K = 1234  # the particle poisoned at the second check, on the rank that owns it
scene = periodic_pulse.scene(2, 0.125, t_end=0.02)
config = SolverConfig(**dict(periodic_pulse.METHOD_DEFAULTS[2], dx=0.125), progress=False, check_interval=4)
def plant(sim, done, n):
    if done == 8:
        if distributed.world_size() > 1:
            local = sim.local
            if sim.owner[K] == sim.rank:
                local.state.current_drho.numpy()[sim._loc[K]] = np.nan
        else:
            sim.state.current_drho.numpy()[K] = np.nan
try:
    field_scene.run_field_scene(scene, config, on_check=plant)
    print("no divergence", flush=True)
except SimulationDiverged as e:
    with open(f"{sys.argv[1]}.rank{distributed.rank()}.txt", "w") as f:
        f.write(f"diverged at step {e.step}: {e.reason}")
    if distributed.rank() == 0:
        np.savez(sys.argv[1], p=e.partial.p, u=e.partial.u, t=e.partial.t)
"""


def test_a_nan_on_one_rank_stops_every_rank_with_the_single_process_partial_result(tmp_path):
    run = lambda pre, out: subprocess.run(pre + [sys.executable, "-c", PLANT, str(out)], cwd=ROOT,  # noqa: E731
                                          capture_output=True, text=True, timeout=TIMEOUT, env=_env())
    one = run([], tmp_path / "one.npz")
    assert one.returncode == 0, one.stderr
    said = (tmp_path / "one.npz.rank0.txt").read_text()
    assert said.startswith("diverged at step 12: ") and said.endswith("non-finite values of δρ or u"), said
    many = run([_mpiexec(), "-n", "3"], tmp_path / "many.npz")
    assert many.returncode == 0, many.stderr
    assert "no divergence" not in many.stdout
    for r in range(3):  # every rank stops at the same check, the count of non-finite values summed over them
        assert (tmp_path / f"many.npz.rank{r}.txt").read_text() == said
    _same(np.load(tmp_path / "one.npz"), np.load(tmp_path / "many.npz"))  # the state of step 8 that passed


def test_an_exception_on_one_rank_mid_run_is_one_line_and_aborts_the_others(tmp_path):
    code = ("from warp_acoustics.parallel import distributed\nfrom warp_acoustics.scenes import field_scene\n"
            "from warp_acoustics.model.config import SolverConfig\n"
            "from scenarios import periodic_pulse\n"
            "scene = periodic_pulse.scene(2, 0.125, t_end=0.02)\n"
            "config = SolverConfig(**dict(periodic_pulse.METHOD_DEFAULTS[2], dx=0.125), progress=False, "
            "check_interval=4)\n"
            "def fail(sim, done, n):\n"
            "    if done == 8 and distributed.rank() == 1:\n"
            "        raise RuntimeError('planted')\n"
            "field_scene.run_field_scene(scene, config, on_check=fail)\n"
            "print('rank', distributed.rank(), 'finished')\n")
    proc = subprocess.run([_mpiexec(), "-n", "2", sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=TIMEOUT, env=_env())
    assert proc.returncode != 0
    assert "finished" not in proc.stdout
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("error:")]
    assert lines == ["error: rank 1 of 2 failed (RuntimeError: planted); stopping all ranks"], proc.stderr


def test_a_single_process_2d_scene_never_starts_mpi():
    code = ("import sys\nfrom scenarios import periodic_pulse\n"
            "r = periodic_pulse.run(dim=2, dx=0.125, t_end=0.002)\n"
            "print(r.metrics['ranks'], 'mpi4py.MPI' in sys.modules, 'decomposition' in r.metrics)\n")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=TIMEOUT,
                          env=_env())
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["1", "False", "False"]


def _rank_pids(out, n, timeout=60.0):
    """{rank: pid} of the scene's processes under mpiexec writing into ``out`` (read from their PMI_RANK or OMPI_COMM_WORLD_RANK)."""
    import os
    import time
    from pathlib import Path

    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        found = {}
        for pid in filter(str.isdigit, os.listdir("/proc")):
            try:
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
                env = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
            except OSError:
                continue
            if b"scenarios.periodic_pulse" in cmd and f"--out\0{out}\0".encode() in cmd + b"\0":
                found.update({int(e.split(b"=", 1)[1]): int(pid) for e in env
                              if e.split(b"=", 1)[0].decode(errors="replace") in distributed.LAUNCHER_RANK})
        if len(found) == n:
            return found
        time.sleep(0.05)
    raise AssertionError("the ranks did not start")


def test_sigterm_to_one_rank_stops_every_rank_at_a_check_with_the_single_process_state_there(tmp_path):
    import os
    import signal

    from scenarios import periodic_pulse
    from warp_acoustics.scenes import field_scene
    from warp_acoustics.errors import SimulationInterrupted
    from warp_acoustics.model.config import SolverConfig

    out = tmp_path / "many"
    # 10 000 particles, 2906 steps on two lattice slabs: the stop comes part-way
    cmd = [_mpiexec(), "-n", "2", sys.executable, "-m", "scenarios.periodic_pulse", "--dim", "2", "--dx", "0.1",
           "--t-end", "2", "--no-figures", "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=_env())
    try:
        for line in proc.stdout:  # rank 0's start line: every rank listens for the signals from here
            if "MPI ranks" in line:
                break
        else:
            pytest.fail(f"no start line: {proc.communicate()}")
        assert "N = 10000 particles" in line and "2906 steps" in line, line
        os.kill(_rank_pids(out, 2)[1], signal.SIGTERM)  # rank 1 only: rank 0 hears of it at the next check
        _, err = proc.communicate(timeout=TIMEOUT)  # a rank left waiting would hang: the timeout fails the test
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 4, err
    lines = _ours(err)
    assert len(lines) == 1 and lines[0].startswith("error: interrupted by SIGTERM at step"), err
    m = json.loads((out / "metrics.json").read_text())
    k = m["n_steps"]
    assert m["status"] == "interrupted" and m["interrupted_by"] == "SIGTERM" and m["interrupted_step"] == k
    assert 0 < k < 2906 and m["ranks"] == 2
    assert lines[0].endswith(f"--resume {out}")  # the whole set's checkpoint there (resumed: the test below)
    assert json.loads((out / "checkpoint.json").read_text())["step"] == k
    many = np.load(out / "result.npz")
    # against the spectral solution at its own time (the 10 000-particle run stays within 6e-2 of the amplitude
    # up to t = 1 s, tests/test_run_safety_nd.py)
    assert float(many["t"]) == pytest.approx(k * m["dt"]) and np.abs(many["p"]).max() > 0.05
    assert m["rms_error_rel"] < 0.15
    mask = many["mask"]
    assert np.sqrt(np.mean((many["p"] - many["p_exact"])[mask] ** 2)) == pytest.approx(m["rms_error_rel"], rel=1e-9)
    # the single process stopped by a signal at the same check: the same state, bit for bit
    scene = periodic_pulse.scene(2, 0.1, t_end=2.0)
    config = SolverConfig(**dict(periodic_pulse.METHOD_DEFAULTS[2], dx=0.1), progress=False)
    stop_at = lambda sim, done, n: os.kill(os.getpid(), signal.SIGTERM) if done == k else None  # noqa: E731
    with pytest.raises(SimulationInterrupted) as e:
        field_scene.run_field_scene(scene, config, on_check=stop_at)
    one = e.value.partial
    assert e.value.step == k and one.metrics["n_steps"] == k
    for key in ("x", "p", "u", "p_exact"):
        a, b = np.asarray(getattr(one, key)), many[key]
        assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes(), f"{key} differs"
    assert np.float64(one.t).tobytes() == many["t"].tobytes()


# a 2D scene on the CSR rows (a rigid wall's ghosts, a PML layer, a point source whose support spans the cut,
# two probes), kgc with linear rates
CHECKPOINT_FILE = """[scene]
name = "checkpoint_2d"
dimension = 2
t_end = 0.015
[domain]
lo = [0.0, 0.0]
hi = [3.0, 2.0]
periodic = [true, false]
[[sources]]
position = [1.5, 0.95]
amplitude = 1e-3
waveform = "ricker"
frequency = 150.0  # Hz: 28 points per wavelength at dx = 0.05 m of its content to half its peak
delay = 0.007
[boundaries]
[[boundaries.walls]]
kind = "rigid"
position = 0.0
side = "low"
axis = "y"
[[boundaries.layers]]
start = 1.6
thickness = 0.4
side = "high"
axis = "y"
[[probes]]
x = [2.0, 1.0]
[[probes]]
x = [0.5, 0.3]
[method]
dx = 0.05
correction = "kgc"
formulation = "linear"
"""
# the command line, keeping the run's last checkpoint beside its result (a finished run removes it)
KEEP = ("import runpy, sys\nfrom warp_acoustics.io import files\nfiles.remove_checkpoint = lambda out: None\n"
        "sys.argv = ['warp-acoustics'] + sys.argv[1:]\nrunpy.run_module('warp_acoustics.command', run_name='__main__')\n")


@pytest.mark.parametrize("scene", ["file", "lattice"])
def test_checkpoints_are_the_single_process_ones_and_resume_on_any_rank_count(tmp_path, scene):
    import shutil

    if scene == "file":
        path = tmp_path / "checkpoint_2d.toml"
        path.write_text(CHECKPOINT_FILE)
        args, every, decomposition = [str(path)], 20, "rows"  # 51 steps: checkpoints at 20 and 40
    else:
        args, every, decomposition = ["periodic_pulse", *PULSE_2D, "--t-end", "0.02"], 10, "lattice"  # 30 steps
    flags = ["--checkpoint-every", str(every), "--no-figures", "--quiet"]

    def run(pre, *extra):
        proc = subprocess.run(pre + [sys.executable, "-c", KEEP, "run", *extra], cwd=ROOT,
                              capture_output=True, text=True, timeout=TIMEOUT, env=_env())
        assert proc.returncode == 0 and proc.stderr == "", proc.stderr
        return proc

    run([], *args, *flags, "--out", str(tmp_path / "one"))
    run([_mpiexec(), "-n", "2"], *args, *flags, "--out", str(tmp_path / "two"))
    assert json.loads((tmp_path / "two" / "metrics.json").read_text())["decomposition"] == decomposition
    one_meta = json.loads((tmp_path / "one" / "checkpoint.json").read_text())
    two_meta = json.loads((tmp_path / "two" / "checkpoint.json").read_text())
    assert one_meta["step"] == two_meta["step"] == 2 * every
    name = f"checkpoint_{2 * every:09d}.npz"
    one, two = np.load(tmp_path / "one" / name), np.load(tmp_path / "two" / name)
    assert sorted(one.files) == sorted(two.files)
    assert {"drho", "u", "clock"} | ({"pml_split", "probe_p"} if scene == "file" else set()) <= set(one.files)
    for k in one.files:  # the whole set's state, bit for bit; the guard's e0 and the sources' work (energies
        # summed over the ranks) to their rounding
        if k in ("e0", "work"):
            assert two[k] == pytest.approx(one[k], rel=1e-12)
        else:
            assert one[k].dtype == two[k].dtype and one[k].tobytes() == two[k].tobytes(), f"{k} differs"
    ref = tmp_path / "one"
    for written, ranks in (("two", 1), ("two", 3), ("one", 2)):
        out = tmp_path / f"{written}_on_{ranks}"
        shutil.copytree(tmp_path / written, out)
        (out / "result.npz").unlink()
        run([_mpiexec(), "-n", str(ranks)] if ranks > 1 else [], args[0], "--resume", str(out), "--quiet")
        m = json.loads((out / "metrics.json").read_text())
        assert m["status"] == "ok" and m["resumed_from_step"] == 2 * every and m["ranks"] == ranks
        _same(np.load(ref / "result.npz"), np.load(out / "result.npz"))
        if scene == "file":
            _same(np.load(ref / "probes.npz"), np.load(out / "probes.npz"))
