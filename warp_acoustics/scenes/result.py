"""The result of every run — a plane-wave scene's (scenes/plane_wave.py) and a field scene's
(scenes/field_scene.py) alike — and the files it writes.

One type, one probe representation (model/probes.ProbeSamples), one :meth:`Result.save`, and
the parts of a result that do not depend on the kind of scene: the run's own numbers for
metrics.json (:func:`run_metrics`), the probes' record (:func:`probe_samples`) and the stop and
failure handling that turns a solver's partial state into a result (:func:`run_to_result`).
What depends on the scene — its exact solution, where errors are measured, the errors'
metrics, its figure — the scene's module supplies.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

import numpy as np

from warp_acoustics.errors import SimulationDiverged, SimulationInterrupted
from warp_acoustics.io import files
from warp_acoustics.physics import analytic
from warp_acoustics.io.output import probe_figure
from warp_acoustics.model.config import SolverConfig
from warp_acoustics.model.probes import ProbeSamples


@dataclass(kw_only=True)
class Result:
    """A finished (or diverged, or interrupted) run of any scene in d = 1, 2 or 3 dimensions.

    Attributes:
        scene: what was run: a plane-wave ``Scene`` (scenes/plane_wave.py) or a ``FieldScene``
            (model/domain.py). Its ``name`` names the files; its ``figure(result, path)``, where
            not None, draws ``<name>.png``.
        config: the solver configuration.
        t: time of the fields, s.
        positions: the particles' positions, m, shape (N, d) in every d (1D: (N, 1)).
        p, p_exact: numerical and exact pressure at ``t``, Pa, shape (N,); p_exact NaN where the
            scene has no exact solution.
        velocity: the particles' velocity at ``t``, m/s, shape (N, d).
        velocity_exact: the exact velocity, m/s, (N, d), or None where the scene does not know it.
        driven: True where a source zone prescribes the state, shape (N,) bool.
        mask: True where the errors of metrics.json are measured, shape (N,) bool.
        metrics: the numbers written to metrics.json.
        status: ``"ok"``, ``"diverged"`` or ``"interrupted"``.
        probes: the probes' samples (probes.ProbeSamples: positions (M, d), p (S, M), u (S, M, d)),
            or None without probes.
        source_weights: per point source, (particle indices, ŵ) of its injected distribution.

    Built by keyword only. Along the x axis (the waves' axis of a plane-wave scene) — the arrays a 1D scene is read
    through: ``x`` = positions[:, 0], m; ``u`` = velocity[:, 0], m/s; ``u_exact`` =
    velocity_exact[:, 0] (or None), m/s; each shape (N,).

    :meth:`save` writes into a folder ``result.npz`` (the fields: ``x``, ``p``, ``p_exact``, ``u``,
    ``u_exact`` where known, ``driven``, ``t``, ``positions``, ``velocity``, ``velocity_exact``
    where known, ``mask``; the same with probes or without), ``metrics.json``, with probes their
    whole record in ``probes.npz`` and ``probes.csv`` (model/probes.py), and unless
    ``figures=False`` the scene's figure and ``probes.png``.
    """

    scene: object
    config: SolverConfig
    t: float
    positions: np.ndarray
    p: np.ndarray
    p_exact: np.ndarray
    velocity: np.ndarray
    velocity_exact: Optional[np.ndarray]
    driven: np.ndarray
    mask: np.ndarray
    metrics: dict
    status: str = "ok"
    probes: Optional[ProbeSamples] = None
    source_weights: list = field(default_factory=list)

    @property
    def dim(self) -> int:
        """Spatial dimension d."""
        return int(self.positions.shape[1])

    @property
    def x(self) -> np.ndarray:
        """Positions along x, m, (N,)."""
        return self.positions[:, 0]

    @property
    def u(self) -> np.ndarray:
        """Velocity along x, m/s, (N,)."""
        return self.velocity[:, 0]

    @property
    def u_exact(self) -> Optional[np.ndarray]:
        """Exact velocity along x, m/s, (N,), or None."""
        return None if self.velocity_exact is None else self.velocity_exact[:, 0]

    def arrays(self) -> dict:
        """What result.npz holds (see the class doc), name -> array."""
        out = dict(x=self.x, p=self.p, p_exact=self.p_exact, u=self.u)
        if self.velocity_exact is not None:
            out["u_exact"] = self.u_exact
        out.update(driven=self.driven, t=np.float64(self.t), positions=self.positions, velocity=self.velocity)
        if self.velocity_exact is not None:
            out["velocity_exact"] = self.velocity_exact
        out["mask"] = self.mask
        return out

    def save(self, out_dir, figures: bool = True) -> Path:
        """Write result.npz, the probes' files, (``figures``) the figures and, last, metrics.json into
        ``out_dir``; ``metrics["timing"]["output_s"]`` is the wall time of the writing before metrics.json
        (written even where a figure fails, which then raises)."""
        t0 = time.perf_counter()
        out = files.prepare_output_dir(out_dir)
        try:
            files.write_npz(out / "result.npz", **self.arrays())
            if self.probes is not None:
                self.probes.save(out)  # probes.csv, probes.npz
            if figures:
                draw = getattr(self.scene, "figure", None)
                if draw is not None:
                    draw(self, out / f"{self.scene.name}.png")
                if self.probes is not None:
                    with files.atomic_file(out / "probes.png", "wb") as f:
                        probe_figure(self.probes, f, self.scene.name)
        finally:
            self.metrics.setdefault("timing", {})["output_s"] = time.perf_counter() - t0
            files.write_json(out / "metrics.json", self.metrics)
        return out


def exact_estimate_s(exact: Callable, x: np.ndarray, t: float, *args) -> float:
    """Seconds ``exact(x, t, *args)`` will take on all N points ``x`` (N, d), from two timed evaluations on
    evenly spread subsets of m and 2m points (m about N / 128, at least 64): fixed + per point x N, each
    fitted from the two (a cost that does not grow with the points, such as a table or the sources'
    images, is the fixed part; physics/analytic.as_if_scaled makes a subset build the whole set's table). About 3 m / N of the evaluation's own time; NaN where a subset's evaluation
    fails (the evaluation after the run then says why)."""
    n = x.shape[0]
    m = min(n // 2, max(64, n // 128))
    if m < 1:
        return 0.0
    spent = []
    for count in (m, 2 * m):
        pick = np.linspace(0, n - 1, count).astype(np.int64)
        t0 = time.perf_counter()
        try:
            with analytic.as_if_scaled(n / count):  # a 2D table chosen and sized as for all N points
                exact(x[pick], t, *args)
        except Exception:  # noqa: BLE001 (an estimate only: the evaluation after the run says what is wrong)
            return float("nan")
        spent.append(time.perf_counter() - t0)
    per_point = max(spent[1] - spent[0], 0.0) / m
    return max(spent[0] - per_point * m, 0.0) + per_point * n


def output_estimate_s(n: int) -> float:
    """Seconds :meth:`Result.save` will take for N = ``n`` particles, figures included: a fixed part (the
    figure's drawing, the files' opening) and a part per particle (the arrays' compression, the particles
    drawn), fitted to the ``output_s`` of the scenes' default runs (benchmarks/run_estimate.py)."""
    return OUTPUT_FIXED_S + OUTPUT_PER_PARTICLE_S * n


#: the fixed and per-particle parts of :func:`output_estimate_s` (benchmarks/run_estimate.py measures them)
OUTPUT_FIXED_S = 1.9
OUTPUT_PER_PARTICLE_S = 3.8e-6


def probe_samples(sim, status: str, step: int, every: int, exact: Optional[Callable] = None) -> Optional[ProbeSamples]:
    """The probes' record of ``sim``'s run (sampled every ``every`` steps) as probes.ProbeSamples, or None without
    probes.

    A finished run (``status`` ok): the whole record; a stopped or diverged one: up to ``step``, the
    state kept (a diverged run's record holds steps past it). ``exact(positions (M, d), t) -> p (M,)``, Pa:
    the samples' exact pressure (ProbeSamples.p_exact; None: unknown)."""
    record = sim.probe_record(None if status == "ok" else step)
    if record is None:
        return None
    return ProbeSamples.from_record(record, every, exact)


def run_metrics(sim, snap, c0: float, free: np.ndarray) -> dict:
    """The run's own numbers for metrics.json, whatever the scene: time, sizes, steps, dt, h, CFL, neighbours
    per free particle (``free`` (N,) bool), times, throughput, memory, device, precision, the structure and
    search as run, and on several ranks the halo's and each rank's numbers."""
    counts = sim.neighbour_counts
    wall = getattr(sim, "wall_time_s", float("nan"))
    n = sim.particles.n
    out = {
        "t": snap.t, "n_particles": n, "n_free": int(free.sum()), "n_steps": int(snap.step), "dt": sim.dt,
        "h": sim.h, "cfl_effective": c0 * sim.dt / sim.h, "cfl_limit": sim.cfl_limit,
        "neighbours_per_particle": float(np.median(counts[:free.size][free])) if counts is not None and free.any()
        else None,
        "wall_time_s": wall, "cpu_time_s": getattr(sim, "cpu_time_s", float("nan")),
        "particle_steps_per_s": n * snap.step / wall if wall and wall > 0 else None,
        "setup_time_s": sim.neighbour_time_s, "compile_time_s": sim.compile_time_s + sim.load_time_s,
        "memory_bytes": sim.memory_bytes(), "device": str(sim.device), "precision": sim.config.precision,
        # the most device bytes held while setting up (a rank's: ranks; one process: its memory_bytes)
        "setup_memory_bytes": getattr(sim, "setup_memory_bytes", None) or sim.memory_bytes(),
        "ranks": getattr(sim, "ranks", 1),
        **structure_metrics(sim.structure.kind, sim.config),
    }
    if out["ranks"] > 1:  # the slowest rank's seconds in the halo exchange, each rank's CPU seconds
        out.update(halo_time_s=sim.halo_time_s, halo_particles=sim.halo_sizes, slab_axis=sim.slab_axis,
                   cpu_time_s_per_rank=getattr(sim, "cpu_times_s", None),
                   halo_time_s_per_rank=getattr(sim, "halo_times_s", None),
                   halo_wait_s_per_rank=getattr(sim, "halo_wait_s", None),
                   halo_stage_s_per_rank=getattr(sim, "halo_stage_s", None), decomposition=sim.mode,
                   setup_memory_bytes_per_rank=sim.setup_memory_bytes_per_rank,
                   setup_rss_bytes_per_rank=sim.setup_rss_bytes_per_rank, whole_build=sim.whole_build)
    return out


def run_record(scene, config: SolverConfig, resume=None, jitter: Optional[float] = None) -> dict:
    """What metrics.json says of the run before it starts: scene, its parameters, config, versions, time,
    the particles' jitter where the scene has one, and the step resumed from."""
    out = {"scene": scene.name, "scene_params": dict(scene.params), "config": config.as_dict()}
    if jitter is not None:
        out["jitter"] = jitter
    out.update(versions=files.versions(), created=time.strftime("%Y-%m-%dT%H:%M:%S%z"))
    if resume is not None:
        out["resumed_from_step"] = int(np.asarray(resume.get("step", -1)))
    return out


def structure_metrics(kind: str, config: SolverConfig) -> dict:
    """What metrics.json says of the neighbours, as run: ``structure``, the one the solver built
    (``kind``: band, search, lattice, csr), and ``search``, what searched (config.search), or
    ``none`` where nothing did (the lattice's fixed offsets)."""
    return {"structure": kind, "search": "none" if kind == "lattice" else config.search}


def run_to_result(run: Callable, result: Callable):
    """``result(run(), "ok")``; a run that stops early re-raises with its partial state made a result too.

    ``result(snapshot, status)`` turns a solver's snapshot into the scene's result. On
    SimulationInterrupted the partial gets status ``interrupted`` (metrics: interrupted_by,
    interrupted_step); on SimulationDiverged ``diverged`` (failure, failed_step, failed_time).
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
