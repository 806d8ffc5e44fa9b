"""The fourth-order gradient (order=4, physics/high_order.py): exactness, the structures against the NumPy
reference, the leapfrog limit found where predicted, fitted orders of convergence on exact solutions,
and the combinations phase 1 refuses."""

import numpy as np
import pytest

from warp_acoustics.errors import ConfigError, SimulationDiverged
from warp_acoustics.model.boundaries import Wall
from warp_acoustics.model.config import Medium, SolverConfig, check_config
from warp_acoustics.model.geometry import Box, box_lattice, cube
from warp_acoustics.physics import analytic, high_order
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.solver import reference_high_order
from warp_acoustics.solver.simulation import Simulation

CUBIC = get_kernel("cubic")
C0, RHO0 = 340.0, 1.2


def _pulse_1d(dx, order, cfl, t_end=0.0075, length=10.0, sigma=0.5, h_ratio=1.3, structure="auto", **kw):
    """rms error / amplitude of a 1D periodic Gaussian pulse released at rest, against the exact series
    (analytic.periodic_gaussian); ct = L/4 so that the two halves' phase errors do not cancel."""
    ps = box_lattice(Box((0.0,), (length,), (True,)), dx)
    p0, _ = analytic.periodic_gaussian((ps.n,), (0.0,), dx, (length / 2,), sigma, 1.0, C0, RHO0, 0.0)
    cfg = SolverConfig(dx=dx, h_ratio=h_ratio, cfl=cfl, correction="kgc", formulation="linear", order=order,
                       structure=structure, **kw)
    sim = Simulation(ps, Medium(C0, RHO0), cfg)
    snap = sim.run(t_end, initial=(p0.ravel() / C0**2, np.zeros((ps.n, 1))))
    pe, _ = analytic.periodic_gaussian((ps.n,), (0.0,), dx, (length / 2,), sigma, 1.0, C0, RHO0, snap.t)
    return float(np.sqrt(np.mean((snap.p - pe.ravel()) ** 2)))


def _slope(dxs, errs):
    return float(np.polyfit(np.log(dxs), np.log(errs), 1)[0])


# ---- the derivative ------------------------------------------------------------------------------


def test_1d_weights_are_the_fourth_order_central_difference():
    """Five points i-2..i+2 (support 2.6 dx): the fit of a cubic interpolates, whatever the kernel's window:
    f' = (f_{-2} - 8 f_{-1} + 8 f_1 - f_2) / 12."""
    for name in ("cubic", "wendland_c2"):
        o = high_order.lattice_offsets(get_kernel(name), 1.3, 1)
        g = high_order.offset_gradient(o, get_kernel(name), 1.3, 1)
        assert o.ravel().tolist() == [-2.0, -1.0, 1.0, 2.0]
        np.testing.assert_allclose(g.ravel(), [1 / 12, -2 / 3, 2 / 3, -1 / 12], rtol=0, atol=1e-14)


@pytest.mark.parametrize("dim,h_ratio", [(2, 1.3), (2, 2.0), (3, 1.3)])
def test_lattice_derivative_is_exact_for_quartics(dim, h_ratio):
    """On the symmetric lattice the fitted weights are odd: exact for every polynomial of degree <= 4."""
    o = high_order.lattice_offsets(CUBIC, h_ratio, dim)
    g = high_order.offset_gradient(o, CUBIC, h_ratio, dim)
    np.testing.assert_allclose(g, -g[::-1], atol=1e-13)  # offsets are sorted: -o sits at the mirror index
    rng = np.random.default_rng(1)
    for _ in range(3):
        a, b = rng.normal(size=dim), rng.normal(size=dim)
        x0 = rng.normal(size=dim)
        f = lambda x: (x @ a) ** 4 + (x @ a) ** 2 * (x @ b) + (x @ b) ** 3  # noqa: E731
        grad = 4 * (x0 @ a) ** 3 * a + 2 * (x0 @ a) * (x0 @ b) * a + (x0 @ a) ** 2 * b + 3 * (x0 @ b) ** 2 * b
        np.testing.assert_allclose(g.T @ (f(x0 + o) - f(x0)), grad, rtol=1e-11, atol=1e-11)


