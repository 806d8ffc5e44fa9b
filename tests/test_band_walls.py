"""Walls with the band of the d-dimensional solver (d = 1): mirror ghosts in the band's order.

The band indexes the sorted set [low wall's ghosts, particles, high wall's ghosts]; the solver
keeps the ghosts after the particles (structures/band.py: the high wall's, then the low
wall's, so that its order is the sorted set rotated). Checked against the CSR on the same set
(the same scheme summed in another order: round-off), against the 1D solver's fast path with
its walls (the same weights, loop and arithmetic for the paper's scheme: bit for bit), against
the plain-NumPy reference (the density diffusion's ghosts too), and against the exact standing
wave of a closed tube. Walls' ghosts are read by the probes, the layers, the several media, the
zones, the diffusion, checkpoints and the ranks: each is run on the band against the CSR.
"""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from scenarios.closed_tube import standing_wave
from warp_acoustics.solver import reference
from warp_acoustics.model.boundaries import Layer, Wall
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.model.geometry import tube as tube_set
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation
from warp_acoustics.model.sources import left_zone

C0, RHO0 = 340.0, 1.2
DX = 0.05
N = 60                                   # particles 0, dx, ..., (N - 1) dx
LO, HI = -0.5 * DX, (N - 0.5) * DX       # walls half a spacing beyond the end particles
N_STEPS = 40


def rel(a, b) -> float:
    """max |a - b| / max |b|."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def tube(jitter=0.0):
    ps = box_lattice(Box((LO,), (HI,), (False,)), DX, jitter=jitter, seed=4)
    if jitter > 0.0:  # unequal volumes too, so that a ghost with another particle's volume shows
        ps.volume = ps.volume * np.random.default_rng(1).uniform(0.8, 1.2, ps.n)
    return ps


def walls_of(kinds):
    return [Wall(kinds[0], LO, "low"), Wall(kinds[1], HI, "high")]


def random_state(n, seed=7):
    rng = np.random.default_rng(seed)
    return 1e-3 * rng.standard_normal(n), 1e-1 * rng.standard_normal((n, 1))


def run_nd(ps, structure, walls, steps=N_STEPS, initial=None, **kw):
    method = dict(dx=DX, h_ratio=1.3, cfl=0.9, check_interval=10, structure=structure)
    method.update(kw.pop("method", {}))
    cfg = SolverConfig(**method)
    sim = Simulation(ps, Medium(C0, RHO0), cfg, walls=walls, **kw)
    assert sim.structure.kind == structure
    snap = sim.run(steps * cfg.cfl * cfg.h_ratio * DX / C0, initial=random_state(ps.n) if initial is None else initial)
    return sim, snap


KINDS = [("rigid", "rigid"), ("release", "release"), ("rigid", "release")]
OPTIONS = [dict(), dict(correction="kgc"), dict(formulation="linear"), dict(diffusion=0.1),
           dict(correction="kgc", diffusion=0.1, diffusion_form="molteni")]


def ids(o):
    return "-".join(f"{k}={v}" for k, v in o.items()) or "plain"


@pytest.mark.parametrize("kinds", KINDS, ids="-".join)
@pytest.mark.parametrize("options", OPTIONS, ids=ids)
def test_band_with_walls_equals_the_csr_with_walls(kinds, options):
    ps = tube()
    sb, band = run_nd(ps, "band", walls_of(kinds), method=options)
    _, csr = run_nd(ps, "csr", walls_of(kinds), method=options)
    assert sb.structure.lead > 0 and sb.n_all > ps.n  # the low wall's ghosts: the rows that wrap are run
    assert np.max(np.abs(band.drho - random_state(ps.n)[0])) > 1e-4  # the run moved the state
    assert rel(band.drho, csr.drho) <= 1e-12 and rel(band.u, csr.u) <= 1e-12


@pytest.mark.parametrize("walls", [[Wall("rigid", LO, "low")], [Wall("release", HI, "high")]],
                         ids=["low-only", "high-only"])
def test_band_with_one_wall_and_a_jittered_set_equals_the_csr(walls):
    ps = tube(jitter=0.2)
    sb, band = run_nd(ps, "band", walls, method=dict(correction="kgc"))
    _, csr = run_nd(ps, "csr", walls, method=dict(correction="kgc"))
    assert (sb.structure.lead > 0) == (walls[0].side == "low")
    assert rel(band.drho, csr.drho) <= 1e-12 and rel(band.u, csr.u) <= 1e-12


def test_band_rows_with_walls_hold_the_csr_neighbours_with_its_weights():
    """Every row's neighbours (by position: the two runs number the ghosts differently) and weights."""
    ps = tube(jitter=0.2)
    walls = walls_of(("rigid", "release"))
    sb = Simulation(ps, Medium(C0, RHO0), SolverConfig(dx=DX, h_ratio=1.3, structure="band"), walls=walls)
    sc = Simulation(ps, Medium(C0, RHO0), SolverConfig(dx=DX, h_ratio=1.3, structure="csr"), walls=walls)
    xb = np.concatenate([ps.x[:, 0], sb.boundary.ghost_x[:, 0]])
    xc = np.concatenate([ps.x[:, 0], sc.boundary.ghost_x[:, 0]])
    bo, bn, bw = sb.structure.host_lists()
    co, cn, cw = sc.structure.host_lists()
    assert bo.size == ps.n + 1 and np.array_equal(bo, co[:ps.n + 1])
    for i in range(ps.n):
        b, c = slice(bo[i], bo[i + 1]), slice(co[i], co[i + 1])
        assert np.all(np.diff(xb[bn[b]]) > 0.0), i  # the band's order: ascending x, ghosts included
        order = np.argsort(xc[cn[c]])
        assert np.array_equal(xb[bn[b]], xc[cn[c]][order]), i
        np.testing.assert_allclose(bw[b], cw[c][order], rtol=1e-12, atol=0)


