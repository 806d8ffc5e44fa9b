"""A harmonic plane wave on a rigid circular cylinder in free space: the scattered field on the ring r = 1.5 a.

Exact (physics/scattering.py): the incident p0 e^{i(k x - ω t)} scatters
p_s = -p0 Σ ε_n i^n J'_n(ka)/H'_n(ka) H^(1)_n(kr) cos nθ (ε_0 = 1, ε_n = 2).

The run. The cylinder of radius a sits at the origin of an open square box, closed on its four
sides by the split-field PML (model/boundaries.py Layer, ``--layer`` wavelengths thick) whose inner
faces lie ``--margin`` wavelengths beyond the ring r = 1.5 a. The fluid is the box's square
lattice (dx = λ / ``--ppw``) less the cylinder (model/obstacles.py); the cylinder's surface is a
rigid interpolated-ghost wall (model/filling.py, ``mirror``: first-order MLS at each ghost's
mirror point across the local surface, Marrone et al. 2011; ``--ghost-order 2`` quadratic MLS).

The incident wave: the scattered-field formulation (model/incidence.py). The solver carries the
scattered field alone, from rest; the exact incident wave enters only through the wall's ghosts,
which hold the ghost of the *total* field minus the incident wave there (b_g(t) = Re(B_g e^{-iωt}) R(t),
R a C^2 ramp over ``--ramp`` periods). Why: the scattered field is outgoing, so the PML takes it out of the box
whatever its direction, while a total field would need the plane wave driven in and let out on
opposite faces of the box; and the incident wave is exact, so its dispersion in the scheme has no
share in the result. The run without the cylinder (the same particles, the hole filled, no ghosts,
no drive) is at rest, so the run with it is the difference of the two: the scattered field.

The measurement. 64 probes on r = 1.5 a record p every step, each the particle nearest its point of
the ring (within dx / sqrt 2 of it; the exact field is evaluated where that particle is, so that no
interpolation's smoothing enters the error); over the last ``--fit`` periods of the ``--periods`` run
a least-squares fit p(t) = A cos ωt + B sin ωt + C gives each probe's complex amplitude P = A + iB
(Re(P e^{-iωt}) = A cos ωt + B sin ωt), its amplitude and phase. metrics.json: ``rms_error_rel`` =
sqrt(mean_k |P_k - p_s(r_k, θ_k)|^2) / p0 on the ring; ``amplitude_error_rel`` and ``phase_error_rad`` (rms of |P| - |p_s| over p0, and of the phase
difference); ``scattered_rms_rel`` sqrt(mean |p_s|^2) / p0 on the ring (the scale); ``steady_drift_rel``
the rms change of P between the last two windows of ``--fit`` periods over p0 (how steady the field is);
``max_error_rel`` max_k |P_k - p_s| / p0; ``field_rms_error_rel`` (and ``field_max_error_rel``) the snapshot's error at t_end over the annulus a <= r <= W inside the
layers against Re(p_s e^{-iωt_end}), relative to p0.

The method's defaults: cubic spline, h = 1.3 dx, gradient correction, linear rates, Antuono's density
diffusion δ = 0.1, as the disc room (scenarios/disc_room.py), but CFL 1.0: with the PML around the
box the disc room's CFL 1.4 (and 1.2) grew unstable within the run (docs/shaped_domains.md).

    python -m scenarios.cylinder_scattering --radius 0.1 --ka 2 --ppw 30 --out results/cylinder_scattering
"""

from __future__ import annotations

import math
import sys

import numpy as np

from warp_acoustics import cli, validation
from warp_acoustics.errors import ConfigError, SimulationDiverged, SimulationInterrupted
from warp_acoustics.model import filling, incidence, obstacles
from warp_acoustics.model.boundaries import Layer, Profile
from warp_acoustics.model.config import Medium
from warp_acoustics.model.geometry import Box, ParticleSet
from warp_acoustics.physics import scattering
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.scenes import field_scene
from warp_acoustics.scenes.field_scene import FieldScene, add_float