def test_fitted_derivative_of_a_sine_converges_at_fourth_order():
    """|Σ g_o sin(k (x + o dx)) / dx - k cos(kx)| falls 16-fold per halving of dx (2D lattice, along a diagonal)."""
    o = high_order.lattice_offsets(CUBIC, 1.3, 2)
    g = high_order.offset_gradient(o, CUBIC, 1.3, 2)
    k = np.array([1.0, 0.5])
    errs = []
    for dx in (0.4, 0.2, 0.1):
        x0 = np.array([0.3, 0.1])
        num = g.T @ np.sin((x0 + o * dx) @ k) / dx
        errs.append(np.abs(num - k * np.cos(x0 @ k)).max())
    assert 3.8 < np.log2(errs[0] / errs[1]) < 4.2 and 3.8 < np.log2(errs[1] / errs[2]) < 4.2, errs


def test_too_small_a_support_is_refused():
    """h = dx (support 2 dx) reaches no second neighbour along the axes: no cubic fits."""
    with pytest.raises(ConfigError, match="h_ratio"):
        SolverConfig(dx=0.1, h_ratio=1.0, order=4, cfl=0.5).validate()


# ---- the structures against the NumPy reference ----------------------------------------------------


def _lattice_2d(dx=0.25, n=12):
    return box_lattice(cube(2, n * dx, periodic=True), dx)


@pytest.mark.parametrize("structure,time_correction", [("lattice", True), ("csr", False), ("csr", True)])
def test_stored_weights_are_the_numpy_reference(structure, time_correction):
    """The set-up folds the weights for the nominal step dt = cfl h / c0: nu2 = (cfl h)^2 / 24 with the correction."""
    ps = _lattice_2d()
    sim = Simulation(ps, Medium(C0, RHO0), SolverConfig(dx=ps.dx, h_ratio=1.3, cfl=0.5, order=4,
                                                        structure=structure, time_correction=time_correction))
    nu2 = (0.5 * sim.h) ** 2 / 24.0 if time_correction else 0.0
    i, j, w = reference_high_order.fitted_weights(ps.x, ps.volume, RHO0, CUBIC, sim.h, ps.box.period(), nu2=nu2)
    ref = {(a, b): v for a, b, v in zip(i, j, w)}
    st = sim.structure
    if structure == "lattice":  # every row holds the same weights, offset by offset
        assert st.kind == "lattice"
        nx = ps.shape[0]
        for o, wv in zip(st.offsets, st.weights):
            jj = (o[0] % nx) + nx * (o[1] % nx)  # the neighbour of particle 0 at offset o
            np.testing.assert_allclose(wv, ref[(0, jj)], rtol=1e-12, atol=1e-12 * np.abs(w).max())
    else:
        offsets, nbr, ws = st.host_lists()
        rows = np.repeat(np.arange(ps.n), np.diff(offsets))
        assert len(ref) == rows.size
        got = np.array([ref[(a, b)] for a, b in zip(rows, nbr)])
        np.testing.assert_allclose(ws, got, rtol=0, atol=1e-12 * np.abs(w).max())


def test_band_weights_are_the_numpy_reference_in_1d():
    ps = box_lattice(Box((0.0,), (3.0,), (True,)), 0.1)
    sim = Simulation(ps, Medium(C0, RHO0), SolverConfig(dx=0.1, h_ratio=1.3, cfl=0.5, order=4))
    assert sim.structure.kind == "band"
    i, j, w = reference_high_order.fitted_weights(ps.x, ps.volume, RHO0, CUBIC, sim.h, ps.box.period(),
                                                  nu2=(0.5 * sim.h) ** 2 / 24.0)
    ref = {(a, b): v for a, b, v in zip(i, j, w)}
    offsets, nbr, ws = sim.structure.host_lists()
    rows = np.repeat(np.arange(ps.n), np.diff(offsets))
    np.testing.assert_allclose(ws, np.array([ref[(a, b)] for a, b in zip(rows, nbr)]), rtol=0,
                               atol=1e-12 * np.abs(w).max())


