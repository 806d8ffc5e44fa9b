"""Order 4 on jittered 2D sets (benchmarks/high_order_jitter.py): why the option refuses them.

The fitted derivative itself stays high order on a disordered set (it is exact for cubics wherever the
moment matrix is invertible), but eq. (5)'s pair form -(p_i + p_j) w_ij, which the step sums, adds
2 p_i Σ_{j≠i} g_ij = -2 p_i g_ii, zero only on a symmetric support: on a jittered set its error grows as dx
falls, like that of order 2's corrected pair form.
"""

import numpy as np

from warp_acoustics.analysis.jitter_order import errors


def test_the_fitted_derivative_converges_on_a_jittered_set_and_its_pair_form_does_not():
    coarse, fine = errors(1 / 16, 0.1), errors(1 / 32, 0.1)
    order = np.log(coarse["order 4, difference form"] / fine["order 4, difference form"]) / np.log(2.0)
    assert order > 3.0, order
    assert fine["order 4, pair form"] > coarse["order 4, pair form"] > 0.1
    assert fine["order 4, largest |g_ii| dx"] > 0.05  # the self weight the pair form drops is O(1/dx)
    lattice = errors(1 / 32, 0.0)
    assert abs(lattice["order 4, pair form"] - lattice["order 4, difference form"]) < 1e-6 * lattice[
        "order 4, difference form"]  # on the lattice g is odd, g_ii = 0: the two forms agree
