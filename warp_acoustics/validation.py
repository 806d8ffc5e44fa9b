"""Small checks that turn bad input into a :class:`ConfigError` naming the parameter."""

from __future__ import annotations

import math

import numpy as np

from warp_acoustics.errors import ConfigError


def _is_text_or_bool(value) -> bool:
    # float("1") and float(True) succeed, but a string or a flag passed where a
    # number belongs is a mistake that would surface later as a TypeError.
    return isinstance(value, (str, bytes, bool, np.bool_))


def _number(name: str, value, allowed: str, ok) -> float:
    """``value`` as a float if it is a finite number (not text, not a flag) for which ``ok(v)`` holds,
    else ConfigError(name, "must be <allowed>, got ...")."""
    try:
        if _is_text_or_bool(value):
            raise TypeError
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"must be {allowed}, got {value!r}") from None
    if not (math.isfinite(v) and ok(v)):
        raise ConfigError(name, f"must be {allowed}, got {value!r}")
    return v


def positive(name: str, value) -> float:
    """Return ``value`` as a float if it is finite and > 0, else raise ConfigError."""
    return _number(name, value, "a finite number > 0", lambda v: v > 0.0)


def finite(name: str, value) -> float:
    """Return ``value`` as a float if it is finite, else raise ConfigError."""
    return _number(name, value, "a finite number", lambda v: True)


def non_negative(name: str, value) -> float:
    """Return ``value`` as a float if it is finite and >= 0, else raise ConfigError."""
    v = finite(name, value)
    if v < 0.0:
        raise ConfigError(name, f"must be >= 0, got {value!r}")
    return v


def periods(box, d: int) -> np.ndarray:
    """(d,) periods of a box given as None (every axis open) or d numbers, m: np.inf on an open axis.

    An entry np.inf or 0 is an open axis; else ConfigError naming ``box``.
    """
    if box is None:
        return np.full(d, np.inf)
    try:
        b = np.asarray(box, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        b = np.array([np.nan])
    if b.size != d or np.any(np.isnan(b)) or np.any(b < 0.0):
        raise ConfigError("box", f"must be {d} periods > 0 m (np.inf or 0 for an open axis), got {box!r}")
    return np.where(b == 0.0, np.inf, b)


def choice(name: str, value, allowed) -> str:
    """Return ``value`` if it is one of ``allowed``, else raise ConfigError listing them."""
    if not isinstance(value, str) or value not in allowed:
        raise ConfigError(name, f"must be one of {', '.join(map(str, allowed))}; got {value!r}")
    return value


def positive_int(name: str, value) -> int:
    """Return ``value`` as an int if it is an integer >= 1, else raise ConfigError."""
    return integer(name, value, 1)


def integer(name: str, value, minimum: int = 0) -> int:
    """Return ``value`` as an int if it is an integer (not a bool) >= ``minimum``, else raise ConfigError."""
    if not isinstance(value, (int, np.integer)) or isinstance(value, (bool, np.bool_)) or value < minimum:
        raise ConfigError(name, f"must be an integer >= {minimum}, got {value!r}")
    return int(value)


def boolean(name: str, value) -> bool:
    """Return ``value`` if it is True or False, else raise ConfigError."""
    if not isinstance(value, (bool, np.bool_)):
        raise ConfigError(name, f"must be True or False, got {value!r}")
    return bool(value)


def instance(name: str, value, cls):
    """Return ``value`` if it is a ``cls``, else raise ConfigError naming the expected type."""
    if not isinstance(value, cls):
        raise ConfigError(name, f"must be a {cls.__name__}, got {type(value).__name__} {value!r:.60}")
    return value


def _interval(name: str, value) -> tuple:
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise ConfigError(name, f"must be a pair (lo, hi) in m, got {value!r}") from None
    lo, hi = finite(name, lo), finite(name, hi)
    if not hi > lo:
        raise ConfigError(name, f"must have hi > lo, got ({lo}, {hi})")
    return lo, hi


def scene_fields(scene, medium_cls, zone_cls) -> None:
    """Types and ranges of a Scene's fields (name, medium, extent, zones, regions, details).

    Takes the Medium and SourceZone classes as arguments so that this module
    imports nothing of the package.
    """
    if not isinstance(scene.name, str) or not scene.name or any(c in scene.name for c in "/\\\0"):
        raise ConfigError("name", f"must be a non-empty string without path separators, got {scene.name!r}")
    instance("medium", scene.medium, medium_cls)
    x_min, x_max = finite("x_min", scene.x_min), finite("x_max", scene.x_max)
    if not x_max > x_min:
        raise ConfigError("x_max", f"must exceed x_min ({x_min} m), got {x_max} m")
    _interval("physical", scene.physical)
    if isinstance(scene.zones, (str, bytes)) or not hasattr(scene.zones, "__iter__"):
        raise ConfigError("zones", f"must be a sequence of SourceZone, got {scene.zones!r}")
    for zone in scene.zones:
        instance("zones", zone, zone_cls)
    if not isinstance(scene.regions, dict):
        raise ConfigError("regions", f"must be a dict name -> (lo, hi), got {scene.regions!r}")
    for key, value in scene.regions.items():
        if not isinstance(key, str) or not key:
            raise ConfigError("regions", f"names must be non-empty strings, got {key!r}")
        _interval(f"regions[{key!r}]", value)
    try:
        details = [(str(title), window) for title, window in scene.details]
    except (TypeError, ValueError):
        raise ConfigError("details", f"must be a sequence of (title, (lo, hi)), got {scene.details!r}") from None
    for title, window in details:
        _interval(f"details[{title!r}]", window)
