"""The 2D/3D solver (solver.Simulation) on several MPI ranks: slabs with halos, bit-identical to one process.

The parts shared with the 1D slabs (world size, rank, :func:`distributed.abort`,
:func:`distributed.agree`, the gathers and the energy sum) are parallel/distributed.py's;
this module adds what the d-dimensional set needs.

Set-up. Every rank builds only its slab and halo. It first sets up the whole set on the host
alone (Simulation(host_only=True): the checks, the media, the walls' cut and ghosts, the
layers' grading, the probes' tables, the zones' plan, the sources' weights — the input and what
is computed from positions once, held by every rank; everything that can refuse the input does so
here, on every rank alike, before any communication), then its own device structure and arrays:
on the lattice structure, from the whole lattice's offsets (one weight per offset: O(offsets)
bytes, the gradient correction folded in) its planes' own lattice; on CSR, the rows of its owned
particles, in the single process's order (ascending j) with the single process's stored weights'
bits, from a CSR search of a window of the set (the particles and ghosts within one kernel
support, along the slab axis, of its particles and of its owned partners' ghosts), the gradient
correction of those rows alone (their moments need no second support), and the density
diffusion's pair weights from those rows' geometry (on a lattice set the whole lattice's per
offset: a lattice's x_ji is its offset times dx, which x_j - x_i need not reproduce). On the band
(d = 1), the rows of its owned particles from a band over a window of the sorted set the whole band
is built over (structures/band.sorted_points: the walls' ghosts in their places, a periodic axis's
images at its ends), as CSR rows: the whole band's neighbours, order and weights, the walls' and the
wrap's included; the correction and the diffusion's pair weights of those rows as on CSR. No rank
builds the whole set (``whole_build`` is False: the key metrics.json keeps). ``setup_memory_bytes``:
the most device bytes the rank held at once while setting up (the window's CSR or band, then its
slab's run and the whole lattice's offsets), in metrics.json per rank with the process's peak
resident set.

Decomposition, two ways. *Lattice planes*, where the set is on the lattice structure
(an exact lattice, no walls' ghosts) and its last axis is one of its longest: rank r
owns whole planes of that axis (counts within one plane of each other) and holds the
offsets' reach of planes on each side, wrapped around a periodic axis (the first and
last ranks are then neighbours). Its own lattice structure is the slab and halo, not
periodic along the cut, with the whole set's stored weights: an owned row never
reaches past the slab's faces, so it takes the same path through the same offsets as
the single process's row and sums the same values in the same order. *Rows*, for any
other set: the real particles are sorted along the longest axis of the set (ties by
index) and cut into R slabs of equal counts (±1). Rank r holds its particles and a
halo: every particle an owned row reads (one kernel support; the gradient correction
is folded into the stored weights, so no second support is read) and the fluid
partners of the walls' ghosts those rows read. Locally it numbers its owned particles
first, then the halo, then the ghosts, and runs a :class:`Simulation` whose CSR rows
are the owned particles' single-process rows, remapped (the halo's rows are empty:
their values come from their owners). Either way every owned particle sums the same
terms in the same order with the same weights: the same bits.

Sources on a slab. Point sources inject into their owned particles. Source zones
(solver/zone_kernels.py) drive and relax the rank's owned zone particles with the single process's
per-particle values (zone_kernels.restrict_zones); the halo's zone particles start on the
wave, then take their owners' values from the exchange; the guard's bound adds the whole
zones' supply once (:meth:`DistributedSimulation.zones_supplied`).

Probes. A nearest probe is recorded by its particle's owner. An SPH probe is recorded by
the rank owning most of the particles it reads (a wall's ghost by its partner's owner;
ties to the lowest rank), with the single process's weights in its slot order; the
particles it reads beyond that rank's rows join its halo (rows: the particles, a ghost with
its partner; lattice planes: a wider window of planes), so the values it sums after the
kick's exchange are the single process's.

Halo exchange. After each half step's own updates (the drift with the sources'
injection and the layers' damping; the kick with the damping), and before the walls'
ghosts copy their partners, each rank sends the values its neighbours' halos hold
(after the drift δρ, 1/ρ and p/ρ², after the kick u and du/dt) with Isend/Irecv to
each peer rank and waits for its own halo (solver.Simulation.halo).

Collectives. The energy guard and the sources' work are summed over the ranks
(distributed.sum_over_ranks): every rank takes the same decision at the same check,
a non-finite value on one rank stops all with the whole set's last good state.
A stop request (SIGINT/SIGTERM on any rank) travels with the energies of each
check, so every rank stops at the same step and the whole set's state there is the
interrupted run's partial result (as the single process's at that step), with its
checkpoint. Snapshots (the result, field files, animation frames) are gathered on
every rank in the single-process order; the probes' records are gathered likewise,
and so are the checkpoints: the whole set's Simulation.checkpoint_state, in the single process's
layout (walls' ghosts, layers' split density and probes' rows included), so one
written on R ranks resumes on any number of ranks; rank 0's checkpoint clock travels
with the check's collective.

Devices: ``cpu``, or CUDA: ``--device cuda`` puts local rank k on ``cuda:<k modulo the
node's GPUs>`` (parallel/distributed.py's mapping; ``cuda:N`` given explicitly is every rank's). The
exchange is the one of parallel/halo.py, as for the 1D slabs: in place on a CPU, staged through device
and pinned host buffers on a GPU; the values are moved, not computed.
"""

from __future__ import annotations

import dataclasses
import time
import types
from typing import Dict, Optional, Sequence

import numpy as np

from warp_acoustics.solver import boundary_kernels as bnd
from warp_acoustics.parallel import distributed as dist
from warp_acoustics.io import progress as report
from warp_acoustics.solver import zone_kernels
from warp_acoustics.errors import ConfigError, SimulationDiverged, SimulationInterrupted
from warp_acoustics.model.geometry import ParticleSet
from warp_acoustics.solver.run_loop import Parts, RunLoop, check_run_arguments
from warp_acoustics.physics.diffusion import pair_values, viscosity
from warp_acoustics.physics.accuracy import kgc_lattice, kgc_rows
from warp_acoustics.solver.particle_setup import all_points as setup_points, structure_kind
from warp_acoustics.solver.run_state import Snapshot, initial_state
from warp_acoustics.solver.simulation import Simulation
from warp_acoustics.parallel.halo import Halo
from warp_acoustics.structures import build_csr, build_lattice
from warp_acoustics.structures.band import build_band, check_periodic_rows, search_radius, sorted_points
from warp_acoustics.structures.csr import CSR, arrays_type


