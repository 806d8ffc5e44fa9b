"""The NumPy reference scheme (warp_acoustics.solver.reference, any d): its neighbour list, its weights' identities, and its
waves against exact solutions (the periodic Gaussian pulse, a 3D monopole)."""

import numpy as np
import pytest

from warp_acoustics.physics import analytic as an
from warp_acoustics.solver import reference as rn
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.point_sources import PointSource

RHO0, C0 = 1.2, 340.0


def lattice(shape, dx, lo=None):
    lo = np.zeros(len(shape)) if lo is None else np.asarray(lo, dtype=float)
    axes = [lo[a] + dx * np.arange(n) for a, n in enumerate(shape)]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.reshape(-1, order="F") for g in grid], axis=-1)


def brute_pairs(x, radius, period):
    """Every ordered pair by the definition: min over the images on periodic axes (L >= 2 radius)."""
    rv = x[:, None, :] - x[None, :, :]
    for a, length in enumerate(period):
        if np.isfinite(length):
            rv[:, :, a] -= length * np.round(rv[:, :, a] / length)
    dist = np.linalg.norm(rv, axis=2)
    i, j = np.nonzero((dist < radius) & ~np.eye(len(x), dtype=bool))
    return i, j, rv[i, j]


@pytest.mark.parametrize("d, box", [(1, None), (2, None), (2, (3.0, np.inf)), (3, (2.0, 0.0, 2.5)),
                                    (3, (1.2, 1.2, 1.2)), (2, (0.9, 0.9))])
def test_pairs_equal_the_brute_force_search(d, box):
    """Cell list = all pairs by definition, with periodic wrap, a box straddling the origin, and
    periodic lengths below three cells (the cell offsets -1 and +1 coincide)."""
    rng = np.random.default_rng(d)
    n = 300
    period = np.full(d, np.inf) if box is None else np.where(np.array(box, float) == 0.0, np.inf, box)
    span = np.where(np.isfinite(period), period, 2.0)
    x = rng.uniform(-0.5, 0.5, (n, d)) * span + np.where(np.isfinite(period), 0.0, -0.3)
    radius = 0.41
    i, j, rv = rn.pairs(x, radius, box)
    bi, bj, brv = brute_pairs(x, radius, period)
    order = np.lexsort((bj, bi))
    np.testing.assert_array_equal(i, bi[order])
    np.testing.assert_array_equal(j, bj[order])
    np.testing.assert_allclose(rv, brv[order], rtol=0, atol=1e-14)
    assert i.size > 5 * n                                    # the radius finds many pairs
    if box is not None and np.any(np.isfinite(period)):
        assert np.any(np.abs(rv) < np.abs(x[i] - x[j]) - 1e-9)   # some pairs found only through the wrap


@pytest.mark.parametrize("shape, kernel, h_ratio", [((12, 14), "cubic", 1.3), ((10, 8, 9), "cubic", 1.3),
                                                    ((12, 12), "quintic", 1.0), ((9, 9, 9), "wendland_c2", 2.0)])
def test_weights_sum_to_zero_on_a_periodic_lattice(shape, kernel, h_ratio):
    """Σ_j w_ij = 0 for every i: on an exact periodic lattice every neighbour has its mirror."""
    dx = 0.1
    x = lattice(shape, dx, lo=-0.37 * np.ones(len(shape)))
    box = np.array(shape) * dx
    i, j, w = rn.weights(x, dx ** len(shape), RHO0, kernel, h_ratio * dx, box=box)
    n = x.shape[0]
    sums = np.stack([np.bincount(i, weights=w[:, a], minlength=n) for a in range(len(shape))], axis=-1)
    scale = np.max(np.abs(w))
    assert np.max(np.abs(sums)) < 1e-12 * scale
    # (pair counts may differ by round-off where support h is a lattice distance, where dW/dr = 0)


@pytest.mark.parametrize("d", [2, 3])
def test_kgc_gradient_of_a_linear_field_is_exact_on_jittered_particles(d):
    """Σ_j V_j (f_j - f_i) L_i grad_i W_ij = grad f on every particle of a 20 % jittered set,
    edge particles included; without the correction it is not."""
    rng = np.random.default_rng(7)
    dx = 0.1
    shape = (14, 12) if d == 2 else (8, 7, 9)
    x = lattice(shape, dx) + rng.uniform(-0.2, 0.2, (int(np.prod(shape)), d)) * dx
    vol = dx**d * rng.uniform(0.8, 1.2, x.shape[0])
    g = np.array([0.7, -1.9, 2.4][:d])
    f = x @ g + 3.0
    for correction, exact in (("kgc", True), ("none", False)):
        i, j, w = rn.weights(x, vol, RHO0, "cubic", 1.3 * dx, correction=correction)
        grad = np.stack([np.bincount(i, weights=(f[j] - f[i]) * w[:, a], minlength=x.shape[0])
                         for a in range(d)], axis=-1) / RHO0
        err = np.max(np.abs(grad - g)) / np.linalg.norm(g)
        assert bool(err < 1e-12) is exact, (correction, err)


