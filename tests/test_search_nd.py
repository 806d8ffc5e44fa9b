"""The per-call search in the d-dimensional solver (``update="every_step"``, structures/search.py).

The search finds the same pairs as the CSR and evaluates the same weights from the
same positions, in every call: runs with it equal the CSR's (update once) to round-off
(the sums run in another order, the images' displacements are rounded another way), in
d = 1, 2, 3, on periodic, open and mixed boxes, with jitter, walls' ghosts, a layer and
several media. At d = 1 it equals the NumPy reference's run (warp_acoustics.solver.reference: the
same pairs and weights, round-off apart). In float32 it searches in float32 geometry: far
from the origin it loses the accuracy that the float64 geometry of ``update once`` keeps.
"""

import json
import math

import numpy as np
import pytest

from warp_acoustics.model.boundaries import Layer, Wall
from warp_acoustics.errors import ConfigError
from warp_acoustics.solver import reference
from warp_acoustics.model.geometry import Box, box_lattice, tube
from warp_acoustics.scenes.result import structure_metrics
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.model.sources import left_zone
from warp_acoustics.solver.zone_kernels import TransparentZone

C0, RHO0 = 340.0, 1.2
STEPS = 30
LAM = 2.0
OMEGA = 2 * math.pi * C0 / LAM


def rel(a, b) -> float:
    """max |a - b| / max |b|."""
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def random_state(n, dim, seed=7):
    rng = np.random.default_rng(seed)
    return 1e-3 * rng.standard_normal(n), 1e-1 * rng.standard_normal((n, dim))


def run_nd(ps, method, steps=STEPS, initial=None, **kw):
    cfg = SolverConfig(**{**dict(dx=ps.dx, h_ratio=1.3, cfl=0.9, check_interval=10), **method})
    sim = Simulation(ps, Medium(C0, RHO0), cfg, **kw)
    snap = sim.run(steps * cfg.cfl * cfg.h_ratio * ps.dx / C0,
                   initial=random_state(ps.n, ps.dim) if initial is None else initial)
    return sim, snap


# (d, lengths, periodic per axis, jitter): open, periodic, mixed; exact lattices and jittered sets
SETS = [(1, (3.0,), (False,), 0.0),
        (1, (3.0,), (True,), 0.2),
        (2, (1.2, 1.0), (True, False), 0.2),
        (3, (0.8, 0.8, 0.8), (True, True, True), 0.1)]


def particle_set(dim, lengths, periodic, jitter, dx=0.1):
    ps = box_lattice(Box((0.0,) * dim, tuple(lengths), tuple(periodic)), dx, jitter=jitter, seed=3)
    if jitter > 0.0:  # unequal volumes too, so that a V_i in place of a V_j shows
        ps.volume = ps.volume * np.random.default_rng(1).uniform(0.8, 1.2, ps.n)
    return ps


@pytest.mark.parametrize("search", ["hashgrid", "allpairs"])
@pytest.mark.parametrize("dim, lengths, periodic, jitter", SETS,
                         ids=[f"{d}d-{''.join('p' if p else 'o' for p in per)}-j{j}" for d, _, per, j in SETS])
def test_every_step_equals_the_csr_to_round_off(dim, lengths, periodic, jitter, search):
    ps = particle_set(dim, lengths, periodic, jitter)
    csr, once = run_nd(ps, dict(structure="csr", search=search))
    sim, every = run_nd(ps, dict(update="every_step", search=search))
    assert sim.structure.kind == "search" and sim.structure.search == search
    assert np.array_equal(sim.neighbour_counts, csr.neighbour_counts)  # the same pairs
    assert np.max(np.abs(once.drho - random_state(ps.n, dim)[0])) > 1e-4  # the state moved
    print(f"largest relative difference to the CSR: p {rel(every.p, once.p):.3g}, u {rel(every.u, once.u):.3g}")
    assert rel(every.p, once.p) <= 1e-12 and rel(every.u, once.u) <= 1e-12