NAME = "cylinder_scattering"
RING = 1.5
N_RING = 64
#: the least margin between the ring and the layer, wavelengths
MIN_MARGIN = 0.25
DEFAULTS = dict(radius=0.1, ka=2.0, ppw=30.0, c0=340.0, rho0=1.2, amplitude=1.0, margin=0.5, layer=1.5,
                periods=12.0, ramp=2.0, fit=3.0, ghost_order=1)
#: the method (module doc)
METHOD_DEFAULTS = dict(h_ratio=1.3, correction="kgc", formulation="linear", diffusion=0.1, diffusion_form="antuono",
                       cfl=1.0)
DX_HELP = "λ / ppw: --ppw points per wavelength of the incident wave (λ = 2π a / ka)"


def wavelength(radius: float, ka: float) -> float:
    """λ = 2π a / (k a), m."""
    return 2.0 * math.pi * validation.positive("radius", radius) / validation.positive("ka", ka)


def ring_positions(radius: float) -> tuple:
    """(positions (64, 2) m, angles (64,) rad from +x) of the probes on r = 1.5 a."""
    theta = 2.0 * np.pi * np.arange(N_RING) / N_RING
    return RING * radius * np.stack([np.cos(theta), np.sin(theta)], 1), theta


def scene(config, radius=0.1, ka=2.0, ppw=30.0, c0=340.0, rho0=1.2, amplitude=1.0, margin=0.5, layer=1.5,
          periods=12.0, ramp=2.0, fit=3.0, ghost_order=1) -> FieldScene:
    """The scattering scene at the spacing and kernel of ``config`` (a SolverConfig); lengths m, c0 m/s;
    ``margin``, ``layer`` in wavelengths, ``periods``, ``ramp``, ``fit`` in periods of the wave; ``ghost_order`` the
    wall's MLS order (1 or 2, model/filling.py)."""
    for name, value in (("radius", radius), ("ka", ka), ("ppw", ppw), ("c0", c0), ("rho0", rho0),
                        ("amplitude", amplitude), ("layer", layer), ("periods", periods), ("fit", fit)):
        validation.positive(name, value)
    validation.non_negative("ramp", ramp)
    lam = wavelength(radius, ka)
    if margin < MIN_MARGIN:
        raise ConfigError("margin", f"the box is too small: the layer must lie at least {MIN_MARGIN:g} wavelength "
                          f"beyond the ring r = {RING:g} a (where the scattered wave's near field has faded), "
                          f"got {margin:g}")
    if ramp + 2 * fit > periods:
        raise ConfigError("periods", f"must hold the ramp ({ramp:g}) and two fit windows (2 x {fit:g}) of the "
                          f"steady field: at least {ramp + 2 * fit:g} periods, got {periods:g}")
    kern = get_kernel(config.kernel)
    h = config.h_ratio * config.dx
    support = kern.radius(h)
    half = RING * radius + margin * lam                       # the inner faces of the layers
    thick = layer * lam
    edge = half + thick
    cyl = obstacles.DiscObstacle((0.0, 0.0), radius, (-edge, -edge), (edge, edge))
    cyl.check_thickness(support, "radius")
    fill = obstacles.fill_around(cyl, config.dx, support)
    wall = filling.ghost_wall(fill, "rigid", kern, h, model="mirror", order=ghost_order)
    freq = ka * c0 / (2.0 * math.pi * radius)
    wave = incidence.PlaneWave(amplitude, freq, c0, rho0)
    wall = incidence.scattered_field_wall(wall, fill.x, wave, surface=2.0 * math.pi * radius, ramp_s=ramp / freq)
    lo, hi = fill.x.min(axis=0), fill.x.max(axis=0)
    box = Box(tuple(lo), tuple(hi), (False, False))
    particles = ParticleSet(fill.x, fill.volume, box, None, config.dx)
    profile = Profile()
    layers = [Layer(half, float(hi[a]) - half, "high", profile, a) for a in (0, 1)] + \
             [Layer(-half, -half - float(lo[a]), "low", profile, a) for a in (0, 1)]
    probes, _ = ring_positions(radius)
    k = ka / radius

    def annulus(x):
        r = np.linalg.norm(x, axis=1)
        return (r >= radius) & np.all(np.abs(x) <= half, axis=1)

    def exact(x, t, sim):
        p = np.full(x.shape[0], np.nan)
        m = annulus(x)
        r, th = np.linalg.norm(x[m], axis=1), np.arctan2(x[m, 1], x[m, 0])
        ps = scattering.rigid_cylinder_scattered(r, th, ka, radius, amplitude)
        p[m] = np.real(ps * np.exp(-1j * wave.omega * t)) * float(incidence.ramp(t, ramp / freq)[0])
        return p, None

    params = dict(radius=radius, ka=ka, ppw=ppw, c0=c0, rho0=rho0, amplitude=amplitude, margin=margin, layer=layer,
                  periods=periods, ramp=ramp, fit=fit, dx=config.dx, wavelength=lam, k=k, frequency_hz=freq,
                  interior_half_width=half, layer_thickness=thick, n_fluid=int(fill.x.shape[0]),
                  n_ghosts=int(wall.x.shape[0]), ghost_order=ghost_order, ring_radius=RING * radius, n_ring=N_RING,
                  formulation="scattered field (exact incident wave through the wall's ghosts)")
    return FieldScene(name=NAME, box=box, medium=Medium(c0, rho0), t_end=periods / freq, p_ref=amplitude,
                      exact=exact, region=annulus,
                      region_name=f"the annulus a <= r, |x|, |y| <= {half:.4g} m inside the layers",
                      params=params, figure=lambda result, path: figure(result, path), walls=[wall], layers=layers,
                      absorber="pml", probes=probes, probe_interval=1, probe_method="nearest", particles=particles)


