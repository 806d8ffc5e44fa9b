"""Refraction in 2D: a wave packet meeting the plane between two media at an angle, against Snell's law.

Medium 1 (x <= 0) and medium 2 (x > 0) meet at the plane x = 0; y is periodic
with period L_y = m λ1 / sin θ1 (``--periods`` m), so that the packet

    p0 = exp(-(x - x_s)^2 / (2 σ_x^2)) sin(k cos θ1 (x - x_s) + k sin θ1 y),   u0 = p0 / Z1 (cos θ1, sin θ1)

(k = 2π/λ1, λ1 = c1/f) is a plane wave of trace wavenumber k_y = k sin θ1 along
the plane, under an envelope across it. k_y is the same on both sides, so the
transmitted wave leaves at sin θ2 = (c2/c1) sin θ1 (Snell) — or, past the
critical angle θc = asin(c1/c2) (c2 > c1), does not leave at all: the wave in
medium 2 is evanescent and the reflection is total.

Measured at t_end, when the incident packet has crossed the plane: the complex
amplitude of the k_y mode of every column of particles, P(x) = (2/N_y) Σ_y p(x, y)
exp(-i k_y y); the slope of its phase along x over the transmitted packet (|P| above
a third of its peak, x > 0) is k_x2, and θ2 = atan2(k_y, k_x2) is the measured
refraction angle (``theta2_measured_deg`` against ``theta2_snell_deg``). Energy
fractions (Simulation's energy density per particle, summed per side) against
the exact ones, 1 - R^2 transmitted with the oblique-incidence
R = (Z2 cos θ1 - Z1 cos θ2)/(Z2 cos θ1 + Z1 cos θ2) (0 transmitted past θc).
The envelope across the plane makes the packet a narrow band of plane waves
around θ1 rather than one: its energy fractions are those of the band.

Defaults: c1 = 343 m/s, ρ1 = 1.2 kg/m^3 (air), c2 = 1.5 c1, ρ2 = 1.2 kg/m^3, θ1 = 30°
(Snell: θ2 = 48.59°; θc = 41.81°), f = 343 Hz (λ1 = 1 m), σ_x = 1 λ1, 30 points
per wavelength in medium 1, the method of scenarios/interface.py.

    python -m scenarios.refraction --out results/refraction
    python -m scenarios.refraction --theta1 60 --out results/refraction_tir     # past the critical angle
"""

from __future__ import annotations

import dataclasses
import math
import sys
import types

import numpy as np

from warp_acoustics import validation

from warp_acoustics.physics import analytic

from warp_acoustics import cli
from warp_acoustics.scenes import field_scene

from warp_acoustics.physics import interface
from warp_acoustics.solver.step_kernels import INTERFACE_FORMS
from warp_acoustics.errors import ConfigError
from warp_acoustics.scenes.field_scene import FieldScene, add_float
from warp_acoustics.model.geometry import Box
from warp_acoustics.model.config import Medium, SolverConfig

NAME = "refraction"
DEFAULTS = dict(rho1=1.2, c1=343.0, rho2=1.2, c2=514.5, theta1=30.0, frequency=343.0, sigma=1.0, periods=1,
                amplitude=1.0, interface_form="riemann", ppw=30.0)
METHOD_DEFAULTS = dict(h_ratio=1.2, kernel="cubic", cfl=1.0, formulation="linear", correction="kgc")
#: the help's words for the default dx (method_defaults)
DX_HELP = "the wavelength in medium 1 / --ppw, made to divide the periodic y axis"


def oblique_coefficients(theta1_deg, rho1, c1, rho2, c2):
    """(θ2 deg or NaN, R, transmitted energy fraction 1 - R^2) of a plane wave at θ1; R = 1 past θc."""
    th2 = analytic.snell_angle(math.radians(theta1_deg), c1, c2)  # rad, None past the critical angle
    if th2 is None:
        return float("nan"), 1.0, 0.0
    th2 = math.degrees(th2)
    z1c, z2c = rho1 * c1 / math.cos(math.radians(theta1_deg)), rho2 * c2 / math.cos(math.radians(th2))
    r = (z2c - z1c) / (z2c + z1c)
    return th2, r, 1.0 - r * r


