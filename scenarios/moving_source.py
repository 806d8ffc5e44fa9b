"""A harmonic monopole moving along x at Mach M through free space: the Doppler shift ahead, behind and off the line.

The source Q(t) = Q0 R(t) sin(2π f t) (R: a raised-cosine start over ``--ramp`` periods) moves at
V = M c0 along +x (model/source_paths.LinePath) from x = -L/2 to +L/2, L = M c0 t_end, its injection
weights following it on the device (solver/moving_sources.py). The box is open and closed on every side
by the split-field PML (``--layer`` wavelengths λ = c0 / f thick) whose inner faces lie ``--distance``
wavelengths plus a margin beyond the probes. Three probes (the nearest particle's values every step):
``ahead`` on the line of motion ``--distance`` λ beyond the path's end (θ = 0), ``behind`` as far behind its
start (θ = 180°), ``off`` ``--distance`` λ off the line abreast of the path's middle (θ sweeping about 90°).

Exact (physics/moving_monopole.py). The received frequency: f / (1 - M cos θ) at the emission angle θ —
f / (1 - M) ahead, f / (1 + M) behind; over a window [t0, t1] its mean is f (τ(t1) - τ(t0)) / (t1 - t0),
τ the emission time, exact in 2D and 3D (``f_exact_hz``; the on-line probes' is f / (1 ∓ M) itself). In 3D the
field too: the moving monopole's retarded-time closed form, summed over the distribution the solver injects
(each particle's share V_i ŵ_i of Q at X(0), translated with the source: a rigidly moving smoothed monopole).

The measurement, over each probe's valid window (from the arrival of what the source emitted one period after
its ramp to t_end): ``f_measured_hz`` from the upward zero crossings of p (linear interpolation between samples:
the number of periods between the first and the last over the time between them), ``f_exact_hz`` the exact mean
received frequency over that same interval; on the line ``f_scheme_hz``, what the scheme's own phase speed
c0 (1 - b (k h)²) (docs/accuracy.md §3) makes of f / (1 ∓ M) (:func:`scheme_received_frequency`); ``f_peak_hz`` the peak of the Hann-windowed spectrum (the figure's);
3D: ``rms_error_rel`` = rms over the probes and windows of p - p_exact over the rms of p_exact, and per probe
``amplitude_ratio`` (rms p / rms p_exact).

Defaults: c0 = 340 m/s, rho0 = 1.2 kg/m^3, f = 340 Hz (λ = 1 m), Q0 = 1e-3 m^d/s, M = 0.3, 12 periods,
dx = λ (1 - M) / ``--ppw`` (20 points per wavelength of the shortest received wave, ahead), PML 1 λ, probes 1 λ
out. The method: cubic spline, h = 1.3 dx, gradient correction, linear rates, Antuono's density diffusion
δ = 0.1, CFL 1.0 (as the cylinder's scene in its PML box); the source spread over h_s = 2 dx.

    python -m scenarios.moving_source --dim 2 --mach 0.3 --out results/moving_source_2d
"""

from __future__ import annotations

import math
import sys

import numpy as np

from warp_acoustics import cli, validation
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.boundaries import Layer, Profile
from warp_acoustics.model.config import Medium
from warp_acoustics.model.geometry import Box
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.model.source_paths import MAX_MACH, LinePath
from warp_acoustics.physics import moving_monopole as mm
from warp_acoustics.physics.accuracy import leading_dispersion
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.scenes import field_scene
from warp_acoustics.scenes.field_scene import FieldScene, add_float

NAME = "moving_source"
DEFAULTS = dict(dim=2, mach=0.3, frequency=340.0, amplitude=1e-3, c0=340.0, rho0=1.2, periods=12.0, t_end=None,
                ramp=2.0, distance=1.0, layer=1.0, ppw=20.0)
SCENE_KEYS = tuple(DEFAULTS)
METHOD_DEFAULTS = dict(h_ratio=1.3, correction="kgc", formulation="linear", diffusion=0.1, diffusion_form="antuono",
                       cfl=1.0)
SOURCE_H_RATIO = 2.0
#: the margin between a probe and the layer, wavelengths
MARGIN = 0.25
PROBES = ("ahead", "behind", "off")
DX_HELP = "λ (1 - M) / ppw: --ppw points per wavelength of the shortest received wave"


def spacing(mach, frequency, c0, ppw) -> float:
    """dx = c0 (1 - M) / (f ppw), m: ``ppw`` points per wavelength of the wave received ahead."""
    return c0 * (1.0 - mach) / (frequency * validation.positive("ppw", ppw))


