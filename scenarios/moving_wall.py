"""A plane wave reflecting from a moving rigid wall (1D): the Doppler shift of a moving mirror.

A right-going tone train p_i(t - x/c0) = A W sin(2π f (t - x/c0)) (W: flat, with raised-cosine ends one
period long; ``--periods`` periods; u = p/(ρ0 c0)) starts a quarter wavelength in front of a rigid wall
closing the tube from above (model/wall_paths.MovingWall, side high) at X(t) = X0 + V t, V = M c0:
M > 0 the wall recedes from the wave, M < 0 it approaches. The wall moves through the fixed particles
(solver/moving_walls.py). The tube's low end is a damping layer.

Exact (physics/piston.py, the moving mirror): p_r(x, t) = p_i(τ - X(τ)/c0), τ + X(τ)/c0 = t + x/c0; for
the wall at constant V the reflected tone is f (1 - M)/(1 + M) (receding: lower; approaching:
f (1 + |M|)/(1 - |M|)) with the incident's pressure amplitude (factor 1), its train lengthened by
(1 + M)/(1 - M). The wall moving alone (from t = 0 at V) sends its own wave, a step of -ρ0 c0 V into the
fluid; the equations being linear for a given wall path, the scene runs twice — with the tone and without
it — and measures the difference, which is the tone's response alone.

Two probes (the nearest particle's p and u every step): ``reflected`` beyond the train's tail (the incident
never passes it: it records the reflected wave alone, taken as the left-going part (p - ρ0 c0 u)/2), and
``incident`` in the train's middle (the right-going part (p + ρ0 c0 u)/2 before the reflection arrives).
metrics.json: ``f_incident_hz``, ``f_reflected_hz`` (upward zero crossings over the train's flat part),
``f_reflected_exact_hz`` = f (1 - M)/(1 + M), ``f_error_rel``, ``f_scheme_hz`` (the moving mirror's condition
ω - k_i V = ω_r + k_r V with the scheme's own phase speed c(k) for c0: what its dispersion alone makes of
the shift), ``amplitude_ratio`` (rms of the reflected over the flat part / rms of the exact there; exact: 1),
``rms_error_rel`` (reflected p at the probe against the exact one over its whole passage, relative to A).

Defaults: c0 = 340 m/s, rho0 = 1.2 kg/m^3, f = 340 Hz, A = 1 Pa, 12 periods, M = 0.1, dx = c0 / (f_max ppw)
with 60 points per wavelength of the shorter of the incident and reflected waves; the method: cubic spline,
h = 1.3 dx, gradient correction, linear rates, CFL 1.0, no diffusion.

    python -m scenarios.moving_wall --mach 0.1 --out results/moving_wall
"""

import math
import sys

import numpy as np

from warp_acoustics import cli, validation
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.boundaries import Layer
from warp_acoustics.model.config import Medium
from warp_acoustics.model.geometry import Box
from warp_acoustics.model.wall_paths import LineMotion, MovingWall
from warp_acoustics.physics import piston
from warp_acoustics.physics.accuracy import leading_dispersion
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.scenes import field_scene
from warp_acoustics.scenes.field_scene import FieldScene, add_float
from scenarios.moving_source import spectrum, zero_crossing_frequency

NAME = "moving_wall"
DEFAULTS = dict(mach=0.1, frequency=340.0, amplitude=1.0, c0=340.0, rho0=1.2, periods=12.0, ppw=60.0, gradient=True)
SCENE_KEYS = tuple(DEFAULTS)
METHOD_DEFAULTS = dict(h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.0, diffusion=0.0)
MAX_MACH = 0.5
#: wavelengths: the gap between the train and the wall at t = 0, the probes' margins, the layer
GAP, MARGIN, LAYER = 0.25, 1.0, 1.5
PROBES = ("reflected", "incident")
DX_HELP = "c0 / (f_max ppw), f_max the larger of f and f (1 - M)/(1 + M)"