# -- the 1D solver's fast path with its walls --------------------------------------------------

@pytest.mark.parametrize("kinds", [("rigid", "rigid"), ("release", "rigid")], ids="-".join)
@pytest.mark.parametrize("options", [dict(diffusion=0.1), dict(h_ratio=1.3, correction="kgc", diffusion=0.1)],
                         ids=ids)
def test_band_with_walls_and_antuono_diffusion_matches_the_numpy_reference(kinds, options):
    """The ghosts carry their partners' density gradient G mirrored (the reference's images)."""
    ps = tube()
    walls = walls_of(kinds)
    options = dict(options)
    h_ratio = options.pop("h_ratio", 2.0)
    sim, snap = run_nd(ps, "band", walls, method=dict(h_ratio=h_ratio, cfl=0.9, **options))
    ref = reference.run(ps.x, ps.volume, RHO0, C0, "cubic", h_ratio * DX, sim.dt, sim.n_steps, walls=walls,
                        initial=random_state(ps.n), **options)
    assert np.max(np.abs(ref["drho"] - random_state(ps.n)[0])) > 1e-4
    np.testing.assert_allclose(snap.drho, ref["drho"], rtol=0, atol=1e-12 * np.abs(ref["drho"]).max())
    np.testing.assert_allclose(snap.u, ref["u"], rtol=0, atol=1e-12 * np.abs(ref["u"]).max())


def test_band_with_a_wall_and_antuono_diffusion_is_the_reference():
    """A driven wave reflected by a rigid wall half-way between two particles, kgc and Antuono's diffusion
    (the scene where the deleted 1D solver's ghosts, which took their own G, differed from the reference by
    about 2e-5 of the amplitude next to the wall): the band's ghosts take their partners' G mirrored, as
    the reference's images do, and the run is the reference to 1e-10 of the amplitude."""
    medium, dx = Medium(340.0, 1.0), 0.5
    zone = left_zone(-10.0, 0.0, 50.0, 50.0)
    ps = tube_set(-10.0, 41.0, dx)
    walls = (Wall("rigid", 40.25, "high"),)
    cfg = SolverConfig(dx=dx, cfl=0.5, h_ratio=1.3, correction="kgc", diffusion=0.1, structure="band")
    sim = Simulation(ps, medium, cfg, zones=[zone], walls=list(walls))
    snap = sim.run(0.16)
    ref = reference.run(ps.x, ps.volume, medium.rho0, medium.c0, "cubic", 1.3 * dx, sim.dt, sim.n_steps,
                        zones=[zone], walls=walls, correction="kgc", diffusion=0.1)
    assert np.max(np.abs(ref["p"][ref["x"][:, 0] > 35.0])) > 65.0
    for got, want, scale in ((snap.drho, ref["drho"], 50.0 / 340.0**2), (snap.u[:, 0], ref["u"][:, 0], 50.0 / 340.0)):
        assert np.max(np.abs(got - want)) / scale <= 1e-10


# -- the closed tube's mode against the exact standing wave --------------------------------------

