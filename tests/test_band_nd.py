"""The band structure in the d-dimensional solver (structures/band.py): the 1D fast path in Simulation.

Against the other structures on the same set (lattice, CSR: the same scheme, sums in another
order and weights computed by another formula: equal to round-off, not bit for bit), against
the band holding the CSR's own weights (then the sums are the CSR rows' terms in the CSR's
order, zeros between them: the same bits on an open axis), against the plain-NumPy reference,
and against the 1D solver's fast path (solver.Simulation) on one_way-like sets.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from warp_acoustics.solver import reference
from warp_acoustics.model.boundaries import Layer, Wall
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.geometry import Box, ParticleSet, box_lattice
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation
from warp_acoustics.model.sources import left_zone, right_zone
from warp_acoustics.solver.zone_kernels import TransparentZone

C0, RHO0 = 340.0, 1.2
DX = 0.05
N_STEPS = 40


def rel(a, b) -> float:
    """max |a - b| / max |b|."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def line(periodic, jitter=0.0, length=3.0):
    ps = box_lattice(Box((0.0,), (length,), (periodic,)), DX, jitter=jitter, seed=4)
    if jitter > 0.0:  # unequal volumes too, so that a V_i in place of a V_j shows
        ps.volume = ps.volume * np.random.default_rng(1).uniform(0.8, 1.2, ps.n)
    return ps


def random_state(n):
    rng = np.random.default_rng(7)
    return 1e-3 * rng.standard_normal(n), 1e-1 * rng.standard_normal((n, 1))


def run(ps, structure, t_steps=N_STEPS, **method):
    cfg = SolverConfig(**{**dict(dx=DX, h_ratio=1.3, cfl=0.9, check_interval=10, structure=structure), **method})
    sim = Simulation(ps, Medium(C0, RHO0), cfg)
    assert sim.structure.kind == structure
    snap = sim.run(t_steps * cfg.cfl * cfg.h_ratio * DX / C0, initial=random_state(ps.n))
    return sim, snap


OPTIONS = [dict(), dict(correction="kgc"), dict(formulation="linear"), dict(diffusion=0.1),
           dict(diffusion=0.1, diffusion_form="molteni"), dict(correction="kgc", diffusion=0.1)]


@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("options", OPTIONS, ids=lambda o: "-".join(f"{k}={v}" for k, v in o.items()) or "plain")
def test_band_equals_the_lattice_and_the_csr_to_round_off(periodic, options):
    ps = line(periodic)
    _, band = run(ps, "band", **options)
    _, csr = run(ps, "csr", **options)
    assert np.max(np.abs(band.drho - random_state(ps.n)[0])) > 1e-4  # the run moved the state
    assert rel(band.drho, csr.drho) <= 1e-13 and rel(band.u, csr.u) <= 1e-13
    if periodic or options.get("correction") != "kgc":  # the lattice structure's reach
        _, lat = run(ps, "lattice", **options)
        assert rel(band.drho, lat.drho) <= 1e-13 and rel(band.u, lat.u) <= 1e-13


@pytest.mark.parametrize("periodic", [False, True])
def test_band_rows_hold_the_csr_neighbours_and_with_its_weights_sum_its_rows_bit_for_bit(periodic):
    ps = line(periodic, jitter=0.2)
    sb, band = run(ps, "band")
    sc, csr = run(ps, "csr")
    bo, bn, bw = sb.structure.host_lists()
    co, cn, cw = sc.structure.host_lists()
    assert np.array_equal(bo, co)
    for i in range(ps.n):  # the same neighbours in every row (the band's order is ascending j but where it wraps)
        assert np.array_equal(np.sort(bn[bo[i]:bo[i + 1]]), cn[co[i]:co[i + 1]]), i
    pos = np.empty(bn.size, dtype=np.int64)  # where each band pair sits in the CSR
    for i in range(ps.n):
        pos[bo[i]:bo[i + 1]] = co[i] + np.searchsorted(cn[co[i]:co[i + 1]], bn[bo[i]:bo[i + 1]])
    np.testing.assert_allclose(bw, cw[pos], rtol=1e-12, atol=0)  # the fast path's formula against the CSR's (images: x_j - L)
    assert rel(band.drho, csr.drho) <= 1e-13
    # the band holding the CSR's weights (in its own pair order): on an open axis the same terms in the same order
    sb.structure.set_weights(cw[pos])
    again = sb.run(N_STEPS * 0.9 * 1.3 * DX / C0, initial=random_state(ps.n))
    if not periodic:
        assert np.array_equal(again.drho, csr.drho) and np.array_equal(again.u, csr.u)
    else:  # the wrapped rows sum in another order
        assert rel(again.drho, csr.drho) <= 1e-13


