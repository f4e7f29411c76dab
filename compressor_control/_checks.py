"""Validation helpers shared by the dataclasses; each raises ParameterError naming the argument."""

import math
import numbers

import numpy as np

from .errors import ParameterError

#: The most memory one call may allocate for its results or its tables: above it the call
#: is refused before it allocates (4 GiB: at 256 Hz about 16 hours of a coupled rig's 14
#: signals).
MAX_BYTES = 4 * 1024**3


#: The most frequencies one frequency response may take (each costs the system's matrices).
MAX_FREQUENCIES = 1_000_000


def within_memory(name: str, need: float, what: str) -> None:
    """Refuse, naming ``name``, a call whose ``what`` would take ``need`` bytes > MAX_BYTES."""
    if need > MAX_BYTES:
        raise ParameterError(name, f"{what} would take {need / 1024**3:.3g} GiB, more than "
                                   f"MAX_BYTES = 4 GiB")


#: The largest magnitude of a number the package takes: far beyond any quantity in SI units,
#: and small enough that products of three such stay finite (1e308 overflowed deep inside).
MAX_MAGNITUDE = 1e100


def real(name: str, value) -> float:
    """Return ``value`` as a finite float of magnitude <= MAX_MAGNITUDE, or raise naming
    ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ParameterError(name, f"must be a real number, got {value!r:.80}")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(name, f"must be finite, got {value!r}")
    if abs(value) > MAX_MAGNITUDE:
        raise ParameterError(name, f"must be of magnitude at most {MAX_MAGNITUDE:.0e}, got "
                             f"{value!r}")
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
    """Return ``value`` if it is one of the strings ``options``."""
    if not isinstance(value, str) or value not in options:
        raise ParameterError(name, f"must be one of {sorted(options)!r}, got {value!r}")
    return value


def boolean(name: str, value) -> bool:
    """Return ``value`` if it is True or False (numpy's too); no truthiness of strings."""
    if not isinstance(value, bool | np.bool_):
        raise ParameterError(name, f"must be True or False, got {value!r}")
    return bool(value)


def instance(name: str, value, kind):
    """Return ``value`` if it is a ``kind``."""
    if not isinstance(value, kind):
        article = "an" if kind.__name__[0] in "AEIOU" else "a"
        raise ParameterError(name, f"must be {article} {kind.__name__}, got {value!r:.80}")
    return value


def numbers_array(name: str, value) -> np.ndarray:
    """A float64 copy of ``value``, an array (or nested sequence) of real numbers; strings
    ('0.5' is not parsed), booleans, complex numbers, None and ragged rows are refused."""
    try:
        arr = np.asarray(value)
    except ValueError:
        raise ParameterError(name, "must be an array of numbers with rows of equal length "
                             f"(it is ragged): {shown(value)}") from None
    if arr.dtype.kind not in "iuf":
        kind = {"U": "strings", "S": "bytes", "b": "booleans", "c": "complex numbers",
                "O": "something other than numbers"}.get(arr.dtype.kind, f"{arr.dtype}")
        raise ParameterError(name, f"must be an array of real numbers, got {kind}: "
                             f"{shown(value)}")
    return np.array(arr, dtype=float)


def finite_values(name: str, value) -> np.ndarray:
    """``value`` (a number or an array of them) as a float array of its shape, every entry
    finite: NaN or inf arguments are refused where they enter, not returned as NaN."""
    arr = numbers_array(name, value)
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, f"must be finite, got {shown(value)}")
    return arr


def broadcast(**named) -> list:
    """The arrays of numbers ``named`` broadcast to one shape (float64 copies), or a
    ParameterError naming the arguments whose shapes do not match."""
    arrays = {name: numbers_array(name, value) for name, value in named.items()}
    try:
        return list(np.broadcast_arrays(*arrays.values()))
    except ValueError:
        shapes = ", ".join(f"{name} {arr.shape}" for name, arr in arrays.items())
        raise ParameterError(next(iter(arrays)), f"the arguments' shapes do not match "
                             f"(nor broadcast): {shapes}") from None


def shown(value) -> str:
    """``value`` as a message shows it: its repr, numpy scalars as plain numbers
    (not ``np.float64(...)``), cut to 80 characters."""
    if isinstance(value, np.generic):
        value = value.item()
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def frozen_array(name: str, value, *, ndim: int | None = None, finite: bool = True):
    """A read-only float copy of ``value`` (finite unless told), so that a frozen object
    that holds it cannot be changed through it."""
    arr = numbers_array(name, value)
    if ndim is not None and arr.ndim != ndim:
        raise ParameterError(name, f"must be a {ndim}-D array, got shape {arr.shape}")
    if finite and not np.all(np.isfinite(arr)):
        raise ParameterError(name, "must be finite")
    arr.setflags(write=False)
    return arr


