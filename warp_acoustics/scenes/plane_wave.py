"""A plane-wave scene — medium, domain along x, source zones, end time — and running it into a Result.

Scene modules (``scenarios/*.py``) declare a :class:`Scene` and call
:func:`run_scene`; they never touch the solver's internals.

One declaration serves every dimension and both solvers. ``Scene.dim`` = 1 runs the
tube; 2 a duct and 3 a pipe: the same x extent, periodic across over ``across``
spacings (:func:`duct_box`), the zones slabs across it (solver/zone_kernels.py), the exact
solution the 1D one at each particle's x (every row of the duct holds the same plane
wave). A plane-wave scene runs as the FieldScene it builds (:func:`field_scene`:
model/domain.py, the one declaration the solver is built from). :func:`run_scene` runs every d
on the one solver, solver.Simulation (the
band, lattice or CSR structure: ``SolverConfig.structure``); the result is
scenes/result.Result, the type of every run, with the same metrics, figure and files in every d
(``x``, ``u`` along the axis, ``positions`` and ``velocity`` (N, d)).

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
from typing import Callable, Dict, Optional, Sequence, Tuple

import numpy as np

from warp_acoustics import validation

from warp_acoustics.physics import analytic

from warp_acoustics.io import files

from warp_acoustics.model import presets
from warp_acoustics.model.boundaries import Boundaries
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.geometry import Box
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.analysis.metrics import relative_errors, wave_metrics
from warp_acoustics.io.output import probe_errors
from warp_acoustics.io.plotting import comparison_figure
from warp_acoustics.model.probes import ProbeSpec
from warp_acoustics.io.progress import say
from warp_acoustics.model.resolution import MIN_POINTS_PER_WAVELENGTH
from warp_acoustics.model.config import RENAMED, Medium, SolverConfig, check_config
from warp_acoustics.model.domain import FieldScene, build, forced_metrics, prepare
from warp_acoustics.scenes.result import (Result, exact_estimate_s, output_estimate_s, probe_samples, run_metrics,
                                          run_record, run_to_result)
from warp_acoustics.solver.run_state import Snapshot
from warp_acoustics.model.sources import SourceZone
from warp_acoustics.solver.zone_kernels import TransparentZone

DIMS = (1, 2, 3)
DUCT = {2: "duct", 3: "pipe"}
#: the method the 2D/3D scenes (and scene files) run unless they say otherwise: SolverConfig fields over
#: SolverConfig's own defaults (cubic spline, h = 1.3 dx, gradient correction, linearised rates, CFL 1.8:
#: below the lattice limit in 2D and 3D; docs/multidimensional.md); field_scene.METHOD_DEFAULTS
METHOD_DEFAULTS_ND = dict(h_ratio=1.3, correction="kgc", formulation="linear", cfl=1.8)
#: the plane-wave scenes' method per dimension: the 1D scenes' own (SolverConfig's) in 1D, the 2D/3D one in a
#: duct / pipe
METHOD_BY_DIM = {1: {}, 2: METHOD_DEFAULTS_ND, 3: METHOD_DEFAULTS_ND}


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
        boundaries: walls, absorbing layers, transparent zones (model/boundaries.py); None: none.
        initial: x -> (δρ0, u0) for the free particles at t = 0 (None: at rest).
        exact: (x, t) -> (p, u), the exact solution, when it is not the zones' superposition.
        post: Result -> dict of extra metrics (e.g. against a companion run).
        t_valid: latest time at which the exact solution holds, s (None: always),
            with ``t_valid_reason`` saying what happens then.
        wavelength: shortest wavelength of a scene whose waves do not come from
            the zones, m, for the resolution check.
        probes: receivers recorded in every run of the scene (probes.ProbeSpec; None: none;
            a run's own ``probes`` replace them).
        dim: 1 (a tube), 2 (a duct) or 3 (a pipe): the scene extruded across, periodic
            there (:func:`duct_box`); the waves still travel along x.
        across: spacings across the duct / pipe (2D/3D; None: the fewest longer than
            two kernel supports, :func:`default_across`).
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
    dim: int = 1
    across: Optional[int] = None

    def validate(self) -> "Scene":
        validation.scene_fields(self, Medium, SourceZone)
        check_dim(self.dim, self.across)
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

    def figure(self, result, path) -> None:
        """The scene's figure of ``result`` into ``path`` (PNG): SPH against the exact solution along x over the
        domain and the detail windows (io/plotting.comparison_figure), in 2D/3D of the first row."""
        with files.atomic_file(path, "wb") as f:
            comparison_figure(first_row(result), f)


def first_row(result: Result) -> Result:
    """The particles of ``result``'s first row along the axis (2D/3D; the result itself in 1D), for figures."""
    pos = result.positions
    if pos.shape[1] == 1:
        return result
    row = np.all(pos[:, 1:] == pos[0, 1:], axis=1)
    titled = replace(result.scene, name=f"{result.scene.name} ({pos.shape[1]}D {DUCT[pos.shape[1]]}, first row)")
    vex = None if result.velocity_exact is None else result.velocity_exact[row]
    return replace(result, scene=titled, positions=pos[row], p=result.p[row], p_exact=result.p_exact[row],
                   velocity=result.velocity[row], velocity_exact=vex, driven=result.driven[row], mask=result.mask[row],
                   probes=None)