@pytest.mark.parametrize("periodic, jitter, options", [
    (False, 0.0, dict()), (True, 0.0, dict()), (False, 0.2, dict(correction="kgc")),
    (True, 0.2, dict(correction="kgc", formulation="linear")), (False, 0.2, dict(diffusion=0.1)),
    (True, 0.0, dict(diffusion=0.1, diffusion_form="molteni", correction="kgc"))])
def test_band_matches_the_numpy_reference(periodic, jitter, options):
    ps = line(periodic, jitter)
    sim, snap = run(ps, "band", **options)
    ref = reference.run(ps.x, ps.volume, RHO0, C0, "cubic", 1.3 * DX, sim.dt, sim.n_steps,
                        box=ps.box.period(), initial=random_state(ps.n), **options)
    assert sim.n_steps == N_STEPS
    np.testing.assert_allclose(snap.drho, ref["drho"], rtol=0, atol=1e-12 * np.abs(ref["drho"]).max())
    np.testing.assert_allclose(snap.u, ref["u"], rtol=0, atol=1e-12 * np.abs(ref["u"]).max())


# -- zones: against the other structures and the 1D solver's fast path ------------------------

A = 10.0
LAM = 2.0
OMEGA = 2 * math.pi * C0 / LAM
COUNTER = [left_zone(-LAM, 0.0, 4.0, OMEGA), right_zone(4.0, 4.0 + LAM, 6.0, OMEGA)]
T_COUNTER = 10.0 / C0
ONE_WAY = [left_zone(-1.0, 0.0, A, OMEGA)]


def nd_zones(zones, lo, hi, t_end, structure, transparent=False, layers=(), absorber="pml", ps=None, **method):
    ps = box_lattice(Box((lo,), (hi,), (False,)), DX) if ps is None else ps
    zn = [TransparentZone(z) for z in zones] if transparent else zones
    sim = Simulation(ps, Medium(C0, RHO0), SolverConfig(**{**dict(dx=DX, structure=structure), **method}),
                       zones=zn, layers=layers, absorber=absorber)
    return ps, sim.run(t_end)


@pytest.mark.parametrize("transparent", [False, True])
def test_band_with_driven_and_transparent_zones_equals_the_other_structures(transparent):
    args = (COUNTER, -LAM, 4.0 + LAM, T_COUNTER)
    _, band = nd_zones(*args, "band", transparent=transparent, h_ratio=1.3, cfl=1.0, correction="kgc")
    _, csr = nd_zones(*args, "csr", transparent=transparent, h_ratio=1.3, cfl=1.0, correction="kgc")
    _, lat = nd_zones(*args, "lattice", transparent=transparent, h_ratio=1.3, cfl=1.0)
    _, band_plain = nd_zones(*args, "band", transparent=transparent, h_ratio=1.3, cfl=1.0)
    assert np.max(np.abs(band.p)) > 0.5 * 4.0
    assert rel(band.p, csr.p) <= 1e-13 and rel(band.u, csr.u) <= 1e-13
    assert rel(band_plain.p, lat.p) <= 1e-13 and rel(band_plain.u, lat.u) <= 1e-13


@pytest.mark.parametrize("absorber", ["damping", "pml"])
def test_band_with_a_layer_equals_the_csr(absorber):
    layer = [Layer(5.0, 1.0, "high")]
    _, band = nd_zones(ONE_WAY, -1.0, 6.0, 8.0 / C0, "band", layers=layer, absorber=absorber, h_ratio=1.3)
    _, csr = nd_zones(ONE_WAY, -1.0, 6.0, 8.0 / C0, "csr", layers=layer, absorber=absorber, h_ratio=1.3)
    assert rel(band.p, csr.p) <= 1e-13


