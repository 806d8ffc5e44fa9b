"""Stability: the predicted CFL limit against runs, blow-up detection, and the failure modes.

Expected values come from analysis written here or in the kernels' definitions
(supports, leapfrog's amplification and energy bounds, float32 spacing), never
from the code under test; runs use the closed tube (no source: any growth is
instability) or the one-way scene, at coarse spacing.
"""

import itertools
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from scenarios import closed_tube, one_way
from warp_acoustics import (KERNELS, ConfigError, Medium, SimulationDiverged, SolverConfig, get_kernel, left_zone,
                            run_scene, stability)
from warp_acoustics.analysis.cfl_search import find_limit
from warp_acoustics.model.geometry import tube as tube_set
from warp_acoustics.scenes.plane_wave import shifted
from warp_acoustics.solver.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
# cutoff radius / h of each kernel, from their definitions (physics/kernels.py module table)
SUPPORT = {"cubic": 2.0, "quintic": 3.0, "wendland_c2": 2.0, "wendland_c4": 2.0}


def tube(**kw):
    kw.setdefault("n", 120)
    kw.setdefault("n_steps", 3000)
    return closed_tube.run(**kw)


# --- predicted against found --------------------------------------------------


@pytest.mark.parametrize("name", list(KERNELS))
@pytest.mark.parametrize("h_ratio", [1.3, 2.0])
def test_just_below_the_predicted_limit_is_bounded_and_just_above_is_stopped(name, h_ratio, device):
    limit = stability.max_stable_cfl(get_kernel(name), h_ratio)
    below = tube(kernel=name, h_ratio=h_ratio, cfl=0.99 * limit, check_interval=50, device=device)
    above = tube(kernel=name, h_ratio=h_ratio, cfl=1.01 * limit, device=device)
    assert below.diverged is None
    assert max(below.energy) < 1.05 * below.e0  # a closed lossless system: no growth
    assert isinstance(above.diverged, SimulationDiverged)
    # the mode grows from round-off (1e-16): 37 e-folds in amplitude before it shows
    assert above.diverged.step > 20


def test_bisected_blow_up_cfl_matches_von_neumann_within_0_2_percent():
    for h_ratio in (1.0, 2.0):
        predicted = stability.max_stable_cfl(get_kernel("cubic"), h_ratio)
        found = find_limit(closed_tube.run, rel_tol=2e-4, kernel="cubic", h_ratio=h_ratio, n_steps=3000, n=120,
                           record=False)
        assert found["found_lo"] <= found["found_hi"]
        assert abs(found["found"] / predicted - 1.0) < 2e-3, (h_ratio, found, predicted)


def test_bisection_brackets_a_known_limit_below_inside_and_above_its_start_bracket():
    """A stand-in run that diverges exactly above ``limit``: the bracket must widen to it and close on it."""
    from types import SimpleNamespace

    def run(cfl, limit):
        return SimpleNamespace(cfl=cfl, diverged=SimpleNamespace(step=7) if cfl > limit else None)

    for limit in (0.3, 1.7, 11.0):  # below lo = 1, inside [1, 3], above hi = 3
        f = find_limit(run, rel_tol=1e-6, limit=limit)
        assert f["found_lo"] <= limit < f["found_hi"] <= limit * (1 + 1e-6), (limit, f)
        assert f["step_detected_at_found_hi"] == 7


def test_assembled_operator_limit_tends_to_von_neumann_on_a_long_lattice():
    for name, k in KERNELS.items():
        for h_ratio in (1.0, 1.3, 2.0):
            p = tube_set(0.0, 299.0, 1.0)
            op = stability.operator_max_stable_cfl(p.x[:, 0], p.volume, k, h_ratio)
            # a finite tube samples k at spacing pi/300: its top mode misses the peak of sigma by O(1/n^2)
            assert abs(op / stability.max_stable_cfl(k, h_ratio) - 1.0) < 5e-4, (name, h_ratio)


