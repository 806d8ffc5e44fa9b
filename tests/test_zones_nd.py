"""Plane-wave source zones in the d-dimensional solver (solver/zone_kernels.py): driven and transparent, d = 1, 2, 3.

Yardsticks: the exact one-way wave A sin(ωt - k(x - x_ref)) on x <= x_ref + c0 t (silence
beyond) and the exact superposition of two counter-propagating waves (physics/analytic.py), with
tolerances taken from the 1D scheme's own error on the same dx, h and CFL (Simulation at
d = 1 on the band, the 1D fast path: a plane wave in a duct is the 1D problem, so the 2D/3D
scheme must do as well, within a small factor, and every row across the duct must hold the
same wave); the NumPy reference's zones for d = 1 (warp_acoustics.solver.reference); the energy left
after a pulse leaves through a transparent zone (its reflection).
"""

import math

import numpy as np
import pytest

from warp_acoustics.physics import analytic

from warp_acoustics.solver import reference
from warp_acoustics.model.boundaries import Layer, Wall
from warp_acoustics.errors import ConfigError
from warp_acoustics.model.geometry import Box, box_lattice, tube
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation
from warp_acoustics.model.sources import SourceZone, left_zone, right_zone
from warp_acoustics.solver.zone_kernels import TransparentZone

C0, RHO0, A = 340.0, 1.0, 10.0
LAM = 2.0                       # wavelength, m: 40 particles per wavelength at DX
OMEGA = 2 * math.pi * C0 / LAM
DX = 0.05
METHOD = dict(dx=DX, h_ratio=1.3, cfl=1.0)
WIDTH = 0.4                     # duct width, m (a periodic axis must exceed two kernel supports, 0.26 m)
FACTOR = 1.5                    # 2D/3D error over the 1D scheme's error at the same resolution


def duct(dim, x_lo, x_hi, periodic=True, width=WIDTH):
    """The box [x_lo, x_hi] x [0, width]^(d-1), open along x, periodic (or open) across."""
    return Box((x_lo,) + (0.0,) * (dim - 1), (x_hi,) + (width,) * (dim - 1), (False,) + (periodic,) * (dim - 1))


def rows(ps, a):
    """``a`` (N,) as rows across the duct: (cross-section points, points along x); box_lattice runs x fastest."""
    nx = np.unique(ps.x[:, 0]).size
    return np.asarray(a).reshape(-1, nx)


def run_1d(zones, x_lo, x_hi, t_end, transparent=False, **method):
    """The 1D scheme's run: Simulation at d = 1 on the band (the 1D fast path); (x (N,), snapshot)."""
    ps = tube(x_lo, x_hi, DX)
    zones = [TransparentZone(z) for z in zones] if transparent else list(zones)
    sim = Simulation(ps, Medium(C0, RHO0), SolverConfig(**{**METHOD, "structure": "band", **method}), zones=zones)
    assert sim.structure.kind == "band"
    return ps.x[:, 0], sim.run(t_end)


def max_error(x, p, exact, window):
    m = (x >= window[0]) & (x <= window[1])
    return float(np.max(np.abs(p[m] - exact[m]))) / A


# -- driven zones: one-way propagation into a duct / a pipe ------------------------------

ONE_WAY = dict(x_lo=-1.0, x_hi=5.0, t_end=4.5 / C0)


def one_way_errors(x, p, t):
    """(error behind the front by a wavelength, error over the whole domain x >= 0), over A."""
    exact = analytic.incoming_wave(x, t, A, OMEGA, C0, 0.0, +1)
    return max_error(x, p, exact, (0.0, C0 * t - LAM)), max_error(x, p, exact, (0.0, np.inf))


@pytest.fixture(scope="module")
def one_way_1d():
    o = ONE_WAY
    x, snap = run_1d([left_zone(o["x_lo"], 0.0, A, OMEGA)], o["x_lo"], o["x_hi"], o["t_end"])
    return one_way_errors(x, snap.p, o["t_end"])


@pytest.fixture(scope="module")
def one_way_1d_kgc():
    o = ONE_WAY
    x, snap = run_1d([left_zone(o["x_lo"], 0.0, A, OMEGA)], o["x_lo"], o["x_hi"], o["t_end"], correction="kgc")
    return one_way_errors(x, snap.p, o["t_end"])