def scene(dx_target: float, rho1=1.2, c1=343.0, rho2=1.2, c2=514.5, theta1=30.0, frequency=343.0, sigma=1.0,
          periods=1, amplitude=1.0, interface_form="riemann", h_ratio=1.2):
    """(FieldScene, dx): dx is ``dx_target`` adjusted so that L_y holds a whole number of spacings."""
    for name, value in (("rho1", rho1), ("c1", c1), ("rho2", rho2), ("c2", c2), ("frequency", frequency),
                        ("sigma", sigma), ("amplitude", amplitude), ("dx", dx_target)):
        validation.positive(name, value)
    validation.finite("theta1", theta1)
    if not 0.0 < theta1 < 85.0:
        raise ConfigError("theta1", f"must be in (0, 85) degrees, got {theta1:g}")
    periods = validation.positive_int("periods", periods)
    validation.choice("interface-form", interface_form, INTERFACE_FORMS)
    lam = c1 / frequency
    s1, co1 = math.sin(math.radians(theta1)), math.cos(math.radians(theta1))
    ly = periods * lam / s1
    ny = max(4, int(round(ly / dx_target)))
    dx = ly / ny
    sig = sigma * lam
    zone = interface.ZONE_SIGMAS * sig
    x_source = -(zone + 0.5 * lam)
    c1x = c1 * co1
    t_end = (abs(x_source) + zone) / c1x  # the incident packet's trailing edge reaches the plane
    h = h_ratio * dx
    margin = 4.0 * h + 5.0 * dx
    t_front = (abs(x_source) - zone) / c1x
    lo = min(x_source - zone, -c1x * (t_end - t_front)) - margin
    hi = c2 * (t_end - t_front) + margin
    lo, hi = math.floor(lo / dx) * dx, math.ceil(hi / dx) * dx
    box = Box((lo, 0.0), (hi, ly), (False, True))
    x_eff = 0.5 * dx  # the lattice has a column at x = 0 (medium 1): the plane is midway to the next one
    k = 2.0 * math.pi / lam
    th2, r, frac = oblique_coefficients(theta1, rho1, c1, rho2, c2)
    prm = dict(rho1=rho1, c1=c1, rho2=rho2, c2=c2, theta1=theta1, frequency=frequency, wavelength1=lam, sigma=sig,
               periods=periods, amplitude=amplitude, interface_form=interface_form, x_source=x_source, t_end=t_end,
               y_period=ly, dx=dx, x_interface_effective=x_eff, ky=k * s1, kx1=k * co1, theta2_snell_deg=th2,
               critical_angle_deg=math.degrees(math.asin(c1 / c2)) if c2 > c1 else None,
               reflection_coefficient_exact=r, transmitted_energy_fraction_exact=frac)

    def initial(x):
        s = x[:, 0] - x_source
        p0 = amplitude * np.exp(-0.5 * (s / sig) ** 2) * np.sin(k * co1 * s + k * s1 * x[:, 1])
        p0 = np.where(x[:, 0] > x_eff, 0.0, p0)
        return p0, np.stack([p0 * co1, p0 * s1], axis=1) / (rho1 * c1)

    def exact(x, t, sim=None):
        # no closed form for the packet's field: the measurement is the angle and the energies (measure())
        return np.full(x.shape[0], np.nan), None

    sc = FieldScene(name=NAME, box=box, medium=Medium(c1, rho1), t_end=t_end, p_ref=amplitude, exact=exact,
                    initial=initial, region=lambda x: np.zeros(x.shape[0], dtype=bool),
                    region_name="none (the measurement is the refraction angle)", params=prm, figure=figure,
                    regions=[(Medium(c2, rho2), lambda x: x[:, 0] > x_eff)], interface_form=interface_form)
    return sc, dx


