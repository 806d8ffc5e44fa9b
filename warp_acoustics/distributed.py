"""The 1D solver on several MPI ranks: slabs along x with halos, bit-identical to one process.

Optional: needs the ``[mpi]`` extra (mpi4py and an MPI, e.g. the ``mpich`` wheel).
A scene started by a launcher on more than one rank runs here
(``mpiexec -n 2 python -m scenarios.one_way --out DIR``); a single process never
imports mpi4py. The world size is read from the launcher's environment (MPICH's
``PMI_SIZE``, Open MPI's ``OMPI_COMM_WORLD_SIZE``) and then from MPI itself, so
that every scene takes part without a flag of its own, and ``mpiexec -n 1`` is
the single-process run.

Decomposition. The whole particle set (walls' ghosts included, sorted by x) is cut
into R slabs of consecutive indices, balanced by particle count; rank r owns
[lo_r, hi_r) and holds, besides, a halo of D particles from each neighbour rank,
D = 2 × the neighbour band's half width (one kernel support for the rates, a
second for the density gradient that Antuono's diffusion reads from neighbours).
Each rank runs a :class:`warp_acoustics.solver.Simulation` of its slab and halo
(``owned=``) on its own Warp device: ``cpu``, or with ``--device cuda``
``cuda:<local rank>`` (modulo the node's GPUs; ``cuda:N`` is taken as given).

Same answers. The band of particle i runs over the indices i - half ... i + half
in index order, and its weights are m_j ∂W_ij/∂x_i of the positions alone; so an
owned particle, at least D from its slab's ends, sums the same terms in the same
order as in the single process, with the correction factors and diffusion weights
too (computed from the same neighbours). Entries that are not neighbours add exact
zeros. After each half step the rank sends the values its neighbours' halos hold —
after the drift δρ, 1/ρ and p/ρ², after the kick u and du/dt — with non-blocking
Isend/Irecv and waits for its own halos: every value the next half step reads is
then the single process's, bit for bit. The exchange is halo.py's, the one the 2D/3D
slabs use: in place on a CPU, staged through device and pinned host buffers on a GPU
(the wheels' MPIs are not CUDA-aware).

Collectives. The energy guard sums the ranks' energies (gathered, summed in rank
order on every rank, so every rank takes the same decision); a stop request
(SIGINT/SIGTERM on any rank) and rank 0's checkpoint clock travel with it, so all
ranks stop, check and checkpoint at the same step. Snapshots, checkpoints and
divergence reports are gathered into whole-set arrays on every rank, in the
single-process layout: a checkpoint of R ranks resumes on any number of ranks.
The command line writes files on rank 0 only; for its field writer and animation
the other ranks take part in the same snapshots' gathers (:meth:`DistributedSimulation.snapshot`).

Probes. The whole set's weights (probes.table) on every rank; each probe is sampled
by the lowest rank whose slab and halo hold all its particles (:func:`probe_ranks`),
with the same weights in the same order, after the step's last exchange: then every
value it reads is the single process's. The samples are gathered by columns
(:meth:`DistributedSimulation.probe_samples`), and travel with the checkpoints whole.

No hangs. Everything that can refuse the input runs on every rank before any
communication, on the same data, so every rank refuses it alike; what only one
rank can find (building its slab) is agreed by a gather and raised everywhere.
An unexpected failure on one rank prints one line and calls ``Abort``.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import time
from typing import Callable, Optional

import numpy as np

from . import boundaries as bd
from . import probes as pr
from . import progress as report
from . import validation
from .errors import ConfigError, SimulationDiverged, SimulationInterrupted, WarpAcousticsError
from .halo import Halo
from .kernels import get_kernel
from .run_loop import Parts, RunLoop, check_run_arguments
from .particles import Particles
from .run_state import initial_state
from .probes import ProbeSamples, check_state
from .solver import (PRECISIONS, STATE_ARRAYS, Medium, Simulation, Snapshot, SolverConfig, check_geometry,
                     check_resume_state)

LAUNCHER_SIZE = ("PMI_SIZE", "OMPI_COMM_WORLD_SIZE")
LAUNCHER_RANK = ("PMI_RANK", "OMPI_COMM_WORLD_RANK")
_COMM = []


def _launched_size() -> int:
    for var in LAUNCHER_SIZE:
        value = os.environ.get(var, "")
        if value.isdigit():
            return int(value)
    return 1


def world():
    """MPI.COMM_WORLD (imports mpi4py); ConfigError naming ``mpi`` if mpi4py is missing."""
    if not _COMM:
        try:
            from mpi4py import MPI
        except ImportError:
            raise ConfigError("mpi", f"launched on {_launched_size()} MPI ranks, but mpi4py is not installed; "
                              "install the extra: pip install -e '.[mpi]'") from None
        _COMM.append(MPI.COMM_WORLD)
    return _COMM[0]


def world_size() -> int:
    """Number of MPI ranks this process runs among (1 without a launcher; mpi4py imported only under one)."""
    if _launched_size() <= 1:
        return 1
    return world().Get_size()


def rank() -> int:
    """This process's rank (0 without a launcher)."""
    if _launched_size() <= 1:
        return 0
    if not _COMM:  # before MPI is up, e.g. when mpi4py is missing: the launcher's number
        for var in LAUNCHER_RANK:
            value = os.environ.get(var, "")
            if value.isdigit():
                return int(value)
    return world().Get_rank()


