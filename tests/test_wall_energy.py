"""The energy balance of a moving wall (analysis/wall_energy.py): W = ΔE + D + S, and a long vibration bounded.

Against physics, not the code: on a piston's face the exact pressure is ρ0 c0 V(t) (a simple wave leaves it,
physics/piston.py), so its work is W = ρ0 c0 ∫ V² dt and the energy it sweeps S = ∫ e_w V dt = ρ0 ∫ V³ dt
(e_w = ρ0 V²: kinetic and potential alike); the residual W - ΔE - D - S vanishes for the exact field. The tone
at M = 0.1 (about 280 points per wavelength) closes it to about 2e-4 of Σ|ΔW| at every t, the pulse at 60
points to about 3e-3 (docs/moving_walls.md); the tolerances sit a few times above. Work summed with the wall's
velocity half a step late, or the covered particles' energy counted, break them.
"""

import math

import numpy as np
import pytest
from dataclasses import replace

from scenarios import piston as piston_scene
from warp_acoustics.analysis import wall_energy
from warp_acoustics.errors import ConfigError
from warp_acoustics.model import domain
from warp_acoustics.model.boundaries import Layer, Wall
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.solver.simulation import Simulation

C0, RHO0 = 340.0, 1.2


def exact_work_and_swept(result) -> tuple:
    """(ρ0 c0 ∫ V² dt, ρ0 ∫ V³ dt) to t_end, by a fine midpoint rule, J per unit area."""
    wall, t_end = result.scene.walls[0], result.scene.t_end
    t = (np.arange(200000) + 0.5) * t_end / 200000
    v = wall.velocity_at(t)
    return RHO0 * C0 * np.sum(v * v) * t_end / t.size, RHO0 * np.sum(v**3) * t_end / t.size


@pytest.mark.parametrize("kw, tol", [(dict(motion="harmonic", mach=0.1), 5e-4), (dict(motion="pulse", mach=0.25), 6e-3)])
def test_piston_energy_balance_closes(kw, tol):
    """The piston's work against the energy gained and swept (no wave reaches the layer by t_end): residual within
    ``tol`` of Σ|ΔW| at every t; W and S within 1 % of the exact face's."""
    result = piston_scene.run(displacement=10.0, **kw)
    eb = result.metrics["energy_balance"]
    assert eb["max_residual_rel"] < tol, eb
    assert eb["residual_rel"] <= eb["max_residual_rel"]
    w, s = exact_work_and_swept(result)
    assert eb["work_j"] == pytest.approx(w, rel=1e-2)
    assert eb["swept_j"] == pytest.approx(s, rel=1e-2, abs=1e-2 * abs(w))
    assert abs(eb["absorbed_j"]) < 1e-9 * w  # nothing reached the layer
    assert eb["energy_gain_j"] == pytest.approx(w - s, rel=2 * tol)


def test_vibrating_piston_balance_with_the_layer_absorbing():
    """The tone in a short tube (the layer 2 wavelengths on) for 12 periods: the layer takes most of the work and
    the balance closes within 5e-3 (measured 2.6e-3)."""
    config = SolverConfig(**piston_scene.METHOD_DEFAULTS, progress=False)
    sc = piston_scene.scene(config, displacement=4.0, mach=0.1, motion="harmonic", tube=2.0, t_end=0.045)
    sim = domain.build(replace(sc, probes=()), config)
    series = wall_energy.measure(sim, sc.t_end, every=50)
    eb = wall_energy.summary(series)
    assert eb["absorbed_j"] > 0.6 * eb["work_j"], eb
    assert eb["max_residual_rel"] < 5e-3, eb
    assert np.all(np.diff(series["absorbed"]) >= 0.0)  # the layer only takes energy out


def test_vibrating_piston_stays_bounded_for_10000_steps():
    """The tone (4-spacing swing, M = 0.1) for 1e4 steps (about 100 periods) into the layer: the run passes the
    guard, the energy stays near E0 + Σ|p_w V| dt while it grows and then within 20 % of its steady mean, and its mean over the last 4 periods is that over periods 5-9
    within 1 % (measured 4.5e-4: python -m benchmarks.moving_wall_energy)."""
    config = SolverConfig(**dict(piston_scene.METHOD_DEFAULTS), progress=False, check_interval=25)
    dt = config.cfl * config.h_ratio * config.dx / C0
    sc = piston_scene.scene(config, displacement=4.0, mach=0.1, motion="harmonic", tube=2.0, t_end=9999.5 * dt)
    sim = domain.build(replace(sc, probes=()), config)
    rows = []
    sim.run(sc.t_end, on_check=lambda done, n: rows.append((done * sim.dt, sim.energy(sim.dt)[0], sim.work())))
    assert sim.n_steps == 10000
    t, e, bound = (np.array(c) for c in zip(*rows))
    period = sc.params["time_scale_s"]
    assert np.all(np.isfinite(e)) and np.all(e <= 1.1 * bound)  # the guard's |work| at the new level: within 10 %
    assert e.max() < 1.2 * e[t >= 5 * period].mean()  # no growth beyond the steady tone's ripple
    first, last = (t >= 5 * period) & (t < 9 * period), t >= t[-1] - 4 * period
    assert abs(e[last].mean() / e[first].mean() - 1.0) < 1e-2, (e[last].mean(), e[first].mean())


def test_balance_needs_a_moving_wall():
    box = Box((0.0,), (1.0,), (False,))
    sim = Simulation(box_lattice(box, 0.01), Medium(C0, RHO0), SolverConfig(dx=0.01), walls=[Wall("rigid", 0.0, "low")])
    with pytest.raises(ConfigError) as e:
        wall_energy.measure(sim, 1e-3)
    assert e.value.parameter == "walls"
