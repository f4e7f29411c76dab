"""Validation helpers shared by the dataclasses; each raises ParameterError naming the argument."""

import math
import numbers

import numpy as np

from .errors import ParameterError


def real(name: str, value) -> float:
    """Return ``value`` as a finite float, or raise naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(name, f"must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(name, f"must be finite, got {value!r}")
    return value


def positive(name: str, value) -> float:
    """Return ``value`` as a finite float > 0."""
    value = real(name, value)
    if value <= 0.0:
        raise ParameterError(name, f"must be > 0, got {value!r}")
    return value


def nonnegative(name: str, value) -> float:
    """Return ``value`` as a finite float >= 0."""
    value = real(name, value)
    if value < 0.0:
        raise ParameterError(name, f"must be >= 0, got {value!r}")
    return value


def positive_or_inf(name: str, value) -> float:
    """Return ``value`` as a float > 0, ``math.inf`` allowed (NaN and -inf are not)."""
    if isinstance(value, numbers.Real) and not isinstance(value, bool) and value == math.inf:
        return math.inf
    return positive(name, value)


def integer(name: str, value, minimum: int) -> int:
    """Return ``value`` as an int >= ``minimum`` (bools and floats are rejected)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ParameterError(name, f"must be an integer, got {value!r}")
    if value < minimum:
        raise ParameterError(name, f"must be >= {minimum}, got {value!r}")
    return int(value)


def choice(name: str, value, options) -> str:
    """Return ``value`` if it is one of ``options``."""
    if value not in options:
        raise ParameterError(name, f"must be one of {sorted(options)!r}, got {value!r}")
    return value


def frequencies(name: str, omega):
    """Return ``omega`` as a 1-D float array of finite, non-negative, increasing rad/s."""
    arr = np.atleast_1d(np.asarray(omega, dtype=float))
    if arr.ndim != 1 or arr.size == 0:
        raise ParameterError(name, "must be a non-empty 1-D array of angular frequencies")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ParameterError(name, "must be finite and >= 0 (rad/s)")
    if np.any(np.diff(arr) <= 0):
        raise ParameterError(name, "must be strictly increasing")
    return arr
