"""Exact disc modes (physics/modes.py) against tabulated Bessel zeros (Abramowitz & Stegun, tables 9.5)."""

import math

import numpy as np

import pytest

from warp_acoustics.errors import ConfigError
from warp_acoustics.physics import modes

# (m, n, zero) to 4 decimals, lowest first
RIGID = [(1, 1, 1.8412), (2, 1, 3.0542), (0, 1, 3.8317), (3, 1, 4.2012), (4, 1, 5.3176), (1, 2, 5.3314),
         (5, 1, 6.4156), (2, 2, 6.7061), (0, 2, 7.0156), (6, 1, 7.5013)]
RELEASE = [(0, 1, 2.4048), (1, 1, 3.8317), (2, 1, 5.1356), (0, 2, 5.5201), (3, 1, 6.3802), (1, 2, 7.0156),
           (4, 1, 7.5883), (2, 2, 8.4172), (0, 3, 8.6537), (5, 1, 8.7715)]


@pytest.mark.parametrize("wall, table", [("rigid", RIGID), ("release", RELEASE)])
def test_ten_lowest_disc_modes_are_the_tabulated_zeros(wall, table):
    got = modes.disc_mode_frequencies(1.0, 10, c0=340.0, wall=wall)
    assert [(r["m"], r["n"]) for r in got] == [(m, n) for m, n, _ in table]
    for r, (m, n, z) in zip(got, table):
        assert abs(r["z"] - z) < 6e-5
        assert r["f_hz"] == pytest.approx(340.0 * z / (2 * math.pi), abs=1e-2)
        assert r["multiplicity"] == (1 if m == 0 else 2)


def test_frequencies_scale_as_c0_over_radius_and_the_constant_mode_is_excluded():
    a = modes.disc_mode_frequencies(2.0, 3, c0=340.0, wall="rigid")
    b = modes.disc_mode_frequencies(1.0, 3, c0=170.0, wall="rigid")
    assert [r["f_hz"] for r in a] == pytest.approx([r["f_hz"] for r in b], rel=1e-14)
    assert min(r["z"] for r in a) > 1.8                      # no f = 0 line


@pytest.mark.parametrize("kw, field", [(dict(wall="soft"), "wall"), (dict(n_modes=0), "n_modes"),
                                       (dict(radius=-1.0), "radius")])
def test_bad_input_names_the_parameter(kw, field):
    args = dict(radius=1.0, n_modes=10, c0=340.0, wall="rigid")
    args.update(kw)
    with pytest.raises(ConfigError) as e:
        modes.disc_mode_frequencies(**args)
    assert e.value.parameter == field


# ---- the L-shaped room's tabulated eigenvalues -------------------------------------------------------------------

def _l_edges(k=200):
    """Points on every edge of the canonical L, with their outward normals."""
    v = np.asarray(modes.L_SHAPE_VERTICES)
    pts, nrm = [], []
    s = np.linspace(0.0, 1.0, k)[1:-1]
    # counter-clockwise: the fluid on the left, the outward normal on the right of each edge
    area2 = np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1])
    ring = v if area2 > 0 else v[::-1]
    for a, b in zip(ring, np.roll(ring, -1, axis=0)):
        e = (b - a) / np.linalg.norm(b - a)
        pts.append(a + s[:, None] * (b - a))
        nrm.append(np.tile([e[1], -e[0]], (s.size, 1)))
    return np.concatenate(pts), np.concatenate(nrm)


