"""A 1D scene — medium, domain, source zones, end time — and running it into a :class:`Result`.

Scene modules (``scenarios/*.py``) declare a :class:`Scene` and call
:func:`run_scene`; they never touch the solver's internals.

Before building anything, :func:`run_scene` refuses a run with fewer than
:data:`MIN_POINTS_PER_WAVELENGTH` particle spacings per wavelength, or a t_end
past ``Scene.t_valid`` (where the exact solution stops holding), unless
``allow_under_resolved`` / ``allow_long_run`` force it: the run then goes on,
with a warning in metrics.json (``warnings``, ``forced``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Dict, Optional, Sequence, Tuple

import numpy as np

from . import analytic, io, validation
from .boundaries import Boundaries
from .errors import ConfigError, SimulationDiverged, SimulationInterrupted
from .progress import say
from .metrics import relative_errors, wave_metrics
from .kernels import get_kernel
from .particles import lattice
from .solver import Medium, Simulation, Snapshot, SolverConfig
from .sources import SourceZone

# Below 20 spacings per wavelength no configuration measured by
# benchmarks/resolution_limit.py (docs/data/resolution_limit.json: the default
# method, the paper's, the accurate and fast presets) keeps the rms error within
# 10 % of the amplitude over 4 wavelengths of travel.
MIN_POINTS_PER_WAVELENGTH = 20.0


@dataclass
class Scene:
    """What a scene declares.

    Attributes:
        name: short name, used in file names and titles.
        medium: sound speed and rest density.
        x_min, x_max: extent of all particles, source zones included, m.
        physical: (lo, hi) of the physical domain where errors are measured, m.
        zones: the source zones; the exact solution superposes their waves.
        t_end: end time, s.
        p_ref: pressure that errors are made relative to, Pa.
        regions: extra named (lo, hi) sub-domains whose errors are reported
            as ``rms_error_rel_<name>`` and ``max_error_rel_<name>``.
        params: the scene's own parameters, recorded in metrics.json.
        details: (title, (lo, hi)) windows drawn as detail panels of the figure.
        boundaries: walls, absorbing layers, transparent zones (boundaries.py); None: none.
        initial: x -> (δρ0, u0) for the free particles at t = 0 (None: at rest).
        exact: (x, t) -> (p, u), the exact solution, when it is not the zones' superposition.
        post: Result -> dict of extra metrics (e.g. against a companion run).
        t_valid: latest time at which the exact solution holds, s (None: always),
            with ``t_valid_reason`` saying what happens then.
        wavelength: shortest wavelength of a scene whose waves do not come from
            the zones, m, for the resolution check.
        probes: receivers recorded in every run of the scene (probes.ProbeSpec; None: none;
            a run's own ``probes`` replace them).
    """

    name: str
    medium: Medium
    x_min: float
    x_max: float
    physical: Tuple[float, float]
    zones: Sequence[SourceZone]
    t_end: float
    p_ref: float
    regions: Dict[str, Tuple[float, float]] = field(default_factory=dict)
    params: Dict[str, float] = field(default_factory=dict)
    details: Sequence[Tuple[str, Tuple[float, float]]] = ()
    boundaries: Optional[Boundaries] = None
    initial: Optional[Callable] = None
    exact: Optional[Callable] = None
    post: Optional[Callable] = None
    t_valid: Optional[float] = None
    t_valid_reason: str = ""
    wavelength: Optional[float] = None
    probes: Optional[object] = None

    def validate(self) -> "Scene":
        validation.scene_fields(self, Medium, SourceZone)
        self.medium.validate()
        validation.positive("t_end", self.t_end)
        if self.boundaries is not None:
            validation.instance("boundaries", self.boundaries, Boundaries)
        for name in ("initial", "exact", "post"):
            if getattr(self, name) is not None and not callable(getattr(self, name)):
                raise ConfigError(name, f"must be callable or None, got {getattr(self, name)!r}")
        validation.positive("p_ref (sum of amplitudes)", self.p_ref)
        lo, hi = self.physical
        if not (self.x_min <= lo < hi <= self.x_max):
            raise ConfigError("domain", f"physical domain [{lo}, {hi}] m must lie inside [{self.x_min}, "
                              f"{self.x_max}] m and have positive length")
        return self

    def exact_pressure(self, x, t: float) -> np.ndarray:
        """The analytic p(x, t), Pa."""
        if self.exact is not None:
            return np.asarray(self.exact(x, t)[0], dtype=np.float64)
        return analytic.zones_pressure(x, t, self.zones, self.medium.c0)

    def exact_velocity(self, x, t: float) -> np.ndarray:
        """The analytic u(x, t), m/s."""
        if self.exact is not None:
            return np.asarray(self.exact(x, t)[1], dtype=np.float64)
        return analytic.zones_velocity(x, t, self.zones, self.medium.c0, self.medium.rho0)


@dataclass
class Result:
    """A finished (or diverged) run.

    Attributes:
        scene: the scene that was run.
        config: the solver configuration.
        x: positions, m, shape (N,).
        p, p_exact: numerical and exact pressure at ``t``, Pa, shape (N,).
        u, u_exact: numerical and exact velocity at ``t``, m/s, shape (N,).
        driven: True where a source zone prescribes the state, shape (N,).
        t: time of the fields, s.
        metrics: numbers written to metrics.json.
        status: ``"ok"``, ``"diverged"`` or ``"interrupted"``.
        probes: the probes' samples (probes.ProbeSamples), or None without probes.
    """

    scene: Scene
    config: SolverConfig
    x: np.ndarray
    p: np.ndarray
    p_exact: np.ndarray
    u: np.ndarray
    u_exact: np.ndarray
    driven: np.ndarray
    t: float
    metrics: dict
    status: str = "ok"
    probes: Optional[object] = None

    def save(self, out_dir, figures: bool = True) -> Path:
        """Write result.npz, metrics.json and (optionally) the scene's figure into ``out_dir``."""
        out = io.prepare_output_dir(out_dir)
        io.write_npz(out / "result.npz", x=self.x, p=self.p, p_exact=self.p_exact, u=self.u,
                     u_exact=self.u_exact, driven=self.driven, t=np.float64(self.t))
        io.write_json(out / "metrics.json", self.metrics)
        if self.probes is not None:
            self.probes.save(out)
        if figures:
            from .plotting import comparison_figure

            with io.atomic_file(out / f"{self.scene.name}.png", "wb") as f:
                comparison_figure(self, f)
            if self.probes is not None:
                from .output import probe_figure

                with io.atomic_file(out / "probes.png", "wb") as f:
                    probe_figure(self.probes, f, self.scene.exact_pressure, self.scene.name)
        return out


def _metrics(scene: Scene, snap: Snapshot, p_exact, sim: Simulation, free) -> dict:
    lo, hi = scene.physical
    x = snap.x
    m = relative_errors(snap.p, p_exact, (x >= lo) & (x <= hi), scene.p_ref)
    out = {"rms_error_rel": m["rms_error_rel"], "max_error_rel": m["max_error_rel"]}
    for name, (a, b) in scene.regions.items():
        r = relative_errors(snap.p, p_exact, (x >= a) & (x <= b), scene.p_ref)
        out[f"rms_error_rel_{name}"] = r["rms_error_rel"]
        out[f"max_error_rel_{name}"] = r["max_error_rel"]
    if any(z.amplitude > 0 for z in scene.zones):  # the incoming waves' fronts and fits
        out.update(wave_metrics(x, snap.p, p_exact, snap.t, scene.zones, scene.medium.c0, scene.physical,
                                scene.p_ref))
    counts = sim.neighbour_counts
    wall = getattr(sim, "wall_time_s", float("nan"))
    out.update({
        "t": snap.t,
        "n_particles": sim.particles.n,
        "n_free": int(free.sum()),
        "n_steps": int(snap.step),
        "dt": sim.dt,
        "h": sim.h,
        "cfl_effective": sim.medium.c0 * sim.dt / sim.h,
        "neighbours_per_particle": float(np.median(counts[free])) if counts is not None else None,
        "wall_time_s": wall,
        "particle_steps_per_s": sim.particles.n * snap.step / wall if wall and wall > 0 else None,
        "setup_time_s": sim.neighbour_time_s,
        "compile_time_s": sim.compile_time_s + sim.load_time_s,
        "device": str(sim.device),
        "precision": sim.config.precision,
        "ranks": getattr(sim, "ranks", 1),
        **structure_metrics(sim.structure.kind, sim.config),
    })
    if out["ranks"] > 1:  # the slowest rank's seconds in the halo exchange (distributed.py)
        out["halo_time_s"] = getattr(sim, "halo_time_s", None)
    return out


def structure_metrics(kind: str, config: SolverConfig) -> dict:
    """What metrics.json says of the neighbours, as run: ``structure``, the one the solver built
    (``kind``: band, search, lattice, csr), and ``search``, what searched (config.search), or
    ``none`` where nothing did (the lattice's fixed offsets)."""
    return {"structure": kind, "search": "none" if kind == "lattice" else config.search}


def points_per_wavelength(scene: Scene, dx: float) -> Optional[float]:
    """Spacings per wavelength of the scene's shortest sounding wave (None without one)."""
    omegas = [z.omega for z in scene.zones if z.amplitude > 0]
    if not omegas:
        return scene.wavelength / dx if scene.wavelength else None
    return 2.0 * math.pi * scene.medium.c0 / (max(omegas) * dx)


def check_limits(scene: Scene, config: SolverConfig) -> list:
    """Refuse (ConfigError) a run below the resolution or past ``t_valid``; forced ones: their warnings."""
    warnings = []
    ppw = points_per_wavelength(scene, config.dx)
    if ppw is not None and ppw < MIN_POINTS_PER_WAVELENGTH:
        lam = ppw * config.dx
        omegas = [z.omega for z in scene.zones if z.amplitude > 0]
        which = f"2 pi c0 / omega = {lam:.4g} m at omega = {max(omegas):g} rad/s" if omegas else f"{lam:.4g} m"
        text = (f"{ppw:.3g} points per wavelength (wavelength {which}, dx = {config.dx:g} m), fewer than the {MIN_POINTS_PER_WAVELENGTH:g} the method needs "
                f"(benchmarks/resolution_limit.py)")
        if not config.allow_under_resolved:
            raise ConfigError("dx", f"{text}; use dx <= {lam / MIN_POINTS_PER_WAVELENGTH:.4g} m or a lower omega, "
                              "or force it with --allow-under-resolved (allow_under_resolved)")
        warnings.append(("under_resolved", text))
    if scene.t_valid is not None and scene.t_end > scene.t_valid * (1 + 1e-12):
        text = (f"t_end = {scene.t_end:g} s is past t = {scene.t_valid:.6g} s, {scene.t_valid_reason}; "
                "later the exact solution no longer holds")
        if not config.allow_long_run:
            raise ConfigError("t_end", f"{text}; use t_end <= {scene.t_valid:.6g} s, or force it with "
                              "--allow-long-run (allow_long_run)")
        warnings.append(("long_run", text + ": errors are measured against it all the same"))
    return warnings


def run_to_result(run: Callable, result: Callable):
    """``result(run(), "ok")``; a run that stops early re-raises with its partial state made a result too.

    ``result(snapshot, status)`` turns a solver's snapshot into the scene's result. On
    SimulationInterrupted the partial gets status ``interrupted`` (metrics: interrupted_by,
    interrupted_step); on SimulationDiverged ``diverged`` (failure, failed_step, failed_time).
    Shared by the 1D and the 2D/3D scenes.
    """
    try:
        snap = run()
    except SimulationInterrupted as e:
        partial = result(e.partial, "interrupted")
        partial.metrics.update(interrupted_by=e.reason, interrupted_step=e.step)
        raise SimulationInterrupted(e.step, e.time, e.reason, partial=partial, state=e.state) from None
    except SimulationDiverged as e:
        partial = result(e.partial, "diverged") if e.partial is not None else None
        if partial is not None:
            partial.metrics.update(failure=str(e), failed_step=e.step, failed_time=e.time)
        raise SimulationDiverged(e.step, e.time, e.reason, partial=partial) from None
    return result(snap, "ok")


def run_scene(scene: Scene, config: SolverConfig, jitter: float = 0.0, seed: int = 0, *, resume=None,
              checkpoint_every: int = 0, on_checkpoint=None, handle_signals: bool = True,
              checkpoint_seconds: float = 0.0, probes=None, on_check=None) -> Result:
    """Build the particles, run the solver to ``scene.t_end`` and measure the errors.

    On divergence raises :class:`SimulationDiverged` whose ``partial`` is a
    :class:`Result` (``status = "diverged"``) of the last state that passed; on
    SIGINT/SIGTERM :class:`SimulationInterrupted` with a Result of status
    ``"interrupted"`` (and the solver ``state`` to resume from). ``resume``,
    ``checkpoint_every``, ``checkpoint_seconds``, ``on_checkpoint``, ``handle_signals``: see
    :meth:`Simulation.run`. Refuses runs outside :func:`check_limits`.
    ``probes``: a probes.ProbeSpec recorded in the run (None: the scene's own, if any);
    ``on_check(sim, step, n_steps)`` is called at every check of the run (output.py's
    frame and field writers take their snapshots there).
    """
    validation.instance("scene", scene, Scene).validate()
    validation.instance("config", config, SolverConfig).validate()
    warnings = check_limits(scene, config)
    for _, text in warnings:
        say(config.progress, f"warning: {text} (forced)", level=30)
    particles = lattice(scene.x_min, scene.x_max, config.dx, scene.zones, jitter=jitter, seed=seed)
    support = get_kernel(config.kernel).radius(config.h_ratio * config.dx)
    span = float(particles.x[-1] - particles.x[0])
    if span < support:  # the solver would say the same of the particles alone; this names the domain
        raise ConfigError("dx", f"{config.dx:g} m places {particles.n} particles on the {scene.x_max - scene.x_min:g} m "
                          f"domain [{scene.x_min:g}, {scene.x_max:g}] m, spanning {span:.4g} m, less than the "
                          f"kernel support {support:.4g} m; refine dx")
    from . import distributed  # several MPI ranks (mpiexec): the slabs of distributed.py

    make = distributed.DistributedSimulation if distributed.world_size() > 1 else Simulation
    sim = make(particles, scene.medium, config, boundaries=scene.boundaries)
    particles = sim.particles  # walls add their ghosts
    probes = probes if probes is not None else scene.probes
    if probes is not None:
        sim.attach_probes(probes)
    if on_check is not None and not callable(on_check):
        raise ConfigError("on_check", f"must be callable or None, got {on_check!r}")
    base = {"scene": scene.name, "scene_params": dict(scene.params), "config": config.as_dict(),
            "jitter": jitter, "versions": io.versions(), "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    if warnings:
        base.update(forced=[k for k, _ in warnings], warnings=[t for _, t in warnings])
    if resume is not None:
        base["resumed_from_step"] = int(np.asarray(resume.get("step", -1)))

    def result(snap: Snapshot, status: str) -> Result:
        p_exact = scene.exact_pressure(snap.x, snap.t)
        metrics = dict(base, status=status, **_metrics(scene, snap, p_exact, sim, particles.free))
        samples = sim.probe_samples()
        if samples is not None:
            from .output import probe_errors

            metrics["probes"] = probe_errors(samples, scene.exact_pressure, scene.p_ref)
        return Result(scene, config, snap.x, snap.p, p_exact, snap.u, scene.exact_velocity(snap.x, snap.t),
                      ~particles.free, snap.t, metrics, status, samples)

    initial = None
    if scene.initial is not None:
        drho0, u0 = scene.initial(particles.x)
        free = particles.free
        initial = (np.where(free, drho0, 0.0), np.where(free, u0, 0.0))
    check = None if on_check is None else (lambda done, n_steps: on_check(sim, done, n_steps))
    out = run_to_result(lambda: sim.run(scene.t_end, on_check=check, initial=initial, resume=resume,
                                        checkpoint_every=checkpoint_every, on_checkpoint=on_checkpoint,
                                        handle_signals=handle_signals, checkpoint_seconds=checkpoint_seconds),
                        result)
    if scene.post is not None:
        out.metrics.update(scene.post(out))
    return out


def scene_defaults(scene_function) -> Dict[str, object]:
    """The keyword defaults of a scene module's ``scene()``: the one place a scene declares them."""
    import inspect

    return {name: p.default for name, p in inspect.signature(scene_function).parameters.items()
            if p.default is not inspect.Parameter.empty}


def split_run_keywords(scene_name: str, scene_keys, kwargs: dict) -> Tuple[dict, dict]:
    """(scene keywords, SolverConfig keywords) of a scene module's ``run(**kwargs)``, 1D or 2D/3D.

    A keyword that is neither a scene parameter (in ``scene_keys``) nor a SolverConfig
    field raises ConfigError naming it and listing both (a renamed field: what replaced it).
    """
    from dataclasses import fields

    from .solver import RENAMED

    known = {f.name for f in fields(SolverConfig)}
    for key in kwargs:
        if key in RENAMED and key not in scene_keys:
            raise ConfigError(key, RENAMED[key])
        if key not in scene_keys and key not in known:
            raise ConfigError(key, f"is no parameter of {scene_name}.run; scene: {', '.join(scene_keys)}; "
                              f"method: {', '.join(sorted(known))}")
    return ({k: v for k, v in kwargs.items() if k in scene_keys},
            {k: v for k, v in kwargs.items() if k not in scene_keys})


def shifted(scene: Scene, offset: float) -> Scene:
    """``scene`` with every position moved by ``offset`` m: domain, physical domain, zones, regions, details.

    The exact solution moves with the zones (waves are translation invariant), so a run
    of the shifted scene differs from the original only by what the positions' floating
    point does far from the origin (docs/stability.md, float32 far from the origin).
    A scene holding position-dependent callables or objects this cannot move
    (``initial``, ``exact``, ``post``, ``boundaries``, ``probes``) is refused.
    """
    offset = validation.finite("offset", offset)
    for name in ("initial", "exact", "post", "boundaries", "probes"):
        if getattr(scene, name) is not None:
            raise ConfigError("offset", f"cannot shift a scene with {name} set (scene {scene.name!r}); "
                              f"shift only scenes of zones, domains and windows")
    zones = [replace(z, x_min=z.x_min + offset, x_max=z.x_max + offset, x_ref=z.x_ref + offset) for z in scene.zones]
    return replace(scene, x_min=scene.x_min + offset, x_max=scene.x_max + offset,
                   physical=(scene.physical[0] + offset, scene.physical[1] + offset), zones=zones,
                   regions={k: (a + offset, b + offset) for k, (a, b) in scene.regions.items()},
                   details=[(t, (a + offset, b + offset)) for t, (a, b) in scene.details],
                   params=dict(scene.params, offset=offset))
