"""Sound crossing from one medium into another (1D): reflected and transmitted waves against the exact ones.

Medium 1 (x <= x_I; default air, ρ0 = 1.2 kg/m^3, c0 = 343 m/s) meets medium 2
(x > x_I; default ρ0 = 4.8 kg/m^3, c0 = 343 m/s: Z2/Z1 = 4). A right-going wave
packet starts in medium 1, centred on x_s: a tone burst (``--wave harmonic``,
the default: exp(-s^2/(2σ^2)) sin(2π s/λ), λ = c1/f) or a Gaussian pulse (``--wave
pulse``), p0 = g(x - x_s), u0 = p0/Z1. Its zone — the 4σ either side of x_s in
which it starts (the scene's source zone) — must lie in medium 1.

Exact solution (warp_acoustics.physics.interface): incident + R × reflected on the left,
T × transmitted (compressed by c2/c1) on the right, R = (Z2 - Z1)/(Z2 + Z1),
T = 2 Z2/(Z1 + Z2). The run ends when the packet has crossed (t_end = the time
the packet's centre needs to travel from x_s to 5σ past x_I, unless --t-end) and the
particle set reaches so far either side that no wave meets its ends: there is no
boundary to model. The plane x_I lies between two particles: medium 2 holds the
particles at x > x_I, and the exact solution is taken at the midpoint between
the last particle of medium 1 and the first of medium 2 (``x_interface_effective``).

Measured: R and T, the least-squares amplitudes of the exact reflected and
transmitted waveforms in the field at t_end, with the packet's delay and the
carrier's phase left free (interface.fit_amplitude: the scheme's dispersion moves
them, not the interface); the rms error per side against the exact field; and the
largest error within 3 h of the interface while the packet's centre crosses it
(the spurious pressure a wrong coupling leaves there), and at the end.

Flags: --rho1 --c1 --rho2 --c2 --x-interface --interface-form (paper, colagrossi,
hu_adams, riemann: warp_acoustics/solver/step_kernels.py) --wave --frequency --sigma
(in wavelengths of medium 1) --x-source --amplitude --t-end, and the method flags;
--ppw sets dx = λ_slow / ppw from the slower medium's wavelength (default 40)
unless --dx is given.

    python -m scenarios.interface --out results/interface
    python -m scenarios.interface --rho2 1000 --c2 1480 --out results/air_water
"""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np

from warp_acoustics import validation

from warp_acoustics import cli
from warp_acoustics.scenes import field_scene

from warp_acoustics.physics import interface
from warp_acoustics.solver.step_kernels import INTERFACE_FORMS
from warp_acoustics.errors import ConfigError
from warp_acoustics.scenes.field_scene import FieldScene, add_float
from warp_acoustics.model.geometry import Box
from warp_acoustics.model.boundaries import Wall
from warp_acoustics.model.config import Medium, SolverConfig

NAME = "interface"
DEFAULTS = dict(rho1=1.2, c1=343.0, rho2=4.8, c2=343.0, x_interface=0.0, interface_form="riemann", wave="harmonic",
                frequency=343.0, sigma=1.0, x_source=None, amplitude=1.0, t_end=None, ppw=40.0, domain=None)
#: the method (SolverConfig fields) this scene runs by default; dx comes from --ppw
METHOD_DEFAULTS = dict(h_ratio=1.2, kernel="cubic", cfl=1.0, formulation="linear", correction="kgc")
#: the help's words for the default dx (default_dx)
DX_HELP = "the wavelength in the slower medium / --ppw"
NEAR_H = 3.0  # "next to the interface": within this many h


def _geometry(dx, h, c1, c2, x_interface, x_source, sigma, t_end):
    """(lo, hi) of a particle set on which no wave reaches an end by t_end."""
    zone = interface.ZONE_SIGMAS * sigma
    t_front = max(0.0, (x_interface - (x_source + zone)) / c1)  # the packet's leading edge meets x_I
    after = max(0.0, t_end - t_front)
    margin = 4.0 * h + 5.0 * dx
    lo = min(x_source - zone, x_interface - c1 * after) - margin
    hi = max(x_interface + c2 * after, x_source + zone + c1 * t_end) + margin
    return lo, hi