def test_the_l_shapes_exact_eigenvalues_follow_from_their_eigenfunctions():
    """2 π^2 (release) and π^2 (rigid, twice): sin πx sin πy and cos πx, cos πy solve -Δu = λ u and the wall's
    condition on every edge of the L; the tabulated values are these (to their digits)."""
    x, n = _l_edges()
    rng = np.random.default_rng(1)
    inner = rng.uniform(-1, 1, (50, 2))
    h = 1e-4

    def lap(f, p):
        return sum((f(p + h * e) - 2 * f(p) + f(p - h * e)) / h**2 for e in np.eye(2))

    def sine(p):
        return np.sin(np.pi * p[:, 0]) * np.sin(np.pi * p[:, 1])

    assert np.abs(sine(x)).max() < 1e-12
    np.testing.assert_allclose(-lap(sine, inner), 2 * np.pi**2 * sine(inner), atol=1e-5)
    assert modes.L_SHAPE_DIRICHLET[2] == pytest.approx(2 * np.pi**2, rel=1e-11)
    for f, grad in ((lambda p: np.cos(np.pi * p[:, 0]), lambda p: np.stack([-np.pi * np.sin(np.pi * p[:, 0]),
                                                                            0 * p[:, 0]], 1)),
                    (lambda p: np.cos(np.pi * p[:, 1]), lambda p: np.stack([0 * p[:, 1],
                                                                            -np.pi * np.sin(np.pi * p[:, 1])], 1))):
        assert np.abs(np.sum(grad(x) * n, axis=1)).max() < 1e-12
        np.testing.assert_allclose(-lap(f, inner), np.pi**2 * f(inner), atol=1e-5)
    assert modes.L_SHAPE_NEUMANN[2] == modes.L_SHAPE_NEUMANN[3] == pytest.approx(np.pi**2, rel=1e-11)


def _l_shape_fd(n, wall, k):
    """The k lowest eigenvalues of the cell-centred five-point Laplacian on the canonical L, n cells per unit
    length (the wall on the cell faces: the ghost cell -u for release, +u for rigid)."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as sla

    h = 1.0 / n
    c = (np.arange(2 * n) + 0.5) * h - 1.0
    xx, yy = np.meshgrid(c, c, indexing="ij")
    inside = ~((xx > 0) & (yy < 0))
    idx = -np.ones(xx.shape, dtype=int)
    idx[inside] = np.arange(inside.sum())
    ghost = -1.0 if wall == "release" else 1.0
    rows, cols, vals = [], [], []
    for i, j in zip(*np.nonzero(inside)):
        diag = 0.0
        for a, b in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if 0 <= a < 2 * n and 0 <= b < 2 * n and inside[a, b]:
                rows.append(idx[i, j])
                cols.append(idx[a, b])
                vals.append(-1.0)
                diag += 1.0
            else:
                diag += 1.0 - ghost
        rows.append(idx[i, j])
        cols.append(idx[i, j])
        vals.append(diag)
    a = sp.csr_matrix((np.array(vals) / h**2, (rows, cols)))
    w = sla.eigsh(a, k=k, sigma=-0.5, which="LM", return_eigenvectors=False)
    return np.sort(w)


@pytest.mark.parametrize("wall", ["release", "rigid"])
def test_the_l_shapes_tabulated_eigenvalues_are_what_finite_differences_converge_to(wall):
    """An independent solver (five-point finite differences, 40 and 80 cells per unit length) converges towards
    each tabulated value: within 3e-3 at 80 cells, and closer at 80 than at 40 (a wrong digit in the table or a
    wrong order would stand out)."""
    table = np.asarray(modes.l_shape_eigenvalues(wall))
    skip = 1 if wall == "rigid" else 0        # the constant mode
    e40 = np.abs(_l_shape_fd(40, wall, 5 + skip)[skip:] / table - 1.0)
    e80 = np.abs(_l_shape_fd(80, wall, 5 + skip)[skip:] / table - 1.0)
    assert e80.max() < 3e-3, e80
    assert np.all(e80 < e40), (e40, e80)


def test_l_shape_lines_scale_with_side_and_merge_the_double_eigenvalue():
    rigid = modes.l_shape_mode_frequencies(2.0, c0=340.0, wall="rigid")
    assert [r["multiplicity"] for r in rigid] == [1, 1, 2, 1] and [r["n"] for r in rigid] == [1, 2, 3, 5]
    assert rigid[2]["f_hz"] == pytest.approx(340.0 * np.pi / (2 * np.pi), rel=1e-10)   # sqrt(π^2) c0 / 2π
    half = modes.l_shape_mode_frequencies(1.0, c0=340.0, wall="release")
    assert half[2]["f_hz"] == pytest.approx(2 * 340.0 * np.sqrt(2) * np.pi / (2 * np.pi), rel=1e-10)