# -- on several MPI ranks (parallel/ranks.py: a rank's rows of the band as CSR rows) ------------------

RANKS_DRIVER = r"""
import json, math, sys
import numpy as np
from warp_acoustics.parallel import distributed as dist
from warp_acoustics.model.boundaries import Layer
from warp_acoustics.parallel.ranks import DistributedSimulation
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation
from warp_acoustics.model.sources import left_zone, right_zone
from warp_acoustics.solver.zone_kernels import TransparentZone
om = 2 * math.pi * 340.0 / 2.0
cases = [(False, dict(correction="kgc", diffusion=0.1),
          dict(zones=[TransparentZone(left_zone(-2.0, 0.0, 4.0, om)), right_zone(4.0, 6.0, 6.0, om)])),
         (True, dict(diffusion=0.1, formulation="linear"), dict()),
         (False, dict(), dict(zones=[left_zone(-2.0, 0.0, 4.0, om)], layers=[Layer(5.0, 1.0, "high")])),
         (False, dict(correction="kgc", formulation="linear"), dict(zones=[left_zone(-2.0, 0.0, 4.0, om)])),
         (True, dict(correction="kgc"), dict(probes=[[-1.99], [2.0], [5.99]])),
         (True, dict(correction="kgc", diffusion=0.1, diffusion_form="molteni"), dict())]
same, local = [], []
for periodic, options, kw in cases:
    ps = box_lattice(Box((-2.0,), (6.0,), (periodic,)), 0.05)
    rng = np.random.default_rng(5)
    initial = (1e-3 * rng.standard_normal(ps.n), 1e-1 * rng.standard_normal((ps.n, 1)))
    cfg = SolverConfig(dx=0.05, h_ratio=1.3, cfl=1.0, structure="band", check_interval=10, **options)
    dsim = DistributedSimulation(ps, Medium(340.0, 1.0), cfg, **kw)
    local.append(not dsim.whole_build)
    many = dsim.run(0.01, initial=initial)
    record = dsim.probe_record()
    if dist.rank() == 0:
        sim = Simulation(ps, Medium(340.0, 1.0), cfg, **kw)
        one = sim.run(0.01, initial=initial)
        probes = record is None or np.array_equal(record["p"], sim.probe_record()["p"])
        same.append(bool(np.array_equal(many.drho, one.drho) and np.array_equal(many.u, one.u) and probes))
if dist.rank() == 0:
    print("@@" + json.dumps([same, local]), flush=True)
"""


@pytest.mark.parametrize("ranks", [2, 3])
def test_band_on_ranks_gives_the_single_process_bits(ranks):
    from test_distributed import MISSING, ROOT, TIMEOUT, _env, _mpiexec

    if MISSING is not None:
        pytest.skip(MISSING)
    proc = subprocess.run([_mpiexec(), "-n", str(ranks), sys.executable, "-c", RANKS_DRIVER], cwd=ROOT,
                          capture_output=True, text=True, timeout=2 * TIMEOUT, env=_env())
    assert proc.returncode == 0, proc.stderr[-2000:]
    line = [s for s in proc.stdout.splitlines() if s.startswith("@@")]
    same, local = json.loads(line[0][2:])
    assert same == [True] * 6
    # every rank builds only its slab's rows (a band over a window of the sorted set: on a periodic axis its
    # images across the wrap), with the diffusion's pair weights from those rows: no rank builds the whole band
    assert local == [True] * 6


SHORT_DRIVER = r"""
import json
import numpy as np
from warp_acoustics.errors import ConfigError
from warp_acoustics.parallel import distributed as dist
from warp_acoustics.parallel.ranks import DistributedSimulation
from warp_acoustics.model.geometry import Box, ParticleSet
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation
dx = 0.1  # a cluster on a periodic axis of 6 dx (longer than two supports): the row of 3 dx reaches 5 indices down
x = dx * np.array([0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 5.5])[:, None]
ps = ParticleSet(x, np.full(7, dx), Box((0.0,), (6 * dx,), (True,)), None, dx)
cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=1.0, structure="band")
said = []
for make in (Simulation, DistributedSimulation):
    try:
        make(ps, Medium(340.0, 1.0), cfg)
        said.append(None)
    except ConfigError as e:
        said.append(str(e))
comm = dist.world()
every = comm.gather(said, root=0)  # one line from rank 0: two ranks' prints may interleave
if comm.Get_rank() == 0:
    print("@@" + json.dumps(every), flush=True)
"""


