"""The accuracy options at d = 1: kernel gradient correction, linearised rates, density diffusion.

Expected values come from the physics of the continuous equations and from the
cubic spline's formula, written out here, not from the code under test. Runs
are of the one-way scene at dx = 0.2 m or 0.1 m (a few hundred steps each), on the
one solver (Simulation); the operators are read from its public structure
(``structure.host_lists()``: the stored, corrected weights) and
``diffusion_pair_values()`` (the density diffusion's pair weights), on the band
(the 1D fast path) and the CSR.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import warp as wp

from scenarios import counter_propagating as cp
from scenarios import one_way
from warp_acoustics import ConfigError, Medium, SolverConfig, get_kernel
from warp_acoustics.physics import accuracy
from warp_acoustics.physics import stability
from warp_acoustics.model.geometry import tube
from warp_acoustics.analysis.metrics import wave_regions
from warp_acoustics.solver.simulation import Simulation

wp.config.log_level = 30
PA, OMEGA, C0, RHO0, T = 50.0, 50.0, 340.0, 1.0, 0.2
K = OMEGA / C0
LAM = 2 * math.pi / K
X_MID = 0.5 * (LAM / 8 + C0 * T - LAM / 4)  # middle of the one-way scene's smooth region


def cubic_dw(q):
    """dF/dq of the M4 cubic spline (sigma_1 = 2/3), written out."""
    q = np.asarray(q, dtype=float)
    return np.where(q < 1, -3 * q + 2.25 * q**2, np.where(q < 2, -0.75 * (2 - q) ** 2, 0.0))


def cubic_moment(h_ratio, power=1):
    """Lattice moment -2 dx sum_m (m dx)^power W'(m dx) of the cubic spline (dx = 1)."""
    m = np.arange(1, 8)
    return float(-2 * np.sum(m**power * (2 / 3) / h_ratio**2 * cubic_dw(m / h_ratio)))


def cubic_m1(h_ratio):
    """Lattice gradient moment M1 = -2 dx sum_m (m dx) W'(m dx) of the cubic spline (dx = 1)."""
    return cubic_moment(h_ratio, 1)


# -- kernel gradient correction ----------------------------------------------


STORED = ["band", "csr"]  # the 1D structures that store their (corrected) weights per pair


def _dense(sim, values=None):
    """Per-pair values of the solver's structure (default its weights w_ij, host_lists order) as a dense
    N x N matrix, float64; ``values`` (P,) in place of the weights (e.g. a diffusion pair weight)."""
    offsets, nbr, w = sim.structure.host_lists()
    n = offsets.size - 1
    rows = np.repeat(np.arange(n), np.diff(offsets))
    out = np.zeros((n, n))
    np.add.at(out, (rows, nbr), w[:, 0] if values is None else values)
    return out


@pytest.mark.parametrize("structure", STORED)
@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_corrected_band_differentiates_a_linear_field_exactly(jitter, structure, device):
    """sum_j (w_ij / rho0)(f_j - f_i) with the corrected weights is f' for f = a + b x, ends included.

    On the 20 % jittered set the volumes differ from particle to particle, so only
    the moment built with the neighbours' volumes V_j makes the derivative exact.
    """
    parts = tube(-2.0, 6.0, 0.2, jitter=jitter, seed=4)
    x = parts.x[:, 0]
    f = 3.0 + 2.5 * x
    for correction, exact_everywhere in (("none", False), ("kgc", True)):
        cfg = SolverConfig(dx=0.2, h_ratio=1.3, correction=correction, structure=structure, device=device)
        sim = Simulation(parts, Medium(C0, RHO0), cfg)
        a = _dense(sim) / RHO0
        grad = a @ f - a.sum(axis=1) * f
        interior = slice(3, parts.n - 3)
        if exact_everywhere:
            np.testing.assert_allclose(grad, 2.5, rtol=1e-12)
        elif jitter == 0.0:  # the uncorrected operator is M1 times the derivative on the lattice
            np.testing.assert_allclose(grad[interior], 2.5 * cubic_m1(1.3), rtol=1e-12)
            assert abs(grad[0] - 2.5) > 0.1  # one-sided at the ends
        else:  # and off the lattice it is not exact anywhere in particular
            assert np.abs(grad[interior] - 2.5).max() > 0.05