def mode_amplitude(x, p, ky, dx):
    """(column x, complex P(x)) of the exp(i k_y y) mode of every column of the lattice."""
    col = np.rint(x[:, 0] / dx).astype(np.int64)
    cols, inv = np.unique(col, return_inverse=True)
    z = p * np.exp(-1j * ky * x[:, 1])
    amp = np.zeros(cols.size, dtype=complex)
    np.add.at(amp, inv, z)
    count = np.bincount(inv)
    return cols * dx, 2.0 * amp / count


def phase_slope(xc, amp, mask):
    """Least-squares slope of the unwrapped phase of ``amp`` over ``mask``, weighted by |amp|^2 (rad/m)."""
    xs, a = xc[mask], amp[mask]
    if xs.size < 3:
        return float("nan")
    ph = np.unwrap(np.angle(a))
    w = np.abs(a) ** 2
    xm = np.sum(w * xs) / np.sum(w)
    pm = np.sum(w * ph) / np.sum(w)
    return float(np.sum(w * (xs - xm) * (ph - pm)) / np.sum(w * (xs - xm) ** 2))


def energy_per_particle(result, sc):
    """V (ρ0 |u|^2 / 2 + p^2 / (2 ρ0 c0^2)) with each particle's medium, J per unit length."""
    prm = sc.params
    x = result.positions
    two = x[:, 0] > prm["x_interface_effective"]
    rho = np.where(two, prm["rho2"], prm["rho1"])
    c = np.where(two, prm["c2"], prm["c1"])
    vol = prm["dx"] ** 2
    return vol * (0.5 * rho * np.sum(result.velocity**2, axis=1) + result.p**2 / (2.0 * rho * c * c)), two


def measure(sc: FieldScene, config: SolverConfig):
    prm = sc.params
    result = field_scene.run_field_scene(sc, config)
    # the start is the scene's initial field on the (fixed) particles: no run of its own, which would announce
    # itself as a run of one step of a vanishing dt
    p0, u0 = sc.initial(result.positions)
    start = types.SimpleNamespace(positions=result.positions, p=np.asarray(p0), velocity=np.asarray(u0))
    e0, _ = energy_per_particle(start, sc)
    e, two = energy_per_particle(result, sc)
    xc, amp = mode_amplitude(result.positions, result.p, prm["ky"], prm["dx"])
    xi = prm["x_interface_effective"]
    h = config.h_ratio * config.dx
    beyond = xc > xi + 3.0 * h
    peak = np.abs(amp[beyond]).max() if np.any(beyond) else 0.0
    sel = beyond & (np.abs(amp) > peak / 3.0)
    kx2 = phase_slope(xc, amp, sel)
    th2 = math.degrees(math.atan2(prm["ky"], kx2)) if np.isfinite(kx2) else float("nan")
    # the incident angle as the scheme carries it: the same slope over the incident packet at the start
    xc0, amp0 = mode_amplitude(start.positions, start.p, prm["ky"], prm["dx"])
    inc = (xc0 < xi) & (np.abs(amp0) > np.abs(amp0).max() / 3.0)
    th1 = math.degrees(math.atan2(prm["ky"], phase_slope(xc0, amp0, inc)))
    total = float(e0.sum())
    m = result.metrics
    snell = prm["theta2_snell_deg"]
    m.update({
        "theta1_deg": prm["theta1"], "theta1_measured_deg": th1, "theta2_snell_deg": snell,
        "theta2_measured_deg": th2 if peak > 0.05 * prm["amplitude"] and not math.isnan(snell) else float("nan"),
        "theta2_error_deg": abs(th2 - snell) if not math.isnan(snell) else None,
        "critical_angle_deg": prm["critical_angle_deg"],
        "total_internal_reflection_expected": math.isnan(snell),
        "transmitted_energy_fraction": float(e[two].sum() / total),
        # past the critical angle the field left in medium 2 is evanescent, bound to the plane: beyond a
        # wavelength of medium 1 only a propagating wave carries energy
        "transmitted_energy_fraction_beyond_1_wavelength": float(
            e[result.positions[:, 0] > xi + prm["wavelength1"]].sum() / total),
        "reflected_energy_fraction": float(e[~two].sum() / total),
        "transmitted_energy_fraction_exact": prm["transmitted_energy_fraction_exact"],
        "energy_ratio_end_over_start": float(e.sum() / total),
        "transmitted_peak_mode_amplitude": float(peak),
    })
    if math.isnan(snell):
        m["theta2_error_deg"] = None
    result.mode = (xc, amp, sel)
    return result


