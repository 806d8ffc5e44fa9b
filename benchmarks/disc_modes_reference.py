"""Modes of a circular room with curved walls, on the NumPy reference: measured against f_mn = c0 z_mn / (2 π R).

A disc of radius R (default 1 m, c0 = 340 m/s) filled by model/filling.py (a square lattice clipped
to the disc, wall ghosts within one support), closed by a rigid or a release wall as interpolated
ghosts (``mirror``: Marrone et al. 2011, MLS at the mirror point; ``dummy``: Adami et al. 2012,
Shepard at the ghost), run by solver/reference.py (cubic spline, h = 1.3 dx, gradient correction,
linear rates, Antuono's density diffusion δ = 0.1 (``--diffusion``; without it the interpolated
ghosts let a grid-scale mode grow: ``--diffusion 0`` shows it), CFL 1.4 (``--cfl``)). At t = 0 a Gaussian pressure pulse (width 0.12 R) sits
off-centre at r0 = 0.68 R, 25 degrees (so that every m is excited; r0 is where the smallest
|J_m(z_mn r0)| of the ten lowest rigid and release modes is largest: no mode has a node there); the
air is at rest.

Measurement: three rings of 16 probes (r = 0.45, 0.65, 0.85 R, interpolated by first-order MLS)
record p(t) at every step. On each ring the azimuthal projections Σ_k p_k(t) cos(m θ_k) and
Σ_k p_k(t) sin(m θ_k) keep only the modes of angular order m (and 16 - m, far above the ten
lowest), so that modes of different m, even a fraction of a percent apart (rigid (4,1) and (1,2)),
are measured apart. Each projection's spectrum peaks come from scenarios/room_modes.spectrum_peaks
(Blackman-Harris window, windowed DTFT maximised); mode (m, n) is the peak nearest f_mn among the
peaks of channel m above 1 % of that channel's largest, taken from the ring and projection where it
is strongest. The ten lowest distinct frequencies (physics/modes.py) are measured; resolution is
given as points per wavelength of the tenth. Beside the exact f_mn, each mode has f_scheme: the
frequency the interior scheme itself gives a wave of |k| = z_mn / R (the lattice symbol
stability.symbol_nd, over M1 with the correction, through leapfrog, averaged over 16 directions),
so that ``scheme_rel_error`` = f_measured / f_scheme - 1 is the walls' (and the filling's) share,
apart from the interior dispersion.

Stability: the semi-discrete operator of each wall model (Scheme.rates applied to unit states, its
eigenvalues λ) on small rooms — a box whose walls lie on the lattice (the mirror model is then
the mirror wall), a disc, the box turned by 0.3 rad — gives the growth rate max Re λ in units of
c0 / h, with and without the diffusion, under ``growth`` in the JSON.

Writes DIR/disc_modes_reference.json (per run: each mode's m, n, f_exact_hz, f_measured_hz,
rel_error; worst_mode_error_rel; the observed order of the worst error between resolutions),
DIR/disc_modes_reference.png (worst error against points per wavelength) and
DIR/filling.png (the filling of the disc and of an L-shaped room: fluid particles, ghosts,
surface, some ghosts' mirror points).

    python -m benchmarks.disc_modes_reference --out results/disc_modes_reference
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

from benchmarks import harness
from scenarios.disc_room import measured_frequencies
from scenarios.room_modes import default_cfl
from warp_acoustics.model import filling, shapes
from warp_acoustics.physics import modes
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.solver import reference

NAME = "disc_modes_reference"
N_MODES = 10
RINGS = (0.45, 0.65, 0.85)
N_PROBES = 16
H_RATIO = 1.3


def run_disc(wall, model, ppw, radius=1.0, c0=340.0, t_end=1.0, cfl=1.4, diffusion=0.1, coupling="interpolated") -> dict:
    """One run: the disc at ``ppw`` points per wavelength of the tenth mode; returns the modes and their errors."""
    exact = modes.disc_mode_frequencies(radius, N_MODES, c0=c0, wall=wall)
    dx = c0 / exact[-1]["f_hz"] / ppw
    h = H_RATIO * dx
    kern = get_kernel("cubic")
    dom = shapes.disc((0.0, 0.0), radius)
    t0 = time.perf_counter()
    f = filling.fill(dom, dx, kern.radius(h))
    gw = filling.ghost_wall(f, wall, kern, h, model=model)
    t_fill = time.perf_counter() - t0
    theta = 2 * np.pi * np.arange(N_PROBES) / N_PROBES
    probes = np.concatenate([rr * radius * np.stack([np.cos(theta), np.sin(theta)], 1) for rr in RINGS])
    from scipy.sparse import csr_matrix

    ip, ix, iw = filling.interpolation_weights(probes, f.x, f.volume, kern, h, order=1)
    rec = csr_matrix((iw, ix, ip), shape=(probes.shape[0], f.x.shape[0]))
    centre, sigma = 0.68 * radius * np.array([math.cos(math.radians(25)), math.sin(math.radians(25))]), 0.12 * radius
    p0 = np.exp(-np.sum((f.x - centre) ** 2, axis=1) / (2 * sigma**2))
    cfl = default_cfl(2) if cfl is None else cfl
    if not np.all(np.isfinite(p0)):
        raise ValueError("p0")
    dt, n_steps = reference.time_step(t_end, h, c0, cfl)
    t1 = time.perf_counter()
    scheme = reference.Scheme(f.x, f.volume, 1.2, c0, kern, h, ghosts=gw, correction="kgc", formulation="linear",
                              diffusion=diffusion, diffusion_form="antuono", ghost_coupling=coupling)
    out = scheme.run(dt, n_steps, initial={"p": p0, "u": 0.0}, record=rec)
    t_run = time.perf_counter() - t1
    p = out["record"]
    t = dt * np.arange(n_steps + 1)
    growth = float(np.abs(p[-(n_steps // 10):]).max() / np.abs(p[: n_steps // 10]).max())
    rows = []
    for mode, fm in zip(exact, measured_frequencies(t, p, theta, exact)):
        fs = scheme_frequency(mode["z"] / radius, dx, dt, c0)
        rows.append(dict(m=mode["m"], n=mode["n"], multiplicity=mode["multiplicity"], f_exact_hz=mode["f_hz"],
                         f_measured_hz=fm, rel_error=fm / mode["f_hz"] - 1.0, f_scheme_hz=fs,
                         scheme_rel_error=fm / fs - 1.0))
    worst = max(abs(r["rel_error"]) for r in rows)
    worst_scheme = max(abs(r["scheme_rel_error"]) for r in rows)
    return dict(wall=wall, model=model, coupling=coupling, ppw=ppw, dx=dx, h=h, n_fluid=int(f.x.shape[0]), n_ghosts=int(gw.x.shape[0]),
                dt=dt, n_steps=n_steps, t_end=t_end, cfl=cfl, diffusion=diffusion, amplitude_growth=growth, modes=rows,
                worst_mode_error_rel=worst, worst_scheme_error_rel=worst_scheme, fill_time_s=t_fill, run_time_s=t_run)


def scheme_frequency(k, dx, dt, c0) -> float:
    """The interior scheme's frequency for |k| (1/m): ω = (2/dt) asin(c0 dt |g| / (2 dx)), |g| averaged over directions."""
    from warp_acoustics.physics.stability import gradient_moment_nd, symbol_nd

    kern = get_kernel("cubic")
    phi = (np.arange(16) + 0.5) * np.pi / 32                   # [0, π/4]: the lattice's symmetry
    theta = k * dx * np.stack([np.cos(phi), np.sin(phi)], 1)
    g = np.linalg.norm(symbol_nd(kern, H_RATIO, 2, theta), axis=1) / float(gradient_moment_nd(kern, H_RATIO, 2)[0, 0])
    return float(np.mean(2.0 / dt * np.arcsin(np.minimum(1.0, c0 * dt * g / (2 * dx))))) / (2 * np.pi)


