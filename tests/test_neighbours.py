"""Neighbour search: the hash-grid and all-pairs searches find the same, correct sets.

The yardstick is an independent NumPy search (warp_acoustics.reference.pairs)
and, for float32, the same distance test evaluated with NumPy in float32. Lists are
taken from the public ``Simulation(...).neighbours``.
"""

import numpy as np
import pytest

from scenarios import one_way
from warp_acoustics import KERNELS, Medium, Simulation, SolverConfig, lattice
from warp_acoustics import reference


def neighbour_pairs(x, radius):
    """(i, j) of the reference's exact float64 search, sorted by i then j."""
    i, j, _ = reference.pairs(x, radius)
    return i, j


def kernel_gradient(x, i, j, kernel, h):
    """dW_ij/dx_i of the reference for the 1D pairs (i, j), 1/m^2."""
    return reference.kernel_gradient(x[i] - x[j], kernel, h)[:, 0]


def neighbour_list(particles, dx, search, h_ratio=2.0, kernel="cubic", precision="float64", device="cpu"):
    cfg = SolverConfig(dx=dx, h_ratio=h_ratio, kernel=kernel, search=search, update="once",
                       precision=precision, device=device)
    sim = Simulation(particles, Medium(), cfg)
    nl = sim.neighbours
    return sim, nl.offsets.numpy(), nl.nbr.numpy(), nl.dwdx.numpy()


def pair_arrays(offsets, nbr):
    return np.repeat(np.arange(offsets.size - 1), np.diff(offsets)), nbr.astype(np.int64)


def pair_set(i, j):
    return set(zip(i.tolist(), j.tolist()))


def float32_pairs(x, radius):
    """Pairs passing |x_i - x_j| < radius evaluated entirely in float32 (what the device does)."""
    x32 = np.asarray(x, dtype=np.float32)
    d = np.abs(x32[:, None] - x32[None, :])
    hit = (d < np.float32(radius)) & ~np.eye(x32.size, dtype=bool)
    return pair_set(*np.nonzero(hit))


def assert_searches_identical(particles, dx, **kw):
    """hashgrid and allpairs lists agree bit for bit (offsets, order, ∂W/∂x); returns one of them."""
    sim, off_g, nbr_g, dw_g = neighbour_list(particles, dx, "hashgrid", **kw)
    _, off_a, nbr_a, dw_a = neighbour_list(particles, dx, "allpairs", **kw)
    np.testing.assert_array_equal(off_g, off_a)
    np.testing.assert_array_equal(nbr_g, nbr_a)
    np.testing.assert_array_equal(dw_g, dw_a)
    return sim, off_g, nbr_g, dw_g


@pytest.mark.parametrize("jitter", [0.0, 0.3])
@pytest.mark.parametrize("h_ratio", [1.3, 2.0])
@pytest.mark.parametrize("kernel", ["cubic", "quintic"])
def test_searches_agree_and_are_exact(kernel, h_ratio, jitter, device):
    """Both searches = the exact float64 set, rows ascending in j, ∂W/∂x as computed by NumPy."""
    dx = 0.1
    p = lattice(-2.0, 3.0, dx, jitter=jitter, seed=7)
    sim, off, nbr, dw = assert_searches_identical(p, dx, h_ratio=h_ratio, kernel=kernel, device=device)
    i, j = pair_arrays(off, nbr)
    ri, rj = neighbour_pairs(p.x, sim.radius)
    np.testing.assert_array_equal(i, ri)
    np.testing.assert_array_equal(j, rj)  # same order: sorted by i, then j
    k = KERNELS[kernel]
    h = h_ratio * dx
    expected = kernel_gradient(p.x, ri, rj, k, h)
    np.testing.assert_allclose(dw, expected, rtol=1e-12, atol=1e-12 * np.max(np.abs(expected)))
    if jitter == 0.0:
        # interior particles see every m dx < support h on each side: m = 1 .. ceil(support h/dx) - 1
        per_side = int(np.ceil(k.support * h_ratio)) - 1
        counts = np.diff(off)
        interior = (p.x > p.x[0] + k.support * h) & (p.x < p.x[-1] - k.support * h)
        assert np.all(counts[interior] == 2 * per_side)


@pytest.mark.parametrize("h_ratio", [1.3, 2.0])
def test_far_from_origin_float64_is_exact(h_ratio, device):
    """Near x = 150 m with dx = 1 mm the float64 searches still equal the exact set."""
    dx = 1e-3
    for jitter in (0.0, 0.3):
        p = lattice(150.0, 150.2, dx, jitter=jitter, seed=3)
        sim, off, nbr, _ = assert_searches_identical(p, dx, h_ratio=h_ratio, device=device)
        i, j = pair_arrays(off, nbr)
        assert pair_set(i, j) == pair_set(*neighbour_pairs(p.x, sim.radius))


