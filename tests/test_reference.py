"""The Warp solver against the independent NumPy reference of the same scheme.

warp_acoustics.solver.reference implements eqs. (4)-(6), the leapfrog and the source-zone
driving from the written equations, with its own search, gradient and sums (the same
module in every d: here at d = 1 for Simulation on each of its 1D structures, band,
lattice, CSR and the per-call search (update every_step); tests/test_multidimensional.py
and tests/test_diffusion_nd.py use it in 2D and 3D). In
float64 the two must agree to round-off after hundreds of steps; any difference in
an equation, a sign, a factor (ρ0 + δρ), a time level of the driven wave or the
velocity synchronisation shows up at the 1e-4 level or above (the nonlinear factors
alone are δρ/ρ0 ~ 4e-4 at the paper's 50 Pa).
"""

import types

import numpy as np
import pytest

from scenarios import one_way
from warp_acoustics import SolverConfig
from warp_acoustics.model.geometry import tube
from warp_acoustics.solver.reference import run_configured, time_step
from warp_acoustics.solver.simulation import Simulation
from warp_acoustics.solver.zone_kernels import TransparentZone

DX = 0.5          # coarse: 241 particles
LENGTH = 110.0    # the front reaches 102 m: the scene refuses a t_end past its open end
T_END = 0.3       # 315 steps at h/dx = 1.3, 204 at 2.0 with
CFL = 0.5         # this CFL (not the default): many steps test the loop harder

#: the one solver's 1D structures, as SolverConfig keywords: stored once (band, lattice, CSR) or searched
#: in every rate call (the search structure)
STRUCTURES = {"band": dict(structure="band"), "lattice": dict(structure="lattice"), "csr": dict(structure="csr"),
              "search": dict(update="every_step")}
#: those that take any particle set (the lattice needs an exact lattice, and an open one no correction)
ANY_SET = ["band", "csr"]


def as_reference_input(ps, zones=()):
    """What reference.run_configured reads of a particle set: x, volume, box and the zones."""
    return types.SimpleNamespace(x=ps.x, volume=ps.volume, box=ps.box, zones=tuple(zones))


def compare(scene, cfg, jitter=0.0, seed=0, structure=None):
    """(Warp snapshot as (x, δρ, p, u), reference (x, δρ, p, u), scales (δρ, p, u)) for one run."""
    ps = tube(scene.x_min, scene.x_max, cfg.dx, jitter=jitter, seed=seed)
    sim = Simulation(ps, scene.medium, cfg, zones=scene.zones)
    if structure is not None:
        assert sim.structure.kind == structure
    snap = sim.run(scene.t_end)
    ref = run_configured(as_reference_input(ps, scene.zones), scene.medium, cfg, scene.t_end)
    a, c0, rho0 = scene.p_ref, scene.medium.c0, scene.medium.rho0
    assert snap.step == sim.n_steps == ref["n_steps"] >= 200
    snap = as_1d(dict(x=snap.x, drho=snap.drho, p=snap.p, u=snap.u))
    # the wave must have travelled well into the domain, or agreement proves little
    front = c0 * scene.t_end
    assert np.max(np.abs(snap[2][(snap[0] > 0.25 * front) & (snap[0] < 0.75 * front)])) > 0.25 * a
    return snap, as_1d(ref), (a / c0**2, a, a / (rho0 * c0))


def as_1d(out):
    """A d = 1 result as (x, δρ, p, u) arrays of shape (N,)."""
    return out["x"][:, 0], out["drho"], out["p"], out["u"][:, 0]


def config(structure, **kw):
    """The SolverConfig of ``kw`` on ``structure`` (a key of STRUCTURES)."""
    return SolverConfig(**{**kw, **STRUCTURES[structure]})


def kind_of(structure):
    return "search" if structure == "search" else structure


def assert_close(snap, ref, scales, rel):
    x, drho, p, u = ref
    np.testing.assert_array_equal(snap[0], x)
    for name, got, want, scale in (("drho", snap[1], drho, scales[0]), ("p", snap[2], p, scales[1]),
                                   ("u", snap[3], u, scales[2])):
        err = np.max(np.abs(got - want)) / scale
        assert err <= rel, f"{name}: max |warp - reference| = {err:.3e} of its amplitude > {rel:g}"


