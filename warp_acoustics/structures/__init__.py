"""Neighbour structures of the solvers, each owning its one pair loop.

Particles do not move in linear acoustics, so the neighbours of a particle and
the pair weights w_ij = m_j ∇_i W_ij are found once. A structure stores them in
the form its loop reads fastest, and provides

* ``loop(summand)``: a ``wp.func`` ``(i, nb, a, b, zero) -> Σ_j summand(i, j, w_ij, a, b)``
  over the neighbours j of particle i, starting from ``zero`` (a scalar or a
  vector: the summand's type). The equations (equations_nd.py) hand their
  per-pair summands to it, as PySPH hands an equation's ``loop(d_idx, s_idx,
  DWIJ, ...)`` to its framework: each equation is written once for every
  structure and dimension, and each structure's loop is written once;
* ``arrays``: the ``wp.struct`` value the loop reads (pass it to the kernels);
* ``counts``: neighbours per particle (host int array, for metrics);
* ``nbytes()``: device memory held;
* ``key``: what the compiled kernels depend on (for caching).

``SolverConfig.structure`` names the one a run builds (``auto``: the solver's choice) and
``SolverConfig.search`` how the band and the CSR are filled; metrics.json records both as run.

Structures of the d-dimensional solver (equations_nd.py):

=============  ==============================================================
``lattice``    an exact square/cubic lattice: neighbours at fixed index offsets,
               one weight per offset shared by every particle, no index array
               (structures/lattice.py)
``csr``        any particle set: compressed rows of neighbour indices and
               stored weights, searched once through ``wp.HashGrid``
               (or all pairs) in float64 geometry (structures/csr.py)
``band``       d = 1, particles sorted by x: the 1D solver's band (below) with
               vec1 weights, open or periodic (structures/band_nd.py)
``search``     ``update="every_step"``, any set in any d: neighbours found through
               ``wp.HashGrid`` (or all pairs) and weights evaluated from the device
               positions in every call, in the run's precision; ``refresh()``
               rebuilds the grid after the positions move (structures/search_nd.py)
=============  ==============================================================

and of the 1D solver (equations.make_step_kernels), with the same ``loop``:

=============  ==============================================================
``band``       particles sorted by x: the neighbours of i at contiguous
               indices around i, weights stored, no index array, compile-time
               width (structures/band.py; the fast path)
``search``     ``hashgrid`` or ``allpairs``: neighbours and weights found in
               every call, one candidate loop per search that the set-up
               kernels of neighbours.py also use (structures/search1d.py)
=============  ==============================================================
"""

from .csr import CSR, build_csr
from .lattice import LatticeStructure, build_lattice

__all__ = ["CSR", "build_csr", "LatticeStructure", "build_lattice"]
