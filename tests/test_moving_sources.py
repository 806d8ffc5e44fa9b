"""Moving point sources: the device weights follow the path, a still path is the fixed source bit for bit,
the Doppler shift a coarse 2D run hears, the 3D retarded-time solution against physics, and bad input."""

import math

import numpy as np
import pytest

from warp_acoustics.errors import ConfigError
from warp_acoustics.model.boundaries import Layer
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.model.source_paths import CirclePath, FunctionPath, LinePath, path_from_data
from warp_acoustics.physics import analytic
from warp_acoustics.physics import moving_monopole as mm
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.solver.particle_setup import SOURCE_H_RATIO, source_weights
from warp_acoustics.solver.simulation import Simulation

C0, RHO0, DX = 340.0, 1.2, 0.05
MEDIUM = Medium(C0, RHO0)


def _config(**kw):
    return SolverConfig(dx=DX, device="cpu", progress=False, **kw)


def _open_box(half=0.6):
    box = Box((-half, -half), (half, half), (False, False))
    return box, box_lattice(box, DX)


PATHS = {
    "line": (lambda: LinePath((0.5 * C0, 0.2 * C0)), (-0.12, -0.05)),
    "circle": (lambda: CirclePath((0.0, 0.0), 0.1, 0.6 * C0 / 0.1, 0.3), (0.1 * math.cos(0.3), 0.1 * math.sin(0.3))),
    "function": (lambda: FunctionPath(lambda t: (-0.1 + 0.4 * C0 * t, 0.05 * math.sin(2e3 * t))), (-0.1, 0.0)),
}


@pytest.mark.parametrize("kind", sorted(PATHS))
def test_device_weights_follow_the_source(kind):
    """After a run of n steps the weights on the device are the NumPy ones around X(t^{n-1} + dt/2): the same
    particles, ŵ to round-off, Σ V ŵ = 1 (the source's whole strength) and centroid Σ V ŵ x = X (a lattice-sampled
    smooth kernel: far below the V dt/2 a half-step slip moves it)."""
    make, start = PATHS[kind]
    box, parts = _open_box()
    src = PointSource(start, 1e-3, "ricker", 300.0, 0.003, path=make())
    kernel = get_kernel(_config().kernel)
    sim = Simulation(parts, MEDIUM, _config(), sources=[src])
    slips = []
    for n_steps in (1, 3, 6):
        t_end = n_steps * sim.config.cfl * sim.h / C0
        sim.run(t_end)
        dt = sim.dt
        assert sim.n_steps == n_steps
        (idx, w, where), = sim.moving_source_weights()
        t_inject = (n_steps - 1 + 0.5) * dt
        x_true = src.position_at([t_inject])[0]
        np.testing.assert_allclose(where, x_true, rtol=0, atol=1e-12)
        ref = PointSource(tuple(x_true), 1e-3)
        ri, rw = source_weights(ref, parts, kernel, SOURCE_H_RATIO)
        order, rorder = np.argsort(idx), np.argsort(ri)
        np.testing.assert_array_equal(idx[order], ri[rorder])
        np.testing.assert_allclose(w[order], rw[rorder], rtol=1e-12, atol=0)
        v = parts.volume[idx]
        assert abs(np.sum(v * w) - 1.0) < 1e-12
        centroid = np.sum((v * w)[:, None] * parts.x[idx], axis=0)
        speed = np.linalg.norm(src.position_at([t_inject + 1e-7])[0] - x_true) / 1e-7
        slips.append(0.5 * speed * dt)
        assert np.linalg.norm(centroid - x_true) < 0.02 * slips[-1], (n_steps, centroid, x_true)
    assert min(slips) > 1e-3 * DX


def test_still_path_is_the_fixed_source_bit_for_bit():
    """A line of velocity 0 is the fixed source (same δρ, same u, bit for bit); the moving machinery at a creeping
    speed (1e-9 m/s) gives the fixed result to round-off: its weights are the fixed ones."""
    box, parts = _open_box(0.5)
    fixed = PointSource((0.05, 0.0), 1e-3, "ricker", 300.0, 0.003)
    runs = {}
    for name, path in (("fixed", None), ("still", LinePath((0.0, 0.0))), ("creep", LinePath((1e-9, 0.0)))):
        sim = Simulation(parts, MEDIUM, _config(), sources=[PointSource(fixed.position, 1e-3, "ricker", 300.0, 0.003,
                                                                         path=path)])
        runs[name] = sim.run(0.004)
    assert np.array_equal(runs["fixed"].drho, runs["still"].drho) and np.array_equal(runs["fixed"].u, runs["still"].u)
    scale = np.max(np.abs(runs["fixed"].drho))
    assert scale > 0
    assert np.max(np.abs(runs["creep"].drho - runs["fixed"].drho)) < 1e-9 * scale


