"""The energy guard's memory: the last state that passed, kept on the device for both solvers.

Every ``check_interval`` steps the solvers (solver/simulation.py, solver/simulation.py) check the
acoustic energy and the finiteness of the state; a state that passes is kept
here, on the device — a host copy at every check would cost a device-to-host
transfer each time — and copied back and out only when a later check fails,
so that :class:`warp_acoustics.errors.SimulationDiverged` carries it.
"""

from __future__ import annotations

import warp as wp


class KeptState(dict):
    """Device copies of δρ (current buffer), u at the half step, du/dt and the step clock.

    A dict of the copies by name (``drho``, ``u``, ``du_dt``, ``clock``), shaped and typed as the
    arrays it was made from, so that memory accounting sees them.
    """

    KEYS = ("drho", "u", "du_dt", "clock")

    def __init__(self, drho: wp.array, u: wp.array, du_dt: wp.array, clock: wp.array):
        super().__init__((k, wp.zeros_like(a)) for k, a in zip(self.KEYS, (drho, u, du_dt, clock)))

    def keep(self, drho: wp.array, u: wp.array, du_dt: wp.array, clock: wp.array) -> None:
        """Copy the current state in."""
        for k, a in zip(self.KEYS, (drho, u, du_dt, clock)):
            wp.copy(self[k], a)

    def restore(self, drho: wp.array, u: wp.array, du_dt: wp.array, clock: wp.array) -> None:
        """Copy the kept state back into the solver's arrays."""
        for k, a in zip(self.KEYS, (drho, u, du_dt, clock)):
            wp.copy(a, self[k])
