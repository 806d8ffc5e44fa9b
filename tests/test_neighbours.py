"""Neighbours of the one solver's 1D structures: the hash-grid and all-pairs searches find the same, correct sets.

The yardstick is an independent NumPy search (warp_acoustics.solver.reference.pairs / weights)
and, for float32, the same distance test evaluated with NumPy in float32. Lists are
taken from Simulation's public structure: ``structure.host_lists()`` (band and CSR:
rows, neighbours, stored weights) and ``structure.counts`` (every structure, the
lattice and the per-call search included).
"""

import numpy as np
import pytest

from scenarios import one_way
from warp_acoustics import KERNELS, Medium, SolverConfig
from warp_acoustics.solver import reference
from warp_acoustics.model.geometry import tube
from warp_acoustics.solver.simulation import Simulation

MEDIUM = Medium(340.0, 1.25)  # rho0 != 1: a weight that forgot m_j = rho0 V_j shows
STORED = ["band", "csr"]      # the structures that store their rows and weights (host_lists)


def search_radius(sim):
    """The support less 1e-9 of it, m: pairs at the support add F'(support) = 0, and the float64 structures
    drop them rather than let round-off add them (structures/csr.py, band.py)."""
    return sim.radius * (1.0 - 1e-9)


def neighbour_pairs(x, radius):
    """(i, j) of the reference's exact float64 search, sorted by i then j."""
    i, j, _ = reference.pairs(x, radius)
    return i, j


def reference_weights(ps, sim, kernel):
    """(i, j, m_j ∂W_ij/∂x_i (P,)) of the reference at the structures' search radius, rho0 V_j in kg."""
    i, j, rv = reference.pairs(ps.x, search_radius(sim))
    w = MEDIUM.rho0 * ps.volume[j] * reference.kernel_gradient(rv, KERNELS[kernel], sim.h)[:, 0]
    return i, j, w


def simulation(ps, dx, search="hashgrid", h_ratio=2.0, kernel="cubic", precision="float64", device="cpu", **kw):
    cfg = SolverConfig(dx=dx, h_ratio=h_ratio, kernel=kernel, search=search, precision=precision, device=device,
                       **kw)
    return Simulation(ps, MEDIUM, cfg)


def neighbour_lists(ps, dx, structure, search, **kw):
    """(sim, offsets, nbr, w (P,)) of ``structure`` built with ``search``."""
    sim = simulation(ps, dx, search, structure=structure, **kw)
    assert sim.structure.kind == structure
    off, nbr, w = sim.structure.host_lists()
    assert w.shape == (nbr.size, 1)
    return sim, off, nbr, w[:, 0]


def pair_arrays(offsets, nbr):
    return np.repeat(np.arange(offsets.size - 1), np.diff(offsets)), nbr.astype(np.int64)


def pair_set(i, j):
    return set(zip(i.tolist(), j.tolist()))


def reference_counts(x, radius):
    i, _ = neighbour_pairs(x, radius)
    return np.bincount(i, minlength=x.shape[0])


def float32_pairs(x, radius):
    """Pairs passing |x_i - x_j| < radius evaluated entirely in float32 (what a float32 search does)."""
    x32 = np.asarray(x, dtype=np.float32).reshape(-1)
    d = np.abs(x32[:, None] - x32[None, :])
    hit = (d < np.float32(radius)) & ~np.eye(x32.size, dtype=bool)
    return pair_set(*np.nonzero(hit))


def assert_searches_identical(ps, dx, structure, **kw):
    """hashgrid and allpairs fill ``structure`` bit for bit (offsets, order, weights); returns one of them."""
    sim, off_g, nbr_g, w_g = neighbour_lists(ps, dx, structure, "hashgrid", **kw)
    _, off_a, nbr_a, w_a = neighbour_lists(ps, dx, structure, "allpairs", **kw)
    np.testing.assert_array_equal(off_g, off_a)
    np.testing.assert_array_equal(nbr_g, nbr_a)
    np.testing.assert_array_equal(w_g, w_a)
    return sim, off_g, nbr_g, w_g