# with the gradient correction a plane wave on the 2D/3D lattice has the 1D scheme's error; without
# it the uncorrected kernel's moment differs between 1D and 2D/3D, so the errors differ by more
@pytest.mark.parametrize("dim, structure, correction, factor", [(2, "csr", "kgc", 1.2), (3, "csr", "kgc", 1.2),
                                                                 (2, "lattice", "none", FACTOR)])
def test_a_driven_zone_sends_the_exact_one_way_wave_into_a_duct(one_way_1d, one_way_1d_kgc, dim, structure,
                                                                 correction, factor):
    """2D duct / 3D pipe, periodic across: every row holds the same wave, as exact as the 1D scheme's."""
    o = ONE_WAY
    ps = box_lattice(duct(dim, o["x_lo"], o["x_hi"]), DX)
    sim = Simulation(ps, Medium(C0, RHO0), SolverConfig(**METHOD, correction=correction, structure=structure),
                       zones=[left_zone(o["x_lo"], 0.0, A, OMEGA)])
    snap = sim.run(o["t_end"])
    p = rows(ps, snap.p)
    assert np.max(np.abs(p - p[0])) <= 1e-12 * A                  # a plane wave: every row alike
    assert np.max(np.abs(snap.u[:, 1:])) <= 1e-12 * A / (RHO0 * C0)  # and no velocity across the duct
    body, whole = one_way_errors(ps.x[:, 0], snap.p, o["t_end"])
    body_1d, whole_1d = one_way_1d_kgc if correction == "kgc" else one_way_1d
    assert body <= factor * body_1d and whole <= factor * whole_1d, (body, body_1d, whole, whole_1d)
    # the zone itself carries the prescribed wave (u synchronised to t as well)
    z = ps.x[:, 0] < 0.0
    exact_u = analytic.incoming_wave(ps.x[z, 0], o["t_end"], A, OMEGA, C0, 0.0, +1) / (RHO0 * C0)
    assert np.max(np.abs(snap.u[z, 0] - exact_u)) <= 1e-9 * A / (RHO0 * C0)


def test_rigid_walls_across_the_duct_keep_the_plane_wave_of_the_periodic_duct():
    """Rigid duct walls half a spacing beyond the particles: the images make the walled duct the periodic one."""
    o = ONE_WAY
    n_across = round(WIDTH / DX) + 1
    walled = box_lattice(duct(2, o["x_lo"], o["x_hi"], periodic=False), DX)
    periodic = box_lattice(duct(2, o["x_lo"], o["x_hi"], width=n_across * DX), DX)
    walls = [Wall("rigid", -0.5 * DX, "low", axis=1), Wall("rigid", WIDTH + 0.5 * DX, "high", axis=1)]
    zone = [left_zone(o["x_lo"], 0.0, A, OMEGA)]
    a = Simulation(walled, Medium(C0, RHO0), SolverConfig(**METHOD), walls=walls, zones=zone).run(o["t_end"])
    b = Simulation(periodic, Medium(C0, RHO0), SolverConfig(**METHOD, structure="csr"),
                     zones=zone).run(o["t_end"])
    assert a.p.shape == b.p.shape
    assert np.max(np.abs(a.p - b.p)) <= 1e-11 * A


def test_the_zones_wave_leaves_the_duct_through_an_absorbing_layer_at_its_far_end():
    """A layer normal to the zone's axis at the other end: past the time the front needs to get out, the
    duct holds the incoming wave alone, as exactly as the 1D scheme with its layer does."""
    length, thickness = 4.0, 1.5 * LAM
    t_end = 2.0 * length / C0
    zone = [left_zone(-1.0, 0.0, A, OMEGA)]
    line = tube(-1.0, length + thickness, DX)  # the 1D scheme (the band) with its damping layer
    s1 = Simulation(line, Medium(C0, RHO0), SolverConfig(**METHOD, correction="kgc", structure="band"), zones=zone,
                      layers=[Layer(length, thickness, "high")], absorber="damping").run(t_end)
    x1 = line.x[:, 0]
    err_1d = max_error(x1, s1.p, analytic.incoming_wave(x1, t_end, A, OMEGA, C0, 0.0, +1), (0.0, length))
    ps = box_lattice(duct(2, -1.0, length + thickness), DX)
    snap = Simulation(ps, Medium(C0, RHO0), SolverConfig(**METHOD, correction="kgc"), zones=zone,
                        layers=[Layer(length, thickness, "high")]).run(t_end)
    x = ps.x[:, 0]
    err = max_error(x, snap.p, analytic.incoming_wave(x, t_end, A, OMEGA, C0, 0.0, +1), (0.0, length))
    assert err <= 1.2 * err_1d, (err, err_1d)