SBP_OPTIONS = {
    "paper": dict(),
    "linear": dict(formulation="linear"),
    "kgc": dict(correction="kgc"),
    "antuono": dict(diffusion=0.1),
    "molteni": dict(diffusion=0.1, diffusion_form="molteni"),
    "all": dict(correction="kgc", formulation="linear", diffusion=0.1),
}


@pytest.mark.parametrize("structure", STORED)
@pytest.mark.parametrize("name", list(SBP_OPTIONS))
def test_summation_by_parts_on_the_solvers_weights_on_a_jittered_set(name, structure, device):
    """The discrete divergence is minus the adjoint of the discrete gradient, on any particle set.

    With A_ij = w_ij / rho0 = L_i V_j dW_ij/dx_i the stored weights (L_i = 1 without
    the correction), eq. (4)'s divergence is (D u)_i = sum_j A_ij (u_j - u_i) and
    eq. (5)'s gradient (G p)_i = sum_j A_ij (p_i + p_j). Because dW_ij/dx_i =
    -dW_ji/dx_j, the matrix (V_i / L_i) A_ij = V_i V_j dW_ij/dx_i is antisymmetric,
    and so <D u, p> = -<u, G p> in the inner product <a, b> = sum_i (V_i / L_i) a_i b_i.
    The diffusion's pair weights (diffusion: 2 nu F_ij and, for Antuono, nu g_ij with
    F_ij = V_j (-W'(r_ij) / r_ij), g_ij = V_j dW_ij/dx_i) make (V_i 2 nu F_ij) symmetric with
    F_ij >= 0, a self-adjoint, negative semi-definite Laplacian in the V-weighted product, and
    Antuono's term (V_i g_ij antisymmetric) adds no mass: sum_i V_i D_i = 0.
    L_i comes from the NumPy reference, not from the solver.
    """
    from warp_acoustics.solver import reference

    parts = tube(0.0, 15.0, 0.25, jitter=0.2, seed=1)
    x = parts.x[:, 0]
    medium = Medium(C0, 1.25)
    cfg = SolverConfig(dx=0.25, h_ratio=1.3, structure=structure, device=device, **SBP_OPTIONS[name])
    sim = Simulation(parts, medium, cfg)
    kgc = reference.correction_matrices(parts.x, parts.volume, "cubic", 1.3 * 0.25)[:, 0, 0]   # L_i
    v = parts.volume
    omega = v / (kgc if cfg.correction == "kgc" else 1.0)
    a = _dense(sim) / medium.rho0
    rows = a.sum(axis=1)
    div = a - np.diag(rows)
    grad = a + np.diag(rows)
    lhs, rhs = omega[:, None] * div, -(omega[:, None] * grad).T
    assert np.abs(lhs - rhs).max() <= 1e-13 * np.abs(lhs).max()
    assert np.abs(lhs).max() > 0.1
    values = sim.diffusion_pair_values()
    assert (values is None) == (cfg.diffusion == 0.0)
    if cfg.diffusion > 0.0:
        lap = _dense(sim, values[:, 0])                        # 2 nu F_ij
        lap_op = lap - np.diag(lap.sum(axis=1))                  # sum_j lap_ij (f_j - f_i)
        sym = v[:, None] * lap_op
        assert lap.min() >= 0.0 and np.abs(lap).max() > 0.0
        assert np.abs(sym - sym.T).max() <= 1e-13 * np.abs(sym).max()
        assert np.linalg.eigvalsh(0.5 * (sym + sym.T)).max() <= 1e-12 * np.abs(sym).max()
        if cfg.diffusion_form == "molteni":
            assert values.shape[1] == 1                         # no gradient term
            d_op = lap_op
        else:
            nu_g = _dense(sim, values[:, 1])                     # nu g_ij
            anti = v[:, None] * nu_g
            assert np.abs(anti + anti.T).max() <= 1e-13 * np.abs(anti).max() and np.abs(anti).max() > 0.0
            # G_i = L_i sum_j V_j (drho_j - drho_i) dW_ij/dx_i, with the reference's L_i (whatever the correction)
            g = nu_g / (cfg.diffusion * cfg.h_ratio * cfg.dx * C0)
            g_op = kgc[:, None] * (g - np.diag(g.sum(axis=1)))
            np.testing.assert_allclose(g_op @ (3.0 + 2.5 * x), 2.5, rtol=1e-12)  # the corrected gradient
            d_op = lap_op - (np.diag(nu_g.sum(axis=1)) + nu_g) @ g_op  # D_i = ... - sum_j (G_i + G_j) nu g_ij
        rng = np.random.default_rng(0)
        for _ in range(3):
            drho = rng.standard_normal(parts.n)
            rate = d_op @ drho
            assert abs(v @ rate) <= 1e-12 * (v @ np.abs(rate))


