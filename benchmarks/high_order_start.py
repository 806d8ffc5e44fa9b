"""Leapfrog's start at order 4: the plain opening half-kick against the scheme's own start (start_correction).

    python -m benchmarks.high_order_start --out docs/data

The opening half-kick u^{1/2} = u^0 + dt/2 a^0 leaves out the (dt^2/8) a(D(u^0)) term of u(dt/2): a moving
initial state then starts a wave the other way of about X^2/4 of its amplitude, X = sin(ω̃ dt/2)
(solver/stepper.Stepper.start; order 4's default, ``start_correction``, adds the terms of
sqrt(1 + (dt^2/4) a∘D) u^0 to X^4). Three studies, cubic, h = 1.3 dx, gradient correction, linear rates,
float64 on the CPU, order 4 at 0.98 of its own limit (with and without the time correction), each from both
starts:

* 1D harmonic wave (benchmarks/high_order.py's): one wavelength λ = 1 m in a periodic 1 m box,
  u^0 = p^0 / (ρ0 c0), after 10 and after 10.25 periods (a whole number of periods hides the wave the start
  sends the wrong way: it is back in phase then); rms error of p over the amplitude against sin(k (x - c0 t)),
  at 8 .. 64 points per wavelength;
* a start at rest (the 1D periodic Gaussian pulse of tests/test_high_order.py: 10 m box, σ = 0.5 m,
  t = 0.0075 s): the solver's start (the same bits with either setting: u^0 = 0) against the Taylor series'
  next term in δρ^0 alone handed in as u^0 = (dt^3/48) u⃛(0), u⃛ = -(c0^4/ρ0) ∂x ∂xx δρ (spectral
  derivatives of the periodic lattice's δρ^0), which the scheme's own start does not have;
* the 2D periodic pulse (scenarios.periodic_pulse, dx = 0.125 m, at rest): both settings, to show the result
  is the same bits.

Writes high_order_start.json (rows, command, commit, device) to ``--out``.
"""

from __future__ import annotations

import sys
import time

import numpy as np

from benchmarks import harness

NAME = "high_order_start"
PPW = (8, 10, 12, 16, 20, 24, 32, 48, 64)
C0, RHO0 = 340.0, 1.0
_BASE = dict(h_ratio=1.3, kernel="cubic", correction="kgc", formulation="linear", order=4)
VARIANTS = {"order 4": dict(_BASE, time_correction=True), "order 4, no time correction": dict(_BASE, time_correction=False)}
STARTS = {"plain half-kick": False, "consistent (default)": True}


def _config(method: dict, dx: float, start: bool, dim: int = 1):
    from warp_acoustics.model.presets import solver_config

    return solver_config(dim=dim, dx=dx, start_correction=start, **method)


def harmonic(ppw: int, method: dict, start: bool, periods: float) -> dict:
    """rms error / amplitude of one wavelength after ``periods`` periods in a periodic 1 m box."""
    from warp_acoustics.model.config import Medium
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.solver.simulation import Simulation

    dx = 1.0 / ppw
    ps = box_lattice(Box((0.0,), (1.0,), (True,)), dx)
    k, x = 2.0 * np.pi, ps.x[:, 0]
    cfg = _config(method, dx, start)
    sim = Simulation(ps, Medium(C0, RHO0), cfg)
    p0 = np.sin(k * x)
    snap = sim.run(periods / C0, initial=(p0 / C0**2, (p0 / (RHO0 * C0))[:, None]))
    err = float(np.sqrt(np.mean((snap.p - np.sin(k * (x - C0 * snap.t))) ** 2)) / np.sqrt(0.5))
    return dict(ppw=ppw, cfl=float(cfg.cfl), rms_error_rel=err, n_steps=int(sim.n_steps))


