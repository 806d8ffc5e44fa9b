"""The d-dimensional solver: neighbour structures, exact solutions, the correction, input checks.

Exact solutions come from physics (physics/analytic.py): the periodic Gaussian pulse's
Fourier series, the free-field monopole. Structures are cross-checked against
each other: hash grid == all pairs bit for bit, lattice == CSR to round-off.
"""

import io
import math
from contextlib import redirect_stderr

import numpy as np
import pytest
import warp as wp

from reference_sets import random_set
from warp_acoustics.physics import analytic
from warp_acoustics.errors import ConfigError, SimulationDiverged
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.model.geometry import Box, box_lattice, cube
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation
from warp_acoustics.physics.stability import gradient_moment_nd, max_stable_cfl
from warp_acoustics.structures import build_csr
from scenarios import periodic_pulse

CUBIC = get_kernel("cubic")


def _csr(ps, search, h):
    return build_csr(ps.x, ps.mass(1.0), ps.box.period(), ps.box.lo, ps.box.hi, CUBIC, h, wp.float64, "cpu",
                     search=search).host_lists()


BOXES = [
    ("2D periodic, straddling 0", Box((-1.0, -1.2), (1.0, 1.2), (True, True)), 0.1, 0.0),
    ("2D open, far from 0", Box((1e5, -3e4), (1e5 + 1.5, -3e4 + 1.0), (False, False)), 0.1, 0.0),
    ("2D mixed, jittered", Box((-1.0, 0.0), (1.0, 1.0), (True, False)), 0.1, 0.3),
    ("3D periodic, jittered", Box((-0.6,) * 3, (0.6,) * 3, (True, True, True)), 0.1, 0.2),
    ("3D open, far from 0", Box((-2e4, 5e3, 7e4), (-2e4 + 0.8, 5e3 + 0.7, 7e4 + 0.6), (False,) * 3), 0.1, 0.0),
]


@pytest.mark.parametrize("label, box, dx, jitter", BOXES, ids=[b[0] for b in BOXES])
def test_hash_grid_and_all_pairs_give_identical_lists(label, box, dx, jitter):
    ps = box_lattice(box, dx, jitter=jitter, seed=3)
    h = 1.3 * dx
    (og, ng, wg), (oa, na, wa) = _csr(ps, "hashgrid", h), _csr(ps, "allpairs", h)
    assert np.array_equal(og, oa) and np.array_equal(ng, na) and np.array_equal(wg, wa)
    # and they are the pairs within the support, taken with the minimum image
    rows = np.repeat(np.arange(ps.n), np.diff(oa))
    d = ps.box.minimum_image(ps.x[rows] - ps.x[na])
    r = np.linalg.norm(d, axis=1)
    assert np.all(r < CUBIC.radius(h)) and np.all(r > 0.0)
    brute = ps.box.minimum_image(ps.x[:, None, :] - ps.x[None, :, :])
    rr = np.linalg.norm(brute, axis=2)
    expected = ((rr < CUBIC.radius(h) * (1 - 1e-9)) & (rr > 0.0)).sum(axis=1)
    assert np.array_equal(np.diff(oa), expected)
    # w_ij = m_j dW/dr d/r, computed here from the kernel's host formula
    w_here = (ps.mass(1.0)[na] * CUBIC.dw_dr(r, h, dim=ps.dim) / r)[:, None] * d
    np.testing.assert_allclose(wa, w_here, rtol=1e-12, atol=1e-12 * np.abs(w_here).max())


def _pulse_state(ps, sigma, t=0.0):
    box = ps.box
    center = tuple(0.5 * (a + b) for a, b in zip(box.lo, box.hi))
    return analytic.periodic_gaussian(ps.shape[:ps.dim], box.lo, ps.dx, center, sigma, 1.0, 340.0, 1.0, t)


@pytest.mark.parametrize("dim, correction", [(2, "none"), (2, "kgc"), (3, "kgc")])
def test_lattice_structure_equals_csr(device, dim, correction):
    ps = box_lattice(cube(dim, 2.4 if dim == 2 else 1.8), 0.1 if dim == 2 else 0.15)
    p0, _ = _pulse_state(ps, 0.3)
    out = []
    for structure in ("lattice", "csr"):
        cfg = SolverConfig(dx=ps.dx, h_ratio=1.3, cfl=1.0, correction=correction, device=device, structure=structure)
        sim = Simulation(ps, Medium(340.0, 1.0), cfg)
        assert sim.structure.kind == structure
        out.append(sim.run(2e-3, initial=(p0 / 340.0**2, np.zeros((ps.n, dim)))))
    np.testing.assert_allclose(out[0].p, out[1].p, rtol=0, atol=1e-13)
    np.testing.assert_allclose(out[0].u, out[1].u, rtol=0, atol=1e-15)


