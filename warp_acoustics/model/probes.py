"""Probes (receivers): p(t) and u(t) at fixed positions, sampled inside the step graph.

A probe at position x_a records, every ``every`` steps, the pressure and the
velocity there, by one of two rules (``method``):

* ``"sph"`` (default): the Shepard-normalised SPH interpolation
  f(x_a) = Σ_j V_j W(x_a − x_j) f_j / Σ_j V_j W(x_a − x_j) over the particles
  within the kernel support (driven particles and walls' ghosts included: they
  carry the prescribed or mirrored state);
* ``"nearest"``: the value of the particle nearest to x_a (exactly the value that
  result.npz would hold for that particle at that time).

The weights are computed once, in float64, on the host (:func:`weights`); the
solver records the samples inside its step (solver/simulation.py, boundary_kernels's
interpolation table, walls' ghosts included). The velocity is synchronised to the
time level of δρ as a snapshot is (u^n = u^{n+1/2} − dt/2 a^n).

Samples are written as ``probes.csv`` (header ``t,probe,x,(y,z,)p,u(,v,w)``, one row
per probe and sample, rows ordered by time, then probe) and ``probes.npz``
(``t`` (S,), ``positions`` (M, d) where each recorded, ``p`` (S, M), ``u`` (S, M, d), ``method``,
``every``, ``requested`` (M, d) the positions asked for, ``moved`` (M,), and for nearest probes
``index`` (M,): :class:`ProbeSamples`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np

from warp_acoustics.io import files
from warp_acoustics.errors import ConfigError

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


@dataclass
class ProbeSamples:
    """Recorded samples: t (S,) s, positions (M, d) m (where each probe recorded: a nearest probe's particle),
    p (S, M) Pa, u (S, M, d) m/s, the rule (``method``: METHODS) and the steps between samples (``every``).

    ``requested`` (M, d) m: the positions asked for; ``moved`` (M,) m: |positions - requested| (periodic axes by
    their minimum image; 0 for SPH probes); ``index`` (M,): the particles recorded (nearest; None for SPH);
    ``p_exact`` (S, M) Pa: the exact pressure at the samples, or None where the scene has none."""

    t: np.ndarray
    positions: np.ndarray
    p: np.ndarray
    u: np.ndarray
    method: str
    every: int
    requested: Optional[np.ndarray] = None
    moved: Optional[np.ndarray] = None
    index: Optional[np.ndarray] = None
    p_exact: Optional[np.ndarray] = None

    def __post_init__(self):
        if self.requested is None:
            self.requested = self.positions
        if self.moved is None:
            self.moved = np.zeros(len(self.positions))

    @classmethod
    def from_record(cls, record: dict, every: int, exact: Optional[Callable] = None) -> "ProbeSamples":
        """The samples of a solver's probe record (Simulation.probe_record); ``exact(positions (M, d), t) -> p``,
        Pa, gives ``p_exact`` (None: unknown)."""
        positions = np.asarray(record["x"])
        p_exact = None
        if exact is not None:
            p_exact = np.array([np.asarray(exact(positions, t), dtype=np.float64) for t in record["t"]])
            p_exact = p_exact.reshape(np.shape(record["p"]))
        return cls(t=record["t"], positions=positions, p=record["p"], u=record["u"], method=str(record["method"]),
                   every=int(every), requested=record["requested"], moved=record["moved"], index=record.get("index"),
                   p_exact=p_exact)

    def save(self, out) -> None:
        """``out``/probes.csv and ``out``/probes.npz (atomically)."""
        write_csv(out / "probes.csv", self)
        extra = {} if self.index is None else {"index": self.index}
        files.write_npz(out / "probes.npz", t=self.t, positions=self.positions, p=self.p, u=self.u,
                        method=np.array(self.method), every=np.int64(self.every), requested=self.requested,
                        moved=self.moved, **extra)


def write_csv(path, s: ProbeSamples) -> None:
    d = s.positions.shape[1]
    head = ["t", "probe", *AXES[:d], "p", *(("u", "v", "w")[:d])]
    lines = [",".join(head)]
    for k, t in enumerate(s.t):
        for a in range(len(s.positions)):
            vals = [repr(float(t)), str(a + 1), *(repr(float(c)) for c in s.positions[a]), repr(float(s.p[k, a])),
                    *(repr(float(c)) for c in s.u[k, a])]
            lines.append(",".join(vals))
    with files.atomic_file(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def read_csv(path) -> dict:
    """probes.csv -> {column: float64 array} (plain text parsing: no eval)."""
    with open(path) as f:
        head = f.readline().strip().split(",")
        data = np.loadtxt(f, delimiter=",", ndmin=2)
    return {name: data[:, i] for i, name in enumerate(head)}