def abort(exc: BaseException) -> None:
    """One line on this rank's stderr, then MPI Abort: the other ranks do not wait for this one."""
    comm = world()
    text = f"{type(exc).__name__}: {exc}".strip().splitlines()[0] if str(exc) else type(exc).__name__
    print(f"error: rank {comm.Get_rank()} of {comm.Get_size()} failed ({text}); stopping all ranks",
          file=sys.__stderr__, flush=True)
    time.sleep(0.5)  # the launcher forwards the line before Abort makes it kill the ranks (else it can drop it)
    comm.Abort(1)
    os._exit(1)  # Abort ends the job; should it return, this rank does not go on


def agree(comm, build: Callable):
    """``build()`` on every rank; a refusal (ConfigError, MemoryError) on any rank is raised on all.

    Other exceptions end the job (:func:`abort`): nothing waits on a rank that died.
    """
    try:
        out, err = build(), None
    except ConfigError as e:
        out, err = None, ("config", e.parameter, e.message)
    except MemoryError:
        out, err = None, ("memory", "", "")
    except WarpAcousticsError as e:
        out, err = None, ("error", "", str(e))
    except Exception as e:  # noqa: BLE001 - anything else is a failure of this rank
        abort(e)
    errors = comm.allgather(err)
    first = next((e for e in errors if e is not None), None)
    if first is not None:
        kind, parameter, message = first
        if kind == "config":
            raise ConfigError(parameter, message)
        if kind == "memory":
            raise MemoryError
        raise WarpAcousticsError(message)
    return out


def gather_owned(comm, owned: np.ndarray, counts) -> np.ndarray:
    """Every rank's ``owned`` rows (``counts[r]`` rows on rank r) joined in rank order, on every rank."""
    owned = np.ascontiguousarray(owned)
    tail = owned.shape[1:]
    width = int(np.prod(tail, dtype=np.int64)) if tail else 1
    out = np.empty((int(np.sum(counts)),) + tail, dtype=owned.dtype)
    comm.Allgatherv(owned.reshape(-1), [out.reshape(-1), np.asarray(counts, dtype=np.int64) * width])
    return out


def sum_over_ranks(comm, values, *flags) -> tuple:
    """(Σ energy, Σ non-finite count, any flag...) over the ranks, the same on every rank.

    ``values`` = (energy, non-finite count) of this rank; the energies are summed in rank
    order on every rank, so that every rank takes the same decision.
    """
    energy, bad = values
    mine = np.array([energy, bad] + [float(bool(f)) for f in flags], dtype=np.float64)
    every = np.empty((comm.Get_size(), mine.size), dtype=np.float64)
    comm.Allgather(mine, every)
    total = 0.0
    for e in every[:, 0]:
        total += float(e)
    return (total, float(every[:, 1].sum())) + tuple(bool(every[:, 2 + k].any()) for k in range(len(flags)))