def fit_amplitudes(t, p, omega: float, t0: float, t1: float) -> np.ndarray:
    """The complex amplitude P (M,) of each column of ``p`` (T, M) (Pa, at times ``t`` s) over t0 <= t <= t1: the
    least-squares fit p = A cos ωt + B sin ωt + C, P = A + iB."""
    sel = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    ts = t[sel]
    if ts.size < 8:
        raise ConfigError("fit", f"the fit window [{t0:.4g}, {t1:.4g}] s holds {ts.size} samples; need 8 or more")
    m = np.stack([np.cos(omega * ts), np.sin(omega * ts), np.ones_like(ts)], axis=1)
    coef, *_ = np.linalg.lstsq(m, p[sel], rcond=None)
    return coef[0] + 1j * coef[1]


def ring_metrics(result) -> dict:
    """The ring's measurement (module doc) from the probes' record of ``result``."""
    prm, rec = result.scene.params, result.probes
    omega, period = 2.0 * math.pi * prm["frequency_hz"], 1.0 / prm["frequency_hz"]
    t_end = prm["periods"] * period
    w = prm["fit"] * period
    last = fit_amplitudes(rec.t, rec.p, omega, t_end - w, t_end)
    prev = fit_amplitudes(rec.t, rec.p, omega, t_end - 2 * w, t_end - w)
    pos = np.asarray(rec.positions, dtype=np.float64)
    r, theta = np.linalg.norm(pos, axis=1), np.arctan2(pos[:, 1], pos[:, 0])
    ex = scattering.rigid_cylinder_scattered(r, theta, prm["ka"], prm["radius"], prm["amplitude"])
    p0 = prm["amplitude"]
    dphase = np.angle(last / ex)
    return dict(rms_error_rel=float(np.sqrt(np.mean(np.abs(last - ex) ** 2)) / p0),
                max_error_rel=float(np.max(np.abs(last - ex)) / p0),
                amplitude_error_rel=float(np.sqrt(np.mean((np.abs(last) - np.abs(ex)) ** 2)) / p0),
                phase_error_rad=float(np.sqrt(np.mean(dphase**2))),
                scattered_rms_rel=float(np.sqrt(np.mean(np.abs(ex) ** 2)) / p0),
                steady_drift_rel=float(np.sqrt(np.mean(np.abs(last - prev) ** 2)) / p0),
                ring=dict(theta=theta.tolist(), r=r.tolist(), measured_re=last.real.tolist(), measured_im=last.imag.tolist(),
                          exact_re=ex.real.tolist(), exact_im=ex.imag.tolist()))


