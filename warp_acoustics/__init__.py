"""warp-acoustics: linear acoustics with Smoothed Particle Hydrodynamics on NVIDIA Warp.

Solves the linearised continuity and momentum equations with the SPH particle
approximations of Zhang et al. (eqs. 4-6), leapfrog in time, on fixed particles.
"""

from .errors import ConfigError, SimulationDiverged, WarpAcousticsError
from .kernels import KERNELS, SmoothingKernel, get_kernel
from .particles import Particles, lattice
from .scene import Result, Scene, run_scene
from .solver import DEFAULT_CFL, Medium, Simulation, Snapshot, SolverConfig
from .sources import SourceZone, left_zone, right_zone
from . import accuracy, analytic, cli, convergence, metrics, presets, stability, validation

__version__ = "0.1.0"

__all__ = [
    "ConfigError", "SimulationDiverged", "WarpAcousticsError", "KERNELS", "SmoothingKernel", "get_kernel",
    "Particles", "lattice", "Result", "Scene", "run_scene", "DEFAULT_CFL", "Medium", "Simulation", "Snapshot",
    "SolverConfig", "SourceZone", "left_zone", "right_zone", "analytic", "cli", "metrics", "stability",
    "validation", "accuracy", "convergence", "presets",
]