def check_mach(mach) -> float:
    mach = validation.finite("mach", mach)
    if mach >= 1.0:
        raise ConfigError("mach", f"a source at Mach {mach:g} outruns its sound (no subsonic retarded-time solution); "
                          f"allowed: 0 <= mach <= {MAX_MACH:g}")
    if not 0.0 <= mach <= MAX_MACH:
        raise ConfigError("mach", f"allowed: 0 <= mach <= {MAX_MACH:g}, got {mach:g}")
    return mach


def scene(config, dim=2, mach=0.3, frequency=340.0, amplitude=1e-3, c0=340.0, rho0=1.2, periods=12.0, t_end=None,
          ramp=2.0, distance=1.0, layer=1.0, ppw=20.0) -> FieldScene:
    """The scene at the spacing of ``config``; frequency Hz, c0 m/s, ``distance``, ``layer`` in wavelengths c0 / f,
    ``periods``, ``ramp`` in periods 1 / f (``t_end`` s, where given, replaces ``periods``)."""
    if dim not in (2, 3):
        raise ConfigError("dim", f"must be 2 or 3, got {dim!r}")
    mach = check_mach(mach)
    for name, value in (("frequency", frequency), ("amplitude", amplitude), ("c0", c0), ("rho0", rho0),
                        ("periods", periods), ("distance", distance), ("layer", layer)):
        validation.positive(name, value)
    validation.non_negative("ramp", ramp)
    if t_end is not None:
        periods = validation.positive("t_end", t_end) * frequency
    t_end = periods / frequency
    lam = c0 / frequency
    travel = mach * c0 * t_end
    start = np.zeros(dim)
    start[0] = -0.5 * travel
    velocity = np.zeros(dim)
    velocity[0] = mach * c0
    src = PointSource(tuple(start), amplitude, "harmonic", frequency, ramp=ramp,
                      path=LinePath(velocity) if mach > 0.0 else None)
    d = distance * lam
    probes = np.zeros((3, dim))
    probes[0, 0], probes[1, 0], probes[2, 1] = 0.5 * travel + d, -0.5 * travel - d, d
    half = np.full(dim, d + MARGIN * lam)
    half[0] += 0.5 * travel
    thick = layer * lam
    box = Box(tuple(-half - thick), tuple(half + thick), (False,) * dim)
    profile = Profile()
    layers = [Layer(float(half[a]), thick, "high", profile, a) for a in range(dim)] + \
             [Layer(float(-half[a]), thick, "low", profile, a) for a in range(dim)]
    windows = valid_windows(probes, src, c0, t_end)
    params = dict(dim=dim, mach=mach, frequency_hz=frequency, amplitude=amplitude, c0=c0, rho0=rho0, periods=periods,
                  t_end=t_end, ramp=ramp, distance=distance, layer=layer, ppw=ppw, dx=config.dx, wavelength=lam,
                  travel=travel, start=start.tolist(), velocity=velocity.tolist(), probe_names=list(PROBES),
                  probe_positions=probes.tolist(), windows=windows.tolist(), source_h_ratio=SOURCE_H_RATIO)

    def nowhere(x):
        return np.zeros(x.shape[0], dtype=bool)

    def exact(x, t, sim):  # the snapshot's field is not measured: the probes are (probe_metrics)
        return np.full(x.shape[0], np.nan), None

    return FieldScene(name=NAME, box=box, medium=Medium(c0, rho0), t_end=t_end, p_ref=1.0, exact=exact,
                      sources=[src], region=nowhere, region_name="none: the probes' records are measured",
                      params=params, figure=lambda result, path: figure(result, path), layers=layers, absorber="pml",
                      probes=probes, probe_interval=1, probe_method="nearest", source_h_ratio=SOURCE_H_RATIO)


def valid_windows(probes, source: PointSource, c0: float, t_end: float) -> np.ndarray:
    """(P, 2) s: each probe's valid window, from the arrival of what was emitted one period after the ramp
    (τ = T_r + 1/f) to t_end; ConfigError naming ``periods`` where a window holds fewer than 3 received periods."""
    t = np.linspace(0.0, t_end, 4001)
    tau = mm.emission_time(probes, t, source, c0)
    first = source.ramp_time + 1.0 / source.frequency
    out = np.zeros((len(probes), 2))
    for k in range(len(probes)):
        late = np.nonzero(tau[k] >= first)[0]
        if late.size == 0 or (tau[k, -1] - first) * source.frequency < 3.0:
            raise ConfigError("periods", f"the run is too short: probe {PROBES[k]} hears fewer than 3 periods of the "
                              f"steady tone before t_end; run longer (periods or t_end)")
        out[k] = t[late[0]], t_end
    return out