def test_summation_by_parts():
    """With D u_i = Σ_j V_j (u_j - u_i)·grad_i W_ij and G f_i = Σ_j V_j (f_i + f_j) grad_i W_ij (the
    scheme's divergence and gradient, w_ij / rho0 = V_j grad_i W_ij), grad_i W_ij = -grad_j W_ji gives
    Σ_i V_i f_i (D u)_i = -Σ_i V_i u_i·(G f)_i on any particle set: the semi-discrete linear scheme
    conserves Σ V (p^2 / (2 rho0 c0^2) + rho0 |u|^2 / 2). The corrected weights lose the antisymmetry."""
    rng = np.random.default_rng(3)
    dx, d = 0.1, 2
    x = lattice((15, 13), dx) + rng.uniform(-0.3, 0.3, (195, 2)) * dx
    vol = dx**d * rng.uniform(0.7, 1.3, x.shape[0])
    f = rng.normal(size=x.shape[0])
    u = rng.normal(size=(x.shape[0], d))
    for correction, holds in (("none", True), ("kgc", False)):
        i, j, w = rn.weights(x, vol, RHO0, "cubic", 1.3 * dx, box=(1.5, 1.3), correction=correction)
        n = x.shape[0]
        div = np.bincount(i, weights=np.sum((u[j] - u[i]) * w, axis=1), minlength=n) / RHO0
        grad = np.stack([np.bincount(i, weights=(f[i] + f[j]) * w[:, a], minlength=n) for a in range(d)], -1) / RHO0
        lhs = np.sum(vol * f * div)
        rhs = -np.sum(vol[:, None] * u * grad)
        scale = np.sum(vol * np.abs(f) * np.abs(div))
        assert bool(abs(lhs - rhs) < 1e-12 * scale) is holds, (correction, lhs, rhs)


def test_linear_run_keeps_the_energy_on_jittered_particles():
    """Summation by parts makes the semi-discrete linear scheme conservative on any particle set;
    leapfrog then keeps the energy Σ V (p^2 / (2 rho0 c0^2) + rho0 |u|^2 / 2) within an O(dt^2)
    oscillation, with no drift over hundreds of steps (a one-sided pressure sum, equal to the
    symmetric one on a lattice, grows without bound here)."""
    rng = np.random.default_rng(5)
    n, dx = 24, 1.0 / 24
    x = lattice((n, n), dx) + rng.uniform(-0.2, 0.2, (n * n, 2)) * dx
    vol = dx * dx * rng.uniform(0.9, 1.1, n * n)
    p0, _ = an.periodic_gaussian((n, n), (0.0, 0.0), dx, (0.5, 0.5), 0.15, 1.0, C0, RHO0, 0.0)
    h = 1.3 * dx
    energy = lambda p, u: np.sum(vol * (p**2 / (2 * RHO0 * C0**2) + 0.5 * RHO0 * np.sum(u**2, axis=1)))
    e0 = energy(p0, np.zeros((n * n, 2)))
    for n_steps in (100, 400):
        out = rn.run(x, vol, RHO0, C0, "cubic", h, 0.5 * h / C0, n_steps, box=(1.0, 1.0), initial=dict(p=p0),
                     formulation="linear")
        assert abs(energy(out["p"], out["u"]) / e0 - 1.0) < 0.02


def pulse_error(n, correction, h_ratio=1.3, cfl=0.5):
    """rms error / amplitude of run() against the exact periodic Gaussian, 2D box 1 m, sigma 0.15 m."""
    length, sigma, t = 1.0, 0.15, 0.3 / C0
    dx = length / n
    h = h_ratio * dx
    shape = (n, n)
    x = lattice(shape, dx)
    p0, u0 = an.periodic_gaussian(shape, (0.0, 0.0), dx, (0.5, 0.45), sigma, 1.0, C0, RHO0, 0.0)
    n_steps = int(np.ceil(t / (cfl * h / C0)))
    out = rn.run(x, dx * dx, RHO0, C0, "cubic", h, t / n_steps, n_steps, box=(length, length),
                 initial=dict(p=p0, u=u0), correction=correction, formulation="linear")
    p, u = an.periodic_gaussian(shape, (0.0, 0.0), dx, (0.5, 0.45), sigma, 1.0, C0, RHO0, t)
    assert np.max(np.abs(p - p0)) > 0.5                     # the pulse has moved on
    err_u = np.sqrt(np.mean(np.sum((out["u"] - u) ** 2, axis=1))) * RHO0 * C0
    return np.sqrt(np.mean((out["p"] - p) ** 2)), err_u