@pytest.mark.parametrize("jitter", [0.0, 0.3])
@pytest.mark.parametrize("h_ratio", [1.3, 2.0])
def test_far_from_origin_float32_run_keeps_float64_geometry(h_ratio, jitter, device):
    """A float32 run near x = 150 m with dx = 1 mm still gets the exact float64 neighbours.

    At 150 m a float32 position has an ulp of 2^-16 m = 15 µm, 1.5 % of dx: a float32
    distance test there gains or loses pairs within an ulp of the cutoff (on the regular
    lattice at h/dx = 2 the cutoff 4 dx is a lattice distance, and a float32 test gains
    hundreds of pairs — checked below with NumPy so the premise is real). The fast path
    therefore searches and computes its weights in float64 whatever the run's precision,
    and only stores the weights in float32: the set must equal the float64 one and the
    stored weights must be the float64 weights rounded once.
    """
    dx, x0 = 1e-3, 150.0
    p = lattice(x0, x0 + 0.2, dx, jitter=jitter, seed=3)
    sim, off, nbr, dw = assert_searches_identical(p, dx, h_ratio=h_ratio, precision="float32", device=device)
    i, j = pair_arrays(off, nbr)
    exact = pair_set(*neighbour_pairs(p.x, sim.radius))
    assert pair_set(i, j) == exact
    if jitter == 0.0 and h_ratio == 2.0:
        # the premise: the same test done in float32 would not give the exact set
        assert float32_pairs(p.x, KERNELS["cubic"].radius(h_ratio * dx)) != exact
    # weights stored in the band are m_j dW/dx computed in float64, rounded to float32
    band = sim.band.m_dwdx.numpy()
    band = band.T if sim.band.column_major else band  # the GPU layout stores weight k of row i at [k, i]
    first = sim.band.first()
    assert band.dtype == np.float32
    mass = p.volume * 1.0  # rho0 = 1
    expected = (mass[j] * kernel_gradient(p.x, i, j, KERNELS["cubic"], h_ratio * dx)).astype(np.float32)
    np.testing.assert_array_equal(band[i, j - first[i]], expected)


@pytest.mark.parametrize("precision", ["float64", "float32"])
@pytest.mark.parametrize("update", ["once", "every_step"])
def test_searches_give_bit_identical_runs(update, precision, device):
    """A short one-way run gives bit-identical δρ, p and u with either search.

    With update = 'once' the rows are sorted by j; with 'every_step' the hash grid
    visits cells in increasing x and so, on ascending positions, the same j order as
    all-pairs; the sums are then performed in the same order.
    """
    sc = one_way.scene(t_end=0.05)
    snaps = {}
    for search in ("hashgrid", "allpairs"):
        cfg = SolverConfig(dx=0.5, h_ratio=1.3, search=search, update=update, precision=precision,
                           device=device)
        p = lattice(sc.x_min, sc.x_max, cfg.dx, sc.zones)
        snaps[search] = Simulation(p, sc.medium, cfg).run(sc.t_end)
    a, b = snaps["hashgrid"], snaps["allpairs"]
    assert a.step == b.step > 10
    assert np.max(np.abs(a.p)) > 1.0  # the wave has entered: not a trivially equal pair of zeros
    np.testing.assert_array_equal(a.drho, b.drho)
    np.testing.assert_array_equal(a.p, b.p)
    np.testing.assert_array_equal(a.u, b.u)


@pytest.mark.parametrize("scene", ["one_way", "counter_propagating"])
def test_every_1d_structure_gives_the_same_float64_run(scene, device):
    """The band, the hash grid and all pairs hand the same pairs and weights to the same summands.

    The step kernels are written once over a structure's loop (equations.make_step_kernels):
    the band sums its stored float64 weights in ascending j (its non-neighbour entries add
    exact zeros), the searches evaluate the same float64 weights in every call, also in
    ascending j. So the three runs agree bit for bit; a structure that visits a wrong j,
    misses one or weighs one wrongly does not.
    """
    from scenarios import counter_propagating

    module = one_way if scene == "one_way" else counter_propagating
    sc = module.scene(t_end=0.05) if scene == "one_way" else module.scene(t_end=0.05, zones="driven")
    runs = {}
    for name, kw in (("band", dict(update="once")), ("hashgrid", dict(update="every_step", search="hashgrid")),
                     ("allpairs", dict(update="every_step", search="allpairs"))):
        cfg = SolverConfig(dx=0.5, h_ratio=1.3, precision="float64", device=device, **kw)
        p = lattice(sc.x_min, sc.x_max, cfg.dx, sc.zones)
        runs[name] = Simulation(p, sc.medium, cfg).run(sc.t_end)
    band = runs["band"]
    assert np.max(np.abs(band.p)) > 1.0  # the wave has entered
    for name in ("hashgrid", "allpairs"):
        np.testing.assert_array_equal(runs[name].p, band.p)
        np.testing.assert_array_equal(runs[name].u, band.u)