@pytest.mark.parametrize("structure,formulation,time_correction", [("lattice", "paper", True), ("csr", "linear", True),
                                                                   ("lattice", "linear", False)])
def test_run_is_the_numpy_reference(structure, formulation, time_correction):
    """A 2D pulse, 41 steps of order 4: the Warp solver and the NumPy reference agree to round-off (the
    leapfrog term folded for the run's own dt)."""
    ps = _lattice_2d()
    cfg = SolverConfig(dx=ps.dx, h_ratio=1.3, cfl=0.8, order=4, structure=structure, formulation=formulation,
                       time_correction=time_correction)
    sim = Simulation(ps, Medium(C0, RHO0), cfg)
    r2 = np.sum((ps.x - 1.5) ** 2, axis=1)
    drho0 = 1e-3 * np.exp(-r2 / (2 * 0.4**2))
    u0 = np.zeros((ps.n, 2))
    u0[:, 0] = 0.2 * drho0
    snap = sim.run(40.5 * 0.8 * sim.h / C0, initial=(drho0, u0))  # 41 steps of less than the nominal dt
    ref = reference_high_order.run(ps.x, ps.volume, RHO0, C0, CUBIC, sim.h, sim.dt, sim.n_steps, ps.box.period(),
                                   (drho0, u0), formulation=formulation, time_correction=time_correction)
    assert sim.n_steps == 41
    scale = np.abs(ref["p"]).max()
    np.testing.assert_allclose(snap.p, ref["p"], rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(snap.u, ref["u"], rtol=0, atol=1e-11 * np.abs(ref["u"]).max())


# ---- stability -------------------------------------------------------------------------------------


def test_1d_limit_is_that_of_the_central_difference():
    """g(θ) = (8 sin θ - sin 2θ)/6 peaks where cos θ = 1 - sqrt(6)/2 (g' = 0: 4c^2 - 8c - 2 = 0)."""
    c = 1.0 - np.sqrt(6.0) / 2.0
    s = np.sqrt(1.0 - c * c)
    peak = (8.0 * s - 2.0 * s * c) / 6.0
    assert high_order.max_stable_cfl(CUBIC, 1.3, 1) == pytest.approx(2.0 / (1.3 * peak), rel=1e-6)


def test_1d_limit_with_the_time_correction_is_two_spacings_per_step():
    """With nu2 = (c0 dt)^2/24 and ν = c0 dt/dx the symbol is σ1 + ν^2/24 (sin 2θ - 2 sin θ); at ν = 2 it is sin θ
    (ν σ <= 2, reached at θ = π/2), and d(ν σ(π/2))/dν = 4/3 - ν^2/4 = 1/3 > 0 there: the limit is ν = 2."""
    assert high_order.max_stable_cfl(CUBIC, 1.3, 1, time_correction=True) == pytest.approx(2.0 / 1.3, rel=1e-6)


def _pulse_2d_run(cfl, allow_unstable, dx=0.25, n=16, t_end=None, time_correction=True):
    ps = box_lattice(cube(2, n * dx, periodic=True), dx)
    cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=cfl, order=4, correction="kgc", formulation="linear",
                       allow_unstable=allow_unstable, check_interval=25, graph=False, time_correction=time_correction)
    sim = Simulation(ps, Medium(C0, RHO0), cfg)
    rng = np.random.default_rng(3)
    drho0 = 1e-6 * rng.standard_normal(ps.n)  # every mode, the grid-scale ones included
    return sim.run(t_end if t_end is not None else 600 * cfl * sim.h / C0, initial=(drho0, np.zeros((ps.n, 2))))