@pytest.mark.parametrize("structure", STORED)
@pytest.mark.parametrize("jitter", [0.0, 0.3])
@pytest.mark.parametrize("h_ratio", [1.3, 2.0])
@pytest.mark.parametrize("kernel", ["cubic", "quintic"])
def test_searches_agree_and_are_exact(kernel, h_ratio, jitter, structure, device):
    """Both searches = the exact float64 set, rows ascending in j, m_j ∂W/∂x as computed by NumPy; the
    per-call search and (on the exact lattice) the lattice count the same neighbours."""
    dx = 0.1
    ps = tube(-2.0, 3.0, dx, jitter=jitter, seed=7)
    x = ps.x[:, 0]
    sim, off, nbr, w = assert_searches_identical(ps, dx, structure, h_ratio=h_ratio, kernel=kernel, device=device)
    i, j = pair_arrays(off, nbr)
    ri, rj, rw = reference_weights(ps, sim, kernel)
    np.testing.assert_array_equal(i, ri)
    np.testing.assert_array_equal(j, rj)  # same order: sorted by i, then j
    np.testing.assert_allclose(w, rw, rtol=1e-12, atol=1e-12 * np.max(np.abs(rw)))
    counts = np.bincount(ri, minlength=ps.n)
    for other in [dict(update="every_step"), dict(update="every_step", search="allpairs")] + (
            [dict(structure="lattice")] if jitter == 0.0 else []):
        kw = dict(other)
        search = kw.pop("search", "hashgrid")
        st = simulation(ps, dx, search, h_ratio=h_ratio, kernel=kernel, device=device, **kw).structure
        assert st.kind == ("lattice" if "structure" in kw else "search")
        np.testing.assert_array_equal(st.counts, counts)
    if jitter == 0.0:
        # interior particles see every m dx < support h on each side: m = 1 .. ceil(support h/dx) - 1
        k = KERNELS[kernel]
        per_side = int(np.ceil(k.support * h_ratio)) - 1
        interior = (x > x[0] + k.support * h_ratio * dx) & (x < x[-1] - k.support * h_ratio * dx)
        assert np.all(np.diff(off)[interior] == 2 * per_side)


@pytest.mark.parametrize("structure", STORED)
@pytest.mark.parametrize("h_ratio", [1.3, 2.0])
def test_far_from_origin_float64_is_exact(h_ratio, structure, device):
    """Near x = 150 m with dx = 1 mm the float64 searches still equal the exact set."""
    dx = 1e-3
    for jitter in (0.0, 0.3):
        ps = tube(150.0, 150.2, dx, jitter=jitter, seed=3)
        sim, off, nbr, _ = assert_searches_identical(ps, dx, structure, h_ratio=h_ratio, device=device)
        i, j = pair_arrays(off, nbr)
        assert pair_set(i, j) == pair_set(*neighbour_pairs(ps.x, search_radius(sim)))
        search = simulation(ps, dx, h_ratio=h_ratio, device=device, update="every_step").structure
        np.testing.assert_array_equal(search.counts, reference_counts(ps.x, search_radius(sim)))