def scene(dx: float, rho1=1.2, c1=343.0, rho2=4.8, c2=343.0, x_interface=0.0, interface_form="riemann",
          wave="harmonic", frequency=343.0, sigma=1.0, x_source=None, amplitude=1.0, t_end=None,
          h_ratio=2.0, domain=None, closed_ends=False) -> FieldScene:
    """The scene on particles of spacing ``dx`` (m); ρ kg/m^3, c m/s, lengths m, f Hz, sigma in wavelengths.

    ``domain`` (lo, hi), m: the particle set's extent; None: the shortest on which no wave reaches
    an end by t_end (a given one must contain it). ``closed_ends``: rigid walls half a spacing inside
    the set's first and last particles (what order 4 needs: it takes no open end), which no wave reaches
    by t_end either.
    """
    for name, value in (("rho1", rho1), ("c1", c1), ("rho2", rho2), ("c2", c2), ("frequency", frequency),
                        ("sigma", sigma), ("amplitude", amplitude), ("dx", dx), ("h_ratio", h_ratio)):
        validation.positive(name, value)
    validation.finite("x-interface", x_interface)
    validation.choice("interface-form", interface_form, INTERFACE_FORMS)
    validation.choice("wave", wave, interface.WAVES)
    lam = c1 / frequency
    sig = sigma * lam
    zone = interface.ZONE_SIGMAS * sig
    x_source = x_interface - zone - 2.0 * lam if x_source is None else validation.finite("x-source", x_source)
    if x_source + zone >= x_interface:
        raise ConfigError("x-interface", f"{x_interface:g} m lies inside the source zone [{x_source - zone:.4g}, "
                          f"{x_source + zone:.4g}] m (the packet's centre +- {interface.ZONE_SIGMAS:g} sigma): "
                          f"need x-interface > {x_source + zone:.4g} m or a smaller x-source")
    t_end = (x_interface - x_source + 5.0 * sig) / c1 if t_end is None else validation.positive("t-end", t_end)
    h = h_ratio * dx
    lo, hi = _geometry(dx, h, c1, c2, x_interface, x_source, sig, t_end)
    if domain is not None:
        try:
            d_lo, d_hi = (validation.finite("domain", v) for v in domain)
        except (TypeError, ValueError):
            raise ConfigError("domain", f"must be two numbers lo,hi (m), got {domain!r}") from None
        if not d_lo < x_interface < d_hi:
            raise ConfigError("x-interface", f"{x_interface:g} m lies outside the domain [{d_lo:g}, {d_hi:g}] m")
        if d_lo > lo or d_hi < hi:
            raise ConfigError("domain", f"[{d_lo:g}, {d_hi:g}] m is too short: the waves reach its ends by t_end = "
                              f"{t_end:.4g} s; need at least [{lo:.4g}, {hi:.4g}] m (no boundary is modelled)")
        lo, hi = d_lo, d_hi
    box = Box((lo,), (hi,), (False,))
    # the effective interface: midway between the particles either side of x_I (lattice at j dx)
    j = math.floor(x_interface / dx + 1e-9)
    x_eff = (j + 0.5) * dx
    if not lo < x_eff < hi:
        raise ConfigError("x-interface", f"{x_interface:g} m lies outside the domain [{lo:.4g}, {hi:.4g}] m")
    prm = dict(rho1=rho1, c1=c1, rho2=rho2, c2=c2, x_interface=x_interface, x_interface_effective=x_eff,
               interface_form=interface_form, wave=wave, frequency=frequency, wavelength1=lam,
               wavelength2=c2 / frequency, sigma_wavelengths=sigma, sigma=sig, x_source=x_source,
               amplitude=amplitude, t_end=t_end, impedance_ratio=rho2 * c2 / (rho1 * c1),
               points_per_wavelength_slow=min(c1, c2) / frequency / dx, domain=[lo, hi])

    def exact(x, t, sim=None):
        p, u = interface.exact_1d(x[:, 0], t, wave, x_source, sig, lam, amplitude, x_eff, rho1, c1, rho2, c2)
        return p, u[:, None]

    def initial(x):
        p0 = interface.packet(wave, x[:, 0] - x_source, sig, lam, amplitude)
        p0 = np.where(x[:, 0] > x_eff, 0.0, p0)
        return p0, (p0 / (rho1 * c1))[:, None]

    inside2 = lambda x: x[:, 0] > x_eff  # noqa: E731
    walls = ()
    if closed_ends:  # half a spacing inside the end particles: a lattice plane of the mirror (high_order.py)
        walls = (Wall("rigid", (math.ceil(lo / dx - 1e-9) + 0.5) * dx, "low"),
                 Wall("rigid", (math.floor(hi / dx + 1e-9) - 0.5) * dx, "high"))
        prm["closed_ends"] = [w.position for w in walls]
    return FieldScene(name=NAME, box=box, medium=Medium(c1, rho1), t_end=t_end, p_ref=amplitude, exact=exact,
                      initial=initial, params=prm, figure=figure, walls=walls,
                      regions=[(Medium(c2, rho2), inside2)], interface_form=interface_form)


