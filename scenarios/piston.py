"""A piston at the end of a tube (1D): a rigid wall moving many spacings drives a simple wave into the tube.

The piston closes the tube's low end at X(t) = X0 + ∫V (model/wall_paths.MovingWall, side low), its
velocity V(t) either

* ``pulse`` (default): one velocity pulse V0 sin²(π t/T) — the piston moves on by V0 T/2 =
  ``--displacement`` spacings and stops; T = 2 D dx / V0; or
* ``harmonic``: V0 e(t) sin(2π f t), started by a raised cosine over one period, with
  f = V0 / (π D dx), so that its swing (peak to peak, after the start) 2 V0 / (2π f) is D spacings
  (``swing_spacings``: the lowest and highest displacement of the run, in spacings),

V0 = M c0 (``--mach``). The particles stay where they are; the wall moves through them
(solver/moving_walls.py): the particles it covers leave the fluid, those it uncovers join it,
interpolated from their neighbours. The tube runs from the piston to c0 t_end beyond X0 plus a
margin, then a damping layer (one pulse length or wavelength thick) ends it.

Exact (physics/piston.py): p(x, t) = ρ0 c0 V(τ), t - τ = (x - X(τ))/c0 (linear acoustics with the
boundary where it really is). ``rms_error_rel``: rms over the fluid of the tube at t_end (from the piston
to the layer) of p - p_exact, relative to ρ0 c0 V0; ``rms_error_rel_space_time``: the same over every
particle of the tube and every recorded step, where fluid; ``max_error_rel`` likewise at t_end.
``ppw``: points per wavelength of the shortest wave the piston sends, c0 T (1 - M) / dx for the pulse (one
period T of a raised cosine, compressed by the piston's advance) and c0 (1 - M) / (f dx) for the tone.
``energy_balance`` (analysis/wall_energy.py, from a second run stepped by the balance): the piston's work
``work_j`` = ∫ p_w V dt against the energy gained ``energy_gain_j``, the layer's ``absorbed_j`` and the energy
of the fluid the piston swept ``swept_j`` (J per unit area), ``residual_rel`` = |W - ΔE - D - S| / Σ|ΔW| at t_end
and ``max_residual_rel`` over the run. ``--tube L``: the layer's face L shortest wavelengths beyond X0 (a
long run into the layer; the exact solution then leaves out the layer's small reflection).

Defaults: c0 = 340 m/s, rho0 = 1.2 kg/m^3, dx = 0.01 m, D = 10, M = 0.5 (pulse: ppw = 2 D (1 - M)/M = 20),
t_end = 2 T (pulse; the tone: 3 periods); the method: cubic spline, h = 1.3 dx, gradient correction, linear
rates, CFL 1.0, no diffusion.

    python -m scenarios.piston --displacement 10 --out results/piston
"""

import math
import sys

import numpy as np

from warp_acoustics import cli, validation
from warp_acoustics.errors import ConfigError
from warp_acoustics.analysis import wall_energy
from warp_acoustics.model.boundaries import Layer
from warp_acoustics.model import domain
from warp_acoustics.model.config import Medium
from warp_acoustics.model.geometry import Box
from warp_acoustics.model.wall_paths import HarmonicMotion, MovingWall, PulseMotion, check_wall_mach
from warp_acoustics.physics import piston
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.scenes import field_scene
from warp_acoustics.scenes.field_scene import FieldScene, add_float

NAME = "piston"
MOTIONS = ("pulse", "harmonic")
DEFAULTS = dict(displacement=10.0, mach=0.5, motion="pulse", c0=340.0, rho0=1.2, t_end=None, periods=3.0,
                gradient=True, tube=None)
SCENE_KEYS = tuple(DEFAULTS)
METHOD_DEFAULTS = dict(dx=0.01, h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.0, diffusion=0.0)
#: spacings between the lattice's low end and the piston's face at t = 0 (its covered band and a margin)
BEHIND = 6
#: rows of the space-time record
RECORD_ROWS = 300


def check_mach(mach) -> float:
    mach = validation.finite("mach", mach)
    if not 0.0 < mach < 1.0:
        raise ConfigError("mach", f"the piston's peak Mach number V0 / c0: allowed 0 < mach < 1 (at 1 it outruns its "
                          f"own sound), got {mach:g}")
    return mach


def motion_of(config, displacement, mach, motion, c0):
    """(the motion, its time scale: T of the pulse or 1/f of the tone, s) for D = ``displacement`` spacings."""
    dx, v0 = config.dx, mach * c0
    if motion == "pulse":
        duration = 2.0 * displacement * dx / v0
        return PulseMotion(v0, duration), duration
    frequency = v0 / (math.pi * displacement * dx)
    return HarmonicMotion(v0, frequency, 1.0), 1.0 / frequency