def _field_errors(result) -> None:
    """The snapshot's errors (over the annulus) under their own names; the ring's are ``rms_error_rel``, NaN until
    measured."""
    result.metrics["field_rms_error_rel"] = result.metrics["rms_error_rel"]
    result.metrics["field_max_error_rel"] = result.metrics["max_error_rel"]
    result.metrics["rms_error_rel"] = result.metrics["max_error_rel"] = float("nan")


def run_with_ring(sc: FieldScene, config):
    try:
        result = field_scene.run_field_scene(sc, config)
    except (SimulationDiverged, SimulationInterrupted) as err:  # the state written has no ring measurement
        if getattr(err, "partial", None) is not None:
            _field_errors(err.partial)
        raise
    _field_errors(result)
    if result.status == "ok":
        result.metrics.update(ring_metrics(result))
    result.metrics["scattered_field"] = ("the run itself: the incident wave is exact (scattered-field formulation), "
                                         "the run without the cylinder stays at rest")
    return result


def _scene_keywords(kw: dict) -> dict:
    return {k: kw[k] for k in DEFAULTS}


def method_defaults_of(kw: dict) -> dict:
    kw = dict(DEFAULTS, **kw)
    lam = wavelength(kw["radius"], kw["ka"])
    return dict(METHOD_DEFAULTS, dx=lam / validation.positive("ppw", kw["ppw"]))


def run(preset: str = None, **kwargs):
    """Run from Python (scene parameters or SolverConfig fields as keywords); dx from ppw as on the command line."""
    scene_kw, config = field_scene.run_config(NAME, DEFAULTS, kwargs, method_defaults_of, preset, 2)
    return run_with_ring(scene(config, **_scene_keywords(dict(DEFAULTS, **scene_kw))), config)


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    add_float(g, "--radius", DEFAULTS["radius"], "radius a of the cylinder, m")
    add_float(g, "--ka", DEFAULTS["ka"], "k a of the incident wave (> 0)")
    add_float(g, "--ppw", DEFAULTS["ppw"], "points per wavelength of the incident wave (sets dx)")
    add_float(g, "--c0", DEFAULTS["c0"], "sound speed, m/s")
    add_float(g, "--rho0", DEFAULTS["rho0"], "density, kg/m^3")
    add_float(g, "--amplitude", DEFAULTS["amplitude"], "incident amplitude p0, Pa")
    add_float(g, "--margin", DEFAULTS["margin"], f"wavelengths from the ring to the layers (>= {MIN_MARGIN:g})")
    add_float(g, "--layer", DEFAULTS["layer"], "PML thickness, wavelengths")
    add_float(g, "--periods", DEFAULTS["periods"], "run length, periods of the wave")
    add_float(g, "--ramp", DEFAULTS["ramp"], "periods over which the incident wave is switched on")
    add_float(g, "--fit", DEFAULTS["fit"], "periods of each fit window at the end of the run")
    g.add_argument("--ghost-order", type=int, choices=(1, 2), default=DEFAULTS["ghost_order"],
                   help="MLS order of the wall's ghosts at their mirror points (default %(default)s)")


def build(args, config) -> FieldScene:
    return scene(config, args.radius, args.ka, args.ppw, args.c0, args.rho0, args.amplitude, args.margin, args.layer,
                 args.periods, args.ramp, args.fit, args.ghost_order)