def zero_crossing_frequency(t, p) -> tuple:
    """(f Hz, t_first s, t_last s): the upward zero crossings of p(t) (linear interpolation), (n - 1) periods over
    the time from the first to the last; NaN where there are fewer than 3."""
    t, p = np.asarray(t, dtype=np.float64), np.asarray(p, dtype=np.float64)
    k = np.nonzero((p[:-1] < 0.0) & (p[1:] >= 0.0))[0]
    if k.size < 3:
        return float("nan"), float("nan"), float("nan")
    tc = t[k] - p[k] * (t[k + 1] - t[k]) / (p[k + 1] - p[k])
    return float((tc.size - 1) / (tc[-1] - tc[0])), float(tc[0]), float(tc[-1])


def spectrum(t, p, f_max: float, n: int = 4000) -> tuple:
    """(f (n,) Hz, |P(f)| (n,)): the Hann-windowed DTFT of p(t) on 0 < f <= f_max."""
    t, p = np.asarray(t), np.asarray(p)
    w = np.hanning(t.size)
    f = np.linspace(f_max / n, f_max, n)
    amp = np.abs(np.exp(-2j * np.pi * np.outer(f, t - t[0])) @ (w * (p - np.mean(p))))
    return f, amp


def peak_frequency(t, p, f_guess: float) -> float:
    """The spectrum's peak near ``f_guess`` (within a factor 2), refined by a parabola through the top three bins."""
    f, a = spectrum(t, p, 2.0 * f_guess, 8000)
    sel = f > 0.5 * f_guess
    i = int(np.argmax(np.where(sel, a, 0.0)))
    if 0 < i < f.size - 1:
        y0, y1, y2 = np.log(a[i - 1:i + 2] + 1e-300)
        shift = 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2)
        return float(f[i] + shift * (f[1] - f[0]))
    return float(f[i])


def scheme_received_frequency(frequency: float, mach: float, ahead: bool, c0: float, h: float, dispersion: dict,
                              cfl: float) -> float:
    """The frequency the scheme itself should hear on the line of motion, Hz: the Doppler condition
    ω_r = ω ± k V (ahead +, behind -) with the scheme's long-wave phase speed
    c(k) = c0 M1 (1 - β (k h)²) (1 + CFL² (k h)² / 24) (docs/accuracy.md §3; ``dispersion``:
    physics.accuracy.leading_dispersion's m1 and beta) in place of c0, solved for k by fixed point:
    the received frequency's error that the scheme's phase-speed error alone explains."""
    omega, v = 2.0 * math.pi * frequency, mach * c0 * (1.0 if ahead else -1.0)
    k = omega / (c0 - v)
    for _ in range(200):
        kh2 = (k * h) ** 2
        speed = c0 * dispersion["m1"] * (1.0 - dispersion["beta"] * kh2) * (1.0 + cfl**2 * kh2 / 24.0)
        k = omega / (speed - v)
    return float((omega + k * v) / (2.0 * math.pi))


def distributed_source(result, source: PointSource) -> list:
    """The moving source as the solver injects it: one moving monopole per particle of its start distribution
    (``result.source_weights``), at x_i with Q0 V_i ŵ_i (equal volumes: Q0 ŵ_i / Σ ŵ) and the source's velocity
    (a rigidly moving smoothed monopole)."""
    idx, w = result.source_weights[0]
    x = result.positions
    share = np.asarray(w, dtype=np.float64) / float(np.sum(w))
    return [PointSource(tuple(x[i]), source.amplitude * wi, "harmonic", source.frequency, ramp=source.ramp,
                        path=source.path) for i, wi in zip(idx, share)]


def exact_probe_pressure(virtual, positions, t, rho0, c0) -> np.ndarray:
    """(T, P) Pa: the 3D field of the ``virtual`` moving monopoles at ``positions`` (P, 3) and times t (T,)."""
    out = np.zeros((len(t), len(positions)))
    for s in virtual:
        out += mm.pressure(positions, t, s, rho0, c0).T
    return out


