"""Two coherent harmonic monopoles in a plane: the 2D version of the paper's interference scene.

Two in-phase sources of volume velocity Q(t) = Q0 R(t) sin(2 pi f t) (R a smooth
start over ``ramp`` periods) sit at (-d/2, 0) and (+d/2, 0). Where the path
difference is an odd number of half wavelengths, |r1 - r2| = (n + 1/2) lambda, the
two waves cancel: the nodal lines, hyperbolas with the sources as foci.

Exact solution: the superposition of the causal 2D Green's function of every
source, p = rho0/(2 pi) ∫ Q'(tau) / sqrt((t - tau)^2 - r^2/c0^2) dtau over
tau < t - r/c0 (analytic.monopole_pressure), summed over the particles the
solver injects each source through (the source's smoothing weights), so that
it is the exact field of the very source distribution the scheme is driven by.
It holds until waves reflected by the open faces of the particle set return:
errors are measured in the disc of radius ``--valid-radius`` around the centre,
outside the source cores, which the defaults keep free of reflections.

Nodal lines: along the line y = ``--line-y`` the field's amplitude is measured
from two snapshots a quarter period apart (a^2 = p(t)^2 + p(t + T/4)^2 for a
time-harmonic field) and its minima are located by parabolic interpolation;
metrics.json lists them against the predicted crossings of the nodal lines.

Defaults: f = 340 Hz (lambda = 1 m at c0 = 340 m/s, 30 spacings of dx = 1/30 m), d = 2 m, Q0 = 1e-3 m^2/s,
a box of 18 m (no wave reaches its faces by the end), t_end = 0.022 s, line y = 2 m.

    python -m scenarios.two_sources --out results/two_sources
"""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np

from warp_acoustics import cli, validation

from warp_acoustics.physics import analytic

from warp_acoustics.scenes import field_scene
from warp_acoustics.errors import ConfigError
from warp_acoustics.scenes.field_scene import FieldScene, add_float
from warp_acoustics.model.geometry import cube
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.model.config import Medium

NAME = "two_sources"
DEFAULTS = dict(frequency=340.0, separation=2.0, amplitude=1e-3, ramp=2.0, c0=340.0, rho0=1.0, box=18.0,
                t_end=0.022, line_y=2.0, valid_radius=4.5)
METHOD_DEFAULTS = dict(field_scene.METHOD_DEFAULTS, dx=1.0 / 30.0)


def virtual_sources(sources, weights, x, volume):
    """The injected distribution as point sources: one per source particle, amplitude Q0 V_i ŵ_i."""
    out = []
    for src, (idx, w) in zip(sources, weights):
        out += [dataclasses.replace(src, position=tuple(x[i]), amplitude=src.amplitude * volume[i] * wi)
                for i, wi in zip(idx, w)]
    return out


def scene(dx: float = 0.05, frequency=340.0, separation=2.0, amplitude=1e-3, ramp=2.0, c0=340.0, rho0=1.0,
          box=18.0, t_end=0.022, line_y=2.0, valid_radius=4.5) -> FieldScene:
    """The scene; frequency Hz, lengths m, amplitude m^2/s, c0 m/s, rho0 kg/m^3, t_end s, ramp in periods."""
    for name, value in (("frequency", frequency), ("separation", separation), ("amplitude", amplitude),
                        ("c0", c0), ("rho0", rho0), ("box", box), ("t-end", t_end), ("valid-radius", valid_radius),
                        ("dx", dx)):
        validation.positive(name, value)
    validation.non_negative("ramp", ramp)
    validation.finite("line-y", line_y)
    if separation / 2.0 >= box / 2.0 or abs(line_y) >= box / 2.0:
        raise ConfigError("separation", f"the sources (+-{separation / 2:g} m) and the line y = {line_y:g} m must "
                          f"lie inside the {box:g} m box")
    domain = cube(2, box, periodic=False)
    sources = [PointSource((-separation / 2, 0.0), amplitude, "harmonic", frequency, ramp=ramp),
               PointSource((+separation / 2, 0.0), amplitude, "harmonic", frequency, ramp=ramp)]
    core = 0.3 * c0 / frequency

    def region(x):
        # every third particle along each axis (the exact field costs a 2D quadrature per injecting particle),
        # and every particle of the nodal line
        r = np.linalg.norm(x, axis=1)
        far = np.all([np.linalg.norm(x - np.asarray(s.position), axis=1) > core for s in sources], axis=0)
        k = np.round(x / dx).astype(np.int64)
        sample = np.all(k % 3 == 0, axis=1) | (np.abs(x[:, 1] - line_y) < 0.5 * dx)
        return (r < valid_radius) & far & sample

    def exact(x, t, sim):
        virt = virtual_sources(sources, sim.source_weights(), sim.particles.x, sim.particles.volume)
        mask = region(x)
        p = np.full(x.shape[0], np.nan)
        p[mask] = analytic.superpose(x[mask], virt, t, rho0, c0, 2)
        return p, None

    params = dict(frequency=frequency, separation=separation, amplitude=amplitude, ramp=ramp, c0=c0, rho0=rho0,
                  box=box, t_end=t_end, line_y=line_y, valid_radius=valid_radius)
    # p_ref: the amplitude of one source's far field at 1 m, |p| = rho0 omega Q0 / 4 |H0(k r)| ~ rho0 Q0 sqrt(omega c0 / (8 pi r))
    p_ref = rho0 * amplitude * math.sqrt(2 * math.pi * frequency * c0 / (8 * math.pi * 1.0))
    return FieldScene(name=NAME, box=domain, medium=Medium(c0, rho0), t_end=t_end, p_ref=p_ref, exact=exact,
                      sources=sources, region=region,
                      region_name=f"r < {valid_radius:g} m outside {core:g} m of each source: every third "
                                  f"particle per axis and the nodal line", params=params,
                      figure=figure)


