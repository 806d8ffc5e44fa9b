"""The run-size and resolution checks made before anything large is allocated (solver/memory.py,
model/resolution.py): the device estimate against the arrays a Simulation really holds, the dx that
fits, and each waveform's half-peak frequency against its spectrum computed by FFT."""

from __future__ import annotations

import numpy as np
import pytest

from warp_acoustics import ConfigError, Medium, SolverConfig
from warp_acoustics.model.boundaries import Wall
from warp_acoustics.model.geometry import Box, box_lattice
from warp_acoustics.model.point_sources import PointSource, resolution_frequency_hz
from warp_acoustics.model.resolution import check_resolution
from warp_acoustics.solver import memory
from warp_acoustics.solver.simulation import Simulation

CASES = [  # (d, box side, dx, SolverConfig fields, walls)
    (1, 4.0, 0.01, dict(h_ratio=2.0), ()),                                          # band
    (2, 1.0, 0.02, dict(h_ratio=1.3, correction="kgc"), ()),                        # lattice
    (2, 1.0, 0.02, dict(h_ratio=1.3, correction="kgc", structure="csr"), ()),       # csr
    (2, 1.0, 0.02, dict(h_ratio=1.3, diffusion=0.1, structure="csr"), ()),          # csr + diffusion
    (2, 1.0, 0.02, dict(h_ratio=1.3), (Wall("rigid", 0.0, "low", 0),)),             # csr + ghosts
    (3, 0.5, 0.05, dict(h_ratio=1.3, correction="kgc"), ()),                        # lattice
    (3, 0.5, 0.05, dict(h_ratio=1.3, structure="csr", precision="float32"), ()),    # csr, float32
]


@pytest.mark.parametrize("dim, side, dx, fields, walls", CASES)
def test_device_estimate_matches_the_arrays_a_simulation_holds(dim, side, dx, fields, walls):
    periodic = tuple(not (walls and a == 0) for a in range(dim))
    ps = box_lattice(Box((0.0,) * dim, (side,) * dim, periodic), dx)
    config = SolverConfig(dx=dx, cfl=0.5, **fields)
    sim = Simulation(ps, Medium(), config, walls=walls)
    ghosts = sim.boundary.ghost_x.shape[0] if sim.boundary is not None else 0
    est = memory.estimate(ps.n, dim, config, sim.structure.kind, n_ghosts=ghosts)
    held = est.device - est.parts["device set-up"]
    assert 0.9 <= held / sim.memory_bytes() <= 1.1, (held, sim.memory_bytes())


def test_refused_in_one_line_with_the_dx_that_fits():
    box = Box((0.0,) * 3, (1.0,) * 3, (True,) * 3)
    config = SolverConfig(dx=0.01, h_ratio=1.3, correction="kgc")
    n = memory.lattice_count(box, config.dx)
    assert n == box_lattice(Box((0.0,) * 3, (0.2,) * 3, (True,) * 3), 0.01).n * 125  # counted, not built
    est = memory.estimate(n, 3, config, "lattice")
    free = est.host // 10
    with pytest.raises(ConfigError) as e:
        memory.check(est, host_free=free)
    text = str(e.value)
    assert text.startswith("dx") and "\n" not in text and "GiB" in text
    fit = float(text.rsplit("dx >= ", 1)[1].split()[0])
    grown = memory.estimate(memory.lattice_count(box, fit * 1.01), 3, SolverConfig(dx=fit * 1.01, h_ratio=1.3,
                                                                                     correction="kgc"), "lattice")
    memory.check(grown, host_free=free)  # the dx it names fits
    assert fit > config.dx * 10 ** (1 / 3) * 0.95


@pytest.mark.parametrize("waveform", ["ricker", "gaussian"])
def test_half_peak_frequency_from_the_waveforms_spectrum(waveform):
    f0 = 100.0
    src = PointSource((0.0,), 1.0, waveform, f0, 0.5)
    dt = 1e-4
    t = np.arange(0.0, 1.0, dt)
    spec = np.abs(np.fft.rfft(src.q(t)))
    f = np.fft.rfftfreq(t.size, dt)
    above = f[spec >= 0.5 * spec.max()]
    assert resolution_frequency_hz(src) == pytest.approx(above.max(), abs=2.0 * (f[1] - f[0]))


def test_every_source_is_held_to_its_frequency_and_forcing_warns():
    tone = PointSource((0.0, 0.0), 1e-3, "harmonic", 343.0)
    assert check_resolution([tone], (), 343.0, 0.05) == []  # exactly 20 points per wavelength
    with pytest.raises(ConfigError, match=r"^dx: source 1 \(ricker"):
        check_resolution([tone, PointSource((0.0, 0.0), 1e-3, "ricker", 343.0, 0.01)], (), 343.0, 0.05)
    with pytest.raises(ConfigError, match="c0 = 200 m/s"):  # the slowest medium's
        check_resolution([tone], (), 200.0, 0.05)
    assert len(check_resolution([tone], (), 200.0, 0.05, allow=True)) == 1
