"""Plane-wave reflection from an impedance wall: R(theta) measured against (Z cos theta - 1)/(Z cos theta + 1).

A plane-wave packet, p = A exp(-((x - x_c) cos θ / (E λ))^2) sin(k (cos θ (x - x_c) + sin θ y)), E = 1
wavelength across its fronts, u = p/(ρ0 c0) (cos θ, sin θ), starts at x_c = 0.6 D and runs into an impedance
wall (model/boundaries.impedance_wall, Z in units of ρ0 c0) at x = D; a rigid wall closes x = 0. At normal
incidence the scene is 1D (a tube); at an angle θ > 0 it is 2D, periodic along the wall over
L_y = n_y dx with one wavelength of the tangential wavenumber across it, k_y = 2π / L_y = k sin θ, so that
n_y = round(ppw / sin θ) and λ = L_y sin θ (metrics ``ppw_actual``). The run lasts
T = 2 (D - x_c) / (c0 cos θ): the reflected packet is centred on x_c again.

``reflection_coefficient``: the complex amplitude of the reflected packet at the carrier, ∫ p w(x)
e^{-i k (-cos θ x + sin θ y)} over a window w around the packet, divided by the same amplitude of the same
run with a rigid wall in place of the impedance wall (R = 1 exactly, the mirror being the image problem):
the ratio cancels the packet's spectrum and the scheme's dispersion, which both runs share. Its real part
is the reported value, the imaginary part ``reflection_phase_rad`` (its phase); ``reflection_exact`` is
(Z cos θ - 1)/(Z cos θ + 1) and ``reflection_error`` the difference. The left-going part of the discrete
start reaches the window only after the rigid wall at x = 0 has sent it back, 0.4 D away from the
reflected packet at T.

    python -m scenarios.impedance_wall --impedance 2 --angle 0 --out results/impedance_wall
    python -m scenarios.impedance_wall --impedance 2 --angle 45 --out results/impedance_wall_45
"""

from __future__ import annotations

import math
import sys

import numpy as np

from warp_acoustics import ConfigError, Medium, cli, validation
from warp_acoustics.model import presets
from warp_acoustics.model.boundaries import Wall, impedance_wall, reflection_exact, wall_impedance
from warp_acoustics.model.geometry import Box
from warp_acoustics.scenes.field_scene import FieldScene, run_field_scene
from warp_acoustics.scenes.plane_wave import split_run_keywords

NAME = "impedance_wall"
ENVELOPE_WAVELENGTHS = 1.0
MAX_ANGLE = 75.0
DEFAULTS = dict(impedance=None, reflection=None, absorption=None, angle=0.0, ppw=20.0, domain=12.0,
                amplitude=1.0, c0=340.0, rho0=1.0)
#: the method over SolverConfig's defaults: 1D the tube's (SolverConfig, linear rates), 2D the 2D scenes'
METHOD_DEFAULTS_1D = dict(formulation="linear")
METHOD_DEFAULTS_2D = dict(structure="csr", h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.8)


def packet(x, amplitude, wavelength, centre, angle_rad):
    """The incident packet at t = 0 on positions (N, d): p (N,) Pa and the direction (d,) of u = p/(ρ0 c0) n."""
    ca, sa = math.cos(angle_rad), math.sin(angle_rad)
    s = x[:, 0] - centre
    y = x[:, 1] if x.shape[1] > 1 else 0.0 * s
    k = 2 * math.pi / wavelength
    p = amplitude * np.exp(-((s * ca / (ENVELOPE_WAVELENGTHS * wavelength)) ** 2)) * np.sin(k * (ca * s + sa * y))
    return p, (np.array([ca, sa]) if x.shape[1] > 1 else np.array([1.0]))