def check_mach(mach) -> float:
    mach = validation.finite("mach", mach)
    if abs(mach) >= 1.0:
        raise ConfigError("mach", f"a wall at |M| = {abs(mach):g} >= 1 outruns the sound it reflects (no reflection "
                          f"time solves τ + X(τ)/c0 = t + x/c0); allowed: |mach| <= {MAX_MACH:g}")
    if abs(mach) > MAX_MACH:
        raise ConfigError("mach", f"allowed: |mach| <= {MAX_MACH:g}, got {mach:g}")
    return mach


def spacing(mach, frequency, c0, ppw) -> float:
    f_max = max(frequency, piston.reflected_frequency(frequency, mach))
    return c0 / (f_max * validation.positive("ppw", ppw))


def window(xi, start, end, period):
    """W(ξ): 1 on the train's flat part, raised-cosine ends one ``period`` long, 0 outside [start, end]."""
    xi = np.asarray(xi, dtype=np.float64)
    rise = np.clip((xi - start) / period, 0.0, 1.0)
    fall = np.clip((end - xi) / period, 0.0, 1.0)
    return np.sin(0.5 * math.pi * rise) ** 2 * np.sin(0.5 * math.pi * fall) ** 2


def scene(config, mach=0.1, frequency=340.0, amplitude=1.0, c0=340.0, rho0=1.2, periods=12.0, ppw=60.0,
          tone=True, gradient=True) -> FieldScene:
    """The scene at the spacing of ``config``; ``tone=False``: the same wall without the incident train (the
    wall's own wave, subtracted by :func:`run_pair`)."""
    mach = check_mach(mach)
    for name, value in (("frequency", frequency), ("amplitude", amplitude), ("c0", c0), ("rho0", rho0),
                        ("periods", periods), ("ppw", ppw)):
        validation.positive(name, value)
    if periods < 4:
        raise ConfigError("periods", f"must be >= 4 (two ends and a flat part to measure), got {periods:g}")
    lam, period, dx = c0 / frequency, 1.0 / frequency, config.dx
    x0 = 0.0  # the wall at t = 0
    front = x0 - GAP * lam  # the train's front at t = 0
    tail = front - periods * lam
    x_ref = tail - MARGIN * lam  # the reflected probe, beyond the tail
    x_inc = 0.5 * (front + tail)
    v = mach * c0
    wall = MovingWall(x0, "high", LineMotion(v), gradient=bool(gradient))
    # the reflected train's tail passes the reflected probe at t_end - one period
    tau_tail = (x0 - tail) / (c0 * (1.0 - mach))
    t_end = tau_tail + (x0 + v * tau_tail - x_ref) / c0 + period
    lo = x_ref - MARGIN * lam
    radius = get_kernel(config.kernel).radius(config.h_ratio * dx)
    hi = x0 + max(v * t_end, 0.0) + 2.0 * radius + 8.0 * dx + 0.5 * lam
    box = Box((lo - LAYER * lam,), (hi,), (False,))
    layer = Layer(lo, LAYER * lam, "low")
    xi_start, xi_end = -front / c0, -tail / c0  # the train in ξ = t - x/c0
    probes = np.array([[x_ref], [x_inc]])
    params = dict(mach=mach, frequency_hz=frequency, amplitude=amplitude, c0=c0, rho0=rho0, periods=periods, ppw=ppw,
                  dx=dx, wavelength=lam, wall_velocity=v, x_wall0=x0, train=[tail, front], probe_names=list(PROBES),
                  probe_positions=probes[:, 0].tolist(), t_end=t_end, tone=bool(tone), gradient=bool(gradient),
                  xi_train=[xi_start, xi_end])
    incident = incident_wave(params)
    # the initial train's wavenumber: the scheme's own for f (ω = k c(k)), so that it is heard at f
    k_s = scheme_wavenumber(2.0 * math.pi * frequency, c0, config)
    params["wavenumber_scheme"] = k_s

    def initial(x):
        xs = x[:, 0]
        p = amplitude * window(-xs / c0, xi_start, xi_end, period) * np.sin(k_s * (front - xs))
        p = p if tone else np.zeros(x.shape[0])
        p = np.where(x[:, 0] < x0, p, 0.0)
        return p, (p / (rho0 * c0))[:, None]

    def nowhere(x):
        return np.zeros(x.shape[0], dtype=bool)

    def exact(x, t, sim):
        return np.full(x.shape[0], np.nan), None

    return FieldScene(name=NAME, box=box, medium=Medium(c0, rho0), t_end=t_end, p_ref=amplitude, exact=exact,
                    initial=initial, region=nowhere, region_name="none: the probes' records are measured",
                    params=params, figure=lambda result, path: figure(result, path), walls=[wall], layers=[layer],
                    absorber="damping", probes=probes, probe_interval=1, probe_method="nearest")


