"""A d-dimensional scene — box, particles, medium, point sources, initial state, exact solution — and its run.

Scene modules (``scenarios/periodic_pulse.py`` and the other 2D/3D scenes)
declare a :class:`FieldScene` (model/domain.py: the declaration every run of the solver is
built from, the plane-wave scenes' too) and call :func:`run_field_scene`; they never
touch the solver's internals. The run returns the scenes/result.Result of every run and writes
the same files (``result.npz``: ``positions`` (N, d), ``velocity`` (N, d), ``x``, ``u`` along x,
p, p_exact, ``mask`` the error region, ...; ``metrics.json``: the errors over the scene's
validity region, N, steps, dt, neighbours per particle, wall time, throughput, device, config,
versions).

A run says what it does only when asked (``config.progress``; the command line
asks unless ``--quiet``): a note while the set-up is slow, the solver's start
line (N, neighbours, dt, steps, device, an estimate) and a progress bar
(solver/run_loop.py). SIGINT/SIGTERM stop it at the next check: the command line then
writes the state there with status ``interrupted`` and exits 4; a diverged run
writes the last state that passed the guard and exits 3.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from typing import Callable, Optional

import numpy as np

from warp_acoustics import validation

from warp_acoustics.physics import analytic

from warp_acoustics.model import presets
from warp_acoustics.io import progress as report
from warp_acoustics.model.domain import FieldScene, build, forced_metrics, prepare  # noqa: F401 (FieldScene, build: this module's names too)
from warp_acoustics.errors import ConfigError, SimulationInterrupted
from warp_acoustics.model.geometry import Box, ParticleSet
from warp_acoustics.analysis.metrics import relative_errors
from warp_acoustics.solver.run_loop import COMPILE_NOTE
from warp_acoustics.scenes.plane_wave import METHOD_DEFAULTS_ND, split_run_keywords
from warp_acoustics.scenes.result import (Result, exact_estimate_s, output_estimate_s, probe_samples, run_metrics,
                                          run_record, run_to_result)
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.run_state import Snapshot
from warp_acoustics.solver.simulation import SOURCE_H_RATIO


def free_field_scene(name: str, box: Box, medium: Medium, t_end: float, p_ref: float, sources=(), pulses=(),
                     walls=(), layers=(), probes=None, probe_interval: int = 1, params=None) -> FieldScene:
    """A scene of point sources and initial Gaussian pulses (``(center, sigma, amplitude)``) in ``box``.

    What a scene file describes. Its exact solution is the free field of the sources (each summed over
    its injected distribution and over the periodic images whose signal has arrived) when there are
    sources and no pulses, walls or layers; it is measured on every third particle per axis outside
    the sources' cores (fixed sources only). Otherwise the scene has no exact solution: p_exact is NaN and the errors are
    not measured (their metrics are null).
    """
    sources, pulses = list(sources), list(pulses)
    dim = box.dim
    exact_known = bool(sources) and not pulses and not walls and not layers and not any(s.moves for s in sources)

    def region(x):
        if not exact_known:
            return np.zeros(x.shape[0], dtype=bool)
        dx = float(np.min(np.diff(np.unique(np.round(x[:, 0], 9)))) if x.shape[0] > 1 else 1.0)
        core = 4.0 * SOURCE_H_RATIO * dx
        far = np.all([np.linalg.norm(box.minimum_image(x - np.asarray(s.position)), axis=1) > core
                      for s in sources], axis=0)
        k = np.round((x - np.asarray(box.lo)) / dx).astype(np.int64)
        return far & np.all(k % 3 == 0, axis=1)

    def exact(x, t, sim):
        p = np.full(x.shape[0], np.nan)
        if not exact_known:
            return p, None
        virt = []
        for src, (idx, w) in zip(sources, sim.source_weights()):
            virt += [replace(src, position=tuple(sim.particles.x[i]), amplitude=src.amplitude * sim.particles.volume[i]
                             * wi) for i, wi in zip(idx, w)]
        mask = region(x)
        p[mask] = analytic.superpose(x[mask], virt, t, medium.rho0, medium.c0, dim, box=box.period())
        return p, None

    def initial(x):
        p0 = np.zeros(x.shape[0])
        for center, sigma, amplitude in pulses:
            r2 = np.sum(box.minimum_image(x - center) ** 2, axis=1)
            p0 += amplitude * np.exp(-r2 / (2.0 * sigma**2))
        return p0, np.zeros_like(x)

    return FieldScene(name=name, box=box, medium=medium, t_end=t_end, p_ref=p_ref, exact=exact,
                      initial=initial if pulses else None, sources=sources, region=region,
                      region_name=("every third particle per axis outside the sources' cores" if exact_known else
                                   "none: no exact solution for this scene"),
                      params=dict(params or {}), figure=field_figure, walls=tuple(walls), layers=tuple(layers),
                      probes=np.asarray(probes if probes is not None else np.zeros((0, dim))),
                      probe_interval=probe_interval)


def field_figure(result, path) -> None:
    """The field at the end (2D; the mid-plane z in 3D) and a cut along x through the box's centre."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x, p = result.positions, result.p
    box = result.scene.box
    c = 0.5 * (np.asarray(box.lo) + np.asarray(box.hi))
    dx = result.config.dx
    fig, ax = plt.subplots(1, 2, figsize=(13, 5))
    sl = np.ones(x.shape[0], dtype=bool) if x.shape[1] == 2 else np.abs(x[:, 2] - c[2]) <= 0.5 * dx
    vmax = float(np.abs(p).max()) or 1.0
    sc = ax[0].scatter(x[sl, 0], x[sl, 1], c=p[sl], s=3, cmap="RdBu_r", vmin=-vmax, vmax=vmax, marker="s")
    fig.colorbar(sc, ax=ax[0], label="p (Pa)")
    for s in result.scene.sources:
        ax[0].plot(s.position[0], s.position[1], "k*", ms=10)
    if len(result.scene.probes):
        pr = np.asarray(result.scene.probes)
        ax[0].plot(pr[:, 0], pr[:, 1], "g^", ms=7, label="probes")
        ax[0].legend(loc="upper right")
    ax[0].set_aspect("equal")
    ax[0].set_title(f"(a) p at t = {result.t:.4g} s" + (" (mid-plane z)" if x.shape[1] == 3 else ""))
    ax[0].set_xlabel("x (m)")
    ax[0].set_ylabel("y (m)")
    row = x[sl, 1][np.argmin(np.abs(x[sl, 1] - c[1]))]  # the lattice row nearest the centre
    cut = sl & (np.abs(x[:, 1] - row) < 0.25 * dx)
    order = np.argsort(x[cut, 0])
    if np.any(np.isfinite(result.p_exact[cut])):  # NaN where not evaluated: the line breaks there
        ax[1].plot(x[cut, 0][order], result.p_exact[cut][order], "k-", lw=2.5, label="exact", zorder=1)
    ax[1].plot(x[cut, 0][order], p[cut][order], "o", ms=3, color="tab:red", label="SPH", zorder=2)
    ax[1].set_xlabel(f"x (m), along y = {row:.4g} m")
    ax[1].set_ylabel("p (Pa)")
    ax[1].legend()
    ax[1].set_title("(b) cut through the centre")
    fig.suptitle(f"{result.scene.name}: {x.shape[1]}D, dx = {dx:g} m, h = {result.config.h_ratio:g} dx")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_field_scene(scene: FieldScene, config: SolverConfig, on_check: Optional[Callable] = None, *,
                    resume: Optional[dict] = None, checkpoint_every: int = 0, checkpoint_seconds: float = 0.0,
                    on_checkpoint: Optional[Callable] = None) -> Result:
    """Build, run to ``scene.t_end`` and measure the errors against ``scene.exact``.

    ``on_check(sim, step, n_steps)`` is called at every check of the run (io/output.py's writers).
    ``resume``, ``checkpoint_every``, ``checkpoint_seconds``, ``on_checkpoint``: see
    :meth:`Simulation.run`.

    Returns the scenes/result.Result of every run (``mask``: the scene's error region). On divergence
    raises :class:`SimulationDiverged` whose ``partial`` is a Result (``status = "diverged"``) of the
    last state that passed; on SIGINT/SIGTERM :class:`SimulationInterrupted` whose ``partial`` is a
    Result (``status = "interrupted"``) of the state at the check; either with the probes' record up
    to that state. SIGINT/SIGTERM while the exact solution is evaluated stop that evaluation within a chunk
    (:func:`exact_solution`): SimulationInterrupted then carries the state with p_exact NaN.

    metrics["timing"]: wall seconds of the phases this function runs: ``setup_s`` (the solver built: particles,
    neighbours, sources), ``stepping_s`` (Simulation.run: warm-up with kernel compilation, steps, checks) and
    ``exact_solution_s`` (scene.exact at the state returned); writing the output is the caller's.
    """
    validation.instance("scene", scene, FieldScene)
    validation.instance("config", config, SolverConfig)
    t_setup = time.perf_counter()
    with report.slow_note(config.progress is True, COMPILE_NOTE):
        forced = prepare(scene, config)
        sim = build(scene, config, prepared=True)
    ps: ParticleSet = sim.particles
    initial = None
    if scene.initial is not None:
        p0, u0 = scene.initial(ps.x)
        initial = (np.asarray(p0) / sim.c0_i**2, u0)  # δρ = p / c0^2 of each particle's medium
    mask = scene.region(ps.x) if scene.region is not None else np.ones(ps.n, dtype=bool)
    free = sim.zone_of < 0
    base = run_record(scene, config, resume)
    base.update(dim=ps.dim, error_region=scene.region_name, n_error_points=int(mask.sum()), **forced_metrics(forced))
    timing = {"setup_s": time.perf_counter() - t_setup}

    def result(snap: Snapshot, status: str) -> Result:
        if "t_run" in timing:
            timing["stepping_s"] = time.perf_counter() - timing.pop("t_run")
        t_exact = time.perf_counter()
        p_ex, u_ex, stopped = exact_solution(scene, snap, sim)
        timing["exact_solution_s"] = time.perf_counter() - t_exact
        if stopped is not None:
            status = "interrupted"
        err = relative_errors(snap.p, p_ex, mask, scene.p_ref)
        m = dict(base, status=status, rms_error_rel=err["rms_error_rel"], max_error_rel=err["max_error_rel"])
        m["timing"] = dict(timing)
        if stopped is not None:
            m.update(interrupted_by=stopped, interrupted_step=snap.step, exact_solution="interrupted: not evaluated")
        if u_ex is not None:
            du = np.linalg.norm(snap.u - u_ex, axis=1)[mask]
            m["rms_velocity_error_rel"] = float(np.sqrt(np.mean(du**2)) * scene.medium.rho0 * scene.medium.c0
                                                / scene.p_ref) if du.size else float("nan")
        m.update(run_metrics(sim, snap, scene.medium.c0, free))
        res = Result(scene=scene, config=config, t=snap.t, positions=snap.x, p=snap.p, p_exact=p_ex,
                     velocity=snap.u, velocity_exact=u_ex, driven=~free, mask=mask, metrics=m, status=status,
                     probes=probe_samples(sim, status, snap.step, scene.probe_interval), source_weights=sim.source_weights())
        if stopped is not None:
            raise SimulationInterrupted(snap.step, snap.t, stopped, partial=res, state=None)
        return res

    # only what is asked for
    runs = {k: v for k, v in dict(resume=resume, checkpoint_every=checkpoint_every,
                                  checkpoint_seconds=checkpoint_seconds, on_checkpoint=on_checkpoint).items()
            if v is not None and not (isinstance(v, (int, float)) and v == 0)}

    if config.progress:  # the start line's estimate of what follows the stepping
        runs["then"] = {"exact solution": exact_estimate_s(scene.exact, sim.particles.x, scene.t_end, sim),
                        "output": output_estimate_s(ps.n)}

    def run():
        timing["t_run"] = time.perf_counter()
        return sim.run(scene.t_end, initial=initial, on_check=None if on_check is None else (
            lambda done, n: on_check(sim, done, n)), **runs)

    return run_to_result(run, result)


