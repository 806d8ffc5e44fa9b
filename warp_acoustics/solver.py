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

:class:`Simulation` is made of three parts, each in its own module: the set-up of
the particles and their neighbour structure (particle_setup.py), the stepper — the
state arrays, the two halves of a step and their graphs (stepper.py) — and state
in and out: snapshots, the guard's kept state, checkpoints (run_state.py). This
module holds the configuration and hands the parts to the run loop that drives
them (run_loop.py, shared with the 2D/3D solver): the schedule, the checks, the
guard, stop requests, checkpoints and progress.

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

import math
from dataclasses import asdict, dataclass
from typing import Callable, Optional

import numpy as np
import warp as wp

from . import accuracy
from . import boundaries as bd
from . import particle_setup
from . import progress as report
from . import validation
from .errors import ConfigError
from .kernels import get_kernel
from .neighbours import SEARCHES
from .particle_setup import PRECISIONS
from .particles import Particles
from .run_loop import COMPILE_NOTE, Parts, RunLoop, check_run_arguments, chunk_schedule
from .run_state import STATE_ARRAYS, RunState, Snapshot, check_resume_state, initial_state, start_fields
from .stepper import Stepper
from .stability import allowed_diffusion, max_stable_cfl
from .probes import ProbeRecorder

__all__ = ["SolverConfig", "Medium", "Snapshot", "Simulation", "resolve_device", "check_geometry",
           "check_resume_state", "PRECISIONS", "STATE_ARRAYS", "UPDATES", "DEFAULT_CFL",
           "STRUCTURES", "RENAMED", "check_structure_1d"]
UPDATES = ("once", "every_step")
DEFAULT_CFL = 1.0
#: SolverConfig.structure: what the solver builds (structures/); ``auto`` lets the solver choose
STRUCTURES = ("auto", "lattice", "band", "csr")
#: old SolverConfig fields (scene files, flags, keywords) -> what replaced them, for a one-line refusal
RENAMED = {"neighbours": "is now two settings: search (hashgrid or allpairs: how neighbours are found) and "
                         "structure (auto, lattice, band or csr: what the solver builds)"}


