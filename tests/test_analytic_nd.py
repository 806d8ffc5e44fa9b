"""Exact solutions in 2D and 3D against independent physics: images, d'Alembert, radial
solutions, Hankel functions, the wave equation by finite differences, energy and fluxes."""

import itertools

import numpy as np
import pytest

from warp_acoustics.physics import analytic as an
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.point_sources import PointSource

RHO0, C0 = 1.2, 340.0


# ---- periodic Gaussian -------------------------------------------------------------------------

def lattice_points(shape, lo, dx):
    """Lattice points (N, d), axis 0 fastest, built independently of the function under test."""
    axes = [lo[a] + dx * np.arange(n) for a, n in enumerate(shape)]
    grid = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.reshape(-1, order="F") for g in grid], axis=-1)


def image_sum(x, center, length, f, reach):
    """Σ over periodic images n of f(x - center - n L) for |n_a| <= reach."""
    d = x.shape[1]
    out = np.zeros(x.shape[0])
    for n in itertools.product(range(-reach, reach + 1), repeat=d):
        out += f(x - center - np.array(n) * length)
    return out


@pytest.mark.parametrize("shape, lo", [((40,), (-1.0,)), ((24, 30), (0.3, -2.0)), ((16, 12, 20), (-0.5, 0.0, 1.0))])
def test_initial_state_is_the_sampled_periodised_gaussian(shape, lo):
    dx, sigma, amp = 0.1, 0.32, 1.7
    center = np.array(lo) + 0.37 * np.array(shape) * dx
    p, u = an.periodic_gaussian(shape, lo, dx, center, sigma, amp, C0, RHO0, 0.0)
    x = lattice_points(shape, lo, dx)
    want = image_sum(x, center, np.array(shape) * dx,
                     lambda r: amp * np.exp(-np.sum(r**2, axis=1) / (2 * sigma**2)), 3)
    assert p.shape == (x.shape[0],) and u.shape == x.shape
    assert np.max(np.abs(p - want)) < 1e-13 * amp
    assert np.max(np.abs(u)) == 0.0


def test_1d_is_dalembert():
    """p = [P0(x - ct) + P0(x + ct)] / 2, u = [P0(x - ct) - P0(x + ct)] / (2 rho0 c0), P0 periodised."""
    shape, lo, dx, sigma, amp = (120,), (-3.0,), 0.05, 0.2, 2.0
    center = np.array([-1.1])
    length = np.array([shape[0] * dx])
    x = lattice_points(shape, lo, dx)
    p0 = lambda s: image_sum(s, center, length, lambda r: amp * np.exp(-r[:, 0]**2 / (2 * sigma**2)), 4)
    for t in (0.0013, 0.0071, 0.02):     # the last one has wrapped around the box more than once
        p, u = an.periodic_gaussian(shape, lo, dx, center, sigma, amp, C0, RHO0, t)
        right, left = p0(x - C0 * t), p0(x + C0 * t)
        assert np.max(np.abs(p - 0.5 * (right + left))) < 1e-13 * amp
        assert np.max(np.abs(u[:, 0] - (right - left) / (2 * RHO0 * C0))) < 1e-13 * amp / (RHO0 * C0)


def test_3d_is_the_radial_solution_summed_over_images():
    """Free space, p0 = g(r), u0 = 0: p = [(r - ct) g(r - ct) + (r + ct) g(r + ct)] / (2 r)."""
    shape, lo, dx, sigma, amp = (24, 24, 24), (0.0, 0.0, 0.0), 1.0 / 6.0, 0.45, 1.0
    center = np.array([1.93, 2.11, 1.77])   # off the lattice points: r > 0 everywhere
    length = np.array(shape) * dx
    t = 0.004                                  # c0 t = 1.36 m in a 4 m box: images overlap
    x = lattice_points(shape, lo, dx)
    g = lambda s: amp * np.exp(-s**2 / (2 * sigma**2))

    def radial(rv):
        r = np.linalg.norm(rv, axis=1)
        return ((r - C0 * t) * g(r - C0 * t) + (r + C0 * t) * g(r + C0 * t)) / (2 * r)

    want = image_sum(x, center, length, radial, 2)
    p, _ = an.periodic_gaussian(shape, lo, dx, center, sigma, amp, C0, RHO0, t)
    assert np.max(np.abs(want)) > 0.1 * amp
    assert np.max(np.abs(p - want)) < 1e-12 * amp


