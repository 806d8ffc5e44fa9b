"""The modes of a rigid rectangular room (2D, or 3D with --lz): measured spectrum peaks against f = (c0/2) |(m/Lx, n/Ly[, l/Lz])|.

The room [0, Lx] x [0, Ly] (x [0, Lz]) is closed by four (six) rigid walls
(mirror particles, solver/boundary_kernels.py). At t = 0 a Gaussian pressure pulse of
width ``sigma`` sits off-centre at ``--centre`` (fractions of the room's
lengths; the default is on no nodal line of the ten lowest modes) and the air
is at rest. Probes at the particles nearest the room's corners — antinodes of
every rigid-room mode — record p(t) every step. Each probe's record, less its
mean, is windowed (4-term Blackman-Harris, sidelobes below -92 dB) and its
spectrum's peaks are located by maximising the windowed discrete-time Fourier
transform |Σ w(t_n) p(t_n) e^{-2πi f t_n}| around each peak of a zero-padded FFT
(golden-section search to 1e-9 Hz); the ten lowest modes are matched in order
with the ten lowest peaks, each mode taken from the probe where its peak is
strongest.

Exact answers: the frequencies f_exact of analytic.room_mode_frequencies; and
the field at t_end, the pulse with its images (the mirrored room is a periodic
box of 2 Lx x 2 Ly (x 2 Lz)), by analytic.periodic_gaussian. metrics.json
``modes``: {m, n, (l), f_exact_hz, f_measured_hz, rel_error, f_scheme_hz,
scheme_rel_error} for the ten lowest; ``f_scheme_hz`` is the frequency the
discrete scheme itself gives the mode — the lattice symbol of the SPH gradient
(stability.symbol_nd, divided by M1 with the correction; at order 4 physics/high_order.symbol
with its leapfrog term) through leapfrog,
ω = (2/dt) asin(c0 dt |g(k)| / (2 dx)) — exact for the mirrored room, where
every mode is a lattice eigenvector: measured against it, the walls and the
peak estimate are checked apart from the scheme's dispersion.

Spacing: the walls at 0 and L lie on a lattice plane (0) and on a plane or
half-way between two (L): 2 L / dx must be a whole number on every axis. The
default dx is the largest such spacing with at least 20 points per wavelength of
the highest of the ten modes (``--dx`` overrides it).

    python -m scenarios.room_modes --lx 1 --ly 0.7 --out results/room_modes
    python -m scenarios.room_modes --lx 1 --ly 0.7 --lz 0.55 --out results/room_modes_3d
"""

import math
import sys

import numpy as np

from warp_acoustics import validation

from warp_acoustics.physics import analytic

from warp_acoustics import cli
from warp_acoustics.scenes import field_scene
from warp_acoustics.model.boundaries import Wall
from warp_acoustics.errors import ConfigError
from warp_acoustics.scenes.field_scene import FieldScene, add_float
from warp_acoustics.model.geometry import Box
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.model.config import Medium
from warp_acoustics.analysis.mode_lines import blackman_harris, count_peaks, spectrum_peaks  # noqa: F401 (this module's names too)

NAME = "room_modes"
N_MODES = 10
DEFAULTS = dict(lx=1.0, ly=0.7, lz=None, centre=None, sigma=None, amplitude=1.0, c0=340.0, rho0=1.0,
                t_end=3.0, ppw=20.0)
#: the method: cubic spline, h = 1.3 dx, gradient correction, linear rates, CFL 0.98 of the limit in the
#: room's dimension (1.85 in 2D, 1.78 in 3D; docs/boundaries.md measures the alternatives)
METHOD_DEFAULTS = dict(h_ratio=1.3, correction="kgc", formulation="linear")
#: the help's words for the default dx (room_dx)
DX_HELP = "the largest with --ppw points per wavelength of the highest mode that divides 2 L"
CFL_OF_LIMIT = 0.98