def _metrics(scene: Scene, snap: Snapshot, p_exact) -> dict:
    """The errors over the physical domain and the scene's regions, and the incoming waves' fronts and fits."""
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
    return out


def check_limits(scene: Scene, config: SolverConfig) -> list:
    """Refuse (ConfigError) a run below the resolution or past ``t_valid``; forced ones: their warnings."""
    warnings = []
    if scene.dim > 1:
        duct_box(scene, config)  # a duct too narrow for its periodic axis: named before anything runs
    # the zones' waves are held to the resolution by domain.prepare, as every scene's sources are; here only
    # the wavelength a scene without sounding zones declares
    sounding = any(z.amplitude > 0 for z in scene.zones)
    ppw = scene.wavelength / config.dx if scene.wavelength and not sounding else None
    if ppw is not None and ppw < MIN_POINTS_PER_WAVELENGTH:
        lam = ppw * config.dx
        text = (f"{ppw:.3g} points per wavelength (wavelength {lam:.4g} m, dx = {config.dx:g} m), fewer than the "
                f"{MIN_POINTS_PER_WAVELENGTH:g} the method needs (benchmarks/resolution_limit.py)")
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


def check_dim(dim, across=None) -> None:
    """ConfigError unless ``dim`` is 1, 2 or 3 and ``across`` None (1D) or a whole number of spacings >= 1."""
    if isinstance(dim, (bool, np.bool_)) or dim not in DIMS:
        raise ConfigError("dim", f"must be 1 (a tube), 2 (a duct) or 3 (a pipe), got {dim!r}")
    if across is None:
        return
    if dim == 1:
        raise ConfigError("across", "sets the spacings across the duct (dim 2) or pipe (dim 3); the 1D tube has "
                          "no cross-section: leave it out")
    if isinstance(across, (bool, np.bool_)) or not isinstance(across, (int, np.integer)) or across < 1:
        raise ConfigError("across", f"must be a whole number of particle spacings >= 1, got {across!r}")


def run_config(scene: Scene, preset=None, **method) -> SolverConfig:
    """The SolverConfig of a plane-wave scene module's ``run(preset, **method)``: METHOD_BY_DIM of the scene's
    dimension < ``preset`` (its CFL for that dimension and solver) < ``method``."""
    return presets.solver_config(preset, dim=scene.dim, defaults=METHOD_BY_DIM[scene.dim], **method)


def default_across(config: SolverConfig) -> int:
    """The fewest whole spacings across a duct that exceed two kernel supports (what a periodic axis needs)."""
    radius = get_kernel(config.kernel).radius(config.h_ratio * config.dx)
    return int(math.floor(2.0 * radius / config.dx + 1e-9)) + 1


def duct_box(scene: Scene, config: SolverConfig) -> Box:
    """The scene's box in ``scene.dim`` dimensions: [x_min, x_max] along x (open), periodic across over
    ``across`` spacings (None: :func:`default_across`); in 1D the tube [x_min, x_max]."""
    d = scene.dim
    n = scene.across if scene.across is not None else default_across(config)
    if d > 1 and n <= default_across(config) - 1:
        radius = get_kernel(config.kernel).radius(config.h_ratio * config.dx)
        raise ConfigError("across", f"{n} spacings ({n * config.dx:.4g} m) across the duct are no longer than two "
                          f"kernel supports ({2 * radius:.4g} m), which a periodic axis needs; allowed: across >= "
                          f"{default_across(config)}")
    w = n * config.dx
    return Box((scene.x_min,) + (0.0,) * (d - 1), (scene.x_max,) + (w,) * (d - 1), (False,) + (True,) * (d - 1))