def scene(dx, impedance=None, reflection=None, absorption=None, angle=0.0, ppw=20.0, domain=12.0, amplitude=1.0,
          c0=340.0, rho0=1.0, rigid=False) -> FieldScene:
    """The scene at spacing ``dx`` (m): the wall's Z from one of impedance, reflection, absorption
    (model/boundaries.wall_impedance), ``angle`` degrees, ``domain`` wavelengths; ``rigid`` the reference run."""
    dx = validation.positive("dx", dx)
    z = wall_impedance(impedance, reflection, absorption)
    for name, value in (("ppw", ppw), ("domain", domain), ("amplitude", amplitude), ("c0", c0), ("rho0", rho0)):
        validation.positive(name, value)
    if ppw < 6:
        raise ConfigError("ppw", f"must be >= 6 points per wavelength, got {ppw}")
    if domain < 8:
        raise ConfigError("domain", f"must be >= 8 wavelengths (the packet, its reflection and the start's "
                          f"left-going part apart), got {domain}")
    angle = validation.finite("angle", angle)
    if not 0.0 <= angle <= MAX_ANGLE:
        raise ConfigError("angle", f"must be in [0, {MAX_ANGLE:g}] degrees, got {angle:g}")
    a = math.radians(angle)
    dim = 1 if angle == 0.0 else 2
    if dim == 1:
        n_y, lam = 0, ppw * dx
    else:
        n_y = max(int(round(ppw / math.sin(a))), 4)
        lam = n_y * dx * math.sin(a)
    n_x = int(round(domain * lam / dx))
    # the lattice's particles at x = i dx, i = 0 .. n_x: the walls half a spacing beyond the end ones
    box = (Box((0.0,), (n_x * dx,), (False,)) if dim == 1 else Box((0.0, 0.0), (n_x * dx, n_y * dx), (False, True)))
    big_d = (n_x + 0.5) * dx
    centre = 0.6 * big_d
    t_end = 2.0 * (big_d - centre) / (c0 * math.cos(a))
    walls = [Wall("rigid", -0.5 * dx, "low", 0),
             Wall("rigid", big_d, "high", 0) if rigid else impedance_wall(big_d, "high", 0, impedance=z)]

    def initial(x):
        p, n = packet(x, amplitude, lam, centre, a)
        return p, p[:, None] / (rho0 * c0) * n[None, :]

    def exact(x, t, sim):
        return np.full(x.shape[0], np.nan), None

    params = dict(impedance=z, angle=angle, ppw=ppw, ppw_actual=lam / dx, domain=domain, amplitude=amplitude, c0=c0,
                  rho0=rho0, wavelength=lam, dx=dx, n_y=n_y, dim=dim, rigid=bool(rigid), centre=centre, wall=big_d)
    return FieldScene(name=NAME, box=box, medium=Medium(c0, rho0), t_end=t_end, p_ref=amplitude, exact=exact,
                      initial=initial, region=lambda x: np.zeros(x.shape[0], dtype=bool),
                      region_name="none: R is measured against a rigid-wall run", params=params,
                      figure=figure if not rigid else None, walls=walls)


def carrier_amplitude(x, p, prm, t) -> complex:
    """∫ p w e^{-i k (-cos θ x + sin θ y)} over the window w (a Gaussian of the packet's width, cut at 3 of them)
    around the reflected packet's centre at time ``t`` (module doc), Pa m^d."""
    a = math.radians(prm["angle"])
    ca, sa = math.cos(a), math.sin(a)
    k = 2 * math.pi / prm["wavelength"]
    centre = 2 * prm["wall"] - prm["centre"] - prm["c0"] * ca * t
    width = ENVELOPE_WAVELENGTHS * prm["wavelength"] / ca
    s = x[:, 0] - centre
    w = np.exp(-0.5 * (s / width) ** 2) * (np.abs(s) < 3 * width)
    y = x[:, 1] if x.shape[1] > 1 else 0.0
    return complex(np.sum(p * w * np.exp(-1j * k * (-ca * x[:, 0] + sa * y))))


def run_pair(sc, config):
    """The impedance run and its rigid-wall reference; R = the ratio of their carrier amplitudes (module doc)."""
    prm = sc.params
    result = run_field_scene(sc, config)
    kw = {k: prm[k] for k in ("angle", "ppw", "domain", "amplitude", "c0", "rho0")}
    ref = run_field_scene(scene(prm["dx"], impedance=prm["impedance"], rigid=True, **kw), config)
    r = carrier_amplitude(result.positions, result.p, prm, result.t) / carrier_amplitude(ref.positions, ref.p, prm,
                                                                                         ref.t)
    exact = reflection_exact(prm["impedance"], prm["angle"])
    result.metrics.update(reflection_coefficient=float(r.real), reflection_phase_rad=float(np.angle(r)) if r.real >= 0
                          else float(np.angle(-r)), reflection_exact=float(exact),
                          reflection_error=float(r.real - exact), impedance=prm["impedance"], angle_deg=prm["angle"],
                          ppw_actual=prm["ppw_actual"], dim=prm["dim"])
    result.reference_p = ref.p
    return result