def test_kgc_removes_the_phase_speed_error_of_h_1_3(device):
    """Cubic spline at h = 1.3 dx: the wave runs at M1 c0, a phase lead k x (1 - 1/M1); KGC removes it."""
    m1 = cubic_m1(1.3)
    assert m1 == pytest.approx(1.0224, abs=1e-4)
    expected = K * X_MID * (1 - 1 / m1)  # about 0.10 rad
    plain = one_way.run(dx=0.2, h_ratio=1.3, formulation="linear", device=device).metrics
    kgc = one_way.run(dx=0.2, h_ratio=1.3, formulation="linear", correction="kgc", device=device).metrics
    assert plain["phase_error_rad"] == pytest.approx(expected, rel=0.05)
    assert abs(kgc["phase_error_rad"]) < 0.02 * expected
    assert kgc["rms_error_rel"] < 0.15 * plain["rms_error_rel"]


# -- linearised rates (the error floor of the paper's scheme) ------------------------


def _nonlinear_part(formulation, device, dx=0.2):
    """p/pA at pA = 50 Pa minus p/pA at 0.5 Pa on the smooth region: what is not linear in the amplitude."""
    big = one_way.run(dx=dx, formulation=formulation, device=device)
    small = one_way.run(dx=dx, formulation=formulation, amplitude=0.5, device=device)
    smooth = wave_regions(big.x, T, big.scene.zones, C0, big.scene.physical)["smooth"]
    return big.x[smooth], (big.p / PA - small.p / 0.5)[smooth]


def test_linear_formulation_is_exactly_linear(device):
    _, d = _nonlinear_part("linear", device)
    assert np.abs(d).max() < 1e-12


def test_paper_formulation_grows_the_second_harmonic_of_its_nonlinearity(device):
    """Eq. (5) on fixed particles: wave speed c0 (1 - 2 drho/rho0), so a simple wave of amplitude pA grows
    -(pA / (rho0 c0^2)) k x sin(2 psi) relative to pA (psi = omega t - k x): the paper scheme's error floor."""
    x, d = _nonlinear_part("paper", device)
    psi = OMEGA * T - K * x
    basis = np.stack([K * x * np.sin(2 * psi), K * x * np.cos(2 * psi), np.ones_like(x)], axis=1)
    coef, *_ = np.linalg.lstsq(basis, d, rcond=None)
    theory = -(PA - 0.5) / (RHO0 * C0**2)  # the 0.5 Pa run carries 1/100 of the same harmonic
    assert coef[0] == pytest.approx(theory, rel=0.05)
    assert abs(coef[1]) < 0.1 * abs(theory)


# -- density diffusion --------------------------------------------------------