def test_periodic_pulse_2d_converges_at_second_order_to_the_spectral_solution():
    # correction and linear rates (the scene's default method) at fixed h/dx and CFL
    errs = [periodic_pulse.run(dim=2, dx=dx, cfl=1.0).metrics["rms_error_rel"] for dx in (0.1, 0.0625)]
    slope = math.log(errs[0] / errs[1]) / math.log(0.1 / 0.0625)
    assert errs[1] < 4e-3
    assert 1.7 < slope < 2.3


def test_periodic_pulse_at_the_scene_defaults_and_the_time_of_its_spectral_solution():
    r = periodic_pulse.run(dim=2)
    assert r.metrics["rms_error_rel"] < 1e-3  # the 2D goal of issue 9
    # the exact field it is compared with is the spectral one at the run's own time
    p_ex, _ = _pulse_state(box_lattice(cube(2, 10.0), r.config.dx), 0.5, r.t)
    np.testing.assert_array_equal(r.p_exact, p_ex)
    assert r.metrics["neighbours_per_particle"] == 20.0  # cubic at h = 1.3 dx in 2D: the 20 nearest


def test_corrected_weights_differentiate_linear_fields_exactly_on_jittered_particles():
    ps = box_lattice(Box((-1.0, -1.0), (1.0, 1.0), (False, False)), 0.1, jitter=0.2, seed=1)
    sim = Simulation(ps, Medium(340.0, 1.2), SolverConfig(dx=0.1, h_ratio=1.5, correction="kgc", structure="csr"))
    offsets, nbr, w = sim.structure.host_lists()
    rows = np.repeat(np.arange(ps.n), np.diff(offsets))
    a = np.array([0.7, -1.9])
    f = ps.x @ a + 3.0
    grad = np.zeros((ps.n, 2))
    np.add.at(grad, rows, (f[nbr] - f[rows])[:, None] * w / 1.2)  # V_j = m_j / rho0
    np.testing.assert_allclose(grad, np.broadcast_to(a, grad.shape), atol=1e-12)


def test_lattice_gradient_moment_is_not_one_at_h_1_3_and_the_cfl_limit_is_enforced():
    m2 = gradient_moment_nd(CUBIC, 1.3, 2)
    m3 = gradient_moment_nd(CUBIC, 1.3, 3)
    np.testing.assert_allclose(m2, m2[0, 0] * np.eye(2), atol=1e-14)
    assert abs(m2[0, 0] - 1.0) > 5e-3 and abs(m3[0, 0] - 1.0) > 5e-3
    limit = max_stable_cfl(CUBIC, 1.3, 2)
    ps = box_lattice(cube(2, 2.0), 0.1)
    with pytest.raises(ConfigError, match="^cfl: .*stability limit"):
        Simulation(ps, Medium(), SolverConfig(dx=0.1, h_ratio=1.3, cfl=1.001 * limit))
    # and just above the limit the run does blow up, which the guard reports
    cfg = SolverConfig(dx=0.1, h_ratio=1.3, cfl=1.05 * limit, allow_unstable=True)
    rng = np.random.default_rng(0)
    with pytest.raises(SimulationDiverged):
        Simulation(ps, Medium(), cfg).run(0.2, initial=(1e-9 * rng.standard_normal(ps.n), np.zeros((ps.n, 2))))
    Simulation(ps, Medium(), SolverConfig(dx=0.1, h_ratio=1.3, cfl=0.99 * limit)).run(
        0.2, initial=(1e-9 * rng.standard_normal(ps.n), np.zeros((ps.n, 2))))


def test_a_1d_point_source_radiates_half_its_volume_velocity_each_way():
    # 1D through the d-dimensional solver: p = rho0 c0 Q(t - |x - x_s|/c0) / 2 (superposed over the
    # injected distribution), for a Gaussian volume velocity
    c0, rho0, f0 = 340.0, 1.2, 50.0
    ps = box_lattice(Box((-40.0,), (40.0,), (True,)), 0.1)
    src = PointSource((0.0,), 2e-3, "gaussian", f0, 1.2 / f0)
    sim = Simulation(ps, Medium(c0, rho0), SolverConfig(dx=0.1, h_ratio=2.0, cfl=1.0, formulation="linear"),
                       sources=[src], source_h_ratio=8.0)
    snap = sim.run(1.2 / f0 + 10.0 / c0)
    (idx, wts), = sim.source_weights()
    x = ps.x[:, 0]
    exact = sum(ps.volume[k] * wk * 0.5 * rho0 * c0 * src.q(snap.t - np.abs(x - x[k]) / c0)
                for k, wk in zip(idx, wts))
    peak = 0.5 * rho0 * c0 * 2e-3
    assert np.sqrt(np.mean((snap.p - exact) ** 2)) < 0.01 * peak
    assert np.abs(snap.p - exact).max() < 0.04 * peak
    assert abs(np.sum(ps.volume * snap.drho) - rho0 * 2e-3 * math.sqrt(math.pi) / (math.pi * f0)) < 1e-9