def test_a_periodic_axis_too_short_for_the_band_is_refused_on_ranks_as_on_one_process():
    """The whole band's check (band.check_periodic_rows) on ranks that each build only their rows: over the largest
    half of every rank's rows, the same refusal on every rank as the single process's."""
    from test_distributed import MISSING, ROOT, TIMEOUT, _env, _mpiexec

    if MISSING is not None:
        pytest.skip(MISSING)
    proc = subprocess.run([_mpiexec(), "-n", "2", sys.executable, "-c", SHORT_DRIVER], cwd=ROOT,
                          capture_output=True, text=True, timeout=2 * TIMEOUT, env=_env())
    assert proc.returncode == 0, proc.stderr[-2000:]
    lines = [json.loads(s[2:]) for s in proc.stdout.splitlines() if s.startswith("@@")]
    assert len(lines) == 1 and len(lines[0]) == 2  # every rank's, gathered
    for one, many in lines[0]:
        assert one is not None and "periodic axis is too short for the band" in one
        assert many == one


# -- what the band refuses ---------------------------------------------------------------------

def test_band_refuses_d_above_1_and_unsorted_particles_and_takes_walls():
    sq = box_lattice(Box((0.0, 0.0), (1.0, 1.0), (True, True)), 0.1)
    with pytest.raises(ConfigError, match="structure: band holds d = 1 rows"):
        Simulation(sq, Medium(C0, RHO0), SolverConfig(dx=0.1, h_ratio=1.3, structure="band"))
    ps = line(False)
    walls = [Wall("rigid", -0.5 * DX, "low")]  # walls' ghosts are sorted into the band (tests/test_band_walls.py)
    sim = Simulation(ps, Medium(C0, RHO0), SolverConfig(dx=DX, h_ratio=1.3, structure="band"), walls=walls)
    assert sim.structure.kind == "band" and sim.n_all > ps.n
    flipped = ParticleSet(ps.x[::-1].copy(), ps.volume[::-1].copy(), ps.box, None, ps.dx)
    with pytest.raises(ConfigError, match="structure: band needs the particles sorted by x"):
        Simulation(flipped, Medium(C0, RHO0), SolverConfig(dx=DX, h_ratio=1.3, structure="band"))


# -- auto at d = 1 -------------------------------------------------------------------------------

@pytest.mark.parametrize("case", ["open", "periodic", "walls", "jitter-kgc", "allpairs"])
def test_auto_in_1d_builds_the_band(case):
    """``auto`` at d = 1 is the band wherever the set is sorted by x (open, periodic, with walls,
    jittered, any search); the lattice and the CSR when asked; the CSR for an unsorted set."""
    ps = line(case == "periodic", jitter=0.2 if case == "jitter-kgc" else 0.0)
    method = dict(dx=DX, h_ratio=1.3, correction="kgc" if case == "jitter-kgc" else "none",
                  search="allpairs" if case == "allpairs" else "hashgrid")
    walls = [Wall("rigid", -0.5 * DX, "low")] if case == "walls" else []
    kinds = {s: Simulation(ps, Medium(C0, RHO0), SolverConfig(structure=s, **method), walls=walls).structure.kind
             for s in ("auto", "csr", *(("lattice",) if case in ("open", "periodic") else ()))}
    assert kinds.pop("auto") == "band"
    assert all(k == s for s, k in kinds.items())
    if case == "open":
        flipped = ParticleSet(ps.x[::-1].copy(), ps.volume[::-1].copy(), ps.box, None, ps.dx)
        assert Simulation(flipped, Medium(C0, RHO0), SolverConfig(**method)).structure.kind in ("lattice", "csr")
