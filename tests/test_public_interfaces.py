"""The package's parts talk to Simulation through its public interface.

The rule (issue 21): no module but solver/simulation.py reads or writes a private attribute of a
Simulation (``sim._x``), and no module but its own one of the Simulation's parts (PARTS: the device
state, the step, the boundaries' and the probes' share of it); a caller that steps it itself (parallel/ranks.py) uses its public
methods (``schedule``, ``start``, ``step``, ``energy`` over ``owned``, ``work``, ``keep_good``,
``good_snapshot``, ``check_resume``, ``load_state``, ``run_info``, ``slab``). The scan below
reads every module's syntax tree for ``<expression>._<name>`` where ``_name`` is one of
Simulation's (or a part's) private attributes or methods (found in its module's own tree: every
``self._name`` it sets and every private name its class defines), ``self._name`` excluded
(a class's own attributes). The stepping test checks that what a caller that steps it
itself does through that interface is what ``run`` does, to the bit, and that ``energy``
over ``owned`` ranges adds up to the plain-NumPy energy of the snapshot.
"""

import ast
from pathlib import Path

import numpy as np
import pytest

from warp_acoustics.model.geometry import box_lattice, cube
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.solver.simulation import Simulation

PACKAGE = Path(__file__).resolve().parents[1] / "warp_acoustics"


#: the Simulation and its parts: (module, class) — each one's private names are its module's alone
PARTS = (("solver/simulation.py", "Simulation"), ("solver/state_arrays.py", "StateArrays"),
         ("solver/stepper.py", "Stepper"), ("solver/boundary_step.py", "BoundaryStep"),
         ("solver/probe_recorder.py", "ProbeRecorder"))


def _private_names(module: str = "solver/simulation.py", name: str = "Simulation") -> set:
    """The class ``name``'s private attributes and methods, from ``module``'s syntax tree."""
    tree = ast.parse((PACKAGE / module).read_text())
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == name)
    names = set()
    for node in ast.walk(cls):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id == "self":
            names.add(node.attr)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return {n for n in names if n.startswith("_") and not n.startswith("__")}


def reach_ins(source: str, private: set) -> list:
    """(line, expression) of every ``x._name`` in ``source`` with ``_name`` in ``private``, ``self._name`` excepted."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Attribute) and node.attr in private:
            if isinstance(node.value, ast.Name) and node.value.id == "self":
                continue
            out.append((node.lineno, ast.unparse(node)))
    return sorted(out)


def test_the_scan_finds_a_reach_in_and_passes_a_class_s_own_attributes():
    private = _private_names()
    assert {"_share", "_start", "_n_all", "_probe_table", "_allocate", "_energy_kernel"} <= private
    assert not {"step", "energy", "schedule", "slab", "state", "stepper"} & private  # the public interface
    code = "def f(sim, dt):\n    sim.step(dt)\n    self._n_all = 0\n    return sim.local._n_all, sim._start(dt)\n"
    assert reach_ins(code, private) == [(4, "sim._start"), (4, "sim.local._n_all")]


def test_no_module_but_the_solver_and_its_parts_read_their_private_attributes():
    found = []
    for module, name in PARTS:
        private = _private_names(module, name)
        for path in sorted(PACKAGE.rglob("*.py")):
            if path == PACKAGE / module:
                continue
            found += [f"{path.relative_to(PACKAGE.parent)}:{line}: {expr} ({name}'s)"
                      for line, expr in reach_ins(path.read_text(), private)]
    assert not found, "private attributes read from outside their module:\n" + "\n".join(found)


def _simulation(device, sources=()):
    ps = box_lattice(cube(2, 2.0), 0.1)
    cfg = SolverConfig(dx=ps.dx, h_ratio=1.3, cfl=1.0, correction="kgc", formulation="linear", device=device,
                       check_interval=4)
    return Simulation(ps, Medium(340.0, 1.2), cfg, sources=sources)


def _initial(ps):
    r2 = np.sum(ps.x**2, axis=1)
    return 1e-3 * np.exp(-r2 / 0.1), np.zeros((ps.n, 2))


def test_a_caller_stepping_through_the_public_interface_runs_what_run_runs(device):
    src = [PointSource((-0.05, 0.05), 1e-3, "harmonic", 340.0)]
    whole = _simulation(device, src)
    initial = _initial(whole.particles)
    ref = whole.run(3e-3, initial=initial)
    sim = _simulation(device, src)
    dt, n_steps, interval, chunk = sim.schedule(3e-3)
    assert (dt, n_steps) == (whole.dt, whole.n_steps)
    sim.start(dt, initial)
    for _ in range(n_steps):
        sim.step(dt)
    snap = sim.snapshot(dt)
    assert snap.step == ref.step == n_steps
    for key in ("drho", "p", "u"):
        assert getattr(snap, key).tobytes() == getattr(ref, key).tobytes(), key
    assert sim.work() > 0.0  # the source did work on the field
    # the energy of the owned ranges adds up to the plain-NumPy energy of the snapshot
    m, v = sim.medium, sim.particles.volume
    e_numpy = float(np.sum(v * (0.5 * m.rho0 * np.sum(snap.u**2, axis=1) + snap.p**2 / (2 * m.rho0 * m.c0**2))))
    e_all, bad = sim.energy(dt)
    assert bad == 0
    assert e_all == pytest.approx(e_numpy, rel=1e-12)
    n, k = sim.particles.n, sim.particles.n // 3
    parts = []
    for owned in ((0, k), (k, n)):
        sim.owned = owned
        parts.append(sim.energy(dt)[0])
        lo, hi = owned
        e_part = float(np.sum(v[lo:hi] * (0.5 * m.rho0 * np.sum(snap.u[lo:hi] ** 2, axis=1)
                                          + snap.p[lo:hi] ** 2 / (2 * m.rho0 * m.c0**2))))
        assert parts[-1] == pytest.approx(e_part, rel=1e-12)
    assert sum(parts) == pytest.approx(e_all, rel=1e-12)
    assert min(parts) > 0.0


def test_the_good_state_and_a_checkpoint_come_back_through_the_public_interface(device):
    sim = _simulation(device)
    initial = _initial(sim.particles)
    dt, n_steps, interval, chunk = sim.schedule(3e-3)
    sim.start(dt, initial)
    for _ in range(4):
        sim.step(dt)
    kept = sim.snapshot(dt)
    sim.keep_good()
    sim.run_info = {"done": 4, "n_steps": n_steps, "dt": dt, "interval": interval, "chunk_steps": chunk,
                    "e0": sim.energy(dt)[0]}
    state = sim.checkpoint_state()
    for _ in range(3):
        sim.step(dt)
    later = sim.snapshot(dt)
    good = sim.good_snapshot(dt)
    assert good.step == 4 and good.drho.tobytes() == kept.drho.tobytes() and good.u.tobytes() == kept.u.tobytes()
    other = _simulation(device)
    other.schedule(3e-3)
    step, e0 = other.load_state(other.check_resume(state, dt, n_steps, interval, chunk))
    assert (step, e0) == (4, sim.run_info["e0"])
    for _ in range(3):
        other.step(dt)
    assert other.snapshot(dt).drho.tobytes() == later.drho.tobytes()
