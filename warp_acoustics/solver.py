"""Leapfrog (kick-drift-kick) time integration of eqs. (4)-(6) on Warp.

Per step n -> n+1, with δρ held at whole steps and u at half steps:

    δρ^{n+1}  = δρ^n + dt · D(u^{n+1/2}, δρ^n)        eq. (4)       [drift]
    a^{n+1}   = A(δρ^{n+1})                          eqs. (5), (6)
    u^{n+3/2} = u^{n+1/2} + dt · a^{n+1}                           [kick]

started by u^{1/2} = u^0 + dt/2 · a^0; u^n = u^{n+1/2} - dt/2 · a^n recovers the
velocity at whole steps for output. This is the kick-drift-kick leapfrog with the
closing and opening half-kicks of consecutive steps merged: second order in dt,
one evaluation of each rate per step. Driven particles get the prescribed wave at
every time level instead (δρ at t^{n+1}, u at t^{n+1/2}).

Stability: on a uniform lattice the scheme is stable for CFL = c0 dt / h up to
:func:`warp_acoustics.stability.max_stable_cfl` (about 1.9 for the cubic spline at
h/dx = 1.3 or 2). The run refuses a larger CFL unless ``allow_unstable`` is set.

Every ``check_interval`` steps an acoustic-energy and finiteness guard runs: it
stops the run with :class:`SimulationDiverged` — carrying the last state that
passed — when a value is non-finite or when the energy of the free particles
exceeds ``energy_growth_limit`` times what the initial state plus the sources
could have supplied (the sources' intensity is at most A^2/(rho0 c0) each).

Steps between checks are captured once into a graph (``wp.ScopedCapture``, CPU
and CUDA), which removes the per-launch overhead on small problems.

Walls, absorbing layers and transparent source zones (``boundaries``, see
boundaries.py) add mirror particles to the set and, in every step, two small
launches after the drift and two after the kick, over the damped particles and
over the ghosts only; without them the step is the plain one.

A run says what it does only when asked (``progress``; see progress.py): a start
line with N, neighbours, dt, steps, device and an estimate of the stepping time,
a note while kernels compile, then a progress bar. At every check it also
honours a stop request (SIGINT/SIGTERM: :class:`SimulationInterrupted` with the
state reached) and, every ``checkpoint_every`` steps, hands
:meth:`Simulation.checkpoint_state` to a callback. A run resumed from that state
(``resume=``) replays exactly the steps and graph chunks the uninterrupted run
would have, so its result is bit-identical on the same device and precision.
"""

from __future__ import annotations

import contextlib
import math
import time
import typing
from dataclasses import asdict, dataclass
from typing import Callable, Optional

import numpy as np
import warp as wp

from . import accuracy
from . import boundaries as bd
from . import equations as eq
from . import progress as report
from . import validation
from .errors import ConfigError, SimulationDiverged, SimulationInterrupted
from .guard import KeptState
from .kernels import get_kernel
from .neighbours import SEARCHES, build_band, build_neighbour_list, make_hash_grid, make_search, points_from_x
from .particles import Particles
from .sources import zone_table
from .stability import max_stable_cfl

PRECISIONS = {"float32": wp.float32, "float64": wp.float64}
COMPILE_NOTE = "  setting up: neighbour search and Warp kernels (compiled on first use, then cached) ..."
STATE_ARRAYS = ("drho", "inv_rho", "pr", "u", "du_dt", "clock")
UPDATES = ("once", "every_step")
DEFAULT_CFL = 1.0