def band_half(x: np.ndarray, radius: float) -> int:
    """Largest |j - i| of two sorted particles closer than ``radius`` (an upper bound of the band's half)."""
    idx = np.arange(x.size)
    lo = np.searchsorted(x, x - radius, side="left")
    hi = np.searchsorted(x, x + radius, side="right") - 1
    return int(max(np.max(idx - lo, initial=0), np.max(hi - idx, initial=0)))


def probe_ranks(index: np.ndarray, weight: np.ndarray, ranges) -> np.ndarray:
    """The rank that samples each probe: the lowest whose slab and halo [a_r, b_r) hold all its particles.

    ``index``, ``weight`` (M, K): probes.table of the whole set (unused slots weigh 0);
    ``ranges``: [(a_r, b_r)] per rank. ConfigError naming ``probes`` for a probe no rank
    holds whole (its support wider than a halo).
    """
    ranks = np.full(index.shape[0], -1, dtype=np.int64)
    for k in range(index.shape[0]):
        used = index[k][(weight[k] != 0.0) | (np.arange(index.shape[1]) == 0)]
        first, last = int(used.min()), int(used.max())
        ranks[k] = next((r for r, (a, b) in enumerate(ranges) if a <= first and last < b), -1)
        if ranks[k] < 0:
            raise ConfigError("probes", f"probe {k + 1} reads particles {first} to {last}, which no one rank's slab and "
                              f"halo hold on {len(ranges)} ranks; use fewer ranks")
    return ranks


