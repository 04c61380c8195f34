"""Input validation shared by the public constructors.

Public functions validate and raise ``ValueError``/``TypeError`` whose message names the
argument and its value; private hooks then compute on arrays that are known to be good.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

#: Arrays up to this many elements are checked for finiteness on Python floats (cheaper
#: than two NumPy calls on a tiny array); larger ones with NumPy.
_SMALL = 64

__all__ = ["describe", "finite_scalar", "finite_array", "finite_view", "positive_scalar",
           "nonnegative_scalar", "optional_positive", "integer_at_least", "interval"]


def describe(value) -> str:
    """Short ``repr`` of ``value`` for an error message."""
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def finite_scalar(name: str, value) -> float:
    """Return ``value`` as a finite Python float or raise naming ``name``.

    Accepts Python and NumPy reals and 0-d real arrays; ``bool``, complex, strings and
    arrays with more than one element are a ``TypeError``, non-finite values a ``ValueError``.
    """
    if type(value) is float and math.isfinite(value):  # the common case, checked first
        return value
    if isinstance(value, bool) or not isinstance(value, numbers.Real | np.floating | np.integer):
        arr = None if isinstance(value, str | bytes) else np.asarray(value)
        if (arr is None or arr.ndim != 0 or not np.issubdtype(arr.dtype, np.number)
                or np.issubdtype(arr.dtype, np.complexfloating) or arr.dtype == bool):
            raise TypeError(f"{name} must be a real number, got {describe(value)}")
        value = arr.item()
    out = float(value)
    if not np.isfinite(out):
        raise ValueError(f"{name} must be finite, got {out!r}")
    return out


def positive_scalar(name: str, value) -> float:
    """Finite float ``> 0``."""
    out = finite_scalar(name, value)
    if out <= 0.0:
        raise ValueError(f"{name} must be > 0, got {out!r}")
    return out


def nonnegative_scalar(name: str, value) -> float:
    """Finite float ``>= 0``."""
    out = finite_scalar(name, value)
    if out < 0.0:
        raise ValueError(f"{name} must be >= 0, got {out!r}")
    return out


def optional_positive(name: str, value) -> float | None:
    """``None`` (no limit) or a finite float ``> 0``."""
    return None if value is None else positive_scalar(name, value)


def integer_at_least(name: str, value, low: int) -> int:
    """Python int ``>= low`` (``bool`` is not an integer here)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {describe(value)}")
    out = int(value)
    if out < low:
        raise ValueError(f"{name} must be >= {low}, got {out!r}")
    return out


def finite_array(name: str, value, *, ndim: int | None = None, last: int | None = None,
                 shape: tuple[int, ...] | None = None) -> np.ndarray:
    """Return a float64 copy of ``value``, checked for finiteness and shape."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a real array, got {describe(value)}") from exc
    if ndim is not None and arr.ndim != ndim:
        raise ValueError(f"{name} must have {ndim} dimension(s), got shape {arr.shape}")
    if last is not None and (arr.ndim == 0 or arr.shape[-1] != last):
        raise ValueError(f"{name} must have last axis of length {last}, got shape {arr.shape}")
    if shape is not None and arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {arr.shape}")
    if not _all_finite(arr):
        raise ValueError(f"{name} must be finite, got {describe(value)}")
    return arr


def _all_finite(arr: np.ndarray) -> bool:
    """Whether every element of the float array ``arr`` is finite (``True`` when empty)."""
    if arr.size <= _SMALL:
        return all(map(math.isfinite, arr.ravel().tolist()))
    return bool(np.isfinite(arr).all())


def finite_view(name: str, value) -> np.ndarray:
    """Like :func:`finite_array` without shape checks, but no copy when ``value`` already is
    a float64 array (the batch paths, where a copy per call would cost more than the work)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a real array, got {describe(value)}") from exc
    if not _all_finite(arr):
        raise ValueError(f"{name} must be finite, got {describe(value)}")
    return arr


def interval(t0, t1, *, names: tuple[str, str] = ("t0", "t1")) -> tuple[float, float]:
    """Validate a time interval with ``t1 > t0``."""
    a = finite_scalar(names[0], t0)
    b = finite_scalar(names[1], t1)
    if not b > a:
        raise ValueError(f"{names[1]} must be > {names[0]}, got {names[0]}={a!r}, {names[1]}={b!r}")
    return a, b