def measure(sc: FieldScene, config: SolverConfig):
    """Run to the crossing and to t_end; R, T and the errors per side into the result's metrics."""
    prm = sc.params
    t_cross = (prm["x_interface_effective"] - prm["x_source"]) / prm["c1"]
    h = config.h_ratio * config.dx
    xi = prm["x_interface_effective"]
    cross = field_scene.run_field_scene(dataclasses.replace(sc, t_end=t_cross, figure=None), config)
    result = field_scene.run_field_scene(sc, config)
    r_ex, t_ex = interface.coefficients(prm["rho1"] * prm["c1"], prm["rho2"] * prm["c2"])
    result.metrics.update(R_exact=r_ex, T_exact=t_ex)
    ref = against_scheme(sc, config, result, cross)
    x = result.x
    m = result.metrics
    t = result.t
    c1, c2, lam, sig = prm["c1"], prm["c2"], prm["wavelength1"], prm["sigma"]
    left, right = x <= xi, x > xi
    s_r = (2.0 * xi - x - c1 * t) - prm["x_source"]  # the reflected wave's argument, from the packet's centre
    s_t = (xi + (c1 / c2) * (x - xi) - c1 * t) - prm["x_source"]
    a = prm["amplitude"]
    fr = interface.fit_amplitude(result.p / a, s_r, left, prm["wave"], sig, lam, phase_ref=ref["phase_reference"])
    ft = interface.fit_amplitude(result.p / a, s_t, right, prm["wave"], sig, lam, phase_ref=ref["phase_reference"])
    err = (result.p - result.p_exact) / a
    near = np.abs(x - xi) < NEAR_H * h
    err_cross = (cross.p - cross.p_exact) / a
    m.update({
        "reflection_coefficient": fr["amplitude"], "transmission_coefficient": ft["amplitude"],
        "R_exact": r_ex, "T_exact": t_ex,
        "R_error": abs(fr["amplitude"] - r_ex), "T_error": abs(ft["amplitude"] - t_ex),
        "reflected_fit": fr, "transmitted_fit": ft,
        "rms_error_rel_left": float(np.sqrt(np.mean(err[left] ** 2))),
        "rms_error_rel_right": float(np.sqrt(np.mean(err[right] ** 2))),
        "max_error_near_interface_rel": float(np.abs(err_cross[near]).max()),
        "max_error_near_interface_rel_end": float(np.abs(err[near]).max()),
        "t_crossing": cross.t, "near_interface_width_m": NEAR_H * h,
        "interface_form": prm["interface_form"], "impedance_ratio": prm["impedance_ratio"],
        "cfl_effective_medium1": c1 * result.metrics["dt"] / h,
        "cfl_effective_medium2": c2 * result.metrics["dt"] / h,
    })
    # the CFL number of the faster medium is the one the stability limit applies to
    m["cfl_effective"] = max(c1, c2) * result.metrics["dt"] / h
    m.update(ref)
    result.crossing = cross
    return result