def test_molteni_diffusion_damps_the_wave_at_the_laplacian_rate(device):
    """The Laplacian form damps amplitude as exp(-alpha x), alpha = delta h k^2 / 2 per metre travelled."""
    delta, dx = 0.5, 0.1
    m = one_way.run(dx=dx, formulation="linear", diffusion=delta, diffusion_form="molteni", cfl=0.5,
                    device=device).metrics
    alpha = delta * 2 * dx * K**2 / 2
    xs = np.linspace(LAM / 8, C0 * T - LAM / 4, 2001)
    expected = float(np.mean(np.exp(-alpha * xs))) - 1.0  # about -3.4e-2
    assert m["amplitude_error_rel"] == pytest.approx(expected, rel=0.05)


def test_antuono_diffusion_spares_the_resolved_wave(device):
    """The Antuono form vanishes on linear fields: the resolved wave loses < 1e-3 of what the Laplacian takes."""
    delta, dx = 0.5, 0.1
    m = one_way.run(dx=dx, formulation="linear", diffusion=delta, cfl=0.5, device=device).metrics
    laplacian_loss = delta * 2 * dx * K**2 / 2 * X_MID  # about 3.4e-2
    assert abs(m["amplitude_error_rel"]) < 1e-3 * laplacian_loss


def _step_matrix(kernel, h_ratio, cfl, correction, delta, form, n=160):
    """One leapfrog step of the linearised scheme on a periodic lattice (dx = 1, c0 = rho0 = 1), built densely."""
    h = h_ratio
    x = np.arange(n, dtype=float)
    r = x[None, :] - x[:, None]
    r = (r + n / 2) % n - n / 2                        # x_j - x_i, periodic
    dist = np.abs(r)
    dwdx = np.where(dist > 0, kernel.dw_dr(dist, h) * (-r) / np.where(dist > 0, dist, 1), 0.0)  # dW_ij/dx_i
    moment = np.sum(r * dwdx, axis=1)
    L = 1 / moment if correction == "kgc" else np.ones(n)
    grad_diff = L[:, None] * (dwdx - np.diag(dwdx.sum(axis=1)))  # (G f)_i = L_i sum_j (f_j - f_i) dW_ij
    grad_sym = L[:, None] * (dwdx + np.diag(dwdx.sum(axis=1)))   # L_i sum_j (f_i + f_j) dW_ij
    dt = cfl * h
    D = np.zeros((n, n))
    if delta > 0:
        Lg = (1 / moment)[:, None] * (dwdx - np.diag(dwdx.sum(axis=1)))  # corrected gradient, always
        w = np.where(dist > 0, 2 * r * dwdx / np.where(dist > 0, dist, 1) ** 2, 0.0)
        lap = delta * h * (w - np.diag(w.sum(axis=1)))
        D = lap
        if form == "antuono":
            half = 0.5 * delta * h * w * r
            D = D - (np.diag(half.sum(axis=1)) @ Lg + half @ Lg)
    eye, zero = np.eye(n), np.zeros((n, n))
    # eq. (4): d(drho_i)/dt = L_i sum_j (u_i - u_j) dW_ij = -(G u)_i, plus D drho; eq. (5): du_i/dt = -(G_sym drho)_i
    drift = np.block([[eye + dt * D, -dt * grad_diff], [zero, eye]])
    kick = np.block([[eye, zero], [-dt * grad_sym, eye]])
    return kick @ drift


@pytest.mark.parametrize("kernel, h_ratio, correction, delta, form", [
    ("cubic", 2.0, "none", 0.0, "antuono"),
    ("cubic", 1.3, "kgc", 0.0, "antuono"),
    ("cubic", 2.0, "kgc", 0.2, "antuono"),
    ("cubic", 2.0, "none", 1.0, "molteni"),
    ("wendland_c4", 1.5, "kgc", 0.1, "antuono"),
])
def test_stability_limit_with_options_matches_the_step_matrix(kernel, h_ratio, correction, delta, form):
    """Spectral radius of the dense one-step matrix: <= 1 just below the predicted CFL limit, > 1 just above."""
    k = get_kernel(kernel)
    limit = stability.max_stable_cfl(k, h_ratio, 1, correction, delta, form)
    below = np.abs(np.linalg.eigvals(_step_matrix(k, h_ratio, 0.98 * limit, correction, delta, form))).max()
    above = np.abs(np.linalg.eigvals(_step_matrix(k, h_ratio, 1.03 * limit, correction, delta, form))).max()
    assert below <= 1 + 1e-8
    assert above > 1 + 1e-4