def pulse_at_rest(dx: float, method: dict, taylor: bool, start: bool = True) -> dict:
    """The 1D periodic pulse released at rest (module doc); ``taylor``: u^0 = (dt^3/48) u⃛(0) handed in."""
    from warp_acoustics.model.config import Medium
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.physics import analytic
    from warp_acoustics.solver.simulation import Simulation

    length, sigma, t_end = 10.0, 0.5, 0.0075
    ps = box_lattice(Box((0.0,), (length,), (True,)), dx)
    p0, _ = analytic.periodic_gaussian((ps.n,), (0.0,), dx, (length / 2,), sigma, 1.0, C0, RHO0, 0.0)
    drho0 = p0.ravel() / C0**2
    sim = Simulation(ps, Medium(C0, RHO0), _config(method, dx, start))
    dt = sim.time_step(t_end)[0]
    u0 = np.zeros((ps.n, 1))
    if taylor:  # u⃛ = -(c0^4/ρ0) ∂x ∂xx δρ, spectrally on the periodic lattice (x in increasing order)
        assert np.all(np.diff(ps.x[:, 0]) > 0)
        k = 2.0 * np.pi * np.fft.fftfreq(ps.n, d=dx)
        third = np.real(np.fft.ifft((1j * k) ** 3 * np.fft.fft(drho0)))
        u0[:, 0] = dt**3 / 48.0 * (-(C0**4) / RHO0) * third
    snap = sim.run(t_end, initial=(drho0, u0))
    pe, _ = analytic.periodic_gaussian((ps.n,), (0.0,), dx, (length / 2,), sigma, 1.0, C0, RHO0, snap.t)
    return dict(dx=dx, cfl=float(sim.config.cfl), taylor_term=bool(taylor), start_correction=bool(start),
                rms_error_rel=float(np.sqrt(np.mean((snap.p - pe.ravel()) ** 2))), p=snap.p)


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/high_order_start")
    args = ap.parse_args(argv)
    harness.quiet_warp()
    out = harness.output_dir(args.out)
    t0 = time.perf_counter()
    data = {"harmonic_1d": [], "pulse_at_rest_1d": [], "pulse_2d": []}
    for variant, method in VARIANTS.items():
        for periods in (10.0, 10.25):
            for start_name, start in STARTS.items():
                rows = [harmonic(p, method, start, periods) for p in PPW]
                errs = [r["rms_error_rel"] for r in rows]
                data["harmonic_1d"].append(dict(variant=variant, periods=periods, start=start_name, ppw=list(PPW),
                                                cfl=rows[0]["cfl"], rms_error_rel=errs,
                                                n_steps=[r["n_steps"] for r in rows]))
                print(f"1D harmonic, {variant}, CFL {rows[0]['cfl']:g}, {periods:g} periods, {start_name}: "
                      + ", ".join(f"{p} {e:.2e}" for p, e in zip(PPW, errs)), flush=True)
    for variant, method in VARIANTS.items():
        for dx in (0.05, 0.025):
            on, off = pulse_at_rest(dx, method, False), pulse_at_rest(dx, method, False, start=False)
            same = bool(np.array_equal(on.pop("p"), off.pop("p")))
            tay = pulse_at_rest(dx, method, True)
            tay.pop("p")
            data["pulse_at_rest_1d"].append(dict(variant=variant, dx=dx, cfl=on["cfl"],
                                                 rms_error_rel=on["rms_error_rel"], same_bits_either_setting=same,
                                                 rms_error_rel_with_taylor_term=tay["rms_error_rel"]))
            print(f"1D pulse at rest, {variant}, CFL {on['cfl']:g}, dx {dx:g}: {on['rms_error_rel']:.3e} (same bits "
                  f"with either setting: {same}); with (dt^3/48) u'''(0) handed in: {tay['rms_error_rel']:.3e}",
                  flush=True)
    from scenarios import periodic_pulse

    res = {s: periodic_pulse.run(dim=2, dx=0.125, order=4, start_correction=s, progress=False) for s in (True, False)}
    same = bool(np.array_equal(res[True].p, res[False].p))
    row = dict(dx=0.125, rms_error_rel={str(s): r.metrics["rms_error_rel"] for s, r in res.items()}, same_bits=same)
    data["pulse_2d"].append(row)
    print(f"2D periodic pulse, order 4, dx 0.125: rms {row['rms_error_rel']}, same bits: {same}", flush=True)
    head = harness.header(NAME, argv, precision="float64")
    harness.write_json(out / "high_order_start.json", dict(data, wall_time_s=time.perf_counter() - t0), head)
    print(f"wrote {out / 'high_order_start.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