def against_scheme(sc: FieldScene, config: SolverConfig, result, cross) -> dict:
    """R, T and the error next to the interface against the scheme's own incident wave.

    The reference is the same run with medium 1 everywhere (same particles, same
    dt). The exact reflected wave is R times the incident wave continued past x_I
    and mirrored about it; the continued wave of the homogeneous run has travelled
    as far in medium 1 as the reflected one, so it carries the same numerical
    dispersion, and R = <p - p_hom, M p_hom> / <M p_hom, M p_hom> over x < x_I
    (p - p_hom removes the incident wave's dispersive tail; the mirror about the
    midpoint between two particles maps particles onto particles). With c2 = c1
    the transmitted wave is T p_hom on x > x_I; with c2 != c1 its dispersion
    differs and no T is given this way (None). The same references at the
    crossing give the error next to the interface that propagation does not
    explain: max |p - (p_hom + R_exact M p_hom)| (left), |p - T_exact p_hom| (right,
    c2 = c1 only), within NEAR_H h of x_I.
    Also returns the carrier phase of the free fit of the homogeneous run's
    transported packet (``phase_reference``), which fixes the free fits' signs.
    """
    prm = sc.params
    c1, c2 = prm["c1"], prm["c2"]
    cfl = config.cfl * c1 / max(c1, c2)  # the same dt with c1 as the fastest speed
    cfg = dataclasses.replace(config, cfl=cfl, allow_unstable=True)
    hom = field_scene.run_field_scene(dataclasses.replace(sc, regions=(), figure=None), cfg)
    hom_cross = field_scene.run_field_scene(dataclasses.replace(sc, regions=(), figure=None, t_end=cross.t), cfg)
    if hom.metrics["n_steps"] != result.metrics["n_steps"] or hom_cross.metrics["n_steps"] != cross.metrics["n_steps"]:
        raise ConfigError("cfl", "the homogeneous reference run did not take the interface run's time step")
    x = result.x
    xi = prm["x_interface_effective"]
    r_ex, t_ex = result.metrics["R_exact"], result.metrics["T_exact"]
    k_mirror = np.rint((2.0 * xi - x - x[0]) / config.dx).astype(np.int64)
    left = (x <= xi) & (k_mirror >= 0) & (k_mirror < x.size)
    right = x > xi
    same_speed = c1 == c2

    def mirrored(field):
        out = np.zeros_like(x)
        out[left] = field[k_mirror[left]]
        return out

    mh = mirrored(hom.p)
    r = float(np.dot(result.p[left] - hom.p[left], mh[left]) / np.dot(mh[left], mh[left]))
    out = {"reflection_coefficient_vs_scheme": r, "R_error_vs_scheme": abs(r - r_ex),
           "transmission_coefficient_vs_scheme": None, "T_error_vs_scheme": None}
    if same_speed:
        t = float(np.dot(result.p[right], hom.p[right]) / np.dot(hom.p[right], hom.p[right]))
        out.update(transmission_coefficient_vs_scheme=t, T_error_vs_scheme=abs(t - t_ex))
    a = prm["amplitude"]
    h = config.h_ratio * config.dx
    near = np.abs(x - xi) < NEAR_H * h
    expected = np.where(x <= xi, hom_cross.p + r_ex * mirrored(hom_cross.p), t_ex * hom_cross.p)
    side = near & (left | (right & same_speed))
    out["max_error_near_interface_vs_scheme_rel"] = float(np.abs(cross.p - expected)[side].max() / a)
    out["incident_rms_error_rel_homogeneous"] = hom.metrics["rms_error_rel"]
    s_inc = x - c1 * hom.t - prm["x_source"]
    f = interface.fit_amplitude(hom.p / a, s_inc, x > xi, prm["wave"], prm["sigma"], prm["wavelength1"])
    # the carrier phase of the transported incident wave taken with a positive amplitude
    out["phase_reference"] = f["phase"] if f["amplitude"] > 0 else f["phase"] + math.pi
    return out