def default_cfl(dim: int, kernel="cubic", h_ratio=1.3, correction="kgc") -> float:
    """CFL_OF_LIMIT of the lattice limit in ``dim`` dimensions, rounded down to 3 digits."""
    from warp_acoustics.physics.stability import max_stable_cfl

    return math.floor(1000 * CFL_OF_LIMIT * max_stable_cfl(get_kernel(kernel), h_ratio, dim, correction)) / 1000


def room_dx(lengths, c0: float, ppw: float = 20.0) -> float:
    """The largest dx with >= ``ppw`` points per wavelength of the highest of the ten modes and 2 L / dx whole."""
    f_max = analytic.room_mode_frequencies(lengths, N_MODES, c0=c0)[-1]["f_hz"]
    dx_max = c0 / f_max / ppw
    k = math.ceil(2.0 * lengths[0] / dx_max - 1e-9)
    for kk in range(k, k + 10000):
        dx = 2.0 * lengths[0] / kk
        if all(abs(2 * a / dx - round(2 * a / dx)) < 1e-6 for a in lengths):
            return dx
    raise ConfigError("lx", f"no spacing below {dx_max:.4g} m divides twice every length {tuple(lengths)}; "
                      f"give --dx")


def scene(dx: float, lx=1.0, ly=0.7, lz=None, centre=None, sigma=None, amplitude=1.0, c0=340.0, rho0=1.0,
          t_end=3.0, ppw=20.0, support=None) -> FieldScene:
    """The room scene at spacing ``dx`` (m); lengths m, centre in fractions of the lengths, t_end s.

    ``support``: the kernel support (m) of the method, to refuse a room smaller than it.
    """
    lengths = [lx, ly] + ([lz] if lz is not None else [])
    names = ["lx", "ly", "lz"]
    dim = len(lengths)
    for name, value in zip(names, lengths):
        validation.positive(name, value)
    for name, value in (("dx", dx), ("amplitude", amplitude), ("c0", c0), ("rho0", rho0), ("t-end", t_end),
                        ("ppw", ppw)):
        validation.positive(name, value)
    for name, value in zip(names, lengths):
        if support is not None and value <= support:
            raise ConfigError(name, f"the room ({value:g} m) is not longer than the kernel support "
                              f"({support:.4g} m); allowed: {name} > {support:.4g} m (or refine dx)")
        ratio = 2.0 * value / dx
        if abs(ratio - round(ratio)) > 1e-6:
            raise ConfigError("dx", f"{dx:g} m must divide 2 {name} = {2 * value:g} m into whole spacings (the wall "
                              f"at {name} lies on a lattice plane or half-way between two); e.g. dx = "
                              f"{2 * value / math.ceil(ratio):.6g} m")
    if centre is None:  # on no nodal line of the ten lowest modes
        centre = "0.1,0.15" if dim == 2 else "0.1,0.15,0.2"
    frac = field_scene.parse_point(centre, dim, "centre")
    if not all(0.0 <= f <= 1.0 for f in frac):
        raise ConfigError("centre", f"must be fractions of the room's lengths in [0, 1], got {centre!r}")
    centre_m = np.array([f * a for f, a in zip(frac, lengths)])
    sigma = 3.0 * dx if sigma is None else validation.positive("sigma", sigma)
    if sigma < analytic.min_sigma(dx):
        raise ConfigError("sigma", f"{sigma:g} m is narrower than the {analytic.min_sigma(dx):.4g} m a lattice of "
                          f"dx = {dx:g} m carries")
    modes = analytic.room_mode_frequencies(lengths, N_MODES, c0=c0)
    lam_min = c0 / modes[-1]["f_hz"]
    box = Box((0.0,) * dim, tuple(float(a) for a in lengths), (False,) * dim)
    walls = [Wall("rigid", 0.0, "low", a) for a in range(dim)] + [Wall("rigid", float(lengths[a]), "high", a)
                                                                    for a in range(dim)]
    corners = [tuple(float(lengths[a]) * ((c >> a) & 1) for a in range(dim)) for c in range(2**dim)]
    # the doubled periodic lattice of the image problem: n2 points per axis from -(n2 - 1 - n_last) dx
    n_last = [int(math.floor(a / dx + 1e-9)) for a in lengths]
    n2 = [int(round(2 * a / dx)) for a in lengths]
    lo2 = [-(m2 - 1 - nl) * dx for m2, nl in zip(n2, n_last)]

    def image_field(x, t):
        p = np.zeros(int(np.prod(n2)))
        u = np.zeros((p.size, dim))
        for signs in range(2**dim):  # the pulse and its mirror images (rigid: all of the same sign)
            c = [centre_m[a] * (-1 if (signs >> a) & 1 else 1) for a in range(dim)]
            pi, ui = analytic.periodic_gaussian(tuple(n2), lo2, dx, c, sigma, amplitude, c0, rho0, t)
            p, u = p + pi, u + ui
        idx = np.rint((x - np.asarray(lo2)) / dx).astype(np.int64)
        flat = idx[:, 0] + n2[0] * (idx[:, 1] + (n2[1] * idx[:, 2] if dim == 3 else 0))
        return p[flat], u[flat]

    def initial(x):
        return image_field(x, 0.0)

    def exact(x, t, sim):
        return image_field(x, t)

    params = dict(lx=lx, ly=ly, lz=lz, centre=list(map(float, centre_m)), sigma=sigma, amplitude=amplitude, c0=c0,
                  rho0=rho0, t_end=t_end, dx=dx, ppw_highest=lam_min / dx, ppw_target=ppw)
    return FieldScene(name=NAME, box=box, medium=Medium(c0, rho0), t_end=t_end, p_ref=amplitude, exact=exact,
                      initial=initial, params=params, figure=figure, walls=walls,
                      probes=corners, probe_interval=1)


