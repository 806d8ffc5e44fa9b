"""Exceptions raised by warp-acoustics.

Every error a user can cause by passing a bad value is a :class:`ConfigError`
whose message names the parameter and the allowed range, so that a command-line
front end can print it as one line instead of a traceback.
"""

from __future__ import annotations


class WarpAcousticsError(Exception):
    """Base class of all errors raised on purpose by this package."""


class ConfigError(WarpAcousticsError, ValueError):
    """A parameter is outside its allowed range.

    Attributes:
        parameter: name of the offending parameter, as Python spells it (the
            command line shows it with its flag, see cli.py).
        message: what is wrong and the allowed range.
    """

    def __init__(self, parameter: str, message: str):
        self.parameter = parameter
        self.message = message
        super().__init__(f"{parameter}: {message}")


class SimulationDiverged(WarpAcousticsError, RuntimeError):
    """The time integration produced non-finite values or unbounded energy.

    Attributes:
        step: index of the step at which the failure was detected.
        time: simulated time of that step, s.
        reason: what grew or became non-finite.
        partial: the last state that passed the check, as a
            :class:`warp_acoustics.solver.run_state.Snapshot` (or ``None``).
    """

    def __init__(self, step: int, time: float, reason: str, partial=None):
        self.step = step
        self.time = time
        self.reason = reason
        self.partial = partial
        super().__init__(f"simulation diverged at step {step} (t = {time:.6g} s): {reason}")


class SimulationInterrupted(WarpAcousticsError):
    """The run was stopped on request (SIGINT or SIGTERM) at a check.

    Attributes:
        step: index of the step at which it stopped.
        time: simulated time of that step, s.
        reason: what asked it to stop.
        partial: the state at that step, which passed the guard (a
            :class:`warp_acoustics.solver.run_state.Snapshot`, or a Result from run_scene).
        state: the solver state to resume from (:meth:`Simulation.checkpoint_state`).
    """

    def __init__(self, step: int, time: float, reason: str, partial=None, state=None):
        self.step = step
        self.time = time
        self.reason = reason
        self.partial = partial
        self.state = state
        super().__init__(f"interrupted by {reason} at step {step} (t = {time:.6g} s)")