@pytest.mark.parametrize("structure", list(STRUCTURES))
@pytest.mark.parametrize("h_ratio", [1.3, 2.0])
@pytest.mark.parametrize("kernel", ["cubic", "quintic", "wendland_c2", "wendland_c4"])
def test_float64_matches_reference(kernel, h_ratio, structure, device):
    """Paper's one-way scene, float64: Warp = reference within 1e-10 of the amplitude (round-off is far below)."""
    cfg = config(structure, dx=DX, cfl=CFL, h_ratio=h_ratio, kernel=kernel, device=device)
    assert_close(*compare(one_way.scene(t_end=T_END, length=LENGTH), cfg, structure=kind_of(structure)), rel=1e-10)


@pytest.mark.parametrize("structure", ANY_SET + ["search"])
def test_float64_matches_reference_other_medium_and_jitter(structure, device):
    """A strong wave in another medium (δρ/ρ0 = 4 %) on a jittered lattice (unequal masses)."""
    scene = one_way.scene(amplitude=500.0, omega=20.0, c0=100.0, rho0=1.25, t_end=0.7, length=80.0)
    cfg = config(structure, dx=DX, cfl=CFL, h_ratio=1.3, kernel="cubic", device=device)
    assert_close(*compare(scene, cfg, jitter=0.3, seed=5, structure=kind_of(structure)), rel=1e-10)


@pytest.mark.parametrize("search", ["hashgrid", "allpairs"])
def test_float64_every_step_matches_reference(search, device):
    """The search structure, which finds the neighbours and evaluates ∂W/∂x in every call, agrees too."""
    cfg = SolverConfig(dx=DX, cfl=CFL, h_ratio=2.0, kernel="wendland_c2", search=search, update="every_step",
                       device=device)
    assert_close(*compare(one_way.scene(t_end=T_END, length=LENGTH), cfg, jitter=0.2, seed=1, structure="search"),
                 rel=1e-10)


@pytest.mark.parametrize("structure", list(STRUCTURES))
@pytest.mark.parametrize("h_ratio", [1.3, 2.0])
@pytest.mark.parametrize("kernel", ["cubic", "wendland_c2"])
def test_float32_matches_reference(kernel, h_ratio, structure, device):
    """float32 Warp vs the float64 reference: within n_steps * eps32 of the amplitude.

    Round-off of a few float32 epsilons per step, accumulating at worst linearly over
    the 200-300 steps, bounds the difference by about 3e-5.
    """
    cfg = config(structure, dx=DX, cfl=CFL, h_ratio=h_ratio, kernel=kernel, precision="float32", device=device)
    scene = one_way.scene(t_end=T_END, length=LENGTH)
    snap, ref, scales = compare(scene, cfg, structure=kind_of(structure))
    _, n_steps = time_step(scene.t_end, h_ratio * DX, scene.medium.c0, CFL)
    rel = n_steps * float(np.finfo(np.float32).eps)
    assert_close(snap, ref, scales, rel=rel)


def test_reference_is_independent_of_the_solver_code():
    """The yardstick must not share the code it checks: no import of warp, the equations, the structures,
    the boundaries' or zones' kernels, a solver or its parts."""
    import ast

    import warp_acoustics.solver.reference as ref

    tree = ast.parse(open(ref.__file__).read())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            names |= {node.module or ""} | {a.name for a in node.names}
    banned = {"equations", "step_kernels", "neighbours", "solver", "solver_nd", "stepper", "particle_setup",
              "accuracy", "warp", "structures", "lattice", "csr", "band", "band_search", "boundaries", "boundary_kernels",
              "zone_kernels", "stability"}
    assert not {part for n in names for part in n.split(".")} & banned


OPTIONS = {
    "kgc": dict(correction="kgc"),
    "linear": dict(formulation="linear"),
    "antuono": dict(diffusion=0.1),
    "molteni": dict(diffusion=0.1, diffusion_form="molteni"),
    "all": dict(correction="kgc", formulation="linear", diffusion=0.1),
}


