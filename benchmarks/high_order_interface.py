"""Order 2 against order 4 across an interface: R and T errors at 20 points per wavelength against Z2/Z1.

Runs scenarios.interface (1D tone burst from air into medium 2, Z2/Z1 by ρ2 with c2 = c1, the scene's
method: cubic, h = 1.2 dx, linear rates; order 2 with the gradient correction at the scene's CFL 1,
order 4 at its default CFL, 0.98 of its own leapfrog limit) for each variant:

* ``order 2``; ``order 4`` (the fitted weights and the image correction of
  physics/high_order_interface.py); ``order 4, no image correction`` (the riemann form with the fitted
  weights alone: what the correction adds); ``order 4, CFL 0.4`` (the same scheme with a smaller step:
  the free fits' floor from leapfrog's start and dispersion, which the interface does not set).

A last part measures where the free fits' floor at order 4 comes from, on one medium: the same tone burst
(λ = 1 m, σ = 1 λ, 20 points per wavelength) 10 m across a periodic 30 m box, the amplitude of the
least-squares fit of the exact transported burst, the rms error over the burst and the largest left-going
wave, from the plain opening half-kick (u^{1/2} = u^0 + dt/2 a^0, ``start_correction`` off), from it handed
u^0 + (dt^2/8) c^2 ∂xx u^0 in place of u^0 (the continuous form of its missing O(dt^2) term of u(dt/2)), and
from the default start (solver/stepper.Stepper.start), at order 4's default CFL and at CFL 0.4.

And the stability: random δρ and u on a periodic 8 m line (dx = 0.05 m) with medium 2 (Z2/Z1 = 10) on 2 m to
6 m, the guard's energy over the start's after 1000 and 10 000 steps, at order 4's default CFL and at CFL 1,
and in one medium.

Each row has the free least-squares fit (R, T; the packet's delay and the carrier's phase free), the fit
against the scheme's own incident wave ("vs scheme": the same run with medium 1 everywhere), the largest
error within 3 h of the interface at the crossing against that wave, and the wall seconds of the row (its
four runs). Writes ``high_order_interface.json`` (rows, command, commit, device) to ``--out`` and the chart
``high_order_interface.png`` to ``--figure``.

    python -m benchmarks.high_order_interface --out docs/data --figure docs/figures/high_order_interface.png
"""

from __future__ import annotations

import sys
import time

from benchmarks import harness
from scenarios import interface as scene_mod
from warp_acoustics.errors import SimulationDiverged
from warp_acoustics.solver import high_order_interface as image_correction

NAME = "high_order_interface"
KEYS = ("reflection_coefficient", "transmission_coefficient", "R_exact", "T_exact", "R_error", "T_error",
        "R_error_vs_scheme", "T_error_vs_scheme", "max_error_near_interface_rel",
        "max_error_near_interface_vs_scheme_rel", "cfl_effective", "n_particles", "n_steps")
VARIANTS = {"order 2": dict(order=2), "order 4": dict(order=4),
            "order 4, no image correction": dict(order=4, image=False), "order 4, CFL 0.4": dict(order=4, cfl=0.4)}