# -- what is refused ------------------------------------------------------------


def _one_solver(**kwargs):
    """Simulation at d = 1 with ``kwargs`` on top of dx = 0.1 m: its checks of the config."""
    return Simulation(tube(0.0, 5.0, 0.1), Medium(C0, RHO0), SolverConfig(dx=0.1, **kwargs))


@pytest.mark.parametrize("kwargs", [dict(correction="kgc"), dict(formulation="linear"), dict(diffusion=0.1)])
def test_searching_paths_refuse_the_options(kwargs):
    with pytest.raises(ConfigError) as e:
        _one_solver(update="every_step", **kwargs)
    assert e.value.parameter == "update" and "update='once'" in str(e.value)


@pytest.mark.parametrize("kwargs, name, allowed", [
    (dict(correction="cspm"), "correction", "none, kgc"),
    (dict(formulation="nonlinear"), "formulation", "paper, linear"),
    (dict(diffusion=-0.1), "diffusion", ">= 0"),
    (dict(diffusion=float("nan")), "diffusion", "finite"),
    (dict(diffusion=0.1, diffusion_form="fourth"), "diffusion_form", "antuono, molteni"),
    # the limit with delta = 1 is about 0.37: cfl 1 is stable without diffusion, so diffusion is named
    (dict(diffusion=1.0, cfl=1.0), "diffusion", "0 <= diffusion <= "),
    (dict(diffusion=1e9), "diffusion", "0 <= diffusion <= "),
    (dict(diffusion=0.1, cfl=1.95), "cfl", "0 < cfl <= "),  # above the limit 1.93 even without diffusion
])
def test_bad_options_name_the_parameter(kwargs, name, allowed):
    with pytest.raises(ConfigError) as e:
        _one_solver(**kwargs)
    assert e.value.parameter == name and allowed in str(e.value) and "\n" not in str(e.value)


def test_options_run_on_the_counter_propagating_scene(device):
    """Both waves with every option on: the superposition is recovered (fit errors per zone small)."""
    m = cp.run(dx=0.2, formulation="linear", correction="kgc", h_ratio=1.3, diffusion=0.05, cfl=1.5,
               device=device).metrics
    assert m["status"] == "ok"
    assert max(abs(a) for a in m["amplitude_error_rel_zones"]) < 5e-3
    assert max(abs(p) for p in m["phase_error_rad_zones"]) < 5e-3


def test_leading_dispersion_of_the_nearest_neighbour_stencil():
    """Cubic spline at h = dx: only j = i +- 1 contribute, so the SPH derivative is the central difference,
    whose symbol sin(k dx)/dx gives c/c0 = 1 - (k dx)^2/6; leapfrog's + CFL^2 (k h)^2/24 cancels it at CFL 2."""
    d = accuracy.leading_dispersion(get_kernel("cubic"), 1.0)
    assert d["m1"] == pytest.approx(1.0, abs=1e-12)
    assert d["beta"] == pytest.approx(1 / 6, rel=1e-5)
    assert d["cfl_cancel"] == pytest.approx(2.0, rel=1e-5)
    # the correction sets m1 to 1 whatever M1 is; beta is of the normalised symbol: expanding
    # sin(m theta) in sigma(theta) = -2 sum_m W'(m) sin(m theta) gives sigma / theta = M1 - M3 theta^2 / 6,
    # so beta = M3 / (6 M1 h^2) with M3 = -2 sum_m m^3 W'(m)
    d = accuracy.leading_dispersion(get_kernel("cubic"), 1.3, "kgc")
    assert d["m1"] == 1.0
    assert d["beta"] == pytest.approx(cubic_moment(1.3, 3) / (6 * cubic_m1(1.3) * 1.3**2), rel=1e-5)