def run(preset: str = None, **kwargs):
    """Run from Python; keywords name scene parameters (DEFAULTS) or SolverConfig fields."""
    ppw = kwargs.pop("ppw", DEFAULTS["ppw"])
    scene_kw, config = field_scene.run_config(NAME, DEFAULTS, kwargs,
                                              lambda kw: dict(METHOD_DEFAULTS, dx=default_dx(kw, ppw)), preset, dim=1)
    return measure(scene(config.dx, h_ratio=config.h_ratio, closed_ends=config.order != 2, **scene_kw), config)


def default_dx(scene_kw: dict, ppw: float) -> float:
    """λ of the slower medium over ``ppw``."""
    ppw = validation.positive("ppw", ppw)
    c1 = validation.positive("c1", scene_kw.get("c1", DEFAULTS["c1"]))
    c2 = validation.positive("c2", scene_kw.get("c2", DEFAULTS["c2"]))
    f = validation.positive("frequency", scene_kw.get("frequency", DEFAULTS["frequency"]))
    return min(c1, c2) / f / ppw


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    add_float(g, "--rho1", DEFAULTS["rho1"], "rest density of medium 1 (left), kg/m^3")
    add_float(g, "--c1", DEFAULTS["c1"], "sound speed of medium 1, m/s")
    add_float(g, "--rho2", DEFAULTS["rho2"], "rest density of medium 2 (right), kg/m^3")
    add_float(g, "--c2", DEFAULTS["c2"], "sound speed of medium 2, m/s")
    add_float(g, "--x-interface", DEFAULTS["x_interface"], "position of the interface, m")
    g.add_argument("--interface-form", default=DEFAULTS["interface_form"],
                   help=f"coupling of the media: {', '.join(INTERFACE_FORMS)} (default %(default)s)")
    g.add_argument("--wave", default=DEFAULTS["wave"], help=f"{', '.join(interface.WAVES)} (default %(default)s)")
    add_float(g, "--frequency", DEFAULTS["frequency"], "carrier frequency of the tone burst, Hz (lambda1 = c1/f)")
    add_float(g, "--sigma", DEFAULTS["sigma"], "packet width (standard deviation), wavelengths of medium 1")
    g.add_argument("--x-source", type=float, default=None,
                   help="packet centre at t = 0, m (default: 4 sigma + 2 wavelengths left of the interface)")
    add_float(g, "--amplitude", DEFAULTS["amplitude"], "peak pressure, Pa")
    g.add_argument("--t-end", type=float, default=None,
                   help="end time, s (default: the packet's centre 5 sigma past the interface)")
    add_float(g, "--ppw", DEFAULTS["ppw"], "points per wavelength in the slower medium (sets dx unless --dx)")
    g.add_argument("--domain", default=None,
                   help="extent of the particle set lo,hi in m (default: the shortest no wave leaves by t_end)")


def method_defaults(args) -> dict:
    out = dict(METHOD_DEFAULTS)
    out["dx"] = default_dx(dict(c1=args.c1, c2=args.c2, frequency=args.frequency), args.ppw)
    return out


_CLI = {"quiet": False}


def build(args, config) -> FieldScene:
    _CLI["quiet"] = bool(args.quiet)
    domain = field_scene.parse_point(args.domain, 2, "domain") if args.domain is not None else None
    return scene(config.dx, args.rho1, args.c1, args.rho2, args.c2, args.x_interface, args.interface_form,
                 args.wave, args.frequency, args.sigma, args.x_source, args.amplitude, args.t_end, config.h_ratio,
                 domain, closed_ends=config.order != 2)


