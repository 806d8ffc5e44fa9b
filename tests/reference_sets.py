"""The small random particle sets the Warp-vs-NumPy-reference tests run in 2D and 3D.

A centred box of 14 (2D) or 8 (3D) spacings of 0.1 m per axis, periodic where ``periodic``
says, its lattice jittered by ``jitter`` (seed 5) with unequal volumes then (so that a V_i
in place of a V_j shows), a random initial state (δρ, u) and, ``with_source``, a Ricker
point source off the centre.
"""

import numpy as np

from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.model.point_sources import PointSource

DX = 0.1


def random_set(dim: int, periodic: tuple, jitter: float, state_seed: int, with_source: bool) -> tuple:
    """(box, particle set, (δρ0 (N,), u0 (N, dim)), sources): see the module docstring; ``state_seed`` seeds the
    volumes' and the state's random numbers."""
    n_axis = 14 if dim == 2 else 8
    box = Box((-0.5 * n_axis * DX,) * dim, (0.5 * n_axis * DX,) * dim, periodic)
    ps = box_lattice(box, DX, jitter=jitter, seed=5)
    rng = np.random.default_rng(state_seed)
    if jitter > 0.0:  # unequal volumes too, so that a V_i in place of a V_j shows
        ps.volume = ps.volume * rng.uniform(0.8, 1.2, ps.n)
    drho0 = 1e-3 * rng.standard_normal(ps.n)
    u0 = 1e-1 * rng.standard_normal((ps.n, dim))
    sources = [PointSource((0.05,) * dim, 1e-2, "ricker", 300.0, 2e-3)] if with_source else []
    return box, ps, (drho0, u0), sources
