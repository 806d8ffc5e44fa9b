"""Each MPI rank builds only its slab and halo (warp_acoustics/parallel/ranks.py), with the single process's rows.

Under ``mpiexec -n 2`` every rank builds its :class:`DistributedSimulation` of a scene (walls' ghosts,
probes, the gradient correction, the density diffusion; CSR rows from the positions, or the
lattice's planes; the band's rows from a window of its sorted set, periodic or with walls) and also, as the yardstick, the whole set's :class:`Simulation` the single process
runs: each owned row of the rank's structure must be the whole set's row (the same neighbours in the
same order, the same stored weight bits, the same diffusion pair weights), and the rank must hold
fewer particles and fewer set-up bytes than the whole set. The bit-identity of whole runs on ranks is
tests/test_distributed_nd.py's.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from test_distributed import MISSING, ROOT, TIMEOUT, _env, _mpiexec
from warp_acoustics.model import boundaries as bd
from warp_acoustics.parallel import ranks as dnd
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.geometry import box_lattice, cube
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation

# each case: (box, dx, jitter, config keywords, Simulation keywords as an expression of bd)
CASES = {
    # walls (ghosts, corners) and a layer, kgc with ghosts, SPH probes, on a jittered set: CSR rows
    "walls_kgc": dict(box=[[0, 0], [3.0, 1.0], [False, False]], dx=0.05, jitter=0.2,
                      config=dict(h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.0),
                      kwargs="dict(walls=[bd.Wall('rigid', 0.0, 'low', 0), bd.Wall('release', 3.0, 'high', 0), "
                             "bd.Wall('rigid', 0.0, 'low', 1), bd.Wall('rigid', 1.0, 'high', 1)], "
                             "probes=[[0.6, 0.5], [1.52, 0.3]])"),
    # the density diffusion (Antuono's pair weights and moment) on a periodic jittered set, kgc
    "diffusion": dict(box=[[-1.5, -0.5], [1.5, 0.5], [True, True]], dx=0.05, jitter=0.2,
                      config=dict(h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.0, diffusion=0.1),
                      kwargs="dict()"),
    # 3D walls on an exact lattice with kgc on an open box: CSR (no lattice for kgc off a periodic box)
    "room3d": dict(box=[[0, 0, 0], [1.6, 0.6, 0.6], [False, True, True]], dx=0.1, jitter=0.0,
                   config=dict(h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.0),
                   kwargs="dict(walls=[bd.Wall('rigid', 0.0, 'low', 0), bd.Wall('rigid', 1.6, 'high', 0)])"),
    # d = 1 on the band, periodic: a rank's rows reach across the wrap (the window's images x_j ± period)
    "band": dict(box=[[0], [2.0], [True]], dx=0.02, jitter=0.0,
                 config=dict(h_ratio=1.3, formulation="linear", cfl=1.0, structure="band"), kwargs="dict()"),
    # the band with walls (their ghosts in the band's order, the low wall's after the high wall's), SPH probes by
    # the walls, kgc and Antuono's diffusion (its pair weights and moment from the slab's rows)
    "band_walls": dict(box=[[-0.01], [1.99], [False]], dx=0.02, jitter=0.0,
                       config=dict(h_ratio=1.3, correction="kgc", cfl=1.0, structure="band", diffusion=0.1),
                       kwargs="dict(walls=[bd.Wall('rigid', -0.01, 'low'), bd.Wall('release', 1.99, 'high')], "
                              "probes=[[0.0], [1.0], [1.98]])"),
    # the periodic band with Molteni's diffusion and kgc
    "band_diffusion": dict(box=[[0], [2.0], [True]], dx=0.02, jitter=0.0,
                           config=dict(h_ratio=1.3, correction="kgc", cfl=1.0, structure="band", diffusion=0.1,
                                       diffusion_form="molteni"), kwargs="dict()"),
    # the lattice (planes along the last axis), periodic, kgc: the whole lattice is its offsets only
    "lattice": dict(box=[[-0.5, -1.5], [0.5, 1.5], [True, True]], dx=0.05, jitter=0.0,
                    config=dict(h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.0), kwargs="dict()"),
}

WORKER = r"""
import json, sys
import numpy as np
from warp_acoustics.model import boundaries as bd
from warp_acoustics.parallel import distributed
from warp_acoustics.parallel import ranks as dnd
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation
case = json.loads(sys.argv[1])
lo, hi, per = case["box"]
ps = box_lattice(Box(tuple(lo), tuple(hi), tuple(per)), case["dx"], jitter=case["jitter"], seed=3)
config = SolverConfig(dx=case["dx"], **case["config"])
kwargs = eval(case["kwargs"])
comm = distributed.world()
sim = dnd.DistributedSimulation(ps, Medium(), config, comm=comm, **kwargs)
whole = Simulation(ps, Medium(), config, **kwargs)  # the single process's, the yardstick
loc = sim.local
owned = sim.owned_of[sim.rank]
report = dict(rank=sim.rank, mode=sim.mode, local_n=loc.particles.n, whole_n=whole.particles.n, owned=int(owned.size),
              setup=sim.setup_memory_bytes, whole_bytes=whole.memory_bytes(), whole_build=sim.whole_build,
              counts_same=bool(np.array_equal(sim.neighbour_counts, whole.neighbour_counts)))
if sim.mode == "rows":
    o1, n1, w1, p1 = dnd.structure_rows(whole.structure, owned)
    o2, n2, w2, p2 = dnd.structure_rows(loc.structure, np.arange(owned.size))
    order = sim.held
    report.update(rows_same=bool(np.array_equal(o1, o2) and np.array_equal(n1, order[n2])),
                  w_same=bool(w1.dtype == w2.dtype and np.array_equal(w1, w2)),
                  local_nnz=int(o2[-1]),
                  whole_nnz=int(dnd.structure_rows(whole.structure, np.arange(whole.neighbour_counts.size))[0][-1]))