def one(variant, rho2, ppw):
    kw = dict(VARIANTS[variant])
    image = kw.pop("image", True)
    row = dict(variant=variant, rho2=rho2, ppw=ppw, impedance_ratio=rho2 / scene_mod.DEFAULTS["rho1"])
    image_correction.ENABLED = image
    t0 = time.perf_counter()
    try:
        m = scene_mod.run(rho2=rho2, ppw=ppw, **kw).metrics
        row.update(status="ok", **{k: m.get(k) for k in KEYS})
    except SimulationDiverged as e:
        row.update(status="diverged", failure=str(e))
    finally:
        image_correction.ENABLED = True
    row["seconds"] = time.perf_counter() - t0
    return row


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/high_order_interface")
    ap.add_argument("--figure", default=None, help="chart path (default: OUT/high_order_interface.png)")
    ap.add_argument("--ppw", type=float, default=20.0)
    ap.add_argument("--ratios", type=float, nargs="+", default=[0.1, 0.316, 0.5, 2.0, 3.16, 10.0])
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    args = ap.parse_args(argv)
    harness.quiet_warp()
    out = harness.output_dir(args.out)
    rho1 = scene_mod.DEFAULTS["rho1"]
    rows = []
    t0 = time.perf_counter()
    for variant in args.variants:
        for z in args.ratios:
            r = one(variant, rho1 * z, args.ppw)
            rows.append(r)
            if r["status"] != "ok":
                print(f"{variant:>30} Z2/Z1 {z:7.3g}  diverged", flush=True)
                continue
            print(f"{variant:>30} Z2/Z1 {z:7.3g}  |dR| {r['R_error']:9.2e} |dT| {r['T_error']:9.2e}  vs scheme "
                  f"{r['R_error_vs_scheme']:9.2e} {r['T_error_vs_scheme']:9.2e}  near (vs scheme) "
                  f"{r['max_error_near_interface_vs_scheme_rel']:9.2e}  {r['seconds']:5.1f} s", flush=True)
    start = [start_error(cfl, name) for cfl in (None, 0.4) for name in STARTS]
    for r in start:
        print(f"one medium, periodic burst, CFL {r['cfl']:.3f}, start {r['start']:>29}: amplitude "
              f"{r['amplitude']:.6f}, rms error {r['rms_error_rel']:.2e}, left-going {r['left_going_max_rel']:.2e}",
              flush=True)
    noise = [noise_energy(rho2, cfl, steps) for rho2, cfl in ((12.0, None), (12.0, 1.0), (rho1, None))
             for steps in (1000, 10000)]
    for r in noise:
        print(f"noise, rho2 {r['rho2']:g}, CFL {r['cfl']:.3f}, {r['steps']:6d} steps: energy / start "
              f"{r['energy_ratio']:.3g}", flush=True)
    head = harness.header(NAME, argv)
    meta = dict(method=dict(scene_mod.METHOD_DEFAULTS), ppw=args.ppw, wall_time_s=time.perf_counter() - t0)
    harness.write_json(out / "high_order_interface.json", dict(meta, rows=rows, start=start, noise=noise), head)
    chart(rows, dict(meta, commit=head["commit"]), args.figure or str(out / "high_order_interface.png"))
    return 0


#: the starts start_error compares: (start_correction, u^0 + (dt^2/8) c^2 ∂xx u^0 handed in)
STARTS = {"plain half-kick": (False, False), "plain, u0 + dt^2/8 c^2 u0_xx": (False, True),
          "consistent (default)": (True, False)}


def start_error(cfl=None, start="consistent (default)") -> dict:
    """Order 4, one medium: the tone burst of the scene 10 m across a periodic 30 m box (module docstring);
    ``cfl`` None: 0.98 of the limit; ``start``: a key of STARTS (the solver's opening half-kick with or without
    its (dt^2/8) a(D(u^0)) term, or the plain one from u^0 + (dt^2/8) c^2 ∂xx u^0)."""
    import numpy as np

    from warp_acoustics.model.config import Medium
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.model.presets import solver_config
    from warp_acoustics.solver.simulation import Simulation

    c0, rho0, dx, length = scene_mod.DEFAULTS["c1"], scene_mod.DEFAULTS["rho1"], 1.0 / 20, 30.0
    ps = box_lattice(Box((0.0,), (length,), (True,)), dx)
    x = ps.x[:, 0]
    k = 2.0 * np.pi

    def burst(s):
        return np.exp(-0.5 * (s - 10.0) ** 2) * np.sin(k * s)

    def burst_xx(s):
        e = np.exp(-0.5 * (s - 10.0) ** 2)
        a, b = -(s - 10.0), (s - 10.0) ** 2 - 1.0  # e' = a e, e'' = b e
        return e * (b * np.sin(k * s) + 2.0 * a * k * np.cos(k * s) - k * k * np.sin(k * s))

    correct, fixed = STARTS[start]
    cfg = solver_config(dx=dx, h_ratio=scene_mod.METHOD_DEFAULTS["h_ratio"], order=4, formulation="linear",
                        cfl=cfl, start_correction=correct)
    sim = Simulation(ps, Medium(c0, rho0), cfg)
    t_end = 10.0 / c0
    dt = sim.time_step(t_end)[0]
    p0 = burst(x)
    u0 = (p0 + (fixed * dt**2 / 8.0) * c0**2 * burst_xx(x)) / (rho0 * c0)
    snap = sim.run(t_end, initial=(p0 / c0**2, u0[:, None]))
    ex = burst(x - c0 * snap.t)
    left = x < 10.0 - 3.0  # where the left-going wave of a start that is not the scheme's own travels
    return dict(cfl=float(sim.config.cfl), start=start,
                left_going_max_rel=float(np.abs(snap.p[left]).max()),
                amplitude=float(np.dot(snap.p, ex) / np.dot(ex, ex)),
                rms_error_rel=float(np.sqrt(np.mean((snap.p - ex) ** 2) / np.mean(ex**2))))