def test_every_step_with_walls_a_layer_and_several_media_equals_the_csr():
    """The walls' ghosts are in the searched set (rows never evaluated), the PML loops over the search,
    and with several media the weights carry V_j (no ρ0)."""
    ps = box_lattice(Box((0.0, 0.0), (2.0, 1.0), (False, True)), 0.1)
    kw = dict(walls=[Wall("rigid", -0.05, "low")], layers=[Layer(1.6, 0.4, "high")], absorber="pml",
              regions=[(Medium(1500.0, 1000.0), lambda x: x[:, 0] > 0.8)], interface_form="riemann")
    csr, once = run_nd(ps, dict(structure="csr"), **kw)
    sim, every = run_nd(ps, dict(update="every_step"), **kw)
    assert sim.structure.kind == "search" and sim.n_all > ps.n  # ghosts appended
    assert np.array_equal(sim.neighbour_counts, csr.neighbour_counts)
    assert rel(every.p, once.p) <= 1e-12 and rel(every.u, once.u) <= 1e-12


def test_every_step_with_a_transparent_zone_a_point_source_and_a_damping_layer_equals_the_csr():
    ps = box_lattice(Box((-1.0,), (6.0,), (False,)), 0.05)
    kw = dict(zones=[TransparentZone(left_zone(-1.0, 0.0, 10.0, OMEGA))], layers=[Layer(5.0, 1.0, "high")],
              absorber="damping", sources=[PointSource((2.5,), 1e-2, "ricker", 200.0, 6e-3)])
    rest = (np.zeros(ps.n), np.zeros((ps.n, 1)))
    _, once = run_nd(ps, dict(structure="csr"), steps=200, initial=rest, **kw)
    sim, every = run_nd(ps, dict(update="every_step"), steps=200, initial=rest, **kw)
    assert sim.structure.kind == "search" and np.max(np.abs(once.p)) > 5.0
    assert rel(every.p, once.p) <= 1e-12 and rel(every.u, once.u) <= 1e-12


@pytest.mark.parametrize("search", ["hashgrid", "allpairs"])
def test_moved_positions_and_refresh_give_the_neighbours_of_the_moved_set(search):
    """What moving particles will do: write the device positions, rebuild the grid, and the loop finds the
    neighbours of the new positions (those a search built on them finds)."""
    import warp as wp

    from warp_acoustics.physics.kernels import get_kernel
    from warp_acoustics.structures.search import build_search

    ps = particle_set(2, (1.2, 1.0), (True, False), 0.2)
    kernel, h, box = get_kernel("cubic"), 0.13, ps.box
    args = (ps.volume, box.period(), box.lo, box.hi, kernel, h, wp.float64, "cpu")
    st = build_search(ps.x, *args, search=search)
    moved = ps.x.copy()
    moved[:, 1] = 0.1 + 0.7 * moved[:, 1]  # squeezed across the open axis: more neighbours
    fresh = build_search(moved, *args, search=search)
    assert fresh.counts.sum() > 1.2 * st.counts.sum()
    pts = np.zeros((ps.n, 3))
    pts[:, :2] = moved
    st.arrays.points.assign(wp.array(pts, dtype=wp.vec3d))
    st.refresh()
    assert np.array_equal(st.count_neighbours(), fresh.counts)


# -- d = 1: the NumPy reference's run ------------------------------------------------------------

@pytest.mark.parametrize("search", ["hashgrid", "allpairs"])
def test_every_step_at_d1_is_the_reference_run(search):
    """A driven zone feeding a wave into an open line: the same pairs, weights and zone, round-off apart."""
    dx, zones = 0.05, [left_zone(-1.0, 0.0, 10.0, OMEGA)]
    ps = tube(-1.0, 5.0, dx)
    nd = Simulation(ps, Medium(C0, RHO0), SolverConfig(dx=dx, update="every_step", search=search), zones=zones)
    assert nd.structure.kind == "search"
    snap = nd.run(4.5 / C0)
    ref = reference.run(ps.x, ps.volume, RHO0, C0, "cubic", 2.0 * dx, nd.dt, nd.n_steps, zones=zones)
    assert np.max(np.abs(ref["p"])) > 5.0  # the wave came in
    print(f"largest relative difference to the reference: p {rel(snap.p, ref['p']):.3g}, u {rel(snap.u, ref['u']):.3g}")
    assert rel(snap.p, ref["p"]) <= 1e-12 and rel(snap.u, ref["u"]) <= 1e-12