# -- transparent zones ---------------------------------------------------------------------

L = 4.0                          # the domain between the zones, m (two wavelengths)
W = LAM                          # zone width: one wavelength (the 1D default)
COUNTER = [left_zone(-W, 0.0, 4.0, OMEGA), right_zone(L, L + W, 6.0, OMEGA)]
T_COUNTER = 2.5 * L / C0         # both fronts have crossed the domain and reached the other zone


def test_transparent_zones_hold_the_exact_counter_propagating_superposition_in_a_duct():
    exact = lambda x: analytic.zones_pressure(x, T_COUNTER, COUNTER, C0)  # noqa: E731
    x1, s1 = run_1d(COUNTER, -W, L + W, T_COUNTER, transparent=True, correction="kgc")
    err_1d = max_error(x1, s1.p, exact(x1), (0.0, L))
    ps = box_lattice(duct(2, -W, L + W), DX)
    snap = Simulation(ps, Medium(C0, RHO0), SolverConfig(**METHOD, correction="kgc"),
                        zones=[TransparentZone(z) for z in COUNTER]).run(T_COUNTER)
    p = rows(ps, snap.p)
    assert np.max(np.abs(p - p[0])) <= 1e-12 * A
    err = max_error(ps.x[:, 0], snap.p, exact(ps.x[:, 0]), (0.0, L))
    assert err <= 1.2 * err_1d, (err, err_1d)
    # driven zones reflect the other zone's wave: past L / c0 they are far from the superposition
    driven = Simulation(ps, Medium(C0, RHO0), SolverConfig(**METHOD), zones=COUNTER).run(T_COUNTER)
    assert max_error(ps.x[:, 0], driven.p, exact(ps.x[:, 0]), (0.0, L)) > 3 * err


def _pulse_leaving(zone):
    """Energy amplitude ratio sqrt(E_end / E_0) in x >= 0 after a left-going pulse has run into ``zone``."""
    ps = box_lattice(duct(2, -W, 7.0), DX)
    x = ps.x[:, 0]
    free = x >= 0.0
    p0 = np.where(free, np.exp(-0.5 * ((x - 3.0) / 0.25) ** 2), 0.0)
    u0 = np.zeros_like(ps.x)
    u0[:, 0] = -p0 / (RHO0 * C0)  # travelling towards -x

    def energy(p, u):
        return float(np.sum(ps.volume[free] * (0.5 * RHO0 * np.sum(u[free] ** 2, axis=1)
                                               + p[free] ** 2 / (2 * RHO0 * C0**2))))

    snap = Simulation(ps, Medium(C0, RHO0), SolverConfig(**METHOD), zones=[zone]).run(
        6.5 / C0, initial=(p0 / C0**2, u0))
    return math.sqrt(energy(snap.p, snap.u) / energy(p0, u0))


def test_a_wave_from_inside_leaves_through_a_transparent_zone_with_little_reflection():
    """A pulse running into a silent zone: the transparent one absorbs it, the driven one sends it back."""
    silent = left_zone(-W, 0.0, 0.0, OMEGA)
    r_transparent = _pulse_leaving(TransparentZone(silent))
    r_driven = _pulse_leaving(silent)
    assert r_transparent < 0.02, r_transparent
    assert r_driven > 0.9, r_driven


# -- d = 1 on Simulation against the NumPy reference --------------------------------------