@pytest.mark.parametrize("shape", [(48, 40), (20, 16, 24)])
def test_energy_is_conserved(shape):
    dx, sigma, amp = 0.1, 0.3, 1.0
    d = len(shape)
    center = 0.5 * np.array(shape) * dx

    def energy(t):
        p, u = an.periodic_gaussian(shape, (0.0,) * d, dx, center, sigma, amp, C0, RHO0, t)
        return dx**d * np.sum(p**2 / (2 * RHO0 * C0**2) + 0.5 * RHO0 * np.sum(u**2, axis=1)), p

    e0, p0 = energy(0.0)
    for t in (0.0011, 0.0047):
        e, p = energy(t)
        assert np.max(np.abs(p - p0)) > 0.3 * amp       # the field has changed a lot
        assert abs(e - e0) < 1e-12 * e0


def test_velocity_obeys_momentum_and_pressure_obeys_continuity():
    """rho0 u_t = -grad p and p_t = -rho0 c0^2 div u: time derivatives by a 4th-order difference,
    space derivatives spectrally (exact for these band-limited lattice fields)."""
    shape, dx, sigma, amp = (32, 40), 0.1, 0.35, 1.0
    center, t, e = (1.3, 2.2), 0.0031, 1e-6
    fields = {s: an.periodic_gaussian(shape, (0.0, 0.0), dx, center, sigma, amp, C0, RHO0, t + s * e)
              for s in (-2, -1, 0, 1, 2)}
    ddt = lambda k: (fields[-2][k] - 8 * fields[-1][k] + 8 * fields[1][k] - fields[2][k]) / (12 * e)
    p, u = fields[0]
    grid = lambda f: f.reshape(shape, order="F")
    k = np.meshgrid(*[2 * np.pi * np.fft.fftfreq(n, dx) for n in shape], indexing="ij")
    deriv = lambda f, a: np.real(np.fft.ifftn(1j * k[a] * np.fft.fftn(grid(f)))).reshape(-1, order="F")
    grad_p = np.stack([deriv(p, a) for a in range(2)], axis=-1)
    div_u = deriv(u[:, 0], 0) + deriv(u[:, 1], 1)
    scale_u = np.max(np.abs(grad_p))
    assert np.max(np.abs(RHO0 * ddt(1) + grad_p)) < 1e-7 * scale_u
    assert np.max(np.abs(ddt(0) + RHO0 * C0**2 * div_u)) < 1e-7 * np.max(np.abs(ddt(0)))