def scene(config, displacement=10.0, mach=0.5, motion="pulse", c0=340.0, rho0=1.2, t_end=None, periods=3.0,
          gradient=True, tube=None) -> FieldScene:
    """The scene at the spacing of ``config`` (``displacement`` in spacings, c0 m/s, t_end s; ``periods``: the
    tone's run length; ``tube``: the tube's length from X0 to the layer's face in shortest wavelengths, None:
    long enough that nothing reaches the layer by t_end)."""
    displacement = validation.positive("displacement", displacement)
    mach = check_mach(mach)
    validation.choice("motion", motion, MOTIONS)
    for name, value in (("c0", c0), ("rho0", rho0), ("periods", periods)):
        validation.positive(name, value)
    dx = config.dx
    mo, scale = motion_of(config, displacement, mach, motion, c0)
    if t_end is None:
        t_end = 2.0 * scale if motion == "pulse" else periods * scale
    t_end = validation.positive("t_end", t_end)
    radius = get_kernel(config.kernel).radius(config.h_ratio * dx)
    swing = mo.displacement(np.linspace(0.0, t_end, 4001))
    x0 = (BEHIND + math.ceil(radius / dx)) * dx - min(0.0, float(swing.min()))  # room behind its lowest point
    wall = MovingWall(x0, "low", mo, gradient=bool(gradient))
    check_wall_mach(wall, c0)
    length = c0 * scale * (1.0 - mach)  # the shortest wave's length
    far = x0 + max(c0 * t_end, float(swing.max())) + 0.5 * length + 4.0 * radius  # the layer's face: nothing reaches it by t_end
    if tube is not None:  # a short tube: the wave runs into the layer (the exact solution ignores its reflection)
        far = x0 + dx * math.ceil(validation.positive("tube", tube) * length / dx)
    thick = max(length, 20.0 * dx)
    box = Box((0.0,), (far + thick,), (False,))
    layer = Layer(far, thick, "high")
    n_tube = int(round(far / dx))
    probes = (np.arange(n_tube) * dx)[:, None]  # the lattice's particles (box_lattice: x = j dx)
    ppw = length / dx
    steps = math.ceil(t_end / (config.cfl * config.h_ratio * dx / c0))
    params = dict(displacement=displacement, mach=mach, motion=motion, c0=c0, rho0=rho0, t_end=t_end, dx=dx,
                  peak_velocity=mach * c0, time_scale_s=scale, ppw=ppw, x0=x0, layer_start=far, layer_thickness=thick,
                  gradient=bool(gradient), p_ref=rho0 * c0 * mach * c0, tube_wavelengths=tube,
                  swing_spacings=[float(swing.min()) / dx, float(swing.max()) / dx])

    def region(x):
        return (x[:, 0] > float(wall.position_at(np.array([t_end]))[0])) & (x[:, 0] < far)

    def exact(x, t, sim):
        p = np.full(x.shape[0], np.nan)
        u = np.full((x.shape[0], 1), np.nan)
        fluid = x[:, 0] > float(wall.position_at(np.array([t]))[0])
        pe, ue = piston.piston_pressure(x[fluid, 0], t, wall, rho0, c0, box.hi[0])
        p[fluid], u[fluid, 0] = pe, ue
        return p, u

    return FieldScene(name=NAME, box=box, medium=Medium(c0, rho0), t_end=t_end, p_ref=rho0 * c0 * mach * c0,
                      exact=exact, region=region, region_name="the fluid of the tube (piston to layer) at t_end",
                      params=params, figure=lambda result, path: figure(result, path), walls=[wall], layers=[layer],
                      absorber="damping", probes=probes, probe_interval=max(1, steps // RECORD_ROWS),
                      probe_method="nearest")


def space_time(result) -> tuple:
    """(t (R,), x (P,), p (R, P), p_exact (R, P), fluid (R, P)) of the probes' record."""
    prm, rec = result.scene.params, result.probes
    wall = result.scene.walls[0]
    x = np.asarray(rec.positions)[:, 0]
    t = np.asarray(rec.t)
    p = np.asarray(rec.p)
    pe = np.zeros_like(p)
    fluid = x[None, :] > wall.position_at(t)[:, None]
    for r in range(t.size):
        f = fluid[r]
        pe[r, f] = piston.piston_pressure(x[f], t[r], wall, prm["rho0"], prm["c0"], result.scene.box.hi[0])[0]
    return t, x, p, pe, fluid


def space_time_metrics(result) -> dict:
    """The space-time rms error (module doc), the wall's work and what it did to the fluid at t_end."""
    t, x, p, pe, fluid = space_time(result)
    ref = result.scene.params["p_ref"]
    err = (p - pe)[fluid]
    return dict(rms_error_rel_space_time=float(np.sqrt(np.mean(err**2)) / ref),
                max_error_rel_space_time=float(np.max(np.abs(err)) / ref), n_space_time_samples=int(err.size))


def energy_balance(sc: FieldScene, config) -> dict:
    """The wall's work against the energy gained, absorbed by the layer and swept (analysis/wall_energy.py), from a
    second run of the scene stepped by the balance (the run's own result is untouched)."""
    sim = domain.build(sc, config, prepared=True)
    return wall_energy.summary(wall_energy.measure(sim, sc.t_end))


def run_with_record(sc: FieldScene, config):
    result = field_scene.run_field_scene(sc, config)
    if result.status == "ok":
        result.metrics.update(space_time_metrics(result))
        result.metrics["ppw"] = sc.params["ppw"]
        result.metrics["energy_balance"] = energy_balance(sc, config)
    return result


def _scene_keywords(kw: dict) -> dict:
    return {k: kw[k] for k in SCENE_KEYS}


def run(preset: str = None, **kwargs):
    """Run from Python (scene parameters or SolverConfig fields as keywords)."""
    scene_kw, config = field_scene.run_config(NAME, DEFAULTS, kwargs, METHOD_DEFAULTS, preset, 1)
    return run_with_record(scene(config, **_scene_keywords(dict(DEFAULTS, **scene_kw))), config)


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    add_float(g, "--displacement", DEFAULTS["displacement"], "the piston's peak displacement D, spacings dx")
    add_float(g, "--mach", DEFAULTS["mach"], "the piston's peak Mach number V0 / c0, 0 < M < 1")
    g.add_argument("--motion", choices=MOTIONS, default=DEFAULTS["motion"],
                   help="pulse (V0 sin^2(pi t/T), moves D and stops) or harmonic (a tone started over one period) "
                        "(default %(default)s)")
    add_float(g, "--c0", DEFAULTS["c0"], "sound speed, m/s")
    add_float(g, "--rho0", DEFAULTS["rho0"], "density, kg/m^3")
    g.add_argument("--t-end", type=float, default=None, help="end time, s (default: 2 T for the pulse, --periods "
                   "periods for the tone)")
    add_float(g, "--periods", DEFAULTS["periods"], "the tone's run length, periods")
    g.add_argument("--tube", type=float, default=None, help="the tube's length from the piston's rest position to "
                   "the layer, shortest wavelengths (default: nothing reaches the layer by t_end)")
    g.add_argument("--even-ghosts", dest="gradient", action="store_false",
                   help="continue δρ evenly across the wall (∂p/∂n = 0, as a fixed wall) instead of with its gradient")


def build(args, config) -> FieldScene:
    return scene(config, args.displacement, args.mach, args.motion, args.c0, args.rho0, args.t_end, args.periods,
                 args.gradient, args.tube)


def figure(result, path) -> None:
    """(a) p(x, t) of the tube (x against t) with the piston's path; (b) p and the exact p along the tube at t_end."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm, m = result.scene.params, result.metrics
    t, x, p, pe, fluid = space_time(result)
    ref = prm["p_ref"]
    wall = result.scene.walls[0]
    fig, ax = plt.subplots(1, 2, figsize=(14, 5.2))
    shown = np.where(fluid, p / ref, np.nan)
    im = ax[0].pcolormesh(x, t * 1e3, shown, cmap="RdBu_r", vmin=-1.05, vmax=1.05, shading="nearest")
    fig.colorbar(im, ax=ax[0], label="p / (ρ0 c0 V0)")
    tt = np.linspace(0.0, t[-1], 400)
    ax[0].plot(wall.position_at(tt), tt * 1e3, "k-", lw=1.5, label="piston X(t)")
    ax[0].axvline(prm["layer_start"], color="grey", ls="--", label="layer's face")
    ax[0].set_xlabel("x (m)")
    ax[0].set_ylabel("t (ms)")
    ax[0].set_xlim(0.0, prm["layer_start"] * 1.02)
    ax[0].set_title(f"(a) p(x, t): {prm['motion']}, D = {prm['displacement']:g} dx, M = {prm['mach']:g}")
    ax[0].legend(loc="upper left", fontsize=8)
    xs = result.positions[:, 0]
    sel = result.mask
    ax[1].plot(xs[sel], result.p[sel] / ref, "C0.", ms=3, label="SPH")
    ax[1].plot(xs[sel], result.p_exact[sel] / ref, "k-", lw=1.0, label="exact ρ0 c0 V(τ)")
    ax[1].plot(xs[sel], (result.p[sel] - result.p_exact[sel]) / ref, "C3-", lw=0.8, label="error")
    ax[1].set_xlabel("x (m)")
    ax[1].set_ylabel("p / (ρ0 c0 V0)")
    ax[1].set_title(f"(b) t = {result.t * 1e3:.4g} ms: rms error {m.get('rms_error_rel', float('nan')):.2e}, "
                    f"{prm['ppw']:.1f} points per shortest wavelength", fontsize=10)
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field",
                    method_defaults=METHOD_DEFAULTS, runner=run_with_record, **kw)


if __name__ == "__main__":
    sys.exit(main())
