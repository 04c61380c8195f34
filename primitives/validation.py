"""Validation of user input, for every package of the library.

Public functions validate and raise ``ValueError``/``TypeError`` whose message names the
argument and its value; private hooks then compute on arrays that are known to be good.
Each kind of error has one wording, whichever function raises it:

============================  ===============================================================
kind                          message
============================  ===============================================================
not a real number             ``{name} must be a real number, got {value!r}`` (``TypeError``)
not finite (scalar)           ``{name} must be a finite number, got {value!r}``
out of range (scalar)         ``{name} must be > 0, got {value!r}`` (``>= 0``, ``>= low`` ...)
not an integer                ``{name} must be an integer, got {value!r}`` (``TypeError``)
not a real array              ``{name} must be a real array, got {value!r}`` (``TypeError``)
not an integer array          ``{name} must be an integer array, got dtype {dtype}``
                              (``TypeError``)
wrong shape                   ``{name} must have shape {wanted}, got shape {shape}``, e.g.
                              ``positions must have shape (N, d), got shape (6,)``
not finite (array)            ``{name} must be finite, got non-finite entries in rows [...]``
                              (``indices [...]`` for a 1-D array)
index out of range            ``{name} must hold indices in [0, n), got range [lo, hi]``
own index listed              ``{name} must not list a boid as its own neighbour, got rows
                              [...]``
index repeated                ``{name} must not repeat an index within a row, got row i =
                              [...]``
coincident points             ``{name} must hold distinct points, got rows i and j at
                              distance {d!r}``
============================  ===============================================================

Values are printed as plain Python numbers (``3.0``, never ``np.float64(3.0)``).
"""

from __future__ import annotations

import math
import numbers

import numpy as np
from numpy.typing import ArrayLike

#: Arrays up to this many elements are checked for finiteness on Python floats (cheaper
#: than two NumPy calls on a tiny array); larger ones with NumPy.
_SMALL = 64

#: Most offending rows an error message lists.
_LISTED = 5

__all__ = [
    "describe",
    "finite_scalar",
    "positive_scalar",
    "nonnegative_scalar",
    "optional_positive",
    "integer_at_least",
    "interval",
    "finite_array",
    "finite_view",
    "points",
    "flock_state",
    "neighbour_indices",
    "distinct_points",
]


def _plain(value):
    """``value`` with NumPy scalars (also inside lists and tuples) as Python numbers."""
    if isinstance(value, np.generic):
        return value.item()
    if type(value) in (list, tuple) and len(value) <= 2 * _LISTED:
        return type(value)(_plain(x) for x in value)
    return value


def describe(value: object) -> str:
    """Short ``repr`` of ``value`` for an error message (NumPy scalars as Python numbers).

    Examples
    --------
    >>> import numpy as np
    >>> describe(np.float64(3.0))
    '3.0'
    """
    text = repr(_plain(value))
    return text if len(text) <= 80 else text[:77] + "..."


def finite_scalar(name: str, value: object) -> float:
    """Return ``value`` as a finite Python float or raise naming ``name``.

    Accepts Python and NumPy reals and 0-d real arrays; ``bool``, complex, strings and
    arrays with more than one element are a ``TypeError``, non-finite values a ``ValueError``.

    Examples
    --------
    >>> finite_scalar("t0", 2)
    2.0
    >>> finite_scalar("t0", float("nan"))
    Traceback (most recent call last):
    ...
    ValueError: t0 must be a finite number, got nan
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
    if not math.isfinite(out):
        raise ValueError(f"{name} must be a finite number, got {out!r}")
    return out


def positive_scalar(name: str, value: object) -> float:
    """Finite float ``> 0``.

    Examples
    --------
    >>> import numpy as np
    >>> positive_scalar("R", np.float64(-3.0))
    Traceback (most recent call last):
    ...
    ValueError: R must be > 0, got -3.0
    """
    out = finite_scalar(name, value)
    if out <= 0.0:
        raise ValueError(f"{name} must be > 0, got {out!r}")
    return out


def nonnegative_scalar(name: str, value: object) -> float:
    """Finite float ``>= 0``."""
    out = finite_scalar(name, value)
    if out < 0.0:
        raise ValueError(f"{name} must be >= 0, got {out!r}")
    return out


def optional_positive(name: str, value: object) -> float | None:
    """``None`` (no limit) or a finite float ``> 0``."""
    return None if value is None else positive_scalar(name, value)


def integer_at_least(name: str, value: object, low: int, high: int | None = None) -> int:
    """Python int ``>= low`` (and ``<= high`` when given; ``bool`` is not an integer here).

    Examples
    --------
    >>> integer_at_least("k", 7, 1, high=5)
    Traceback (most recent call last):
    ...
    ValueError: k must be >= 1 and <= 5, got 7
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {describe(value)}")
    out = int(value)
    if out < low or (high is not None and out > high):
        upper = "" if high is None else f" and <= {high}"
        raise ValueError(f"{name} must be >= {low}{upper}, got {out!r}")
    return out