def test_2d_pulse_converges_at_second_order_with_the_correction():
    """KGC makes the lattice derivative exact to first order, so error ∝ dx^2 (leapfrog at fixed
    CFL also O(dt^2)); the uncorrected cubic spline at h = 1.3 dx has a lattice gradient moment != 1
    and stalls (the paper's lesson, in 2D)."""
    errs = [pulse_error(n, "kgc") for n in (20, 40, 80)]
    p_err = np.array([e[0] for e in errs])
    u_err = np.array([e[1] for e in errs])
    orders_p = np.log2(p_err[:-1] / p_err[1:])
    orders_u = np.log2(u_err[:-1] / u_err[1:])
    assert np.all((orders_p > 1.7) & (orders_p < 2.4)), orders_p
    assert np.all((orders_u > 1.7) & (orders_u < 2.4)), orders_u
    assert p_err[-1] < 3e-3
    plain = pulse_error(80, "none")[0]
    assert plain > 1.5 * p_err[-1]


def test_3d_ricker_monopole_matches_the_exact_field():
    """A Ricker monopole in a 20^3 periodic box against the exact field summed over the periodic
    images, away from the source core. 5 spacings per wavelength at the pulse's highest significant
    frequency: the scheme's dispersion leaves a few per cent."""
    n, length, f0 = 20, 1.0, 200.0
    dx = length / n
    h = 1.3 * dx
    x = lattice((n,) * 3, dx)
    src = PointSource((length / 2,) * 3, 1e-4, "ricker", f0, delay=1.1 / f0)
    t = 1.1 / f0 + 0.35 / C0
    n_steps = int(np.ceil(t / (1.0 * h / C0)))
    out = rn.run(x, dx**3, RHO0, C0, "cubic", h, t / n_steps, n_steps, box=(length,) * 3, sources=[src],
                 h_source=2.0 * dx, correction="kgc", formulation="linear")
    r = np.linalg.norm(x - np.array(src.position), axis=1)
    shell = (r > 0.2) & (r < 0.45)
    exact = an.superpose(x[shell], [src], t, RHO0, C0, 3, box=(length,) * 3)
    scale = np.max(np.abs(exact))
    err = np.sqrt(np.mean((out["p"][shell] - exact) ** 2)) / scale
    assert err < 0.04, err
    # the fall-off: r p at the crest is constant (1/r spreading), as in the SPH field
    assert np.corrcoef(out["p"][shell], exact)[0, 1] > 0.99


def monopole_2d_error(n):
    """rms error / peak of a 2D Ricker monopole (h_source = 3 dx) against the exact field over the
    periodic images, on the ring 0.25 m < r < 0.75 m of a 2 m periodic box."""
    length, f0 = 2.0, 170.0
    dx = length / n
    h = 1.3 * dx
    x = lattice((n, n), dx)
    src = PointSource((length / 2 + 0.3 * dx, length / 2 - 0.2 * dx), 1e-3, "ricker", f0, delay=1.2 / f0)
    t = 1.2 / f0 + 0.5 / C0
    n_steps = int(np.ceil(t / (0.5 * h / C0)))
    out = rn.run(x, dx * dx, RHO0, C0, "cubic", h, t / n_steps, n_steps, box=(length, length), sources=[src],
                 h_source=3.0 * dx, correction="kgc", formulation="linear")
    r = np.linalg.norm(x - np.array(src.position), axis=1)
    ring = (r > 0.25) & (r < 0.75)
    exact = an.superpose(x[ring], [src], t, RHO0, C0, 2, box=(length, length))
    return np.sqrt(np.mean((out["p"][ring] - exact) ** 2)) / np.max(np.abs(exact))


def test_2d_ricker_monopole_converges_to_the_exact_field():
    """12.5 and 25 spacings per wavelength at the pulse's highest significant frequency."""
    coarse, fine = monopole_2d_error(40), monopole_2d_error(80)
    assert fine < 0.02 and coarse > 2.0 * fine, (coarse, fine)