def scheme_frequency(mode, lengths, config, c0, dt) -> float:
    """The mode's frequency in the discrete scheme on the (mirrored) lattice: the symbol through leapfrog, Hz."""
    from warp_acoustics.physics.stability import gradient_moment_nd, symbol_nd

    kernel = get_kernel(config.kernel)
    idx = [mode["m"], mode["n"]] + ([mode["l"]] if "l" in mode else [])
    theta = np.array([i * math.pi / a * config.dx for i, a in zip(idx, lengths)])
    if config.order != 2:  # the fitted weights' symbol (physics/high_order.py), its leapfrog term included
        from warp_acoustics.physics import high_order

        nu2 = high_order.leapfrog_term(c0, dt) / config.dx**2 if config.time_correction else 0.0
        g = float(np.linalg.norm(high_order.symbol(kernel, config.h_ratio, len(lengths), theta[None, :], nu2)[0]))
    else:
        g = float(np.linalg.norm(symbol_nd(kernel, config.h_ratio, len(lengths), theta[None, :])[0]))
        if config.correction == "kgc":
            g /= float(gradient_moment_nd(kernel, config.h_ratio, len(lengths))[0, 0])
    return 2.0 / dt * math.asin(min(1.0, c0 * dt * g / (2.0 * config.dx))) / (2 * math.pi)