def figure(result, path) -> None:
    """(a) the crossing, (b) the end state against the exact field, (c) the error; the interface marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm, m = result.scene.params, result.metrics
    a = prm["amplitude"]
    xi = prm["x_interface_effective"]
    fig, ax = plt.subplots(3, 1, figsize=(12, 10))
    views = [(getattr(result, "crossing", None), "(a) the packet's centre at the interface"), (result, "(b) end")]
    for k, (res, title) in enumerate(views):
        if res is None:
            continue
        x = res.x
        ax[k].plot(x, res.p_exact / a, "k-", lw=2.2, label="exact (incident + reflected | transmitted)", zorder=1)
        ax[k].plot(x, res.p / a, ".", ms=2.5, color="tab:red", label="SPH", zorder=2)
        ax[k].set_title(f"{title}, t = {res.t:.4g} s")
        ax[k].set_ylabel("p / amplitude")
    x = result.x
    ax[2].plot(x, (result.p - result.p_exact) / a, "-", lw=1, color="tab:red", label="end")
    if getattr(result, "crossing", None) is not None:
        c = result.crossing
        ax[2].plot(c.x, (c.p - c.p_exact) / a, "-", lw=1, color="tab:blue", label="crossing")
    ax[2].set_title(f"(c) SPH - exact: rms left {m.get('rms_error_rel_left', float('nan')):.2e}, right "
                    f"{m.get('rms_error_rel_right', float('nan')):.2e}; largest within {NEAR_H:g} h of the "
                    f"interface at the crossing {m.get('max_error_near_interface_rel', float('nan')):.2e}")
    ax[2].set_ylabel("error / amplitude")
    ax[2].set_xlabel("x (m)")
    for axis in ax:
        axis.axvline(xi, color="tab:green", lw=1.5, ls="--", label="interface")
        axis.axvspan(xi, x.max(), color="tab:green", alpha=0.06)
        axis.legend(loc="upper left", fontsize=8)
    fig.suptitle(f"Interface, {prm['interface_form']} form: Z2/Z1 = {prm['impedance_ratio']:.4g} "
                 f"(rho {prm['rho1']:g} -> {prm['rho2']:g} kg/m^3, c {prm['c1']:g} -> {prm['c2']:g} m/s); "
                 f"R = {m.get('reflection_coefficient', float('nan')):.5f} (exact {m.get('R_exact', float('nan')):.5f}), "
                 f"T = {m.get('transmission_coefficient', float('nan')):.5f} (exact {m.get('T_exact', float('nan')):.5f})")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _summary(result):
    m = result.metrics
    if _CLI["quiet"]:
        return result
    print(f"  R = {m['reflection_coefficient']:.6f} (exact {m['R_exact']:.6f}, error {m['R_error']:.2e}), "
          f"T = {m['transmission_coefficient']:.6f} (exact {m['T_exact']:.6f}, error {m['T_error']:.2e}); "
          f"rms left {m['rms_error_rel_left']:.2e}, right {m['rms_error_rel_right']:.2e}; "
          f"near the interface {m['max_error_near_interface_rel']:.2e}")
    vs = lambda v: "-" if v is None else f"{v:.2e}"  # noqa: E731
    print(f"  against the scheme's own incident wave: R error {vs(m['R_error_vs_scheme'])}, T error "
          f"{vs(m['T_error_vs_scheme'])}, near the interface {vs(m['max_error_near_interface_vs_scheme_rel'])}")
    return result


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field", method_defaults=method_defaults,
                    runner=lambda sc, cfg: _summary(measure(sc, cfg)),
                    method_table={"1D": dict(METHOD_DEFAULTS, dx=DX_HELP)}, **kw)


if __name__ == "__main__":
    sys.exit(main())