def interval(t0: object, t1: object, *, names: tuple[str, str] = ("t0", "t1")
             ) -> tuple[float, float]:
    """Validate a time interval with ``t1 > t0``."""
    a = finite_scalar(names[0], t0)
    b = finite_scalar(names[1], t1)
    if not b > a:
        raise ValueError(f"{names[1]} must be > {names[0]}, got {names[0]}={a!r}, {names[1]}={b!r}")
    return a, b


def _shape_error(name: str, wanted: str, shape: tuple[int, ...]) -> ValueError:
    return ValueError(f"{name} must have shape {wanted}, got shape {shape}")


def _axes(ndim: int) -> str:
    """A shape of ``ndim`` free lengths, e.g. ``(n0, n1)``."""
    return "(" + ", ".join(f"n{i}" for i in range(ndim)) + ("," if ndim == 1 else "") + ")"


def _all_finite(arr: np.ndarray) -> bool:
    """Whether every element of the float array ``arr`` is finite (``True`` when empty)."""
    if arr.size <= _SMALL:
        return all(map(math.isfinite, arr.ravel().tolist()))
    return bool(np.isfinite(arr).all())


def _finite_error(name: str, arr: np.ndarray) -> ValueError:
    if arr.ndim == 0:
        return ValueError(f"{name} must be finite, got {arr.item()!r}")
    bad = ~np.isfinite(arr)
    if arr.ndim > 1:
        bad = bad.reshape(arr.shape[0], -1).any(axis=1)
    where = np.flatnonzero(bad)[:_LISTED].tolist()
    what = "rows" if arr.ndim > 1 else "indices"
    return ValueError(f"{name} must be finite, got non-finite entries in {what} {where}")


def _real_array(name: str, value, copy: bool) -> np.ndarray:
    try:
        return np.array(value, dtype=float) if copy else np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a real array, got {describe(value)}") from exc


def finite_array(name: str, value: ArrayLike, *, ndim: int | None = None, last: int | None = None,
                 shape: tuple[int, ...] | None = None, wanted: str | None = None
                 ) -> np.ndarray:
    """Return a float64 copy of ``value``, checked for finiteness and shape.

    Parameters
    ----------
    name : str
        The argument's name, for the messages.
    value : array_like
    ndim : int, optional
        Required number of axes.
    last : int, optional
        Required length of the last axis.
    shape : tuple of int, optional
        Required shape.
    wanted : str, optional
        How the messages spell the required shape (e.g. ``"(d,) with d >= 1"``); by
        default it is made from ``ndim``, ``last`` or ``shape``.

    Examples
    --------
    >>> finite_array("p0", [1.0, 2.0], shape=(3,))
    Traceback (most recent call last):
    ...
    ValueError: p0 must have shape (3,), got shape (2,)
    """
    arr = _real_array(name, value, copy=True)
    if ndim is not None and arr.ndim != ndim:
        raise _shape_error(name, wanted or _axes(ndim), arr.shape)
    if last is not None and (arr.ndim == 0 or arr.shape[-1] != last):
        raise _shape_error(name, wanted or f"(..., {last})", arr.shape)
    if shape is not None and arr.shape != tuple(shape):
        raise _shape_error(name, wanted or str(tuple(shape)), arr.shape)
    if not _all_finite(arr):
        raise _finite_error(name, arr)
    return arr


def finite_view(name: str, value: ArrayLike) -> np.ndarray:
    """Like :func:`finite_array` without shape checks, but no copy when ``value`` already is
    a float64 array (the batch paths, where a copy per call would cost more than the work)."""
    arr = _real_array(name, value, copy=False)
    if not _all_finite(arr):
        raise _finite_error(name, arr)
    return arr


def points(name: str, value: ArrayLike, *, min_points: int = 1, series: bool = False,
           copy: bool = True) -> np.ndarray:
    """A finite float array of points, shape ``(N, d)`` (or ``(T, N, d)`` with ``series``),
    ``N >= min_points`` and ``d >= 1``.

    ``copy=False`` returns a view when ``value`` already is a float64 array (never modified
    here).

    Examples
    --------
    >>> points("positions", [[0.0, 0.0]], min_points=2)
    Traceback (most recent call last):
    ...
    ValueError: positions must have shape (N, d) with N >= 2, got shape (1, 2)
    """
    arr = _real_array(name, value, copy)
    ok_ndim = arr.ndim in (2, 3) if series else arr.ndim == 2
    if not ok_ndim or arr.shape[-1] < 1 or arr.shape[-2] < min_points:
        wanted = "(N, d) or (T, N, d)" if series else "(N, d)"
        if min_points > 1:
            wanted += f" with N >= {min_points}"
        raise _shape_error(name, wanted, arr.shape)
    if not _all_finite(arr):
        raise _finite_error(name, arr)
    return arr


