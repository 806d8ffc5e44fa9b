"""Neighbour structures of the solvers, each owning its one pair loop.

Particles do not move in linear acoustics, so the neighbours of a particle and
the pair weights w_ij = m_j ∇_i W_ij are found once. A structure stores them in
the form its loop reads fastest, and provides

* ``loop(summand)``: a ``wp.func`` ``(i, nb, a, b, zero) -> Σ_j summand(i, j, w_ij, a, b)``
  over the neighbours j of particle i, starting from ``zero`` (a scalar or a
  vector: the summand's type). The equations (solver/step_kernels.py) hand their
  per-pair summands to it, as PySPH hands an equation's ``loop(d_idx, s_idx,
  DWIJ, ...)`` to its framework: each equation is written once for every
  structure and dimension, and each structure's loop is written once;
* ``arrays``: the ``wp.struct`` value the loop reads (pass it to the kernels);
* ``counts``: neighbours per particle (host int array, for metrics);
* ``nbytes()``: device memory held;
* ``key``: what the compiled kernels depend on (for caching).

``SolverConfig.structure`` names the one a run builds (``auto``: the solver's choice) and
``SolverConfig.search`` how the band and the CSR are filled; metrics.json records both as run.

Structures of the solver (solver/step_kernels.py), any of them in 1D:

=============  ==============================================================
``lattice``    an exact square/cubic lattice: neighbours at fixed index offsets,
               one weight per offset shared by every particle, no index array
               (structures/lattice.py)
``csr``        any particle set: compressed rows of neighbour indices and
               stored weights, searched once through ``wp.HashGrid``
               (or all pairs) in float64 geometry (structures/csr.py)
``band``       d = 1, particles sorted by x (walls' ghosts in the band's
               order): the neighbours of i at contiguous indices around i,
               weights stored, no index array, compile-time width; the 1D
               fast path (structures/band.py, built by band_setup.build_band_rows
               over the set-up searches of structures/band_search.py)
``search``     any d: neighbours and weights found in every call
               (``update="every_step"``, what moving particles need), through
               ``wp.HashGrid`` or all pairs (structures/search.py)
=============  ==============================================================
"""

from warp_acoustics.structures.csr import CSR, build_csr
from warp_acoustics.structures.lattice import LatticeStructure, build_lattice

__all__ = ["CSR", "build_csr", "LatticeStructure", "build_lattice"]