def run(dx: float = None, preset: str = None, **kwargs):
    """Run the scene from Python: a :class:`warp_acoustics.Result` whose metrics hold R (module doc)."""
    scene_kw, kwargs = split_run_keywords(NAME, DEFAULTS, kwargs)
    dim = 1 if float(scene_kw.get("angle", 0.0)) == 0.0 else 2
    config = presets.solver_config(preset, dim=dim, defaults=METHOD_DEFAULTS_1D if dim == 1 else METHOD_DEFAULTS_2D,
                                   dx=dx, **kwargs)
    return run_pair(scene(config.dx, **scene_kw), config)


def figure(result, path) -> None:
    """p at the end along x (1D; 2D: the row y = 0) for the impedance wall and the rigid reference."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm, x = result.scene.params, result.positions
    row = np.abs(x[:, 1] - x[:, 1].min()) < 0.25 * prm["dx"] if x.shape[1] > 1 else np.ones(x.shape[0], dtype=bool)
    order = np.argsort(x[row, 0])
    lam = prm["wavelength"]
    fig, ax = plt.subplots(figsize=(11, 4))
    if hasattr(result, "reference_p"):
        ax.plot(x[row, 0][order] / lam, result.reference_p[row][order], "k-", lw=1, label="rigid wall (R = 1)")
        ax.plot(x[row, 0][order] / lam, prm["amplitude"] * 0 + result.reference_p[row][order]
                * result.metrics["reflection_exact"], "g--", lw=1, label="rigid x R_exact")
    ax.plot(x[row, 0][order] / lam, result.p[row][order], "r.", ms=3, label=f"impedance wall Z = {prm['impedance']:g}")
    ax.axvline(prm["wall"] / lam, color="k", lw=2)
    ax.set_xlabel("x / wavelength")
    ax.set_ylabel("p (Pa)")
    m = result.metrics
    ax.set_title(f"reflection at {prm['angle']:g} deg, {prm['ppw_actual']:.3g} ppw: R = "
                 f"{m.get('reflection_coefficient', float('nan')):.5f}, exact {m.get('reflection_exact', 0):.5f}")
    ax.legend(loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    g.add_argument("--impedance", type=float, default=None,
                   help="Z, the wall's specific normal impedance in units of rho0 c0 (0 < Z)")
    g.add_argument("--reflection", type=float, default=None, help="or R at normal incidence (-1 < R < 1)")
    g.add_argument("--absorption", type=float, default=None, help="or alpha at normal incidence (0 < alpha <= 1)")
    g.add_argument("--angle", type=float, default=0.0,
                   help=f"incidence from the normal, degrees, 0 .. {MAX_ANGLE:g}; 0 runs a 1D tube "
                        f"(default %(default)s)")
    g.add_argument("--ppw", type=float, default=DEFAULTS["ppw"], help="points per wavelength (default %(default)s)")
    g.add_argument("--domain", type=float, default=DEFAULTS["domain"],
                   help="tube length, wavelengths (default %(default)s)")
    g.add_argument("--amplitude", type=float, default=DEFAULTS["amplitude"], help="A, Pa (default %(default)s)")
    g.add_argument("--c0", type=float, default=DEFAULTS["c0"], help="sound speed, m/s (default %(default)s)")
    g.add_argument("--rho0", type=float, default=DEFAULTS["rho0"], help="density, kg/m^3 (default %(default)s)")


def build(args, config):
    values = {k: getattr(args, k) for k in DEFAULTS}
    if all(values[k] is None for k in ("impedance", "reflection", "absorption")):
        values["impedance"] = 2.0
    return scene(config.dx, **values)


def main(argv=None, **kw):
    """The command line (cli.main: the method flags, --out DIR, metrics.json and the figure)."""
    import argparse

    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--angle", type=float, default=0.0)
    known, _ = pre.parse_known_args(argv)
    dim = 1 if known.angle == 0.0 else 2
    defaults = METHOD_DEFAULTS_1D if dim == 1 else METHOD_DEFAULTS_2D
    table = {"1D": METHOD_DEFAULTS_1D, "2D": METHOD_DEFAULTS_2D}
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field", runner=run_pair,
                    method_defaults=lambda args: dict(defaults), method_table=table, **kw)


if __name__ == "__main__":
    sys.exit(main())