def flock_state(positions: ArrayLike, velocities: ArrayLike, *, min_boids: int = 2
                ) -> tuple[np.ndarray, np.ndarray]:
    """A flock state: two finite float arrays of one shape ``(N, d)``, ``N >= min_boids``.

    Returns float64 arrays (views when the input already is float64; never modified here).

    Examples
    --------
    >>> flock_state([[0.0, 0.0], [1.0, 0.0]], [[0.0, 0.0]])
    Traceback (most recent call last):
    ...
    ValueError: velocities must have shape (2, 2), got shape (1, 2)
    """
    p = _real_array("positions", positions, copy=False)
    v = _real_array("velocities", velocities, copy=False)
    if p.ndim != 2 or p.shape[0] < min_boids or p.shape[1] < 1:
        raise _shape_error("positions", f"(N, d) with N >= {min_boids}", p.shape)
    if v.shape != p.shape:
        raise _shape_error("velocities", str(p.shape), v.shape)
    if not _all_finite(p):
        raise _finite_error("positions", p)
    if not _all_finite(v):
        raise _finite_error("velocities", v)
    return p, v


def neighbour_indices(name: str, value: ArrayLike, n: int | None = None, *, k_min: int = 0,
                      distinct: bool = False, leading: tuple[int, ...] | None = None
                      ) -> np.ndarray:
    """Neighbour lists: an integer array ``(N, k)`` of indices in ``[0, n)``.

    Parameters
    ----------
    name : str
    value : array_like of int, shape (N, k)
        Row ``i`` lists the neighbours of boid ``i``, never ``i`` itself.
    n : int, optional
        Number of boids (default: the number of rows); the array must then have ``n`` rows.
    k_min : int
        Least number of columns (at most ``n - 1`` columns either way, when ``k_min >= 1``).
    distinct : bool
        Also require that no row repeats an index.
    leading : tuple of int, optional
        Instead of ``(N, k)`` rows of one state, lists of shape ``leading + (k,)`` (e.g.
        ``(T, N)``) whose indices point into the second-to-last axis; the own-index rule is
        then not checked.

    Returns
    -------
    array of intp

    Examples
    --------
    >>> neighbour_indices("neighbours", [[1], [1]])
    Traceback (most recent call last):
    ...
    ValueError: neighbours must not list a boid as its own neighbour, got rows [1]
    """
    arr = np.asarray(value)
    if leading is not None:
        if arr.ndim != len(leading) + 1 or arr.shape[:-1] != tuple(leading):
            raise _shape_error(name, str(tuple(leading) + ("k",)).replace("'", ""), arr.shape)
        size = leading[-1]
    else:
        rows = "N" if n is None else str(n)
        if arr.ndim != 2 or (n is not None and arr.shape[0] != n):
            raise _shape_error(name, f"({rows}, k)", arr.shape)
        size = arr.shape[0] if n is None else n
        k = arr.shape[1]
        if k_min >= 1 and not k_min <= k < size:
            raise _shape_error(name, f"({rows}, k) with {k_min} <= k < N = {size}", arr.shape)
    if arr.size and (not np.issubdtype(arr.dtype, np.integer) or arr.dtype == bool):
        raise TypeError(f"{name} must be an integer array, got dtype {arr.dtype}")
    arr = arr.astype(np.intp, copy=False)
    if not arr.size:
        return arr
    lo, hi = int(arr.min()), int(arr.max())
    if lo < 0 or hi >= size:
        raise ValueError(f"{name} must hold indices in [0, {size}), got range [{lo}, {hi}]")
    if leading is None:
        own = (arr == np.arange(arr.shape[0])[:, None]).any(axis=1)
        if own.any():
            raise ValueError(f"{name} must not list a boid as its own neighbour, got rows "
                             f"{np.flatnonzero(own)[:_LISTED].tolist()}")
    if distinct and arr.shape[-1] > 1:
        flat = arr.reshape(-1, arr.shape[-1])
        srt = np.sort(flat, axis=1)
        dup = (srt[:, 1:] == srt[:, :-1]).any(axis=1)
        if dup.any():
            i = int(np.flatnonzero(dup)[0])
            raise ValueError(f"{name} must not repeat an index within a row, got row {i} = "
                             f"{flat[i].tolist()}")
    return arr


def distinct_points(name: str, value: np.ndarray, *, atol: float = 0.0) -> None:
    """Raise unless no two rows of the points ``value`` (shape ``(N, d)``) are within
    ``atol`` of each other (``atol = 0``: no two are equal).

    Examples
    --------
    >>> distinct_points("positions", np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]))
    Traceback (most recent call last):
    ...
    ValueError: positions must hold distinct points, got rows 0 and 2 at distance 0.0
    """
    from scipy.spatial import cKDTree  # imported on use: primitives load without SciPy

    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[0] < 2:
        return
    pairs = cKDTree(arr).query_pairs(r=float(atol), output_type="ndarray")
    if pairs.shape[0]:
        i, j = sorted(min(pairs.tolist()))
        dist = float(np.linalg.norm(arr[i] - arr[j]))
        raise ValueError(f"{name} must hold distinct points, got rows {i} and {j} at "
                         f"distance {dist!r}")