def test_source_injects_its_volume_velocity():
    """Σ_i V_i wts_i = 1, and on a periodic lattice (Σ_j w_ij = 0 both ways, linear rates) the total
    Σ_i V_i δρ_i grows by exactly rho0 Σ_n dt Q(t^n + dt/2): the source's mass and its time level."""
    n, dx = 16, 0.1
    x = lattice((n, n), dx)
    src = PointSource((0.73, 0.81), 2e-3, "gaussian", 150.0, delay=0.006)
    [(idx, wts)] = rn.source_weights(x, dx * dx, [src], "cubic", 2.0 * dx, box=(1.6, 1.6))
    assert abs(np.sum(dx * dx * wts) - 1.0) < 1e-14
    dt, n_steps = 2e-4, 37
    out = rn.run(x, dx * dx, RHO0, C0, "cubic", 1.3 * dx, dt, n_steps, box=(1.6, 1.6), sources=[src],
                 h_source=2.0 * dx, formulation="linear")
    want = RHO0 * dt * np.sum(src.q(dt * (np.arange(n_steps) + 0.5)))
    assert want > 0.3 * RHO0 * src.amplitude / src.frequency
    assert abs(dx * dx * np.sum(out["drho"]) - want) < 1e-12 * want


def test_run_without_steps_returns_the_initial_state_and_paper_rates_differ():
    n, dx = 12, 0.1
    x = lattice((n, n), dx)
    p0, _ = an.periodic_gaussian((n, n), (0.0, 0.0), dx, (0.6, 0.6), 0.25, 5e4, C0, RHO0, 0.0)
    u0 = np.random.default_rng(1).normal(size=(n * n, 2))
    out = rn.run(x, dx * dx, RHO0, C0, "cubic", 1.3 * dx, 1e-4, 0, box=(1.2, 1.2), initial=dict(p=p0, u=u0))
    np.testing.assert_allclose(out["p"], p0, rtol=1e-15)
    np.testing.assert_allclose(out["u"], u0, rtol=1e-14, atol=1e-14)
    a = rn.run(x, dx * dx, RHO0, C0, "cubic", 1.3 * dx, 1e-4, 5, box=(1.2, 1.2), initial=dict(p=p0))
    b = rn.run(x, dx * dx, RHO0, C0, "cubic", 1.3 * dx, 1e-4, 5, box=(1.2, 1.2), initial=dict(p=p0),
               formulation="linear")
    # a strong pulse (δρ/ρ0 = 0.35): the paper's ρ0 + δρ factors change the result at that order
    assert np.max(np.abs(a["p"] - b["p"])) > 1e-3 * np.max(np.abs(p0))


@pytest.mark.parametrize("call, field", [
    (lambda: rn.pairs(np.zeros((3, 4)), 0.1), "x"),
    (lambda: rn.pairs(np.array([[0.0, np.nan]]), 0.1), "x"),
    (lambda: rn.pairs(np.zeros((3, 2)), 0.0), "radius"),
    (lambda: rn.pairs(np.zeros((3, 2)), 0.1, box=(1.0,)), "box"),
    (lambda: rn.pairs(np.zeros((3, 2)), 0.6, box=(1.0, np.inf)), "box"),
    (lambda: rn.weights(np.zeros((3, 2)), 1.0, RHO0, "cubic", 0.1), "x"),          # coincident particles
    (lambda: rn.weights(lattice((4, 4), 0.1), -1.0, RHO0, "cubic", 0.1), "volume"),
    (lambda: rn.weights(lattice((4, 4), 0.1), 0.01, RHO0, "cubic", 0.1, correction="csph"), "correction"),
    (lambda: rn.weights(lattice((4, 4), 0.1), 0.01, RHO0, "spline", 0.1), "kernel"),
    (lambda: rn.weights(np.array([[0.0, 0.0], [5.0, 5.0]]), 0.01, RHO0, "cubic", 0.1, correction="kgc"),
     "correction"),
    (lambda: rn.source_weights(lattice((4, 4), 0.1), 0.01, [PointSource((9.0, 9.0), 1.0)], "cubic", 0.1), "sources"),
    (lambda: rn.source_weights(lattice((4, 4), 0.1), 0.01, [PointSource((0.1,), 1.0)], "cubic", 0.1), "sources"),
    (lambda: rn.run(lattice((4, 4), 0.1), 0.01, RHO0, C0, "cubic", 0.13, 1e-4, -1), "n_steps"),
    (lambda: rn.run(lattice((4, 4), 0.1), 0.01, RHO0, C0, "cubic", 0.13, 0.0, 1), "dt"),
    (lambda: rn.run(lattice((4, 4), 0.1), 0.01, RHO0, C0, "cubic", 0.13, 1e-4, 1, formulation="x"), "formulation"),
    (lambda: rn.run(lattice((4, 4), 0.1), 0.01, RHO0, C0, "cubic", 0.13, 1e-4, 1, initial=dict(q=1)), "initial"),
])
def test_bad_input_names_the_parameter(call, field):
    with pytest.raises(ConfigError) as info:
        call()
    assert info.value.parameter == field