def incident_wave(params):
    """p_i(ξ), ξ = t - x/c0, Pa: the scene's incident train (module doc)."""
    amplitude, frequency = params["amplitude"], params["frequency_hz"]
    xi_start, xi_end = params["xi_train"]

    def incident(xi):
        return amplitude * window(xi, xi_start, xi_end, 1.0 / frequency) * np.sin(
            2.0 * math.pi * frequency * (np.asarray(xi) - xi_start))
    return incident


def flat_part(t, wall, x, params, c0):
    """The times at ``x`` when the exact reflected train's flat part passes (one period in from each end)."""
    xi0, xi1 = params["xi_train"]
    period = 1.0 / params["frequency_hz"]
    # reflected wave at (x, t) carries ξ = τ - X(τ)/c0 with τ + X(τ)/c0 = t + x/c0 (constant V: closed form)
    m, x0 = params["mach"], params["x_wall0"]
    tau = (t + (x - x0) / c0) / (1.0 + m)
    xi = tau - (x0 + m * c0 * tau) / c0
    return (xi > xi0 + 2.0 * period) & (xi < xi1 - 2.0 * period)


def scheme_speed(c0, config):
    """c(k), m/s: the scheme's long-wave phase speed c0 M1 (1 - β (kh)²)(1 + CFL² (kh)²/24) (docs/accuracy.md §3)."""
    dispersion = leading_dispersion(get_kernel(config.kernel), config.h_ratio, config.correction)
    h, cfl = config.h_ratio * config.dx, config.cfl
    return lambda k: c0 * dispersion["m1"] * (1.0 - dispersion["beta"] * (k * h) ** 2) * (
        1.0 + cfl**2 * (k * h) ** 2 / 24.0)


def scheme_wavenumber(omega, c0, config) -> float:
    """k with ω = k c(k) (fixed point), 1/m."""
    c, k = scheme_speed(c0, config), omega / c0
    for _ in range(200):
        k = omega / c(k)
    return float(k)


def scheme_reflected_frequency(frequency, mach, c0, config) -> float:
    """ω - k_i V = ω_r + k_r V with k = ω / c(k), c the scheme's phase speed (:func:`scheme_speed`): the
    reflected frequency the scheme's dispersion alone makes of the moving mirror, Hz."""
    c = scheme_speed(c0, config)
    omega, v = 2.0 * math.pi * frequency, mach * c0
    k = scheme_wavenumber(omega, c0, config)
    big = omega - k * v
    kr = big / (c0 + v)
    for _ in range(200):
        kr = big / (c(kr) + v)
    return float((big - kr * v) / (2.0 * math.pi))