@pytest.mark.parametrize("structure", STORED)
@pytest.mark.parametrize("jitter", [0.0, 0.3])
@pytest.mark.parametrize("h_ratio", [1.3, 2.0])
def test_far_from_origin_float32_run_keeps_float64_geometry(h_ratio, jitter, structure, device):
    """A float32 run near x = 150 m with dx = 1 mm still gets the exact float64 neighbours.

    At 150 m a float32 position has an ulp of 2^-16 m = 15 µm, 1.5 % of dx: a float32
    distance test there gains or loses pairs within an ulp of the cutoff (on the regular
    lattice at h/dx = 2 the cutoff 4 dx is a lattice distance, and a float32 test gains
    hundreds of pairs — checked below with NumPy so the premise is real). The stored
    structures therefore search and compute their weights in float64 whatever the run's
    precision, and only store the weights in float32: the set must equal the float64 one
    and the stored weights must be the float64 weights rounded once. (The per-call search
    measures in the run's precision and loses this: tests/test_search_nd.py.)
    """
    dx, x0 = 1e-3, 150.0
    ps = tube(x0, x0 + 0.2, dx, jitter=jitter, seed=3)
    sim, off, nbr, w = assert_searches_identical(ps, dx, structure, h_ratio=h_ratio, precision="float32",
                                                 device=device)
    i, j = pair_arrays(off, nbr)
    exact = pair_set(*neighbour_pairs(ps.x, search_radius(sim)))
    assert pair_set(i, j) == exact
    if jitter == 0.0 and h_ratio == 2.0:
        # the premise: the same test done in float32 would not give the exact set
        assert float32_pairs(ps.x, KERNELS["cubic"].radius(h_ratio * dx)) != exact
    # weights stored are m_j dW/dx computed in float64, rounded to float32
    ri, rj, rw = reference_weights(ps, sim, "cubic")
    assert np.array_equal(ri, i) and np.array_equal(rj, j)
    np.testing.assert_array_equal(w, rw.astype(np.float32).astype(np.float64))


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("structure", ["band", "csr", "search"])
def test_searches_give_bit_identical_runs(structure, precision, device):
    """A short one-way run gives bit-identical δρ, p and u with either search.

    The stored structures' rows are sorted by j; the per-call search visits the hash grid's
    cells in increasing x and so, on ascending positions, the same j order as all-pairs;
    the sums are then performed in the same order.
    """
    sc = one_way.scene(t_end=0.05)
    snaps = {}
    ps = tube(sc.x_min, sc.x_max, 0.5)
    for search in ("hashgrid", "allpairs"):
        kw = dict(update="every_step") if structure == "search" else dict(structure=structure)
        cfg = SolverConfig(dx=0.5, h_ratio=1.3, search=search, precision=precision, device=device, **kw)
        sim = Simulation(ps, sc.medium, cfg, zones=sc.zones)
        assert sim.structure.kind == structure
        snaps[search] = sim.run(sc.t_end)
    a, b = snaps["hashgrid"], snaps["allpairs"]
    assert a.step == b.step > 10
    assert np.max(np.abs(a.p)) > 1.0  # the wave has entered: not a trivially equal pair of zeros
    np.testing.assert_array_equal(a.drho, b.drho)
    np.testing.assert_array_equal(a.p, b.p)
    np.testing.assert_array_equal(a.u, b.u)


@pytest.mark.parametrize("scene", ["one_way", "counter_propagating"])
def test_every_1d_structure_gives_the_same_float64_run(scene, device):
    """The band, the CSR and the per-call search hand the same pairs and weights to the same summands.

    The step kernels are written once over a structure's loop (step_kernels): the band sums
    its stored float64 weights in ascending j (its non-neighbour entries add exact zeros),
    the CSR its stored rows sorted by j, the search evaluates the same float64 weights in
    every call, also in ascending j. So the runs agree bit for bit; a structure that visits
    a wrong j, misses one or weighs one wrongly does not. The lattice's weights are computed
    from the offsets m dx, not from x_j - x_i: it agrees to round-off (1e-12 of the amplitude
    is far above the 1e-15 its last bits differ by, and far below any real fault).
    """
    from scenarios import counter_propagating

    module = one_way if scene == "one_way" else counter_propagating
    sc = module.scene(t_end=0.05) if scene == "one_way" else module.scene(t_end=0.05, zones="driven")
    ps = tube(sc.x_min, sc.x_max, 0.5)
    runs = {}
    for name, kw in (("band", dict(structure="band")), ("csr", dict(structure="csr")),
                     ("lattice", dict(structure="lattice")),
                     ("hashgrid", dict(update="every_step", search="hashgrid")),
                     ("allpairs", dict(update="every_step", search="allpairs"))):
        cfg = SolverConfig(dx=0.5, h_ratio=1.3, precision="float64", device=device, **kw)
        runs[name] = Simulation(ps, sc.medium, cfg, zones=sc.zones).run(sc.t_end)
    band = runs["band"]
    assert np.max(np.abs(band.p)) > 1.0  # the wave has entered
    for name in ("csr", "hashgrid", "allpairs"):
        np.testing.assert_array_equal(runs[name].p, band.p)
        np.testing.assert_array_equal(runs[name].u, band.u)
    np.testing.assert_allclose(runs["lattice"].p, band.p, rtol=0, atol=1e-12 * sc.p_ref)
    np.testing.assert_allclose(runs["lattice"].u, band.u, rtol=0,
                               atol=1e-12 * sc.p_ref / (sc.medium.rho0 * sc.medium.c0))