@dataclass
class SolverConfig:
    """Numerical method and execution options.

    Attributes:
        dx: particle spacing, m.
        h_ratio: smoothing length over spacing, h = h_ratio dx (dimensionless).
        kernel: smoothing kernel name (see kernels.KERNELS).
        cfl: c0 dt / h (dimensionless); dt is then shortened so t_end is hit exactly.
        neighbours: neighbour search, ``hashgrid`` or ``allpairs``.
        update: ``once`` — search once and keep the list with ∂W/∂x (particles are
            fixed); ``every_step`` — search and evaluate ∂W/∂x in every rate call.
        precision: ``float32`` or ``float64`` for positions and state.
        device: Warp device, ``cpu`` or ``cuda[:n]``.
        graph: capture the steps between checks into a graph.
        check_interval: steps between energy/finiteness checks (0: about 50 per run).
        energy_growth_limit: allowed energy over the supplied energy bound.
        allow_unstable: run even above the predicted CFL limit.
        progress: say on stderr what the run does: a start line, a note while kernels
            compile, a progress bar (off: silent; the ``warp_acoustics`` logger still
            gets the start line).
        allow_under_resolved: run scenes with fewer points per wavelength than the
            method carries (warned about and marked in metrics.json).
        allow_long_run: run scenes past the time their exact solution holds (likewise).
        correction: ``none`` or ``kgc`` (kernel gradient correction, see accuracy.py).
        formulation: ``paper`` (eqs. (4), (5) with ρ = ρ0 + δρ) or ``linear`` (with ρ0).
        diffusion: δ-SPH density diffusion coefficient delta (0: none, the paper's scheme).
        diffusion_form: ``antuono`` (vanishes on linear fields) or ``molteni`` (a Laplacian).
    """

    dx: float = 0.05
    h_ratio: float = 2.0
    kernel: str = "cubic"
    cfl: float = DEFAULT_CFL
    neighbours: str = "hashgrid"
    update: str = "once"
    precision: str = "float64"
    device: str = "cpu"
    graph: bool = True
    check_interval: int = 0
    energy_growth_limit: float = 4.0
    allow_unstable: bool = False
    progress: bool = False
    allow_under_resolved: bool = False
    allow_long_run: bool = False
    correction: str = "none"
    formulation: str = "paper"
    diffusion: float = 0.0
    diffusion_form: str = "antuono"

    def validate(self) -> "SolverConfig":
        """Raise ConfigError naming the first bad parameter; return self."""
        validation.positive("dx", self.dx)
        validation.positive("h_ratio", self.h_ratio)
        kernel = get_kernel(self.kernel)
        validation.positive("cfl", self.cfl)
        validation.choice("neighbours", self.neighbours, SEARCHES)
        validation.choice("update", self.update, UPDATES)
        validation.choice("precision", self.precision, tuple(PRECISIONS))
        if not validation.finite("energy_growth_limit", self.energy_growth_limit) > 1.0:
            # leapfrog's energy oscillates about the conserved value: a limit <= 1 fails sound runs
            raise ConfigError("energy_growth_limit", f"must be a finite number > 1, got {self.energy_growth_limit!r}")
        validation.integer("check_interval", self.check_interval, 0)
        for flag in ("graph", "allow_unstable", "progress", "allow_under_resolved", "allow_long_run"):
            validation.boolean(flag, getattr(self, flag))
        if kernel.support * self.h_ratio <= 1.0:
            raise ConfigError("h_ratio", f"{self.h_ratio} gives the {kernel.name} kernel a support of "
                              f"{kernel.support * self.h_ratio:.3g} dx, which reaches no neighbour; "
                              f"need h_ratio > {1.0 / kernel.support:.3g}")
        validation.choice("correction", self.correction, accuracy.CORRECTIONS)
        validation.choice("formulation", self.formulation, accuracy.FORMULATIONS)
        validation.non_negative("diffusion", self.diffusion)
        validation.choice("diffusion_form", self.diffusion_form, accuracy.DIFFUSION_FORMS)
        accuracy.check_supported(self)
        if accuracy.is_plain(self):
            limit = max_stable_cfl(kernel, self.h_ratio)
        else:
            limit = accuracy.max_stable_cfl(kernel, self.h_ratio, self.correction, self.diffusion,
                                            self.diffusion_form)
        if self.cfl > limit and not self.allow_unstable and self.diffusion > 0.0:
            plain = accuracy.max_stable_cfl(kernel, self.h_ratio, self.correction, 0.0, self.diffusion_form)
            if self.cfl <= plain:  # the diffusion, not the time step, is what is too large
                lo, hi = 0.0, self.diffusion
                for _ in range(60):
                    mid = 0.5 * (lo + hi)
                    ok = accuracy.max_stable_cfl(kernel, self.h_ratio, self.correction, mid,
                                                 self.diffusion_form) >= self.cfl
                    lo, hi = (mid, hi) if ok else (lo, mid)
                raise ConfigError("diffusion", f"{self.diffusion:g} ({self.diffusion_form}) lowers the leapfrog "
                                  f"stability limit to cfl <= {limit:.4g} (from {plain:.4g} without diffusion), below "
                                  f"this run's cfl {self.cfl:g}; allowed at cfl {self.cfl:g}: "
                                  f"0 <= diffusion <= {lo:.4g}")
        if self.cfl > limit and not self.allow_unstable:
            options = "" if accuracy.is_plain(self) else (f" with correction {self.correction} and diffusion "
                                                          f"{self.diffusion:g} ({self.diffusion_form})")
            raise ConfigError("cfl", f"{self.cfl} exceeds the leapfrog stability limit {limit:.4g} of the "
                              f"{kernel.name} kernel at h_ratio {self.h_ratio}{options}; "
                              f"allowed: 0 < cfl <= {limit:.4g}")
        resolve_device(self.device)
        return self

    def as_dict(self) -> dict:
        """Plain dict for metrics.json."""
        return asdict(self)


def resolve_device(name: str):
    """The Warp device called ``name``; ConfigError naming ``device`` if absent."""
    if not isinstance(name, str):
        raise ConfigError("device", f"must be a device name such as cpu or cuda:0, got {name!r}")
    if name.startswith("cuda") and not wp.is_cuda_available():
        # asking Warp for a CUDA device here makes its native library print raw driver errors
        raise ConfigError("device", f"{name!r} is not available here: no CUDA driver or GPU found; available: cpu")
    try:
        return wp.get_device(name)
    except Exception:
        available = ", ".join(str(d) for d in wp.get_devices())
        raise ConfigError("device", f"{name!r} is not available here; available: {available}") from None


@dataclass
class Medium:
    """The resting fluid.

    Attributes:
        c0: sound speed, m/s.
        rho0: rest density, kg/m^3.
    """

    c0: float = 340.0
    rho0: float = 1.0

    def validate(self) -> "Medium":
        validation.positive("c0", self.c0)
        validation.positive("rho0", self.rho0)
        return self


@dataclass
class Snapshot:
    """The state at one time level, on the host in float64.

    Attributes:
        step: step index n.
        t: time t^n, s.
        x: positions, m, shape (N,) (the particle set's own array: do not modify).
        drho: δρ, kg/m^3, shape (N,).
        p: pressure, Pa, shape (N,).
        u: velocity at t^n, m/s, shape (N,).
    """

    step: int
    t: float
    x: np.ndarray
    drho: np.ndarray
    p: np.ndarray
    u: np.ndarray


def check_geometry(particles: Particles, config: SolverConfig, boundary=None) -> None:
    """The checks :class:`Simulation` makes of a whole particle set (ConfigError), building nothing.

    ``boundary``: the set's :class:`warp_acoustics.boundaries.Prepared` (its ghosts and
    relaxed particles), if any. For a caller that builds slabs of the set (distributed.py).
    """
    probe = Simulation.__new__(Simulation)
    kernel = get_kernel(config.kernel)
    precise = config.update == "once" or config.precision == "float64"
    probe.particles, probe.config, probe.boundary, probe.owned = particles, config, boundary, None
    probe.kernel = kernel
    probe.radius = kernel.radius(config.h_ratio * config.dx) * (1.0 - (1e-9 if precise else 1e-4))
    probe._check_geometry()


def _concrete(kernel, scalar, x_scalar):
    """The overload of a generic kernel for ``scalar`` (vec3 for ``points``, ``x_scalar`` for ``x``).

    Resolving the overload once avoids Warp's per-launch type matching.
    """
    if not kernel.is_generic:
        return kernel
    vec = wp.types.vector(3, scalar)
    types = []
    for a in kernel.adj.args:
        t = a.type
        if t is typing.Any:
            types.append(scalar)
        elif wp.types.is_array(t) and t.dtype is typing.Any:
            dtype = {"points": vec, "x": x_scalar}.get(a.label, scalar)
            types.append(wp.array(dtype=dtype, ndim=t.ndim))
        else:
            types.append(t)
    return wp.overload(kernel, types)


