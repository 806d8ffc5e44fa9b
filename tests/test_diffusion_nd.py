"""Density diffusion (δ-SPH, both forms) in the d-dimensional solver.

Yardsticks: the plain-NumPy pair sums of warp_acoustics.solver.reference (independent of the kernels and the
structures), a closed room against the periodic box of its images, the decay per step of a
lattice mode, which follows from the scheme's two-term recurrence and a symbol summed here,
and the leapfrog limit with diffusion confirmed by runs just below and just above it.
"""

import itertools

import numpy as np
import pytest

from reference_sets import random_set
from warp_acoustics.solver import reference
from warp_acoustics.physics import stability
from warp_acoustics.model.boundaries import Wall
from warp_acoustics.errors import ConfigError, SimulationDiverged
from warp_acoustics.model.geometry import Box, ParticleSet, box_lattice
from warp_acoustics.physics.kernels import get_kernel
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation

C0, RHO0 = 340.0, 1.2
CUBIC = get_kernel("cubic")

# (dim, structure, form, correction, periodic, jitter, source)
CASES = [
    (2, "lattice", "antuono", "none", (True, False), 0.0, False),
    (2, "lattice", "molteni", "kgc", (True, True), 0.0, True),
    (2, "csr", "antuono", "kgc", (True, False), 0.15, True),
    (2, "csr", "molteni", "none", (False, False), 0.1, False),
    (3, "lattice", "molteni", "none", (True, False, True), 0.0, False),
    (3, "lattice", "antuono", "kgc", (True, True, True), 0.0, False),
    (3, "csr", "antuono", "none", (True, False, True), 0.1, True),
]