def lattice_frequency(kernel, h, dx, k, c0, dt, corrected):
    """ω of a mode of wavenumber k on a uniform 1D lattice: the SPH gradient's symbol
    s(k) = Σ_{n >= 1} 2 dx |W'(n dx)| sin(k n dx) (divided by the moment Σ 2 dx |W'(n dx)| n dx with the
    gradient correction), ω_sd = c0 s(k), and the leapfrog's cos(ω dt) = 1 - (ω_sd dt)^2 / 2."""
    r = dx * np.arange(1, int(np.ceil(kernel.radius(h) / dx)) + 1)
    r = r[r < kernel.radius(h)]
    g = -kernel.dw_dr(r, h, dim=1)
    sym = np.sum(2.0 * dx * g * np.sin(k * r))
    if corrected:
        sym /= np.sum(2.0 * dx * g * r)
    return math.acos(1.0 - 0.5 * (c0 * sym * dt) ** 2) / dt


@pytest.mark.parametrize("kind", ["rigid", "release"])
@pytest.mark.parametrize("method", [dict(), dict(h_ratio=1.3, cfl=1.0, correction="kgc")], ids=ids)
def test_closed_tube_mode_is_the_exact_standing_wave(kind, method):
    """p = A cos(k (x - lo)) cos(ω t) between rigid walls, A sin(...) between release ones, k = m π / L.

    The walls half a spacing beyond the end particles make the mirrored set a periodic lattice
    of length 2 L, on which the mode's shape is exact and ω is the scheme's: ω(k) of the lattice
    (:func:`lattice_frequency`, within 1 % of c0 k at 40 particles per wavelength); the linear
    formulation, so that nothing but round-off is left. ``auto`` runs the band.
    """
    from warp_acoustics.physics.kernels import get_kernel

    n, mode, amp = 80, 2, 1.0
    lo, hi = -0.5 * DX, (n - 0.5) * DX
    ps = box_lattice(Box((lo,), (hi,), (False,)), DX)
    sim = Simulation(ps, Medium(C0, RHO0), SolverConfig(dx=DX, formulation="linear", **method),
                       walls=[Wall(kind, lo, "low"), Wall(kind, hi, "high")])
    assert sim.structure.kind == "band"
    x = ps.x[:, 0]
    drho0, u0 = standing_wave(x, lo, hi, mode, amp, C0, rigid=kind == "rigid")
    k = mode * math.pi / (hi - lo)
    snap = sim.run(2.6 * (2.0 * math.pi / (C0 * k)), initial=(drho0, u0[:, None]))
    omega = lattice_frequency(get_kernel("cubic"), sim.h, DX, k, C0, sim.dt, method.get("correction") == "kgc")
    assert abs(omega / (C0 * k) - 1.0) < 1e-2
    shape = np.cos(k * (x - lo)) if kind == "rigid" else np.sin(k * (x - lo))
    p_exact = amp * shape * math.cos(omega * sim.n_steps * sim.dt)
    err = np.max(np.abs(snap.p - p_exact)) / amp
    print(f"{kind} {method}: |p - exact| {err:.3g} of the amplitude, ω / c0 k - 1 = {omega / (C0 * k) - 1:.3g}")
    assert abs(math.cos(omega * sim.n_steps * sim.dt)) > 0.3  # not at a node in time
    assert err <= 1e-9


# -- what reads the walls' ghosts: probes, layers, several media, zones, point sources, checkpoints -------

def test_band_with_walls_sph_probes_at_the_walls_equal_the_csr():
    ps = tube()
    probes = [[0.0], [0.5 * LO], [1.0], [HI - 0.01 * DX]]  # next to (and at) the walls: they read ghosts
    rec = {}
    for st in ("band", "csr"):
        sim, _ = run_nd(ps, st, walls_of(("rigid", "release")), probes=probes, probe_interval=2)
        assert np.any(sim.probe_table[0][sim.probe_table[1] != 0.0] >= ps.n)  # ghosts are read
        rec[st] = sim.probe_record()
    assert np.max(np.abs(rec["band"]["p"])) > 1e-2
    assert rel(rec["band"]["p"], rec["csr"]["p"]) <= 1e-12 and rel(rec["band"]["u"], rec["csr"]["u"]) <= 1e-12


@pytest.mark.parametrize("absorber", ["damping", "pml"])
def test_band_with_a_wall_and_a_layer_equals_the_csr(absorber):
    ps = tube()
    layer = [Layer(HI - 0.8, 0.8, "high")]
    out = [run_nd(ps, st, [Wall("rigid", LO, "low")], layers=layer, absorber=absorber, steps=80,
                  method=dict(correction="kgc"))[1] for st in ("band", "csr")]
    assert rel(out[0].drho, out[1].drho) <= 1e-12 and rel(out[0].u, out[1].u) <= 1e-12


@pytest.mark.parametrize("form", ["riemann", "colagrossi"])
def test_band_with_walls_and_several_media_equals_the_csr(form):
    ps = tube()
    regions = [(Medium(500.0, 3.0), lambda x: x[:, 0] > 1.5)]  # a ghost of each medium
    out = [run_nd(ps, st, walls_of(("rigid", "release")), regions=regions, interface_form=form)[1]
           for st in ("band", "csr")]
    assert rel(out[0].drho, out[1].drho) <= 1e-12 and rel(out[0].u, out[1].u) <= 1e-12