def test_float32_every_step_far_from_the_origin_loses_accuracy():
    """dx = 0.2 m at 1e5 m: float32 spaces numbers 2^-7 m apart, 4 % of dx. The search measures the
    distances in the float32 positions and misplaces the particles (hashgrid and allpairs alike: the loss
    is the geometry's, not the search's); update once searches in float64 and keeps the accuracy."""
    dx = 0.2

    def run(offset, precision, update, search="hashgrid"):
        method = dict(dx=dx, h_ratio=2.0, cfl=1.0, precision=precision, update=update, search=search,
                      structure="csr" if update == "once" else "auto")
        ps = box_lattice(Box((offset,), (offset + 40.0,), (False,)), dx)
        x = ps.x[:, 0] - offset
        init = (1e-3 * np.exp(-((x - 20.0) / 2.0) ** 2), np.zeros((ps.n, 1)))
        return Simulation(ps, Medium(C0, RHO0), SolverConfig(**method)).run(10.0 / C0, initial=init).p

    ref = run(0.0, "float64", "once")

    def dev(p):
        return float(np.sqrt(np.mean((p - ref) ** 2)) / np.max(np.abs(ref)))

    far = run(1e5, "float32", "every_step")
    assert dev(run(0.0, "float32", "every_step")) < 1e-4
    assert dev(run(1e5, "float32", "once")) < 1e-4
    assert dev(far) > 1e-3
    all_pairs = run(1e5, "float32", "every_step", search="allpairs")
    assert float(np.sqrt(np.mean((far - all_pairs) ** 2)) / np.max(np.abs(ref))) < 1e-2 * dev(far)  # the same loss


# -- what it refuses, and what metrics say -------------------------------------------------------

def one_line(e):
    return "\n" not in str(e.value)


@pytest.mark.parametrize("structure", ["lattice", "csr", "band"])
def test_every_step_refuses_the_structures_that_store_neighbours_found_once(structure):
    ps = box_lattice(Box((0.0,), (3.0,), (True,)), 0.1)
    with pytest.raises(ConfigError) as e:
        Simulation(ps, Medium(C0, RHO0), SolverConfig(dx=0.1, h_ratio=1.3, update="every_step",
                                                        structure=structure))
    assert e.value.parameter == "update" and "structure auto" in str(e.value) and one_line(e)


@pytest.mark.parametrize("option", [dict(correction="kgc"), dict(formulation="linear"), dict(diffusion=0.1)],
                         ids=["kgc", "linear", "diffusion"])
def test_every_step_refuses_the_options_that_precompute_weights(option):
    ps = box_lattice(Box((0.0, 0.0), (1.0, 1.0), (True, True)), 0.1)
    with pytest.raises(ConfigError) as e:
        Simulation(ps, Medium(C0, RHO0), SolverConfig(dx=0.1, h_ratio=1.3, cfl=0.5, update="every_step",
                                                        **option))
    assert e.value.parameter == "update" and "update='once'" in str(e.value) and one_line(e)


@pytest.mark.parametrize("search", ["hashgrid", "allpairs"])
def test_a_2d_scene_with_every_step_reports_the_search_and_the_csr_runs_result(search, tmp_path):
    from scenarios import periodic_pulse

    def metrics(argv, out):
        argv = ["--dim", "2", "--box", "2.4", "--sigma", "0.3", "--dx", "0.1", "--t-end", "5e-4", "--quiet",
                "--no-figures", "--correction", "none", "--formulation", "paper", "--search", search,
                "--out", str(tmp_path / out)] + argv
        assert periodic_pulse.main(argv) == 0
        return json.loads((tmp_path / out / "metrics.json").read_text())

    every = metrics(["--update", "every_step"], "every")
    csr = metrics(["--structure", "csr"], "csr")
    assert (every["structure"], every["search"], every["config"]["update"]) == ("search", search, "every_step")
    assert csr["structure"] == "csr"
    assert every["rms_error_rel"] == pytest.approx(csr["rms_error_rel"], rel=1e-9)
    assert structure_metrics("search", SolverConfig(search=search)) == {"structure": "search", "search": search}