def run(preset: str = None, **kwargs):
    """Run from Python; keywords name scene parameters (DEFAULTS) or SolverConfig fields."""
    ppw = validation.positive("ppw", kwargs.pop("ppw", DEFAULTS["ppw"]))
    c1 = kwargs.get("c1", DEFAULTS["c1"])
    f = kwargs.get("frequency", DEFAULTS["frequency"])
    scene_kw, config = field_scene.run_config(NAME, DEFAULTS, kwargs, dict(METHOD_DEFAULTS, dx=c1 / f / ppw), preset)
    sc, dx = scene(config.dx, h_ratio=config.h_ratio, **scene_kw)
    return measure(sc, dataclasses.replace(config, dx=dx))


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    add_float(g, "--rho1", DEFAULTS["rho1"], "rest density of medium 1 (x <= 0), kg/m^3")
    add_float(g, "--c1", DEFAULTS["c1"], "sound speed of medium 1, m/s")
    add_float(g, "--rho2", DEFAULTS["rho2"], "rest density of medium 2 (x > 0), kg/m^3")
    add_float(g, "--c2", DEFAULTS["c2"], "sound speed of medium 2, m/s")
    add_float(g, "--theta1", DEFAULTS["theta1"], "angle of incidence from the normal, degrees")
    add_float(g, "--frequency", DEFAULTS["frequency"], "carrier frequency, Hz (lambda1 = c1/f)")
    add_float(g, "--sigma", DEFAULTS["sigma"], "envelope width across the plane, wavelengths of medium 1")
    g.add_argument("--periods", type=int, default=DEFAULTS["periods"],
                   help="trace wavelengths along the periodic y axis (default %(default)s)")
    add_float(g, "--amplitude", DEFAULTS["amplitude"], "peak pressure, Pa")
    g.add_argument("--interface-form", default=DEFAULTS["interface_form"],
                   help=f"coupling of the media: {', '.join(INTERFACE_FORMS)} (default %(default)s)")
    add_float(g, "--ppw", DEFAULTS["ppw"], "points per wavelength in medium 1 (sets dx unless --dx)")


def whole_dx(dx_target, theta1, c1, frequency, periods):
    """dx near ``dx_target`` that divides the periodic y axis L_y = m λ1 / sin θ1 into whole spacings."""
    ly = periods * c1 / frequency / math.sin(math.radians(theta1))
    return ly / max(4, int(round(ly / dx_target)))


def method_defaults(args) -> dict:
    out = dict(METHOD_DEFAULTS)
    validation.finite("theta1", args.theta1)
    if not 0.0 < args.theta1 < 85.0:
        raise ConfigError("theta1", f"must be in (0, 85) degrees, got {args.theta1:g}")
    dx = validation.positive("c1", args.c1) / validation.positive("frequency", args.frequency) / \
        validation.positive("ppw", args.ppw)
    out["dx"] = whole_dx(dx, args.theta1, args.c1, args.frequency, validation.positive_int("periods", args.periods))
    return out


_CLI = {"quiet": False}


def build(args, config) -> FieldScene:
    _CLI["quiet"] = bool(args.quiet)
    sc, dx = scene(config.dx, args.rho1, args.c1, args.rho2, args.c2, args.theta1, args.frequency, args.sigma,
                   args.periods, args.amplitude, args.interface_form, config.h_ratio)
    if abs(dx - config.dx) > 1e-12 * dx:
        raise ConfigError("dx", f"{config.dx:g} m does not divide the periodic y axis ({sc.params['y_period']:.6g} m) "
                          f"into whole spacings; use --ppw, or --dx {dx:.6g}")
    return sc