def mode_metrics(result) -> list:
    """The ten lowest modes: exact, measured (spectrum peaks at the corner probes) and scheme frequencies."""
    prm, rec = result.scene.params, result.probes
    lengths = [prm["lx"], prm["ly"]] + ([prm["lz"]] if prm["lz"] is not None else [])
    modes = analytic.room_mode_frequencies(lengths, N_MODES, c0=prm["c0"])
    f_hi = 0.5 * (modes[-1]["f_hz"] + analytic.room_mode_frequencies(lengths, N_MODES + 1,
                                                                     c0=prm["c0"])[-1]["f_hz"])
    f_lo = 0.5 * modes[0]["f_hz"]  # below the lowest mode: only the constant one
    per_probe = [spectrum_peaks(rec.t, rec.p[:, k], f_hi, f_lo=f_lo) for k in range(rec.p.shape[1])]
    dt = result.metrics["dt"]
    out = []
    strong = [[pk for pk in peaks if pk[1] > 1e-3 * max((q[1] for q in peaks), default=0.0)] for peaks in per_probe]
    for j, mode in enumerate(modes):
        best = None
        for peaks in strong:  # the j-th peak, from the probe where it is strongest
            if len(peaks) > j and (best is None or peaks[j][1] > best[1]):
                best = peaks[j]
        f_meas = best[0] if best is not None else float("nan")
        f_s = scheme_frequency(mode, lengths, result.config, prm["c0"], dt)
        row = {k: mode[k] for k in ("m", "n", "l") if k in mode}
        row.update(f_exact_hz=mode["f_hz"], f_measured_hz=f_meas, rel_error=(f_meas - mode["f_hz"]) / mode["f_hz"],
                   f_scheme_hz=f_s, scheme_rel_error=(f_meas - f_s) / f_s)
        out.append(row)
    return out


def run_with_modes(sc: FieldScene, config):
    result = field_scene.run_field_scene(sc, config)
    modes = mode_metrics(result)
    result.metrics["modes"] = modes
    result.metrics["max_mode_rel_error"] = max(abs(m["rel_error"]) for m in modes)
    result.metrics["max_mode_scheme_rel_error"] = max(abs(m["scheme_rel_error"]) for m in modes)
    result.metrics["n_peaks_per_probe"] = [count_peaks(result.probes.t, result.probes.p[:, k],
                                                       1.05 * modes[-1]["f_exact_hz"], 1e-3, 0.5 * modes[0]["f_exact_hz"])
                                           for k in range(result.probes.p.shape[1])]
    return result


def _support(config) -> float:
    return get_kernel(config.kernel).radius(config.h_ratio * config.dx)


def run(preset: str = None, **kwargs):
    """Run from Python (scene parameters or SolverConfig fields as keywords); dx defaults as on the command line."""
    def method_defaults(scene_kw):
        kw = dict(DEFAULTS, **scene_kw)
        return dict(METHOD_DEFAULTS, dx=_default_dx(kw), cfl=default_cfl(2 if kw.get("lz") is None else 3))

    dim = 2 if kwargs.get("lz") is None else 3
    scene_kw, config = field_scene.run_config(NAME, DEFAULTS, kwargs, method_defaults, preset, dim)
    kw = dict(DEFAULTS, **scene_kw)
    return run_with_modes(scene(config.dx, **kw, support=_support(config)), config)


def _default_dx(kw) -> float:
    lengths = [kw["lx"], kw["ly"]] + ([kw["lz"]] if kw.get("lz") is not None else [])
    for name, value in zip(("lx", "ly", "lz"), lengths):
        validation.positive(name, value)
    return room_dx(lengths, validation.positive("c0", kw["c0"]), validation.positive("ppw", kw["ppw"]))


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    add_float(g, "--lx", DEFAULTS["lx"], "room length along x, m")
    add_float(g, "--ly", DEFAULTS["ly"], "room length along y, m")
    g.add_argument("--lz", type=float, default=None, help="room length along z, m: a 3D room (default: 2D)")
    g.add_argument("--centre", default=DEFAULTS["centre"],
                   help="pulse centre in fractions of the lengths, 'fx,fy[,fz]' (default 0.1,0.15[,0.2])")
    g.add_argument("--sigma", type=float, default=None, help="pulse width, m (default 3 dx)")
    add_float(g, "--amplitude", DEFAULTS["amplitude"], "pulse amplitude, Pa")
    add_float(g, "--c0", DEFAULTS["c0"], "sound speed, m/s")
    add_float(g, "--rho0", DEFAULTS["rho0"], "density, kg/m^3")
    add_float(g, "--t-end", DEFAULTS["t_end"], "record length, s")
    add_float(g, "--ppw", DEFAULTS["ppw"], "points per wavelength of the highest mode that sets the default dx")