def predicted_nodes(separation, wavelength, line_y, x_max):
    """x of the crossings of the nodal lines |r1 - r2| = (n + 1/2) lambda with the line y = line_y, |x| < x_max."""
    s1, s2 = np.array([-separation / 2, 0.0]), np.array([separation / 2, 0.0])

    def diff(x):
        p = np.array([x, line_y])
        return np.linalg.norm(p - s1) - np.linalg.norm(p - s2)

    out = []
    n = 0
    while (n + 0.5) * wavelength < separation:
        target = (n + 0.5) * wavelength
        if diff(x_max) > target:  # r1 - r2 grows with x: bisect on [0, x_max]
            a, b = 0.0, x_max
            for _ in range(200):
                m = 0.5 * (a + b)
                a, b = (m, b) if diff(m) < target else (a, m)
            out += [0.5 * (a + b), -0.5 * (a + b)]
        n += 1
    return sorted(out)


def measured_nodes(x_line, amp2):
    """Minima of the amplitude^2 along the line, by a parabola through each discrete minimum and its neighbours."""
    out = []
    for k in range(1, x_line.size - 1):
        if amp2[k] < amp2[k - 1] and amp2[k] <= amp2[k + 1]:
            a, b, c = amp2[k - 1], amp2[k], amp2[k + 1]
            den = a - 2 * b + c
            shift = 0.5 * (a - c) / den if den > 0 else 0.0
            out.append(float(x_line[k] + shift * (x_line[k + 1] - x_line[k])))
    return out


def run(preset: str = None, **kwargs):
    """Run from Python (scene parameters or SolverConfig fields as keywords) with the nodal-line metrics."""
    return field_scene.run_scene_module(NAME, lambda config, **kw: scene(config.dx, **kw), tuple(DEFAULTS),
                                        METHOD_DEFAULTS, preset, run_with_nodes, **kwargs)