@dataclass
class SolverConfig:
    """Numerical method and execution options.

    Attributes:
        dx: particle spacing, m.
        h_ratio: smoothing length over spacing, h = h_ratio dx (dimensionless).
        kernel: smoothing kernel name (see kernels.KERNELS).
        cfl: c0 dt / h (dimensionless); dt is then shortened so t_end is hit exactly.
        structure: the neighbour structure (structures/): ``auto`` (the solver's choice:
            the band in 1D; the lattice on an exact lattice in 2D/3D where it applies,
            else CSR), ``lattice`` (fixed offsets, any d; the d-dimensional solver),
            ``band`` (d = 1 rows: the 1D fast path, ``update='once'``) or ``csr``
            (any particle set; the d-dimensional solver).
        search: how neighbours are found where a structure searches (the band and CSR
            once, the 1D ``every_step`` update in every rate call): ``hashgrid``
            (``wp.HashGrid`` cell lists) or ``allpairs``. The lattice searches nothing.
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
    search: str = "hashgrid"
    structure: str = "auto"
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
        validation.choice("search", self.search, SEARCHES)
        validation.choice("structure", self.structure, STRUCTURES)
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
        limit = max_stable_cfl(kernel, self.h_ratio, 1, self.correction, self.diffusion, self.diffusion_form)
        if self.cfl > limit and not self.allow_unstable and self.diffusion > 0.0:
            plain = max_stable_cfl(kernel, self.h_ratio, 1, self.correction, 0.0, self.diffusion_form)
            if self.cfl <= plain:  # the diffusion, not the time step, is what is too large
                lo = allowed_diffusion(kernel, self.h_ratio, self.cfl, 1, self.correction, self.diffusion_form,
                                       self.diffusion)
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


def check_structure_1d(config: SolverConfig) -> None:
    """ConfigError unless ``config.structure`` is one the 1D solver builds: ``auto`` or ``band``
    (``band``: searched once, so ``update='once'``; ``auto`` with ``every_step`` searches in every call)."""
    if config.structure in ("lattice", "csr"):
        raise ConfigError("structure", f"{config.structure} runs on the d-dimensional solver (SimulationND); the "
                          "1D solver builds the band: use auto or band")
    if config.structure == "band" and config.update != "once":
        raise ConfigError("structure", "band stores the neighbours found once: it needs update once (auto with "
                          "update every_step searches in every rate call)")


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


def check_geometry(particles: Particles, config: SolverConfig, boundary=None) -> None:
    """The checks :class:`Simulation` makes of a whole particle set (ConfigError), building nothing.

    ``boundary``: the set's :class:`warp_acoustics.boundaries.Prepared` (its ghosts and
    relaxed particles), if any. For a caller that builds slabs of the set (distributed.py).
    """
    kernel = get_kernel(config.kernel)
    particle_setup.check_geometry(particles, config, kernel, particle_setup.search_radius(kernel, config), boundary)


class Simulation:
    """SPH linear acoustics on a fixed 1D particle set.

    Build with the particles, the medium and a :class:`SolverConfig` (and
    optionally :class:`warp_acoustics.boundaries.Boundaries`: walls, layers,
    transparent zones; ``particles`` then holds the set with the walls' ghosts,
    zone_of = -2); call :meth:`run` to advance to an end time and get a
    :class:`Snapshot` back.

    It is made of three parts a reader can name, each public:

    * ``setup`` (particle_setup.ParticleSetup): the particle set on the device and
      the neighbour structure, with the accuracy options' weights;
    * ``stepper`` (stepper.Stepper): the state arrays, the two halves of a step
      and their graphs;
    * ``run_state`` (run_state.RunState): state in and out — snapshots, the energy
      guard's kept state, checkpoints.

    :meth:`run` drives them through run_loop.RunLoop: the schedule, the chunks of
    steps between checks, the guard, stop requests, checkpoints and progress.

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

    def _build(self, particles, medium, config, boundaries, owned):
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
        check_structure_1d(self.config)
        self.medium = medium.validate()
        self.device = resolve_device(config.device)
        self.setup = particle_setup.ParticleSetup(particles, self.medium, self.config, self.device, boundaries,
                                                  self.owned)
        self.stepper = Stepper(self.setup, self.medium)
        self.run_state = RunState(self.stepper, self.setup.particles, self.medium)
        self.compile_time_s = 0.0
        self.dt = self.n_steps = None
        self._probes = None  # see attach_probes

    # -- what the set-up made, by name ----------------------------------------

    @property
    def particles(self) -> Particles:
        """The particle set, with the walls' ghosts (zone_of = -2) if any."""
        return self.setup.particles

    @property
    def boundary(self):
        """The walls', layers' and zones' boundaries.Prepared, or None."""
        return self.setup.boundary

    @property
    def kernel(self):
        return self.setup.kernel

    @property
    def scalar(self):
        """The run's precision, ``wp.float32`` or ``wp.float64``."""
        return self.setup.scalar

    @property
    def geometry_scalar(self):
        """The precision of the neighbour search and weights (float64 on the fast path)."""
        return self.setup.geometry_scalar

    @property
    def h(self) -> float:
        """Smoothing length, m."""
        return self.setup.h

    @property
    def radius(self) -> float:
        """The neighbour search's support, m."""
        return self.setup.radius

    @property
    def structure(self):
        """The neighbour structure the step loops over (structures.band.Band or structures.search1d.Search)."""
        return self.setup.structure

    @property
    def band(self):
        """The fast path's structures.band.Band, or None when searching."""
        return self.setup.band

    @property
    def options(self):
        """The accuracy options (accuracy.FastPathOptions), or None: the paper's scheme."""
        return self.setup.options

    @property
    def neighbour_counts(self):
        """Neighbours per particle (host int array), or None when searching."""
        return self.setup.neighbour_counts

    @property
    def neighbour_time_s(self) -> float:
        return self.setup.neighbour_time_s

    @property
    def load_time_s(self) -> float:
        """Seconds loading (and, the first time, compiling) the step's kernels took."""
        return self.stepper.load_time_s

    @property
    def neighbours(self):
        """The neighbour list (CSR, float64 ∂W/∂x) of the fast path, searched again on demand (None: searching)."""
        return self.setup.neighbours

    def memory_bytes(self) -> int:
        """Bytes of device memory held by the arrays the loop uses (the accuracy options' included)."""
        return self.setup.nbytes() + self.stepper.nbytes() + self.run_state.nbytes()

    # -- probes -----------------------------------------------------------------

    def attach_probes(self, spec) -> None:
        """Record p and u at ``spec``'s positions (a probes.ProbeSpec) in the next runs; None: no probes."""
        self._probes = None if spec is None else ProbeRecorder(self, spec)
        self.stepper.after_step = None if spec is None else self._sample_probes

    def probe_samples(self):
        """The probes' samples of the steps run so far (probes.ProbeSamples), or None without probes."""
        if self._probes is None:
            return None
        return self._probes.samples(self.dt, int(self.stepper.clock.numpy()[0]))

    def _sample_probes(self, dt, step, chunk=None):
        self._probes.after_step(self, dt, step, chunk)

    # -- the step, for callers that step themselves (distributed.py) ----------------

    def drift(self, dt):
        """The first half of a step: δρ^{n+1} (eq. (4)) and the walls', layers' and zones' share of it."""
        self.stepper.drift(dt)

    def kick(self, dt):
        """The second half of a step: u^{n+3/2} (eq. (5)) and the walls', layers' and zones' share of it."""
        self.stepper.kick(dt)

    def halo_fields(self, after: str) -> list:
        """The device arrays the next half step reads from neighbours: ``after`` = ``drift``
        (δρ, 1/ρ, p/ρ² of the current buffer) or ``kick`` (u at the half step, du/dt)."""
        return self.stepper.halo_fields(after)

    def step_halves(self, dt, graph: bool) -> tuple:
        """(drift, kick): callables running the two halves of a step, for a caller that works
        between them (the halo exchange of distributed.py). With ``graph``, each half is
        captured once (the drift for either δρ buffer) and replayed; call before :meth:`start`,
        which resets the state the captures leave. Requires :meth:`schedule` first."""
        return self.stepper.halves(dt, graph)

    def start(self, dt, initial=None) -> None:
        """Set the state at t = 0 (``initial`` as for :meth:`run`) and the opening half-kick."""
        self._start(dt, initial_state(initial, self.particles.n, self.medium.rho0))

    def _start(self, dt, initial):
        self.stepper.start(dt, *start_fields(self.particles, self.boundary, self.medium, initial))
        if self._probes is not None:
            self._probes.allocate(self, self.n_steps)
            self._probes.launch(self, dt)  # step 0

    # -- state in and out ---------------------------------------------------------

    def snapshot(self, dt) -> Snapshot:
        """The current state as a host :class:`Snapshot` (u synchronised to δρ's time)."""
        return self.run_state.snapshot(dt)

    def keep_good(self) -> None:
        """Keep the current state on the device as the last that passed the guard."""
        self.run_state.keep_good()

    def good_snapshot(self, dt) -> Snapshot:
        """The state kept by :meth:`keep_good`, made current, as a host :class:`Snapshot`."""
        return self.run_state.good_snapshot(dt)

    def energy(self, dt) -> tuple:
        """(acoustic energy of the free particles in J/m^2, number of non-finite values)."""
        return self.stepper.energy(dt, self.owned)

    def source_power_bound(self) -> float:
        """Most power per unit area the source zones can feed in, W/m^2: Σ A^2 / (rho0 c0)."""
        m = self.medium
        return sum(z.amplitude**2 for z in self.particles.zones) / (m.rho0 * m.c0)

    def checkpoint_state(self) -> dict:
        """The loop's state at the last check, as plain NumPy arrays (see :meth:`run`'s ``resume``).

        δρ, 1/ρ and p/ρ² of the current buffer, u at the half step, du/dt (for the
        velocity synchronisation), the device step clock, which buffer is current,
        and the schedule (step, n_steps, dt, check interval, graph chunk) and the
        guard's reference energy e0 that the rest of the run depends on.
        """
        return self.run_state.checkpoint(self._run_info, self._probes)

    def state_arrays(self) -> dict:
        """The loop's per-particle state (:data:`STATE_ARRAYS`), host copies of the current buffers."""
        return self.run_state.arrays()

    def load_state(self, state: dict) -> None:
        """Put ``state`` (:data:`STATE_ARRAYS`, ``cur``, ``step`` and ``e0`` of a
        :meth:`checkpoint_state`, one value per particle of this set) back on the device."""
        self.run_state.load(state, self._probes)

    def _check_resume(self, state, dt, n_steps, interval, chunk_steps) -> dict:
        """``state`` checked against this run: ConfigError naming ``resume`` and what differs."""
        check_resume_state(state, self.particles.n, self.scalar, dt, n_steps, interval, chunk_steps)
        if self._probes is not None:
            self._probes.rows = n_steps // self._probes.spec.every + 1
            self._probes.check_state(state)
        return state

    # -- the loop -------------------------------------------------------------

    def time_step(self, t_end: float) -> tuple:
        """(dt, n_steps): the largest dt <= cfl h / c0 that divides t_end into whole steps."""
        dt_max = self.config.cfl * self.h / self.medium.c0
        n_steps = max(1, int(math.ceil(t_end / dt_max - 1e-9)))
        return t_end / n_steps, n_steps

    def schedule(self, t_end: float) -> tuple:
        """(dt, n_steps, interval, chunk_steps) of a run to ``t_end``, set up for stepping (the
        layers' damping factors); what :meth:`run` does first."""
        dt, n_steps = self.time_step(t_end)
        interval, chunk_steps = chunk_schedule(n_steps, self.config.check_interval)
        self.dt, self.n_steps = dt, n_steps
        self.stepper.set_factors(dt)
        return dt, n_steps, interval, chunk_steps

    def _start_line(self, n_steps, dt, done, per_step_s) -> str:
        counts = self.neighbour_counts
        free = self.particles.free
        nb = (f"{float(np.median(counts[free])):g}" if counts is not None and free.any() else
              f"about {2.0 * self.radius / self.config.dx:.0f}")
        where = f", resuming at step {done}" if done else ""
        return (f"  N = {self.particles.n} particles, {nb} neighbours/particle, dt = {dt:.4g} s, {n_steps} steps"
                f"{where}, {self.device} {self.config.precision}; about "
                f"{report.format_seconds(per_step_s * (n_steps - done))} of stepping (from a warm-up)")

    def run(self, t_end: float, *, on_check: Optional[Callable[[int, int], None]] = None,
            initial: Optional[tuple] = None, resume: Optional[dict] = None, checkpoint_every: int = 0,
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
        t_end, checkpoint_every, checkpoint_seconds = check_run_arguments(
            t_end, on_check, checkpoint_every, checkpoint_seconds, on_checkpoint)
        initial = initial_state(initial, self.particles.n, self.medium.rho0)
        dt, n_steps, interval, chunk_steps = self.schedule(t_end)
        if resume is not None:
            resume = self._check_resume(resume, dt, n_steps, interval, chunk_steps)
        limit = self.config.energy_growth_limit
        power = self.source_power_bound()
        parts = Parts(
            start=lambda: self._start(dt, initial), step=lambda: self.stepper.step(dt),
            steps=lambda first, count: self.stepper.run_steps(dt, first, count),
            capture=lambda count: self.stepper.capture(dt, count), energy=lambda: self.energy(dt),
            supplied=lambda done, e0: e0 + power * done * dt,
            excess=lambda energy, supplied, bound: (
                f"acoustic energy {energy:.4g} J/m^2 exceeds {limit:g} x the {bound / limit:.4g} J/m^2 the "
                f"initial state and the sources could supply"),
            keep_good=self.run_state.keep_good, good_snapshot=lambda: self.run_state.good_snapshot(dt),
            snapshot=lambda: self.snapshot(dt),
            start_line=lambda done, per_step: self._start_line(n_steps, dt, done, per_step),
            resume=None if resume is None else (lambda: self.run_state.load(resume, self._probes)),
            checkpoint=self.checkpoint_state)
        loop = RunLoop(parts, dt=dt, n_steps=n_steps, interval=interval, chunk_steps=chunk_steps,
                       device=self.device, graph=self.config.graph, energy_growth_limit=limit,
                       progress=self.config.progress, compile_note=not self._compile_noted)
        self._run_info = loop.info  # what checkpoint_state records, kept up to date by the loop
        try:
            return loop.run(on_check, checkpoint_every=checkpoint_every, checkpoint_seconds=checkpoint_seconds,
                            on_checkpoint=on_checkpoint, handle_signals=handle_signals)
        finally:
            self.compile_time_s = loop.compile_time_s
            self._compile_noted = self._compile_noted or loop.compile_noted
            if loop.wall_time_s is not None:
                self.wall_time_s = loop.wall_time_s