@pytest.mark.parametrize("structure", ANY_SET)
@pytest.mark.parametrize("name", list(OPTIONS))
def test_float64_accuracy_options_match_reference_on_jittered_particles(name, structure, device):
    """Each accuracy option on a 20 % jittered lattice (unequal volumes, L_i != 1 everywhere): Warp = reference.

    The option must also move the field far above that agreement, or the test could
    not tell whether it is on.
    """
    scene = one_way.scene(t_end=T_END, length=LENGTH)
    cfg = config(structure, dx=DX, cfl=CFL, h_ratio=2.0, kernel="cubic", device=device, **OPTIONS[name])
    snap, ref, scales = compare(scene, cfg, jitter=0.2, seed=3, structure=structure)
    assert_close(snap, ref, scales, rel=1e-10)
    ps = tube(scene.x_min, scene.x_max, DX, jitter=0.2, seed=3)
    plain = as_1d(run_configured(as_reference_input(ps, scene.zones), scene.medium,
                                 SolverConfig(dx=DX, cfl=CFL, h_ratio=2.0, kernel="cubic"), scene.t_end))
    assert np.max(np.abs(plain[2] - ref[2])) > 1e-4 * scene.p_ref


# -- source zones: transparent in 1D, driven and transparent in 2D ---------------------------------


@pytest.mark.parametrize("structure, correction", [("band", "none"), ("band", "kgc"), ("csr", "kgc"),
                                                   ("lattice", "none"), ("search", "none")])
def test_float64_transparent_zones_match_reference(structure, correction, device):
    """The interference scene with transparent zones (relaxing towards their waves, the outer kernel
    support driven): Simulation at d = 1 = the reference's transparent zones to round-off.

    The zones must matter far above that agreement: the same particles with driven zones differ at
    the 1e-2 level once the waves have crossed (each driven zone reflects the other's wave).
    """
    from scenarios import counter_propagating as cp

    scene = cp.scene(length=60.0, t_end=0.25)                 # each wave reaches the far zone at 0.18 s
    cfg = config(structure, dx=DX, cfl=CFL, h_ratio=1.3, kernel="cubic", correction=correction, device=device)
    ps = tube(scene.x_min, scene.x_max, cfg.dx)
    profile = scene.boundaries.transparent
    sim = Simulation(ps, scene.medium, cfg, zones=[TransparentZone(z, profile) for z in scene.zones])
    assert sim.structure.kind == kind_of(structure)
    snap = sim.run(scene.t_end)
    ref = as_1d(run_configured(as_reference_input(ps, scene.zones), scene.medium, cfg, scene.t_end,
                               boundaries=scene.boundaries))
    a, c0, rho0 = scene.p_ref, scene.medium.c0, scene.medium.rho0
    got = as_1d(dict(x=snap.x, drho=snap.drho, p=snap.p, u=snap.u))
    assert_close(got, ref, (a / c0**2, a, a / (rho0 * c0)), rel=1e-10)
    driven = as_1d(run_configured(as_reference_input(ps, scene.zones), scene.medium, cfg, scene.t_end))
    assert np.max(np.abs(driven[2] - ref[2])) > 1e-2 * a


def _duct(zones_kind, dim=2):
    """A 2D duct, periodic across (axis 1), a zone at each end of axis 0 sending a wave in."""
    from warp_acoustics.model.geometry import Box, box_lattice
    from warp_acoustics.model.sources import left_zone, right_zone
    from warp_acoustics.solver.zone_kernels import TransparentZone

    dx, length, width = 0.25, 12.0, 2.0
    box = Box((-3.0, 0.0), (length + 3.0, width), (False, True))
    ps = box_lattice(box, dx, jitter=0.1, seed=4)
    zones = [left_zone(-3.1, 0.0, 40.0, 50.0), right_zone(length, length + 3.1, 60.0, 50.0)]  # ends beyond the jitter
    if zones_kind == "transparent":
        zones = [TransparentZone(z) for z in zones]
    return ps, box, zones