@pytest.mark.parametrize("dim", [1, 2])
@pytest.mark.parametrize("time_correction", [True, False])
def test_cfl_above_the_limit_is_refused(dim, time_correction):
    limit = high_order.max_stable_cfl(CUBIC, 1.3, dim, time_correction)
    check_config(SolverConfig(dx=0.1, h_ratio=1.3, cfl=0.99 * limit, order=4, time_correction=time_correction), dim)
    with pytest.raises(ConfigError, match=r"cfl.*order 4"):
        check_config(SolverConfig(dx=0.1, h_ratio=1.3, cfl=1.01 * limit, order=4, time_correction=time_correction),
                     dim)
    # order 2's limit is larger: what it allows, order 4 refuses
    assert limit < 0.8 * high_order.cfl_limit(CUBIC, 1.3, dim, "kgc")


@pytest.mark.parametrize("time_correction", [True, False])
def test_runs_just_below_the_2d_limit_and_the_guard_stops_one_just_above(time_correction):
    limit = high_order.max_stable_cfl(CUBIC, 1.3, 2, time_correction)
    snap = _pulse_2d_run(0.99 * limit, False, time_correction=time_correction)
    start = C0**2 * 1e-6 * np.abs(np.random.default_rng(3).standard_normal(snap.p.size)).max()
    assert np.all(np.isfinite(snap.p)) and np.abs(snap.p).max() < 2.0 * start  # no mode grew in 600 steps
    with pytest.raises(SimulationDiverged):
        _pulse_2d_run(1.03 * limit, True, time_correction=time_correction)


# ---- convergence on exact solutions ------------------------------------------------------------------


def test_1d_pulse_converges_at_fourth_order_in_space_and_second_for_order_2():
    """At CFL 0.02 leapfrog's O(dt^2) error is below the spatial one: order 4 without the time correction fits a
    slope near 4, order 2 near 2, and order 4 is far more accurate at every spacing."""
    dxs = (0.1, 0.05, 0.025)
    e4 = [_pulse_1d(dx, 4, 0.02, time_correction=False) for dx in dxs]
    e2 = [_pulse_1d(dx, 2, 0.02) for dx in dxs]
    assert 3.6 < _slope(dxs, e4) < 4.6, e4
    assert 1.8 < _slope(dxs, e2) < 2.2, e2
    assert all(a < 0.05 * b for a, b in zip(e4, e2)), (e4, e2)


def test_1d_at_a_large_cfl_leapfrog_takes_over_unless_corrected():
    """At CFL 1 (0.9 of the plain order 4's limit) leapfrog's error dominates: without the time correction order
    4 converges at second order; with it at fourth, and more than 100 times more accurately at dx = 0.025 m."""
    dxs = (0.1, 0.05, 0.025)
    plain = [_pulse_1d(dx, 4, 1.0, time_correction=False) for dx in dxs]
    assert 1.8 < _slope(dxs, plain) < 2.2, plain
    corrected = [_pulse_1d(dx, 4, 1.0) for dx in dxs]
    assert 3.7 < _slope(dxs, corrected) < 4.4, corrected
    assert corrected[-1] < 0.01 * plain[-1]


@pytest.mark.parametrize("cfl,time_correction", [(0.05, False), (1.3, True)])
def test_2d_periodic_pulse_converges_at_fourth_order(cfl, time_correction):
    """scenarios.periodic_pulse in 2D, at CFL 0.05 without the time correction and at 0.94 of the limit with it:
    order 4's fitted slope over dx = 0.125 .. 0.0625 m, and its error at dx = 0.125 m below 1e-3 of the amplitude
    (issue 26's goal)."""
    from scenarios import periodic_pulse

    dxs = (0.125, 0.1, 0.0625)
    e4 = [periodic_pulse.run(dim=2, dx=dx, cfl=cfl, order=4, time_correction=time_correction,
                             progress=False).metrics["rms_error_rel"] for dx in dxs]
    assert 3.6 < _slope(dxs, e4) < 4.8, e4
    assert e4[0] < 1e-3, e4