def build(args, config) -> FieldScene:
    return scene(config.dx, args.lx, args.ly, args.lz, args.centre, args.sigma, args.amplitude, args.c0, args.rho0,
                 args.t_end, args.ppw, support=_support(config))


def method_defaults(args) -> dict:
    return dict(METHOD_DEFAULTS, dx=_default_dx(vars(args)), cfl=default_cfl(2 if args.lz is None else 3))


def figure(result, path) -> None:
    """(a) a corner probe's spectrum with the exact mode frequencies; (b) relative error per mode."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rec, modes = result.probes, result.metrics.get("modes", [])
    fig, ax = plt.subplots(1, 2, figsize=(13, 4.8))
    t, p = rec.t, rec.p[:, -1]
    w = blackman_harris(t.size)
    x = (p - np.dot(p, w) / w.sum()) * w
    pad = 8 * int(2 ** math.ceil(math.log2(t.size)))
    mag = np.abs(np.fft.rfft(x, pad))
    freqs = np.fft.rfftfreq(pad, t[1] - t[0])
    f_top = 1.15 * modes[-1]["f_exact_hz"] if modes else freqs[-1]
    sel = freqs < f_top
    ax[0].semilogy(freqs[sel], mag[sel] / mag[sel].max(), color="tab:blue", lw=1, label="probe at the far corner")
    for k, m in enumerate(modes):
        ax[0].axvline(m["f_exact_hz"], color="k", ls="--", lw=0.7, label="exact mode" if k == 0 else None)
    ax[0].set_ylim(1e-6, 2)
    ax[0].set_xlabel("f (Hz)")
    ax[0].set_ylabel("|windowed spectrum| (normalised)")
    ax[0].set_title("(a) spectrum of p(t) at a corner (Blackman-Harris window)")
    ax[0].legend(fontsize=8)
    if modes:
        labels = [",".join(str(m[k]) for k in ("m", "n", "l") if k in m) for m in modes]
        ax[1].plot(range(len(modes)), [100 * m["rel_error"] for m in modes], "o-", color="tab:red",
                   label="measured vs exact")
        ax[1].plot(range(len(modes)), [100 * (m["f_scheme_hz"] - m["f_exact_hz"]) / m["f_exact_hz"] for m in modes],
                   "x--", color="k", label="scheme (lattice symbol + leapfrog) vs exact")
        ax[1].axhspan(-0.05, 0.05, color="tab:green", alpha=0.2, label="goal: 0.05 %")
        ax[1].set_xticks(range(len(modes)))
        ax[1].set_xticklabels(labels, fontsize=8)
        ax[1].set_xlabel("mode (m, n[, l])")
        ax[1].set_ylabel("relative error (%)")
        ax[1].set_title(f"(b) max |error| {100 * result.metrics['max_mode_rel_error']:.3f} %; measured vs scheme "
                        f"{result.metrics['max_mode_scheme_rel_error']:.1e}")
        ax[1].legend(fontsize=8)
        ax[1].grid(alpha=0.3)
    prm = result.scene.params
    dims = " x ".join(f"{prm[k]:g}" for k in ("lx", "ly", "lz") if prm[k] is not None)
    fig.suptitle(f"Rigid room {dims} m, dx = {prm['dx']:.4g} m ({prm['ppw_highest']:.1f} points per wavelength of "
                 f"the highest mode), {result.config.kernel} h = {result.config.h_ratio:g} dx, "
                 f"{result.config.correction}, CFL {result.config.cfl:g}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def method_table() -> dict:
    """What the help says of the method's defaults, in 2D and 3D."""
    return {"2D": dict(METHOD_DEFAULTS, dx=DX_HELP, cfl=default_cfl(2)),
            "3D": dict(METHOD_DEFAULTS, dx=DX_HELP, cfl=default_cfl(3))}


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field", method_defaults=method_defaults,
                    runner=run_with_modes, method_table=method_table(), **kw)


if __name__ == "__main__":
    sys.exit(main())