else:  # lattice planes: the whole lattice's offsets and stored per-offset weights (the correction folded in)
    a, b = loc.structure, whole.structure
    report.update(rows_same=bool(np.array_equal(a.offsets, b.offsets)),
                  w_same=bool(np.array_equal(a.arrays.w.numpy(), b.arrays.w.numpy())))
if sim.mode == "rows":
    if config.diffusion > 0.0:
        v1, v2 = whole.diffusion_pair_values()[p1], loc.diffusion_pair_values()[p2]
        report["values_same"] = bool(np.array_equal(v1, v2))
every = comm.gather(report)
if sim.rank == 0:
    print(json.dumps(every), flush=True)
"""

pytestmark = pytest.mark.skipif(MISSING is not None, reason=MISSING or "")


def _run(case, ranks=2):
    cmd = [_mpiexec(), "-n", str(ranks), sys.executable, "-c", WORKER, json.dumps(case)]
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=3 * TIMEOUT, env=_env())
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("name", sorted(CASES))
def test_a_rank_builds_its_slab_only_with_the_whole_sets_rows_bit_for_bit(name):
    reports = _run(CASES[name])
    assert len(reports) == 2
    for r in reports:
        assert not r["whole_build"]
        assert r["counts_same"]  # every row's count (the walls' ghosts' included) from the rank holding it
        assert r["local_n"] < r["whole_n"]  # its slab and halo, not the whole set
        assert r["setup"] < 0.8 * r["whole_bytes"]  # the most it held to set up: well below the whole set's run
        assert r["rows_same"] and r["w_same"], r
        if r["mode"] == "rows":
            assert r["local_nnz"] < r["whole_nnz"]
            if "values_same" in r:
                assert r["values_same"]
    assert reports[0]["mode"] == ("lattice" if name == "lattice" else "rows")
    assert sum(r["owned"] for r in reports) == reports[0]["whole_n"]


def test_the_window_holds_every_point_within_the_reach_of_the_interval():
    rng = np.random.default_rng(1)
    x = rng.uniform(0.0, 1.0, size=(4000, 2))
    lo, hi, reach = 0.8, 0.95, 0.1
    for period in (0.0, 1.0):
        got = dnd.window(x, 0, lo, hi, reach, period)
        inside = np.nonzero((x[:, 0] >= lo) & (x[:, 0] <= hi))[0]
        d = x[:, None, :] - x[None, inside, :]
        if period:
            d -= period * np.round(d / period)
        near = np.nonzero(np.min(np.linalg.norm(d, axis=2), axis=1) < reach)[0]
        assert np.all(np.isin(near, got))  # a superset of the points within reach
        assert got.size < x.shape[0]
        wraps = x[got, 0] < lo - reach
        assert bool(np.any(wraps)) == bool(period)  # across the wrap only where the axis is periodic


@pytest.mark.parametrize("ps, config, kwargs", [
    (box_lattice(cube(2, 1.0), 0.05), dict(), {}),  # auto on an exact periodic lattice: lattice
    (box_lattice(cube(2, 1.0), 0.05, jitter=0.2), dict(), {}),  # jittered: csr
    (box_lattice(cube(2, 1.0, periodic=False), 0.05), dict(correction="kgc"), {}),  # kgc on an open box: csr
    (box_lattice(cube(2, 1.0), 0.05), dict(search="allpairs"), {}),  # a search asked for: csr
    (box_lattice(cube(2, 1.0, periodic=False), 0.05), dict(), dict(walls=[bd.Wall("rigid", -0.5, "low", 0)])),  # ghosts
    (box_lattice(cube(1, 1.0), 0.05), dict(structure="band"), {}),  # the band, periodic
    (box_lattice(cube(1, 1.0, periodic=False), 0.05), dict(diffusion=0.1), dict(walls=[bd.Wall("rigid", -0.5, "low")])),
])
def test_the_planned_structure_is_the_one_the_single_process_builds(ps, config, kwargs):
    config = SolverConfig(dx=0.05, h_ratio=1.3, cfl=1.0, formulation="linear", **config)
    setup = Simulation(ps, Medium(), config, host_only=True, **kwargs)
    built = Simulation(ps, Medium(), config, **kwargs).structure.kind
    assert dnd.planned_kind(setup) == built
    assert setup.structure is None  # nothing built on the device by the host's set-up


def test_a_lattice_asked_for_where_none_applies_and_the_search_are_refused_by_the_set_up():
    """The ranks' set-up reads the single process's rule (particle_setup.structure_kind): a lattice asked for on a
    jittered set is refused as the single process refuses it; the per-call search runs on one process only."""
    ps = box_lattice(cube(2, 1.0), 0.05, jitter=0.2)
    config = SolverConfig(dx=0.05, h_ratio=1.3, cfl=1.0, structure="lattice")
    with pytest.raises(ConfigError, match="lattice needs an exact lattice"):
        dnd.planned_kind(Simulation(ps, Medium(), config, host_only=True))
    with pytest.raises(ConfigError, match="lattice needs an exact lattice"):
        Simulation(ps, Medium(), config)
    searching = SolverConfig(dx=0.05, h_ratio=1.3, cfl=1.0, update="every_step")
    with pytest.raises(ConfigError) as info:
        dnd.planned_kind(Simulation(ps, Medium(), searching, host_only=True))
    assert info.value.parameter == "update"
