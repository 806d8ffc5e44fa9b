"""The d-dimensional solver (d = 1, 2, 3): eqs. (4)-(6) on fixed particles, leapfrog, on Warp.

PDE (linear acoustics, about rest): ∂δρ/∂t = -ρ0 ∇·u (+ ρ0 Σ_s Q_s(t) δ(x - x_s)),
ρ0 ∂u/∂t = -∇p, p = c0^2 δρ — discretised by the SPH sums of solver/step_kernels.py
over a neighbour structure built once (structures/), and by the kick-drift-kick
leapfrog of solver/stepper.py (δρ at whole steps, u at half steps; second order in
time, one evaluation of each rate per step).

Stability: on the lattice, CFL = c0 dt / h <= 2 / (h max_k |g(k)|) over every
wavevector k (:func:`warp_acoustics.physics.stability.max_stable_cfl`, with the density diffusion's
damping when it is on); a larger CFL, or a diffusion that lowers the limit below the CFL, is
refused unless ``allow_unstable``.

The parts, each small and each in its own module, talking through public methods:

* set-up (here, with solver/particle_setup.py) — particles and neighbours (the structure,
  the gradient correction folded into its weights once), media, walls' cut and ghosts,
  probes' tables, zones' plan, sources' weights;
* the device state — :class:`~warp_acoustics.solver.state_arrays.StateArrays`
  (solver/state_arrays.py): every array of the run, what it holds, to and from NumPy;
* the step — :class:`~warp_acoustics.solver.stepper.Stepper` (solver/stepper.py): the
  drift and the kick (two launches plus one per point source), the zones', walls' and
  layers' share after each (solver/boundary_step.py's
  :class:`~warp_acoustics.solver.boundary_step.BoundaryStep`), the probes' record
  (solver/probe_recorder.py's :class:`~warp_acoustics.solver.probe_recorder.ProbeRecorder`),
  and the CUDA graph of a chunk of steps;
* the guard — acoustic energy and finiteness every ``check_interval`` steps;
  the energy may not exceed ``energy_growth_limit`` times the initial energy
  plus the work the sources did on the field; the loop of checks, the start
  line and progress bar, and SIGINT/SIGTERM stopping the run at the next check
  are the shared run loop's (solver/run_loop.py), as for the 1D solver;
* state in and out — :meth:`Simulation.snapshot`, the last good state kept
  on the device for :class:`SimulationDiverged`, :meth:`Simulation.checkpoint_state`
  and ``run(resume=...)`` (solver/run_state.py checks what comes in);
* for a caller that steps it itself (parallel/ranks.py's ranks), the public halves of
  :meth:`Simulation.run` — ``schedule``, ``start``, ``step``, ``energy`` (over ``owned``),
  ``work``, ``keep_good``, ``good_snapshot``, ``check_resume``, ``load_state``, ``run_info`` —
  and ``slab``, the run restricted to a rank's particles (the 1D Simulation's names where
  it has the concept); no other module reads its private attributes, nor those of its
  parts (tests/test_public_interfaces.py);
* several media (``regions``) — ρ0 and c0 per particle, masses m_j = ρ0_j V_j,
  p_i = c0_i^2 δρ_i, the time step and the CFL number from the fastest medium,
  and an interface form (step_kernels.INTERFACE_FORMS) that couples them. The
  structure then stores geometric weights V_j ∇_i W_ij (the lattice structure
  keeps its one weight per offset: the volumes are equal, only the masses
  differ) and the kernels read per-particle ρ0, c0 and Z = ρ0 c0 arrays (point sources
  inject with their particles' own ρ0 and c0; walls' ghosts take their partners' media,
  layers and probes each particle's own: solver/boundary_kernels.py); with one medium none of this
  is compiled in (the kernels and weights are the ones above).

The 1D scenes run on solver.Simulation, whose banded neighbour table is the 1D
fast path; this solver runs d = 1 too, through the lattice, the CSR or that same
band (``structure="band"``, and ``auto`` at d = 1: structures/band.py, the fast path's
weights and loop; particles sorted by x, walls' ghosts in the band's order), which the tests
use to cross-check the two.
"""

from __future__ import annotations

import copy
import math
import time
from typing import Dict, Optional, Sequence

import numpy as np
import warp as wp

from warp_acoustics.solver import boundary_kernels as bnd
from warp_acoustics.solver import step_kernels as eqn
from warp_acoustics.io import progress as report
from warp_acoustics.solver import memory, zone_kernels
from warp_acoustics import validation
from warp_acoustics.errors import ConfigError
from warp_acoustics.physics import high_order
from warp_acoustics.physics.diffusion import Diffusion
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.model.probes import METHODS as PROBE_METHODS
from warp_acoustics.model.geometry import ParticleSet
from warp_acoustics.solver.run_loop import Parts, RunLoop, check_run_arguments, chunk_schedule
from warp_acoustics.model.config import PRECISIONS, Medium, SolverConfig, check_config, resolve_device
from warp_acoustics.solver.particle_setup import (SOURCE_H_RATIO, all_points, assign_media, build_structure,
                                                 check_geometry, check_sources, correct_weights, source_weights,
                                                 structure_kind)
