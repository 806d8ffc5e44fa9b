"""The energy balance of a run with moving walls: the walls' work against the energy gained and absorbed.

Linear acoustics in a fluid region Ω(t) closed by a rigid wall moving at V(t) (u·n = V on it, n the wall's
normal into the fluid) and ending in a damping layer of rate σ(x): with the energy density
e = ρ0 |u|²/2 + p²/(2 ρ0 c0²) and ∂e/∂t = -∇·(p u) - 2 σ e, Reynolds' transport theorem over the moving Ω
gives

    dE/dt = ∫_wall (p_w - e_w) V dA - ∫ 2 σ e dV,     so     W(t) = E(t) - E(0) + D(t) + S(t),

W = ∫_0^t ∫_wall p_w V dA dt the work the wall does on the fluid, S = ∫_0^t ∫_wall e_w V dA dt the energy
of the fluid the wall sweeps (covers where it advances, V > 0; a negative S where it recedes and uncovers
fluid) and D = ∫_0^t ∫ σ (ρ0 |u|² + p²/(ρ0 c0²)) dV dt what the layer absorbs; J (per unit length in 2D,
per unit area in 1D, as the solver's energy). S is cubic in the amplitude where W is quadratic, but it is
of order M against W (a simple wave in front of a piston: e_w = ρ0 V², p_w V = ρ0 c0 V²): it belongs to the
balance of the linear equations with the boundary at its true place (physics/piston.py), and a harmonic
vibration's averages out over each period.

The discrete balance, step n -> n+1 of the leapfrog (δρ at t^n, u at t^{n+1/2}):

* E^n: the fluid's energy as far as the wall: the guard's, Σ_i V_i e_i over the fluid particles
  (Simulation.energy: the covered have zero volume; u synchronised to t^n), less e_w (dx/2 - ξ_f) A per line,
  the length by which the nearest fluid particle's cell (ξ_f its distance from the wall) overruns the wall or
  falls short of it (:func:`cell_offset`). The guard's E alone jumps by e_w dx A whenever the wall covers or
  uncovers a particle: a sawtooth of that height in its balance (``residual_particles``), which this removes;
* the wall's work: the drift from δρ^n to δρ^{n+1} runs on u^{n+1/2}, whose ghosts hold u_n = V^{n+1/2} on
  the wall; its pressure there, p_w (the ghosts' continuation of δρ at ζ = 0, solver/moving_walls.py,
  MovingWalls.wall_pressure), is known at t^n and t^{n+1}. So

      ΔW^n = dt A Σ_lines n·e_axis V^{n+1/2} (p_w^n + p_w^{n+1}) / 2      (A = dx^{d-1} per lattice line);

* the swept energy likewise: ΔS^n = dt A Σ_lines n·e_axis V^{n+1/2} (e_w^n + e_w^{n+1})/2 with
  e_w = ρ0 (V^{n+1/2})²/2 + p_w²/(2 ρ0 c0²) (the normal velocity on the wall; a tangential one, which a
  plane wall in a normal wave does not have, is left out);
* the layer's absorption, what its damping (e^{-σ dt} over each half step, model/boundaries.py) takes out:
  ΔD^n = dt Σ_{layer} σ_i V_i (p_i^n p_i^{n+1}/(ρ0 c0²) + ρ0 u_i^{n+1/2}·u_i^{n+3/2}), the drift's share of the
  pressure's energy and the next kick's of the velocity's (for a pure decay s' = e^{-σ dt} s the loss
  (1 - e^{-2σ dt}) s²/2 against σ dt s s' = σ dt e^{-σ dt} s²: equal to O((σ dt)³), where the trapezoid of the
  rates at the whole steps, with u synchronised without the damping, errs at O(σ dt));

and the residual r(t) = W - (E(t) - E(0)) - D - S, which the scheme closes to its order (second in dt, and the
spatial error of p_w and of the continuation), not to round-off: the wall's work is that of the continuous
boundary on the discrete field. :func:`measure` drives a Simulation step by step and records W, E, D and S
(a damping layer's loss only: a PML, which damps split parts of δρ, is refused).
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from warp_acoustics import validation
from warp_acoustics.errors import ConfigError


def layer_state(sim) -> tuple:
    """(p (R,) Pa at δρ's time level, u (R, d) m/s at the half step) of the layers' damped particles, or None."""
    b = getattr(sim, "boundary", None)
    if b is None or b.relax.size == 0:
        return None
    st = sim.state
    return sim.medium.c0**2 * st.current_drho.numpy()[b.relax], st.u.numpy()[b.relax]


def layer_loss(sim, old, new, dt: float) -> float:
    """ΔD over the step from the layer state ``old`` to ``new`` (:func:`layer_state`), J (module doc)."""
    if old is None:
        return 0.0
    b, m = sim.boundary, sim.medium
    vol = sim.particles.volume[b.relax]
    dots = np.sum(old[1] * new[1], axis=1)
    return float(dt * np.sum(b.sigma * vol * (old[0] * new[0] / (m.rho0 * m.c0**2) + m.rho0 * dots)))


def wall_power(sim, walls, t_half: float, p_old: list, p_new: list) -> tuple:
    """(P, Q), W: Σ over the walls and their lines of n·e_axis V(t_half) (p_w^n + p_w^{n+1})/2 A, the wall's
    power, and of n·e_axis V (e_w^n + e_w^{n+1})/2 A, the energy it sweeps per second (module doc)."""
    area = sim.particles.dx ** (sim.dim - 1)
    rho0, c0 = sim.medium.rho0, sim.medium.c0
    power = swept = 0.0
    for w, a, b in zip(walls.walls, p_old, p_new):
        v = float(w.velocity_at(np.array([t_half]))[0])
        ea, eb = (0.5 * rho0 * v * v + q * q / (2.0 * rho0 * c0 * c0) for q in (a, b))
        power += w.into_fluid * v * area * float(np.sum(0.5 * (a + b)))
        swept += w.into_fluid * v * area * float(np.sum(0.5 * (ea + eb)))
    return power, swept


def cell_offset(sim, walls, t: float, pw: list) -> float:
    """Σ over the walls and lines of e_w (dx/2 - ξ_f) A, J: the energy of the length by which the fluid particles'
    cells (their volumes dx^d, from ξ_f - dx/2 on, ξ_f the nearest fluid particle's distance from the wall) overrun
    the fluid (from ξ = 0 on) at time ``t``; E minus it is the energy of the fluid as far as the wall."""
    dx, area = sim.particles.dx, sim.particles.dx ** (sim.dim - 1)
    rho0, c0 = sim.medium.rho0, sim.medium.c0
    total = 0.0
    for w, p in zip(walls.walls, pw):
        X = float(w.position_at(np.array([t]))[0])
        v = float(w.velocity_at(np.array([t]))[0])
        xi = w.into_fluid * (sim.particles.x[:, w.axis] - X)
        xi_f = float(xi[xi > 0.0].min())
        e_w = 0.5 * rho0 * v * v + p * p / (2.0 * rho0 * c0 * c0)
        total += area * (0.5 * dx - xi_f) * float(np.sum(e_w))
    return total


def measure(sim, t_end: float, initial: Optional[tuple] = None, every: int = 1) -> dict:
    """Run ``sim`` (a Simulation with moving walls, not yet run) to ``t_end`` s step by step and record the
    balance every ``every`` steps.

    Returns a dict of (R,) float64 arrays: ``t`` s, ``work`` W, ``energy`` E - E(0) (the fluid's as far as the
    wall), ``energy_particles`` the same of the guard's E, ``absorbed`` D, ``swept`` S, ``residual`` W - ΔE - D - S
    and ``residual_particles`` with the guard's E, J; ``abs_work`` Σ |ΔW| (J), and the numbers ``dt``, ``n_steps``, ``e0``.
    ``initial``: as for Simulation.run (None: rest).
    """
    walls = sim.stepper.walls_moving if sim.stepper is not None else None
    if walls is None:
        raise ConfigError("walls", "the energy balance measures a moving wall's work: the run has none")
    b = getattr(sim, "boundary", None)
    if b is not None and b.relax.size and sim.absorber == "pml":
        raise ConfigError("absorber", "the balance measures a damping layer's loss (σ on δρ and u); a PML damps "
                          "split parts of δρ: use absorber 'damping'")
    every = validation.integer("every", every, 1)
    dt, n_steps, _, _ = sim.schedule(validation.positive("t_end", t_end))
    sim.start(dt, initial)

    def level():
        return sim.energy(dt)[0], layer_state(sim), walls.wall_pressure()

    e0, layer, pw = level()
    c0_ = cell_offset(sim, walls, 0.0, pw)
    rows = {k: [0.0] for k in ("t", "work", "energy", "absorbed", "swept", "abs_work", "cell")}
    work = absorbed = swept = abs_work = 0.0
    for n in range(n_steps):
        sim.step(dt)
        e, layer_new, pw_new = level()
        power, sweep = wall_power(sim, walls, (n + 0.5) * dt, pw, pw_new)
        dw = dt * power
        work += dw
        swept += dt * sweep
        abs_work += abs(dw)
        absorbed += layer_loss(sim, layer, layer_new, dt)
        layer, pw = layer_new, pw_new
        cell = cell_offset(sim, walls, (n + 1) * dt, pw) - c0_
        if (n + 1) % every == 0 or n + 1 == n_steps:
            for k, v in (("t", (n + 1) * dt), ("work", work), ("energy", e - e0),
                         ("absorbed", absorbed), ("swept", swept), ("abs_work", abs_work),
                         ("cell", cell)):
                rows[k].append(v)
    out = {k: np.asarray(v, dtype=np.float64) for k, v in rows.items()}
    out["energy_particles"] = out["energy"]
    out["energy"] = out["energy_particles"] - out.pop("cell")
    out["residual"] = out["work"] - out["energy"] - out["absorbed"] - out["swept"]
    out["residual_particles"] = out["work"] - out["energy_particles"] - out["absorbed"] - out["swept"]
    out.update(dt=float(dt), n_steps=int(n_steps), e0=float(e0))
    return out


def summary(series: dict) -> dict:
    """The balance at the run's end, for metrics.json: ``work_j``, ``energy_gain_j``, ``absorbed_j``, ``swept_j``,
    ``residual_j`` and ``residual_rel`` = |residual| / scale at t_end, scale = Σ|ΔW| (the work the wall did, either
    way); ``max_residual_rel``: the largest |residual(t)| over the run over the same scale."""
    w, e, d, s = (float(series[k][-1]) for k in ("work", "energy", "absorbed", "swept"))
    scale = max(float(series["abs_work"][-1]), 1e-300)
    return dict(work_j=w, energy_gain_j=e, absorbed_j=d, swept_j=s, residual_j=float(series["residual"][-1]),
                residual_rel=abs(float(series["residual"][-1])) / scale,
                max_residual_rel=float(np.max(np.abs(series["residual"]))) / scale,
                energy_gain_particles_j=float(series["energy_particles"][-1]),
                max_residual_particles_rel=float(np.max(np.abs(series["residual_particles"]))) / scale,
                abs_work_j=float(series["abs_work"][-1]), n_steps=int(series["n_steps"]),
                initial_energy_j=float(series["e0"]))
