"""Small checks that turn bad input into a :class:`ConfigError` naming the parameter."""

from __future__ import annotations

import math

from .errors import ConfigError


def positive(name: str, value) -> float:
    """Return ``value`` as a float if it is finite and > 0, else raise ConfigError."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"must be a finite number > 0, got {value!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise ConfigError(name, f"must be a finite number > 0, got {value!r}")
    return v


def finite(name: str, value) -> float:
    """Return ``value`` as a float if it is finite, else raise ConfigError."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"must be a finite number, got {value!r}") from None
    if not math.isfinite(v):
        raise ConfigError(name, f"must be a finite number, got {value!r}")
    return v


def non_negative(name: str, value) -> float:
    """Return ``value`` as a float if it is finite and >= 0, else raise ConfigError."""
    v = finite(name, value)
    if v < 0.0:
        raise ConfigError(name, f"must be >= 0, got {value!r}")
    return v


def choice(name: str, value, allowed) -> str:
    """Return ``value`` if it is one of ``allowed``, else raise ConfigError listing them."""
    if value not in allowed:
        raise ConfigError(name, f"must be one of {', '.join(map(str, allowed))}; got {value!r}")
    return value


def positive_int(name: str, value) -> int:
    """Return ``value`` as an int if it is an integer >= 1, else raise ConfigError."""
    try:
        v = int(value)
    except (TypeError, ValueError):
        raise ConfigError(name, f"must be an integer >= 1, got {value!r}") from None
    if v != value or v < 1:
        raise ConfigError(name, f"must be an integer >= 1, got {value!r}")
    return v