@pytest.mark.parametrize("scene_module", [one_way, cp])
@pytest.mark.parametrize("kernel", ["cubic", "quintic", "wendland_c2", "wendland_c4"])
def test_every_kernel_runs_end_to_end_from_the_cli(scene_module, kernel, tmp_path):
    """--kernel K with the correction and linear rates, through the command line: the wave's phase is right."""
    import json

    from warp_acoustics import cli

    argv = ["--kernel", kernel, "--dx", "0.2", "--correction", "kgc", "--formulation", "linear", "--out",
            str(tmp_path), "--no-figures", "--quiet"]
    if scene_module is cp:  # the paper's zones: a transparent zone adds its own small phase error
        argv += ["--zones", "driven"]
    assert cli.main(scene_module.NAME, "test", scene_module.add_arguments, scene_module.build, argv) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["config"]["kernel"] == kernel and m["config"]["correction"] == "kgc"
    assert m["status"] == "ok" and m["rms_error_rel"] < 2e-2
    assert abs(m["phase_error_rad"]) < 5e-3 and abs(m["amplitude_error_rel"]) < 5e-3


@pytest.mark.parametrize("cfl", [1.0, 1.5])
def test_front_overshoot_is_the_airy_dispersion_of_the_kink(cfl, device):
    """The front is a kink (dp/dx jumps by k pA). A long-wave phase speed c0 (1 - b (k h)^2), b = beta - CFL^2/24
    (beta = 1/6: the M4 spline has variance h^2/3, so W^(k) = 1 - (k h)^2/6; leapfrog adds CFL^2/24), turns
    it into an Airy profile of width w = (3 b h^2 c0 t)^(1/3) whose error at the front is -Ai'(0) k pA w."""
    dx = 0.1
    m = one_way.run(dx=dx, formulation="linear", cfl=cfl, device=device).metrics
    b = 1 / 6 - cfl**2 / 24
    w = (3 * b * (2 * dx) ** 2 * C0 * T) ** (1 / 3)
    predicted = 0.258819403792807 * K * w  # relative to pA
    assert m["front_overshoot_rel"] == pytest.approx(predicted, rel=0.05)


def test_column_major_band_gives_the_same_run(monkeypatch):
    """The GPU layout of the band (weights stored [k, i]: band's ``column_major``), forced on the CPU,
    with every option's table in it: the same field."""
    from warp_acoustics.structures import band

    real, used = band.build_band_rows, []

    def column_major(*args, **kwargs):
        kwargs["column_major"] = True
        used.append(True)
        return real(*args, **kwargs)

    kw = dict(dx=0.2, h_ratio=1.3, correction="kgc", formulation="linear", diffusion=0.1, cfl=1.5, structure="band")
    row_major = one_way.run(**kw)
    assert row_major.metrics["structure"] == "band"
    monkeypatch.setattr(band, "build_band_rows", column_major)
    col_major = one_way.run(**kw)
    assert used
    np.testing.assert_allclose(col_major.p, row_major.p, rtol=0, atol=1e-12 * PA)
    assert np.abs(col_major.p).max() > 0.5 * PA


def test_memory_bytes_counts_the_arrays_of_the_options(device):
    """Antuono's diffusion in float32 on the band holds a table of (2 nu F, nu g) per band entry, the density
    gradient G and its L_i per particle: (2 width + 2) 4 B more per particle.

    Cubic spline at h = 1.3 dx: neighbours reach |j - i| = 2 (support 2.6 dx), a band
    5 wide (physics/diffusion.py: c = d + 1 components per pair, a d-vector G and a d x d L_i).
    """
    parts = tube(0.0, 50.0, 0.1)
    kw = dict(dx=0.1, h_ratio=1.3, precision="float32", structure="band", device=device)
    plain = Simulation(parts, Medium(), SolverConfig(**kw))
    diffused = Simulation(parts, Medium(), SolverConfig(diffusion=0.05, **kw))
    assert plain.structure.width == 5
    assert diffused.memory_bytes() - plain.memory_bytes() == (2 * 5 + 2) * 4 * parts.n