def test_the_guard_stops_a_run_whose_state_turns_non_finite():
    ps = box_lattice(cube(2, 2.0), 0.1)
    drho0 = np.zeros(ps.n)
    drho0[7] = np.nan
    sim = Simulation(ps, Medium(), SolverConfig(dx=0.1, h_ratio=1.3))
    with pytest.raises(ConfigError, match="initial drho0"):
        sim.run(1e-3, initial=(drho0, np.zeros((ps.n, 2))))


@pytest.mark.parametrize("argv, parameter", [
    (["--dim", "4"], "--dim"),
    (["--dim", "2", "--sigma", "0.1"], "--sigma"),
    (["--dim", "2", "--box", "0.3", "--sigma", "0.045", "--dx", "0.015", "--h-ratio", "8", "--cfl", "1"], "--box"),
    (["--dim", "2", "--t-end", "nan"], "--t-end (t_end)"),
    (["--dim", "2", "--dx", "inf"], "--dx"),
    (["--dim", "2", "--cfl", "5"], "--cfl"),
])
def test_bad_scene_input_is_one_line_naming_the_parameter(argv, parameter, tmp_path):
    from warp_acoustics import cli

    err = io.StringIO()
    with redirect_stderr(err):
        code = cli.main("periodic_pulse", "test", periodic_pulse.add_arguments, periodic_pulse.build,
                        argv + ["--out", str(tmp_path / "o"), "--quiet"],
                        kind="field", method_defaults=periodic_pulse.method_defaults)
    lines = err.getvalue().strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {parameter}:")


def test_a_source_outside_the_domain_is_refused():
    ps = box_lattice(Box((0.0, 0.0), (1.0, 1.0), (False, False)), 0.1)
    with pytest.raises(ConfigError, match="^source position: .*outside the domain"):
        Simulation(ps, Medium(), SolverConfig(dx=0.1, h_ratio=1.3), sources=[PointSource((1.5, 0.5), 1e-3)])


REFERENCE_CASES = [
    # dim, periodic, jitter, correction, formulation, with a source
    (2, True, 0.0, "none", "paper", False),
    (2, False, 0.2, "kgc", "linear", True),
    (2, (True, False), 0.1, "kgc", "paper", True),
    (3, True, 0.15, "kgc", "linear", True),
    (3, False, 0.0, "none", "paper", False),
]