def run_with_nodes(sc: FieldScene, config):
    """run_field_scene, then the quarter-period-later snapshot for the amplitude along the nodal line."""
    result = field_scene.run_field_scene(sc, config)
    prm = sc.params
    period = 1.0 / prm["frequency"]
    later = field_scene.run_field_scene(dataclasses.replace(sc, t_end=sc.t_end + 0.25 * period, figure=None), config)
    x = result.positions
    on_line = np.abs(x[:, 1] - prm["line_y"]) < 0.5 * config.dx
    reach = math.sqrt(max(prm["valid_radius"] ** 2 - prm["line_y"] ** 2, 0.0))
    on_line &= np.abs(x[:, 0]) < reach
    order = np.argsort(x[on_line, 0])
    xl = x[on_line, 0][order]
    amp2 = (result.p[on_line] ** 2 + later.p[on_line] ** 2)[order]
    amp2_exact = (result.p_exact[on_line] ** 2 + later.p_exact[on_line] ** 2)[order]
    lam = prm["c0"] / prm["frequency"]
    predicted = predicted_nodes(prm["separation"], lam, prm["line_y"], reach)
    measured = measured_nodes(xl, amp2)
    exact_nodes = measured_nodes(xl, amp2_exact)
    pairs = []
    for xp in predicted:
        near = min(measured, key=lambda v: abs(v - xp)) if measured else float("nan")
        near_exact = min(exact_nodes, key=lambda v: abs(v - xp)) if exact_nodes else float("nan")
        pairs.append({"x_predicted": xp, "x_measured": near, "error_wavelengths": (near - xp) / lam,
                      "x_exact_field": near_exact})
    result.metrics["nodes"] = pairs
    result.metrics["max_node_error_wavelengths"] = max((abs(p["error_wavelengths"]) for p in pairs),
                                                       default=float("nan"))
    result.metrics["wavelength"] = lam
    both = result.metrics.get("timing", {}), later.metrics.get("timing", {})
    result.metrics["timing"] = {k: both[0][k] + both[1].get(k, 0.0) for k in both[0]}  # the two runs' phases summed
    result.line = (xl, amp2, amp2_exact, predicted)
    return result


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    add_float(g, "--frequency", DEFAULTS["frequency"], "source frequency, Hz")
    add_float(g, "--separation", DEFAULTS["separation"], "distance between the sources, m")
    add_float(g, "--amplitude", DEFAULTS["amplitude"], "volume velocity amplitude Q0, m^2/s")
    add_float(g, "--ramp", DEFAULTS["ramp"], "smooth start, periods")
    add_float(g, "--c0", DEFAULTS["c0"], "sound speed, m/s")
    add_float(g, "--rho0", DEFAULTS["rho0"], "density, kg/m^3")
    add_float(g, "--box", DEFAULTS["box"], "edge of the square particle set centred on 0, m")
    add_float(g, "--t-end", DEFAULTS["t_end"], "end time, s")
    add_float(g, "--line-y", DEFAULTS["line_y"], "y of the line along which nodes are measured, m")
    add_float(g, "--valid-radius", DEFAULTS["valid_radius"], "radius of the disc where errors are measured, m")


def build(args, config) -> FieldScene:
    return scene(config.dx, args.frequency, args.separation, args.amplitude, args.ramp, args.c0, args.rho0,
                 args.box, args.t_end, args.line_y, args.valid_radius)


def figure(result, path) -> None:
    """Field map with the predicted nodal lines over it; amplitude along the line with the nodes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    prm = result.scene.params
    x, p = result.positions, result.p
    lam = prm["c0"] / prm["frequency"]
    fig, ax = plt.subplots(1, 2, figsize=(14, 5.6))
    lim = prm["valid_radius"]
    show = np.all(np.abs(x) < lim + 0.5, axis=1)
    vmax = np.nanmax(np.abs(result.p_exact[result.mask]))
    sc = ax[0].scatter(x[show, 0], x[show, 1], c=p[show], s=2, cmap="RdBu_r", vmin=-vmax, vmax=vmax, marker="s")
    fig.colorbar(sc, ax=ax[0], label="p (Pa)")
    for line in analytic.nodal_lines_2d((-prm["separation"] / 2, 0.0), (prm["separation"] / 2, 0.0), lam, 10,
                                        extent=2 * lim):
        ax[0].plot(line["xy"][:, 0], line["xy"][:, 1], "k--", lw=1)
    ax[0].axhline(prm["line_y"], color="tab:green", lw=1)
    ax[0].set_xlim(-lim, lim)
    ax[0].set_ylim(-lim, lim)
    ax[0].set_aspect("equal")
    ax[0].set_title(f"(a) SPH pressure at t = {result.t:.4g} s; dashed: predicted nodal lines")
    ax[0].set_xlabel("x (m)")
    ax[0].set_ylabel("y (m)")
    if hasattr(result, "line"):
        xl, amp2, amp2_exact, predicted = result.line
        ax[1].plot(xl, np.sqrt(amp2_exact), "k-", lw=2.5, label="exact field", zorder=1)
        ax[1].plot(xl, np.sqrt(amp2), "o", ms=3, color="tab:red", label="SPH", zorder=2)
        for k, xp in enumerate(predicted):
            ax[1].axvline(xp, color="grey", ls="--", lw=1, label="predicted node" if k == 0 else None)
        err = result.metrics.get("max_node_error_wavelengths", float("nan"))
        ax[1].set_title(f"(b) amplitude along y = {prm['line_y']:g} m: nodes within {err:.2%} of a wavelength")
        ax[1].set_xlabel("x (m)")
        ax[1].set_ylabel("pressure amplitude (Pa)")
        ax[1].legend()
    fig.suptitle(f"Two coherent monopoles, {prm['frequency']:g} Hz, {prm['separation']:g} m apart: "
                 f"rms error {result.metrics['rms_error_rel']:.2e} of p_ref")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, __doc__.splitlines()[0], add_arguments, build, argv, kind="field",
                            method_defaults=lambda args: dict(METHOD_DEFAULTS), runner=run_with_nodes,
                            method_table={"2D": METHOD_DEFAULTS}, **kw)


if __name__ == "__main__":
    sys.exit(main())