def _step_matrix_nd(kernel, h, dim, n, cfl, correction, delta, form):
    """One leapfrog step of the linearised scheme with the options on the periodic n^dim lattice
    (dx = 1, c0 = rho0 = 1), assembled densely from the pair sums: drift δρ += dt (eq. (4) + D δρ),
    then kick u += dt eq. (5); D the δ-SPH diffusion with G = M^-1 Σ (δρ_j - δρ_i) ∇W (physics/accuracy.py)."""
    x = np.array(list(itertools.product(range(n), repeat=dim)), dtype=float)
    N = x.shape[0]
    rv = x[:, None, :] - x[None, :, :]
    rv = (rv + n / 2) % n - n / 2                                   # x_i - x_j, minimum image
    r = np.linalg.norm(rv, axis=2)
    i, j = np.nonzero((r > 0) & (r < kernel.support * h))
    dist = r[i, j]
    grad = (kernel.dw_dr(dist, h, dim=dim) / dist)[:, None] * rv[i, j]   # ∇_i W_ij
    xji = -rv[i, j]
    moment = np.zeros((N, dim, dim))
    np.add.at(moment, i, grad[:, :, None] * xji[:, None, :])
    minv = np.linalg.inv(moment)
    corrected = np.einsum("pab,pb->pa", minv[i], grad)
    w = corrected if correction == "kgc" else grad
    C, A = np.zeros((N, N * dim)), np.zeros((N * dim, N))
    for a in range(dim):
        np.add.at(C, (i, i * dim + a), w[:, a])
        np.add.at(C, (i, j * dim + a), -w[:, a])
        np.add.at(A, (i * dim + a, i), -w[:, a])
        np.add.at(A, (i * dim + a, j), -w[:, a])
    D = np.zeros((N, N))
    if delta > 0:
        nu, f = delta * h, np.sum(xji * grad, axis=1) / dist**2
        np.add.at(D, (i, j), 2 * nu * f)
        np.add.at(D, (i, i), -2 * nu * f)
        if form == "antuono":
            G = np.zeros((N, dim, N))                                # G_i = Σ_b G[i, :, b] δρ_b
            for a in range(dim):
                np.add.at(G, (i, a, j), corrected[:, a])
                np.add.at(G, (i, a, i), -corrected[:, a])
            for a in range(dim):
                np.add.at(D, i, (-nu * f * xji[:, a])[:, None] * (G[i, a, :] + G[j, a, :]))
    dt = cfl * h
    eye_r, eye_u, zero = np.eye(N), np.eye(N * dim), np.zeros((N, N * dim))
    drift = np.block([[eye_r + dt * D, dt * C], [zero.T, eye_u]])
    kick = np.block([[eye_r, zero], [dt * A, eye_u]])
    return kick @ drift


@pytest.mark.parametrize("dim, n, h_ratio, correction, delta, form", [
    (1, 160, 2.0, "none", 0.0, "antuono"),
    (1, 160, 1.3, "kgc", 0.2, "antuono"),
    (1, 160, 2.0, "none", 1.0, "molteni"),
    (2, 16, 1.3, "none", 0.0, "antuono"),
    (2, 16, 1.3, "kgc", 0.0, "antuono"),
    (2, 16, 1.3, "none", 0.1, "molteni"),
    (2, 16, 1.3, "none", 0.1, "antuono"),
    (2, 16, 2.0, "kgc", 0.15, "antuono"),
    (2, 16, 1.3, "kgc", 0.6, "antuono"),
])
def test_one_limit_for_every_dimension_and_option_matches_the_assembled_step(dim, n, h_ratio, correction, delta,
                                                                             form):
    """max_stable_cfl against the spectral radius of the assembled periodic one-step operator: <= 1 just
    below the limit, > 1 just above (the lattices hold the worst mode)."""
    k = get_kernel("cubic")
    limit = stability.max_stable_cfl(k, h_ratio, dim, correction, delta, form)
    below = np.abs(np.linalg.eigvals(_step_matrix_nd(k, h_ratio, dim, n, 0.98 * limit, correction, delta,
                                                     form))).max()
    above = np.abs(np.linalg.eigvals(_step_matrix_nd(k, h_ratio, dim, n, 1.03 * limit, correction, delta,
                                                     form))).max()
    assert below <= 1 + 1e-9
    assert above > 1 + 1e-2


def test_stability_does_not_import_accuracy():
    """The analysis is below the options in the import graph (accuracy uses stability, not the reverse)."""
    import ast

    tree = ast.parse((ROOT / "warp_acoustics" / "physics/stability.py").read_text())
    names = {a.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) for a in node.names}
    modules = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    assert "accuracy" not in names and "accuracy" not in modules