def test_min_sigma_is_where_the_lattice_spectrum_reaches_round_off():
    dx = 0.05
    s = an.min_sigma(dx)
    assert 2.4 * dx < s < 2.5 * dx
    n = 200
    x = (np.arange(n) - n / 2) * dx
    for sigma, below in ((s, True), (0.8 * s, False)):
        spec = np.abs(np.fft.fft(np.exp(-x**2 / (2 * sigma**2))))
        # the Nyquist bin holds the coefficients of +k_nyq and -k_nyq: each is half of it
        tail = 0.5 * spec[n // 2] / spec[0]
        assert bool(tail <= 1.05e-13) is below, (sigma / dx, tail)


@pytest.mark.parametrize("kwargs, field", [
    (dict(shape=(10, 10, 10, 10)), "shape"), (dict(shape=(10, 0)), "shape"), (dict(shape=5), "shape"),
    (dict(lo=(0.0,)), "lo"), (dict(center=(0.0, float("nan"))), "center"), (dict(dx=0.0), "dx"),
    (dict(sigma=-1.0), "sigma"), (dict(sigma=0.01), "sigma"), (dict(c0=float("inf")), "c0"),
    (dict(rho0=0.0), "rho0"), (dict(t=float("nan")), "t"), (dict(amplitude=float("nan")), "amplitude"),
])
def test_periodic_gaussian_bad_input(kwargs, field):
    args = dict(shape=(10, 10), lo=(0.0, 0.0), dx=0.1, center=(0.5, 0.5), sigma=0.3, amplitude=1.0,
                c0=C0, rho0=RHO0, t=0.0)
    args.update(kwargs)
    with pytest.raises(ConfigError) as info:
        an.periodic_gaussian(**args)
    assert info.value.parameter == field


# ---- monopoles -----------------------------------------------------------------------------------

def bessel_j0_y0(x):
    """J0 and Y0 by their power series (Abramowitz & Stegun 9.1.10, 9.1.13); fine for x <= 12."""
    x = np.asarray(x, dtype=np.float64)
    z = (x / 2) ** 2
    term, j0, s, harmonic = np.ones_like(x), np.ones_like(x), np.zeros_like(x), 0.0
    for k in range(1, 90):
        term = term * (-z) / (k * k)
        harmonic += 1.0 / k
        j0 = j0 + term
        s = s - term * harmonic
    y0 = 2 / np.pi * (np.log(x / 2) + 0.5772156649015329) * j0 + 2 / np.pi * s
    return j0, y0


def test_bessel_series_against_tables():
    j0, y0 = bessel_j0_y0(np.array([1.0, 5.0, 10.0]))
    np.testing.assert_allclose(j0, [0.7651976865579666, -0.1775967713143383, -0.2459357644513483], rtol=1e-11)
    np.testing.assert_allclose(y0, [0.0882569642156769, -0.3085176252490338, 0.0556711672835994], rtol=1e-10)


def hankel_steady_state(r, t, src):
    """2D harmonic monopole in steady state: p = Im[(rho0 omega Q0 / 4) H0^(2)(k r) e^{i(omega t + phase)}]."""
    omega = 2 * np.pi * src.frequency
    try:
        from scipy.special import hankel2
        h2 = hankel2(0, omega / C0 * r)
    except ImportError:
        j0, y0 = bessel_j0_y0(omega / C0 * r)
        h2 = j0 - 1j * y0
    return np.imag(RHO0 * omega * src.amplitude / 4 * h2 * np.exp(1j * (omega * t + src.phase)))


def test_2d_harmonic_source_tends_to_the_hankel_solution():
    """The ramp's transient dies away (as 1/t^2): after 40 periods p is the Hankel field to 1e-6."""
    src = PointSource((0.0, 0.0), 0.01, "harmonic", 100.0, phase=0.3, ramp=2.0)
    r = np.linspace(0.05, 3.0 * C0 / 100.0, 60)              # up to kr = 19: within the series' range
    r = r[2 * np.pi * 100.0 / C0 * r <= 12.0]
    errs = []
    for periods in (20, 40):
        t = periods / src.frequency
        want = hankel_steady_state(r, t, src)
        errs.append(np.max(np.abs(an.monopole_pressure(r, t, src, RHO0, C0, 2) - want)) / np.max(np.abs(want)))
    assert errs[1] < 1e-6
    assert 2.5 < errs[0] / errs[1] < 6.0        # the transient decays, it is not a fixed discrepancy


def fd2(f, x, e):
    """4th-order central second derivative."""
    return (-f(x - 2 * e) + 16 * f(x - e) - 30 * f(x) + 16 * f(x + e) - f(x + 2 * e)) / (12 * e * e)


def fd1(f, x, e):
    return (f(x - 2 * e) - 8 * f(x - e) + 8 * f(x + e) - f(x + 2 * e)) / (12 * e)


RICKER = PointSource((0.0, 0.0, 0.0), 1e-3, "ricker", 200.0, delay=0.008)


def test_3d_obeys_the_radial_wave_equation():
    """∂²(r p)/∂t² = c0² ∂²(r p)/∂r², by finite differences across the pulse."""
    t = 0.014
    r = np.linspace(0.3, 3.0, 200)
    rp = lambda rr, tt: rr * an.monopole_pressure(rr, tt, RICKER, RHO0, C0, 3)
    lhs = fd2(lambda tt: rp(r, tt), t, 2e-5)
    rhs = C0**2 * fd2(lambda rr: rp(rr, t), r, 2e-5 * C0)
    assert np.max(np.abs(lhs)) > 0
    assert np.max(np.abs(lhs - rhs)) < 1e-5 * np.max(np.abs(lhs))


@pytest.mark.parametrize("dim", [2, 3])
def test_velocity_obeys_momentum_and_carries_the_volume_flux(dim):
    """rho0 u_t = -p_r by finite differences, and near the source the flux through a circle
    (2 pi r u) or a sphere (4 pi r^2 u) is Q(t) (what the source puts in, to O(r))."""
    src = RICKER
    t = 0.0145
    r = np.linspace(0.5, 3.0, 40)
    u_t = fd1(lambda tt: an.monopole_velocity(r, tt, src, RHO0, C0, dim), t, 1e-5)
    p_r = fd1(lambda rr: an.monopole_pressure(rr, t, src, RHO0, C0, dim), r, 1e-5 * C0)
    assert np.max(np.abs(RHO0 * u_t + p_r)) < 1e-6 * np.max(np.abs(p_r))
    surface = 2 * np.pi if dim == 2 else 4 * np.pi
    for tt in (0.007, 0.008, 0.0093):
        rs = np.array([1e-4, 1e-5])
        flux = surface * rs ** (dim - 1) * an.monopole_velocity(rs, tt, src, RHO0, C0, dim)
        # error O(r / (c0 T)) with T ~ 1/f0: 1e-4 m is 6e-5 of a wavelength
        np.testing.assert_allclose(flux, src.q(tt), rtol=0, atol=1e-3 * src.amplitude)


def test_2d_obeys_the_polar_wave_equation():
    """p_tt = c0^2 (p_rr + p_r / r) by finite differences, inside and behind the pulse (its 2D wake)."""
    src = PointSource((0.0, 0.0), 1e-3, "ricker", 200.0, delay=0.008)
    t = 0.0125
    r = np.linspace(0.2, 2.0, 60)
    p = lambda rr, tt: an.monopole_pressure(rr, tt, src, RHO0, C0, 2)
    e = 2e-5
    lhs = fd2(lambda tt: p(r, tt), t, e)
    rhs = C0**2 * (fd2(lambda rr: p(rr, t), r, e * C0) + fd1(lambda rr: p(rr, t), r, e * C0) / r)
    assert np.max(np.abs(lhs - rhs)) < 1e-5 * np.max(np.abs(lhs))


def test_2d_abrupt_start_is_the_integral_of_its_jump():
    """A step Q = Q0 H(t) (harmonic, ramp 0, phase pi/2 at f0 -> 0 behaves like a step over a short time):
    the 2D field of a step is rho0 Q0 / (2 pi sqrt(t^2 - r^2/c0^2))."""
    f0 = 1e-3                                          # cos(2 pi f0 t) ~ 1 over the milliseconds used
    src = PointSource((0.0, 0.0), 2.0, "harmonic", f0, phase=np.pi / 2, ramp=0.0)
    t = 0.01
    r = np.linspace(0.1, 3.3, 30)
    want = RHO0 * 2.0 / (2 * np.pi * np.sqrt(t**2 - (r / C0) ** 2))
    np.testing.assert_allclose(an.monopole_pressure(r, t, src, RHO0, C0, 2), want, rtol=1e-6)
    assert np.all(an.monopole_pressure(np.array([3.5, 5.0]), t, src, RHO0, C0, 2) == 0.0)   # causal
    # its velocity, jump term included, obeys rho0 u_t = -p_r
    u_t = fd1(lambda tt: an.monopole_velocity(r, tt, src, RHO0, C0, 2), t, 1e-6)
    p_r = fd1(lambda rr: an.monopole_pressure(rr, t, src, RHO0, C0, 2), r, 1e-6 * C0)
    np.testing.assert_allclose(RHO0 * u_t, -p_r, rtol=1e-5)


def test_causality_and_1d():
    src = PointSource((0.0,), 0.2, "harmonic", 50.0)
    r = np.linspace(0.0, 10.0, 101)
    t = 0.02
    p1 = an.monopole_pressure(r, t, src, RHO0, C0, 1)
    np.testing.assert_allclose(p1, 0.5 * RHO0 * C0 * src.q(t - r / C0), rtol=0, atol=1e-15)
    np.testing.assert_allclose(an.monopole_velocity(r, t, src, RHO0, C0, 1), p1 / (RHO0 * C0), rtol=1e-14)
    for dim in (2, 3):
        beyond = np.array([C0 * t * 1.001, C0 * t * 2])
        assert np.all(an.monopole_pressure(beyond, t, src, RHO0, C0, dim) == 0.0)


def test_superpose_sums_sources_and_periodic_images():
    s1 = PointSource((0.0, 0.0, 0.0), 1e-3, "ricker", 300.0, delay=0.005)
    s2 = PointSource((1.0, 0.5, 0.0), -2e-3, "gaussian", 200.0, delay=0.004)
    pts = np.array([[0.5, 0.2, 0.3], [2.0, 1.0, -0.5], [-1.0, 0.1, 0.2]])
    t = 0.009
    r = lambda s: np.linalg.norm(pts - np.array(s.position), axis=1)
    free = an.monopole_pressure(r(s1), t, s1, RHO0, C0, 3) + an.monopole_pressure(r(s2), t, s2, RHO0, C0, 3)
    np.testing.assert_allclose(an.superpose(pts, [s1, s2], t, RHO0, C0, 3), free, rtol=1e-14)
    # periodic along x with period 1.5 m: images at x + 1.5 n (c0 t = 3.1 m: several arrive)
    want = sum(an.monopole_pressure(np.linalg.norm(pts - (np.array(s1.position) + [1.5 * n, 0, 0]), axis=1),
                                    t, s1, RHO0, C0, 3) for n in range(-5, 6))
    got = an.superpose(pts, [s1], t, RHO0, C0, 3, box=(1.5, np.inf, 0.0))
    np.testing.assert_allclose(got, want, rtol=1e-13)
    assert np.max(np.abs(got - an.superpose(pts, [s1], t, RHO0, C0, 3))) > 1e-3 * np.max(np.abs(got))


def test_nodal_lines_have_the_predicted_path_difference():
    s1, s2, lam = np.array([-0.7, 0.2]), np.array([0.9, -0.4]), 0.4
    lines = an.nodal_lines_2d(s1, s2, lam, n_max=10)
    sep = np.linalg.norm(s2 - s1)
    n_expected = int(np.floor(sep / lam - 0.5)) + 1          # (n + 1/2) lam < sep
    assert len(lines) == 2 * n_expected
    for line in lines:
        xy = line["xy"]
        diff = np.linalg.norm(xy - s1, axis=1) - np.linalg.norm(xy - s2, axis=1)
        np.testing.assert_allclose(diff, line["sign"] * (line["n"] + 0.5) * lam, rtol=0, atol=1e-12)
    # and at those points two in-phase tones of that wavelength cancel in the far field: e^{-ik r1} + e^{-ik r2} = 0
    far = [ln for ln in lines if ln["n"] == 1][0]["xy"][-1]
    k = 2 * np.pi / lam
    phase = np.exp(-1j * k * np.linalg.norm(far - s1)) + np.exp(-1j * k * np.linalg.norm(far - s2))
    assert abs(phase) < 1e-9


@pytest.mark.parametrize("call, field", [
    (lambda: an.monopole_pressure(np.array([0.0, 1.0]), 0.01, RICKER, RHO0, C0, 3), "r"),
    (lambda: an.monopole_pressure(np.array([np.nan]), 0.01, RICKER, RHO0, C0, 2), "r"),
    (lambda: an.monopole_pressure(1.0, 0.01, RICKER, RHO0, C0, 4), "dim"),
    (lambda: an.monopole_pressure(1.0, 0.01, "ricker", RHO0, C0, 3), "source"),
    (lambda: an.monopole_pressure(1.0, float("inf"), RICKER, RHO0, C0, 3), "t"),
    (lambda: an.monopole_velocity(1.0, 0.01, RICKER, -1.0, C0, 3), "rho0"),
    (lambda: an.superpose(np.zeros((2, 2)), [RICKER], 0.01, RHO0, C0, 3), "points"),
    (lambda: an.superpose(np.ones((2, 3)), [RICKER], 0.01, RHO0, C0, 3, box=(1.0, -1.0, 0.0)), "box"),
    (lambda: an.nodal_lines_2d((0, 0), (0, 0), 0.1, 3), "s2"),
    (lambda: an.nodal_lines_2d((0, 0), (1, 0), 0.0, 3), "wavelength"),
])
def test_monopole_bad_input(call, field):
    with pytest.raises(ConfigError) as info:
        call()
    assert info.value.parameter == field


# ---- rooms and interfaces ------------------------------------------------------------------------

def neumann_eigenvalues_1d(length, n):
    """Eigenvalues of the cell-centred finite-difference -d²/dx² with rigid (zero-flux) ends."""
    h = length / n
    a = np.diag(np.full(n, 2.0)) - np.diag(np.ones(n - 1), 1) - np.diag(np.ones(n - 1), -1)
    a[0, 0] = a[-1, -1] = 1.0
    return np.sort(np.linalg.eigvalsh(a / h**2))


@pytest.mark.parametrize("lengths", [(4.0, 3.0), (3.1, 2.3, 1.7)])
def test_room_modes_are_the_eigenvalues_of_the_rigid_room(lengths):
    """The listed frequencies against a numerical eigen-solve of the rigid-wall Laplacian (a Kronecker
    sum of 1D Neumann operators on a fine grid), which knows nothing of the closed formula."""
    modes = an.room_mode_frequencies(lengths, 10, C0)
    assert len(modes) == 10 and all(f["f_hz"] > 0 for f in modes)
    assert [f["f_hz"] for f in modes] == sorted(f["f_hz"] for f in modes)
    # Richardson from 80 and 160 cells: the O(h^2) error of the difference operator cancels
    eig = [(4 * neumann_eigenvalues_1d(length, 160)[:12] - neumann_eigenvalues_1d(length, 80)[:12]) / 3
           for length in lengths]
    lam = np.sort([sum(c) for c in itertools.product(*eig)])[1:11]          # drop the constant mode
    f_num = C0 * np.sqrt(lam) / (2 * np.pi)
    np.testing.assert_allclose([f["f_hz"] for f in modes], f_num, rtol=1e-6)
    keys = ("m", "n", "l")[:len(lengths)]
    for f in modes:
        assert set(f) == set(keys) | {"f_hz"}
        assert f["f_hz"] == pytest.approx(C0 / 2 * np.sqrt(sum((f[k] / L) ** 2 for k, L in zip(keys, lengths))))
    assert modes[0] == dict(m=1, n=0, **({"l": 0} if len(lengths) == 3 else {}), f_hz=C0 / (2 * lengths[0]))


def test_interface_coefficients_satisfy_the_boundary_conditions():
    for rho1, c1, rho2, c2 in ((1.2, 343.0, 4.8, 343.0), (1.2, 343.0, 1000.0, 1480.0), (1000.0, 1480.0, 1.2, 343.0)):
        r, t = an.interface_coefficients(rho1, c1, rho2, c2)
        z1, z2 = rho1 * c1, rho2 * c2
        assert 1 + r == pytest.approx(t, rel=1e-14)                             # pressure continuous
        assert (1 - r) / z1 == pytest.approx(t / z2, rel=1e-12)                 # normal velocity continuous
        assert r**2 + t**2 * z1 / z2 == pytest.approx(1.0, rel=1e-12)           # energy flux conserved
    assert an.interface_coefficients(1.0, 340.0, 1.0, 340.0) == (0.0, 1.0)


def test_snell_angle_matches_the_trace_wavenumber():
    c1, c2 = 340.0, 1480.0
    for theta in (0.0, 0.1, -0.2, 0.2293):
        theta2 = an.snell_angle(theta, c1, c2)
        assert np.sin(theta) / c1 == pytest.approx(np.sin(theta2) / c2, rel=1e-14, abs=1e-18)
    critical = np.arcsin(c1 / c2)
    assert an.snell_angle(critical * 1.001, c1, c2) is None
    assert an.snell_angle(1.2, c2, c1) == pytest.approx(np.arcsin(c1 / c2 * np.sin(1.2)))
    with pytest.raises(ConfigError) as info:
        an.snell_angle(2.0, c1, c2)
    assert info.value.parameter == "theta1"


@pytest.mark.parametrize("call, field", [
    (lambda: an.room_mode_frequencies((4.0,), 10, C0), "lengths"),
    (lambda: an.room_mode_frequencies((4.0, -1.0), 10, C0), "lengths"),
    (lambda: an.room_mode_frequencies((4.0, 3.0), 0, C0), "n_modes"),
    (lambda: an.room_mode_frequencies((4.0, 3.0), 10), "c0"),
    (lambda: an.interface_coefficients(1.0, 340.0, 0.0, 340.0), "rho2"),
    (lambda: an.interface_coefficients(1.0, float("nan"), 1.0, 340.0), "c1"),
])
def test_room_and_interface_bad_input(call, field):
    with pytest.raises(ConfigError) as info:
        call()
    assert info.value.parameter == field
