"""Paths of moving point sources: where a monopole is at time t, X(t) (m), and how fast it goes.

A :class:`~warp_acoustics.model.point_sources.PointSource` with a ``path`` moves: its
``position`` is X(0), and the solver injects it at X(t^n + dt/2) in every step
(solver/moving_sources.py). Three kinds:

=============  ==================================================================
``line``       X(t) = X(0) + V t: constant velocity V (d,) m/s (:class:`LinePath`)
``circle``     X(t) = C + a (cos φ(t) e_0 + sin φ(t) e_1), φ(t) = φ0 + Ω t, in the plane of
               the first two axes (3D: the third coordinate is C's); speed a |Ω|
               (:class:`CirclePath`)
``function``   X(t) = f(t), a Python callable t (s) -> (d,) m (:class:`FunctionPath`),
               evaluated on the host once per step before the run (a table on the device)
=============  ==================================================================

A scene file gives the first two as data: ``path = {kind = "line", velocity = [...]}`` or
``path = {kind = "circle", centre = [...], radius = a, angular_speed = Ω, [start_angle = φ0]}``
(:func:`path_from_data`).
"""

from __future__ import annotations

import math

import numpy as np

from warp_acoustics.errors import ConfigError

#: the highest Mach number V / c0 a moving source may reach (subsonic; the scheme's injection is tested up to it)
MAX_MACH = 0.8
PATH_KINDS = ("line", "circle")


def _vector(name, value, what="finite numbers") -> np.ndarray:
    try:
        v = np.atleast_1d(np.asarray(value, dtype=np.float64))
    except (TypeError, ValueError):
        raise ConfigError(name, f"must be 1 to 3 {what}, got {value!r}") from None
    if v.ndim != 1 or not 1 <= v.size <= 3 or not np.all(np.isfinite(v)) or isinstance(value, (str, bytes)):
        raise ConfigError(name, f"must be 1 to 3 {what}, got {value!r}")
    return v