def test_measured_growth_rate_and_wavelength_of_the_unstable_mode_match_leapfrog(device):
    k = get_kernel("cubic")
    parts = closed_tube.tube_particles(200, 1.0)
    limit = stability.operator_max_stable_cfl(parts.x, parts.volume, k, 2.0, parts.free)
    r = closed_tube.run(cfl=1.01 * limit, n=200, n_steps=400, amplitude=1e-9, energy_growth_limit=1e30,
                        check_interval=2, device=device)
    e = np.array(r.energy) / r.e0
    st = np.array(r.steps)
    sel = (e > 1e4) & (e < 1e28)
    rate = math.exp(np.polyfit(st[sel], np.log(e[sel]), 1)[0])
    # leapfrog on a mode with w dt = theta: g^2 - (2 - theta^2) g + 1 = 0; at the limit theta = 2
    theta = 2.0 * 1.01
    g = (theta**2 - 2 + math.sqrt((theta**2 - 2) ** 2 - 4)) / 2
    assert rate == pytest.approx(g**2, rel=0.01)
    # and it is the wavelength where the lattice symbol peaks, not the shortest one (2 dx)
    th = np.linspace(0.0, np.pi, 2001)
    k_star = th[np.argmax(np.abs(stability.symbol(k, 2.0, th)))]
    p = r.final.p
    spec = np.abs(np.fft.rfft(p - p.mean()))
    k_found = 2 * np.pi * np.fft.rfftfreq(p.size)[np.argmax(spec)]
    assert abs(k_found - k_star) <= 2 * np.pi / p.size


# --- failing loudly ------------------------------------------------------------


@pytest.mark.parametrize("guard", [4.0, 1e300])
def test_unstable_run_raises_naming_step_time_and_what_grew(guard, device):
    cfl = 1.2 * stability.max_stable_cfl(get_kernel("cubic"), 2.0)
    cfg = SolverConfig(dx=0.5, cfl=cfl, allow_unstable=True, energy_growth_limit=guard, check_interval=4,
                       device=device, allow_long_run=True)
    with pytest.raises(SimulationDiverged) as info:
        run_scene(one_way.scene(t_end=0.5, length=200.0), cfg)
    e = info.value
    dt = 0.5 / math.ceil(0.5 / (cfl * 1.0 / 340.0) - 1e-9)
    assert e.step > 0 and e.step % 4 == 0
    assert e.time == pytest.approx(e.step * dt, rel=1e-12)
    assert f"step {e.step}" in str(e) and f"t = {e.time:.6g} s" in str(e)
    assert ("acoustic energy" in e.reason) if guard == 4.0 else ("non-finite values" in e.reason)
    part = e.partial
    assert part.status == "diverged" and part.metrics["status"] == "diverged"
    assert part.metrics["failed_step"] == e.step and part.metrics["failed_time"] == e.time
    assert part.t < e.time and part.metrics["n_steps"] == e.step - 4  # the check before
    for field in (part.p, part.u, part.x):
        assert np.all(np.isfinite(field))
    assert np.abs(part.p).max() > 0.0  # a real state, not a blank one


def _plant(sim, field, i, value):
    """Write ``value`` into u or δρ of particle ``i`` of the run's current state (through its checkpoint)."""
    state = sim.checkpoint_state()
    key = "u" if field == "u" else "drho"
    a = state[key].copy()
    if field == "u":
        a[i, 0] = value
    else:
        a[i] = value
    state[key] = a
    sim.load_state(state)


def _planted(field, value, device, at=None):
    """A run of 20 steps of a small one-way set; then ``value`` written into u or δρ of one particle."""
    parts = tube_set(-2.0, 10.0, 0.5)
    sim = Simulation(parts, Medium(), SolverConfig(dx=0.5, h_ratio=1.0, device=device),
                       zones=[left_zone(-2.0, 0.0, 50.0, 50.0)])
    sim.run(20 * 0.5 / 340.0)
    i = int(np.flatnonzero(parts.x[:, 0] == 4.0)[0]) if at is None else at
    _plant(sim, field, i, value)
    return sim


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")], ids=["nan", "inf", "-inf"])
@pytest.mark.parametrize("field", ["u", "drho"])
def test_energy_guard_counts_a_non_finite_value_in_u_and_in_drho(field, value, device):
    """One non-finite value of u or of δρ on a free particle is one bad value; a finite state has none."""
    clean = _planted(field, 0.0, device)
    energy, bad = clean.energy(clean.dt)
    assert bad == 0 and 0.0 < energy < math.inf
    sim = _planted(field, value, device)
    _, bad = sim.energy(sim.dt)
    assert bad == 1


