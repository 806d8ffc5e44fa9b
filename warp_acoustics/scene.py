"""A 1D scene — medium, domain, source zones, end time — and running it into a :class:`Result`.

Scene modules (``scenarios/*.py``) declare a :class:`Scene` and call
:func:`run_scene`; they never touch the solver's internals.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, Optional, Sequence, Tuple

import numpy as np

from . import analytic, io, validation
from .boundaries import Boundaries
from .errors import ConfigError, SimulationDiverged
from .metrics import relative_errors, wave_metrics
from .particles import lattice
from .solver import Medium, Simulation, Snapshot, SolverConfig
from .sources import SourceZone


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
            return self.exact(x, t)[0]
        return analytic.zones_pressure(x, t, self.zones, self.medium.c0)

    def exact_velocity(self, x, t: float) -> np.ndarray:
        """The analytic u(x, t), m/s."""
        if self.exact is not None:
            return self.exact(x, t)[1]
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
        status: ``"ok"`` or ``"diverged"``.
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

    def save(self, out_dir, figures: bool = True) -> Path:
        """Write result.npz, metrics.json and (optionally) the scene's figure into ``out_dir``."""
        out = io.prepare_output_dir(out_dir)
        io.write_npz(out / "result.npz", x=self.x, p=self.p, p_exact=self.p_exact, u=self.u,
                     u_exact=self.u_exact, driven=self.driven, t=np.float64(self.t))
        io.write_json(out / "metrics.json", self.metrics)
        if figures:
            from .plotting import comparison_figure

            comparison_figure(self, out / f"{self.scene.name}.png")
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
    out.update(wave_metrics(x, snap.p, p_exact, snap.t, scene.zones, scene.medium.c0, scene.physical, scene.p_ref))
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
    })
    return out


def run_scene(scene: Scene, config: SolverConfig, jitter: float = 0.0, seed: int = 0) -> Result:
    """Build the particles, run the solver to ``scene.t_end`` and measure the errors.

    On divergence raises :class:`SimulationDiverged` whose ``partial`` is a
    :class:`Result` (``status = "diverged"``) of the last state that passed.
    """
    validation.instance("scene", scene, Scene).validate()
    validation.instance("config", config, SolverConfig).validate()
    particles = lattice(scene.x_min, scene.x_max, config.dx, scene.zones, jitter=jitter, seed=seed)
    sim = Simulation(particles, scene.medium, config, boundaries=scene.boundaries)
    particles = sim.particles  # walls add their ghosts
    base = {"scene": scene.name, "scene_params": dict(scene.params), "config": config.as_dict(),
            "jitter": jitter, "versions": io.versions(), "created": time.strftime("%Y-%m-%dT%H:%M:%S%z")}

    def result(snap: Snapshot, status: str) -> Result:
        p_exact = scene.exact_pressure(snap.x, snap.t)
        metrics = dict(base, status=status, **_metrics(scene, snap, p_exact, sim, particles.free))
        return Result(scene, config, snap.x, snap.p, p_exact, snap.u, scene.exact_velocity(snap.x, snap.t),
                      ~particles.free, snap.t, metrics, status)

    initial = None
    if scene.initial is not None:
        drho0, u0 = scene.initial(particles.x)
        free = particles.free
        initial = (np.where(free, drho0, 0.0), np.where(free, u0, 0.0))
    try:
        snap = sim.run(scene.t_end, initial=initial)
    except SimulationDiverged as e:
        partial = result(e.partial, "diverged") if e.partial is not None else None
        if partial is not None:
            partial.metrics.update(failure=str(e), failed_step=e.step, failed_time=e.time)
        raise SimulationDiverged(e.step, e.time, e.reason, partial=partial) from None
    out = result(snap, "ok")
    if scene.post is not None:
        out.metrics.update(scene.post(out))
    return out


def scene_defaults(scene_function) -> Dict[str, object]:
    """The keyword defaults of a scene module's ``scene()``: the one place a scene declares them."""
    import inspect

    return {name: p.default for name, p in inspect.signature(scene_function).parameters.items()
            if p.default is not inspect.Parameter.empty}


def split_run_kwargs(scene_name: str, defaults: Dict[str, object], kwargs: dict) -> Tuple[dict, dict]:
    """(scene keywords, SolverConfig keywords) of a scene module's ``run(**kwargs)``.

    A keyword that is neither a scene parameter (a key of ``defaults``) nor a
    SolverConfig field raises ConfigError naming it and listing both.
    """
    from dataclasses import fields

    known = {f.name for f in fields(SolverConfig)}
    for key in kwargs:
        if key not in defaults and key not in known:
            raise ConfigError(key, f"is no parameter of {scene_name}.run; scene: {', '.join(defaults)}; "
                              f"method: {', '.join(sorted(known))}")
    return ({k: v for k, v in kwargs.items() if k in defaults},
            {k: v for k, v in kwargs.items() if k not in defaults})