def test_coarse_2d_run_hears_the_doppler_shift():
    """A 2D run at M = 0.3 (20 points per received wavelength ahead): the frequency heard ahead and behind (zero
    crossings) within 0.3 % of what the Doppler condition ω_r = ω ± k V gives with the scheme's phase speed
    c0 (1 - b (kh)²) (docs/accuracy.md), and within 2 % of the exact f / (1 ∓ M) (the phase-speed error
    alone, 1 % ahead at this spacing); a source whose weights stayed at its start would be heard at f,
    30 % off ahead."""
    from scenarios import moving_source

    res = moving_source.run(dim=2, mach=0.3, ppw=20.0, periods=10.0, ramp=1.0, distance=0.75, layer=0.75,
                            progress=False, device="cpu")
    rows = {r["probe"]: r for r in res.metrics["received"]}
    f = 340.0
    assert rows["ahead"]["f_exact_hz"] == pytest.approx(f / 0.7, rel=1e-12)
    assert rows["behind"]["f_exact_hz"] == pytest.approx(f / 1.3, rel=1e-12)
    for name in ("ahead", "behind"):
        assert abs(rows[name]["f_measured_hz"] / rows[name]["f_scheme_hz"] - 1.0) < 3e-3, rows[name]
        assert abs(rows[name]["f_measured_hz"] / rows[name]["f_exact_hz"] - 1.0) < 0.02, rows[name]


# -- the exact solution ----------------------------------------------------------------------------------------


def _tone(path, start=(0.0, 0.0, 0.0), f=200.0):
    return PointSource(start, 1e-3, "harmonic", f, ramp=2.0, path=path)


def test_line_closed_form_equals_the_general_retarded_time_solution():
    """The line's closed form R* = sqrt(ξ² + (1 - M²) ρ²) against the contraction for τ and a central difference
    of Q(τ) / (R (1 - M_R)) (the same line given as a function of time)."""
    v = np.array([0.5 * C0, 0.1 * C0, 0.0])
    x = np.array([[40.0, 0.0, 0.0], [-5.0, 1.0, 0.0], [1.0, 3.0, 0.5], [2.0, -2.0, 4.0]])
    t = np.linspace(0.03, 0.06, 9)
    a = mm.pressure(x, t, _tone(LinePath(v)), RHO0, C0)
    b = mm.pressure(x, t, _tone(FunctionPath(lambda s: v * s)), RHO0, C0)
    assert np.max(np.abs(a)) > 0
    assert np.max(np.abs(a - b)) < 1e-6 * np.max(np.abs(a))


def test_slow_source_is_the_fixed_monopole():
    """M -> 0 (1e-9 m/s) gives analytic.monopole_pressure's ρ0 Q'(t - r/c0) / (4π r)."""
    x = np.array([[3.0, 0.0, 0.0], [-1.0, 2.0, 0.5]])
    t = np.linspace(0.02, 0.05, 11)
    p = mm.pressure(x, t, _tone(LinePath((1e-9, 0.0, 0.0))), RHO0, C0)
    r = np.linalg.norm(x, axis=1)
    want = np.array([analytic.monopole_pressure(r, ti, _tone(None), RHO0, C0, 3) for ti in t]).T
    assert np.max(np.abs(p - want)) < 1e-9 * np.max(np.abs(want))


def test_retarded_solution_solves_the_wave_equation():
    """p_tt - c0² ∇²p = 0 away from the source (4th-order differences), at M = 0.6 on a line and on a circle."""
    for path in (LinePath((0.6 * C0, 0.0, 0.0)), CirclePath((0.0, 0.0, 0.0), 2.0, 0.6 * C0 / 2.0)):
        start = tuple(path.positions([0.0], np.zeros(3))[0])
        src = _tone(path, start)
        x0 = np.array([[3.0, 4.0, 1.0]])
        t0, h, k = 0.04, 2e-2, 2e-2 / C0

        def p(dx_, dt_):
            return mm.pressure(x0 + dx_, np.array([t0 + dt_]), src, RHO0, C0)[0, 0]

        c = np.array([-1.0, 16.0, -30.0, 16.0, -1.0]) / 12.0
        off = np.arange(-2, 3)
        ptt = sum(ci * p(np.zeros(3), o * k) for ci, o in zip(c, off)) / k**2
        lap = 0.0
        for a in range(3):
            e = np.zeros(3)
            e[a] = 1.0
            lap += sum(ci * p(o * h * e, 0.0) for ci, o in zip(c, off)) / h**2
        assert abs(ptt) > 0
        assert abs(ptt - C0**2 * lap) < 2e-4 * abs(ptt), (path.kind, ptt, C0**2 * lap)