def structure_rows(st, rows: np.ndarray):
    """(offsets, nbr, w, pair) of the rows ``rows`` of the structure ``st``, in the order its loop sums them.

    ``nbr`` global indices (int64), ``w`` (nnz, d) the stored weights (the run's precision, as stored),
    ``pair`` (nnz,) each entry's index among the structure's per-pair values (a CSR's stored pair, a
    lattice's offset, a band's neighbour pair in Band.host_lists order): where the diffusion's pair
    weights are read (physics/diffusion.py). A band's row becomes a CSR row of its neighbours in the band's
    order: the band's sum without its zero terms, the same bits.
    """
    rows = np.asarray(rows, dtype=np.int64)
    if st.kind in ("csr", "band"):  # a band's rows: its neighbours in its loop's order (the zeros between add nothing)
        if st.kind == "band":
            off, nbr, w = st.host_lists()
            import warp as wp

            w = w.astype(wp.dtype_to_numpy(st.scalar))  # the stored bits
        else:
            a = st.arrays
            off, nbr, w = a.offsets.numpy(), a.nbr.numpy(), a.w.numpy().reshape(-1, st.dim)
        start, stop = off[rows].astype(np.int64), off[rows + 1].astype(np.int64)
        counts = stop - start
        offsets = np.concatenate([[0], np.cumsum(counts)])
        take = np.repeat(start - offsets[:-1], counts) + np.arange(offsets[-1])
        return offsets, nbr[take].astype(np.int64), w[take], take
    # the lattice loop: every offset k in order, j wrapped on periodic axes, skipped off an open one
    shape = np.asarray(st.arrays.shape, dtype=np.int64)
    periodic = np.asarray(st.arrays.periodic, dtype=bool)
    o = st.offsets.astype(np.int64)
    w_k = st.arrays.w.numpy().reshape(-1, st.dim)
    nx, ny = shape[0], shape[1]
    idx = [rows % nx, (rows // nx) % ny, rows // (nx * ny)]
    ok = np.ones((rows.size, o.shape[0]), dtype=bool)
    jj = []
    for a in range(3):
        j = idx[a][:, None] + o[None, :, a]
        if periodic[a]:
            j = j % shape[a]
        else:
            ok &= (j >= 0) & (j < shape[a])
        jj.append(j)
    j = jj[0] + nx * (jj[1] + ny * jj[2])
    counts = ok.sum(axis=1)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    kk = np.broadcast_to(np.arange(o.shape[0]), ok.shape)[ok]
    return offsets, j[ok], w_k[kk], kk


def slab_owners(x: np.ndarray, ranks: int) -> tuple:
    """(owner rank per particle, the slab axis): slabs of equal counts along the set's longest axis."""
    axis = int(np.argmax(x.max(axis=0) - x.min(axis=0)))
    order = np.lexsort((np.arange(x.shape[0]), x[:, axis]))
    bounds = dist.slab_bounds(x.shape[0], ranks)
    owner = np.empty(x.shape[0], dtype=np.int64)
    for r in range(ranks):
        owner[order[bounds[r]:bounds[r + 1]]] = r
    return owner, axis


def planned_kind(setup: Simulation) -> str:
    """What each rank builds for a host-only set-up (Simulation(host_only=True)): ``lattice`` (the whole set's
    lattice of offsets, then its slab's), ``csr`` (its rows only, from the positions) or ``band`` (its rows of a
    band over a window of the sorted set: open or periodic, with walls' ghosts or diffusion alike). The structure
    is particle_setup.structure_kind's, the rule the single process builds by; ConfigError (alike on every rank)
    where it refuses, and for the search (``update="every_step"``), which runs on one process."""
    kind = structure_kind(setup.structure_request, setup.config, setup.particles)
    if setup.config.order != 2:
        raise ConfigError("order", "4 runs on one process for now (its fitted weights are not cut into slabs); "
                          "use one rank or order 2")
    if kind == "search":
        raise ConfigError("update", "every_step (the search in every rate call) runs on one process; on MPI ranks "
                          "use update once")
    return kind


def whole_lattice(setup: Simulation):
    """The whole set's lattice structure (its offsets and per-offset weights on the device, the gradient correction
    folded in: O(offsets) bytes; its counts on the host), as Simulation builds it."""
    p = setup.particles
    st = build_lattice(p.shape, p.box.periodic, setup.dim, p.dx, float(p.volume[0]), setup.weight_rho0(),
                       setup.kernel, setup.h, setup.scalar, setup.device)
    if st.counts.min(initial=1) == 0:
        raise ConfigError("h_ratio", "some particles have no neighbour within the kernel support")
    if setup.config.correction == "kgc":
        kgc_lattice(st, setup.kernel, setup.config.h_ratio, setup.dim)
    return st


def all_points(setup: Simulation) -> tuple:
    """(positions (N + G, d) m, volumes (N + G,) m^d): the real particles, then the walls' ghosts."""
    return setup_points(setup.particles, setup.boundary)


def window(x: np.ndarray, axis: int, lo: float, hi: float, reach: float, period: float) -> np.ndarray:
    """Indices (ascending) of the points ``x`` (M, d) whose coordinate along ``axis`` lies within ``reach`` of
    [lo, hi] (m; across the wrap where ``period`` > 0): a superset of every point within ``reach`` of a point
    whose coordinate lies in [lo, hi]."""
    c = x[:, axis]
    gap = np.maximum(np.maximum(lo - c, c - hi), 0.0)
    if period > 0.0:
        for shift in (-period, period):
            gap = np.minimum(gap, np.maximum(np.maximum(lo - (c + shift), (c + shift) - hi), 0.0))
    return np.nonzero(gap <= reach * (1.0 + 1e-9) + 1e-12 * max(abs(lo), abs(hi), 1.0))[0]


def peak_rss_bytes() -> int:
    """This process's peak resident set so far, bytes (getrusage; Linux counts KiB, macOS bytes)."""
    import resource
    import sys

    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return int(peak if sys.platform == "darwin" else peak * 1024)


class DistributedSimulation:
    """A :class:`Simulation` of the whole set, run as slabs on MPI ranks (every rank calls it alike).

    Same constructor and :meth:`run` as Simulation; what the scenes read of it
    (``particles``, ``c0_i``, ``structure``, ``neighbour_counts``, ``dt``, ``h``,
    ``source_weights()``, ``probe_record()``, ``snapshot()``, ...) is the whole set's,
    on every rank. Also ``ranks``, ``slab_axis``, ``halo_sizes`` (halo particles per
    rank), ``halo_time_s`` (the slowest rank's seconds in the exchange), ``whole_build``
    (False: no rank builds the whole set; metrics.json's key), ``setup_memory_bytes`` (this rank's
    most device bytes held at once while setting up) and, per rank, ``setup_memory_bytes_per_rank``
    and ``setup_rss_bytes_per_rank`` (the process's peak resident set after the set-up, bytes).
    """

    def __init__(self, particles: ParticleSet, medium, config, sources: Sequence = (), comm=None, **kwargs):
        comm = comm if comm is not None else dist.world()
        self.comm, self.ranks, self.rank = comm, comm.Get_size(), comm.Get_rank()
        config = dataclasses.replace(config, device=dist.device_for(config, comm))  # cuda: a GPU per local rank
        # the host's set-up of the whole set (checks, media, walls' cut and ghosts, probes' tables, zones' plan,
        # sources' weights), alike on every rank; the structure and the arrays are each rank's own (below)
        setup = Simulation(particles, medium, config, sources=sources, host_only=True, **kwargs)
        if setup.boundary is not None and setup.boundary.interpolated is not None:
            raise ConfigError("walls", "an interpolated-ghost wall (a shaped domain) runs on one process; its "
                              "ghosts read many particles, which the slabs' halos do not carry")
        kind = planned_kind(setup)
        self.whole_build = False  # every structure is built for the slab alone (no rank builds the whole set)
        t0 = time.perf_counter()
        self.config, self.medium, self.dim = setup.config, setup.medium, setup.dim
        self.particles, self.c0_i, self.rho0_i = setup.particles, setup.c0_i, setup.rho0_i
        self.h, self.radius, self.cfl_limit, self.kernel = setup.h, setup.radius, setup.cfl_limit, setup.kernel
        self.structure = types.SimpleNamespace(kind=kind)  # the single process's, for metrics
        self.zone_of = setup.zone_of  # the whole set's
        self._source_weights = setup.source_weights()
        self.probe_method = setup.probe_method  # None without probes
        self._probe_global = setup.probe_index  # nearest: the particles recorded (whole-set indices)
        self._probe_total = 0
        if setup.probe_method is not None:
            self._probe_requested = setup.probe_requested.copy()
            self._probe_total = int(self._probe_requested.shape[0])
        n = setup.particles.n
        # the device bytes of what this rank builds beyond its slab: held while its slab is built (the whole
        # lattice's offsets), and the window's CSR or band, dropped before (set below)
        self._whole_bytes = self._window_bytes = 0
        whole = None  # the whole set's structure where it is one of offsets (lattice)
        if kind == "lattice":
            whole = dist.agree(comm, lambda: whole_lattice(setup))
            self._whole_bytes = whole.nbytes()

        self._plan = self._lattice_plan(setup, whole)
        if self._plan is not None:
            self.owner = self._plan["owner"]
            self._probe_rank = self._probe_ranks(setup)
            if any(self._plane_window(setup, r) is None for r in range(self.ranks)):
                self._plan = None  # a probe's planes and a slab's would hold a plane twice: rows instead
        if self._plan is not None:
            owner, self.slab_axis = self._plan["owner"], setup.dim - 1
        else:
            owner, self.slab_axis = slab_owners(setup.particles.x, self.ranks)
        self.mode = "lattice" if self._plan is not None else "rows"
        self.owner = owner
        self.owned_of = [np.nonzero(owner == r)[0] for r in range(self.ranks)]
        self.counts = np.array([o.size for o in self.owned_of], dtype=np.int64)
        if self.counts.min() < 1:
            raise ConfigError("ranks (mpiexec -n)", f"{self.ranks} ranks for {n} particles leave a rank none; use "
                              f"at most {n} ranks")
        self._probe_rank = self._probe_ranks(setup)
        self._probe_columns = np.nonzero(self._probe_rank == self.rank)[0]  # the probes this rank records

        rows = None
        if self._plan is None:
            rows = dist.agree(comm, lambda: self._rows_of(setup, whole))
            if rows.get("band") is not None:  # a periodic band: the whole band's check, with its largest half
                half, lead, tail = rows["band"]
                check_periodic_rows(max(comm.allgather(half)), n, lead, tail)  # alike on every rank

        def build():
            if self._plan is not None:
                return self._restrict_lattice(setup, whole)
            return self._restrict(setup, self.owned_of[self.rank], rows)

        self._n_all_whole = setup.n_all  # the real particles, then the walls' ghosts (a checkpoint's rows)
        self._relax_whole = 0 if setup.boundary is None else int(setup.boundary.relax.size)
        self._relax_pos = np.zeros(0, dtype=np.int64)  # this rank's layer particles among the whole set's
        self.local, need = dist.agree(comm, build)
        if kind == "lattice":
            self.neighbour_counts = whole.counts  # host (N,): the lattice's rows are its offsets
        else:  # each row's count from the rank holding it (a ghost's: its partner's owner), on every rank
            self.neighbour_counts = self._gather_counts(n if kind == "band" else setup.n_all)  # a band's: N rows
        self.time_step = self.local.time_step  # the whole set's c0 and h: the same dt
        setup = whole = None  # the host's set-up and the whole lattice go with it (build has read them)
        # what each peer needs of mine: its halo's particles that I own (global indices, in its order)
        wanted = comm.alltoall([need.get(r, np.zeros(0, dtype=np.int64)) for r in range(self.ranks)])
        peers = []
        for r in range(self.ranks):
            if r == self.rank:
                continue
            send, recv = wanted[r], need.get(r, np.zeros(0, dtype=np.int64))
            if send.size or recv.size:
                peers.append((r, self._loc[send].astype(np.int64), self._loc[recv].astype(np.int64)))
        self.halo = Halo(comm, peers, self.local.device)
        self.local.halo = self.halo
        self.halo_sizes = comm.allgather(int(sum(v.size for v in need.values())))
        self.neighbour_time_s = time.perf_counter() - t0
        self.load_time_s, self.compile_time_s = self.local.load_time_s, 0.0
        self.device = self.local.device
        self.halo_time_s = 0.0
        # set-up memory: the most device bytes this rank held at once (its slab's run with the whole lattice's
        # offsets; before it, the window's CSR or band), and the process's peak resident set
        self.setup_memory_bytes = int(max(self._window_bytes, self._whole_bytes + self.local.memory_bytes()))
        self.setup_memory_bytes_per_rank = comm.allgather(self.setup_memory_bytes)
        self.setup_rss_bytes_per_rank = comm.allgather(peak_rss_bytes())

    # -- the rank's share -----------------------------------------------------

    def _probe_ranks(self, full: Simulation) -> np.ndarray:
        """The rank that records each probe (P,), alike on every rank: a nearest probe's particle's owner; an
        SPH probe's, the rank owning most of the particles it reads (a wall's ghost by its partner's owner;
        the lowest rank on ties): its halo then takes the rest (:meth:`_probe_support`)."""
        if full.probe_index is not None:
            return self.owner[full.probe_index]
        if full.probe_table is None:
            return np.zeros(0, dtype=np.int64)
        index, weight = full.probe_table
        n = full.particles.n
        real = index.astype(np.int64)
        ghost = real >= n
        if np.any(ghost):
            real[ghost] = full.boundary.partner.astype(np.int64)[real[ghost] - n]
        used = (weight != 0.0) | (np.arange(index.shape[1]) == 0)
        ranks = np.empty(index.shape[0], dtype=np.int64)
        for a in range(index.shape[0]):
            ranks[a] = int(np.argmax(np.bincount(self.owner[real[a][used[a]]], minlength=self.ranks)))
        return ranks

    def _probe_support(self, full: Simulation, rank: int) -> np.ndarray:
        """Whole-set indices (int64; walls' ghosts from N on) of the particles ``rank``'s SPH probes read;
        they join its halo and take their values from the exchange (none for nearest probes: the owner's)."""
        mine = np.nonzero(self._probe_rank == rank)[0]
        if full.probe_table is None or not mine.size:
            return np.zeros(0, dtype=np.int64)
        index, weight = (a[mine] for a in full.probe_table)
        used = (weight != 0.0) | (np.arange(index.shape[1]) == 0)
        return np.unique(index[used].astype(np.int64))

    def _rows_of(self, setup: Simulation, whole) -> dict:
        """The single process's rows of this rank's owned particles, in its structure's summation order.

        ``offsets`` (n_own + 1,), ``nbr`` (whole-set indices, int64), ``w`` (the stored weights, or float64 ones
        still to be corrected where ``correct``), ``values`` (the diffusion's pair weights of those entries, or
        None: computed from the slab's rows), and ``ghost_counts`` ({ghost: its row's count} for the ghosts this
        rank holds rows of). From ``whole`` where it is built (a lattice of offsets), else from the positions:
        the CSR of a window of the set around the slab (one kernel support along the slab axis beyond its
        particles and its owned partners' ghosts), whose owned rows are the whole set's (ascending j, the same
        pair weights: structures/csr.py; on the band, :meth:`_band_rows`), then the gradient correction of
        those rows.
        """
        owned = self.owned_of[self.rank]
        c = setup.config
        diffusing = c.diffusion > 0.0
        if whole is not None:
            offsets, nbr, w, pair = structure_rows(whole, owned)
            values = None
            if diffusing:  # per offset, x_ji = o dx (which x_j - x_i on the slab's CSR would not reproduce)
                nu = viscosity(c.diffusion, setup.h, setup.medium.c0)
                values = pair_values(whole, None, setup.particles.volume, setup.particles.box, setup.particles.dx,
                                     setup.kernel, setup.h, nu, c.diffusion_form)[pair]
            return dict(offsets=offsets, nbr=nbr, w=w, values=values, correct=False, ghost_counts={})
        if self.structure.kind == "band":
            return self._band_rows(setup, owned)
        x_all, v_all = all_points(setup)
        n, axis, b = setup.particles.n, self.slab_axis, setup.boundary
        held = np.zeros(0, dtype=np.int64)  # the ghosts of owned partners: their rows' counts come from here
        if b is not None and b.partner.size:
            held = n + np.nonzero(self.owner[b.partner] == self.rank)[0]
        span = x_all[np.concatenate([owned, held]), axis]
        period = float(setup.particles.box.period()[axis])
        near = window(x_all, axis, float(span.min()), float(span.max()), setup.radius, period)
        box = setup.particles.box
        sub = build_csr(x_all[near], setup.weight_rho0() * v_all[near], box.period(), box.lo, box.hi,
                        setup.kernel, setup.h, setup.scalar, setup.device, search=c.search)
        self._window_bytes = sub.nbytes()
        at = np.searchsorted(near, np.concatenate([owned, held]))  # their rows in the window's CSR
        counts = sub.counts[at]
        if counts.min(initial=1) == 0:  # as the whole set's check, over the rows this rank holds
            raise ConfigError("h_ratio", "some particles have no neighbour within the kernel support")
        offsets, nbr, w, _ = structure_rows(sub, at[:owned.size])
        del sub
        nbr = near[nbr]  # whole-set indices
        correct = c.correction == "kgc"
        if correct:
            w = w.astype(np.float64)  # as Simulation's correction reads them (CSR.host_lists)
        return dict(offsets=offsets, nbr=nbr, w=w, values=None, correct=correct,
                    ghost_counts=dict(zip(held.tolist(), counts[owned.size:].tolist())))

    def _band_rows(self, setup: Simulation, owned: np.ndarray) -> dict:
        """The whole band's rows of the owned particles (:meth:`_rows_of`'s dict), from a band over a window of the
        sorted set the whole band is built over (band.sorted_points: the walls' ghosts in their places, a
        periodic axis's images x_j ± period at its ends): the contiguous points within one kernel support of
        the owned particles. Its rows of the owned particles are the whole band's: the same neighbours (every
        point within the support is in the window), in the same order (ascending in the sorted set: the whole
        band's loop order, across the wrap and past the low wall's ghosts alike), with the same weights (the
        same float64 positions and masses into the same pair weight). ``band`` = (half, lead, tail): the
        owned rows' largest reach in the sorted set and its images below and above (periodic), for the whole
        band's check (band.check_periodic_rows, once every rank's half is known)."""
        c, n = setup.config, setup.particles.n
        x_all, v_all = all_points(setup)
        period = float(setup.particles.box.period()[0])
        xe, me, src, lead = sorted_points(x_all[:, 0], setup.weight_rho0() * v_all, period,
                                          search_radius(setup.kernel, setup.h), n_real=n)
        rows = lead + owned  # the owned particles in the sorted set (a contiguous run: the slab of a sorted set)
        near = window(xe[:, None], 0, float(xe[rows].min()), float(xe[rows].max()), setup.radius, 0.0)
        sub = build_band(xe[near], me[near], 0.0, setup.kernel, setup.h, setup.scalar, setup.device, search=c.search)
        self._window_bytes = sub.nbytes()
        at = np.searchsorted(near, rows)  # their rows in the window's band
        if sub.counts[at].min(initial=1) == 0:  # as the whole set's check, over the owned rows
            raise ConfigError("h_ratio", "some particles have no neighbour within the kernel support")
        offsets, nbr, w, _ = structure_rows(sub, at)
        del sub
        reach = np.maximum(at - nbr[offsets[:-1]], nbr[offsets[1:] - 1] - at)  # near is contiguous: sorted-set steps
        nbr = src[near[nbr]]  # the solver's indices (the walls' ghosts from N on, an image its particle's)
        correct = c.correction == "kgc"
        if correct:
            w = w.astype(np.float64)  # as Simulation's correction reads them (Band.host_lists)
        band = (int(reach.max(initial=0)), lead, xe.size - lead - n) if period > 0.0 else None
        return dict(offsets=offsets, nbr=nbr, w=w, values=None, correct=correct, ghost_counts={}, band=band)

    def _gather_counts(self, n_all: int) -> np.ndarray:
        """Neighbours per particle (N + G,) of the whole set, on every rank, from the ranks holding the rows."""
        out = np.zeros(n_all, dtype=np.int64)
        for ids, vals in self.comm.allgather(self._row_counts):
            out[ids] = vals
        return out

    def _restrict(self, setup: Simulation, owned: np.ndarray, rows: dict):
        """(the local Simulation of ``owned`` and its halo, {owner rank: halo global indices}), whose rows are
        ``rows`` (:meth:`_rows_of`)."""
        n = setup.particles.n
        offsets, nbr, w = rows["offsets"], rows["nbr"], rows["w"]
        b = setup.boundary
        is_owned = np.zeros(n, dtype=bool)
        is_owned[owned] = True
        read = np.concatenate([nbr, self._probe_support(setup, self.rank)])  # the rows' and this rank's probes'
        ghosts = np.unique(read[read >= n])
        if b is not None and b.partner.size:  # and the ghosts of owned partners, none read by any row included:
            # every ghost then has a holder, and the gathered checkpoint is the single process's in every row
            ghosts = np.union1d(ghosts, n + np.nonzero(is_owned[b.partner])[0])
        reals = np.unique(read[read < n])
        if ghosts.size:  # a mirror ghost's partner is nearer an owned particle than the ghost is: already a
            # neighbour for plane walls and corners; kept in the halo for any ghost that is not a plain mirror
            reals = np.union1d(reals, b.partner[ghosts - n].astype(np.int64))
        halo = reals[~is_owned[reals]]
        order = np.concatenate([owned, halo, ghosts])
        loc = np.full(setup.n_all, -1, dtype=np.int64)
        loc[order] = np.arange(order.size)
        self._loc, self._order = loc, order
        n_own, n_real = owned.size, owned.size + halo.size
        ghost_counts = rows["ghost_counts"]
        self._row_counts = (np.concatenate([owned, np.array(list(ghost_counts), dtype=np.int64)]),
                            np.concatenate([np.diff(offsets), np.array(list(ghost_counts.values()), dtype=np.int64)]))
        boundary = None
        if b is not None and getattr(b, "impedance", None) is not None:
            raise ConfigError("walls", "an impedance wall runs on one process for now (its columns' wall values "
                              "are not shared between ranks); use rigid or release walls, or one rank")
        if b is not None:
            g = ghosts - n
            relax_own = is_owned[b.relax]
            self._relax_pos = np.nonzero(relax_own)[0]
            boundary = bnd.PreparedBoundaries(np.ones(n_real, dtype=bool), b.ghost_x[g], loc[b.partner[g]].astype(np.int32),
                                      b.drho_sign[g], b.u_sign[g], b.ghost_volume[g],
                                      loc[b.relax[relax_own]].astype(np.int32), b.sigma[relax_own],
                                      b.sigma_axes[relax_own])
        # the structure: owned rows as the single process sums them, empty rows for the halo and the ghosts
        row_off = np.concatenate([offsets, np.full(order.size - n_own, offsets[-1])]).astype(np.int32)
        local_nbr = loc[nbr]
        if rows["correct"]:  # the gradient correction of the owned rows, as Simulation's of the whole set's
            x_all, _ = all_points(setup)
            w, _ = kgc_rows(x_all[order], setup.particles.box, row_off.astype(np.int64), local_nbr, w,
                            setup.weight_rho0(), n_own)
        import warp as wp

        dev, s, d = setup.device, setup.scalar, setup.dim
        arrays = arrays_type(d, s)()
        arrays.offsets = wp.array(row_off, dtype=wp.int32, device=dev)
        arrays.nbr = wp.array(np.ascontiguousarray(local_nbr).astype(np.int32) if nbr.size else np.zeros(1, np.int32),
                              dtype=wp.int32, device=dev)
        arrays.w = wp.array(np.ascontiguousarray(w) if nbr.size else np.zeros((1, d)),
                            dtype=wp.types.vector(d, s), device=dev)
        counts = np.diff(row_off).astype(np.int64)
        values = rows["values"]
        if values is not None and not values.shape[0]:
            values = np.zeros((1, values.shape[1]))
        self._diffusion_values = values
        self._own_slice = (0, n_own)
        return self._finish(setup, order, CSR(arrays, counts, "hashgrid", d, s), boundary, is_owned, halo)

    def _lattice_plan(self, setup: Simulation, st) -> Optional[dict]:
        """Slabs of whole lattice planes along the last axis, or None where they do not apply.

        They apply to a set on the lattice structure ``st`` (no walls' ghosts) whose last axis is a longest
        one, when every rank gets a plane and its halo planes (the offsets' reach along the axis, on
        each side) are other ranks' planes, none twice.
        """
        if st is None or st.kind != "lattice" or setup.boundary is not None:
            return None
        d = setup.dim
        shape = [int(v) for v in st.arrays.shape]
        a = d - 1
        if shape[a] < max(shape[:d]):
            return None
        planes, reach, periodic = shape[a], int(st.arrays.reach[a]), bool(st.arrays.periodic[a])
        bounds = dist.slab_bounds(planes, self.ranks)
        own = np.diff(bounds)
        if own.min() < 1 or (periodic and np.any(planes - own < 2 * reach)):
            return None
        per_plane = setup.particles.n // planes
        plane_rank = np.repeat(np.arange(self.ranks), own)
        return {"owner": np.repeat(plane_rank, per_plane), "bounds": bounds, "reach": reach, "periodic": periodic,
                "planes": planes, "per_plane": per_plane, "shape": shape}

    def _plane_window(self, full: Simulation, r: int) -> Optional[np.ndarray]:
        """The planes rank ``r`` holds, in order: its own and the offsets' reach on each side, widened to every
        plane its SPH probes read (each taken nearest the slab, across a wrap); None where a periodic window
        would hold a plane twice."""
        plan = self._plan
        lo, hi, m = int(plan["bounds"][r]), int(plan["bounds"][r + 1]), plan["reach"]
        per, total = plan["per_plane"], plan["planes"]
        first, last = lo - m, hi + m
        support = self._probe_support(full, r)
        if support.size:
            k = support // per
            if plan["periodic"]:
                k = np.stack([k - total, k, k + total])
                gap = np.maximum(np.maximum(lo - k, k - (hi - 1)), 0)
                k = np.take_along_axis(k, np.argmin(gap, axis=0)[None], axis=0)[0]
            first, last = min(first, int(k.min())), max(last, int(k.max()) + 1)
        planes = np.arange(first, last)
        if not plan["periodic"]:
            return planes[(planes >= 0) & (planes < total)]
        return None if planes.size > total else planes % total

    def _restrict_lattice(self, full: Simulation, st):
        """The local Simulation of this rank's planes and their halo planes on a lattice structure of their own.

        The local lattice is not periodic along the slab axis (the halo planes stand for the wrap), and an
        owned row never reaches past the local faces: each takes the same path through the offsets as the
        single process's row, j = i + the offset's linear index or a wrap on the other axes, and sums the
        same neighbours' values in the same order with the same stored weights.
        """
        import warp as wp

        plan, r = self._plan, self.rank
        lo, hi = int(plan["bounds"][r]), int(plan["bounds"][r + 1])
        per = plan["per_plane"]
        planes = self._plane_window(full, r)
        lead = int(np.nonzero(planes == lo)[0][0])
        order = (planes[:, None] * per + np.arange(per)[None, :]).ravel()
        n = full.particles.n
        is_owned = np.zeros(n, dtype=bool)
        is_owned[order[lead * per:(lead + hi - lo) * per]] = True
        halo = order[~is_owned[order]]
        loc = np.full(n, -1, dtype=np.int64)
        loc[order] = np.arange(order.size)
        self._loc, self._order = loc, order
        shape = list(plan["shape"])
        shape[full.dim - 1] = planes.size
        periodic = [bool(v) for v in st.arrays.periodic]
        periodic[full.dim - 1] = False
        p = full.particles
        ls = build_lattice(tuple(shape), tuple(periodic), full.dim, p.dx, float(p.volume[0]), full.weight_rho0(),
                           full.kernel, full.h, full.scalar, full.device)
        if not np.array_equal(ls.offsets, st.offsets):
            raise ConfigError("ranks (mpiexec -n)", "the slab's lattice offsets differ from the whole set's")
        ls.arrays.w = wp.clone(st.arrays.w)  # the stored weights' bits (the gradient correction folded in)
        ls.weights = st.weights
        self._diffusion_values = None  # per offset, from the same offsets: the whole set's
        self._own_slice = (lead * per, (lead + hi - lo) * per)
        return self._finish(full, order, ls, None, is_owned, halo)

    def _finish(self, full: Simulation, order: np.ndarray, structure, boundary, is_owned: np.ndarray,
                halo: np.ndarray):
        """Sources, probes and zones of the owned particles, and the slab (Simulation.slab) of ``order`` with
        ``structure`` and ``boundary``: (local, {owner: halo indices})."""
        loc = self._loc
        source_weights = []
        for idx, wt in full.source_weights():
            mine = is_owned[idx]
            source_weights.append((loc[idx[mine]].astype(np.int32), wt[mine]))
        mine = self._probe_columns
        probes = {}
        if full.probe_index is not None:  # nearest: each probe's particle, on its owner
            probes = dict(probe_index=loc[full.probe_index[mine]].astype(np.int32),
                          probe_requested=full.probe_requested[mine])
        elif full.probe_table is not None:  # SPH: the single process's weights in its order, on one rank
            index, weight = (a[mine] for a in full.probe_table)
            used = (weight != 0.0) | (np.arange(index.shape[1]) == 0)
            index = loc[index]
            # an unused slot weighs 0: any particle held does (the probe's first), as in the 1D slabs
            index = np.where(used, index, index[:, :1])
            if np.any(index < 0):
                raise AssertionError("a probe's particle is missing from its rank's slab and halo")
            probes = dict(probe_table=(index.astype(np.int32), weight), probe_requested=full.probe_requested[mine])
        zones = None
        if full.zone_plan is not None:  # the owned particles driven and relaxed; the halo's also start on the wave
            real = order[:int(np.sum(order < full.particles.n))]
            held = np.zeros(full.particles.n, dtype=bool)
            held[real] = True
            prepared = full.zone_plan
            zones = zone_kernels.Zones(zone_kernels.restrict_zones(prepared, loc, is_owned), full.particles.x[real],
                                     full.dim, full.scalar, full.device, full.form,
                                     full.config.formulation == "linear",
                                     start=zone_kernels.restrict_zones(prepared, loc, held))
        local = full.slab(order, structure, owned=self._own_slice, boundary=boundary, source_weights=source_weights,
                          zones=zones, diffusion_values=self._diffusion_values, **probes)
        owner = self.owner
        need = {}
        for r in np.unique(owner[halo]):
            need[int(r)] = halo[owner[halo] == r]
        return local, need

    # -- gathering ------------------------------------------------------------

    def _gather(self, mine: np.ndarray) -> np.ndarray:
        """The whole-set array (N, ...) from every rank's owned rows, on every rank."""
        joined = dist.gather_owned(self.comm, mine, self.counts)
        out = np.empty_like(joined)
        out[np.concatenate(self.owned_of)] = joined
        return out

    def _whole(self, snap: Snapshot) -> Snapshot:
        a, b = self._own_slice
        return Snapshot(snap.step, snap.t, self.particles.x, self._gather(snap.drho[a:b]),
                          self._gather(snap.p[a:b]), self._gather(snap.u[a:b]))

    def snapshot(self, dt) -> Snapshot:
        """The whole set's current state, on every rank (collective: every rank calls it)."""
        return self._whole(self.local.snapshot(dt))

    def source_weights(self):
        return [(i.copy(), w.copy()) for i, w in self._source_weights]

    def probe_record(self, step: Optional[int] = None) -> Optional[dict]:
        """The whole set's probe record (Simulation.probe_record, up to ``step``), gathered on every rank
        (collective): each probe's columns from the rank that recorded it, in the single process's order."""
        if not self._probe_total:
            return None
        mine = self.local.probe_record(step)
        rows = (self.n_steps if step is None else min(int(step), self.n_steps)) // self.local.probe_interval + 1
        cols = self.comm.allgather(self._probe_columns)
        counts = np.array([c.size for c in cols], dtype=np.int64)
        order = np.concatenate(cols)
        out = {}
        for key in ("p", "u"):
            part = np.ascontiguousarray(np.swapaxes(mine[key], 0, 1))  # (P_mine, rows, ...)
            joined = dist.gather_owned(self.comm, part, counts)
            whole = np.empty_like(joined)
            whole[order] = joined
            out[key] = np.ascontiguousarray(np.swapaxes(whole, 0, 1))
        record = {"t": np.arange(rows) * self.local.probe_interval * self.dt, "p": out["p"], "u": out["u"],
                  "requested": self._probe_requested.copy(), "method": self.probe_method}
        if self._probe_global is not None:  # nearest: where each was recorded
            record.update(x=self.particles.x[self._probe_global].copy(), index=self._probe_global.copy())
        else:
            record["x"] = self._probe_requested.copy()
        record["moved"] = np.linalg.norm(self.particles.box.minimum_image(record["x"] - record["requested"]), axis=1)
        return record

    def zones_supplied(self, t: float) -> float:
        """Most energy the source zones can have fed in by ``t`` (s) and hold, J (zone_kernels.Zones.supplied):
        the whole zones' bound, the same on every rank (added once to the guard's bound, not summed)."""
        return 0.0 if self.local.zones is None else self.local.zones.supplied(t)

    @property
    def held(self) -> np.ndarray:
        """The whole-set indices of what this rank holds, in its local order: its owned particles, its halo,
        then the walls' ghosts (N + g) (int64; a copy)."""
        return self._order.copy()

    def memory_bytes(self) -> int:
        """This rank's device bytes (its slab, halo and structure)."""
        return self.local.memory_bytes()

    # -- checkpoints ----------------------------------------------------------

    def _gather_rows(self, key: str, mine: np.ndarray) -> np.ndarray:
        """The whole set's rows of a per-particle or per-layer state array, on every rank (collective)."""
        if key == "pml_split":  # the layer particles', in the whole set's order
            parts = self.comm.allgather((self._relax_pos, mine))
            out = np.zeros((self._relax_whole,) + mine.shape[1:], dtype=mine.dtype)
            for pos, vals in parts:
                out[pos] = vals
            return out
        a, b = self._own_slice
        n = self.particles.n
        real = self._gather(mine[a:b])
        out = np.zeros((self._n_all_whole,) + mine.shape[1:], dtype=mine.dtype)
        out[:n] = real
        if self._n_all_whole > n:  # the walls' ghosts: each holder's copy is its partner's (the same bits)
            n_real = self.local.particles.n
            for ids, vals in self.comm.allgather((self._order[n_real:] - n, mine[n_real:])):
                out[n + ids] = vals
        return out

    def checkpoint_state(self) -> dict:
        """The whole set's Simulation.checkpoint_state (the single process's layout), on every rank
        (collective): it resumes on any number of ranks, one included."""
        mine = self.local.checkpoint_state()
        if self._relax_whole and "pml_split" not in mine:  # a slab without layer particles: none of the PML's rows,
            # but the key all the same, so that every rank takes part in the same gathers in the same order
            mine["pml_split"] = np.zeros((0, self.dim), dtype=mine["u"].dtype)
        out = {}
        for key, value in sorted(mine.items()):
            if key in ("drho", "inv_rho", "pr", "u", "du_dt", "pml_split"):
                out[key] = self._gather_rows(key, value)
            elif key in ("probe_p", "probe_u"):
                cols = self.comm.allgather(self._probe_columns)
                parts = self.comm.allgather(value)
                whole = np.zeros((value.shape[0], self._probe_total) + value.shape[2:], dtype=value.dtype)
                for c, v in zip(cols, parts):
                    whole[:, c] = v
                out[key] = whole
            elif key == "work":  # the sources' work, summed in rank order
                total = 0.0
                for w in self.comm.allgather(float(value[0])):
                    total += w
                out[key] = np.array([total], dtype=value.dtype)
            else:
                out[key] = value
        out["n_particles"] = np.int64(self.particles.n)
        return out

    def _local_state(self, state) -> dict:
        """A whole-set checkpoint cut to this rank's rows (ConfigError naming ``resume`` where it is not one)."""
        if not isinstance(state, dict):
            raise ConfigError("resume", f"must be a dict from checkpoint_state, got {type(state).__name__}")
        rows = {"drho": self._n_all_whole, "inv_rho": self._n_all_whole, "pr": self._n_all_whole,
                "u": self._n_all_whole, "du_dt": self._n_all_whole, "pml_split": self._relax_whole}
        out = dict(state)
        for key, n in rows.items():
            if key not in state:
                continue  # a missing array is named by Simulation's own check
            a = np.asarray(state[key])
            if a.ndim < 1 or a.shape[0] != n:
                raise ConfigError("resume", f"{key} has {a.shape[0] if a.ndim else 0} rows, this run needs {n} "
                                  "(not the same run)")
            out[key] = a[self._relax_pos] if key == "pml_split" else a[self._order]
        for key in ("probe_p", "probe_u"):
            if key in state:
                a = np.asarray(state[key])
                if a.ndim < 2 or not self._probe_total or a.shape[1] != self._probe_total:
                    raise ConfigError("resume", f"{key} has shape {a.shape}, not this run's probes")
                out[key] = a[:, self._probe_columns]
        if "work" in state and self.rank != 0:  # rank 0 carries the whole work: the rank-order sum is the same
            out["work"] = np.zeros_like(np.asarray(state["work"]))
        return out

    # -- the loop -------------------------------------------------------------

    def run(self, t_end: float, *, initial: Optional[tuple] = None, on_check=None, resume: Optional[dict] = None,
            checkpoint_every: int = 0, checkpoint_seconds: float = 0.0, on_checkpoint=None,
            handle_signals: bool = True, then: Optional[Dict[str, float]] = None) -> Snapshot:
        """As :meth:`Simulation.run`, on every rank; returns the whole set's final snapshot (``then``: the
        start line names the phases after the run).

        SIGINT/SIGTERM on any rank (with ``handle_signals``, main thread only) stop every rank at
        the next check: each rank's stop flag travels with the energies of that check, so all see
        it at the same step, and :class:`SimulationInterrupted` is raised on every rank with the
        whole set's state there as ``partial`` and its :meth:`checkpoint_state` as ``state``.
        ``resume``, ``checkpoint_every``, ``checkpoint_seconds`` (rank 0's clock decides),
        ``on_checkpoint`` (called on every rank): as Simulation's, with whole-set checkpoints.
        """
        t_end, checkpoint_every, checkpoint_seconds = check_run_arguments(
            t_end, on_check, checkpoint_every, checkpoint_seconds, on_checkpoint)
        sim, comm = self.local, self.comm
        drho0, u0 = initial_state(initial, self.particles.n, self.dim, self.rho0_i)  # the whole set's
        real = self._order[:sim.particles.n]
        initial = (drho0[real], u0[real])
        dt, n_steps, interval, chunk = sim.schedule(t_end)
        self.dt, self.n_steps = dt, n_steps
        if resume is not None:  # refused alike on every rank: every rank reads the same checkpoint
            resume = sim.check_resume(self._local_state(resume), dt, n_steps, interval, chunk)
        limit = self.config.energy_growth_limit
        halo = self.halo

        def supplied(done, e0):  # the point sources' work summed over the ranks, and the zones' bound (whole)
            return e0 + dist.sum_over_ranks(comm, (sim.work(), 0))[0] + self.zones_supplied(done * dt)

        def timed():
            halo.seconds = halo.wait_seconds = halo.stage_seconds = 0.0

        parts = Parts(
            start=lambda: sim.start(dt, initial), step=lambda: sim.step(dt),
            steps=lambda first, count: [sim.step(dt) for _ in range(count)],
            energy=lambda: sim.energy(dt), supplied=supplied,
            excess=lambda energy, supplied, bound: (
                f"acoustic energy {energy:.4g} J exceeds {limit:g} x the {supplied:.4g} J the initial state and "
                f"the sources supplied"),
            keep_good=sim.keep_good, good_snapshot=lambda: self._whole(sim.good_snapshot(dt)),
            snapshot=lambda: self.snapshot(dt), start_line=lambda done, per_step: self._start_line(n_steps, dt, done, then),
            resume=None if resume is None else (lambda: sim.load_state(resume)), checkpoint=self.checkpoint_state,
            reduce=lambda values, stop, due: dist.sum_over_ranks(comm, values, stop, due),
            stop_reason=lambda reason: next(r for r in comm.allgather(reason) if r is not None),
            barrier=comm.Barrier, lead=self.rank == 0, timed=timed,
            stopped=lambda: self._gather_clocks(loop.wall_time_s, loop.cpu_time_s))
        loop = RunLoop(parts, dt=dt, n_steps=n_steps, interval=interval, chunk_steps=chunk, device=sim.device,
                       graph=False, energy_growth_limit=limit, progress=self.config.progress and self.rank == 0,
                       compile_note=False)
        sim.run_info = loop.info  # what checkpoint_state records, kept up to date by the loop
        try:
            return loop.run(on_check, checkpoint_every=checkpoint_every, checkpoint_seconds=checkpoint_seconds,
                            on_checkpoint=on_checkpoint, handle_signals=handle_signals)
        except (SimulationDiverged, SimulationInterrupted, ConfigError, MemoryError):
            raise  # alike on every rank
        except BaseException as e:  # noqa: BLE001 - this rank alone failed: take the others down
            dist.abort(e)
            raise
        finally:
            self.compile_time_s = loop.compile_time_s
            if loop.info["e0"] is not None:
                self.initial_energy = loop.info["e0"]

    def _gather_clocks(self, wall_s, cpu_s) -> None:
        """The run's clocks and every rank's seconds in the exchange, at its end or a stop (collective)."""
        self.wall_time_s, self.cpu_time_s = wall_s, cpu_s
        self.halo_times_s = self.comm.allgather(self.halo.seconds)
        self.halo_time_s = max(self.halo_times_s)  # the slowest rank's
        self.halo_wait_s = self.comm.allgather(self.halo.wait_seconds)
        self.halo_stage_s = self.comm.allgather(self.halo.stage_seconds)  # staged on a GPU: copies, (un)packing
        self.cpu_times_s = self.comm.allgather(self.cpu_time_s)

    def _start_line(self, n_steps, dt, done=0, then=None) -> str:
        where = f", resuming at step {done}" if done else ""
        after = "".join(f", then about {report.format_seconds(s)} of {name}" for name, s in (then or {}).items())
        return (f"  N = {self.particles.n} particles ({self.dim}D, {self.structure.kind}) on {self.ranks} MPI ranks "
                f"({self.mode} slabs along axis {self.slab_axis}), {float(np.median(self.neighbour_counts)):g} "
                f"neighbours/particle, dt = {dt:.4g} s, {n_steps} steps{where}, {self.device} {self.config.precision}"
                f"{after}")