def test_energy_guard_counts_a_non_finite_drho_on_a_driven_particle(device):
    """Driven particles carry no energy, but a NaN there would spread: it is counted too."""
    sim = _planted("drho", float("nan"), device, at=0)
    assert sim.zone_of[0] == 0  # particle 0 (x = -2 m) is driven by the zone
    energy, bad = sim.energy(sim.dt)
    assert bad == 1 and math.isfinite(energy)


@pytest.mark.parametrize("field", ["u", "drho"])
def test_a_nan_planted_mid_run_stops_the_run_at_the_next_check(field, device):
    """A NaN written into u or δρ after a check passed: the next check raises, the partial state is clean."""
    parts = tube_set(-2.0, 10.0, 0.5)
    sim = Simulation(parts, Medium(), SolverConfig(dx=0.5, h_ratio=1.0, check_interval=10, device=device),
                       zones=[left_zone(-2.0, 0.0, 50.0, 50.0)])
    i = int(np.flatnonzero(parts.x[:, 0] == 4.0)[0])

    def plant(done, n_steps):
        if done == 10:
            _plant(sim, field, i, float("nan"))

    with pytest.raises(SimulationDiverged) as info:
        sim.run(100 * 0.5 / 340.0, on_check=plant)
    e = info.value
    assert e.step == 20 and "non-finite values" in e.reason
    assert e.partial.step == 10 and np.all(np.isfinite(e.partial.p)) and np.all(np.isfinite(e.partial.u))


def test_unstable_simulation_partial_snapshot_is_the_last_good_state(device):
    k = get_kernel("cubic")
    r = tube(cfl=1.2 * stability.max_stable_cfl(k, 2.0), check_interval=10, device=device)
    e = r.diverged
    assert e is not None and e.partial.step == e.step - 10 and e.partial.t < e.time
    assert np.all(np.isfinite(e.partial.p)) and np.all(np.isfinite(e.partial.u))
    # energy of the last good state is within the guard, computed here on the host
    v = r.sim.particles.volume
    energy = np.sum(v * (0.5 * e.partial.u[:, 0] ** 2 + e.partial.p**2 / (2 * 340.0**2)))
    assert energy <= 4.0 * r.e0