def read_only(value):
    """A read-only copy of ``value`` if it is an array; other values as given (numbers,
    strings and the package's inputs and controllers are immutable)."""
    if isinstance(value, np.ndarray):
        value = value.copy()
        value.setflags(write=False)
    return value


def freeze(obj, *names) -> None:
    """Replace the array fields ``names`` of the frozen dataclass ``obj`` by read-only copies
    (their dtype kept): a result cannot be changed through an array it hands out."""
    for name in names:
        array = np.array(getattr(obj, name))
        array.setflags(write=False)
        object.__setattr__(obj, name, array)


def fraction(name: str, value) -> float:
    """Return ``value`` as a float in [0, 1] (an opening)."""
    value = real(name, value)
    if not 0.0 <= value <= 1.0:
        raise ParameterError(name, f"must lie in [0, 1], got {value!r}")
    return value


def frequencies(name: str, omega):
    """Return ``omega`` as a 1-D float array of finite, non-negative, increasing rad/s."""
    arr = np.atleast_1d(numbers_array(name, omega))
    if arr.size > MAX_FREQUENCIES:
        raise ParameterError(name, f"{arr.size:.3g} frequencies, more than MAX_FREQUENCIES "
                             f"= {MAX_FREQUENCIES:.0e}")
    if arr.ndim != 1 or arr.size == 0:
        raise ParameterError(name, "must be a non-empty 1-D array of angular frequencies")
    if not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ParameterError(name, "must be finite and >= 0 (rad/s)")
    if np.any(np.diff(arr) <= 0):
        raise ParameterError(name, "must be strictly increasing")
    return arr


def labels(name: str, given, n: int, default: str) -> list:
    """``given`` (a name or n names) as a list, or n names ``default[k]``."""
    if given is None:
        return [f"{default}[{k}]" for k in range(n)]
    names = [given] if isinstance(given, str) else list(given)
    if len(names) != n or not all(isinstance(x, str) for x in names):
        raise ParameterError(name, f"must be {n} names, got {shown(given)}")
    return names


def unique_names(name: str, labels, hint: str = "") -> None:
    """Refuse, naming ``name``, labels used twice (``hint`` appended to the message)."""
    twice = sorted({x for x in labels if labels.count(x) > 1})
    if twice:
        raise ParameterError(name, f"names {twice} are used twice{hint}")


def picked(name: str, key, labels) -> list:
    """Indices of ``key`` (a name, an index, a slice or a list of them) in ``labels``,
    or ParameterError naming ``name``."""
    if isinstance(key, slice):
        return list(range(len(labels)))[key]
    keys = key if isinstance(key, list | tuple) else [key]
    out = []
    for k in keys:
        if isinstance(k, str):
            if k not in labels:
                raise ParameterError(name, f"{k!r} is not one of {labels}")
            out.append(labels.index(k))
        elif isinstance(k, numbers.Integral) and -len(labels) <= k < len(labels):
            out.append(int(k) % len(labels))
        else:
            raise ParameterError(name, f"{shown(k)} is not a name or an index of "
                                 f"{labels}")
    return out


def time_grid(name: str, t_final):
    """python-control's ``T`` given as ``t_final``, checked (a read-only array); None for an
    end time (a number)."""
    if np.ndim(t_final) == 0:
        return None
    try:
        T = numbers_array(name, t_final)
    except ParameterError:  # strings ('0', '1') are not times
        raise ParameterError(name, "must be an end time in s or a 1-D array of times "
                             f"T, got {t_final!r:.80}") from None
    if T.ndim != 1 or T.size < 2 or not np.all(np.isfinite(T)):
        raise ParameterError(name, "as times T: must be a 1-D array of at least 2 finite "
                             "times in s")
    if T[0] < 0 or np.any(np.diff(T) <= 0):
        raise ParameterError(name, "as times T: must be strictly increasing from t >= 0")
    T.setflags(write=False)
    return T


def uniform_step(name: str, t) -> float:
    """The sample step of strictly increasing, uniformly spaced times ``t`` (steps equal to
    1e-6 of their mean), or a ParameterError naming ``name``."""
    dt = np.diff(np.asarray(t, dtype=float))
    if dt.size == 0 or dt.min() <= 0 or np.ptp(dt) > 1e-6 * dt.mean():
        raise ParameterError(name, "must be uniformly sampled (increasing times)")
    return float(dt.mean())