# ---- what phase 1 refuses ------------------------------------------------------------------------------


def test_refused_combinations_name_order():
    medium = Medium(C0, RHO0)
    lat = _lattice_2d()
    cfg = SolverConfig(dx=lat.dx, h_ratio=1.3, cfl=0.5, order=4)
    with pytest.raises(ConfigError, match="order.*diffusion"):
        SolverConfig(dx=0.1, h_ratio=1.3, cfl=0.5, order=4, diffusion=0.1).validate()
    with pytest.raises(ConfigError, match="order.*every_step"):
        SolverConfig(dx=0.1, h_ratio=1.3, cfl=0.5, order=4, update="every_step").validate()
    with pytest.raises(ConfigError, match="order"):
        SolverConfig(order=3).validate()
    jittered = box_lattice(cube(2, 3.0, periodic=True), 0.25, jitter=0.1)
    with pytest.raises(ConfigError, match="order.*jitter"):
        Simulation(jittered, medium, cfg)
    open_box = box_lattice(Box((0.0, 0.0), (3.0, 3.0), (False, True)), 0.25)
    with pytest.raises(ConfigError, match="order.*periodic"):
        Simulation(open_box, medium, cfg)
    with pytest.raises(ConfigError, match="order.*periodic"):
        Simulation(open_box, medium, cfg, walls=[Wall("rigid", 0.0, "low", axis=0)])
    with pytest.raises(ConfigError, match="order.*one medium"):
        Simulation(lat, medium, cfg, regions=[(Medium(1500.0, 1000.0), lambda x: x[:, 0] > 1.5)])


# ---- the contract: every scene takes --order, metrics.json records it ------------------------------------


def test_order_flag_reaches_the_config_and_the_metrics():
    from scenarios import periodic_pulse

    _, cfg = periodic_pulse.main(["--dim", "2", "--order", "4", "--quiet"], setup_only=True)
    assert cfg.order == 4 and cfg.time_correction
    # the scene's CFL (1.8, order 2's) gives way to 0.98 of order 4's limit; a --cfl given is kept
    assert cfg.cfl == round(0.98 * high_order.max_stable_cfl(CUBIC, 1.3, 2, True), 3)
    _, cfg = periodic_pulse.main(["--dim", "2", "--order", "4", "--cfl", "0.5", "--quiet"], setup_only=True)
    assert cfg.cfl == 0.5
    _, cfg = periodic_pulse.main(["--dim", "2", "--order", "4", "--no-time-correction", "--quiet"], setup_only=True)
    assert cfg.order == 4 and not cfg.time_correction
    _, cfg = periodic_pulse.main(["--dim", "2", "--quiet"], setup_only=True)
    assert cfg.order == 2
    r = periodic_pulse.run(dim=2, dx=0.2, order=4, cfl=1.0, progress=False)
    assert r.metrics["config"]["order"] == 4


def test_scene_file_takes_order(tmp_path):
    from pathlib import Path

    from warp_acoustics.io import scene_file

    text = (Path(__file__).parents[1] / "examples" / "one_way.toml").read_text()
    assert "[method]" in text
    path = tmp_path / "s.toml"
    path.write_text(text.replace("[method]", "[method]\norder = 4", 1))
    assert scene_file.load(path).method["order"] == 4
    path.write_text(text.replace("[method]", "[method]\norder = 3", 1))
    with pytest.raises(ConfigError, match="order"):
        scene_file.load(path)


def test_mpi_ranks_refuse_order_4():
    from warp_acoustics.parallel.ranks import DistributedSimulation

    lat = _lattice_2d()
    with pytest.raises(ConfigError, match="order.*one process"):
        DistributedSimulation(lat, Medium(C0, RHO0), SolverConfig(dx=lat.dx, h_ratio=1.3, cfl=0.5, order=4))
