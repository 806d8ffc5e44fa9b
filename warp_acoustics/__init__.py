"""warp-acoustics: linear acoustics with Smoothed Particle Hydrodynamics on NVIDIA Warp.

Solves the linearised continuity and momentum equations with the SPH particle
approximations of Zhang et al. (eqs. 4-6), leapfrog in time, on fixed particles, in 1, 2 or 3 dimensions with one solver (solver/simulation.py).
"""

from warp_acoustics.io import progress as _progress  # noqa: F401 (first: its clock starts with the package, before Warp loads)
import logging as _logging

from warp_acoustics._warp_init import init_quietly as _init_quietly

_init_quietly()
# the package says what a run does through this logger (and on stderr when a
# run is asked for progress): silent unless the application configures logging
_logging.getLogger(__name__).addHandler(_logging.NullHandler())

from warp_acoustics.errors import ConfigError, SimulationDiverged, SimulationInterrupted, WarpAcousticsError  # noqa: E402
from warp_acoustics.physics.kernels import KERNELS, SmoothingKernel, get_kernel  # noqa: E402
from warp_acoustics.model.config import DEFAULT_CFL, Medium, SolverConfig  # noqa: E402
from warp_acoustics.model.geometry import Box, ParticleSet, box_lattice, tube  # noqa: E402
from warp_acoustics.scenes.plane_wave import Scene, run_scene  # noqa: E402
from warp_acoustics.scenes.result import Result  # noqa: E402
from warp_acoustics.solver.run_state import Snapshot  # noqa: E402
from warp_acoustics.solver.simulation import Simulation  # noqa: E402
from warp_acoustics.model.sources import SourceZone, left_zone, right_zone  # noqa: E402
from warp_acoustics import cli, validation  # noqa: E402
from warp_acoustics.physics import accuracy  # noqa: E402
from warp_acoustics.physics import analytic  # noqa: E402
from warp_acoustics.analysis import convergence  # noqa: E402
from warp_acoustics.analysis import metrics  # noqa: E402
from warp_acoustics.model import presets  # noqa: E402
from warp_acoustics.physics import stability  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "ConfigError", "SimulationDiverged", "SimulationInterrupted", "WarpAcousticsError", "KERNELS", "SmoothingKernel", "get_kernel",
    "Box", "ParticleSet", "box_lattice", "tube", "Result", "Scene", "run_scene", "DEFAULT_CFL", "Medium", "Simulation", "Snapshot",
    "SolverConfig", "SourceZone", "left_zone", "right_zone", "analytic", "cli", "metrics", "stability",
    "validation", "accuracy", "convergence", "presets",
]