def test_band_with_a_wall_a_zone_and_a_point_source_equals_the_csr():
    from warp_acoustics.model.point_sources import PointSource

    ps = box_lattice(Box((-1.0,), (HI,), (False,)), DX)
    zone = [left_zone(-1.0, 0.0, 5.0, 2 * math.pi * C0 / 1.0)]
    src = [PointSource((2.0,), 1e-3, "ricker", 400.0, 4e-3)]
    out = []
    for st in ("band", "csr"):
        sim = Simulation(ps, Medium(C0, RHO0), SolverConfig(dx=DX, h_ratio=1.3, structure=st, correction="kgc"),
                           zones=zone, walls=[Wall("rigid", HI, "high")], sources=src)
        out.append(sim.run(6.0 / C0))
    assert np.max(np.abs(out[1].p)) > 1.0
    assert rel(out[0].p, out[1].p) <= 1e-12 and rel(out[0].u, out[1].u) <= 1e-12


def test_band_with_walls_resumes_bit_for_bit():
    ps = tube()
    walls = walls_of(("rigid", "release"))
    cfg = SolverConfig(dx=DX, h_ratio=1.3, cfl=0.9, check_interval=10, structure="band", diffusion=0.1)
    t_end = N_STEPS * 0.9 * 1.3 * DX / C0
    saved = []
    whole = Simulation(ps, Medium(C0, RHO0), cfg, walls=walls).run(
        t_end, initial=random_state(ps.n), checkpoint_every=20, on_checkpoint=saved.append)
    assert saved
    again = Simulation(ps, Medium(C0, RHO0), cfg, walls=walls).run(t_end, initial=random_state(ps.n),
                                                                      resume=saved[0])
    assert np.array_equal(again.drho, whole.drho) and np.array_equal(again.u, whole.u)


# -- on several MPI ranks (parallel/ranks.py: a rank's rows of the band as CSR rows, ghosts included) --------

RANKS_DRIVER = r"""
import json
import numpy as np
from warp_acoustics.parallel import distributed as dist
from warp_acoustics.model.boundaries import Wall
from warp_acoustics.parallel.ranks import DistributedSimulation
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation
dx = 0.05
ps = box_lattice(Box((-0.5 * dx,), (3.0 - 0.5 * dx,), (False,)), dx)
walls = [Wall("rigid", -0.5 * dx, "low"), Wall("release", 3.0 - 0.5 * dx, "high")]
rng = np.random.default_rng(5)
initial = (1e-3 * rng.standard_normal(ps.n), 1e-1 * rng.standard_normal((ps.n, 1)))
probes = [[0.0], [1.5], [3.0 - dx]]  # SPH probes reading the walls' ghosts
same, local = [], []
for options in (dict(), dict(correction="kgc", diffusion=0.1), dict(diffusion=0.1, diffusion_form="molteni")):
    cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=1.0, structure="band", check_interval=10, **options)
    dsim = DistributedSimulation(ps, Medium(340.0, 1.0), cfg, walls=walls, probes=probes)
    local.append(not dsim.whole_build)
    many = dsim.run(0.005, initial=initial)
    record = dsim.probe_record()
    if dist.rank() == 0:
        sim = Simulation(ps, Medium(340.0, 1.0), cfg, walls=walls, probes=probes)
        one = sim.run(0.005, initial=initial)
        same.append(bool(np.array_equal(many.drho, one.drho) and np.array_equal(many.u, one.u)
                         and np.array_equal(record["p"], sim.probe_record()["p"])))
if dist.rank() == 0:
    print("@@" + json.dumps([same, local]), flush=True)
"""


@pytest.mark.parametrize("ranks", [2, 3])
def test_band_with_walls_on_ranks_gives_the_single_process_bits(ranks):
    from test_distributed import MISSING, ROOT, TIMEOUT, _env, _mpiexec

    if MISSING is not None:
        pytest.skip(MISSING)
    proc = subprocess.run([_mpiexec(), "-n", str(ranks), sys.executable, "-c", RANKS_DRIVER], cwd=ROOT,
                          capture_output=True, text=True, timeout=2 * TIMEOUT, env=_env())
    assert proc.returncode == 0, proc.stderr[-2000:]
    line = [s for s in proc.stdout.splitlines() if s.startswith("@@")]
    same, local = json.loads(line[0][2:])
    assert same == [True, True, True]
    # each rank builds only the ghosts its rows and its probes reach, with its slab's rows: no whole build
    assert local == [True, True, True]
