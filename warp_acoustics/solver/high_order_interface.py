"""The image correction of order 4 across an interface (physics/high_order_interface.py) on the device.

Its pairs (i, k) and weights C_ik (m^(d-1)) are stored as a CSR structure over the real particles'
rows (rows without a cross-interface neighbour are empty), and two summands hand it to that
structure's loop:

    continuity:  dδρ_i/dt += -ρ0_i Σ_k C_ik · (M u_k + u_i),  M u = u - 2 u_0 e_0 (the mirror flips u_0),
    momentum:    du_i/dt  += -(1/ρ0_i) Σ_k C_ik (p_k - p_i)                (linear rates: ρ_i = ρ0_i).

:class:`ImageCorrection` adds them after the step's own drift and kick launches (solver/stepper.py),
before the sources, zones, layers and walls' ghosts follow: the drift's correction updates δρ^{n+1}
and its p = c0^2 δρ, the kick's u and du/dt. Both read only what the step's launch left unchanged
(u^{n+1/2} in the drift, p^{n+1} in the kick), so the sum is that of one launch over the corrected
pair weights.
"""


from typing import Any

import numpy as np
import warp as wp

from warp_acoustics.physics import high_order_interface as image
from warp_acoustics.physics.equations import inner
from warp_acoustics.structures import csr


@wp.func
def pair_continuity_image(i: int, k: int, w: Any, u: wp.array(dtype=Any), unused: wp.array(dtype=Any)):
    """C_ik · (M u_k + u_i), M the mirror about the plane normal to axis 0: C·(u_k + u_i) - 2 C_0 u_k,0."""
    uk = u[k]
    return inner(w, uk + u[i]) - (w[0] + w[0]) * uk[0]


@wp.func
def pair_momentum_image(i: int, k: int, w: Any, p: wp.array(dtype=Any), unused: wp.array(dtype=Any)):
    """C_ik (p_k - p_i)."""
    return (p[k] - p[i]) * w


#: add the image correction (True); False leaves it out, the riemann form with the fitted weights alone, for the
#: measurements that show what it does (benchmarks/high_order_interface.py)
ENABLED = True

_KERNELS = {}


def _kernels(structure):
    key = structure.key
    if key in _KERNELS:
        return _KERNELS[key]
    Arrays = structure.arrays_type
    s = structure.scalar
    vec = wp.types.vector(structure.dim, s)
    L4 = structure.loop(pair_continuity_image)
    L5 = structure.loop(pair_momentum_image)

    @wp.kernel(module="unique")
    def drift_image(nb: Arrays, u: wp.array(dtype=vec), rho0: wp.array(dtype=s), c0: wp.array(dtype=s), dt: s,
                    drho: wp.array(dtype=s), pr: wp.array(dtype=s)):
        """δρ_i += -dt ρ0_i Σ_k C_ik·(M u_k + u_i); p_i = c0_i^2 δρ_i (the linear rates' 1/ρ stays 1/ρ0)."""
        i = wp.tid()
        if nb.offsets[i] == nb.offsets[i + 1]:
            return
        d = drho[i] - dt * rho0[i] * L4(i, nb, u, u, s(0.0))
        drho[i] = d
        pr[i] = c0[i] * c0[i] * d

    @wp.kernel(module="unique")
    def kick_image(nb: Arrays, pr: wp.array(dtype=s), inv_rho: wp.array(dtype=s), kick_dt: s,
                   u: wp.array(dtype=vec), du_dt: wp.array(dtype=vec)):
        """a_i = -(1/ρ0_i) Σ_k C_ik (p_k - p_i); u_i += kick_dt a_i, du_dt_i += a_i."""
        i = wp.tid()
        if nb.offsets[i] == nb.offsets[i + 1]:
            return
        a = -inv_rho[i] * L5(i, nb, pr, pr, vec())
        u[i] = u[i] + kick_dt * a
        du_dt[i] = du_dt[i] + a

    _KERNELS[key] = (drift_image, kick_image)
    return _KERNELS[key]