@pytest.mark.parametrize("zones_kind, correction", [("driven", "kgc"), ("transparent", "none"),
                                                    ("transparent", "kgc")])
def test_float64_2d_duct_with_zones_matches_reference(zones_kind, correction, device):
    """Plane-wave zones entering a 2D duct from both ends (jittered, periodic across): the d-dimensional
    solver = the reference's zones to round-off, the waves well inside the duct."""
    from warp_acoustics.model.config import Medium
    from warp_acoustics.solver.simulation import Simulation
    from warp_acoustics.solver import reference

    ps, box, zones = _duct(zones_kind)
    medium = Medium(340.0, 1.2)
    cfg = SolverConfig(dx=0.25, h_ratio=1.3, cfl=0.8, correction=correction, device=device, check_interval=8,
                       structure="csr")
    sim = Simulation(ps, medium, cfg, zones=zones)
    t_end = 0.02
    snap = sim.run(t_end)
    ref = reference.run(ps.x, ps.volume, 1.2, 340.0, "cubic", 1.3 * 0.25, sim.dt, sim.n_steps, box=box.period(),
                        zones=zones, correction=correction)
    assert sim.n_steps >= 25
    inside = (ps.x[:, 0] > 0.5) & (ps.x[:, 0] < 6.0)
    assert np.max(np.abs(ref["p"][inside])) > 10.0           # the left wave has entered
    np.testing.assert_allclose(snap.drho, ref["drho"], rtol=0, atol=1e-10 * 100.0 / 340.0**2)
    np.testing.assert_allclose(snap.u, ref["u"], rtol=0, atol=1e-10 * 100.0 / (1.2 * 340.0))


# -- walls: 1D and 2D --------------------------------------------------------------------------------


WALL_CASES = [
    ("rigid", 40.0, dict()),
    ("release", 40.25, dict(correction="kgc")),
    ("rigid", 40.25, dict(correction="kgc", diffusion=0.1, diffusion_form="molteni")),
    ("release", 40.0, dict(formulation="linear", diffusion=0.1, diffusion_form="molteni")),
    # Antuono's term next to a wall: the ghosts take their partners' G mirrored (the image of the field),
    # in the reference as in Simulation (the 1D stack evaluated a ghost's G from its own cut neighbourhood
    # and differed at the 1e-5 level: the strict xfail this case was)
    ("rigid", 40.25, dict(correction="kgc", diffusion=0.1)),
    ("release", 40.0, dict(diffusion=0.1)),
]
#: walls' ghosts follow the particles: the CSR holds them, the band too (in its order), the search as well (the
#: paper's weights only: it refuses the options); the lattice cannot (they are not on it)
WALL_RUNS = ([pytest.param(*case, "csr", id=f"csr-{k}") for k, case in enumerate(WALL_CASES)]
             + [pytest.param(*case, "band", id=f"band-{k}") for k, case in enumerate(WALL_CASES)]
             + [pytest.param(*case, "search", id=f"search-{k}") for k, case in enumerate(WALL_CASES) if not case[2]])


@pytest.mark.parametrize("kind, position, options, structure", WALL_RUNS)
def test_float64_wall_reflection_matches_reference(kind, position, options, structure, device):
    """A driven wave reflected by a rigid or release wall (on a particle or half-way between two):
    Simulation's ghosts at d = 1 = the reference's images to round-off, the reflection well under way."""
    from warp_acoustics import Medium
    from warp_acoustics.model.boundaries import Boundaries, Wall
    from warp_acoustics.model.sources import left_zone

    medium = Medium(340.0, 1.0)
    zone = left_zone(-10.0, 0.0, 50.0, 50.0)
    ps = tube(-10.0, 41.0, DX)
    wall = Wall(kind, position, "high")
    cfg = config(structure, dx=DX, cfl=CFL, h_ratio=1.3, kernel="cubic", device=device, **options)
    t_end = 0.16                                              # the front reaches the wall at 0.118 s
    sim = Simulation(ps, medium, cfg, zones=[zone], walls=[wall])
    assert sim.structure.kind == kind_of(structure) and sim.n_all > sim.particles.n   # the ghosts are there
    snap = sim.run(t_end)                                      # the real particles the wall keeps
    ref = as_1d(run_configured(as_reference_input(ps, [zone]), medium, cfg, t_end,
                               boundaries=Boundaries(walls=(wall,))))
    near = ref[0] > 35.0                                       # the reflection adds to the incident wave
    assert max(np.abs(ref[2][near]).max(), 340.0 * np.abs(ref[3][near]).max()) > 65.0
    got = as_1d(dict(x=snap.x, drho=snap.drho, p=snap.p, u=snap.u))
    assert_close(got, ref, (50.0 / 340.0**2, 50.0, 50.0 / 340.0), rel=1e-10)