class _ExactStopped(Exception):
    pass


def exact_solution(scene: FieldScene, snap: Snapshot, sim) -> tuple:
    """(p_exact, u_exact, None) of ``scene.exact`` at the snapshot; (NaN, None, signal name) if SIGINT/SIGTERM
    came while it was evaluated.

    The evaluation runs under progress.stop_on_signals and analytic.checked: analytic.superpose looks at the
    stop request between its chunks, so a stop is obeyed within a chunk (well under a second), not at the
    end of the exact solution's evaluation.
    """
    stop = report.StopRequest()

    def check():
        if stop.reason is not None:
            raise _ExactStopped

    try:
        with report.stop_on_signals(stop), analytic.checked(check):
            p_ex, u_ex = scene.exact(snap.x, snap.t, sim)
            check()
    except _ExactStopped:
        return np.full(snap.x.shape[0], np.nan), None, stop.reason
    return p_ex, u_ex, None


#: the method the 2D/3D scenes (and scene files) run unless they say otherwise (scene.METHOD_DEFAULTS_ND: the
#: plane-wave scenes' ducts and pipes run it too)
METHOD_DEFAULTS = METHOD_DEFAULTS_ND


def run_config(name: str, scene_keys, kwargs: dict, method_defaults, preset=None, dim: int = 2) -> tuple:
    """(scene keywords, SolverConfig) of a scene module's ``run(preset, **kwargs)`` in ``dim`` dimensions:
    the keywords split by scene.split_run_keywords, the config from ``method_defaults`` (a dict, or a
    callable of the scene keywords) < ``preset`` < the method keywords."""
    scene_kw, method = split_run_keywords(name, scene_keys, kwargs)
    defaults = method_defaults(scene_kw) if callable(method_defaults) else method_defaults
    return scene_kw, presets.solver_config(preset, dim=dim, defaults=defaults, **method)


