"""The probes' record on the device: one launch after each kick writes row n / k of p and u.

:class:`ProbeRecorder` owns the probes' device side (solver/boundary_kernels.py's kernels):
``sph`` probes gather the Shepard-normalised SPH interpolation over their table of particles
(index (P, K) int32, weight (P, K) scalar), nearest probes read their particle's values (with
several media through the same gather, one slot of weight 1, so that each particle's own c0
gives p). The record, ``p`` (R, P) Pa and ``u`` (R, P) vec(d) m/s (u synchronised to the whole
step), is sized per run (:meth:`ProbeRecorder.size`, R = n_steps // k + 1 rows, k =
``interval``); row r is step r k, written from the device's step clock inside a captured graph.
"""

from __future__ import annotations

from typing import Optional

import numpy as np
import warp as wp

from warp_acoustics.solver import boundary_kernels as bnd
from warp_acoustics.solver.state_arrays import StateArrays


class ProbeRecorder:
    """The probes' tables and record for the run's ``state``.

    Args:
        state: the run's StateArrays.
        interval: k, the steps between two rows.
        c0: the one medium's sound speed, m/s (several media: the state's per-particle c0 is read).
        index: nearest probes: the particle each records, (P,) int; None for SPH probes.
        table: SPH probes: (index (P, K) int, weight (P, K) float64); None for nearest ones.
    """

    def __init__(self, state: StateArrays, interval: int, c0: float, index: Optional[np.ndarray] = None,
                 table: Optional[tuple] = None):
        s, dev = state.scalar, state.device
        self.state, self.interval = state, int(interval)
        self.c0 = state.c0 if state.multi else s(c0)
        if table is None and state.multi:  # nearest with several media: one slot of weight 1
            table = (index[:, None], np.ones((index.size, 1)))
        self.count = int(index.size if table is None else table[0].shape[0])
        self.index = self.slots = self.weights = None
        if table is not None:
            self.slots = wp.array(np.ascontiguousarray(table[0], dtype=np.int32), dtype=wp.int32, device=dev)
            self.weights = wp.array(np.ascontiguousarray(table[1], dtype=np.float64), dtype=s, device=dev)
            self.kernel = bnd.make_probe_kernel(state.dim, s, state.multi)
        else:
            self.index = wp.array(index, dtype=wp.int32, device=dev)
            self.kernel = bnd.make_kernels(state.dim, s)["record_probes"]
        self.p = self.u = None  # size()

    def size(self, n_steps: int) -> None:
        """A zeroed record of n_steps // interval + 1 rows (what a run of ``n_steps`` writes)."""
        rows, st = n_steps // self.interval + 1, self.state
        self.p = wp.zeros((rows, self.count), dtype=st.scalar, device=st.device)
        self.u = wp.zeros((rows, self.count), dtype=st.vec, device=st.device)

    def record(self, dt: float) -> None:
        """After a kick: row clock[0] / interval where the step is a multiple of the interval."""
        st = self.state
        where = [self.slots, self.weights] if self.slots is not None else [self.index]
        wp.launch(self.kernel, self.count,
                  inputs=[*where, st.clock, self.interval, self.c0, st.scalar(0.5 * dt), st.current_drho, st.u,
                          st.du_dt], outputs=[self.p, self.u], device=st.device)

    def rows(self, rows: int, dim: int) -> tuple:
        """(p (rows, P) float64 Pa, u (rows, P, d) float64 m/s): the first ``rows`` rows of the record."""
        return (self.p.numpy()[:rows].astype(np.float64),
                self.u.numpy()[:rows].astype(np.float64).reshape(rows, -1, dim))

    def named(self) -> dict:
        """What a checkpoint holds of this part: the record so far."""
        return {"probe_p": self.p, "probe_u": self.u}

    def device_arrays(self) -> list:
        """The device arrays held here (the record once sized)."""
        return [a for a in (self.index, self.slots, self.weights, self.p, self.u) if a is not None]