def pair_metrics(result, still) -> dict:
    """The reflected and incident tones at the probes: run with the tone minus run without (module doc)."""
    prm = result.scene.params
    c0, rho0, f, amp = prm["c0"], prm["rho0"], prm["frequency_hz"], prm["amplitude"]
    rec, rec0 = result.probes, still.probes
    t = np.asarray(rec.t)
    dp = np.asarray(rec.p) - np.asarray(rec0.p)
    du = (np.asarray(rec.u) - np.asarray(rec0.u))[:, :, 0]
    left = 0.5 * (dp - rho0 * c0 * du)
    right = 0.5 * (dp + rho0 * c0 * du)
    wall = result.scene.walls[0]
    x_ref, x_inc = float(rec.positions[0, 0]), float(rec.positions[1, 0])
    incident = incident_wave(prm)
    span = result.scene.box.hi[0] - result.scene.box.lo[0]
    pr_exact = np.array([piston.reflected_pressure(np.array([x_ref]), ti, wall, incident, c0, span)[0] for ti in t])
    flat = flat_part(t, wall, x_ref, prm, c0)
    f_ref, _, _ = zero_crossing_frequency(t[flat], left[flat, 0])
    inc_win = (t > 0.0) & (t < (x_inc - prm["train"][0]) / c0 - 1.0 / f)  # until its tapered end reaches x_inc
    f_inc, _, _ = zero_crossing_frequency(t[inc_win], right[inc_win, 1])
    f_exact = piston.reflected_frequency(f, prm["mach"])
    f_scheme = scheme_reflected_frequency(f, prm["mach"], c0, result.config)
    passage = np.abs(pr_exact) > 0.0
    return dict(
        mach=prm["mach"], frequency_hz=f, f_incident_hz=f_inc, f_reflected_hz=f_ref, f_reflected_exact_hz=f_exact,
        f_error_rel=abs(f_ref - f_exact) / f_exact, f_scheme_hz=f_scheme,
        f_scheme_error_rel=abs(f_ref - f_scheme) / f_scheme, f_ratio=f_ref / f_inc,
        f_ratio_exact=(1.0 - prm["mach"]) / (1.0 + prm["mach"]),
        amplitude_ratio=float(np.sqrt(np.mean(left[flat, 0] ** 2) / np.mean(pr_exact[flat] ** 2))),
        amplitude_ratio_exact=1.0,
        rms_error_rel=float(  # the train starts with the scheme's k: its phase drifts from the exact one's
            np.sqrt(np.mean((left[passage, 0] - pr_exact[passage]) ** 2)) / amp),
        incident_leak_rel=float(np.max(np.abs(right[flat, 0])) / amp),
        exact="the moving mirror: p_r = p_i(τ - X(τ)/c0), τ + X(τ)/c0 = t + x/c0; f_r = f (1 - M)/(1 + M), "
              "pressure amplitude factor 1")


def run_pair(sc: FieldScene, config):
    """The scene with the tone and without it (the wall's own wave); metrics from their difference."""
    result = field_scene.run_field_scene(sc, config)
    if result.status != "ok":
        return result
    kw = {k: sc.params[k] for k in ("mach", "amplitude", "c0", "rho0", "periods", "ppw", "gradient")}
    still = field_scene.run_field_scene(scene(config, frequency=sc.params["frequency_hz"], tone=False, **kw), config)
    result.metrics.update(pair_metrics(result, still))
    result.metrics["timing"]["still_run_s"] = still.metrics["timing"].get("stepping_s")
    result.probes_without_tone = still.probes  # the figure's
    return result


def _scene_keywords(kw: dict) -> dict:
    return {k: kw[k] for k in SCENE_KEYS}


def method_defaults_of(kw: dict) -> dict:
    kw = dict(DEFAULTS, **{k: v for k, v in kw.items() if k in DEFAULTS})
    mach = check_mach(kw["mach"])
    return dict(METHOD_DEFAULTS, dx=spacing(mach, validation.positive("frequency", kw["frequency"]),
                                            validation.positive("c0", kw["c0"]), kw["ppw"]))