def run_scene_module(name: str, make_scene: Callable, scene_keys, method_defaults, preset=None,
                     runner: Optional[Callable] = None, dim: int = 2, **kwargs):
    """What a scene module's ``run(**kwargs)`` does: :func:`run_config` (a keyword neither a scene
    parameter nor a SolverConfig field refused in one line), then ``make_scene(config, **scene_kw)`` run."""
    scene_kw, config = run_config(name, scene_keys, kwargs, method_defaults, preset, dim)
    return (runner or run_field_scene)(make_scene(config, **scene_kw), config)


def parse_point(text: str, dim: int, name: str) -> tuple:
    """'x,y[,z]' -> a tuple of ``dim`` finite floats; ConfigError naming ``name`` otherwise."""
    try:
        values = tuple(float(v) for v in str(text).split(","))
    except ValueError:
        raise ConfigError(name, f"must be {dim} comma-separated numbers, got {text!r}") from None
    if len(values) != dim or not all(np.isfinite(values)):
        raise ConfigError(name, f"must be {dim} comma-separated finite numbers, got {text!r}")
    return values


def add_float(group: argparse._ArgumentGroup, flag: str, default, help_text: str) -> None:
    """A float flag whose help shows its default."""
    group.add_argument(flag, type=float, default=default, help=f"{help_text} (default %(default)s)")