def _room(kinds, jitter=0.0):
    """A 2D room [0, 1.2] x [0, 0.9] m of cell-centred particles (dx 0.05 m) closed by four walls."""
    from warp_acoustics.model.boundaries import Wall
    from warp_acoustics.model.geometry import Box, ParticleSet

    dx, counts = 0.05, (24, 18)
    lengths = [n * dx for n in counts]
    axes = [(np.arange(n) + 0.5) * dx for n in counts]
    x = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    x = x + np.random.default_rng(8).uniform(-jitter, jitter, x.shape) * dx
    ps = ParticleSet(x, np.full(x.shape[0], dx * dx), Box((0.0, 0.0), tuple(lengths), (False, False)), None, dx)
    walls = [Wall(kinds[0], 0.0, "low", 0), Wall(kinds[1], lengths[0], "high", 0), Wall(kinds[2], 0.0, "low", 1),
             Wall(kinds[3], lengths[1], "high", 1)]
    return ps, walls


@pytest.mark.parametrize("kinds, correction, diffusion", [
    (("rigid",) * 4, "kgc", 0.0),
    (("rigid", "release", "release", "rigid"), "none", 0.1),
    (("release", "rigid", "rigid", "release"), "kgc", 0.1),
])
def test_float64_2d_room_with_walls_matches_reference(kinds, correction, diffusion, device):
    """A 2D room closed by rigid and release walls (corners: ghosts of ghosts), a source inside:
    the d-dimensional solver = the reference's walls to round-off."""
    from warp_acoustics.model.point_sources import PointSource
    from warp_acoustics.model.config import Medium
    from warp_acoustics.solver.simulation import Simulation
    from warp_acoustics.solver import reference

    ps, walls = _room(kinds)
    rng = np.random.default_rng(1)
    drho0 = 1e-4 * rng.standard_normal(ps.n)
    src = [PointSource((0.4, 0.5), 1e-3, "ricker", 400.0, 2e-3)]
    cfg = SolverConfig(dx=0.05, h_ratio=1.3, cfl=0.8, correction=correction, formulation="paper",
                       diffusion=diffusion, device=device, check_interval=10, structure="csr")
    sim = Simulation(ps, Medium(340.0, 1.2), cfg, walls=walls, sources=src, source_h_ratio=2.0)
    snap = sim.run(30 * 0.8 * 1.3 * 0.05 / 340.0, initial=(drho0, np.zeros((ps.n, 2))))
    ref = reference.run(ps.x, ps.volume, 1.2, 340.0, "cubic", 1.3 * 0.05, sim.dt, sim.n_steps, walls=walls,
                        initial=(drho0, np.zeros((ps.n, 2))), sources=src, h_source=0.1, correction=correction,
                        diffusion=diffusion)
    assert sim.n_steps == 30
    scale = np.abs(ref["drho"]).max()
    np.testing.assert_allclose(snap.drho, ref["drho"], rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(snap.u, ref["u"], rtol=0, atol=1e-11 * np.abs(ref["u"]).max())
    edge = (ps.x.min(axis=1) < 0.1) | (ps.x[:, 0] > 1.1) | (ps.x[:, 1] > 0.8)
    assert np.abs(ref["drho"][edge] - drho0[edge]).max() > 0.1 * scale     # the walls' rows moved too