@pytest.mark.parametrize("dim, periodic, jitter, correction, formulation, with_source", REFERENCE_CASES)
def test_warp_matches_the_numpy_reference_to_round_off(device, dim, periodic, jitter, correction, formulation,
                                                       with_source):
    from warp_acoustics.solver import reference

    per = periodic if isinstance(periodic, tuple) else (periodic,) * dim
    box, ps, (drho0, u0), sources = random_set(dim, per, jitter, 2, with_source)
    dx = ps.dx
    cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=0.9, correction=correction, formulation=formulation,
                       device=device, check_interval=4, structure="csr")
    sim = Simulation(ps, Medium(340.0, 1.2), cfg, sources=sources, source_h_ratio=2.0)
    snap = sim.run(12 * 0.9 * 0.13 / 340.0, initial=(drho0, u0))
    ref = reference.run(ps.x, ps.volume, 1.2, 340.0, "cubic", 0.13, sim.dt, sim.n_steps, box=box.period(),
                           initial=(drho0, u0), sources=sources, h_source=2.0 * dx, correction=correction,
                           formulation=formulation)
    scale = np.abs(ref["drho"]).max()
    assert sim.n_steps == 12
    np.testing.assert_allclose(snap.drho, ref["drho"], rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(snap.u, ref["u"], rtol=0, atol=1e-11 * np.abs(ref["u"]).max())
    # and the run moved the state well beyond that tolerance
    assert np.abs(ref["drho"] - drho0).max() > 1e-3 * scale


def test_probes_on_a_2d_scene_write_the_nearest_particles_record(tmp_path):
    from warp_acoustics import cli
    from warp_acoustics.model.probes import read_csv

    out = tmp_path / "pp"
    code = cli.main("periodic_pulse", "test", periodic_pulse.add_arguments, periodic_pulse.build,
                    ["--dim", "2", "--dx", "0.1", "--cfl", "1", "--out", str(out), "--quiet", "--no-figures",
                     "--probes", "0,0;2.02,-0.03", "--probe-every", "3"],
                    kind="field", method_defaults=periodic_pulse.method_defaults)
    assert code == 0
    table = read_csv(out / "probes.csv")
    assert list(table) == ["t", "probe", "x", "y", "p", "u", "v"]
    res = np.load(out / "result.npz")
    first = table["probe"] == 1
    # the first sample is the initial pulse's peak at the centre; the probes sit on the nearest particles
    assert table["p"][first][0] == pytest.approx(1.0, abs=1e-12)
    assert set(np.round(table["x"][table["probe"] == 2], 9)) == {2.0}
    # every third step up to the end (27 steps here), and the last sample is the final field at that particle
    import json

    n_steps = json.loads((out / "metrics.json").read_text())["n_steps"]
    record = np.load(out / "probes.npz")
    assert n_steps % 3 == 0 and record["t"].size == n_steps // 3 + 1
    k = int(np.argmin(np.linalg.norm(res["positions"] - [2.0, 0.0], axis=1)))
    assert np.array_equal(record["positions"][1], res["positions"][k]) and record["index"][1] == k
    assert table["p"][table["probe"] == 2][-1] == pytest.approx(res["p"][k], rel=1e-12)


def test_a_2d_scene_file_runs_end_to_end_against_its_exact_solution(tmp_path):
    import json

    from warp_acoustics.command import run_file

    out = tmp_path / "m"
    assert run_file("examples/monopole_2d.toml", ["--out", str(out), "--quiet", "--no-figures"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["dim"] == 2 and m["n_error_points"] > 1000
    # the Gaussian monopole against the superposed 2D Green's functions: a factor 2 on the source
    # (or a sign) would leave an error of order one
    assert m["rms_error_rel"] < 0.03
    assert (out / "probes.csv").read_text().splitlines()[0] == "t,probe,x,y,p,u,v"


def test_a_2d_scene_file_with_walls_and_probes(tmp_path):
    import json

    from warp_acoustics.command import run_file
    from warp_acoustics.model.probes import read_csv

    out = tmp_path / "r"
    assert run_file("examples/room_2d.toml", ["--out", str(out), "--quiet", "--no-figures", "--dx", "0.08",
                                                 "--allow-under-resolved"]) == 0  # coarse: a fast smoke run
    m = json.loads((out / "metrics.json").read_text())
    assert m["rms_error_rel"] is None and m["structure"] == "csr"  # no exact solution in a closed room
    table = read_csv(out / "probes.csv")
    assert set(table["probe"]) == {1.0, 2.0} and np.abs(table["p"]).max() > 0.0


@pytest.mark.parametrize("body, key", [
    ('[scene]\nname = "b"\ndimension = 2\nt_end = 0.01\n[domain]\nlo = [0.0, 0.0]\nhi = [1.0]\n', "domain.hi"),
    ('[scene]\nname = "b"\ndimension = 2\nt_end = 0.01\n[domain]\nlo = [0.0, 0.0]\nhi = [1.0, 1.0]\n'
     '[boundaries]\n[[boundaries.walls]]\nkind = "rigid"\nposition = 0.0\nside = "low"\naxis = 2\n',
     "boundaries.walls[0].axis"),
    ('[scene]\nname = "b"\ndimension = 2\nt_end = 0.01\n[domain]\nlo = [0.0, 0.0]\nhi = [1.0, 1.0]\n'
     '[[sources]]\nposition = [0.5, 0.5]\namplitude = 1e-3\nwaveform = "square"\n', "sources[0].waveform"),
    ('[scene]\nname = "b"\ndimension = 4\nt_end = 0.01\n', "scene.dimension"),
    ('[scene]\nname = "b"\ndimension = 2\nt_end = 0.01\n[domain]\nlo = [0.0, 0.0]\nhi = [1.0, 1.0]\n'
     '[zones]\n', ".zones"),
])
def test_a_bad_2d_scene_file_is_refused_naming_the_file_and_key(tmp_path, body, key, capsys):
    from warp_acoustics.command import run_file

    path = tmp_path / "bad.toml"
    path.write_text(body)
    assert run_file(str(path), ["--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {path}: {key}:"), err
    assert not (tmp_path / "o").exists()