def growth_rates(diffusion) -> list:
    """max Re λ h / c0 of the semi-discrete operator (module doc) per room, wall and model, δ = 0 and ``diffusion``."""
    kern = get_kernel("cubic")
    c, s = math.cos(0.3), math.sin(0.3)
    rooms = [("box on the lattice 1 x 0.8 m", shapes.box((0.0, 0.0), (1.0, 0.8)), 0.08),
             ("disc R = 0.5 m", shapes.disc((0.0, 0.0), 0.5), 0.06),
             ("box 1 x 0.8 m turned 0.3 rad", shapes.polygon([[0, 0], [c, s], [c - 0.8 * s, s + 0.8 * c],
                                                              [-0.8 * s, 0.8 * c]]), 0.08)]
    out = []
    for name, dom, dx in rooms:
        h = H_RATIO * dx
        f = filling.fill(dom, dx, kern.radius(h))
        n = f.x.shape[0]
        for wall in ("rigid", "release"):
            for model in filling.MODELS:
                gw = filling.ghost_wall(f, wall, kern, h, model=model)
                row = dict(room=name, dx=dx, n_fluid=n, wall=wall, model=model)
                for delta in (0.0, diffusion):
                    sc = reference.Scheme(f.x, f.volume, 1.2, 340.0, kern, h, ghosts=gw, correction="kgc",
                                          formulation="linear", diffusion=delta)
                    m = np.zeros((3 * n, 3 * n))
                    for k in range(3 * n):
                        v = np.zeros(3 * n)
                        v[k] = 1.0
                        dr, acc = sc.rates(v[:n], v[n:].reshape(n, 2))
                        m[:n, k], m[n:, k] = dr, acc.reshape(-1)
                    row[f"max_re_h_over_c0_delta_{delta:g}"] = float(np.linalg.eigvals(m).real.max() * h / 340.0)
                out.append(row)
                print(f"growth {name:30s} {wall:7s} {model:6s} max Re λ h/c0: "
                      + ", ".join(f"{k.split('_')[-1]}: {v:+.2e}" for k, v in row.items() if k.startswith("max_re")),
                      flush=True)
    return out