@pytest.mark.parametrize("structure", ["band", "lattice", "csr"])
@pytest.mark.parametrize("transparent", [False, True])
@pytest.mark.parametrize("formulation", ["paper", "linear"])
def test_d1_zones_agree_with_the_reference_to_round_off(transparent, formulation, structure):
    """The same particles, zones and method in the plain-NumPy scheme: the two differ only in their sums' order."""
    ps = tube(-W, L + W, DX)
    zones = [TransparentZone(z) for z in COUNTER] if transparent else COUNTER
    sim = Simulation(ps, Medium(C0, RHO0), SolverConfig(**METHOD, formulation=formulation, structure=structure),
                       zones=zones)
    assert sim.structure.kind == structure
    snap = sim.run(T_COUNTER)
    ref = reference.run(ps.x, ps.volume, RHO0, C0, "cubic", METHOD["h_ratio"] * DX, sim.dt, sim.n_steps,
                        zones=zones, formulation=formulation)
    inside = (ps.x[:, 0] > 0.0) & (ps.x[:, 0] < L)
    assert sim.n_steps > 100 and np.max(np.abs(ref["p"][inside])) > 2.0  # both waves (4 and 6 Pa) are in
    assert np.max(np.abs(snap.p - ref["p"])) <= 1e-12 * A
    assert np.max(np.abs(snap.u - ref["u"])) <= 1e-12 * A / (RHO0 * C0)


# -- several media, point sources, checkpoints ------------------------------------------------

def test_a_zone_takes_its_own_medium():
    """A region covering the whole duct in another medium: the zone's wave has that medium's k and impedance.

    With the linear formulation the riemann interface form on one medium is the paper's scheme,
    so the run equals the one-medium run in the region's medium to round-off.
    """
    o, other = ONE_WAY, Medium(500.0, 1.6)
    ps = box_lattice(duct(2, o["x_lo"], o["x_hi"]), DX)
    zone = [left_zone(o["x_lo"], 0.0, A, OMEGA)]
    cfg = SolverConfig(**METHOD, formulation="linear")
    everywhere = [(other, lambda x: np.ones(x.shape[0], dtype=bool))]
    a = Simulation(ps, Medium(C0, RHO0), cfg, regions=everywhere, zones=zone).run(o["t_end"])
    b = Simulation(ps, other, cfg, zones=zone).run(o["t_end"])
    assert np.max(np.abs(b.p)) > 0.5 * A
    assert np.max(np.abs(a.p - b.p)) <= 1e-11 * A
    assert np.max(np.abs(a.u - b.u)) <= 1e-11 * A / (other.rho0 * other.c0)


def test_zones_with_a_point_source_run_and_the_guard_holds():
    ps = box_lattice(duct(2, -W, L + W), DX)
    src = PointSource((2.0, 0.2), 1e-3, "ricker", 200.0, delay=0.01)
    sim = Simulation(ps, Medium(C0, RHO0), SolverConfig(**METHOD, check_interval=10), sources=[src],
                       zones=[TransparentZone(COUNTER[0]), COUNTER[1]])
    snap = sim.run(T_COUNTER)
    assert np.all(np.isfinite(snap.p)) and np.max(np.abs(snap.p)) > 0.5 * A


def test_a_resumed_run_with_zones_is_bit_identical():
    ps = box_lattice(duct(2, -W, L + W), DX)
    zones = [TransparentZone(COUNTER[0]), COUNTER[1]]
    cfg = SolverConfig(**METHOD, check_interval=10)
    whole = Simulation(ps, Medium(C0, RHO0), cfg, zones=zones)
    states = []
    end = whole.run(T_COUNTER, checkpoint_every=40, on_checkpoint=states.append)
    assert len(states) >= 2
    resumed = Simulation(ps, Medium(C0, RHO0), cfg, zones=zones)
    again = resumed.run(T_COUNTER, resume=states[1])
    assert np.array_equal(end.drho, again.drho) and np.array_equal(end.u, again.u)