def field_scene(scene: Scene, config: SolverConfig, jitter: float = 0.0, seed: int = 0, probes=None) -> FieldScene:
    """The FieldScene (model/domain.py) a plane-wave scene runs as with ``config``: the duct's box
    (:func:`duct_box`), the zones (transparent where the scene's boundaries say), its walls and layers
    (the damping layer of the 1D scene: ``absorber="damping"``), the probes (a probes.ProbeSpec along x,
    on the first row: 0 across), the exact wave along x at each particle, and the particles' ``jitter``.

    ConfigError where ``dx`` leaves the domain shorter than a kernel support (naming the domain)."""
    box = duct_box(scene, config)
    support = get_kernel(config.kernel).radius(config.h_ratio * config.dx)
    # the lattice along x (geometry.box_lattice's j0..j1), counted, not allocated: memory is checked in build
    j0, j1 = math.ceil(box.lo[0] / config.dx - 1e-9), math.floor(box.hi[0] / config.dx + 1e-9)
    span = float(j1 * config.dx - j0 * config.dx) if j1 > j0 else 0.0
    if span < support:  # the solver would say the same of the particles alone; this names the domain
        raise ConfigError("dx", f"{config.dx:g} m places {max(j1 - j0 + 1, 0)} particles along the "
                          f"{scene.x_max - scene.x_min:g} m domain [{scene.x_min:g}, {scene.x_max:g}] m, spanning "
                          f"{span:.4g} m, less than the kernel support {support:.4g} m; refine dx")
    extra = {}
    if probes is not None:
        validation.instance("probes", probes, ProbeSpec).validate(1)
        at = np.zeros((probes.positions.shape[0], scene.dim))
        at[:, 0] = probes.positions[:, 0]
        extra = dict(probes=at, probe_interval=probes.every, probe_method=probes.method)
    bnd = scene.boundaries if scene.boundaries is not None else Boundaries()
    zones = list(scene.zones)
    if bnd.transparent is not None:
        zones = [TransparentZone(z, bnd.transparent) for z in zones]

    def exact(x, t, sim):
        u = np.zeros_like(x)
        u[:, 0] = scene.exact_velocity(x[:, 0], t)
        return scene.exact_pressure(x[:, 0], t), u

    return FieldScene(name=scene.name, box=box, medium=scene.medium, t_end=scene.t_end, p_ref=scene.p_ref,
                      exact=exact, params=dict(scene.params), jitter=jitter, seed=seed, walls=tuple(bnd.walls),
                      layers=tuple(bnd.layers), absorber="damping", zones=zones, **extra)