def slab_bounds(n: int, ranks: int) -> np.ndarray:
    """[lo_0, lo_1, ..., n]: consecutive slabs of n particles, sizes differing by at most one."""
    return np.array([n * k // ranks for k in range(ranks + 1)], dtype=np.int64)


def _slab_boundary(prep: "bd.Prepared", a: int, b: int) -> "bd.Prepared":
    """The share of a prepared set's ghosts and relaxed particles held in [a, b), renumbered."""
    g = (prep.ghost >= a) & (prep.ghost < b)
    r = (prep.relax >= a) & (prep.relax < b)
    p = prep.particles
    local = Particles(p.x[a:b], p.volume[a:b], p.zone_of[a:b], tuple(p.zones))
    return bd.Prepared(local, (prep.ghost[g] - a).astype(np.int32), (prep.partner[g] - a).astype(np.int32),
                       prep.drho_sign[g], prep.u_sign[g], (prep.relax[r] - a).astype(np.int32), prep.sigma[r],
                       prep.target[r])


def device_for(config, comm) -> str:
    """This rank's Warp device: ``cuda`` is ``cuda:<local rank modulo the node's GPUs>``; any other as given."""
    if config.device != "cuda":
        return config.device  # cpu, or a cuda:N given explicitly
    import warp as wp

    from mpi4py import MPI

    local = comm.Split_type(MPI.COMM_TYPE_SHARED)
    local_rank = local.Get_rank()
    local.Free()
    count = wp.get_cuda_device_count() if wp.is_cuda_available() else 0
    return f"cuda:{local_rank % count}" if count else "cuda"  # none: Simulation refuses it, on every rank


def slab_peers(left: Optional[int], right: Optional[int], own: tuple, depth: int) -> list:
    """The :class:`warp_acoustics.halo.Halo` entries of a slab owning local indices [lo, hi) with a halo of
    ``depth`` particles on each side: to the ``left`` rank its first ``depth`` owned particles, from it
    the ``depth`` before them; to the ``right`` rank its last ``depth``, from it the ``depth`` after
    (None: no neighbour that side). The tags are the direction of travel (0: towards -x, 1: towards +x),
    so that the two entries stay apart where both sides are one rank."""
    lo, hi = own
    entries = []
    if left is not None:
        entries.append((left, np.arange(lo, lo + depth), np.arange(lo - depth, lo), 0, 1))
    if right is not None:
        entries.append((right, np.arange(hi - depth, hi), np.arange(hi, hi + depth), 1, 0))
    return entries


class DistributedSimulation:
    """A :class:`warp_acoustics.solver.Simulation` of a whole 1D particle set, run as slabs on MPI ranks.

    The same constructor and :meth:`run` as Simulation (every rank calls both, with the
    same arguments); snapshots, errors and checkpoints are those of the whole set, on
    every rank. Attributes as Simulation's that the scenes read (``particles``,
    ``neighbour_counts``, ``dt``, ``wall_time_s``, ...), plus ``ranks``, ``halo_depth``,
    ``halo_time_s`` (this rank's time in the exchange) and ``slabs`` (the bounds).
    """

    def __init__(self, particles: Particles, medium: Medium, config: SolverConfig,
                 boundaries: Optional[bd.Boundaries] = None, comm=None):
        comm = comm if comm is not None else world()
        self.comm, self.ranks, self.rank = comm, comm.Get_size(), comm.Get_rank()
        # the whole set, on every rank alike: everything here refuses the same input everywhere
        validation.instance("particles", particles, Particles)
        validation.instance("medium", medium, Medium)
        validation.instance("config", config, SolverConfig)
        self.config, self.medium = config.validate(), medium.validate()
        kernel = get_kernel(config.kernel)
        self.h = config.h_ratio * config.dx
        support = kernel.radius(self.h)
        check_geometry(particles, config)
        prepared = None
        if boundaries is not None:
            validation.instance("boundaries", boundaries, bd.Boundaries)
            if not boundaries.empty:
                prepared = boundaries.prepare(particles, medium.c0, support)
                particles = prepared.particles
                check_geometry(particles, config, prepared)
        self.particles = particles
        n, ranks = particles.n, self.ranks
        half = band_half(particles.x, support)
        depth = 2 * half
        bounds = slab_bounds(n, ranks)
        smallest = int(np.min(np.diff(bounds)))
        if smallest < max(depth, 1):
            raise ConfigError("ranks (mpiexec -n)", f"{ranks} ranks leave {smallest} of the {n} particles to a rank, fewer than "
                              f"the halo of {depth} (two band half-widths); use at most {max(1, n // max(depth, 1))} "
                              "ranks or a finer dx")
        if prepared is not None and prepared.ghost.size:
            owner = np.searchsorted(bounds, prepared.ghost, side="right") - 1
            partner_owner = np.searchsorted(bounds, prepared.partner, side="right") - 1
            if np.any(owner != partner_owner):
                raise ConfigError("ranks (mpiexec -n)", f"{ranks} ranks put a wall's ghost and its mirror partner on different "
                                  "ranks; use fewer ranks or a finer dx")
        self.slabs, self.halo_depth, self.half = bounds, depth, half
        lo, hi = int(bounds[self.rank]), int(bounds[self.rank + 1])
        a, b = max(0, lo - depth), min(n, hi + depth)
        self._own, self._range = (lo, hi), (a, b)
        self._ranges = [(max(0, int(bounds[r]) - depth), min(n, int(bounds[r + 1]) + depth)) for r in range(ranks)]
        self._probes = None  # see attach_probes
        local_config = dataclasses.replace(config, progress=False, device=device_for(config, comm))
        if prepared is not None:
            local_boundary = _slab_boundary(prepared, a, b)
            local = local_boundary.particles
        else:
            local_boundary = None
            local = Particles(particles.x[a:b], particles.volume[a:b], particles.zone_of[a:b], tuple(particles.zones))

        def build():
            with report.slow_note(config.progress and self.rank == 0,
                                  "  setting up: neighbour search and Warp kernels on "
                                  f"{ranks} ranks (compiled on first use, then cached) ...") as shown:
                sim = Simulation(local, medium, local_config, boundaries=local_boundary, owned=(lo - a, hi - a))
            if sim.band is not None and sim.band.half > half:
                raise ConfigError("ranks (mpiexec -n)", f"rank {self.rank}'s neighbour band is {sim.band.half} wide, more than the "
                                  f"{half} of the whole set")
            self._compile_noted = bool(shown)
            return sim

        self.local = agree(comm, build)
        sim = self.local
        self.device, self.kernel, self.radius = sim.device, sim.kernel, sim.radius
        self.halo = Halo(comm, slab_peers(self.rank - 1 if self.rank > 0 else None,
                                          self.rank + 1 if self.rank < ranks - 1 else None, (lo - a, hi - a), depth),
                         sim.device)
        self.counts = np.diff(bounds)
        counts = sim.neighbour_counts
        self.neighbour_counts = (None if counts is None else
                                 self._gather(np.ascontiguousarray(counts[lo - a:hi - a], dtype=np.int64)))
        self.neighbour_time_s = max(comm.allgather(sim.neighbour_time_s))
        self.load_time_s = sim.load_time_s
        self.compile_time_s = 0.0
        self.halo_time_s = 0.0

    @property
    def structure(self):
        """This rank's neighbour structure (the band of its slab and halo)."""
        return self.local.structure
    def attach_probes(self, spec) -> None:
        """Record p and u at ``spec``'s positions (a probes.ProbeSpec) in the next runs; None: no probes.

        The whole set's weights (probes.table, on every rank alike: a probe outside the set
        is refused everywhere); each probe is sampled by :func:`probe_ranks`' rank, from its
        slab and halo, with the same weights in the same order as in one process, after the
        step's last exchange (every value it reads is then the single process's).
        """
        if spec is None:
            self._probes = None
            return
        spec = validation.instance("probes", spec, pr.ProbeSpec).validate(1)
        index, weight = pr.table(self.particles, spec, self.kernel, self.h)
        ranks = probe_ranks(index, weight, self._ranges)
        columns = [np.nonzero(ranks == r)[0] for r in range(self.ranks)]
        mine = columns[self.rank]
        a0 = self._range[0]

        def build():
            if not mine.size:
                return None
            local = index[mine].astype(np.int64) - a0
            unused = (weight[mine] == 0.0) & (np.arange(index.shape[1]) > 0)
            local = np.where(unused, local[:, :1], local)  # weight 0: any particle held; the probe's first
            own = pr.ProbeSpec(spec.positions[mine], spec.every, spec.method)
            return pr.ProbeRecorder(self.local, own, tables=(local.astype(np.int32), weight[mine]))

        recorder = agree(self.comm, build)
        self._probes = {"spec": spec, "columns": columns, "order": np.concatenate(columns),
                        "counts": np.array([c.size for c in columns], dtype=np.int64), "recorder": recorder}

    def _gather_probes(self, rows: int) -> tuple:
        """(p, u) (rows, M) of every probe, from the ranks that sample them, on every rank (collective)."""
        info = self._probes
        rec = info["recorder"]
        out = []
        for arr in ("p", "u"):
            mine = (np.ascontiguousarray(getattr(rec, arr).numpy()[:rows].T) if rec is not None
                    else np.zeros((0, rows), dtype=np.float64))
            joined = gather_owned(self.comm, mine, info["counts"])
            whole = np.empty_like(joined)
            whole[info["order"]] = joined
            out.append(np.ascontiguousarray(whole.T))
        return tuple(out)

    def probe_samples(self):
        """The probes' samples of the steps run so far (probes.ProbeSamples), or None without probes;
        on every rank (collective: every rank calls it)."""
        if self._probes is None:
            return None

        spec = self._probes["spec"]
        every = spec.every
        rows = int(self.local.stepper.clock.numpy()[0]) // every + 1
        p, u = self._gather_probes(rows)
        return ProbeSamples(t=np.arange(rows) * every * self.dt, positions=spec.positions.copy(), p=p,
                            u=u[:, :, None].copy(), method=spec.method, every=every)

    def snapshot(self, dt) -> Snapshot:
        """The whole set's current state, on every rank (collective: every rank calls it; the writers' hook)."""
        return self._whole_snapshot(self.local.snapshot(dt))

    # -- gathering ------------------------------------------------------------

    def _gather(self, owned: np.ndarray) -> np.ndarray:
        """The whole-set array from every rank's owned part, on every rank."""
        return gather_owned(self.comm, owned, self.counts)

    def _owned(self, a: np.ndarray) -> np.ndarray:
        lo, hi = self._own
        a0 = self._range[0]
        return a[lo - a0:hi - a0]

    def _whole_snapshot(self, snap: Snapshot) -> Snapshot:
        drho = self._gather(self._owned(snap.drho))
        return Snapshot(snap.step, snap.t, self.particles.x, drho, self.medium.c0**2 * drho,
                        self._gather(self._owned(snap.u)))

    def checkpoint_state(self) -> dict:
        """The whole set's :meth:`Simulation.checkpoint_state` (the same layout), on every rank."""
        local = self.local.state_arrays()
        out = {k: self._gather(self._owned(local[k])) for k in STATE_ARRAYS if k != "clock"}
        info = self._run_info
        out.update(clock=local["clock"], cur=local["cur"], step=np.int64(info["done"]),
                   n_steps=np.int64(info["n_steps"]), dt=np.float64(info["dt"]),
                   interval=np.int64(info["interval"]), chunk_steps=np.int64(info["chunk_steps"]),
                   e0=np.float64(info["e0"]), n_particles=np.int64(self.particles.n))
        if self._probes is not None:  # the whole record, as Simulation's (probes.ProbeRecorder.state)
            out["probe_p"], out["probe_u"] = self._gather_probes(self._probe_rows(info["n_steps"]))
        return out

    def _probe_rows(self, n_steps: int) -> int:
        return n_steps // self._probes["spec"].every + 1

    def _check_resume(self, state, dt, n_steps, interval, chunk_steps) -> dict:
        """The checkpoint of the whole set checked as Simulation checks its own (solver.check_resume_state)."""
        state = check_resume_state(state, self.particles.n, PRECISIONS[self.config.precision], dt, n_steps,
                                   interval, chunk_steps)
        if self._probes is not None:
            check_state(state, self._probe_rows(n_steps), len(self._probes["spec"].positions))
        return state

    # -- the loop -------------------------------------------------------------

    def run(self, t_end: float, *, on_check: Optional[Callable[[int, int], None]] = None,
            initial: Optional[tuple] = None, resume: Optional[dict] = None, checkpoint_every: int = 0,
            on_checkpoint: Optional[Callable[[dict], None]] = None, handle_signals: bool = True,
            checkpoint_seconds: float = 0.0) -> Snapshot:
        """As :meth:`Simulation.run`, on every rank; returns the whole set's final Snapshot."""
        t_end, checkpoint_every, checkpoint_seconds = check_run_arguments(
            t_end, on_check, checkpoint_every, checkpoint_seconds, on_checkpoint)
        n = self.particles.n
        a, b = self._range
        if initial is not None:  # the whole set's, checked alike on every rank; each rank's slab of it
            initial = tuple(v[a:b] for v in initial_state(initial, n, self.medium.rho0))
        sim, comm = self.local, self.comm
        dt, n_steps, interval, chunk_steps = sim.schedule(t_end)
        self.dt, self.n_steps = dt, n_steps
        if resume is not None:
            resume = self._check_resume(resume, dt, n_steps, interval, chunk_steps)
        halo = self.halo
        graph = self.config.graph and chunk_steps >= 2
        drift, kick = sim.step_halves(dt, graph)
        # this rank's probes (attach_probes): sampled once the step's last exchange has filled the halo,
        # launched after the steps that are samples (``clock``: the step on the host, as the device's)
        probe = self._probes["recorder"] if self._probes is not None else None
        every, clock = (probe.spec.every if probe is not None else 1), [0]
        first = [True]

        def step():
            drift()
            halo(*sim.halo_fields("drift"))
            kick()
            halo(*sim.halo_fields("kick"))
            if probe is not None:
                clock[0] += 1
                if clock[0] % every == 0:
                    probe.launch(sim, dt)

        def steps(first_step, count):
            for _ in range(count):
                step()

        def start():
            if first[0]:  # refuses a bad initial state on every rank
                agree(comm, lambda: sim.start(dt, initial))
                first[0] = False
            else:
                sim.start(dt, initial)
            halo(*sim.halo_fields("kick"))
            if probe is not None:
                probe.allocate(sim, n_steps)
                probe.launch(sim, dt)  # step 0
            clock[0] = 0

        def load():
            local = {k: np.asarray(resume[k])[a:b] if k != "clock" else np.asarray(resume[k]) for k in STATE_ARRAYS}
            local.update(cur=resume["cur"], step=resume["step"], e0=resume["e0"])
            dtype = np.float64 if self.config.precision == "float64" else np.float32
            local = {k: (v.astype(dtype) if k in STATE_ARRAYS and k != "clock" else v) for k, v in local.items()}
            sim.load_state(local)
            if probe is not None:
                cols = self._probes["columns"][self.rank]
                probe.load_state({k: np.asarray(resume[k])[:, cols] for k in ("probe_p", "probe_u")}, sim.device)
            clock[0] = int(np.asarray(resume["step"]))
            return clock[0], float(np.asarray(resume["e0"]))

        def stopped():  # the slowest rank's time in the exchange: the transfers and the waits for the neighbours
            self.halo_time_s = max(comm.allgather(halo.seconds))

        limit = self.config.energy_growth_limit
        power = sim.source_power_bound()
        parts = Parts(
            start=start, step=step, steps=steps, capture=lambda count: (lambda: steps(0, count)),
            energy=lambda: sim.energy(dt), supplied=lambda done, e0: e0 + power * done * dt,
            excess=lambda energy, supplied, bound: (
                f"acoustic energy {energy:.4g} J/m^2 exceeds {limit:g} x the {bound / limit:.4g} J/m^2 the "
                f"initial state and the sources could supply"),
            keep_good=sim.keep_good, good_snapshot=lambda: self._whole_snapshot(sim.good_snapshot(dt)),
            snapshot=lambda: self._whole_snapshot(sim.snapshot(dt)),
            start_line=lambda done, per_step: self._start_line(n_steps, dt, done, per_step),
            resume=None if resume is None else load, checkpoint=self.checkpoint_state,
            reduce=lambda values, stop, due: self._sum(values, stop, due),
            stop_reason=lambda reason: next(r for r in comm.allgather(reason) if r is not None),
            barrier=comm.Barrier, lead=self.rank == 0, timed=lambda: setattr(halo, "seconds", 0.0), stopped=stopped)
        loop = RunLoop(parts, dt=dt, n_steps=n_steps, interval=interval, chunk_steps=chunk_steps, device=sim.device,
                       graph=graph, energy_growth_limit=limit, progress=self.config.progress and self.rank == 0,
                       compile_note=not self._compile_noted)
        self._run_info = loop.info  # what checkpoint_state records, kept up to date by the loop
        try:
            return loop.run(on_check, checkpoint_every=checkpoint_every, checkpoint_seconds=checkpoint_seconds,
                            on_checkpoint=on_checkpoint, handle_signals=handle_signals)
        except (SimulationDiverged, SimulationInterrupted, ConfigError, MemoryError):
            raise  # raised alike on every rank
        except BaseException as e:  # noqa: BLE001 - a failure of this rank alone: take the others down
            abort(e)
            raise
        finally:
            self.compile_time_s = loop.compile_time_s
            if loop.wall_time_s is not None:
                self.wall_time_s = loop.wall_time_s

    def _sum(self, values, *flags) -> tuple:
        return sum_over_ranks(self.comm, values, *flags)

    def _start_line(self, n_steps, dt, done, per_step_s) -> str:
        counts = self.neighbour_counts
        free = self.particles.free
        nb = (f"{float(np.median(counts[free])):g}" if counts is not None and free.any() else
              f"about {2.0 * self.radius / self.config.dx:.0f}")
        where = f", resuming at step {done}" if done else ""
        sizes = np.diff(self.slabs)
        return (f"  N = {self.particles.n} particles on {self.ranks} MPI ranks ({sizes.min()}-{sizes.max()} each, "
                f"halo {self.halo_depth} a side), {nb} neighbours/particle, dt = {dt:.4g} s, {n_steps} steps{where}, "
                f"{self.device} {self.config.precision}; about "
                f"{report.format_seconds(per_step_s * (n_steps - done))} of stepping (from a warm-up)")