@pytest.mark.parametrize("theta_deg", [0.0, 60.0, 120.0, 180.0])
def test_far_field_received_frequency(theta_deg):
    """Far away (10^4 λ) the tone is heard at f / (1 - M cos θ_e), θ_e the emission angle (zero crossings of the
    exact signal over 20 periods)."""
    from scenarios.moving_source import zero_crossing_frequency

    f, mach = 200.0, 0.5
    src = _tone(LinePath((mach * C0, 0.0, 0.0)), f=f)
    th = math.radians(theta_deg)
    far = 1e4 * C0 / f
    x = np.array([[far * math.cos(th), far * math.sin(th), 0.0]])
    t0 = far / C0 + 0.05  # heard from emission times after the 2-period ramp on
    t = t0 + np.linspace(0.0, 20.0 / f, 20001)
    sig = mm.pressure(x, t, src, RHO0, C0)[0]
    got = zero_crossing_frequency(t, sig)[0]
    theta_e = mm.emission_angle(x, t[t.size // 2], src, C0)[0]  # θ seen from X(τ), not from the origin
    assert abs(theta_e - th) < 2e-3
    assert got == pytest.approx(f / (1.0 - mach * math.cos(theta_e)), rel=5e-5)
    assert got == pytest.approx(float(mm.received_frequency(f, mach, math.cos(theta_e))), rel=5e-5)


# -- bad input --------------------------------------------------------------------------------------------------


def _one_line(err):
    return "\n" not in str(err.value)


def test_bad_paths_are_refused_in_one_line():
    box, parts = _open_box(0.5)
    cases = [
        (lambda: Simulation(parts, MEDIUM, _config(), sources=[PointSource((0.0, 0.0), 1.0, path=LinePath((C0, 0.0)))]),
         "path", "Mach 1"),
        (lambda: Simulation(parts, MEDIUM, _config(),
                            sources=[PointSource((0.0, 0.0), 1.0, path=LinePath((0.9 * C0, 0.0)))]), "path", "0.8"),
        (lambda: PointSource((0.0, 0.0), 1.0, path=CirclePath((0.0, 0.0), 0.1, 10.0)), "position", "circle"),
        (lambda: PointSource((0.0, 0.0), 1.0, path=LinePath((1.0, 2.0, 3.0))), "path", "coordinates"),
        (lambda: path_from_data({"kind": "spiral"}), "path kind", "line"),
        (lambda: path_from_data({"kind": "line"}), "path", "velocity"),
    ]
    for make, param, word in cases:
        with pytest.raises(ConfigError) as err:
            make()
        assert err.value.parameter == param and word in str(err.value) and _one_line(err), str(err.value)


def test_a_path_leaving_the_domain_or_entering_a_layer_is_refused_before_stepping():
    box, parts = _open_box(0.5)
    src = PointSource((0.0, 0.0), 1e-3, "ricker", 300.0, 0.003, path=LinePath((0.5 * C0, 0.0)))
    sim = Simulation(parts, MEDIUM, _config(), sources=[src])
    with pytest.raises(ConfigError) as err:
        sim.run(0.01)  # travels 1.7 m in a 1 m box
    assert err.value.parameter == "path" and "leaves the domain" in str(err.value) and _one_line(err)
    layer = Layer(0.4, 0.1, "high", axis=0)
    sim = Simulation(parts, MEDIUM, _config(), sources=[src], layers=[layer])
    with pytest.raises(ConfigError) as err:
        sim.run(0.001)  # the support (0.3 m) reaches the layer at x = 0.4 m after 0.6 ms, the box edge never
    assert err.value.parameter == "path" and "layer" in str(err.value) and _one_line(err)


def test_scene_refuses_a_supersonic_mach_number():
    from scenarios import moving_source

    for mach in (1.0, 1.5, 0.85, -0.1):
        with pytest.raises(ConfigError) as err:
            moving_source.method_defaults_of({"mach": mach})
        assert err.value.parameter == "mach" and _one_line(err)


def test_scene_file_path_table(tmp_path):
    """A scene file's [[sources]] path = {kind = "line", velocity = [...]} gives a moving source."""
    from warp_acoustics.io import scene_file

    text = """
[scene]
name = "moving"
dimension = 2
t_end = 0.001
[domain]
lo = [-1.0, -1.0]
hi = [1.0, 1.0]
[[sources]]
position = [0.0, 0.0]
amplitude = 1e-3
waveform = "harmonic"
frequency = 200.0
path = {kind = "line", velocity = [100.0, 0.0]}
"""
    path = tmp_path / "moving.toml"
    path.write_text(text)
    src = scene_file.load(path).scene.sources[0]
    assert isinstance(src.path, LinePath) and src.moves and np.array_equal(src.path.velocity, [100.0, 0.0])
    bad = text.replace('kind = "line"', 'kind = "zigzag"')
    path.write_text(bad)
    with pytest.raises(ConfigError) as err:
        scene_file.load(path)
    assert "zigzag" in str(err.value) and _one_line(err)