def test_cli_diverged_run_exits_3_with_one_line_and_writes_the_partial_result(tmp_path):
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.run([sys.executable, "-m", "scenarios.one_way", "--dx", "0.5", "--cfl", "2.4",
                           "--allow-unstable", "--no-figures", "--out", str(out)],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: simulation diverged at step ") and "Traceback" not in proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "diverged" and metrics["failed_step"] > metrics["n_steps"]
    with np.load(out / "result.npz") as f:
        assert np.all(np.isfinite(f["p"])) and float(f["t"]) < metrics["failed_time"]


# --- failure modes ---------------------------------------------------------------


@pytest.mark.parametrize("structure", ["lattice", "csr", "band"])
@pytest.mark.parametrize("name", list(KERNELS))
def test_h_ratio_too_small_for_any_neighbour_is_refused(name, structure):
    bound = 1.0 / SUPPORT[name]  # support h = dx: the nearest neighbour sits on the cutoff
    with pytest.raises(ConfigError) as info:
        SolverConfig(dx=0.5, h_ratio=0.99 * bound, kernel=name).validate()
    assert str(info.value).startswith("h_ratio:") and "neighbour" in str(info.value)
    cfg = SolverConfig(dx=0.5, h_ratio=1.01 * bound, kernel=name, structure=structure).validate()
    sim = Simulation(tube_set(0.0, 10.0, 0.5), Medium(), cfg)
    assert sim.structure.kind == structure and sim.neighbour_counts.min() >= 1


def test_disorder_lowers_the_stable_cfl_as_the_operator_on_the_particles_predicts(device):
    k = get_kernel("cubic")
    parts = closed_tube.tube_particles(120, 1.0, h_ratio=1.0, jitter=0.2, seed=0)
    predicted = stability.operator_max_stable_cfl(parts.x, parts.volume, k, 1.0, parts.free)
    uniform = stability.max_stable_cfl(k, 1.0)
    assert predicted < 0.9 * uniform
    kw = dict(h_ratio=1.0, jitter=0.2, seed=0, device=device)
    assert tube(cfl=0.99 * predicted, **kw).diverged is None
    assert tube(cfl=1.01 * predicted, **kw).diverged is not None
    # a CFL that the uniform-lattice check accepts still blows up on these particles
    accepted = 0.5 * (predicted + uniform)
    SolverConfig(dx=1.0, h_ratio=1.0, cfl=accepted).validate()
    assert tube(cfl=accepted, **kw).diverged is not None


def test_one_way_error_grows_with_particle_disorder(device):
    def mean_error(jitter):
        return np.mean([run_scene(one_way.scene(), SolverConfig(dx=0.5, device=device), jitter=jitter, seed=s)
                        .metrics["rms_error_rel"] for s in range(3)])

    e0, e1, e3 = mean_error(0.0), mean_error(0.1), mean_error(0.3)
    assert e0 < e1 < e3 and e3 > 3 * e0


def test_float32_far_from_the_origin_needs_float64_geometry(device):
    """float32 positions far from the origin break a per-step search; the fast path is immune.

    dx = 0.2 m is no binary fraction: at 1e5 m float32 spaces numbers 2^-7 = 0.0078 m
    apart, 4 % of dx, so a float32 distance test misplaces the particles. The fast
    path (update 'once') searches and builds its weights in float64 whatever the
    run's precision, so only float32 state round-off remains; the searching path
    (update 'every_step') computes distances in float32 in every call and loses.
    """
    def p(offset, precision, update="once"):
        return run_scene(shifted(one_way.scene(), offset), SolverConfig(dx=0.2, precision=precision, update=update,
                                                                  device=device)).p

    ref = p(0.0, "float64")

    def dev(q):
        return np.sqrt(np.mean((q - ref) ** 2)) / 50.0

    assert dev(p(0.0, "float32")) < 1e-4
    assert dev(p(1e5, "float32", "every_step")) > 1e-3
    assert dev(p(1e5, "float32")) < 1e-4
    assert dev(p(1e5, "float64")) < 1e-9


def test_a_shifted_scene_carries_the_same_wave_moved_by_the_offset():
    """Plane waves are translation invariant: p_shifted(x + a, t) = p(x, t), zones and windows moved by a."""
    base = one_way.scene()
    a = 1234.5
    moved = shifted(base, a)
    x = np.linspace(-9.0, 79.0, 401)
    for t in (0.05, 0.2):
        assert np.allclose(moved.exact_pressure(x + a, t), base.exact_pressure(x, t), rtol=0, atol=1e-9 * base.p_ref)
    assert (moved.x_min, moved.x_max) == (base.x_min + a, base.x_max + a)
    assert moved.physical == (base.physical[0] + a, base.physical[1] + a)
    assert moved.zones[0].x_min == base.zones[0].x_min + a and moved.zones[0].x_ref == base.zones[0].x_ref + a
    with pytest.raises(ConfigError) as e:  # an absorbing end is a layer at a position: not moved, refused
        shifted(one_way.scene(end="absorbing"), a)
    assert e.value.parameter == "offset" and "boundaries" in str(e.value)


@pytest.mark.parametrize("ends", closed_tube.ENDS)
def test_closed_tube_energy_stays_bounded_for_300_periods(ends, device):
    n, mode, cfl = 60, 3, 1.0
    steps_per_period = (2 * n / mode) / (cfl * 2.0)  # wavelength / (c0 dt), h = 2 dx
    r = closed_tube.run(cfl=cfl, n=n, mode=mode, initial="standing", ends=ends, allow_unstable=False,
                        n_steps=int(300 * steps_per_period), check_interval=4, device=device)
    assert r.diverged is None
    assert r.sim.n_steps * r.sim.dt / r.period >= 300
    e = np.array(r.energy) / r.e0
    # leapfrog conserves a quadratic form; the energy at whole steps differs from it by at most
    # a factor 1 / (1 - (w dt)^2 / 4), w dt = 2 pi / steps_per_period for this standing wave
    q = (2 * math.pi / steps_per_period) ** 2 / 4
    assert e.min() >= 1 - q - 1e-3 and e.max() <= 1 / (1 - q) + 1e-3
    tenth = len(e) // 10
    assert abs(e[-tenth:].mean() - e[:tenth].mean()) < 1e-3  # no drift


# --- determinism -------------------------------------------------------------------


@pytest.mark.parametrize("kw", [dict(), dict(update="every_step"), dict(precision="float32")],
                         ids=["once", "every_step", "float32"])
def test_two_runs_of_one_configuration_are_bit_identical(kw, device):
    """The rate kernels use no atomics: on every device, two runs give bit-identical p and u."""
    a = one_way.run(dx=0.5, device=device, **kw)
    b = one_way.run(dx=0.5, device=device, **kw)
    assert a.p.tobytes() == b.p.tobytes() and a.u.tobytes() == b.u.tobytes()