def check_resume_state(state, n: int, scalar, dt, n_steps, interval, chunk_steps) -> dict:
    """A :meth:`Simulation.checkpoint_state` checked against a run of ``n`` particles in ``scalar``
    precision with this schedule: ConfigError naming ``resume`` and what differs; returns ``state``."""
    if not isinstance(state, dict):
        raise ConfigError("resume", f"must be a dict from Simulation.checkpoint_state, got {type(state).__name__}")
    missing = [k for k in STATE_ARRAYS + ("cur", "step", "n_steps", "dt", "interval", "chunk_steps", "e0")
               if k not in state]
    if missing:
        raise ConfigError("resume", f"the state lacks {', '.join(missing)}")
    want = {"n_steps": n_steps, "dt": dt, "interval": interval, "chunk_steps": chunk_steps}
    for key, value in want.items():
        got = np.asarray(state[key]).item()
        if got != value:
            raise ConfigError("resume", f"the state was saved with {key} = {got!r}, this run has {value!r} "
                              "(not the same run)")
    dtype = np.dtype(np.float64 if scalar == wp.float64 else np.float32)
    for key in STATE_ARRAYS:
        a = np.asarray(state[key])
        shape, dt_ = ((2,), np.dtype(np.int32)) if key == "clock" else ((n,), dtype)
        if a.shape != shape or a.dtype != dt_:
            raise ConfigError("resume", f"{key} has shape {a.shape} and type {a.dtype}, this run needs "
                              f"{shape} of {dt_} (not the same run or precision)")
    step, cur = int(np.asarray(state["step"])), int(np.asarray(state["cur"]))
    if not (0 < step < n_steps) or cur not in (0, 1) or int(state["clock"][0]) != step:
        raise ConfigError("resume", f"inconsistent state: step {step} of {n_steps}, buffer {cur}, "
                          f"clock {state['clock'].tolist()}")
    if not math.isfinite(float(state["e0"])):
        raise ConfigError("resume", "the guard's reference energy e0 is not finite")
    return state