def orders(runs, key="worst_mode_error_rel") -> list:
    """Observed order of the worst error between consecutive resolutions: log(e1 / e2) / log(dx1 / dx2)."""
    out = []
    for a, b in zip(runs, runs[1:]):
        out.append(dict(ppw=[a["ppw"], b["ppw"]], order=math.log(a[key] / b[key]) / math.log(a["dx"] / b["dx"])))
    return out


def filling_figure(path, plt):
    """The filling of a disc and of an L-shaped room: fluid particles, ghosts, surface, some mirror points."""
    kern = get_kernel("cubic")
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.2))
    cases = [("disc R = 1 m, dx = 0.1 m", shapes.disc((0.0, 0.0), 1.0), 0.1),
             ("L-shaped room, dx = 0.1 m", shapes.polygon([[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]), 0.1)]
    for ax, (title, dom, dx) in zip(axes, cases):
        f = filling.fill(dom, dx, kern.radius(H_RATIO * dx))
        ax.scatter(f.x[:, 0], f.x[:, 1], s=6, color="tab:blue", label=f"fluid ({f.x.shape[0]})")
        face = ~f.at_corner
        ax.scatter(f.ghost_x[face, 0], f.ghost_x[face, 1], s=10, marker="x", color="tab:red",
                   label=f"wall ghosts ({f.ghost_x.shape[0]})")
        ax.scatter(f.ghost_x[~face, 0], f.ghost_x[~face, 1], s=16, marker="x", color="tab:purple",
                   label=f"corner ghosts ({np.count_nonzero(~face)})")
        if isinstance(dom, shapes.Disc):
            th = np.linspace(0, 2 * np.pi, 400)
            ax.plot(np.cos(th), np.sin(th), color="k", lw=1.2, label="surface")
        else:
            xy = np.asarray(dom.geometry.exterior.coords)
            ax.plot(xy[:, 0], xy[:, 1], color="k", lw=1.2, label="surface")
        sel = np.linspace(0, f.ghost_x.shape[0] - 1, 14).astype(int)
        sel = np.unique(np.concatenate([sel, np.nonzero(f.at_corner)[0][::3]]))
        for k in sel:
            ax.plot([f.ghost_x[k, 0], f.mirror[k, 0]], [f.ghost_x[k, 1], f.mirror[k, 1]], color="tab:green", lw=0.8)
        ax.scatter(f.mirror[sel, 0], f.mirror[sel, 1], s=22, facecolors="none", edgecolors="tab:green",
                   label="mirror points (some)")
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle("Filling: lattice clipped to the shape, ghosts within one kernel support (h = 1.3 dx) mirrored "
                 "across the local surface", fontsize=10)
    fig.tight_layout()
    harness.save_figure(fig, path)


def main(argv=None) -> int:
    ap = harness.parser(NAME, __doc__, out="results/disc_modes_reference")
    ap.add_argument("--ppw", type=float, nargs="+", default=[10.0, 20.0, 30.0, 40.0],
                    help="points per wavelength of the tenth mode (default %(default)s)")
    ap.add_argument("--walls", nargs="+", default=["rigid", "release"], choices=["rigid", "release"])
    ap.add_argument("--models", nargs="+", default=["mirror", "dummy"], choices=list(filling.MODELS))
    ap.add_argument("--dummy-ppw", type=float, nargs="+", default=[10.0, 20.0, 30.0],
                    help="resolutions for the dummy model (default %(default)s)")
    ap.add_argument("--t-end", type=float, default=1.0, help="record length, s (default %(default)s)")
    ap.add_argument("--cfl", type=float, default=1.4, help="c0 dt / h (default %(default)s)")
    ap.add_argument("--diffusion", type=float, default=0.1, help="Antuono's delta (default %(default)s)")
    ap.add_argument("--coupling", default="interpolated", choices=list(reference.GHOST_COUPLINGS),
                    help="how the ghosts enter eq. (4): solver/reference.py (default %(default)s)")
    ap.add_argument("--no-growth", action="store_true", help="skip the growth rates of the wall models")
    args = ap.parse_args(argv)
    plt = harness.pyplot()
    out = harness.output_dir(args.out)
    t0 = time.perf_counter()
    filling_figure(out / "filling.png", plt)
    growth = [] if args.no_growth else growth_rates(args.diffusion)
    series = []
    for wall in args.walls:
        for model in args.models:
            runs = []
            for ppw in (args.ppw if model == "mirror" else args.dummy_ppw):
                r = run_disc(wall, model, ppw, t_end=args.t_end, cfl=args.cfl, diffusion=args.diffusion,
                             coupling=args.coupling)
                runs.append(r)
                print(f"{wall:7s} {model:6s} {ppw:5.1f} ppw N {r['n_fluid']:6d}: worst {r['worst_mode_error_rel']:.3e} "
                      f"(vs scheme {r['worst_scheme_error_rel']:.3e}) growth {r['amplitude_growth']:.2f} "
                      f"({r['run_time_s']:.0f} s)\n  errors    " + " ".join(f"{x['rel_error']:+.1e}" for x in r["modes"])
                      + "\n  vs scheme " + " ".join(f"{x['scheme_rel_error']:+.1e}" for x in r["modes"]), flush=True)
            series.append(dict(wall=wall, model=model, runs=runs, orders=orders(runs),
                               orders_vs_scheme=orders(runs, "worst_scheme_error_rel")))
    data = dict(radius_m=1.0, c0=340.0, cfl=args.cfl, diffusion=args.diffusion, coupling=args.coupling,
                t_end=args.t_end, series=series,
                growth=growth, elapsed_s=time.perf_counter() - t0)
    harness.write_json(out / f"{NAME}.json", data, harness.header(NAME, argv, precision="float64"))
    fig, ax = plt.subplots(figsize=(7, 4.8))
    for s in series:
        line, = ax.loglog([r["ppw"] for r in s["runs"]], [r["worst_mode_error_rel"] for r in s["runs"]], marker="o",
                          ls="-" if s["model"] == "mirror" else "--", label=f"{s['wall']}, {s['model']}: vs exact")
        ax.loglog([r["ppw"] for r in s["runs"]], [r["worst_scheme_error_rel"] for r in s["runs"]], marker="x",
                  ls=":", color=line.get_color(), label=f"{s['wall']}, {s['model']}: vs the interior scheme")
    ppw = np.array([min(args.ppw), max(args.ppw)])
    ax.loglog(ppw, 1e-2 * (ppw[0] / ppw) ** 2, color="0.5", lw=0.8, ls=":", label="slope 2")
    ax.axhline(1e-3, color="0.4", ls="--", lw=0.8, label="goal 1e-3")
    ax.set_xlabel("points per wavelength of the tenth mode")
    ax.set_ylabel("largest |f_measured / f_exact - 1| of the ten lowest")
    ax.set_title("disc room R = 1 m, NumPy reference, interpolated ghost walls", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    harness.save_figure(fig, out / f"{NAME}.png")
    print(f"wrote {out} in {data['elapsed_s']:.0f} s")
    for s in series:
        print(s["wall"], s["model"], "orders", [round(o["order"], 2) for o in s["orders"]], "vs scheme",
              [round(o["order"], 2) for o in s["orders_vs_scheme"]])
    return 0


if __name__ == "__main__":
    sys.exit(harness.main(main))