def run_scene(scene: Scene, config: SolverConfig, jitter: float = 0.0, seed: int = 0, *, resume=None,
              checkpoint_every: int = 0, on_checkpoint=None, handle_signals: bool = True,
              checkpoint_seconds: float = 0.0, probes=None, on_check=None) -> Result:
    """Build the particles, run the solver to ``scene.t_end`` and measure the errors.

    The solver is Simulation in ``scene.dim`` dimensions (DistributedSimulation on several MPI
    ranks): a tube, a duct or a pipe; the metrics are the same in every d (in 2D/3D over
    every row, plus ``row_spread_rel``: max |p - p of the first row at the same x| / p_ref,
    0 for an exact plane wave).
    On divergence raises :class:`SimulationDiverged` whose ``partial`` is a
    :class:`Result` (``status = "diverged"``) of the last state that passed; on
    SIGINT/SIGTERM :class:`SimulationInterrupted` with a Result of status
    ``"interrupted"`` (and the solver ``state`` to resume from). ``resume``,
    ``checkpoint_every``, ``checkpoint_seconds``, ``on_checkpoint``, ``handle_signals``: see
    :meth:`Simulation.run`. Refuses runs outside :func:`check_limits`.
    ``probes``: a probes.ProbeSpec recorded in the run (None: the scene's own, if any;
    in 2D/3D on the first row);
    ``on_check(sim, step, n_steps)`` is called at every check of the run (io/output.py's
    frame and field writers take their snapshots there).
    """
    validation.instance("scene", scene, Scene).validate()
    validation.instance("config", config, SolverConfig)
    check_config(config, scene.dim)
    warnings = check_limits(scene, config)
    for _, text in warnings:
        say(config.progress, f"warning: {text} (forced)", level=30)
    probes = probes if probes is not None else scene.probes
    if on_check is not None and not callable(on_check):  # refused before anything is built
        raise ConfigError("on_check", f"must be callable or None, got {on_check!r}")

    t_setup = time.perf_counter()
    fs = field_scene(scene, config, jitter, seed, probes)
    warnings = prepare(fs, config) + warnings  # the zones' resolution (refused or forced), then the scene's limits
    sim = build(fs, config, prepared=True)
    free = sim.zone_of < 0  # neither driven by a zone nor a wall's ghost (a transparent zone's relaxed part: free)
    base = run_record(scene, config, resume, jitter)
    base.update(forced_metrics(warnings))
    lo, hi = scene.physical
    timing = {"setup_s": time.perf_counter() - t_setup}  # metrics["timing"], as a field scene's

    def probe_exact(positions, t):
        return scene.exact_pressure(positions[:, 0], t)

    def result(snap, status: str) -> Result:
        if "t_run" in timing:
            timing["stepping_s"] = time.perf_counter() - timing.pop("t_run")
        t_exact = time.perf_counter()
        along = Snapshot(snap.step, snap.t, snap.x[:, 0], snap.drho, snap.p, snap.u[:, 0])
        p_exact = scene.exact_pressure(along.x, snap.t)
        u_exact = np.zeros_like(snap.u)
        u_exact[:, 0] = scene.exact_velocity(along.x, snap.t)
        timing["exact_solution_s"] = time.perf_counter() - t_exact
        metrics = dict(base, status=status, **_metrics(scene, along, p_exact),
                       **run_metrics(sim, snap, scene.medium.c0, free), timing=dict(timing))
        metrics.update(dim=scene.dim, **_duct_metrics(snap, scene, config))
        samples = probe_samples(sim, status, snap.step, probes.every, probe_exact) if probes is not None else None
        if samples is not None:
            metrics["probes"] = probe_errors(samples, scene.p_ref)
        return Result(scene=scene, config=config, t=snap.t, positions=snap.x, p=snap.p, p_exact=p_exact,
                      velocity=snap.u, velocity_exact=u_exact, driven=~free, mask=(along.x >= lo) & (along.x <= hi),
                      metrics=metrics, status=status, probes=samples, source_weights=sim.source_weights())

    initial = None
    if scene.initial is not None:
        drho0, u0 = scene.initial(sim.particles.x[:, 0])
        u_nd = np.zeros_like(sim.particles.x)  # the velocity along x
        u_nd[:, 0] = np.where(free, u0, 0.0)
        initial = (np.where(free, drho0, 0.0), u_nd)
    check = None if on_check is None else (lambda done, n_steps: on_check(sim, done, n_steps))
    then = None
    if config.progress:  # the start line's estimate of what follows the stepping
        then = {"exact solution": exact_estimate_s(lambda x, t: (scene.exact_pressure(x[:, 0], t),
                                                                 scene.exact_velocity(x[:, 0], t)),
                                                   sim.particles.x, scene.t_end),
                "output": output_estimate_s(sim.particles.n)}

    def run():
        timing["t_run"] = time.perf_counter()
        return sim.run(scene.t_end, on_check=check, initial=initial, resume=resume, checkpoint_every=checkpoint_every,
                       on_checkpoint=on_checkpoint, handle_signals=handle_signals,
                       checkpoint_seconds=checkpoint_seconds, then=then)

    out = run_to_result(run, result)
    if scene.post is not None:
        out.metrics.update(scene.post(out))
    return out


def _duct_metrics(snap, scene: Scene, config: SolverConfig) -> dict:
    """What a duct's run says of its cross-section: rows, spacings across, and ``row_spread_rel``, the largest
    |p - p of the first row at the same x| over every row, relative to p_ref (0 for an exact plane wave)."""
    x = snap.x
    if x.shape[1] == 1:
        return {}
    nx = int(np.unique(x[:, 0]).size)
    p = np.asarray(snap.p).reshape(-1, nx)  # box_lattice runs x fastest: one row per line
    across = scene.across if scene.across is not None else default_across(config)
    return {"n_rows": int(p.shape[0]), "across": across,
            "row_spread_rel": float(np.max(np.abs(p - p[0])) / scene.p_ref)}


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
