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
        parameter: name of the offending parameter, as the user spells it.
    """

    def __init__(self, parameter: str, message: str):
        self.parameter = parameter
        super().__init__(f"{parameter}: {message}")


class SimulationDiverged(WarpAcousticsError, RuntimeError):
    """The time integration produced non-finite values or unbounded energy.

    Attributes:
        step: index of the step at which the failure was detected.
        time: simulated time of that step, s.
        reason: what grew or became non-finite.
        partial: the last state that passed the check, as a
            :class:`warp_acoustics.solver.Snapshot` (or ``None``).
    """

    def __init__(self, step: int, time: float, reason: str, partial=None):
        self.step = step
        self.time = time
        self.reason = reason
        self.partial = partial
        super().__init__(f"simulation diverged at step {step} (t = {time:.6g} s): {reason}")