def run(preset: str = None, **kwargs):
    """Run from Python (scene parameters or SolverConfig fields as keywords); dx from ppw as on the command line."""
    scene_kw, config = field_scene.run_config(NAME, DEFAULTS, kwargs, method_defaults_of, preset, 1)
    return run_pair(scene(config, **_scene_keywords(dict(DEFAULTS, **scene_kw))), config)


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    add_float(g, "--mach", DEFAULTS["mach"], f"the wall's Mach number V / c0: > 0 recedes, < 0 approaches, |M| <= "
              f"{MAX_MACH:g}")
    add_float(g, "--frequency", DEFAULTS["frequency"], "the incident tone's frequency f, Hz")
    add_float(g, "--amplitude", DEFAULTS["amplitude"], "its pressure amplitude A, Pa")
    add_float(g, "--c0", DEFAULTS["c0"], "sound speed, m/s")
    add_float(g, "--rho0", DEFAULTS["rho0"], "density, kg/m^3")
    add_float(g, "--periods", DEFAULTS["periods"], "the train's length, periods")
    add_float(g, "--ppw", DEFAULTS["ppw"], "points per wavelength of the shorter wave (sets dx)")
    g.add_argument("--even-ghosts", dest="gradient", action="store_false",
                   help="continue δρ evenly across the wall (∂p/∂n = 0, as a fixed wall) instead of with its gradient")


def build(args, config) -> FieldScene:
    return scene(config, args.mach, args.frequency, args.amplitude, args.c0, args.rho0, args.periods, args.ppw,
                 gradient=args.gradient)


def method_defaults(args) -> dict:
    return method_defaults_of(vars(args))


def figure(result, path) -> None:
    """(a) the reflected wave at the reflected probe against the exact moving mirror; (b) its spectrum and the
    incident's, with the exact lines f and f (1 - M)/(1 + M)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm, m = result.scene.params, result.metrics
    still = getattr(result, "probes_without_tone", None)
    if still is None:
        return
    c0, rho0 = prm["c0"], prm["rho0"]
    t = np.asarray(result.probes.t)
    dp = np.asarray(result.probes.p) - np.asarray(still.p)
    du = (np.asarray(result.probes.u) - np.asarray(still.u))[:, :, 0]
    left, right = 0.5 * (dp - rho0 * c0 * du), 0.5 * (dp + rho0 * c0 * du)
    fig, ax = plt.subplots(1, 2, figsize=(14, 5))
    ax[0].plot(t * 1e3, left[:, 0], "C0-", lw=1.0, label="reflected (p - ρ0 c0 u)/2, SPH")
    ax[0].plot(t * 1e3, right[:, 1], "C2-", lw=0.8, alpha=0.7, label="incident (p + ρ0 c0 u)/2 at the incident probe")
    ax[0].set_xlabel("t (ms)")
    ax[0].set_ylabel("p (Pa)")
    ax[0].set_title(f"(a) M = {prm['mach']:g}: amplitude ratio {m.get('amplitude_ratio', float('nan')):.4f} "
                    f"(exact 1), rms error {m.get('rms_error_rel', float('nan')):.2e} A", fontsize=10)
    ax[0].legend(fontsize=8)
    f = prm["frequency_hz"]
    ff, a = spectrum(t, left[:, 0], 2.5 * f)
    ax[1].plot(ff, a / a.max(), "C0-", label=f"reflected: {m.get('f_reflected_hz', float('nan')):.3f} Hz")
    ff, a = spectrum(t, right[:, 1], 2.5 * f)
    ax[1].plot(ff, a / a.max(), "C2-", label=f"incident: {m.get('f_incident_hz', float('nan')):.3f} Hz")
    ax[1].axvline(m.get("f_reflected_exact_hz", f), color="k", ls="--", lw=1.0, label="exact f (1 - M)/(1 + M)")
    ax[1].axvline(f, color="k", ls=":", lw=1.0, label="f")
    ax[1].set_xlabel("frequency (Hz)")
    ax[1].set_ylabel("|P(f)| / max")
    ax[1].set_title("(b) spectra at the probes", fontsize=10)
    ax[1].legend(fontsize=8)
    fig.suptitle(f"a tone on a moving rigid wall, f = {f:g} Hz, dx = {prm['dx']:.4g} m")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def method_table() -> dict:
    return {"1D": dict(METHOD_DEFAULTS, dx=DX_HELP)}


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field",
                    method_defaults=method_defaults, runner=run_pair, method_table=method_table(), **kw)


if __name__ == "__main__":
    sys.exit(main())
