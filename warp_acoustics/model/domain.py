"""The declaration a run of the solver is built from: a box, its medium and what is in it (:class:`FieldScene`).

Every scene ends here. A field scene (scenes/field_scene.py: point sources, pulses, media,
walls, a box in 1, 2 or 3 dimensions) is one directly; a plane-wave scene (scenes/plane_wave.py:
a tube, duct or pipe along x with source zones) declares its wave in 1D and builds its
FieldScene (:meth:`warp_acoustics.scenes.plane_wave.Scene.field_scene`). :func:`build` makes the
particles and the solver of a FieldScene (on MPI ranks, the slabs of parallel/ranks.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Dict, Optional, Sequence

from warp_acoustics import validation

from warp_acoustics.parallel import distributed
from warp_acoustics.io.progress import say
from warp_acoustics.model.resolution import check_resolution
from warp_acoustics.model.config import Medium, SolverConfig, resolve_device
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.solver import memory
from warp_acoustics.parallel.ranks import DistributedSimulation
from warp_acoustics.model.geometry import Box, ParticleSet, box_lattice
from warp_acoustics.solver.simulation import Simulation


@dataclass
class FieldScene:
    """What a d-dimensional scene declares.

    Attributes:
        name: short name (file names, titles).
        box: the domain (its periodic axes wrap).
        medium: sound speed and rest density.
        t_end: end time, s.
        p_ref: pressure the errors are relative to, Pa.
        exact: ``exact(x (N, d), t, sim) -> (p (N,), u (N, d) or None)``, the exact
            solution (``sim`` gives e.g. the sources' injected distribution).
        initial: ``initial(x) -> (p0 (N,), u0 (N, d))`` or None (rest).
        sources: point_sources.PointSource list.
        region: ``region(x) -> bool mask`` where the exact solution is valid and
            errors are measured (None: everywhere); ``region_name`` says what it is.
        params: the scene's own parameters for metrics.json.
        figure: ``figure(result, path)`` drawing the scene's PNG (None: no figure).
        source_h_ratio: source smoothing length over dx (None: solver.SOURCE_H_RATIO).
        jitter: particle disorder, fraction of dx; ``seed`` its random stream.
        walls, layers: boundaries.Wall / boundaries.Layer lists (solver/boundary_kernels.py);
            ``absorber``: what the layers do, ``damping`` or ``pml`` (Simulation).
        probes: positions (P, d), m, recorded every ``probe_interval`` steps
            (Simulation.probe_record); empty: none. ``probe_method``: ``nearest``
            (the scenes' default: the nearest particle's values) or ``sph`` (interpolated).
        regions: several media: (Medium, inside) pairs over ``medium`` (Simulation's ``regions``).
        interface_form: how the media are coupled (step_kernels.INTERFACE_FORMS).
        particles: a geometry.ParticleSet to run instead of the box's lattice (a shaped domain's fluid,
            model/filling.py, whose wall is a filling.GhostWall in ``walls``); None: the box's lattice.
        zones: plane-wave source zones (sources.SourceZone driven, zone_kernels.TransparentZone;
            Simulation's ``zones``). The plane-wave scenes (scene.Scene, any d) build theirs
            from the 1D declaration (scene.run_scene).
    """

    name: str
    box: Box
    medium: Medium
    t_end: float
    p_ref: float
    exact: Callable
    initial: Optional[Callable] = None
    sources: Sequence = ()
    region: Optional[Callable] = None
    region_name: str = "all particles"
    params: Dict[str, object] = field(default_factory=dict)
    figure: Optional[Callable] = None
    source_h_ratio: Optional[float] = None
    jitter: float = 0.0
    seed: int = 0
    walls: Sequence = ()
    layers: Sequence = ()
    probes: Sequence = ()
    probe_interval: int = 1
    probe_method: str = "nearest"
    absorber: str = "pml"
    regions: Sequence = ()
    interface_form: str = "riemann"
    zones: Sequence = ()
    particles: Optional[ParticleSet] = None

    def validate(self) -> "FieldScene":
        validation.instance("box", self.box, Box)
        validation.instance("medium", self.medium, Medium).validate()
        validation.positive("t_end", self.t_end)
        validation.positive("p_ref", self.p_ref)
        return self


def check_memory(scene: FieldScene, config: SolverConfig):
    """Refuse (ConfigError naming ``dx``) a run of ``scene`` with ``config`` whose memory estimate
    (solver/memory.py: from N of the box and dx, before anything is allocated; each MPI rank its slab)
    exceeds the memory available; returns the estimate."""
    n = memory.lattice_count(scene.box, config.dx)
    ranks = distributed.world_size()
    dim = scene.box.dim
    if ranks > 1:  # a rank's slab, its halo of two supports either side
        reach = 2 * math.ceil(get_kernel(config.kernel).radius(config.h_ratio))
        n = n // ranks + 2 * reach * max(n, 1) ** ((dim - 1) / dim) if dim > 1 else n // ranks + 2 * reach
    c_max = max([scene.medium.c0] + [m.c0 for m, _ in scene.regions])
    n_probes = len(scene.probes)
    rows = memory.probe_rows(scene.t_end, config, c_max, scene.probe_interval) if n_probes else 0
    ghosts = memory.ghosts_bound(int(n), dim, len(scene.walls), config.h_ratio, get_kernel(config.kernel))
    return memory.check_scene(int(n), dim, config, resolve_device(config.device), multi=len(scene.regions) > 0,
                              pml=len(scene.layers) > 0 and scene.absorber == "pml", n_probes=n_probes,
                              probe_rows=rows, n_ghosts=ghosts, where=f" in scene {scene.name!r}")


def prepare(scene: FieldScene, config: SolverConfig) -> list:
    """The checks of a run before anything is allocated: ``scene`` validated, its memory estimate
    (:func:`check_memory`) and every source's resolution (model/resolution.py) refused in one line where
    they fail. Returns the warnings of what ``config`` forced, as (kind, text) pairs (kind
    ``under_resolved``), each also said on the progress; runs record them in metrics.json
    (``forced``, ``warnings``)."""
    scene.validate()
    check_memory(scene, config)  # before the particle set: refused in one line where it cannot fit
    c0_min = min([scene.medium.c0] + [m.c0 for m, _ in scene.regions])
    forced = [("under_resolved", text) for text in
              check_resolution(scene.sources, scene.zones, c0_min, config.dx, config.allow_under_resolved)]
    for _, text in forced:
        say(config.progress, f"warning: {text} (forced)", level=30)
    return forced


def forced_metrics(forced: Sequence) -> dict:
    """What metrics.json says of the (kind, text) warnings of a forced run: ``forced`` (kinds) and
    ``warnings`` (texts); nothing where none was forced."""
    return dict(forced=[k for k, _ in forced], warnings=[t for _, t in forced]) if forced else {}


def build(scene: FieldScene, config: SolverConfig, prepared: bool = False) -> Simulation:
    """The particles and the solver of ``scene`` with ``config`` (nothing run); :func:`prepare` first
    unless ``prepared`` says the caller ran it (to keep its warnings)."""
    if not prepared:
        prepare(scene, config)
    particles = scene.particles if scene.particles is not None else box_lattice(scene.box, config.dx,
                                                                                  jitter=scene.jitter, seed=scene.seed)
    extra = {}
    if len(scene.walls) or len(scene.layers) or len(scene.probes):
        extra = dict(walls=scene.walls, layers=scene.layers, probes=scene.probes, probe_interval=scene.probe_interval,
                     absorber=scene.absorber, probe_method=scene.probe_method)
    # several MPI ranks (mpiexec): the slabs of parallel/ranks.py
    make = DistributedSimulation if distributed.world_size() > 1 else Simulation
    return make(particles, scene.medium, config, sources=scene.sources,
                source_h_ratio=scene.source_h_ratio, regions=scene.regions, interface_form=scene.interface_form,
                **(dict(zones=scene.zones) if len(scene.zones) else {}), **extra)