class Simulation:
    """SPH linear acoustics on a fixed 1D particle set.

    Build with the particles, the medium and a :class:`SolverConfig` (and
    optionally :class:`warp_acoustics.boundaries.Boundaries`: walls, layers,
    transparent zones; ``particles`` then holds the set with the walls' ghosts,
    zone_of = -2); call :meth:`run` to advance to an end time and get a
    :class:`Snapshot` back.

    ``owned=(lo, hi)`` makes it one slab of a larger set with halo particles around
    [lo, hi) (distributed.py, which also passes the slab's share of a prepared
    :class:`warp_acoustics.boundaries.Prepared` as ``boundaries``): the whole-set
    checks are then the caller's and :meth:`energy` sums over [lo, hi) only. Such a
    caller steps with the public halves (:meth:`schedule`, :meth:`start`,
    :meth:`step_halves`, :meth:`halo_fields`) instead of :meth:`run`.
    """

    def __init__(self, particles: Particles, medium: Medium, config: SolverConfig,
                 boundaries: Optional[bd.Boundaries] = None, *, owned: Optional[tuple] = None):
        with report.slow_note(getattr(config, "progress", False) is True, COMPILE_NOTE) as shown:
            self._build(particles, medium, config, boundaries, owned)
        self._compile_noted = bool(shown)  # say it once per simulation

    def _build(self, particles: Particles, medium: Medium, config: SolverConfig,
               boundaries: Optional[bd.Boundaries] = None, owned: Optional[tuple] = None):
        validation.instance("particles", particles, Particles)
        validation.instance("medium", medium, Medium)
        validation.instance("config", config, SolverConfig)
        # owned = (lo, hi): this set is one slab of a larger one plus halo particles
        # (distributed.py): the whole-set checks are the caller's, the guard's energy
        # sums over [lo, hi), and ``boundaries`` is the slab's share of a prepared set
        self.owned = None if owned is None else (int(owned[0]), int(owned[1]))
        if boundaries is not None and not (self.owned is not None and isinstance(boundaries, bd.Prepared)):
            validation.instance("boundaries", boundaries, bd.Boundaries)
        self.config = config.validate()
        self.medium = medium.validate()
        self.particles = particles
        self.kernel = get_kernel(config.kernel)
        self.device = resolve_device(config.device)
        self.scalar = PRECISIONS[config.precision]
        self.h = config.h_ratio * config.dx
        # The fast path ("once") finds neighbours and weights in float64 whatever the
        # run's precision: it happens once, and float32 positions far from the
        # origin would otherwise misplace particles by a sizeable fraction of dx.
        # The searching paths work in the run's precision, as they must per step.
        self.geometry_scalar = wp.float64 if config.update == "once" else self.scalar
        # Pairs at exactly the cutoff contribute F'(support) = 0: drop them from the
        # search, or round-off of the positions adds useless neighbours at
        # r = support * h. F' vanishes at least quadratically there, so what the
        # margin drops is below the precision's round-off.
        shrink = 1e-9 if self.geometry_scalar == wp.float64 else 1e-4
        self.radius = self.kernel.radius(self.h) * (1.0 - shrink)
        # walls, layers, transparent zones (boundaries.py): ghosts join the particle set
        self.boundary = None
        if isinstance(boundaries, bd.Prepared):
            self.boundary = boundaries
            self.particles = particles = boundaries.particles
        elif boundaries is not None and not boundaries.empty:
            self._check_geometry()
            self.boundary = boundaries.prepare(particles, medium.c0, self.kernel.radius(self.h))
            self.particles = particles = self.boundary.particles
        self._check_geometry()

        s, dev, g = self.scalar, self.device, self.geometry_scalar
        p = particles
        self._x64 = wp.array(p.x, dtype=wp.float64, device=dev)
        self._x = self._x64 if s == wp.float64 else wp.array(p.x, dtype=s, device=dev)
        # x as the kernels read it for the driven phase, in float64: the geometry's own
        # positions (float64 on the fast path, the run's precision when searching)
        self._x_phase = self._x64 if g == wp.float64 else wp.array(self._x.numpy().astype(np.float64), device=dev)
        self._volume = wp.array(p.volume, dtype=s, device=dev)
        self._zone_of = wp.array(p.zone_of, dtype=wp.int32, device=dev)
        self._zones = wp.array(zone_table(p.zones, medium.c0, medium.rho0).reshape(-1, 5) if p.zones
                               else np.zeros((1, 5)), dtype=wp.float64, device=dev)
        self._grad_scale = self.kernel.norm(1) / self.h**2

        t0 = time.perf_counter()
        x_geom = self._x64 if g == wp.float64 else self._x
        points = points_from_x(x_geom, g, dev)
        mass = wp.array(p.mass(medium.rho0), dtype=g, device=dev)
        grid = make_hash_grid(points, self.radius, g, dev) if config.neighbours == "hashgrid" else None
        self._neighbours = None
        if config.update == "once":
            self.band = build_band(x_geom, points, self.radius, self.kernel.kind, self.h, self._grad_scale, mass,
                                   config.neighbours, g, s, dev, column_major=dev.is_cuda, grid=grid)
            self.neighbour_counts = self.band.counts
            if self.neighbour_counts[p.free].min(initial=1) == 0:
                raise ConfigError("h_ratio", "some free particles have no neighbour within the kernel support")
            del grid, points, mass  # nothing but the band is needed to step
            # the options need the float64 neighbour list once, for their weights
            self._options = None if accuracy.is_plain(config) else accuracy.FastPathOptions(
                config, self.band, p, medium, self.h, s, dev, self.neighbours)
            self._neighbours = None
            self.structure = self.band
        else:
            self.band, self.neighbour_counts = None, None
            self._options = None
            self.structure = make_search(config.neighbours, self._x, points, self.radius, self.kernel.kind, self.h,
                                         self._grad_scale, mass, s, dev, grid)
            del grid, points, mass
        # the drift kernel always takes the diffusion's tables; without them, the structure's own
        # (unread) and a one-word gradient
        o = self._options
        nb = self.structure.arrays
        self._diffusion_args = o.tables() if o is not None else (nb, nb, wp.zeros(1, dtype=s, device=dev))
        wp.synchronize_device(dev)
        self.neighbour_time_s = time.perf_counter() - t0

        # δρ and 1/ρ alternate between two buffers: the drift reads the neighbours'
        # old values while writing new ones. p/ρ^2 is read only by the kick.
        self._drho = [wp.zeros(p.n, dtype=s, device=dev), wp.zeros(p.n, dtype=s, device=dev)]
        self._inv_rho = [wp.zeros(p.n, dtype=s, device=dev), wp.zeros(p.n, dtype=s, device=dev)]
        self._pr = wp.zeros(p.n, dtype=s, device=dev)
        self._u = wp.zeros(p.n, dtype=s, device=dev)
        self._du_dt = wp.zeros(p.n, dtype=s, device=dev)
        self._u_sync = wp.zeros(p.n, dtype=s, device=dev)
        self._clock = wp.zeros(2, dtype=wp.int32, device=dev)  # see equations.drift_clock
        self._good = KeptState(self._drho[0], self._u, self._du_dt, self._clock)  # see guard.py
        self._energy = wp.zeros(1, dtype=wp.float64, device=dev)
        self._n_bad = wp.zeros(1, dtype=wp.int32, device=dev)
        self._cur = 0
        self._kernels = {}
        self._aux = eq.make_aux_kernels(s)
        self._nb = self.structure.arrays
        self.compile_time_s = 0.0
        self._factor = self._half_factor = None
        self._probes = None  # see attach_probes
        self._upload_boundary()
        self._prepare()

    @property
    def neighbours(self):
        """The neighbour list (CSR, float64 ∂W/∂x) of the fast path, searched again on demand.

        The run itself keeps only the band of weights; this rebuilds the list with
        the configured search, for inspection and tests.
        """
        if self.config.update != "once":
            return None
        if self._neighbours is None:
            dev = self.device
            points = points_from_x(self._x64, wp.float64, dev)
            self._neighbours = build_neighbour_list(self._x64, points, self.radius, self.kernel.kind, self.h,
                                                    self._grad_scale, self.config.neighbours, wp.float64, dev)
        return self._neighbours

    def memory_bytes(self) -> int:
        """Bytes of device memory held by the arrays the loop uses (the accuracy options' included)."""
        holders = [vars(self)] + ([vars(self._options)] if self._options is not None else [])
        values = [v for h in holders for v in h.values()]
        arrays = [v for v in values if isinstance(v, wp.array)]
        arrays += [a for v in values if isinstance(v, (list, tuple, dict))
                   for a in (v.values() if isinstance(v, dict) else v) if isinstance(a, wp.array)]
        total = sum(a.capacity for a in {id(a): a for a in arrays}.values())
        if self.band is not None:
            total += self.band.nbytes()
        return total

    # -- set-up -------------------------------------------------------------

    def _check_geometry(self):
        p = self.particles
        if p.n < 2:
            raise ConfigError("dx", f"leaves {p.n} particle(s); need at least 2")
        if not np.all(np.isfinite(p.x)):
            raise ConfigError("x", "particle positions must be finite")
        if np.ndim(p.x) != 1 or not np.all(np.diff(p.x) > 0.0):
            raise ConfigError("x", "particle positions must be a 1D array in strictly ascending order")
        v, z = np.asarray(p.volume), np.asarray(p.zone_of)
        if v.shape != p.x.shape or not np.all(np.isfinite(v) & (v > 0.0)):
            raise ConfigError("volume", f"must be {p.n} finite volumes > 0 (one per particle)")
        if z.shape != p.x.shape or not np.all((z >= bd.GHOST) & (z < len(p.zones))):
            raise ConfigError("zone_of", f"must be {p.n} zone indices in [-1, {len(p.zones)}) (-2: a wall's ghost)")
        if self.owned is not None:
            return  # a slab: its zones and extent were checked on the whole set
        span = float(p.x[-1] - p.x[0])
        if span < self.radius:
            raise ConfigError("dx", f"{self.config.dx:g} m leaves {p.n} particles spanning {span:.4g} m "
                              f"(x = {p.x[0]:.4g} to {p.x[-1]:.4g} m), less than the kernel support "
                              f"{self.radius:.4g} m (= {self.kernel.support:g} h); refine dx or enlarge the domain")
        relaxed = np.full(p.n, -1)
        if self.boundary is not None:
            relaxed[self.boundary.relax] = self.boundary.target
        for i, z in enumerate(p.zones):
            inside = p.x[(p.zone_of == i) | (relaxed == i)]
            if inside.size == 0:
                raise ConfigError("zones", f"source zone {i} [{z.x_min}, {z.x_max}] m holds no particle at "
                                  f"dx = {self.config.dx} m; refine dx or widen the zone")
            width = float(inside.max() - inside.min()) + self.config.dx
            if width < self.radius:
                raise ConfigError("zones", f"source zone {i} is {width:.4g} m wide, less than the kernel support "
                                  f"{self.radius:.4g} m (= {self.kernel.support:g} h); widen it or reduce h")

    def _rate_kernels(self):
        flags = self._options.flags() if self._options is not None else ()
        return eq.make_step_kernels(self.structure, *flags)

    def _prepare(self):
        # Register every overload the loop launches before anything is captured:
        # a new overload changes its module and would force a reload mid-capture.
        kernels = self._rate_kernels() + tuple(self._aux.values())
        if self.boundary is not None:
            kernels += bd.KERNELS
        if self._options is not None:
            kernels += self._options.kernels()
        for k in kernels:
            self._k(k)
        t0 = time.perf_counter()
        wp.force_load(device=self.device, modules=list({k.module.name: k.module for k in kernels}.values()))
        self.load_time_s = time.perf_counter() - t0

    def _k(self, kernel):
        if kernel.key not in self._kernels:
            self._kernels[kernel.key] = _concrete(kernel, self.scalar, self._x_kernels().dtype)
        return self._kernels[kernel.key]

    def attach_probes(self, spec) -> None:
        """Record p and u at ``spec``'s positions (a probes.ProbeSpec) in the next runs; None: no probes."""
        from .probes import ProbeRecorder

        self._probes = None if spec is None else ProbeRecorder(self, spec)

    def probe_samples(self):
        """The probes' samples of the steps run so far (probes.ProbeSamples), or None without probes."""
        if self._probes is None:
            return None
        return self._probes.samples(self.dt, int(self._clock.numpy()[0]))

    def _sample_probes(self, dt, step, chunk=None):
        if self._probes is not None:
            self._probes.after_step(self, dt, step, chunk)

    # -- the two halves of a step ---------------------------------------------

    def _x_kernels(self):
        # the kernels read x only for the driven particles' phase: float64
        return self._x_phase

    def _launch_continuity(self, dt):
        s, m = self.scalar, self.medium
        src, dst = self._cur, 1 - self._cur
        if self._options is not None:
            self._options.before_drift(self._drho[src])
        inputs = [self._nb, *self._diffusion_args, self._drho[src], self._inv_rho[src], self._u, self._x_kernels(), self._zone_of, self._zones,
                         self._clock, wp.float64(dt), s(m.rho0), s(m.c0), s(dt)]
        wp.launch(self._k(self._rate_kernels()[0]), self.particles.n, inputs=inputs,
                  outputs=[self._drho[dst], self._inv_rho[dst], self._pr], device=self.device)
        self._cur = dst

    def _launch_momentum(self, dt, kick):
        inputs = [self._nb, self._pr, self._x_kernels(), self._zone_of, self._zones, self._clock, wp.float64(dt),
                         self.scalar(kick)]
        wp.launch(self._k(self._rate_kernels()[1]), self.particles.n, inputs=inputs,
                  outputs=[self._u, self._du_dt], device=self.device)

    def _step(self, dt):
        self.drift(dt)
        self.kick(dt)

    def drift(self, dt):
        """The first half of a step: δρ^{n+1} (eq. (4)) and the walls', layers' and zones' share of it."""
        self._launch_continuity(dt)
        self._after_drift(dt)

    def kick(self, dt):
        """The second half of a step: u^{n+3/2} (eq. (5)) and the walls', layers' and zones' share of it."""
        self._launch_momentum(dt, dt)
        self._after_kick(dt, dt, self._factor)

    def halo_fields(self, after: str) -> list:
        """The device arrays the next half step reads from neighbours: ``after`` = ``drift``
        (δρ, 1/ρ, p/ρ² of the current buffer) or ``kick`` (u at the half step, du/dt)."""
        if after == "drift":
            return [self._drho[self._cur], self._inv_rho[self._cur], self._pr]
        return [self._u, self._du_dt]

    def step_halves(self, dt, graph: bool) -> tuple:
        """(drift, kick): callables running the two halves of a step, for a caller that works
        between them (the halo exchange of distributed.py). With ``graph``, each half is
        captured once (the drift for either δρ buffer) and replayed; call before :meth:`start`,
        which resets the state the captures leave. Requires :meth:`schedule` first."""
        if not graph:
            return (lambda: self.drift(dt)), (lambda: self.kick(dt))
        graphs = {}
        for name, half in (("drift0", self.drift), ("drift1", self.drift), ("kick", self.kick)):
            with wp.ScopedCapture(device=self.device, force_module_load=True) as cap:
                half(dt)
            graphs[name] = cap.graph

        def drift():
            wp.capture_launch(graphs[f"drift{self._cur}"])
            self._cur = 1 - self._cur

        return drift, (lambda: wp.capture_launch(graphs["kick"]))

    # -- walls, layers, transparent zones (boundaries.py) ---------------------

    def _upload_boundary(self):
        b, s, dev = self.boundary, self.scalar, self.device
        if b is None:
            return
        i32 = lambda a: wp.array(np.asarray(a, dtype=np.int32), dtype=wp.int32, device=dev)  # noqa: E731
        self._ghost, self._partner = i32(b.ghost), i32(b.partner)
        self._drho_sign = wp.array(b.drho_sign, dtype=s, device=dev)
        self._u_sign = wp.array(b.u_sign, dtype=s, device=dev)
        self._relax, self._target = i32(b.relax), i32(b.target)
        # the damping factors are set by run() once dt is known

    def _set_factors(self, dt):
        if self.boundary is not None:
            s, dev, sig = self.scalar, self.device, self.boundary.sigma
            # (e^{-σ τ}, e^{-σ τ/2}) for the steps (τ = dt) and the opening half-kick (τ = dt/2)
            self._factor = [wp.array(np.exp(-f * sig * dt), dtype=s, device=dev) for f in (1.0, 0.5)]
            self._half_factor = [wp.array(np.exp(-f * sig * dt), dtype=s, device=dev) for f in (0.5, 0.25)]

    def _linear(self):
        return int(self._options is not None and self._options.linear)

    def _after_drift(self, dt):
        """Relax the layer and zone particles' δρ^{n+1}, then copy it to the ghosts."""
        b = self.boundary
        if b is None:
            return
        s, m, c = self.scalar, self.medium, self._cur
        out = [self._drho[c], self._inv_rho[c], self._pr]
        if b.relax.size:
            wp.launch(self._k(bd.relax_density), b.relax.size,
                      inputs=[self._relax, *self._factor, self._target, self._x_kernels(), self._zones, self._clock,
                              wp.float64(dt), self._drho[1 - c], s(m.rho0), s(m.c0), self._linear()], outputs=out,
                      device=self.device)
        if b.ghost.size:
            wp.launch(self._k(bd.mirror_density), b.ghost.size,
                      inputs=[self._ghost, self._partner, self._drho_sign, s(m.rho0), s(m.c0), self._linear()],
                      outputs=out, device=self.device)

    def _after_kick(self, dt, kick, factors):
        """Damp the layer and zone particles' kick of length ``kick``, then copy u to the ghosts."""
        b = self.boundary
        if b is None:
            return
        if b.relax.size:
            wp.launch(self._k(bd.relax_velocity), b.relax.size,
                      inputs=[self._relax, *factors, self._target, self._x_kernels(), self._zones, self._clock,
                              wp.float64(dt), wp.float64(kick), self.scalar(kick)], outputs=[self._u, self._du_dt],
                      device=self.device)
        if b.ghost.size:
            wp.launch(self._k(bd.mirror_velocity), b.ghost.size, inputs=[self._ghost, self._partner, self._u_sign],
                      outputs=[self._u, self._du_dt], device=self.device)

    # -- state in and out -----------------------------------------------------

    def _initial_state(self, initial) -> tuple:
        """Validate ``initial`` = (δρ0, u0), each of shape (N,) and finite, or None (rest)."""
        n = self.particles.n
        if initial is None:
            return np.zeros(n), np.zeros(n)
        try:
            drho0, u0 = initial
        except (TypeError, ValueError):
            raise ConfigError("initial", "must be a pair (drho0, u0) of arrays of shape (N,)") from None
        out = []
        for name, a in (("drho0", drho0), ("u0", u0)):
            try:
                a = np.array(a, dtype=np.float64)
            except (TypeError, ValueError):
                a = None
            if a is None or a.shape != (n,):
                raise ConfigError(f"initial {name}", f"must be an array of {n} numbers (one per particle)")
            if not np.all(np.isfinite(a)):
                raise ConfigError(f"initial {name}", "must be finite")
            out.append(a)
        if np.any(self.medium.rho0 + out[0] <= 0.0):
            raise ConfigError("initial drho0", f"must keep rho0 + drho0 > 0 (rho0 = {self.medium.rho0})")
        return out[0], out[1]

    def _start(self, dt, initial=None):
        """t = 0: free particles at rest (or at ``initial``), driven ones on the wave; then u^{1/2}."""
        p, m = self.particles, self.medium
        drho0, u0 = initial if initial is not None else (np.zeros(p.n), np.zeros(p.n))
        drho0 = drho0.copy()
        for i, z in enumerate(p.zones):
            sel = p.zone_of == i
            drho0[sel] = z.pressure(p.x[sel], 0.0, m.c0) / m.c0**2
        if self.boundary is not None:  # transparent zones start on their wave, as driven ones do
            u0 = u0.copy()
            for i, z in enumerate(p.zones):
                sel = self.boundary.relax[self.boundary.target == i]
                drho0[sel] = z.pressure(p.x[sel], 0.0, m.c0) / m.c0**2
                u0[sel] = z.velocity(p.x[sel], 0.0, m.c0, m.rho0)
        self._cur = 0
        self._drho[0].assign(wp.array(drho0, dtype=self.scalar, device=self.device))
        linear = int(self._options is not None and self._options.linear)
        wp.launch(self._aux["derive"], p.n,
                  inputs=[self._drho[0], self.scalar(m.rho0), self.scalar(m.c0), linear],
                  outputs=[self._inv_rho[0], self._pr], device=self.device)
        if self.boundary is not None and self.boundary.ghost.size:
            s = self.scalar
            wp.launch(self._k(bd.mirror_density), self.boundary.ghost.size,
                      inputs=[self._ghost, self._partner, self._drho_sign, s(m.rho0), s(m.c0), linear],
                      outputs=[self._drho[0], self._inv_rho[0], self._pr], device=self.device)
        self._u.assign(wp.array(u0, dtype=self.scalar, device=self.device))
        self._clock.zero_()
        self._launch_momentum(dt, 0.5 * dt)
        self._after_kick(dt, 0.5 * dt, self._half_factor)
        if self._probes is not None:
            self._probes.allocate(self, self.n_steps)
            self._probes.launch(self, dt)  # step 0

    def _synchronise_velocity(self, dt):
        """u^n into ``_u_sync`` from the u^{n+1/2} the loop keeps (see equations.synchronise_velocity)."""
        wp.launch(self._aux["synchronise"], self.particles.n,
                  inputs=[self._u, self._du_dt, self._x_kernels(), self._zone_of, self._zones, self._clock,
                          wp.float64(dt), self.scalar(0.5 * dt)], outputs=[self._u_sync], device=self.device)

    def snapshot(self, dt) -> Snapshot:
        """The current state as a host :class:`Snapshot` (u synchronised to δρ's time)."""
        self._synchronise_velocity(dt)
        step = int(self._clock.numpy()[0])
        drho = self._drho[self._cur].numpy().astype(np.float64)
        return Snapshot(step, step * dt, self.particles.x, drho, self.medium.c0**2 * drho,
                        self._u_sync.numpy().astype(np.float64))

    def start(self, dt, initial=None) -> None:
        """Set the state at t = 0 (``initial`` as for :meth:`run`) and the opening half-kick."""
        self._start(dt, self._initial_state(initial))

    def keep_good(self) -> None:
        """Keep the current state on the device as the last that passed the guard."""
        self._keep_good()

    def good_snapshot(self, dt) -> Snapshot:
        """The state kept by :meth:`keep_good`, made current, as a host :class:`Snapshot`."""
        return self._good_snapshot(dt)

    def _keep_good(self):
        self._good.keep(self._drho[self._cur], self._u, self._du_dt, self._clock)

    def _good_snapshot(self, dt) -> Snapshot:
        """The kept state as a host :class:`Snapshot` (used when a run fails)."""
        self._good.restore(self._drho[self._cur], self._u, self._du_dt, self._clock)
        return self.snapshot(dt)

    def energy(self, dt) -> tuple:
        """(acoustic energy of the free particles in J/m^2, number of non-finite values)."""
        self._energy.zero_()
        self._n_bad.zero_()
        s, m = self.scalar, self.medium
        self._synchronise_velocity(dt)
        arrays = [self._drho[self._cur], self._u_sync, self._volume, self._zone_of]
        if self.owned is not None:  # a slab: its own particles, not the halo
            lo, hi = self.owned
            arrays = [a[lo:hi] for a in arrays]
        chunks = (arrays[0].shape[0] + eq.ENERGY_CHUNK - 1) // eq.ENERGY_CHUNK
        wp.launch(self._aux["energy"], chunks, inputs=arrays + [s(m.rho0), s(m.c0)],
                  outputs=[self._energy, self._n_bad], device=self.device)
        return float(self._energy.numpy()[0]), int(self._n_bad.numpy()[0])

    def source_power_bound(self) -> float:
        """Most power per unit area the source zones can feed in, W/m^2: Σ A^2 / (rho0 c0)."""
        m = self.medium
        return sum(z.amplitude**2 for z in self.particles.zones) / (m.rho0 * m.c0)

    # -- the loop -------------------------------------------------------------

    def time_step(self, t_end: float) -> tuple:
        """(dt, n_steps): the largest dt <= cfl h / c0 that divides t_end into whole steps."""
        dt_max = self.config.cfl * self.h / self.medium.c0
        n_steps = max(1, int(math.ceil(t_end / dt_max - 1e-9)))
        return t_end / n_steps, n_steps

    def schedule(self, t_end: float) -> tuple:
        """(dt, n_steps, interval, chunk_steps) of a run to ``t_end``, set up for stepping (the
        layers' damping factors); what :meth:`run` does first."""
        dt, n_steps, interval, chunk_steps = self._schedule(t_end)
        self.dt, self.n_steps = dt, n_steps
        self._set_factors(dt)
        return dt, n_steps, interval, chunk_steps

    def _schedule(self, t_end: float) -> tuple:
        """(dt, n_steps, interval, chunk_steps): the steps and the check/graph chunking of a run to t_end."""
        dt, n_steps = self.time_step(t_end)
        interval = self.config.check_interval or max(2, n_steps // 50)
        interval += interval % 2  # even: the δρ buffers are back in place after a chunk
        chunk_steps = min(interval, n_steps)
        chunk_steps -= chunk_steps % 2
        return dt, n_steps, interval, chunk_steps

    def checkpoint_state(self) -> dict:
        """The loop's state at the last check, as plain NumPy arrays (see :meth:`run`'s ``resume``).

        δρ, 1/ρ and p/ρ² of the current buffer, u at the half step, du/dt (for the
        velocity synchronisation), the device step clock, which buffer is current,
        and the schedule (step, n_steps, dt, check interval, graph chunk) and the
        guard's reference energy e0 that the rest of the run depends on.
        """
        info = self._run_info
        out = self.state_arrays()
        if self._probes is not None:
            out.update(self._probes.state())
        out.update(cur=np.int64(self._cur), step=np.int64(info["done"]), n_steps=np.int64(info["n_steps"]),
                   dt=np.float64(info["dt"]), interval=np.int64(info["interval"]),
                   chunk_steps=np.int64(info["chunk_steps"]), e0=np.float64(info["e0"]),
                   n_particles=np.int64(self.particles.n))
        return out

    def state_arrays(self) -> dict:
        """The loop's per-particle state (:data:`STATE_ARRAYS`), host copies of the current buffers."""
        cur = self._cur
        arrays = {"drho": self._drho[cur], "inv_rho": self._inv_rho[cur], "pr": self._pr, "u": self._u,
                  "du_dt": self._du_dt, "clock": self._clock}
        out = {k: a.numpy().copy() for k, a in arrays.items()}
        out["cur"] = np.int64(cur)
        return out

    def load_state(self, state: dict) -> None:
        """Put ``state`` (:data:`STATE_ARRAYS`, ``cur``, ``step`` and ``e0`` of a
        :meth:`checkpoint_state`, one value per particle of this set) back on the device."""
        self._load_state(state)

    def _check_resume(self, state, dt, n_steps, interval, chunk_steps) -> dict:
        """``state`` checked against this run: ConfigError naming ``resume`` and what differs."""
        check_resume_state(state, self.particles.n, self.scalar, dt, n_steps, interval, chunk_steps)
        if self._probes is not None:
            self._probes.rows = n_steps // self._probes.spec.every + 1
            self._probes.check_state(state)
        return state

    def _load_state(self, state) -> tuple:
        """Put a :meth:`checkpoint_state` back on the device; return (step, e0)."""
        cur = int(np.asarray(state["cur"]))
        self._cur = cur
        dev = self.device
        targets = {"drho": self._drho[cur], "inv_rho": self._inv_rho[cur], "pr": self._pr, "u": self._u,
                   "du_dt": self._du_dt, "clock": self._clock}
        for key, target in targets.items():
            target.assign(wp.array(np.ascontiguousarray(state[key]), dtype=target.dtype, device=dev))
        if self._probes is not None:
            self._probes.load_state(state, dev)
        return int(np.asarray(state["step"])), float(np.asarray(state["e0"]))

    def _start_line(self, n_steps, dt, done, per_step_s) -> str:
        counts = self.neighbour_counts
        free = self.particles.free
        nb = (f"{float(np.median(counts[free])):g}" if counts is not None and free.any() else
              f"about {2.0 * self.radius / self.config.dx:.0f}")
        where = f", resuming at step {done}" if done else ""
        return (f"  N = {self.particles.n} particles, {nb} neighbours/particle, dt = {dt:.4g} s, {n_steps} steps"
                f"{where}, {self.device} {self.config.precision}; about "
                f"{report.format_seconds(per_step_s * (n_steps - done))} of stepping (from a warm-up)")

    def run(self, t_end: float, on_check: Optional[Callable[[int, int], None]] = None,
            initial: Optional[tuple] = None, *, resume: Optional[dict] = None, checkpoint_every: int = 0,
            on_checkpoint: Optional[Callable[[dict], None]] = None, handle_signals: bool = True,
            checkpoint_seconds: float = 0.0) -> Snapshot:
        """Advance from t = 0 to ``t_end`` (s) and return the final :class:`Snapshot`.

        ``initial`` = (δρ0 in kg/m^3, u0 in m/s), arrays of shape (N,), starts
        the free particles from that state instead of rest (driven particles
        still follow their zone's wave), e.g. a standing wave in a closed tube.

        ``resume``: a :meth:`checkpoint_state` of the same run (same particles,
        configuration, ``t_end`` and ``initial``): stepping continues from it.
        ``checkpoint_every`` > 0 calls ``on_checkpoint(checkpoint_state())`` at
        the first check at least that many steps after the last one (checks fall
        every ``check_interval`` steps); ``checkpoint_seconds`` > 0 also at the
        first check that much wall-clock time after the last. With ``handle_signals`` (in the main
        thread) SIGINT/SIGTERM stop the run at the next check with
        :class:`SimulationInterrupted`, which carries that state (``partial``,
        ``state``); a second signal acts at once.

        Raises :class:`SimulationDiverged` with the last state that passed the
        guard when the run blows up. Sets ``wall_time_s`` (stepping and the
        guard's checks; compilation, graph capture and the graph's first replay
        excluded, in ``compile_time_s``), ``n_steps`` and ``dt``.
        """
        t_end = validation.positive("t_end", t_end)
        if on_check is not None and not callable(on_check):
            raise ConfigError("on_check", f"must be callable or None, got {on_check!r}")
        checkpoint_every = validation.integer("checkpoint_every", checkpoint_every, 0)
        checkpoint_seconds = validation.non_negative("checkpoint_seconds", checkpoint_seconds)
        if on_checkpoint is not None and not callable(on_checkpoint):
            raise ConfigError("on_checkpoint", f"must be callable or None, got {on_checkpoint!r}")
        initial = self._initial_state(initial)
        dt, n_steps, interval, chunk_steps = self.schedule(t_end)
        if resume is not None:
            resume = self._check_resume(resume, dt, n_steps, interval, chunk_steps)
        talk = self.config.progress

        t0 = time.perf_counter()
        with report.slow_note(talk and not self._compile_noted, COMPILE_NOTE) as shown:
            self._start(dt, initial)
            graph = None
            if self.config.graph and chunk_steps >= 2:
                with wp.ScopedCapture(device=self.device, force_module_load=True) as cap:
                    for j in range(chunk_steps):
                        self._step(dt)
                        self._sample_probes(dt, j + 1, chunk_steps)
                graph = cap.graph
                # The first replay of a new graph is slow (on an H100, runs of one replay
                # measured 17.6 µs per step at N = 1e4 against 6.4 µs once the graph
                # had run): replay it once now, untimed, then start over. Its time
                # gives the start line's estimate (an upper bound).
                t_warm = time.perf_counter()
                wp.capture_launch(graph)
                wp.synchronize_device(self.device)
                per_step = (time.perf_counter() - t_warm) / chunk_steps
                self._start(dt, initial)
            else:
                self._step(dt)  # compiles everything the loop uses
                wp.synchronize_device(self.device)
                t_warm = time.perf_counter()
                self._step(dt)
                wp.synchronize_device(self.device)
                per_step = time.perf_counter() - t_warm
                self._start(dt, initial)
            wp.synchronize_device(self.device)
        self.compile_time_s = time.perf_counter() - t0
        self._compile_noted = self._compile_noted or bool(shown)

        power = self.source_power_bound()
        if resume is not None:
            done, e0 = self._load_state(resume)
        else:
            done, (e0, _) = 0, self.energy(dt)
        self._run_info = {"done": done, "n_steps": n_steps, "dt": dt, "interval": interval,
                          "chunk_steps": chunk_steps, "e0": e0}
        self._keep_good()
        last_checkpoint = done
        stop = report.StopRequest()
        signals = report.stop_on_signals(stop) if handle_signals else contextlib.nullcontext(stop)
        bar = None
        try:
            with signals:
                report.say(talk, self._start_line(n_steps, dt, done, per_step))
                bar = report.Progress(talk, n_steps, done, dt)
                t_wall = time.perf_counter()
                last_checkpoint_t = t_wall
                while done < n_steps:
                    todo = min(chunk_steps if graph is not None else interval, n_steps - done)
                    if graph is not None and todo == chunk_steps:
                        wp.capture_launch(graph)
                    else:
                        for j in range(todo):
                            self._step(dt)
                            self._sample_probes(dt, done + j + 1)
                    done += todo
                    self._run_info["done"] = done
                    energy, bad = self.energy(dt)
                    bound = self.config.energy_growth_limit * (e0 + power * done * dt) + 1e-300
                    if bad or not math.isfinite(energy) or energy > bound:
                        self.wall_time_s = time.perf_counter() - t_wall
                        what = (f"{bad} non-finite values of δρ or u" if bad or not math.isfinite(energy) else
                                f"acoustic energy {energy:.4g} J/m^2 exceeds {self.config.energy_growth_limit:g} x "
                                f"the {bound / self.config.energy_growth_limit:.4g} J/m^2 the initial state and "
                                f"the sources could supply")
                        raise SimulationDiverged(done, done * dt, what, partial=self._good_snapshot(dt))
                    if done < n_steps:
                        self._keep_good()
                    if on_check is not None:
                        on_check(done, n_steps)
                    bar.update(done)
                    if done < n_steps and stop.reason is not None:
                        self.wall_time_s = time.perf_counter() - t_wall
                        state = self.checkpoint_state()
                        raise SimulationInterrupted(done, done * dt, stop.reason, partial=self.snapshot(dt),
                                                    state=state)
                    if on_checkpoint is not None and done < n_steps and (
                            (checkpoint_every and done - last_checkpoint >= checkpoint_every)
                            or (checkpoint_seconds and time.perf_counter() - last_checkpoint_t >= checkpoint_seconds)):
                        on_checkpoint(self.checkpoint_state())
                        last_checkpoint, last_checkpoint_t = done, time.perf_counter()
        finally:
            if bar is not None:
                bar.close()
        wp.synchronize_device(self.device)
        self.wall_time_s = time.perf_counter() - t_wall
        return self.snapshot(dt)
