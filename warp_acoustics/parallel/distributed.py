"""MPI for the solver's runs on several ranks: the world, agreement on refusals, the collectives.

Optional: needs the ``[mpi]`` extra (mpi4py and an MPI, e.g. the ``mpich`` wheel).
A scene started by a launcher on more than one rank runs on them
(``mpiexec -n 2 python -m scenarios.one_way --out DIR``; parallel/ranks.py cuts the
set into slabs); a single process never imports mpi4py. The world size is read from
the launcher's environment (MPICH's ``PMI_SIZE``, Open MPI's ``OMPI_COMM_WORLD_SIZE``)
and then from MPI itself, so that every scene takes part without a flag of its own,
and ``mpiexec -n 1`` is the single-process run.

No hangs. Everything that can refuse the input runs on every rank before any
communication, on the same data, so every rank refuses it alike; what only one
rank can find (building its slab) is agreed by a gather (:func:`agree`) and raised
everywhere. An unexpected failure on one rank prints one line and calls ``Abort``
(:func:`abort`). The energy guard's sums run in rank order on every rank
(:func:`sum_over_ranks`), so that every rank takes the same decision.
"""

from __future__ import annotations

import os
import sys
import time
from typing import Callable

import numpy as np

from warp_acoustics.errors import ConfigError, WarpAcousticsError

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


def slab_bounds(n: int, ranks: int) -> np.ndarray:
    """[lo_0, lo_1, ..., n]: consecutive slabs of n particles, sizes differing by at most one."""
    return np.array([n * k // ranks for k in range(ranks + 1)], dtype=np.int64)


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
