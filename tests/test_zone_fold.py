"""Driven zones folded into the drift and the kick (solver/stepper.py, step_kernels' driven variants) give the
bits of the separate drive launches.

On a GPU the fold is always on (a step there at small N costs its launches); on the CPU it is off
(each particle's map read costs more there than two launches save); these tests force it on and off
(stepper.FOLD_ZONES) to compare the two paths on every device: 1D and 2D, the paper's rates and the
linearised ones, the band and the CSR.
"""

import numpy as np
import pytest

from conftest import DEVICES
from warp_acoustics.model.config import Medium, SolverConfig
from warp_acoustics.model.geometry import Box, box_lattice, tube
from warp_acoustics.model.sources import left_zone
from warp_acoustics.solver import stepper
from warp_acoustics.solver.simulation import Simulation

CASES = [  # (dim, structure, formulation)
    (1, "band", "paper"), (1, "band", "linear"), (1, "csr", "paper"), (2, "csr", "linear"), (2, "csr", "paper"),
]


def _run(dim, structure, formulation, device, fold, monkeypatch):
    monkeypatch.setattr(stepper, "FOLD_ZONES", fold)
    dx = 0.25
    if dim == 1:
        ps = tube(-4.0, 16.0, dx)
    else:
        ps = box_lattice(Box((-4.0, 0.0), (16.0, 2.0), (False, True)), dx)
    extra = dict(correction="kgc", h_ratio=1.3) if dim == 2 else {}
    cfg = SolverConfig(dx=dx, structure=structure, formulation=formulation, device=device, check_interval=10,
                       **extra)
    sim = Simulation(ps, Medium(340.0, 1.2), cfg, zones=[left_zone(-4.0, 0.0, 10.0, 40.0)])
    folded = sim.stepper.zone_arrays is not None
    snap = sim.run(40 * cfg.cfl * sim.h / 340.0)
    return folded, snap


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("dim, structure, formulation", CASES)
def test_folded_zones_give_the_separate_launches_bits(dim, structure, formulation, device, monkeypatch):
    folded, a = _run(dim, structure, formulation, device, True, monkeypatch)
    kept, b = _run(dim, structure, formulation, device, False, monkeypatch)
    assert folded and not kept
    assert np.abs(a.p).max() > 1.0  # the wave has entered the domain
    np.testing.assert_array_equal(a.p, b.p)
    np.testing.assert_array_equal(a.u, b.u)


@pytest.mark.parametrize("device", DEVICES)
def test_by_default_the_zones_are_folded_on_a_gpu_only(device, monkeypatch):
    folded, _ = _run(1, "band", "paper", device, None, monkeypatch)
    assert folded == device.startswith("cuda")