class ImageCorrection:
    """The image correction's pairs on the device and its two launches (module docstring).

    Args:
        n_real: N, the rows.  dim, scalar, device: the run's.
        rows, cols (P,), weights (P, d): :func:`physics.high_order_interface.image_pairs`'s, sorted by row.
    """

    def __init__(self, n_real: int, dim: int, scalar, device, rows, cols, weights):
        self.n_real, self.dim, self.scalar, self.device = int(n_real), dim, scalar, device
        counts = np.bincount(np.asarray(rows, dtype=np.int64), minlength=self.n_real).astype(np.int64)
        arrays = csr.arrays_type(dim, scalar)()
        arrays.offsets = wp.array(np.concatenate([[0], np.cumsum(counts)]).astype(np.int32), dtype=wp.int32,
                                  device=device)
        arrays.nbr = wp.array(np.asarray(cols, dtype=np.int32), dtype=wp.int32, device=device)
        arrays.w = wp.zeros(max(len(cols), 0), dtype=wp.types.vector(dim, scalar), device=device)
        self.structure = csr.CSR(arrays, counts, "image", dim, scalar)
        self.structure.key = ("image", dim, scalar)
        self.set_weights(weights)
        self.drift_kernel, self.kick_kernel = _kernels(self.structure)
        self.pairs = int(len(cols))

    def set_weights(self, weights: np.ndarray) -> None:
        """New C_ik (P, d) for the same pairs (the fit refolded for another dt)."""
        self.structure.set_weights(np.asarray(weights, dtype=np.float64).reshape(-1, self.dim))

    def kernel_list(self) -> list:
        return [self.drift_kernel, self.kick_kernel]

    def device_arrays(self) -> list:
        a = self.structure.arrays
        return [a.offsets, a.nbr, a.w]

    def after_drift(self, st, dst: int, dt: float) -> None:
        """The continuity's correction of δρ^{n+1} (buffer ``dst``) and its p."""
        wp.launch(self.drift_kernel, self.n_real, inputs=[self.structure.arrays, st.u, st.rho0, st.c0,
                                                          st.scalar(dt)],
                  outputs=[st.drho[dst], st.pr], device=self.device)

    def after_kick(self, st, kick: float) -> None:
        """The momentum's correction of u (by ``kick`` s) and of du/dt."""
        wp.launch(self.kick_kernel, self.n_real, inputs=[self.structure.arrays, st.pr, st.current_inv_rho,
                                                         st.scalar(kick)],
                  outputs=[st.u, st.du_dt], device=self.device)


def build(structure, particles, x_all, z_all) -> tuple:
    """(rows, cols, C) of the image correction from ``structure``'s folded weights: per pair on the band and the
    CSR, per offset on the lattice (the fit's g = the stored weight, ρ_w = 1 with several media). ``x_all``,
    ``z_all``: every point's position (m) and impedance (particles, then ghosts)."""
    p = particles
    if structure.kind == "lattice":
        rows, cols, g = _lattice_pairs(structure, p)
    else:
        offsets, nbr, w = structure.host_lists()
        rows = np.repeat(np.arange(offsets.shape[0] - 1), np.diff(offsets))
        real = rows < p.n
        rows, cols, g = rows[real], nbr[real].astype(np.int64), w[real]
    cross = z_all[rows] != z_all[cols]
    return image.image_pairs(x_all, p.dx, p.box.period(), z_all, p.n, rows[cross], cols[cross], g[cross])


def _lattice_pairs(structure, p) -> tuple:
    """(rows, cols, g) of every particle and offset of the lattice structure whose neighbour exists (the loop's
    wrap on periodic axes; none beyond an open face). The particles are in the lattice's order, axis 0 fastest."""
    d = p.dim
    shape = np.array(p.shape[:d], dtype=np.int64)
    k = image.lattice_index(p.x, p.dx, p.box.period(), p.x.min(axis=0))
    o = np.asarray(structure.offsets, dtype=np.int64)[:, :d]
    kk = k[:, None, :] + o[None, :, :]  # (N, K, d)
    ok = np.ones(kk.shape[:2], dtype=bool)
    for a in range(d):
        if p.box.periodic[a]:
            kk[:, :, a] = np.mod(kk[:, :, a], shape[a])
        else:
            ok &= (kk[:, :, a] >= 0) & (kk[:, :, a] < shape[a])
    strides = np.cumprod(np.concatenate([[1], shape[:-1]]))
    cols = (kk * strides).sum(axis=2)
    rows = np.broadcast_to(np.arange(p.n)[:, None], ok.shape)
    g = np.broadcast_to(np.asarray(structure.weights, dtype=np.float64)[None, :, :], ok.shape + (d,))
    return rows[ok], cols[ok], g[ok]
