"""How much memory a run will take, estimated from its data layout before anything large is allocated.

A run's bytes are sums over the arrays it holds, each a count times an item size; the counts
are the particles N, the walls' ghosts G (N + G = ``n_all``), the neighbour pairs P (per
particle K, the lattice offsets within the kernel support: ``structures.lattice.lattice_offsets``)
and the probes' rows; the item size s is the precision's (4 bytes float32, 8 float64), a
vector of d of them ``d s``.

device (the arrays the step reads, solver/state_arrays.py, the structure, the options)::

    state      n_all (6 s + 5 d s) + N s     δρ ×2, the rates' 1/ρ ×2, p/ρ², u, du/dt, u_sync,
                                             the guard's kept δρ, u, du/dt; the volumes
    media      3 s n_all                     several media: ρ0, c0, Z per particle
    lattice    K (12 + 4 + d s)              offsets, linear offsets, one weight each
    csr        4 (n_all + 1) + P (4 + d s)   row offsets, neighbour index, weight vector per pair
    band       n_all (K + 1) s (1D)          one weight per band entry (2 half + 1 per row)
    search     n_all (24 + s)                the vec3 points and masses (the grid's cells not counted)
    set-up     n_all (24 + 8 + 4)            the search's vec3d points, float64 masses, int32 counts
    diffusion  P (d + 1) s + n_all d s + N d² s     its pair table, gradient and L_i
    PML        2 d s n_all                   the split parts of δρ per axis (bound: every particle)
    probes     rows P_probes (1 + d) s       the record of p and u

host (NumPy, besides the interpreter already resident): the particle set (x, V: N (d + 1) 8),
the media per particle (2 N 8), the neighbour counts (N 8); with the gradient correction on a
pair list its host lists and pair temporaries (P (4 + 4 d 8 + d² 8) + N d² 8); the result's
fields at the end (N (3 d + 5) 8: positions, p, p_exact, u, u_exact, masks); five sets of fields
(δρ or p, p, u: N (2 + d) 8 each) for the initial state, its copy into the solver's layout, the
snapshot (float64 from the device's precision), the exact solution and its temporaries. On a CPU device
the device's arrays are in host memory too.

Per MPI rank (parallel/ranks.py) each rank holds its slab: the counts above of N / ranks
particles plus the halo (two kernel supports of the slab's faces).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass


from warp_acoustics.errors import ConfigError
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.structures.lattice import lattice_offsets

#: the share of the available memory a run may plan to fill (the rest: Warp's, the allocator's, the OS's)
USABLE_SHARE = 0.9


@dataclass(frozen=True)
class MemoryEstimate:
    """The estimated peak bytes of a run: ``host`` (NumPy, plus the device's on a CPU device) and ``device``
    (Warp's arrays); ``n`` the particles it was made for, ``dim`` d, ``dx`` m, ``parts`` bytes by name."""

    host: int
    device: int
    n: int
    dim: int
    dx: float
    cpu: bool
    parts: dict


def neighbours_per_particle(kernel, h_ratio: float, dim: int) -> int:
    """K: the lattice neighbours within the kernel support of h = h_ratio dx (itself excluded), d = ``dim``."""
    return int(lattice_offsets(kernel, h_ratio, 1.0, dim).shape[0])


def lattice_count(box, dx: float) -> int:
    """The particles geometry.box_lattice(box, dx) would make, counted without allocating them."""
    n = 1
    for lo, hi, per in zip(box.lo, box.hi, box.periodic):
        if per:
            n *= max(int(round((hi - lo) / dx)), 0)
        else:
            n *= max(math.floor(hi / dx + 1e-9) - math.ceil(lo / dx - 1e-9) + 1, 0)
    return int(n)


def estimate(n: int, dim: int, config, kind: str, *, n_ghosts: int = 0, multi: bool = False, pml: bool = False,
             probes: int = 0, probe_rows: int = 0, cpu: bool = True) -> MemoryEstimate:
    """The :class:`MemoryEstimate` of a run of ``n`` particles (and ``n_ghosts`` walls' ghosts) in ``dim``
    dimensions with ``config`` (SolverConfig: dx, h_ratio, kernel, precision, correction, diffusion) on the
    structure ``kind`` (lattice, csr, band, search), several media (``multi``), a PML, ``probes`` probes
    recording ``probe_rows`` rows; ``cpu``: the device is the host (its arrays counted in ``host`` too)."""
    s = 4 if config.precision == "float32" else 8
    d, n = int(dim), int(n)
    n_all = n + int(n_ghosts)
    k = neighbours_per_particle(get_kernel(config.kernel), config.h_ratio, d)
    pairs = n_all * k
    dev = {"state": n_all * (6 * s + 5 * d * s) + n * s}
    if multi:
        dev["media"] = 3 * s * n_all
    if kind == "lattice":
        dev["structure"] = k * (16 + d * s)
    elif kind == "band":  # a row of 2 half + 1 entries, the particle itself included
        dev["structure"] = n_all * (k + 1) * s
    elif kind == "search":
        dev["structure"] = n_all * (24 + s)
    else:
        dev["structure"] = 4 * (n_all + 1) + pairs * (4 + d * s)
    setup = n_all * (24 + 8 + 4) if kind in ("csr", "band") else 0
    if config.diffusion > 0.0:
        dev["diffusion"] = pairs * (d + 1) * s + n_all * d * s + n * d * d * s
    if pml:
        dev["pml"] = 2 * d * s * n_all
    if probes:
        dev["probes"] = int(probe_rows) * int(probes) * (1 + d) * s
    host = {"particles": n * (d + 1) * 8, "media": 2 * n * 8, "counts": n * 8, "result": n * (3 * d + 5) * 8,
            "fields": 5 * n * (2 + d) * 8}
    if kind == "band":  # the band is filled in float64 on the device, copied to the host and back
        host["band"] = 2 * pairs * 8
        setup += pairs * 8
    if config.correction == "kgc" and kind in ("csr", "band"):
        host["kgc"] = pairs * (4 + 4 * d * 8 + d * d * 8) + n * d * d * 8
    device = sum(dev.values()) + setup
    total_host = sum(host.values()) + (device if cpu else 0)
    parts = {**{f"device {k_}": v for k_, v in dev.items()}, "device set-up": setup,
             **{f"host {k_}": v for k_, v in host.items()}}
    return MemoryEstimate(int(total_host), int(device), n, d, float(config.dx), bool(cpu), parts)


def resident_bytes() -> int:
    """This process's resident set size now, bytes (0 where /proc is not readable)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def host_available() -> int:
    """Host memory available to a new allocation, bytes: /proc/meminfo's MemAvailable (else free pages)."""
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES")) * int(os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError):
        return 0


def device_available(device) -> int:
    """Free memory of a CUDA device (Warp's ``free_memory``), bytes; None on the CPU."""
    if device is None or not getattr(device, "is_cuda", False):
        return None
    return int(device.free_memory)


def _gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB"


def fitting_dx(est: MemoryEstimate, need: float, available: float) -> float:
    """The dx at which ``need`` bytes (∝ N ∝ dx^-d) fit in USABLE_SHARE of ``available``."""
    return est.dx * (need / max(USABLE_SHARE * available, 1.0)) ** (1.0 / est.dim)


def check(est: MemoryEstimate, device=None, *, host_free: int = None, device_free: int = None,
          where: str = "") -> None:
    """Refuse (ConfigError naming ``dx``, one line) a run whose estimate exceeds USABLE_SHARE of the memory
    available: the host's (``host_free``, default :func:`host_available`) and, on a CUDA ``device``, the
    device's (``device_free``, default its free memory). ``where``: what the run is (for the message)."""
    host_free = host_available() if host_free is None else int(host_free)
    if device_free is None:
        device_free = device_available(device)
    tests = [("host", est.host, host_free)]
    if device_free is not None and not est.cpu:
        tests.append(("device", est.device, device_free))
    for name, need, free in tests:
        if free and need > USABLE_SHARE * free:
            fit = fitting_dx(est, need, free)
            raise ConfigError("dx", f"{est.dx:g} m gives {est.n} particles{where} ({est.dim}D), about "
                              f"{_gib(need)} of {name} memory, more than the {_gib(free)} available"
                              f"{' on ' + str(device) if name == 'device' else ''}; use dx >= {fit:.3g} m")


def check_scene(n: int, dim: int, config, device, *, kind: str = None, multi: bool = False, pml: bool = False,
                n_probes: int = 0, probe_rows: int = 0, n_ghosts: int = 0, where: str = "") -> MemoryEstimate:
    """:func:`estimate` then :func:`check` for a run about to be built; returns the estimate. ``kind`` None:
    the structure ``auto`` picks for a lattice (the band in 1D, the lattice else; CSR with walls)."""
    if kind is None:
        kind = config.structure if config.structure != "auto" else ("band" if dim == 1 else (
            "csr" if n_ghosts else "lattice"))
        if config.update == "every_step":
            kind = "search"
    cpu = device is None or not getattr(device, "is_cuda", False)
    est = estimate(n, dim, config, kind, n_ghosts=n_ghosts, multi=multi, pml=pml, probes=n_probes,
                   probe_rows=probe_rows, cpu=cpu)
    check(est, device, where=where)
    return est


def ghosts_bound(n: int, dim: int, n_walls: int, h_ratio: float, kernel) -> int:
    """An upper bound of the walls' ghosts: per wall, the particles within a kernel support of it
    (a face of the lattice, N^((d-1)/d) particles, times the support's spacings)."""
    if not n_walls:
        return 0
    layers = math.ceil(kernel.radius(h_ratio))
    face = n ** ((dim - 1) / dim) if dim > 1 else 1.0
    return int(n_walls * layers * math.ceil(face))


def probe_rows(t_end: float, config, c_max: float, probe_interval: int) -> int:
    """The probes' record rows of a run to ``t_end``: n_steps / probe_interval + 1, dt = cfl h / c_max."""
    dt = config.cfl * config.h_ratio * config.dx / c_max
    return int(math.ceil(t_end / dt)) // max(int(probe_interval), 1) + 1