from warp_acoustics.solver.run_state import Snapshot, check_resume_state, initial_state
from warp_acoustics.solver.boundary_step import BoundaryStep
from warp_acoustics.solver.moving_sources import MovingSources, check_moving
from warp_acoustics.solver import moving_walls
from warp_acoustics.solver.probe_recorder import ProbeRecorder
from warp_acoustics.solver.state_arrays import StateArrays
from warp_acoustics.solver.stepper import Stepper
from warp_acoustics.physics.high_order_interface import check_media as image_check
from warp_acoustics.solver import high_order_interface as image_correction
from warp_acoustics.solver.high_order_interface import ImageCorrection, build as image_pairs
from warp_acoustics.structures.band import ghost_order, sorted_along_x

ND_SEARCHES = ("hashgrid", "allpairs")
ABSORBERS = ("damping", "pml")


class Simulation:
    """SPH linear acoustics on a fixed particle set in 1, 2 or 3 dimensions.

    Args:
        particles: a geometry.ParticleSet (positions (N, d) float64, volumes, box).
        medium: sound speed and rest density.
        config: the method (dx, h_ratio, kernel, cfl, precision, device, correction,
            formulation, graph, guard; ``structure``: ``auto`` (in 1D the band where the
            particles are sorted by x; else the lattice structure on an exact lattice where it
            applies and ``search`` is hashgrid, else CSR; with ``update="every_step"`` the search
            structure, structures/search.py, which finds the neighbours and weights in every
            rate call), ``lattice``, ``csr`` or, in 1D, ``band`` (particles sorted by x, walls'
            ghosts included); ``search`` fills the CSR and the band).
        sources: point_sources.PointSource list (volume velocity Q(t) each); one with a moving
            ``path`` (model/source_paths.py) is injected where it is in every step, its weights
            found on the device (solver/moving_sources.py), at Mach <= source_paths.MAX_MACH.
        source_h_ratio: smoothing length of the source distribution over dx
            (default SOURCE_H_RATIO). A source spread over the method's own h
            (1.3 dx) pumps grid-scale noise into its core that the wave carries
            away; spread over 3 dx it excites the resolved waves only, and much
            wider it smears the source itself (docs/multidimensional.md).
        walls: boundaries.Wall list: rigid / pressure-release planes normal to an
            open axis, by mirror particles (solver/boundary_kernels.py); the particles beyond
            a wall are cut away. A model/wall_paths.MovingWall among them moves through the fixed
            particles (solver/moving_walls.py: one medium, no fixed walls, zones or point sources beside it). With walls the structure is CSR, or in 1D the band (the
            ghosts after the particles in structures/band.ghost_order).
        layers: boundaries.Layer list: graded damping layers on open axes.
        absorber: what the layers do: ``pml`` (default: the split-field perfectly
            matched layer of boundary_kernels.make_pml_kernels, only the progress into the
            layer is damped) or ``damping`` (δρ and u damped at the rate σ,
            model/boundaries.py's layer; it reflects more at oblique incidence).
        probes: positions (P, d), m: each records p and u every ``probe_interval``
            steps (:meth:`probe_record`), by ``probe_method`` (probes.METHODS):
            ``sph`` (default) the Shepard-normalised SPH interpolation at the probe over
            the particles and walls' ghosts within the kernel support (the pressure
            interpolated, p_j = c0_j^2 δρ_j: continuous across an interface), or
            ``nearest`` the values of the particle nearest to it (the probe moves there:
            the record says where and how far).
        regions: several media: a sequence of (Medium, inside) pairs, ``inside(x (N, d))
            -> bool mask``; a particle takes the medium of the last region that contains
            it, ``medium`` where none does. Empty (default): one medium, ``medium``.
        interface_form: how the media are coupled (step_kernels.INTERFACE_FORMS;
            read only with ``regions``).
        zones: plane-wave source zones (solver/zone_kernels.py): sources.SourceZone (driven: the
            wave prescribed) or zone_kernels.TransparentZone (relaxing towards it), each a
            slab across the box at an open end of its ``axis``, in one medium; their
            particles start on their wave (``initial`` is not read there).
        host_only: the host's set-up alone (checks, media, walls' cut and ghosts, layers, probes' tables,
            zones' plan ``zone_plan``, sources' weights): no structure, no device arrays, not runnable;
            the template of :meth:`slab` from which ranks builds each rank's own slab.
    """

    def __init__(self, particles: ParticleSet, medium: Medium, config: SolverConfig, sources: Sequence = (),
                 source_h_ratio: float = None, regions: Sequence = (),
                 interface_form: str = "riemann", walls: Sequence = (), layers: Sequence = (),
                 probes: Sequence = (), probe_interval: int = 1, absorber: str = "pml",
                 probe_method: str = "sph", zones: Sequence = (), host_only: bool = False):
        validation.instance("particles", particles, ParticleSet)
        validation.instance("medium", medium, Medium)
        particles.validate()
        self.dim = particles.dim
        self.cfl_limit = check_config(config, self.dim)
        self.config, self.medium, self.particles = config, medium.validate(), particles
        walls, self.moving_walls = moving_walls.split_walls(walls)
        self._assign_media(regions, interface_form)
        structure = config.structure
        if structure == "auto" and config.update == "once" and sorted_along_x(particles.x):  # d = 1: the fast path
            structure = "band"
        self.kernel = get_kernel(config.kernel)
        self.device = resolve_device(config.device)
        self.scalar = PRECISIONS[config.precision]
        self.h = config.h_ratio * config.dx
        self.radius = self.kernel.radius(self.h)
        check_geometry(self.particles, self.radius)
        self.sources = tuple(sources)
        self.source_h_ratio = source_h_ratio
        check_sources(self.sources, self.particles.box, self.dim)
        self._walls_layers = (tuple(walls), tuple(layers))
        check_moving(self.sources, self.c_max, host_only)
        moving_walls.check_scene(self.moving_walls, walls, zones, self.sources, self.multi, host_only, self.c_max)
        self.boundary = None
        self._n_all = particles.n
        self.absorber = validation.choice("absorber", absorber, ABSORBERS)
        if len(zones):
            zone_kernels.check_boundaries(zones, walls, layers, self.radius)
        if len(walls) or len(layers):
            self._prepare_boundaries(walls, layers, source_h_ratio)
            if self.boundary.ghost_x.shape[0] and structure == "lattice":
                raise ConfigError("structure", "walls need the CSR structure (their ghosts are not on the lattice)")
            if self.boundary.ghost_x.shape[0] and structure == "band":  # the ghosts in the band's order
                b = self.boundary
                self.boundary = b.with_ghost_order(ghost_order(self.particles.x[:, 0], b.ghost_x[:, 0]))
            elif self.boundary.ghost_x.shape[0]:
                structure = "csr"
        self._probe_index = self._probe_table = self._probe_requested = None
        self.probe_method = None  # without probes
        self.owned = None  # (lo, hi): the particles energy() sums (None: every real one); see slab()
        self.run_info = None  # the run loop's schedule and e0, which checkpoint_state records
        if len(probes):
            self.probe_method = validation.choice("probe_method", probe_method, PROBE_METHODS)
            if probe_method == "nearest":
                self._probe_index, self._probe_requested = bnd.nearest_particles(self.particles.x, particles.box,
                                                                                 probes)
            else:
                x_all, v_all = self._all_points()
                index, weight, self._probe_requested = bnd.interpolation_table(
                    x_all, v_all, particles.box, probes, self.kernel, self.h, walls)
                self._probe_table = (index, weight)
            self.probe_interval = validation.positive_int("probe_interval", probe_interval)

        self.zones = None  # zone_kernels.Zones: the source zones on the device
        self.zone_plan = None  # zone_kernels.PreparedZones of the whole set (host), None without zones
        if len(zones):
            p = self.particles
            prepared = zone_kernels.prepare_zones(zones, p.x, p.volume, p.box, p.dx, self.radius, self.rho0_i, self.c0_i)
            self.zone_plan = prepared
            if not host_only:
                self.zones = zone_kernels.Zones(prepared, p.x, self.dim, self.scalar, self.device, self.form,
                                              config.formulation == "linear")

        image_check(config, self.interface_form, self.rho0_i, self.c0_i)  # order 4 across an interface
        high_order.check_scene(config, particles, self.multi, len(walls) + len(layers), len(zones), walls)  # as given
        self.structure_request = structure  # what build_structure is asked for (csr where walls have ghosts)
        if host_only:  # the host's set-up alone: ranks builds each rank's structure and arrays (slab)
            self.structure = self.kgc_matrices = self.state = self.stepper = None
            self._source_weights = [source_weights(s, self.particles, self.kernel, source_h_ratio)
                                    for s in self.sources]
            self.neighbour_time_s = 0.0
            return
        t0 = time.perf_counter()
        kind = structure_kind(structure, config, self.particles)
        memory.check_scene(self.particles.n, self.dim, config, self.device, kind=kind, multi=self.multi,  # before allocating
                           n_ghosts=0 if self.boundary is None else self.boundary.ghost_x.shape[0],
                           pml=len(layers) > 0 and self.absorber == "pml")
        self.structure = build_structure(kind, config, self.particles, self.boundary, self.weight_rho0(), self.kernel,
                                         self.h, self.scalar, self.device)
        if self.structure.counts.min(initial=1) == 0:
            raise ConfigError("h_ratio", "some particles have no neighbour within the kernel support")
        self.kgc_matrices = None
        if config.order != 2:  # the fitted gradient, folded into the weights (it includes the correction's)
            self._fold_order(config.cfl * self.h / self.medium.c0)
        elif config.correction == "kgc":  # folded into the structure's weights
            self.kgc_matrices = correct_weights(self.structure, self.particles, self.boundary, self.kernel,
                                                config.h_ratio, self.weight_rho0())
        self._source_weights = [source_weights(s, self.particles, self.kernel, source_h_ratio)
                                for s in self.sources]
        wp.synchronize_device(self.device)
        self.neighbour_time_s = time.perf_counter() - t0
        self._allocate()
        self._prepare()

    @property
    def zone_of(self) -> np.ndarray:
        """The source zone prescribing each real particle, int32 (N,): its index in ``zones``, -1 where none
        does (free particles, and those a transparent zone relaxes towards its wave)."""
        out = np.full(self.particles.n, -1, dtype=np.int32)
        if self.zone_plan is not None:
            out[self.zone_plan.driven] = self.zone_plan.driven_zone
        return out

    # -- set-up -------------------------------------------------------------

    def _assign_media(self, regions, interface_form):
        """rho0_i, c0_i (host float64 (N,)), the form index (-1: one medium) and what follows from them."""
        self.rho0_i, self.c0_i, self.form = assign_media(self.particles, self.medium, regions, interface_form)
        self.multi = self.form >= 0
        self.c_max = float(self.c0_i.max())
        self.interface_form = interface_form if self.multi else None

    def _prepare_boundaries(self, walls, layers, source_h_ratio):
        """Cut at the walls, make the ghosts (appended after the real particles), grade the layers."""
        p, hs = self.particles, (source_h_ratio if source_h_ratio is not None else SOURCE_H_RATIO) * self.particles.dx
        supports = [(np.asarray(s.position, dtype=np.float64), self.kernel.radius(hs)) for s in self.sources]
        c0 = self.c0_i if self.multi else self.medium.c0  # several media: each layer particle's own
        b = bnd.prepare_boundaries(p.x, p.volume, p.box, p.dx, walls, layers, self.radius, c0, supports)
        if not np.all(b.keep):
            self.particles = ParticleSet(p.x[b.keep], p.volume[b.keep], p.box, None, p.dx).validate()
            self.rho0_i, self.c0_i = self.rho0_i[b.keep], self.c0_i[b.keep]
            self.c_max = float(self.c0_i.max())
        self.boundary = b
        self._n_all = self.particles.n + b.ghost_x.shape[0]

    def _all_points(self):
        """(positions (N + G, d), volumes (N + G,)): the real particles, then the ghosts."""
        return all_points(self.particles, self.boundary)

    def weight_rho0(self) -> float:
        """The density folded into the stored weights: ρ0 with one medium, 1 (volumes only) with several."""
        return 1.0 if self.multi else self.medium.rho0

    def source_weights(self):
        """Per source, (indices, ŵ) as NumPy arrays: the injected distribution (for exact solutions)."""
        return [(i.copy(), w.copy()) for i, w in self._source_weights]

    # -- what a caller that steps it itself reads, and its slabs (parallel/ranks.py) ------

    @property
    def n_all(self) -> int:
        """Particles the state arrays hold: the real ones, then the walls' ghosts (N + G)."""
        return self._n_all

    @property
    def probe_index(self) -> Optional[np.ndarray]:
        """Nearest probes: the particle each records ((P,) int); None otherwise."""
        return self._probe_index

    @property
    def probe_table(self) -> Optional[tuple]:
        """SPH probes: (index (P, K) int, weight (P, K) float64), the particles (walls' ghosts from N on)
        and Shepard-normalised weights each probe sums; None otherwise."""
        return self._probe_table

    @property
    def probe_requested(self) -> Optional[np.ndarray]:
        """The probes' positions asked for, m, (P, d); None without probes."""
        return self._probe_requested

    def slab(self, order: np.ndarray, structure, *, owned: tuple, boundary=None, source_weights: Sequence = (),
             probe_index=None, probe_table=None, probe_requested=None, zones=None,
             diffusion_values=None) -> "Simulation":
        """This run restricted to the particles ``order``, its arrays allocated and its kernels loaded.

        ``order``: whole-set indices, the real particles (< N) first, then the walls' ghosts (N + g); the
        slab's particles, ρ0 and c0 are the real ones', in that order. ``structure``: its neighbour
        structure over the slab's numbering; ``boundary``: its boundary_kernels.PreparedBoundaries (None: none);
        ``source_weights``: per source (slab indices int32, ŵ); the probes it records (nearest: its
        particles; SPH: the table in slab indices; and the positions asked for); ``zones``: its
        zone_kernels.Zones; ``owned`` = (lo, hi): the slab's own particles, those :meth:`energy` sums;
        ``diffusion_values``: the density diffusion's pair weights of the slab's rows, taken from the
        whole set's (:meth:`diffusion_pair_values`; None: computed from the slab's geometry).
        The set-up's checks are this run's (the whole set's); the slab takes no halo (set ``halo``).
        """
        local = copy.copy(self)
        order = np.asarray(order)
        real = order[:int(np.sum(order < self.particles.n))]
        p = self.particles
        local.particles = ParticleSet(p.x[real], p.volume[real], p.box, None, p.dx)
        local.rho0_i, local.c0_i = self.rho0_i[real], self.c0_i[real]
        local._n_all = int(order.size)
        local.boundary, local.structure, local.zones = boundary, structure, zones
        local.zone_plan = zones.prepared if zones is not None else None  # the slab's share, in its numbering
        local._source_weights = list(source_weights)
        local._probe_index, local._probe_table, local._probe_requested = probe_index, probe_table, probe_requested
        local.halo, local.kgc_matrices, local.run_info = None, None, None
        local.owned = (int(owned[0]), int(owned[1]))
        local.diffusion_values = diffusion_values
        local._allocate()
        local._prepare()
        return local

    def _allocate(self):
        """The run's device state (solver/state_arrays.py) for the particles and the walls' ghosts."""
        p, m = self.particles, self.medium
        rho0, c0 = self.media_with_ghosts() if self.multi else (m.rho0, m.c0)
        self.state = StateArrays(self._n_all, p.volume, self.dim, self.scalar, self.device, rho0, c0, self.multi)

    def media_with_ghosts(self) -> tuple:
        """(ρ0 (N + G,), c0 (N + G,)) per particle, kg/m^3 and m/s: the real particles', then each
        wall's ghost's, which is its partner's (boundary_kernels.extend_to_ghosts)."""
        b = self.boundary
        if b is None or not b.partner.size:
            return self.rho0_i, self.c0_i
        return bnd.extend_to_ghosts(self.rho0_i, b.partner), bnd.extend_to_ghosts(self.c0_i, b.partner)

    @property
    def _has_probes(self) -> bool:
        return self._probe_index is not None or self._probe_table is not None

    def _prepare(self):
        """The step (solver/stepper.py) and its parts on the state, every kernel loaded."""
        self.linear = self.config.formulation == "linear"
        st = self.state
        boundary = probes = None
        if self.boundary is not None:
            boundary = BoundaryStep(self.boundary, st, self.structure, self.particles.n, self.absorber == "pml",
                                    self.medium, self.form, self.linear, self._share)
        if self._has_probes:
            probes = ProbeRecorder(st, self.probe_interval, self.medium.c0, self._probe_index, self._probe_table)
        self._diffusion = self._make_diffusion(boundary)
        fixed = [k for k, s in enumerate(self.sources) if not s.moves]
        moving = self._moving_sources()
        walls_moving = None
        if self.moving_walls:  # solver/moving_walls.py
            p, m = self.particles, self.medium
            walls_moving = moving_walls.MovingWalls(self.moving_walls, p.x, p.volume, p.dx, self.radius, p.box,
                                                    self._walls_layers[1], m.rho0, m.c0, self.scalar, self.device,
                                                    self.linear)
        self.stepper = Stepper(st, self.structure, self.particles.n, self.medium, self.form, self.linear,
                               sources=[self.sources[k] for k in fixed],
                               source_weights=[self._source_weights[k] for k in fixed], zones=self.zones,
                               boundary=boundary, probes=probes, share=self._share, moving=moving,
                               diffusion=self._diffusion, walls_moving=walls_moving, image=self._image_correction())
        self._energy_kernel = eqn.make_aux_kernels(self.dim, self.scalar, self.form)[2]
        kernels = self.stepper.kernel_list() + [self._energy_kernel]
        t0 = time.perf_counter()
        wp.force_load(device=self.device, modules=list({k.module.name: k.module for k in kernels}.values()))
        self.load_time_s = time.perf_counter() - t0
        self.compile_time_s = 0.0

    def _image_correction(self):
        """Order 4 across an interface: the image correction on the device (solver/high_order_interface.py)."""
        pairs = getattr(self, "_image_pairs", None)
        if pairs is None or not len(pairs[0]) or not image_correction.ENABLED:
            return None
        return ImageCorrection(self.particles.n, self.dim, self.scalar, self.device, *pairs)

    def _moving_sources(self):
        """The moving sources on the device (solver/moving_sources.py), or None without one."""
        moving = [s for s in self.sources if s.moves]
        if not moving:
            return None
        p = self.particles
        hs = (self.source_h_ratio if self.source_h_ratio is not None else SOURCE_H_RATIO) * p.dx
        walls, layers = self._walls_layers
        return MovingSources(moving, p.x, p.volume, p.box, self.kernel, hs, self.scalar, self.device, self.form,
                             walls, layers, self.c_max)

    def moving_wall_fluid(self, t: float) -> np.ndarray:
        """(N,) bool: the particles on the moving walls' fluid side at ``t`` (s); all where none moves."""
        walls = self.stepper.walls_moving if self.stepper is not None else None
        return np.ones(self.particles.n, dtype=bool) if walls is None else walls.fluid_mask(t)

    def moving_source_weights(self) -> list:
        """Per moving source, (indices (K,) int32, ŵ (K,) float64 1/m^d, X (d,) m): the weights the last step
        injected it with, read from the device, and where it was (t^n + dt/2); [] without moving sources."""
        moving = self.stepper.moving if self.stepper is not None else None
        return [] if moving is None else moving.current()

    def _fold_order(self, dt):
        """Order 4: the fitted weights of physics/high_order.py in the structure, with the leapfrog term of ``dt``."""
        nu2 = high_order.leapfrog_term(self.medium.c0, dt) if self.config.time_correction else 0.0
        high_order.fold_weights(self.structure, self.particles, self.kernel, self.h, self.weight_rho0(), nu2,
                                self._all_points())
        if self.multi:  # the image correction of the interface, from the folded weights
            rho0, c0 = self.media_with_ghosts()
            pairs = image_pairs(self.structure, self.particles, self._all_points()[0], rho0 * c0)
            if getattr(self, "stepper", None) is not None and self.stepper.image is not None:
                self.stepper.image.set_weights(pairs[2])
            self._image_pairs = pairs

    def _make_diffusion(self, boundary):
        """The density diffusion's table and kernels (physics/diffusion.py), or None when it is off
        (``boundary``: the BoundaryStep whose ghosts it mirrors, or None)."""
        c = self.config
        if c.diffusion <= 0.0:
            return None
        if self.multi:
            raise ConfigError("regions", "density diffusion takes one medium: δρ jumps at an interface where p is "
                              "continuous, so diffusing δρ would push mass across it; use diffusion 0 with regions")
        x_all, v_all = self._all_points()
        ghosts = boundary.gradient_ghosts() if boundary is not None else None
        return Diffusion(self.structure, x_all, v_all, self.particles.box, self.particles.dx, self.kernel, self.h,
                           c.diffusion, c.diffusion_form, self.medium.c0, self.linear, self.particles.n, ghosts,
                           self._share, self.scalar, self.device, values=self.diffusion_values)

    #: on several MPI ranks (parallel/ranks.py): the diffusion's pair weights of the local structure's rows,
    #: taken from the whole set's (diffusion.Diffusion ``values``); None: computed from the geometry
    diffusion_values = None

    def diffusion_pair_values(self):
        """The density diffusion's pair weights (P, c) float64 in the structure's loop order, or None when it
        is off (physics/diffusion.py)."""
        return None if self._diffusion is None else self._diffusion.values

    def memory_bytes(self) -> int:
        """Bytes of device memory held by the arrays the loop uses (structure included)."""
        arrays = self.state.device_arrays() + self.stepper.device_arrays()
        options = self._diffusion.nbytes() if self._diffusion is not None else 0
        return sum(a.capacity for a in {id(a): a for a in arrays}.values()) + self.structure.nbytes() + options

    @property
    def neighbour_counts(self) -> np.ndarray:
        """Neighbours per particle (host int array)."""
        return self.structure.counts

    # -- the step (solver/stepper.py) -----------------------------------------

    def step(self, dt) -> None:
        """One leapfrog step of ``dt``: the drift (δρ^{n+1}, eq. (4), with the sources', zones', walls' and
        layers' share, then the halo) and the kick (u^{n+3/2}, eq. (5), likewise; the probes record)."""
        self.stepper.step(dt)

    #: on several MPI ranks (parallel/ranks.py): ``halo(*arrays)`` fills the halo's entries of the arrays
    #: a half step wrote, after the particles' own updates and before the walls' ghosts copy them
    halo = None

    def _share(self, *arrays):
        if self.halo is not None:
            self.halo(*arrays)

    def probe_record(self, step: Optional[int] = None) -> Optional[dict]:
        """The probes' record of the last run (up to ``step``, None: its end), or None without probes.

        Returns a dict: ``t`` (R,) s; ``p`` (R, P) Pa; ``u`` (R, P, d) m/s (synchronised to t);
        ``x`` (P, d) where each was recorded; ``requested`` (P, d) the positions asked for;
        ``method`` (``sph`` or ``nearest``); ``moved`` (P,) m, |x - requested| (periodic axes by
        their minimum image): a nearest probe moves to its particle, an SPH probe records where
        it was asked (0); ``index`` (P,) the particles recorded (nearest only).
        Row r is step r k (k = ``probe_interval``); rows past the run's end (or ``step``) are dropped.
        """
        probes = self.stepper.probes if self.stepper is not None else None
        if probes is None or probes.p is None:
            return None
        rows = (self.n_steps if step is None else min(int(step), self.n_steps)) // self.probe_interval + 1
        p, u = probes.rows(rows, self.dim)
        out = {"t": np.arange(rows) * self.probe_interval * self.dt, "p": p, "u": u,
               "requested": self._probe_requested.copy(), "method": self.probe_method}
        if self._probe_index is not None:
            out.update(x=self.particles.x[self._probe_index].copy(), index=self._probe_index.copy())
        else:
            out["x"] = self._probe_requested.copy()
        box = self.particles.box
        out["moved"] = np.linalg.norm(box.minimum_image(out["x"] - out["requested"]), axis=1)
        return out

    # -- state in and out -----------------------------------------------------

    def start(self, dt, initial=None) -> None:
        """Set the state at t = 0 (``initial`` as for :meth:`run`: checked here) and the opening half-kick;
        for a caller that steps it itself (after :meth:`schedule`)."""
        self._start(dt, initial_state(initial, self.particles.n, self.dim, self.rho0_i))

    def _start(self, dt, initial):
        """t = 0: δρ^0, u^0 from ``initial`` (checked); then u^{1/2} = u^0 + dt/2 a^0 (order 4: with its
        (dt^2/8) a(D(u^0)) term unless ``start_correction`` is off; solver/stepper.Stepper.start)."""
        self.stepper.start(dt, *initial, consistent=self.config.order != 2 and self.config.start_correction)

    def snapshot(self, dt) -> Snapshot:
        """The current state on the host (u synchronised to δρ's time level)."""
        self.stepper.synchronise(dt)
        step, drho, u = self.state.host_fields(self.particles.n)
        p = self.c0_i**2 * drho if self.multi else self.medium.c0**2 * drho
        return Snapshot(step, step * dt, self.particles.x, drho, p, u)

    def energy(self, dt) -> tuple:
        """(acoustic energy in J (per unit length in 2D, area in 1D), number of non-finite values) of the
        real particles, or of those in ``owned`` = (lo, hi) where set (a slab's own, not its halo)."""
        st = self.state
        st.energy_sum.zero_()
        st.n_bad.zero_()
        self.stepper.synchronise(dt)
        n = self.particles.n
        lo, hi = self.owned if self.owned is not None else (0, n)
        chunks = (hi - lo + eqn.ENERGY_CHUNK - 1) // eqn.ENERGY_CHUNK
        drho, u = st.current_drho, st.u_sync
        if self.owned is not None or self._n_all > n:  # the real particles only: the ghosts are their copies
            drho, u = drho[lo:hi], u[lo:hi]
        volume = st.volume[lo:hi] if self.owned is not None else st.volume
        media = st.media
        if self.owned is not None and self.multi:
            media = [a[lo:hi] for a in media]
        wp.launch(self._energy_kernel, chunks, inputs=[drho, u, volume, *media], outputs=[st.energy_sum, st.n_bad],
                  device=self.device)
        return st.total()

    def work(self) -> float:
        """The work the point sources have done on the field since t = 0, J (Σ |V_i p_i Q ŵ_i| dt over the
        steps; with moving walls their Σ |p_w V| dt per line too): what the guard's bound adds to the initial
        energy."""
        return float(self.state.work.numpy()[0])

    def keep_good(self) -> None:
        """Keep the current state on the device as the last that passed the guard."""
        self.state.keep_good()

    def good_snapshot(self, dt) -> Snapshot:
        """The state kept by :meth:`keep_good`, made current, as a host :class:`Snapshot`."""
        self.state.restore_good()
        return self.snapshot(dt)

    # -- the loop -------------------------------------------------------------

    def time_step(self, t_end: float) -> tuple:
        """(dt, n_steps): the largest dt <= cfl h / c0 that divides t_end into whole steps (c0 of the fastest
        medium)."""
        dt_max = self.config.cfl * self.h / (self.c_max if self.multi else self.medium.c0)
        n_steps = max(1, int(math.ceil(t_end / dt_max - 1e-9)))
        return t_end / n_steps, n_steps

    def _start_line(self, n_steps, dt, done, per_step_s, then=None) -> str:
        where = f", resuming at step {done}" if done else ""
        stepping = per_step_s * (n_steps - done)
        line = (f"  N = {self.particles.n} particles ({self.dim}D, {self.structure.kind}), "
                f"{float(np.median(self.neighbour_counts)):g} neighbours/particle, dt = {dt:.4g} s, {n_steps} steps"
                f"{where}, {self.device} {self.config.precision}; about "
                f"{report.format_seconds(stepping)} of stepping (from a warm-up)")
        then = {name: s for name, s in (then or {}).items() if math.isfinite(s)}
        if then:
            line += "".join(f", {report.format_seconds(s)} of {name}" for name, s in then.items())
            to_go = stepping + sum(then.values())
            line += f": about {report.format_seconds(to_go)} to go"
            elapsed = report.command_elapsed_s()
            if elapsed is not None:  # a command-line run: what it has taken so far too
                line += f", {report.format_seconds(elapsed + to_go)} in all"
        return line

    def _state_arrays(self) -> dict:
        """The device arrays the rest of a run depends on, by name (those a checkpoint holds)."""
        return {**self.state.named(), **self.stepper.named()}

    def checkpoint_state(self) -> dict:
        """The run's state at the last check as plain NumPy arrays, to pass back as :meth:`run`'s ``resume``.

        δρ, 1/ρ and p/ρ² of the current buffer, u at the half step and du/dt (walls' ghosts
        included), the step clock, the sources' work (the guard's bound), the PML's per-axis
        parts of δρ, the probes' rows, which buffer is current, and the schedule (step,
        n_steps, dt, interval, chunk_steps) and the guard's e0.
        """
        info = self.run_info
        out = {k: a.numpy().copy() for k, a in self._state_arrays().items()}
        out.update(cur=np.int64(self.state.cur), step=np.int64(info["done"]), n_steps=np.int64(info["n_steps"]),
                   dt=np.float64(info["dt"]), interval=np.int64(info["interval"]),
                   chunk_steps=np.int64(info["chunk_steps"]), e0=np.float64(info["e0"]),
                   n_particles=np.int64(self.particles.n), dim=np.int64(self.dim))
        return out

    def check_resume(self, state, dt, n_steps, interval, chunk) -> dict:
        """``state`` (a :meth:`checkpoint_state`) checked against this run: ConfigError naming ``resume``."""
        return check_resume_state(state, self._state_arrays(), dt, n_steps, interval, chunk)

    def load_state(self, state) -> tuple:
        """Put a checked :meth:`checkpoint_state` back on the device; returns (step, e0)."""
        self.state.load(state, self.stepper.named())
        return int(np.asarray(state["step"])), float(np.asarray(state["e0"]))

    def schedule(self, t_end: float) -> tuple:
        """(dt, n_steps, interval, chunk_steps) of a run to ``t_end`` (:meth:`time_step`, run_loop.chunk_schedule),
        set up for stepping: dt and n_steps recorded, the layers' and zones' factors for dt, the probes'
        record sized; what :meth:`run` does first (and a caller that steps it itself)."""
        dt, n_steps = self.time_step(t_end)
        interval, chunk = chunk_schedule(n_steps, self.config.check_interval)
        self.dt, self.n_steps = dt, n_steps
        if self.config.order != 2 and self.config.time_correction:  # the weights' leapfrog term takes this dt
            self._fold_order(dt)
        self.stepper.set_time_step(dt, n_steps)
        return dt, n_steps, interval, chunk

    def run(self, t_end: float, *, initial: Optional[tuple] = None, on_check=None, resume: Optional[dict] = None,
            checkpoint_every: int = 0, checkpoint_seconds: float = 0.0, on_checkpoint=None,
            handle_signals: bool = True, then: Optional[Dict[str, float]] = None) -> Snapshot:
        """Advance from t = 0 to ``t_end`` (s); returns the final :class:`Snapshot`.

        ``initial`` = (δρ0 kg/m^3 (N,), u0 m/s (N, d)) or None (rest). Raises
        :class:`SimulationDiverged` with the last state that passed the guard. With
        ``handle_signals`` (in the main thread) SIGINT/SIGTERM stop the run at the next
        check with :class:`SimulationInterrupted`, whose ``partial`` is the state there
        and ``state`` its :meth:`checkpoint_state`; a second signal acts at once.
        ``resume``: a :meth:`checkpoint_state` of the same run (same scene, configuration,
        ``t_end``, ``initial``): stepping continues from it, bit-identically to the run
        never stopped (same device and precision). ``on_checkpoint(checkpoint_state())``
        at the first check ``checkpoint_every`` steps or ``checkpoint_seconds`` of
        wall-clock time after the last. With ``config.progress`` it says what it does (a
        start line, a progress bar: solver/run_loop.py). Sets ``wall_time_s`` and ``cpu_time_s``
        (stepping and checks), ``compile_time_s``, ``dt``, ``n_steps``, ``initial_energy``
        (J, at t = 0; a resumed run: the one recorded). ``then``: {phase: estimated seconds} of what the
        caller does after the run (e.g. the exact solution, the output), which the start line adds to the
        stepping's estimate.
        """
        t_end, checkpoint_every, checkpoint_seconds = check_run_arguments(
            t_end, on_check, checkpoint_every, checkpoint_seconds, on_checkpoint)
        initial = initial_state(initial, self.particles.n, self.dim, self.rho0_i)
        dt, n_steps, interval, chunk = self.schedule(t_end)
        if resume is not None:
            resume = self.check_resume(resume, dt, n_steps, interval, chunk)
        limit = self.config.energy_growth_limit

        def steps(first, count):
            for _ in range(count):
                self.step(dt)

        parts = Parts(
            start=lambda: self._start(dt, initial), step=lambda: self.step(dt), steps=steps,
            capture=lambda count: self.stepper.capture(dt, count), energy=lambda: self.energy(dt),
            supplied=lambda done, e0: e0 + self.work() + (
                self.zones.supplied(done * dt) if self.zones is not None else 0.0) + (
                self.stepper.boundary.supplied(done * dt) if self.stepper.boundary is not None else 0.0),
            excess=lambda energy, supplied, bound: (
                f"acoustic energy {energy:.4g} J exceeds {limit:g} x the {supplied:.4g} J the initial state and "
                f"the sources supplied"),
            keep_good=self.keep_good, good_snapshot=lambda: self.good_snapshot(dt),
            snapshot=lambda: self.snapshot(dt),
            start_line=lambda done, per_step: self._start_line(n_steps, dt, done, per_step, then),
            resume=None if resume is None else (lambda: self.load_state(resume)),
            checkpoint=self.checkpoint_state)
        loop = RunLoop(parts, dt=dt, n_steps=n_steps, interval=interval, chunk_steps=chunk, device=self.device,
                       graph=self.config.graph, energy_growth_limit=limit, progress=self.config.progress,
                       compile_note=False)  # the kernels load in __init__: field_scene notes a slow set-up
        self.run_info = loop.info  # what checkpoint_state records, kept up to date by the loop
        try:
            return loop.run(on_check, checkpoint_every=checkpoint_every, checkpoint_seconds=checkpoint_seconds,
                            on_checkpoint=on_checkpoint, handle_signals=handle_signals)
        finally:
            self.compile_time_s = loop.compile_time_s
            if loop.info["e0"] is not None:
                self.initial_energy = loop.info["e0"]
            if loop.wall_time_s is not None:
                self.wall_time_s, self.cpu_time_s = loop.wall_time_s, loop.cpu_time_s
