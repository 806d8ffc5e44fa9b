"""Probes (receivers): p(t) and u(t) at fixed positions, sampled inside the step graph.

A probe at position x_a records, every ``every`` steps, the pressure and the
velocity there, by one of two rules (``method``):

* ``"sph"`` (default): the Shepard-normalised SPH interpolation
  f(x_a) = Σ_j V_j W(x_a − x_j) f_j / Σ_j V_j W(x_a − x_j) over the particles
  within the kernel support (driven particles and walls' ghosts included: they
  carry the prescribed or mirrored state);
* ``"nearest"``: the value of the particle nearest to x_a (exactly the value that
  result.npz would hold for that particle at that time).

The weights are computed once, in float64, on the host; in the run a small
gather kernel (:func:`sample_probes`) launched after a step reads the device step
clock (as the rate kernels do, equations.drift_clock), returns at once unless the
step is a multiple of ``every``, and writes row step / every of the sample arrays.
It is launched only after the steps of a graph chunk that can be multiples of
``every``, so a run without probes launches nothing more and a run with them one
tiny launch per sample. The velocity is synchronised to the time level of δρ as
:meth:`Simulation.snapshot` does (u^n = u^{n+1/2} − dt/2 a^n; driven particles:
their zone's wave).

Samples are written as ``probes.csv`` (header ``t,probe,x,(y,z,)p,u(,v,w)``, one row
per probe and sample, rows ordered by time, then probe) and ``probes.npz``
(``t`` (S,), ``positions`` (M, d), ``p`` (S, M), ``u`` (S, M, d), ``method``,
``every``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
import warp as wp

from . import equations as eq
from . import io
from .errors import ConfigError

METHODS = ("sph", "nearest")
AXES = ("x", "y", "z")


def parse_positions(text: str, dim: int = 1, parameter: str = "probes") -> np.ndarray:
    """``"x1[,y1[,z1]];x2..."`` -> positions (M, dim), m; ConfigError naming ``parameter`` if malformed."""
    if not isinstance(text, str) or not text.strip():
        raise ConfigError(parameter, f"must be positions 'x1{',y1' if dim > 1 else ''};x2...' in m, got {text!r}")
    rows = []
    for i, item in enumerate(p for p in text.split(";") if p.strip()):
        parts = [s.strip() for s in item.split(",")]
        if len(parts) != dim:
            raise ConfigError(parameter, f"probe {i + 1} ({item.strip()!r}) has {len(parts)} coordinate(s); this "
                              f"scene is {dim}D: give {dim} per probe, probes separated by ';'")
        try:
            row = [float(s) for s in parts]
        except ValueError:
            raise ConfigError(parameter, f"probe {i + 1} ({item.strip()!r}) is not {dim} number(s)") from None
        rows.append(row)
    return check_positions(np.array(rows, dtype=np.float64), dim, parameter)


def check_positions(positions, dim: int = 1, parameter: str = "probes") -> np.ndarray:
    """Positions as a finite float64 array (M, dim), M >= 1; ConfigError naming ``parameter`` otherwise."""
    try:
        a = np.array(positions, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(parameter, f"must be numbers (m), got {positions!r}") from None
    if a.ndim == 1 and dim == 1:
        a = a[:, None]
    if a.ndim != 2 or a.shape[1] != dim or a.shape[0] == 0:
        raise ConfigError(parameter, f"must be one or more positions of {dim} coordinate(s), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ConfigError(parameter, "positions must be finite numbers (m)")
    return a


def check_every(every, parameter: str = "probe_every") -> int:
    if isinstance(every, (bool, np.bool_)) or not isinstance(every, (int, np.integer)) or every < 1:
        raise ConfigError(parameter, f"must be an integer >= 1 (steps between samples), got {every!r}")
    return int(every)


@dataclass
class ProbeSpec:
    """What to record: positions (M, d) in m, every how many steps, and by which rule (METHODS)."""

    positions: np.ndarray
    every: int = 1
    method: str = "sph"

    def validate(self, dim: int = 1) -> "ProbeSpec":
        self.positions = check_positions(self.positions, dim)
        self.every = check_every(self.every)
        if self.method not in METHODS:
            raise ConfigError("probe_method", f"must be one of {', '.join(METHODS)}, got {self.method!r}")
        return self


def weights(x: np.ndarray, volume: np.ndarray, positions: np.ndarray, kernel, h: float,
            method: str = "sph", minimum_image=None) -> tuple:
    """(index (M, K) int32, weight (M, K) float64) of each probe's particles; unused slots weight 0.

    ``x`` (N,) or (N, d) particle positions, ``volume`` (N,). ``minimum_image``: maps
    separations (N, d) to their periodic images (geometry.Box.minimum_image; None: the
    plain differences). ConfigError naming ``probes`` for a probe with no particle within
    the kernel support.
    """
    x = np.asarray(x, dtype=np.float64)
    pts = x[:, None] if x.ndim == 1 else x
    positions = np.asarray(positions, dtype=np.float64)
    dim = pts.shape[1]
    radius = kernel.radius(h)
    rows = []
    for a, pos in enumerate(positions):
        sep = pts - pos if minimum_image is None else minimum_image(pts - pos)
        r = np.sqrt((sep ** 2).sum(axis=1))
        if method == "nearest":
            j = int(np.argmin(r))
            if r[j] > radius:
                raise ConfigError("probes", f"probe {a + 1} at {_fmt(pos)} m lies {r[j]:.4g} m from the nearest "
                                  f"particle, beyond the kernel support {radius:.4g} m: put it inside the domain")
            rows.append((np.array([j]), np.array([1.0])))
            continue
        near = np.flatnonzero(r < radius)
        w = volume[near] * kernel.w(r[near], h, dim)
        if near.size == 0 or not w.sum() > 0.0:
            raise ConfigError("probes", f"probe {a + 1} at {_fmt(pos)} m has no particle within the kernel support "
                              f"{radius:.4g} m: put it inside the domain ({_span(pts)})")
        rows.append((near, w / w.sum()))
    width = max(len(i) for i, _ in rows)
    index = np.zeros((len(rows), width), dtype=np.int32)
    weight = np.zeros((len(rows), width), dtype=np.float64)
    for a, (i, w) in enumerate(rows):
        index[a, :len(i)] = i
        weight[a, :len(i)] = w
    return index, weight


def _fmt(pos) -> str:
    return "(" + ", ".join(f"{v:g}" for v in pos) + ")" if len(pos) > 1 else f"{pos[0]:g}"


def _span(pts) -> str:
    return ", ".join(f"{AXES[k]} {pts[:, k].min():g} to {pts[:, k].max():g} m" for k in range(pts.shape[1]))


@wp.kernel
def sample_probes(index: wp.array2d(dtype=wp.int32), weight: wp.array2d(dtype=wp.float64),
                  drho: wp.array(dtype=Any), u_half: wp.array(dtype=Any), du_dt: wp.array(dtype=Any),
                  x: wp.array(dtype=wp.float64), zone_of: wp.array(dtype=wp.int32), zones: wp.array2d(dtype=wp.float64),
                  clock: wp.array(dtype=wp.int32), dt64: wp.float64, half_dt: Any, c0sq: wp.float64,
                  every: int, p_out: wp.array2d(dtype=wp.float64), u_out: wp.array2d(dtype=wp.float64)):
    """Row clock[0] / every of (p, u) at each probe, if step clock[0] is a multiple of ``every``."""
    a = wp.tid()
    n = clock[0]
    if n % every != 0:
        return
    row = n / every
    if row >= p_out.shape[0]:
        return
    t = wp.float64(n) * dt64
    p = wp.float64(0.0)
    u = wp.float64(0.0)
    for k in range(index.shape[1]):
        j = index[a, k]
        w = weight[a, k]
        p += w * wp.float64(drho[j])
        z = zone_of[j]
        if z >= 0:
            u += w * eq.driven_velocity(zones, z, wp.float64(x[j]), t)
        else:
            u += w * wp.float64(u_half[j] - half_dt * du_dt[j])
    p_out[row, a] = c0sq * p
    u_out[row, a] = u


def table(particles, spec: ProbeSpec, kernel, h: float) -> tuple:
    """(index, weight) of :func:`weights` for a 1D particle set (walls' ghosts included), checked.

    ConfigError naming ``probes`` for a probe outside the set or, by ``nearest``, nearest to
    a wall's mirror particle.
    """
    free_or_driven = particles.zone_of >= -1  # ghosts carry mirrored values: they may take part, not be nearest
    index, weight = weights(particles.x, particles.volume, spec.positions, kernel, h, spec.method)
    if spec.method == "nearest" and not np.all(free_or_driven[index[:, 0]]):
        raise ConfigError("probes", "a probe lies nearest to a wall's mirror particle: put it inside the fluid")
    return index, weight


def check_state(state, rows: int, m: int) -> None:
    """ConfigError naming ``resume`` unless ``state`` holds probe_p and probe_u of shape (rows, m), float64."""
    for key in ("probe_p", "probe_u"):
        a = np.asarray(state.get(key)) if key in state else None
        if a is None or a.shape != (rows, m) or a.dtype != np.float64:
            raise ConfigError("resume", f"the state has no {key} of shape ({rows}, {m}) float64: not saved with "
                              "the same probes")


class ProbeRecorder:
    """The device side of a :class:`ProbeSpec` on a 1D :class:`warp_acoustics.solver.Simulation`.

    ``tables``: the (index, weight) of :func:`table` already made for ``sim``'s particles
    (a slab's share of the whole set's, distributed.py); None: made here.
    """

    def __init__(self, sim, spec: ProbeSpec, tables: Optional[tuple] = None):
        spec.validate(1)
        self.spec = spec
        index, weight = tables if tables is not None else table(sim.particles, spec, sim.kernel, sim.h)
        dev = sim.device
        self.index = wp.array(index, dtype=wp.int32, device=dev)
        self.weight = wp.array(weight, dtype=wp.float64, device=dev)
        self.p = self.u = None
        self.rows = 0
        self.kernel = eq.typed(sample_probes, sim.scalar)
        wp.force_load(device=dev, modules=[sample_probes.module])

    def allocate(self, sim, n_steps: int) -> None:
        """Sample arrays for steps 0, every, 2 every, ... <= n_steps, zeroed."""
        rows = n_steps // self.spec.every + 1
        if self.p is None or self.rows != rows:
            m = len(self.spec.positions)
            self.p = wp.zeros((rows, m), dtype=wp.float64, device=sim.device)
            self.u = wp.zeros((rows, m), dtype=wp.float64, device=sim.device)
            self.rows = rows
        else:
            self.p.zero_()
            self.u.zero_()

    def launch(self, sim, dt: float) -> None:
        s, st, su = sim.scalar, sim.stepper, sim.setup
        wp.launch(self.kernel, len(self.spec.positions),
                  inputs=[self.index, self.weight, st.drho_now, st.u, st.du_dt, su.x_phase, su.zone_of, su.zones,
                          st.clock, wp.float64(dt), s(0.5 * dt),
                          wp.float64(sim.medium.c0 ** 2), self.spec.every],
                  outputs=[self.p, self.u], device=sim.device)

    def after_step(self, sim, dt: float, step: int, chunk: Optional[int] = None) -> None:
        """Launch after step ``step`` if it can be a sample: of a run (chunk None), or the step-th of a
        graph chunk of ``chunk`` steps (chunks start at multiples of ``chunk``)."""
        every = self.spec.every
        if step % (math.gcd(every, chunk) if chunk else every) == 0:
            self.launch(sim, dt)

    def state(self) -> dict:
        return {"probe_p": self.p.numpy().copy(), "probe_u": self.u.numpy().copy()}

    def check_state(self, state) -> None:
        check_state(state, self.rows, len(self.spec.positions))

    def load_state(self, state, device) -> None:
        self.p.assign(wp.array(np.ascontiguousarray(state["probe_p"]), dtype=wp.float64, device=device))
        self.u.assign(wp.array(np.ascontiguousarray(state["probe_u"]), dtype=wp.float64, device=device))

    def samples(self, dt: float, done: int) -> "ProbeSamples":
        """The samples of steps 0 .. ``done`` on the host."""
        rows = done // self.spec.every + 1
        every = self.spec.every
        return ProbeSamples(t=np.arange(rows) * every * dt, positions=self.spec.positions.copy(),
                            p=self.p.numpy()[:rows].copy(), u=self.u.numpy()[:rows, :, None].copy(),
                            method=self.spec.method, every=every)


@dataclass
class ProbeSamples:
    """Recorded samples: t (S,) s, positions (M, d) m, p (S, M) Pa, u (S, M, d) m/s."""

    t: np.ndarray
    positions: np.ndarray
    p: np.ndarray
    u: np.ndarray
    method: str
    every: int

    def save(self, out) -> None:
        """``out``/probes.csv and ``out``/probes.npz (atomically)."""
        write_csv(out / "probes.csv", self)
        io.write_npz(out / "probes.npz", t=self.t, positions=self.positions, p=self.p, u=self.u,
                     method=np.array(self.method), every=np.int64(self.every))


def write_csv(path, s: ProbeSamples) -> None:
    d = s.positions.shape[1]
    head = ["t", "probe", *AXES[:d], "p", *(("u", "v", "w")[:d])]
    lines = [",".join(head)]
    for k, t in enumerate(s.t):
        for a in range(len(s.positions)):
            vals = [repr(float(t)), str(a + 1), *(repr(float(c)) for c in s.positions[a]), repr(float(s.p[k, a])),
                    *(repr(float(c)) for c in s.u[k, a])]
            lines.append(",".join(vals))
    with io.atomic_file(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def read_csv(path) -> dict:
    """probes.csv -> {column: float64 array} (plain text parsing: no eval)."""
    with open(path) as f:
        head = f.readline().strip().split(",")
        data = np.loadtxt(f, delimiter=",", ndmin=2)
    return {name: data[:, i] for i, name in enumerate(head)}