def probe_metrics(result) -> dict:
    """The probes' received frequencies (and in 3D the field's errors) of ``result`` (module doc)."""
    prm, rec = result.scene.params, result.probes
    src = result.scene.sources[0]
    c0, rho0, f, mach = prm["c0"], prm["rho0"], prm["frequency_hz"], prm["mach"]
    pos = np.asarray(rec.positions, dtype=np.float64)
    windows = np.asarray(prm["windows"])
    p_exact = None
    if prm["dim"] == 3 and src.path is not None:
        p_exact = exact_probe_pressure(distributed_source(result, src), pos, rec.t, rho0, c0)
        rec.p_exact = p_exact
    cfg = result.config
    h = cfg.h_ratio * cfg.dx
    dispersion = leading_dispersion(get_kernel(cfg.kernel), cfg.h_ratio, cfg.correction)
    cfl = c0 * result.metrics["dt"] / h
    received, num, den = [], 0.0, 0.0
    t_mid = 0.5 * (windows[:, 0] + windows[:, 1])
    for k, name in enumerate(PROBES):
        sel = (rec.t >= windows[k, 0]) & (rec.t <= windows[k, 1])
        fm, ta, tb = zero_crossing_frequency(rec.t[sel], rec.p[sel, k])
        fe = float(mm.mean_received_frequency(pos[k:k + 1], ta, tb, src, c0)[0]) if math.isfinite(ta) else f
        theta = float(np.degrees(mm.emission_angle(pos[k:k + 1], t_mid[k], src, c0)[0])) if mach > 0 else (
            [0.0, 180.0, 90.0][k])
        row = dict(probe=name, angle_deg=theta, f_measured_hz=fm, f_exact_hz=fe,
                   f_error_rel=abs(fm - fe) / fe if math.isfinite(fm) else float("nan"),
                   f_peak_hz=peak_frequency(rec.t[sel], rec.p[sel, k], fe),
                   f_line_hz=float(mm.received_frequency(f, mach, math.cos(math.radians(theta)))),
                   window_s=[float(windows[k, 0]), float(windows[k, 1])], position=pos[k].tolist())
        if name in ("ahead", "behind"):  # what the scheme's own phase speed predicts (scheme_received_frequency)
            row["f_scheme_hz"] = scheme_received_frequency(f, mach, name == "ahead", c0, h, dispersion, cfl)
            row["f_scheme_error_rel"] = abs(fm - row["f_scheme_hz"]) / row["f_scheme_hz"]
        if p_exact is not None:
            pe = p_exact[sel, k]
            row["f_exact_signal_hz"] = zero_crossing_frequency(rec.t[sel], pe)[0]
            row["amplitude_ratio"] = float(np.sqrt(np.mean(rec.p[sel, k] ** 2) / np.mean(pe**2)))
            row["rms_error_rel"] = float(np.sqrt(np.mean((rec.p[sel, k] - pe) ** 2) / np.mean(pe**2)))
            num += float(np.sum((rec.p[sel, k] - pe) ** 2))
            den += float(np.sum(pe**2))
        received.append(row)
    out = dict(mach=mach, frequency_hz=f, received=received,
               rms_error_rel=float(math.sqrt(num / den)) if den > 0 else float("nan"),
               exact=("3D: the moving monopole's retarded-time closed form over the injected distribution; "
                      "f_exact_hz: f (τ(t1) - τ(t0)) / (t1 - t0) over each probe's zero-crossing interval")
               if prm["dim"] == 3 else "2D: f_exact_hz = f (τ(t1) - τ(t0)) / (t1 - t0), the mean received frequency")
    out["max_error_rel"] = float("nan")
    return out


def run_with_probes(sc: FieldScene, config):
    """Run the scene and measure its probes (the snapshot's field has no exact solution here)."""
    result = field_scene.run_field_scene(sc, config)
    if result.status == "ok":
        result.metrics.update(probe_metrics(result))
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
    scene_kw, config = field_scene.run_config(NAME, DEFAULTS, kwargs, method_defaults_of, preset,
                                              int(kwargs.get("dim", DEFAULTS["dim"])))
    return run_with_probes(scene(config, **_scene_keywords(dict(DEFAULTS, **scene_kw))), config)


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    g.add_argument("--dim", type=int, choices=(2, 3), default=DEFAULTS["dim"], help="2 or 3 (default %(default)s)")
    add_float(g, "--mach", DEFAULTS["mach"], f"the source's Mach number V / c0, 0 <= M <= {MAX_MACH:g}")
    add_float(g, "--frequency", DEFAULTS["frequency"], "the source's frequency f, Hz")
    add_float(g, "--amplitude", DEFAULTS["amplitude"], "volume velocity amplitude Q0, m^d/s")
    add_float(g, "--c0", DEFAULTS["c0"], "sound speed, m/s")
    add_float(g, "--rho0", DEFAULTS["rho0"], "density, kg/m^3")
    add_float(g, "--periods", DEFAULTS["periods"], "run length, periods 1 / f of the source")
    g.add_argument("--t-end", type=float, default=None, help="end time, s (replaces --periods)")
    add_float(g, "--ramp", DEFAULTS["ramp"], "periods of the raised-cosine start")
    add_float(g, "--distance", DEFAULTS["distance"], "wavelengths c0 / f from the path to the probes")
    add_float(g, "--layer", DEFAULTS["layer"], "PML thickness, wavelengths c0 / f")
    add_float(g, "--ppw", DEFAULTS["ppw"], "points per wavelength of the shortest received wave (sets dx)")


