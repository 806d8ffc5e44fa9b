"""A closed, lossless tube: no source, free particles only, started from a pulse or a standing wave.

Used by the stability studies (benchmarks/stability_map.py, benchmarks/failure_modes.py)
because nothing enters or leaves it: its acoustic energy is what the initial state
holds, so growth is instability and nothing else.

Ends (``ends``):

* ``"open"`` (default): the last particles simply have fewer neighbours. In eq. (5)
  (sum form, p_i + p_j) a missing neighbour acts as p_j = -p_i, in eq. (4)
  (difference form, u_i - u_j) as u_j = u_i: both say p = 0 beyond the end, an
  ideal open (pressure-release) pipe end that reflects the wave fully, inverted.
* ``"held"``: a zone of amplitude 0 at each end holds p = u = 0 on its particles
  (the solver's driven-zone machinery with the wave switched off).
* ``"rigid"`` / ``"release"``: a rigid (u = 0) or pressure-release (p = 0) wall
  half a spacing beyond each end particle, by mirror particles (solver/boundary_kernels.py).
  The mirrored set is a periodic lattice of twice the tube's length holding an
  even (rigid) or odd (release) field, whose energy the same argument conserves.

Either way the linearised semi-discrete scheme conserves the acoustic energy
E = Σ V_i (ρ0 u_i²/2 + p_i²/(2 ρ0 c0²)) exactly: with G_ij = ∂W_ij/∂x_i = -G_ji,
dE/dt = c0² Σ_ij V_i V_j G_ij (δρ_i u_i - δρ_i u_j - u_i δρ_i - u_i δρ_j) = 0, the
held particles' terms included. Leapfrog then keeps it bounded (it conserves a
nearby quadratic form) below the CFL limit, and it grows without bound above it.

    from scenarios import closed_tube
    run = closed_tube.run(kernel="cubic", h_ratio=2.0, cfl=1.9, n_steps=4000)
    run.diverged, run.energy[-1] / run.e0

From the command line (the shared flags of cli.py; open ends, a standing wave
of ``--mode`` half-wavelengths, compared with the exact
p = A sin(m pi (x - lo) / L) cos(omega t) after ``--periods`` periods):

    python -m scenarios.closed_tube --out results/closed_tube
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from typing import List, Optional

import numpy as np

from warp_acoustics import ConfigError, Medium, Scene, SimulationDiverged, SolverConfig, SourceZone, cli, get_kernel, validation
from warp_acoustics.model.boundaries import Wall
from warp_acoustics.model.geometry import ParticleSet, tube
from warp_acoustics.solver.run_state import Snapshot
from warp_acoustics.solver.simulation import Simulation

ENDS = ("open", "held", "rigid", "release")
INITIAL = ("pulse", "standing")


@dataclass
class TubeParticles:
    """The tube's particles, its held zones and which particles are free.

    Attributes:
        particles: the geometry.ParticleSet (positions (N, 1), m; volumes (N,), m).
        zones: the held zones (sources.SourceZone of amplitude 0), () unless ``ends="held"``.
        free: (N,) bool, True outside every zone (the unknowns of the scheme).
    """

    particles: ParticleSet
    zones: tuple
    free: np.ndarray

    @property
    def x(self) -> np.ndarray:
        """Positions along the tube, m, (N,)."""
        return self.particles.x[:, 0]

    @property
    def volume(self) -> np.ndarray:
        """Particle lengths, m, (N,)."""
        return self.particles.volume


def tube_particles(n: int, dx: float, x0: float = 0.0, ends: str = "open", h_ratio: float = 2.0,
                   kernel: str = "cubic", jitter: float = 0.0, seed: int = 0) -> TubeParticles:
    """``n`` free particles x0, x0 + dx, ...; with ``ends="held"`` plus a held zone at each end.

    A held zone is one kernel support plus one spacing wide, the least the solver accepts.
    ``x0`` is a whole number of spacings (the particles of geometry.tube sit at j dx).
    """
    n = validation.positive_int("n", n)
    dx = validation.positive("dx", dx)
    validation.choice("ends", ends, ENDS)
    lo, hi = x0, x0 + (n - 1) * dx
    zones = ()
    if ends == "held":
        width = (math.floor(get_kernel(kernel).support * h_ratio) + 1) * dx
        half = 0.5 * dx
        zones = (SourceZone(lo - width - half, lo - half, 0.0, 1.0, +1, lo - half),
                 SourceZone(hi + half, hi + width + half, 0.0, 1.0, -1, hi + half))
        lo, hi = lo - width, hi + width
    # the box reaches half a spacing beyond the end particles (the tube's ends, where its walls stand)
    parts = tube(lo - 0.5 * dx, hi + 0.5 * dx, dx, jitter=jitter, seed=seed)
    x = parts.x[:, 0]
    free = np.ones(parts.n, dtype=bool)
    for z in zones:
        free &= ~z.contains(x)
    return TubeParticles(parts, zones, free)


def gaussian_pulse(x, centre: float, width: float, amplitude: float, c0: float) -> tuple:
    """(δρ0, u0): p = A exp(-((x - centre)/width)²) at rest; it splits into two pulses."""
    p = amplitude * np.exp(-(((np.asarray(x) - centre) / width) ** 2))
    return p / c0**2, np.zeros_like(p)


def standing_wave(x, lo: float, hi: float, mode: int, amplitude: float, c0: float, rigid: bool = False) -> tuple:
    """(δρ0, u0): p = A sin(mode π (x - lo)/(hi - lo)) at rest, p = 0 at both ends lo, hi.

    ``rigid``: p = A cos(...) instead, ∂p/∂x = 0 at both ends (the rigid tube's mode).
    """
    phase = mode * math.pi * (np.asarray(x) - lo) / (hi - lo)
    p = amplitude * (np.cos(phase) if rigid else np.sin(phase))
    return p / c0**2, np.zeros_like(p)


def tube_walls(n: int, dx: float, x0: float = 0.0, kind: str = "rigid") -> tuple:
    """Walls of ``kind`` half a spacing beyond the end particles x0 and x0 + (n - 1) dx."""
    return (Wall(kind, x0 - 0.5 * dx, "low"), Wall(kind, x0 + (n - 0.5) * dx, "high"))


@dataclass
class TubeRun:
    """Outcome of :func:`run`.

    Attributes:
        sim: the Simulation (dt, n_steps, timings; ``structure.kind`` what ran).
        final: the last state (the last one that passed the guard if it diverged).
        diverged: the SimulationDiverged raised, or None.
        e0: initial acoustic energy, J/m^2.
        steps, energy: the step index and acoustic energy (J/m^2) at every check.
        period: period of the initial standing wave, s (``initial="standing"``), else None.
        cfl: the CFL actually run, c0 dt / h.
    """

    sim: Simulation
    final: Snapshot
    diverged: Optional[SimulationDiverged]
    e0: float
    steps: List[int] = field(default_factory=list)
    energy: List[float] = field(default_factory=list)
    period: Optional[float] = None
    cfl: float = float("nan")


def run(kernel: str = "cubic", h_ratio: float = 2.0, cfl: float = 1.0, n: int = 200, dx: float = 1.0,
        n_steps: int = 4000, initial: str = "pulse", mode: int = 4, amplitude: float = 1.0,
        ends: str = "open", x0: float = 0.0, jitter: float = 0.0, seed: int = 0, precision: str = "float64",
        allow_unstable: bool = True, check_interval: int = 0, c0: float = 340.0, rho0: float = 1.0,
        record: bool = True, pulse_centre: float = 0.37, **config) -> TubeRun:
    """Run the closed tube for ``n_steps`` steps of exactly dt = cfl h / c0.

    ``initial``: ``"pulse"`` (a Gaussian of width 10 dx at ``pulse_centre`` of the
    tube's length: its content at the unstable wavenumbers is below round-off, so
    an instability must grow from round-off) or ``"standing"`` (standing wave of
    ``mode`` half-wavelengths). The pulse is off the middle on purpose: a
    mirror-symmetric state has mirror-symmetric round-off, which seeds only the
    symmetric modes and hides the most unstable one if it is antisymmetric.
    Divergence is caught and returned in ``diverged``, not raised. Other keyword
    arguments go to :class:`SolverConfig` (``structure``: auto, lattice, csr or band; walls need csr,
    which auto picks with them).
    """
    validation.choice("initial", initial, INITIAL)
    n_steps = validation.positive_int("n_steps", n_steps)
    mode = validation.positive_int("mode", mode)
    amplitude = validation.positive("amplitude", amplitude)
    medium = Medium(c0, rho0)
    cfg = SolverConfig(dx=dx, h_ratio=h_ratio, kernel=kernel, cfl=cfl, precision=precision,
                       allow_unstable=allow_unstable, check_interval=check_interval, **config)
    walls = ends in ("rigid", "release")
    tp = tube_particles(n, dx, x0, "open" if walls else ends, h_ratio, kernel, jitter, seed)
    sim = Simulation(tp.particles, medium.validate(), cfg, zones=tp.zones,
                       walls=tube_walls(n, dx, x0, ends) if walls else ())
    parts = sim.particles  # the real particles (the walls' ghosts are the solver's own)
    x = parts.x[:, 0]
    free = sim.zone_of < 0
    lo, hi = x0 - 0.5 * dx, x0 + (n - 0.5) * dx  # the ends: half a spacing beyond the end particles
    period = None
    if initial == "pulse":
        drho0, u0 = gaussian_pulse(x, lo + pulse_centre * (hi - lo), 10.0 * dx, amplitude, c0)
    else:
        if 2 * n < 4 * mode:
            raise ConfigError("mode", f"{mode} half-wavelengths need more than {n} particles (>= 2 per half)")
        drho0, u0 = standing_wave(x, lo, hi, mode, amplitude, c0, rigid=ends == "rigid")
        period = 2.0 * (hi - lo) / (mode * c0)
    drho0 = np.where(free, drho0, 0.0)
    t_end = n_steps * cfl * sim.h / c0
    out = TubeRun(sim, None, None, float("nan"), period=period)

    def on_check(done, total):
        if record:
            out.steps.append(done)
            out.energy.append(sim.energy(sim.dt)[0])

    try:
        out.final = sim.run(t_end, on_check=on_check, initial=(drho0, u0[:, None]))
    except SimulationDiverged as e:
        out.diverged = e
        out.final = e.partial
    out.cfl = c0 * sim.dt / sim.h
    out.e0 = float(np.sum(parts.volume[free] * (0.5 * rho0 * u0[free] ** 2
                                                + (c0**2 * drho0[free]) ** 2 / (2 * rho0 * c0**2))))
    return out


# -- the command line: the standing wave as a Scene ---------------------------

NAME = "closed_tube"
DEFAULTS = dict(length=10.0, mode=4, amplitude=1.0, periods=10.0, c0=340.0, rho0=1.0)

#: the scene's own spacing (a preset's dx does not replace it): 100 spacings per wavelength of the default mode
METHOD_DEFAULTS = dict(dx=0.05)

def scene(dx: float, length=10.0, mode=4, amplitude=1.0, periods=10.0, c0=340.0, rho0=1.0) -> Scene:
    """Open tube of ``length`` m (particles at j dx, ends half a spacing beyond the end ones) with a standing wave."""
    dx = validation.positive("dx", dx)
    for name, value in (("length", length), ("amplitude", amplitude), ("periods", periods), ("c0", c0),
                        ("rho0", rho0)):
        validation.positive(name, value)
    mode = validation.positive_int("mode", mode)
    n = int(round(length / dx))
    if n < 4 or abs(n * dx - length) > 1e-9 * length:
        raise ConfigError("length", f"must be a whole number (>= 4) of spacings dx = {dx:g} m, got {length:g} m")
    lo, hi = -0.5 * dx, length - 0.5 * dx
    omega = mode * math.pi * c0 / length
    k = omega / c0

    def exact(x, t):
        x = np.asarray(x, dtype=np.float64)
        return (amplitude * np.sin(k * (x - lo)) * math.cos(omega * t),
                -amplitude / (rho0 * c0) * np.cos(k * (x - lo)) * math.sin(omega * t))

    def initial(x):
        p, _ = exact(x, 0.0)
        return p / c0**2, np.zeros_like(p)

    period = 2.0 * math.pi / omega
    return Scene(name=NAME, medium=Medium(c0, rho0), x_min=0.0, x_max=(n - 1) * dx, physical=(0.0, (n - 1) * dx),
                 zones=[], t_end=periods * period, p_ref=amplitude,
                 params=dict(length=length, mode=mode, amplitude=amplitude, periods=periods, c0=c0, rho0=rho0,
                             omega=omega, period=period),
                 initial=initial, exact=exact, wavelength=2.0 * length / mode)


def add_arguments(parser):
    g = parser.add_argument_group("scene")
    g.add_argument("--length", type=float, default=DEFAULTS["length"],
                   help="tube length L, a whole number of spacings, m (default %(default)s)")
    g.add_argument("--mode", type=int, default=DEFAULTS["mode"], help="half-wavelengths in the tube (default %(default)s)")
    g.add_argument("--amplitude", type=float, default=DEFAULTS["amplitude"], help="A, Pa (default %(default)s)")
    g.add_argument("--periods", type=float, default=DEFAULTS["periods"],
                   help="run time in periods of the standing wave (default %(default)s)")
    g.add_argument("--c0", type=float, default=DEFAULTS["c0"], help="sound speed, m/s (default %(default)s)")
    g.add_argument("--rho0", type=float, default=DEFAULTS["rho0"], help="density, kg/m^3 (default %(default)s)")


def build(args, config) -> Scene:
    return scene(config.dx, args.length, args.mode, args.amplitude, args.periods, args.c0, args.rho0)


def main(argv=None, **kw):
    """The command line (``setup_only=True``: the scene and config it would run, see cli.main)."""
    return cli.main(NAME, "A closed lossless tube with a standing wave", add_arguments, build, argv,
                    method_defaults=METHOD_DEFAULTS, **kw)


if __name__ == "__main__":
    sys.exit(main())
