"""The tabulated 2D Green's function and the chunked, interruptible exact solutions (analytic.superpose).

The table is checked against the quadrature it replaces (analytic.superpose(method="direct"), the
pair-by-pair _green2d integral) on a few hundred points around clusters of sources like the ones the solver
injects through; the tolerance 1e-8 of the field's largest |p| is 10x the table's own target
(GREEN2D_RTOL = 1e-9 of its largest value), far below any scheme error, and far above the quadrature's
round-off. A wrong interpolation weight, a wrong node spacing or a front interpolated across breaks it.
"""

import os
import signal
import threading
import types

import numpy as np
import pytest

from warp_acoustics.physics import analytic as an
from warp_acoustics.model.point_sources import PointSource
from warp_acoustics.scenes import field_scene

RHO0, C0 = 1.2, 340.0
TOL = 1e-8


def cluster(src, n, spread, seed):
    """``n`` copies of ``src`` within ``spread`` m of it with positive weights summing to its amplitude."""
    rng = np.random.default_rng(seed)
    w = rng.uniform(0.5, 1.5, n)
    w /= w.sum()
    pos = np.asarray(src.position) + rng.uniform(-spread, spread, (n, 2))
    return [PointSource(tuple(p), src.amplitude * wi, src.waveform, src.frequency, src.delay, src.phase, src.ramp)
            for p, wi in zip(pos, w)]


SIGNALS = {
    "harmonic ramp": PointSource((-1.0, 0.0), 1e-3, "harmonic", 340.0, ramp=2.0),
    "harmonic abrupt": PointSource((-1.0, 0.0), 1e-3, "harmonic", 340.0, phase=0.7, ramp=0.0),
    "ricker": PointSource((-1.0, 0.0), 1e-3, "ricker", 300.0, delay=4e-3),
    "gaussian": PointSource((-1.0, 0.0), 1e-3, "gaussian", 200.0, delay=5e-3),
}


@pytest.mark.parametrize("name", sorted(SIGNALS))
def test_table_matches_the_quadrature_on_hundreds_of_points(name):
    src = SIGNALS[name]
    other = PointSource((1.0, 0.0), src.amplitude, src.waveform, src.frequency, src.delay, src.phase, src.ramp)
    sources = cluster(src, 12, 0.05, 1) + cluster(other, 12, 0.05, 2)
    rng = np.random.default_rng(3)
    t = 0.015
    pts = rng.uniform(-4.0, 4.0, (300, 2))
    pts = pts[np.min([np.linalg.norm(pts - s.position, axis=1) for s in (src, other)], axis=0) > 0.2]
    # points across the front (r = c0 t from the sources) too: the table must not interpolate over it
    ang = rng.uniform(0, 2 * np.pi, 60)
    front = np.asarray(src.position) + (C0 * t + rng.uniform(-0.05, 0.05, 60))[:, None] * np.c_[np.cos(ang), np.sin(ang)]
    pts = np.vstack([pts, front])
    direct = an.superpose(pts, sources, t, RHO0, C0, 2, method="direct")
    table = an.superpose(pts, sources, t, RHO0, C0, 2, method="table")
    scale = np.max(np.abs(direct))
    assert scale > 0.0
    assert np.max(np.abs(table - direct)) <= TOL * scale


def test_table_marks_an_abrupt_front_for_direct_quadrature():
    # g ~ 1/sqrt(t - r/c0) at the front of an abrupt start: no cubic converges there
    src = SIGNALS["harmonic abrupt"]
    tab = an.Green2DTable(src, 0.01, C0, 0.1, C0 * 0.01 * 1.01)
    assert tab.n_direct_cells > 0
    # nothing to mark where Q' is smooth: the front (3.4 m) and the ramp's end (1.4 m) out of range
    smooth = an.Green2DTable(SIGNALS["harmonic ramp"], 0.01, C0, 0.1, 1.2)
    assert smooth.n_direct_cells == 0


def test_auto_takes_the_quadrature_for_few_pairs():
    src = SIGNALS["ricker"]
    pts = np.array([[0.5, 0.3], [1.2, -0.7]])
    direct = an.superpose(pts, [src], 0.008, RHO0, C0, 2, method="direct")
    np.testing.assert_array_equal(an.superpose(pts, [src], 0.008, RHO0, C0, 2), direct)


def test_checks_come_between_chunks_and_stop_the_evaluation():
    calls = []

    class Stop(Exception):
        pass

    def check():
        calls.append(1)
        if len(calls) == 3:
            raise Stop

    src = PointSource((0.0, 0.0, 0.0), 1e-3, "ricker", 150.0, delay=8e-3)
    pts = np.random.default_rng(0).uniform(0.5, 2.0, (4 * an._CHUNK_PAIRS // 64, 3))
    sources = [src] * 64                 # 4 chunks of pairs
    with pytest.raises(Stop), an.checked(check):
        an.superpose(pts, sources, 0.01, RHO0, C0, 3)
    assert len(calls) == 3
    calls.clear()
    an.superpose(pts[:10], [src], 0.01, RHO0, C0, 3, on_check=check)   # one chunk: one check, no stop
    assert len(calls) == 1


def test_sigint_during_the_exact_solution_stops_it():
    # a direct 2D quadrature of 400 x 400 pairs (tens of seconds) interrupted after 0.5 s
    src = SIGNALS["harmonic ramp"]
    sources = cluster(src, 400, 0.05, 4)
    pts = np.random.default_rng(5).uniform(0.0, 3.0, (400, 2))
    finished = []

    def exact(x, t, sim):
        p = an.superpose(x, sources, t, RHO0, C0, 2, method="direct")
        finished.append(1)
        return p, None

    scene = types.SimpleNamespace(exact=exact)
    snap = types.SimpleNamespace(x=pts, t=0.02)
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        p, u, stopped = field_scene.exact_solution(scene, snap, None)
    finally:
        timer.cancel()
    assert stopped == "SIGINT" and not finished        # stopped inside the evaluation, not after it
    assert np.all(np.isnan(p)) and u is None
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler   # the handler put back


def test_a_field_scene_reports_the_seconds_of_its_phases():
    from scenarios import wall_source

    res = wall_source.run(width=1.0, height=1.5, t_end=0.003, progress=False)
    timing = res.metrics["timing"]
    assert set(timing) == {"setup_s", "stepping_s", "exact_solution_s"} and all(v >= 0.0 for v in timing.values())
    assert res.status == "ok" and np.isfinite(res.metrics["rms_error_rel"])