def build(args, config) -> FieldScene:
    return scene(config, args.dim, args.mach, args.frequency, args.amplitude, args.c0, args.rho0, args.periods,
                 args.t_end, args.ramp, args.distance, args.layer, args.ppw)


def method_defaults(args) -> dict:
    return method_defaults_of(vars(args))


def figure(result, path) -> None:
    """(a) p on the plane of motion at t_end with the source's path and the probes: the fronts bunched ahead;
    (b) the probes' received spectra with the exact Doppler lines f / (1 - M cos θ)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm, m = result.scene.params, result.metrics
    x, p = result.positions, result.p
    dx = prm["dx"]
    sel = np.ones(x.shape[0], dtype=bool) if prm["dim"] == 2 else np.abs(x[:, 2]) < 0.5 * dx
    fig, ax = plt.subplots(1, 2, figsize=(14, 5.2))
    lim = float(np.percentile(np.abs(p[sel]), 99.5)) or 1.0
    sc = ax[0].scatter(x[sel, 0], x[sel, 1], c=p[sel], s=2.0, cmap="RdBu_r", vmin=-lim, vmax=lim, lw=0)
    fig.colorbar(sc, ax=ax[0], label="p (Pa)")
    start, travel = np.asarray(prm["start"]), prm["travel"]
    ax[0].plot([start[0], start[0] + travel], [0.0, 0.0], "k-", lw=1.5, label="source path")
    ax[0].plot([start[0] + travel], [0.0], "k>", ms=8, label="source at t_end")
    pp = np.asarray(prm["probe_positions"])
    ax[0].plot(pp[:, 0], pp[:, 1], "ks", mfc="none", ms=7, label="probes")
    for k, name in enumerate(PROBES):
        ax[0].annotate(name, pp[k, :2], textcoords="offset points", xytext=(5, 5))
    hx, hy = float(result.scene.layers[0].start), float(result.scene.layers[1].start)
    ax[0].add_patch(plt.Rectangle((-hx, -hy), 2 * hx, 2 * hy, fill=False, ls="--", color="grey",
                                  label="PML's inner faces"))
    ax[0].set_aspect("equal")
    ax[0].set_xlabel("x (m)")
    ax[0].set_ylabel("y (m)")
    ax[0].set_title(f"(a) p at t = {result.t:.4g} s ({prm['dim']}D, M = {prm['mach']:g}): fronts bunched ahead")
    ax[0].legend(loc="lower left", fontsize=8)
    rec = result.probes
    colours = ("tab:red", "tab:blue", "tab:green")
    f = prm["frequency_hz"]
    for k, row in enumerate(m.get("received", [])):
        w = row["window_s"]
        s = (rec.t >= w[0]) & (rec.t <= w[1])
        ff, a = spectrum(rec.t[s], rec.p[s, k], 2.2 * f)
        ax[1].plot(ff, a / a.max(), color=colours[k], label=f"{row['probe']} (θ = {row['angle_deg']:.0f}°): "
                   f"measured {row['f_measured_hz']:.2f} Hz")
        ax[1].axvline(row["f_exact_hz"], color=colours[k], ls="--", lw=1.0)
    ax[1].axvline(f, color="k", ls=":", lw=1.0, label=f"emitted f = {f:g} Hz")
    ax[1].set_xlabel("frequency (Hz)")
    ax[1].set_ylabel("|P(f)| / max (Hann window over the valid window)")
    err = m.get("rms_error_rel", float("nan"))
    extra = f"; 3D rms error of p at the probes {err:.2e}" if math.isfinite(err) else ""
    ax[1].set_title("(b) received spectra; dashed: exact f / (1 - M cos θ)" + extra, fontsize=10)
    ax[1].legend(fontsize=8)
    fig.suptitle(f"moving monopole, M = {prm['mach']:g}, f = {f:g} Hz, dx = {dx:.4g} m, PML around")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def method_table() -> dict:
    return {"2D": dict(METHOD_DEFAULTS, dx=DX_HELP), "3D": dict(METHOD_DEFAULTS, dx=DX_HELP)}


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field",
                    method_defaults=method_defaults, runner=run_with_probes, method_table=method_table(), **kw)


if __name__ == "__main__":
    sys.exit(main())