@pytest.mark.parametrize("dim, structure, form, correction, periodic, jitter, with_source", CASES)
def test_warp_matches_the_numpy_reference_with_diffusion(device, dim, structure, form, correction, periodic, jitter,
                                                         with_source):
    box, ps, (drho0, u0), sources = random_set(dim, periodic, jitter, 3, with_source)
    dx = ps.dx
    common = dict(dx=dx, h_ratio=1.3, cfl=0.6, correction=correction, formulation="linear", device=device,
                  check_interval=4)
    sim = Simulation(ps, Medium(C0, RHO0), SolverConfig(diffusion=0.1, diffusion_form=form, structure=structure,
                                                          **common), sources=sources, source_h_ratio=2.0)
    assert sim.structure.kind == structure
    snap = sim.run(12 * 0.6 * 0.13 / C0, initial=(drho0, u0))
    kw = dict(box=box.period(), initial=(drho0, u0), sources=sources, h_source=2.0 * dx, correction=correction,
              formulation="linear")
    ref = reference.run(ps.x, ps.volume, RHO0, C0, "cubic", 0.13, sim.dt, sim.n_steps, diffusion=0.1,
                           diffusion_form=form, **kw)
    plain = reference.run(ps.x, ps.volume, RHO0, C0, "cubic", 0.13, sim.dt, sim.n_steps, **kw)
    scale = np.abs(ref["drho"]).max()
    assert sim.n_steps == 12
    np.testing.assert_allclose(snap.drho, ref["drho"], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(snap.u, ref["u"], rtol=0, atol=1e-12 * np.abs(ref["u"]).max())
    # the diffusion changed the result far beyond that tolerance
    assert np.abs(ref["drho"] - plain["drho"]).max() > 1e-2 * scale


def _cell_lattice(lo, counts, dx, periodic=False):
    """Particles at cell centres lo + (i + 1/2) dx: a wall on each face lies half-way between two planes."""
    axes = [lo[a] + (np.arange(counts[a]) + 0.5) * dx for a in range(len(counts))]
    x = np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    hi = tuple(lo[a] + counts[a] * dx for a in range(len(counts)))
    return ParticleSet(x, np.full(x.shape[0], dx ** len(counts)), Box(tuple(lo), hi, (periodic,) * len(counts)),
                       None, dx)


@pytest.mark.parametrize("kind, form, correction", [("rigid", "antuono", "none"), ("release", "antuono", "kgc"),
                                                    ("rigid", "molteni", "kgc")])
def test_a_closed_room_with_diffusion_is_the_periodic_box_of_its_images(kind, form, correction):
    """Walls' ghosts carry the mirrored δρ and G: the room equals the NumPy reference on the doubled box."""
    dx, counts = 0.05, (10, 7)
    lengths = [n * dx for n in counts]
    room = _cell_lattice([0.0, 0.0], counts, dx)
    doubled = _cell_lattice([-a for a in lengths], [2 * n for n in counts], dx, periodic=True)
    walls = [Wall(kind, 0.0, "low", a) for a in range(2)] + [Wall(kind, lengths[a], "high", a) for a in range(2)]
    rng = np.random.default_rng(7)
    drho_room = 1e-4 * rng.standard_normal(room.n)
    # the image field on the doubled box: even (rigid) or odd (release) through each wall plane
    key = lambda x: [tuple(v) for v in np.floor(x / dx).astype(np.int64)]  # noqa: E731
    where = {k: i for i, k in enumerate(key(room.x))}
    src = [where[tuple(np.where(c < 0, -c - 1, c))] for c in np.floor(doubled.x / dx).astype(np.int64)]
    flips = (doubled.x < 0).sum(axis=1)
    drho_doubled = drho_room[src] * ((-1.0) ** flips if kind == "release" else 1.0)
    cfg = SolverConfig(dx=dx, h_ratio=1.3, correction=correction, formulation="linear", cfl=0.6, diffusion=0.2,
                       diffusion_form=form)
    sim = Simulation(room, Medium(C0, RHO0), cfg, walls=walls)
    snap = sim.run(20 * 0.6 * 1.3 * dx / C0, initial=(drho_room, np.zeros((room.n, 2))))
    ref = reference.run(doubled.x, doubled.volume, RHO0, C0, "cubic", 1.3 * dx, sim.dt, sim.n_steps,
                           box=doubled.box.period(), initial=(drho_doubled, np.zeros((doubled.n, 2))),
                           correction=correction, formulation="linear", diffusion=0.2, diffusion_form=form)
    mine = np.array([where[k] for k in key(doubled.x[doubled.x.min(axis=1) > 0])])
    inside = doubled.x.min(axis=1) > 0
    scale = np.abs(ref["drho"]).max()
    assert sim.n_steps == 20
    np.testing.assert_allclose(snap.drho[mine], ref["drho"][inside], rtol=0, atol=1e-12 * scale)
    assert np.abs(ref["drho"][inside] - drho_room[mine]).max() > 0.1 * scale  # the state moved


def _molteni_symbol(kernel, h, dx, dim, k):
    """Σ_j 2 (cos k·x_ji - 1) V (x_ji · ∇_i W_ij) / r_ij^2 over the lattice neighbours (1/m^2), summed here."""
    m = int(np.ceil(kernel.support * h / dx))
    total = 0.0
    for o in itertools.product(range(-m, m + 1), repeat=dim):
        xji = np.array(o, dtype=float) * dx
        r = np.linalg.norm(xji)
        if r == 0.0 or r >= kernel.support * h:
            continue
        grad = kernel.dw_dr(r, h, dim=dim) * (-xji) / r            # ∇_i W_ij, x_i - x_j = -x_ji
        total += 2.0 * (np.cos(k @ xji) - 1.0) * dx**dim * (xji @ grad) / r**2
    return total


@pytest.mark.parametrize("mode", [(1, 0), (2, 1), (3, 3)])
def test_a_lattice_mode_decays_per_step_as_the_molteni_symbol_says(mode):
    """On the periodic lattice the Fourier coefficient c_n of δρ at k obeys c_{n+2} = p c_{n+1} + q c_n
    (linear rates: only u along g(k) couples), with -q = det = 1 + ν dt μ(k): fitted from the run, it gives
    the diffusion's decay per step, against μ summed from the kernel here and stability.diffusion_symbol_nd."""
    dx, n, h, delta = 0.05, 16, 1.3 * 0.05, 0.2
    box = Box((0.0, 0.0), (n * dx, n * dx), (True, True))
    ps = box_lattice(box, dx)
    k = 2 * np.pi * np.array(mode) / (n * dx)
    cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=1.0, formulation="linear", diffusion=delta, diffusion_form="molteni",
                       check_interval=1, graph=False, structure="lattice")
    sim = Simulation(ps, Medium(C0, RHO0), cfg)
    phase = np.exp(-1j * ps.x @ k)
    series = []
    n_steps = 40
    sim.run(n_steps * 1.0 * h / C0, initial=(1e-3 * np.cos(ps.x @ k), np.zeros((ps.n, 2))),
            on_check=lambda done, total: series.append((done, np.sum(sim.snapshot(sim.dt).drho * phase))))
    every = np.diff([d for d, _ in series])
    assert len(series) >= 8 and np.all(every == every[0])  # samples every s steps: det^s between them
    c = np.array([v for _, v in series])
    rows = np.stack([c[1:-1], c[:-2]], axis=1)
    (p, q), *_ = np.linalg.lstsq(rows, c[2:], rcond=None)
    nu = delta * h * C0
    mu = _molteni_symbol(CUBIC, h, dx, 2, k)
    per_step = 1.0 + nu * sim.dt * mu
    assert per_step < 1.0 - 1e-3  # the mode decays measurably per step
    expected = per_step ** int(every[0])
    assert abs(-q.real - expected) < 1e-9
    assert abs(q.imag) < 1e-9
    # the symbol the stability analysis uses is this sum (dx = 1, V = 1: μ dx^2)
    assert abs(stability.diffusion_symbol_nd(CUBIC, 1.3, 2, k * dx, "molteni") - mu * dx**2) < 1e-12 * abs(mu * dx**2)