@pytest.mark.parametrize("n, h_ratio", [(2000, 2.0), (20001, 2.0), (20001, 1.3)])
def test_pairs_at_the_cut_off_on_a_lattice_equal_the_brute_force_test(n, h_ratio):
    """Where the cut-off support h is a lattice distance (cubic, h = 2 dx: 4 dx) round-off puts some of
    those pairs just inside: the cell list must keep exactly the pairs |x_i - x_j| < radius, which a cell
    index rounded across a cell face would lose."""
    from warp_acoustics.model.geometry import tube
    from scenarios import one_way

    sc = one_way.scene()
    dx = (sc.x_max - sc.x_min) / (n - 1)
    x = tube(sc.x_min, sc.x_max, dx).x[:, 0]               # x = j dx: the 1D benchmarks' particle sets
    n = x.size
    radius = 2.0 * h_ratio * dx
    i, j, _ = rn.pairs(x, radius)
    lo = np.searchsorted(x, x - 1.01 * radius)
    hi = np.searchsorted(x, x + 1.01 * radius)
    cand_i = np.repeat(np.arange(n), hi - lo)
    cand_j = np.concatenate([np.arange(a, b) for a, b in zip(lo, hi)])
    keep = (cand_i != cand_j) & (np.abs(x[cand_i] - x[cand_j]) < radius)
    np.testing.assert_array_equal(i, cand_i[keep])
    np.testing.assert_array_equal(j, cand_j[keep])


@pytest.mark.parametrize("kind, correction, diffusion", [("rigid", "kgc", 0.2), ("release", "none", 0.2),
                                                         ("release", "kgc", 0.0)])
def test_walls_are_the_periodic_box_of_the_images(kind, correction, diffusion):
    """A 2D room closed by four walls of one kind (corners: ghosts of ghosts) = the periodic box of its
    images (the room and its mirror images, δρ even through a rigid wall, odd through a release one):
    the walls' ghosts, their signs and their mirrored G (Antuono's diffusion) against the definition."""
    from warp_acoustics.model.boundaries import Wall

    dx, counts = 0.05, (10, 7)
    lengths = [n * dx for n in counts]
    cells = lambda lo, cnt: lattice(cnt, dx, lo=np.asarray(lo) + 0.5 * dx)  # noqa: E731
    room = cells([0.0, 0.0], counts)
    doubled = cells([-lengths[0], -lengths[1]], [2 * n for n in counts])
    walls = [Wall(kind, 0.0, "low", a) for a in range(2)] + [Wall(kind, lengths[a], "high", a) for a in range(2)]
    rng = np.random.default_rng(7)
    drho_room = 1e-4 * rng.standard_normal(room.shape[0])
    key = lambda x: [tuple(v) for v in np.floor(x / dx).astype(np.int64)]  # noqa: E731
    where = {k: i for i, k in enumerate(key(room))}
    src = [where[tuple(np.where(c < 0, -c - 1, c))] for c in np.floor(doubled / dx).astype(np.int64)]
    flips = (doubled < 0).sum(axis=1)
    drho_doubled = drho_room[src] * ((-1.0) ** flips if kind == "release" else 1.0)
    h, dt, steps = 1.3 * dx, 0.6 * 1.3 * dx / C0, 20
    kw = dict(correction=correction, formulation="linear", diffusion=diffusion)
    mine = rn.run(room, dx * dx, RHO0, C0, "cubic", h, dt, steps, walls=walls, initial=(drho_room, 0.0), **kw)
    images = rn.run(doubled, dx * dx, RHO0, C0, "cubic", h, dt, steps, box=(2 * lengths[0], 2 * lengths[1]),
                    initial=(drho_doubled, 0.0), **kw)
    inside = doubled.min(axis=1) > 0
    order = [where[k] for k in key(doubled[inside])]
    scale = np.abs(images["drho"]).max()
    np.testing.assert_allclose(mine["drho"][order], images["drho"][inside], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(mine["u"][order], images["u"][inside], rtol=0, atol=1e-12 * np.abs(images["u"]).max())
    assert np.abs(images["drho"][inside] - drho_room[order]).max() > 0.1 * scale