def method_defaults(args) -> dict:
    return method_defaults_of(vars(args))


def figure(result, path) -> None:
    """(a) the scattered field at t_end, (b) the exact one beside it (same scale), (c) |P| and (d) arg P on the
    ring against θ, measured and exact."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm, m = result.scene.params, result.metrics
    x, p, pe = result.positions, result.p, result.p_exact
    a, half = prm["radius"], prm["interior_half_width"]
    show = np.all(np.abs(x) <= half, axis=1)
    vmax = float(np.nanmax(np.abs(pe[show]))) if np.any(np.isfinite(pe[show])) else float(np.abs(p).max() or 1.0)
    fig, ax = plt.subplots(1, 4, figsize=(21, 5.2))
    th = np.linspace(0, 2 * np.pi, 400)
    size = max(1.0, 9.0e4 / max(int(show.sum()), 1))
    for axis, field, title in ((ax[0], p, "(a) SPH scattered field"), (ax[1], pe, "(b) exact scattered field")):
        sc = axis.scatter(x[show, 0] / a, x[show, 1] / a, c=field[show], s=size, marker="s", cmap="RdBu_r",
                          vmin=-vmax, vmax=vmax, linewidths=0)
        axis.plot(np.cos(th), np.sin(th), "k-", lw=1)
        axis.plot(RING * np.cos(th), RING * np.sin(th), "g--", lw=0.8)
        axis.set_aspect("equal")
        axis.set_xlabel("x / a")
        axis.set_ylabel("y / a")
        axis.set_title(f"{title}, p (Pa) at t = {result.t:.4g} s", fontsize=10)
        fig.colorbar(sc, ax=axis, shrink=0.8)
    ring = m.get("ring")
    if ring:
        order = np.argsort(ring["theta"])
        tdeg = np.degrees(np.asarray(ring["theta"])[order])
        meas = (np.array(ring["measured_re"]) + 1j * np.array(ring["measured_im"]))[order]
        ex = (np.array(ring["exact_re"]) + 1j * np.array(ring["exact_im"]))[order]
        ax[2].plot(tdeg, np.abs(ex), "k-", lw=2, label="exact")
        ax[2].plot(tdeg, np.abs(meas), "o", ms=3, color="tab:red", label="SPH")
        ax[2].set_ylabel("|p_s| / Pa at the ring's particles (r = 1.5 a within dx / sqrt 2)")
        ax[2].set_title(f"(c) amplitude; rms error of P: {m['rms_error_rel']:.3g} p0", fontsize=10)
        ax[3].plot(tdeg, np.degrees(np.angle(ex)), "k-", lw=2, label="exact")
        ax[3].plot(tdeg, np.degrees(np.angle(meas)), "o", ms=3, color="tab:red", label="SPH")
        ax[3].set_ylabel("arg p_s (degrees)")
        ax[3].set_title(f"(d) phase; rms error {np.degrees(m['phase_error_rad']):.3g} degrees", fontsize=10)
        for axis in ax[2:]:
            axis.set_xlabel("θ (degrees from the incident direction)")
            axis.legend(fontsize=8)
            axis.grid(alpha=0.3)
    cfg = result.config
    fig.suptitle(f"Rigid cylinder, ka = {prm['ka']:g}, {prm['ppw']:g} points per wavelength (dx = {prm['dx']:.4g} m): "
                 f"{cfg.kernel} h = {cfg.h_ratio:g} dx, {cfg.correction}, δ = {cfg.diffusion:g}, CFL {cfg.cfl:g}, "
                 f"PML {prm['layer']:g} λ", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def method_table() -> dict:
    return {"2D": dict(METHOD_DEFAULTS, dx=DX_HELP)}


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field",
                    method_defaults=method_defaults, runner=run_with_ring, method_table=method_table(), **kw)


if __name__ == "__main__":
    sys.exit(main())