def noise_energy(rho2, cfl, steps) -> dict:
    """The guard's energy over the start's after ``steps`` from random δρ and u (module docstring)."""
    import numpy as np

    from warp_acoustics.model.config import Medium
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.model.presets import solver_config
    from warp_acoustics.solver.simulation import Simulation

    c0, rho1, dx = scene_mod.DEFAULTS["c1"], scene_mod.DEFAULTS["rho1"], 0.05
    ps = box_lattice(Box((0.0,), (8.0,), (True,)), dx)
    cfg = solver_config(dx=dx, h_ratio=scene_mod.METHOD_DEFAULTS["h_ratio"], order=4, formulation="linear", cfl=cfl,
                        energy_growth_limit=1e12)
    regions = [] if rho2 == rho1 else [(Medium(c0, rho2), lambda q: (q[:, 0] > 2.01) & (q[:, 0] < 6.01))]
    rng = np.random.default_rng(3)
    p0 = rng.standard_normal(ps.n)
    u0 = rng.standard_normal((ps.n, 1)) / (rho1 * c0)
    sim = Simulation(ps, Medium(c0, rho1), cfg, regions=regions)
    sim.run(steps * cfg.cfl * sim.h / c0, initial=(p0 / c0**2, u0))
    e, bad = sim.energy(sim.dt)
    return dict(rho2=rho2, cfl=float(cfg.cfl), steps=int(sim.n_steps), energy_ratio=float(e / sim.initial_energy),
                non_finite=int(bad))


def chart(rows, meta, path):
    plt = harness.pyplot()
    colours = dict(zip(VARIANTS, ["tab:blue", "tab:red", "tab:grey", "tab:orange"]))
    fig, ax = plt.subplots(1, 3, figsize=(16, 5))
    floor = 1e-16
    for variant in dict.fromkeys(r["variant"] for r in rows):
        c = colours.get(variant, "k")
        ok = [r for r in rows if r["variant"] == variant and r["status"] == "ok"]
        z = [r["impedance_ratio"] for r in ok]
        for k, key in enumerate(("R", "T")):
            ax[k].loglog(z, [max(r[f"{key}_error"], floor) for r in ok], "o-", color=c, label=f"{variant}: free fit")
            ax[k].loglog(z, [max(r[f"{key}_error_vs_scheme"], floor) for r in ok], "s--", ms=4, color=c, mfc="none",
                         label=f"{variant}: vs scheme")
        ax[2].loglog(z, [max(r["max_error_near_interface_vs_scheme_rel"], floor) for r in ok], "o-", color=c,
                     label=variant)
        bad = [r["impedance_ratio"] for r in rows if r["variant"] == variant and r["status"] != "ok"]
        for k in range(3):
            if bad:
                ax[k].loglog(bad, [1.0] * len(bad), "x", color=c, ms=9, mew=2)
    for k, key in enumerate(("R", "T")):
        ax[k].axhline(1e-3, color="k", lw=0.8, ls=":")
        ax[k].set_xlabel("Z2 / Z1 (by rho2; c2 = c1)")
        ax[k].set_ylabel(f"|{key} - {key}_exact|")
        ax[k].set_title(f"({'ab'[k]}) {key} error, {meta['ppw']:g} points per wavelength")
        ax[k].legend(fontsize=7)
    ax[2].set_xlabel("Z2 / Z1")
    ax[2].set_ylabel("max |p - p_scheme| / amplitude")
    ax[2].set_title("(c) within 3 h of the interface at the crossing, vs scheme")
    ax[2].legend(fontsize=7)
    m = meta["method"]
    fig.suptitle(f"Order 2 against order 4 at an interface: cubic, h = {m['h_ratio']:g} dx, tone burst, "
                 f"commit {meta['commit']} (x: diverged)")
    fig.tight_layout()
    harness.save_figure(fig, path, dpi=110)


if __name__ == "__main__":
    sys.exit(harness.main(main))