def test_a_graph_captured_run_with_zones_equals_the_launched_one(device):
    """The zones' launches replay from a graph at the right times (the clock lives on the device)."""
    ps = box_lattice(duct(2, -W, L + W), DX)
    zones = [TransparentZone(COUNTER[0]), COUNTER[1]]
    snaps = [Simulation(ps, Medium(C0, RHO0), SolverConfig(**METHOD, device=device, graph=graph,
                                                             check_interval=25), zones=zones).run(T_COUNTER)
             for graph in (True, False)]
    assert np.array_equal(snaps[0].drho, snaps[1].drho) and np.array_equal(snaps[0].u, snaps[1].u)
    assert np.max(np.abs(snaps[0].p[ps.x[:, 0] > 0.0])) > 0.5 * A  # the waves are there (not zeros agreeing)


# -- bad input: one line naming the parameter -----------------------------------------------

def _make(zones, dim=2, walls=(), layers=(), regions=(), periodic=True):
    ps = box_lattice(duct(dim, -1.0, 3.0, periodic=periodic), DX)
    return Simulation(ps, Medium(C0, RHO0), SolverConfig(**METHOD), zones=zones, walls=walls, layers=layers,
                        regions=regions)


BAD = [
    ("outside the box", dict(zones=[left_zone(-3.0, -2.0, A, OMEGA)]), "zones", "outside the box"),
    ("axis out of range", dict(zones=[SourceZone(-1.0, 0.0, A, OMEGA, 1, 0.0, axis=2)]), "zone axis",
     "does not exist in 2"),
    ("periodic axis", dict(zones=[SourceZone(0.0, 0.2, A, OMEGA, 1, 0.2, axis=1)]), "zone axis", "periodic"),
    ("holds no particle", dict(zones=[SourceZone(-0.99, -0.96, A, OMEGA, 1, -0.96)]), "zones", "holds no particle"),
    ("narrower than the support", dict(zones=[left_zone(-1.0, -0.9, A, OMEGA)]), "zones",
     "less than the kernel support"),
    ("nothing to relax", dict(zones=[TransparentZone(left_zone(-1.0, -0.87, A, OMEGA))]), "zones",
     "leaves no particle to relax"),
    ("outer end inside the set", dict(zones=[left_zone(-0.5, 0.0, A, OMEGA)]), "zones", "inside the particle set"),
    ("overlapping zones", dict(zones=[left_zone(-1.0, 0.0, A, OMEGA), left_zone(-1.0, -0.5, A, OMEGA)]), "zones",
     "overlap"),
    ("not a zone", dict(zones=[42]), "zones", "SourceZone or TransparentZone"),
    ("straddles media", dict(zones=[left_zone(-1.0, 0.0, A, OMEGA)],
                             regions=[(Medium(500.0, 1.0), lambda x: x[:, 0] < -0.5)]), "zones", "straddles media"),
    ("release wall along the axis", dict(zones=[left_zone(-1.0, 0.0, A, OMEGA)], periodic=False,
                                         walls=[Wall("release", -0.5 * DX, "low", axis=1)]), "wall kind",
     "no wave of that duct"),
    ("wall in the zone", dict(zones=[left_zone(-1.0, 0.0, A, OMEGA)], walls=[Wall("rigid", -0.5, "low")]),
     "wall position", "inside source zone 0"),
    ("layer across the duct", dict(zones=[left_zone(-1.0, 0.0, A, OMEGA)], periodic=False,
                                   layers=[Layer(0.3, 0.1, "high", axis=1)]), "layers", "crosses source zone 0"),
    ("layer over the zone", dict(zones=[left_zone(-1.0, 0.0, A, OMEGA)], layers=[Layer(-0.5, 0.6, "low")]),
     "thickness", "overlaps source zone 0"),
]


@pytest.mark.parametrize("label, kwargs, parameter, words", BAD, ids=[b[0] for b in BAD])
def test_bad_zones_are_refused_in_one_line_naming_the_parameter(label, kwargs, parameter, words):
    with pytest.raises(ConfigError) as err:
        _make(**kwargs)
    assert err.value.parameter == parameter
    assert words in str(err.value) and "\n" not in str(err.value)


def test_zone_axis_must_be_an_integer():
    with pytest.raises(ConfigError, match="zone axis: must be an integer >= 0"):
        SourceZone(-1.0, 0.0, A, OMEGA, 1, 0.0, axis=-1)