@pytest.mark.parametrize("delta, form", [(0.1, "molteni"), (0.6, "antuono")])
def test_the_predicted_2d_limit_with_diffusion_holds_just_below_and_fails_just_above(delta, form):
    """δ = 0.1: the wave's limit lowered by the damping; δ = 0.6: the diffusion's own limit (b >= -2)."""
    limit = stability.max_stable_cfl(CUBIC, 1.3, 2, "none", delta, form)
    assert limit < 0.95 * stability.max_stable_cfl(CUBIC, 1.3, 2)  # the diffusion sets it
    dx = 0.05
    ps = box_lattice(Box((0.0, 0.0), (32 * dx, 32 * dx), (True, True)), dx)
    drho0 = 1e-3 * np.random.default_rng(1).standard_normal(ps.n)  # every lattice mode
    runs = {}
    for f in (0.99, 1.01):
        cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=f * limit, formulation="linear", diffusion=delta,
                           diffusion_form=form, allow_unstable=True, check_interval=20, structure="lattice")
        sim = Simulation(ps, Medium(C0, RHO0), cfg)
        t_end = 1500 * f * limit * 1.3 * dx / C0
        try:
            sim.run(t_end, initial=(drho0, np.zeros((ps.n, 2))))
            runs[f] = (None, sim.energy(sim.dt)[0] / sim.initial_energy)
        except SimulationDiverged as e:
            runs[f] = (e, None)
    assert runs[0.99][0] is None and runs[0.99][1] < 1.0  # bounded, and the diffusion took energy out
    assert isinstance(runs[1.01][0], SimulationDiverged)


def test_an_unstable_2d_diffusion_is_refused_naming_diffusion_and_the_allowed_range():
    dx = 0.05
    ps = box_lattice(Box((0.0, 0.0), (16 * dx, 16 * dx), (True, True)), dx)
    cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=1.0, formulation="linear", diffusion=1.0, diffusion_form="molteni")
    with pytest.raises(ConfigError) as e:
        Simulation(ps, Medium(C0, RHO0), cfg)
    assert e.value.parameter == "diffusion"
    assert "2D" in e.value.message and "0 <= diffusion <= " in e.value.message
    allowed = float(e.value.message.rsplit("<= ", 1)[1])
    # the stated bound: just below it runs, just above it is refused (1D SolverConfig.validate's contract)
    Simulation(ps, Medium(C0, RHO0), SolverConfig(**{**cfg.as_dict(), "diffusion": 0.99 * allowed}))
    with pytest.raises(ConfigError):
        Simulation(ps, Medium(C0, RHO0), SolverConfig(**{**cfg.as_dict(), "diffusion": 1.02 * allowed}))
    # above the limit without diffusion the CFL is what is named
    with pytest.raises(ConfigError) as e:
        Simulation(ps, Medium(C0, RHO0), SolverConfig(**{**cfg.as_dict(), "cfl": 1.9, "diffusion": 0.01}))
    assert e.value.parameter == "cfl"


def test_diffusion_with_several_media_is_refused_with_the_reason():
    dx = 0.05
    ps = box_lattice(Box((0.0, 0.0), (16 * dx, 16 * dx), (True, True)), dx)
    cfg = SolverConfig(dx=dx, h_ratio=1.3, cfl=1.0, formulation="linear", diffusion=0.05)
    with pytest.raises(ConfigError) as e:
        Simulation(ps, Medium(C0, RHO0), cfg, regions=[(Medium(1500.0, 1000.0), lambda x: x[:, 0] > 0.4)])
    assert e.value.parameter == "regions" and "interface" in e.value.message