def _number(name, value) -> float:
    if isinstance(value, (bool, np.bool_)):
        raise ConfigError(name, f"must be a finite number, got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"must be a finite number, got {value!r}") from None
    if not math.isfinite(v):
        raise ConfigError(name, f"must be a finite number, got {value!r}")
    return v


class LinePath:
    """X(t) = X(0) + V t, V = ``velocity`` (d,) m/s."""

    kind = "line"

    def __init__(self, velocity):
        self.velocity = _vector("path velocity", velocity, "finite velocity components in m/s")

    @property
    def dim(self) -> int:
        return self.velocity.size

    @property
    def moves(self) -> bool:
        """False for V = 0: the source stays where it is (the solver injects it as a fixed one)."""
        return bool(np.any(self.velocity != 0.0))

    def positions(self, t, start) -> np.ndarray:
        """X(t) (T, d) m for times ``t`` (T,) s, X(0) = ``start`` (d,)."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        return np.asarray(start, dtype=np.float64)[None, :] + t[:, None] * self.velocity[None, :]

    def max_speed(self, t_end=None, start=None) -> float:
        """|V|, m/s."""
        return float(np.linalg.norm(self.velocity))

    def check_start(self, start) -> None:
        """Nothing to check: the line starts wherever the source is."""

    def data(self) -> dict:
        return {"kind": "line", "velocity": [float(v) for v in self.velocity]}


class CirclePath:
    """X(t) = C + a (cos(φ0 + Ω t), sin(φ0 + Ω t)) in the plane of axes 0 and 1 (module doc).

    Args: centre C (d,) m, d >= 2; radius a > 0 m; angular_speed Ω rad/s; start_angle φ0 rad.
    """

    kind = "circle"

    def __init__(self, centre, radius, angular_speed, start_angle=0.0):
        self.centre = _vector("path centre", centre, "finite coordinates in m")
        if self.centre.size < 2:
            raise ConfigError("path centre", "a circle needs 2 or 3 coordinates (it turns in the x-y plane)")
        self.radius = _number("path radius", radius)
        if self.radius <= 0.0:
            raise ConfigError("path radius", f"must be a finite number > 0 (m), got {radius!r}")
        self.angular_speed = _number("path angular_speed", angular_speed)
        self.start_angle = _number("path start_angle", start_angle)

    @property
    def dim(self) -> int:
        return self.centre.size

    @property
    def moves(self) -> bool:
        return self.angular_speed != 0.0

    def positions(self, t, start=None) -> np.ndarray:
        """X(t) (T, d) m for times ``t`` (T,) s."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        phi = self.start_angle + self.angular_speed * t
        out = np.repeat(self.centre[None, :], t.size, axis=0)
        out[:, 0] += self.radius * np.cos(phi)
        out[:, 1] += self.radius * np.sin(phi)
        return out

    def max_speed(self, t_end=None, start=None) -> float:
        """a |Ω|, m/s."""
        return self.radius * abs(self.angular_speed)

    def check_start(self, start) -> None:
        """ConfigError unless ``start`` (the source's position) is X(0)."""
        x0 = self.positions([0.0])[0]
        if np.asarray(start).shape != x0.shape or np.max(np.abs(np.asarray(start) - x0)) > 1e-9 * max(
                1.0, float(np.max(np.abs(x0)))):
            raise ConfigError("position", f"a source on a circle must start on it: its position must be the "
                              f"path's X(0) = ({', '.join(f'{v:.12g}' for v in x0)}) m")

    def data(self) -> dict:
        return {"kind": "circle", "centre": [float(v) for v in self.centre], "radius": self.radius,
                "angular_speed": self.angular_speed, "start_angle": self.start_angle}


class FunctionPath:
    """X(t) = ``fn(t)``: a callable of time (s) returning (d,) coordinates in m (Python only).

    The solver evaluates it on the host at every step's t^n + dt/2 before the run; its speed is
    measured from those positions (|X(t_{n+1}) - X(t_n)| / dt).
    """

    kind = "function"

    def __init__(self, fn, dim: int = None):
        if not callable(fn):
            raise ConfigError("path", f"a function path needs a callable t -> (d,) position, got {fn!r}")
        self.fn = fn

    @property
    def moves(self) -> bool:
        return True

    def positions(self, t, start=None) -> np.ndarray:
        """fn(t) stacked: (T, d) m; ConfigError naming ``path`` where it returns no finite (d,) point."""
        t = np.atleast_1d(np.asarray(t, dtype=np.float64))
        rows = []
        for ti in t:
            try:
                v = np.asarray(self.fn(float(ti)), dtype=np.float64).reshape(-1)
            except (TypeError, ValueError) as e:
                raise ConfigError("path", f"the path function failed at t = {ti:g} s: {e}") from None
            if not np.all(np.isfinite(v)):
                raise ConfigError("path", f"the path function returned non-finite coordinates at t = {ti:g} s")
            rows.append(v)
        out = np.asarray(rows)
        if out.ndim != 2 or not 1 <= out.shape[1] <= 3:
            raise ConfigError("path", "the path function must return 1 to 3 coordinates")
        return out

    def max_speed(self, t_end, start=None, samples: int = 2001) -> float:
        """max |dX/dt| over [0, t_end] by differences of ``samples`` positions, m/s."""
        t = np.linspace(0.0, float(t_end), samples)
        x = self.positions(t)
        return float(np.max(np.linalg.norm(np.diff(x, axis=0), axis=1)) / (t[1] - t[0]))

    def check_start(self, start) -> None:
        """ConfigError unless ``start`` is fn(0)."""
        x0 = self.positions([0.0])[0]
        if x0.shape != np.asarray(start).shape or np.max(np.abs(np.asarray(start) - x0)) > 1e-9 * max(
                1.0, float(np.max(np.abs(x0)))):
            raise ConfigError("position", "a source on a function path must start on it: its position must be "
                              f"fn(0) = ({', '.join(f'{v:.12g}' for v in x0)}) m")

    def data(self) -> dict:
        return {"kind": "function", "fn": getattr(self.fn, "__name__", repr(self.fn))}


PATHS = (LinePath, CirclePath, FunctionPath)


def path_from_data(value: dict):
    """A path from scene-file data: {kind = "line", velocity} or {kind = "circle", centre, radius,
    angular_speed, [start_angle]}; ConfigError naming ``path`` otherwise."""
    if not isinstance(value, dict):
        raise ConfigError("path", f"must be a table with kind = {' or '.join(PATH_KINDS)}, got {value!r}")
    kind = value.get("kind")
    allowed = {"line": ("kind", "velocity"), "circle": ("kind", "centre", "radius", "angular_speed", "start_angle")}
    if kind not in allowed:
        raise ConfigError("path kind", f"must be one of {', '.join(PATH_KINDS)}, got {kind!r}")
    extra = [k for k in value if k not in allowed[kind]]
    if extra:
        raise ConfigError("path", f"unknown key {extra[0]!r} in a {kind} path; allowed: {', '.join(allowed[kind])}")
    try:
        if kind == "line":
            return LinePath(value["velocity"])
        return CirclePath(value["centre"], value["radius"], value["angular_speed"], value.get("start_angle", 0.0))
    except KeyError as e:
        raise ConfigError("path", f"a {kind} path needs {e.args[0]!r}") from None


def check_mach(path, c0: float, t_end=None, start=None) -> float:
    """The path's largest Mach number V / c0; ConfigError naming ``path`` unless it is < 1 and <= MAX_MACH."""
    speed = path.max_speed(t_end, start)
    mach = speed / c0
    if mach >= 1.0:
        raise ConfigError("path", f"the source moves at Mach {mach:.4g} (speed {speed:.4g} m/s, c0 = {c0:g} m/s): "
                          f"a supersonic or sonic source has no subsonic retarded-time solution; allowed: "
                          f"Mach <= {MAX_MACH:g}")
    if mach > MAX_MACH:
        raise ConfigError("path", f"the source moves at Mach {mach:.4g} (speed {speed:.4g} m/s, c0 = {c0:g} m/s); "
                          f"allowed: Mach <= {MAX_MACH:g}")
    return mach
