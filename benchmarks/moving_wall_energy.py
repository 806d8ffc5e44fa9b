"""A piston vibrating for many steps: bounded, and its energy balance closed (1D; issue 23's stability goal).

The scene: scenarios/piston.py's tone (``--motion harmonic``: V0 e(t) sin(2π f t), Mach ``--mach``, a swing of
``--displacement`` spacings, f = V0 / (π D dx)) in a short tube, the damping layer ``--tube`` shortest
wavelengths beyond the piston's rest position, run ``--steps`` steps. The balance (analysis/wall_energy.py):
the piston's work W = ∫ p_w V dt against the energy gained E(t) - E(0), what the layer absorbed D and the energy
of the fluid the piston swept S; the residual W - ΔE - D - S over time, relative to Σ|ΔW|. Bounded: E(t) stays
below the bound ``bounded_by`` = E(0) + Σ|ΔW| (what the guard allows for) and the last periods' mean energy is
that of periods 5 to 9 (after the start and the first transits) within ``energy_drift_rel``.

Prints the summary; ``--out DIR`` writes moving_wall_energy.json (the summary, the scene, the series thinned to
``--rows`` rows) and moving_wall_energy.png (E - E(0), W, D, S and the residual against t).

    python -m benchmarks.moving_wall_energy --steps 10000 --out docs/data/moving_walls
"""

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from benchmarks import harness
from scenarios import piston
from warp_acoustics.analysis import wall_energy
from warp_acoustics.model import domain
from warp_acoustics.model.config import SolverConfig


def run(steps: int = 10000, displacement: float = 4.0, mach: float = 0.1, tube: float = 2.0, dx: float = 0.01,
        every: int = 10) -> dict:
    """(series, summary, scene params) of the vibrating piston run ``steps`` steps (module doc)."""
    config = SolverConfig(dx=dx, progress=False, **{k: v for k, v in piston.METHOD_DEFAULTS.items() if k != "dx"})
    dt = config.cfl * config.h_ratio * dx / piston.DEFAULTS["c0"]
    sc = piston.scene(config, displacement=displacement, mach=mach, motion="harmonic", tube=tube,
                      t_end=(steps - 0.5) * dt)
    sc = replace(sc, probes=())  # the balance, not a probe per particle
    sim = domain.build(sc, config)
    t0 = time.perf_counter()
    series = wall_energy.measure(sim, sc.t_end, every=every)
    summary = wall_energy.summary(series)
    e = series["energy"] + summary["initial_energy_j"]
    period = sc.params["time_scale_s"]
    t = series["t"]
    first = (t >= 5.0 * period) & (t < 9.0 * period)  # after the start (one period) and the first transits
    last = t >= t[-1] - 4.0 * period
    summary.update(seconds=time.perf_counter() - t0, n_particles=int(sim.particles.n), periods=float(t[-1] / period),
                   max_energy_j=float(e.max()), bounded_by=float(summary["initial_energy_j"] + summary["abs_work_j"]),
                   energy_drift_rel=float(abs(e[last].mean() - e[first].mean()) / e[first].mean()),
                   dt=series["dt"])
    return dict(series=series, summary=summary, params=sc.params)


def figure(out: dict, path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s, m, prm = out["series"], out["summary"], out["params"]
    t = s["t"] * 1e3
    fig, ax = plt.subplots(1, 2, figsize=(13, 4.8))
    ax[0].plot(t, s["work"], "k-", label="work W = ∫ p_w V dt")
    ax[0].plot(t, s["absorbed"], "C0-", label="absorbed by the layer D")
    ax[0].plot(t, s["energy"], "C1-", label="energy gained E − E(0)")
    ax[0].plot(t, s["swept"], "C2-", label="swept S")
    ax[0].set_xlabel("t (ms)")
    ax[0].set_ylabel("J per unit area")
    ax[0].set_title(f"(a) piston tone: D = {prm['displacement']:g} dx, M = {prm['mach']:g}, {m['n_steps']} steps",
                    fontsize=10)
    ax[0].legend(fontsize=8)
    scale = max(m["abs_work_j"], 1e-300)
    ax[1].plot(t, s["residual"] / scale, "C3-", label="(W − ΔE − D − S) / Σ|ΔW|(t_end)")
    late = s["t"] >= 2.0 * prm["time_scale_s"]  # after the start, where Σ|ΔW|(t) is no longer near 0
    ax[1].plot(t[late], s["residual"][late] / s["abs_work"][late], "C4--", lw=0.8, label="… / Σ|ΔW|(t), t ≥ 2 periods")
    ax[1].axhline(0.0, color="grey", lw=0.5)
    ax[1].set_xlabel("t (ms)")
    ax[1].set_ylabel("residual, relative")
    ax[1].set_title(f"(b) the balance's residual: {m['residual_rel']:.2e} at t_end", fontsize=10)
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--displacement", type=float, default=4.0, help="the tone's swing, spacings")
    ap.add_argument("--mach", type=float, default=0.1)
    ap.add_argument("--tube", type=float, default=2.0, help="piston to layer, shortest wavelengths")
    ap.add_argument("--dx", type=float, default=0.01)
    ap.add_argument("--rows", type=int, default=1000, help="rows of the series written")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    out = run(a.steps, a.displacement, a.mach, a.tube, a.dx, every=max(1, a.steps // a.rows))
    m = out["summary"]
    print(f"{m['n_steps']} steps ({m['periods']:.1f} periods), N = {m['n_particles']}: W = {m['work_j']:.6g} J, "
          f"ΔE = {m['energy_gain_j']:.6g}, D = {m['absorbed_j']:.6g}, S = {m['swept_j']:.6g}, residual "
          f"{m['residual_rel']:.3e} (max over t {m['max_residual_rel']:.3e}); max E {m['max_energy_j']:.4g} <= "
          f"{m['bounded_by']:.4g}; energy drift {m['energy_drift_rel']:.2e}; {m['seconds']:.1f} s")
    if a.out:
        d = Path(a.out)
        series = {k: [float(f"{x:.7g}") for x in v] for k, v in out["series"].items() if isinstance(v, np.ndarray)}
        harness.write_json(d / "moving_wall_energy.json", dict(summary=m, params=out["params"], series=series),
                           harness.header("moving_wall_energy", argv))
        figure(out, d / "moving_wall_energy.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