def _runner(sc, config):
    result = measure(sc, config)
    m = result.metrics
    if _CLI["quiet"]:
        return result
    print(f"  theta1 = {m['theta1_deg']:g} deg (as carried {m['theta1_measured_deg']:.3f}); theta2 measured "
          f"{m['theta2_measured_deg']:.3f} deg, Snell {m['theta2_snell_deg']:.3f} deg; transmitted energy "
          f"{m['transmitted_energy_fraction']:.4f} (plane wave {m['transmitted_energy_fraction_exact']:.4f})")
    return result


def figure(result, path) -> None:
    """(a) the field with the interface and Snell's direction; (b) |P| and phase of the k_y mode along x."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm, m = result.scene.params, result.metrics
    x, p = result.positions, result.p
    fig, ax = plt.subplots(2, 1, figsize=(13, 8.5))
    reps = 3  # the periodic strip drawn three times along y, to show the wave fronts
    ly = prm["y_period"]
    xs = np.concatenate([x[:, 0]] * reps)
    ys = np.concatenate([x[:, 1] + k * ly for k in range(reps)])
    ps = np.concatenate([p] * reps)
    vmax = np.abs(p).max()
    sc = ax[0].scatter(xs, ys, c=ps, s=3, cmap="RdBu_r", vmin=-vmax, vmax=vmax, marker="s")
    fig.colorbar(sc, ax=ax[0], label="p (Pa)")
    xi = prm["x_interface_effective"]
    ax[0].axvline(xi, color="tab:green", lw=2, ls="--", label="interface")
    th2 = prm["theta2_snell_deg"]
    y0 = 1.5 * ly
    length = 0.3 * (x[:, 0].max() - xi)
    if not math.isnan(th2):
        ax[0].plot([xi, xi + length * math.cos(math.radians(th2))], [y0, y0 + length * math.sin(math.radians(th2))],
                   "k-", lw=2, label=f"Snell: {th2:.2f} deg")
        tm = m["theta2_measured_deg"]
        if np.isfinite(tm):
            ax[0].plot([xi, xi + length * math.cos(math.radians(tm))], [y0, y0 + length * math.sin(math.radians(tm))],
                       "m--", lw=2, label=f"measured: {tm:.2f} deg")
    ax[0].set_aspect("equal")
    ax[0].set_xlabel("x (m)")
    ax[0].set_ylabel("y (m), the periodic strip drawn 3 times")
    ax[0].set_title(f"(a) SPH pressure at t = {result.t:.4g} s: incidence {prm['theta1']:g} deg, c2/c1 = "
                    f"{prm['c2'] / prm['c1']:.3g}" + ("" if not math.isnan(th2) else
                                                    f" (past the critical angle {prm['critical_angle_deg']:.2f} deg)"))
    ax[0].legend(loc="upper left", fontsize=8)
    if hasattr(result, "mode"):
        xc, amp, sel = result.mode
        ax[1].plot(xc, np.abs(amp), "k-", label="|P(x)|, the k_y mode")
        ax[1].plot(xc[sel], np.abs(amp[sel]), "r.", ms=3, label="where the phase slope is fitted")
        ax[1].axvline(xi, color="tab:green", lw=2, ls="--")
        ax[1].set_xlabel("x (m)")
        ax[1].set_ylabel("|P| (Pa)")
        ax[1].set_title(f"(b) the mode along x: transmitted energy {m['transmitted_energy_fraction']:.4f} of the "
                        f"start (plane wave: {m['transmitted_energy_fraction_exact']:.4f})")
        ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field", method_defaults=method_defaults,
                    runner=_runner, method_table={"2D": dict(METHOD_DEFAULTS, dx=DX_HELP)}, **kw)


if __name__ == "__main__":
    sys.exit(main())
