"""Validation of the flock arrays shared by the baseline controllers.

Scalar parameters are checked with the library's shared validators
(:mod:`primitives._validate`); every error message names
the argument (or dataclass field) and the offending value, so a wrong call is diagnosed from
the message alone.
"""

from __future__ import annotations

import numpy as np

from primitives._validate import describe

__all__ = [
    "flock_state",
    "neighbour_indices",
    "controls_like",
]


def _float_array(name: str, value) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be a real array, got {name}={describe(value)}") from exc
    return arr


def flock_state(positions, velocities, *, min_boids: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Check a flock state: two finite float arrays of one shape ``(N, d)``,
    ``N >= min_boids``.

    Returns float64 arrays (views when the input already is float64; never modified here).
    """
    p = _float_array("positions", positions)
    v = _float_array("velocities", velocities)
    if p.ndim != 2 or p.shape[0] < min_boids or p.shape[1] < 1:
        raise ValueError(f"positions must have shape (N, d) with N >= {min_boids} and d >= 1, "
                         f"got shape {p.shape}")
    if v.shape != p.shape:
        raise ValueError(f"velocities must have the shape of positions {p.shape}, "
                         f"got shape {v.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError("positions must be finite, got non-finite entries at rows "
                         f"{np.flatnonzero(~np.isfinite(p).all(axis=1))[:5].tolist()}")
    if not np.all(np.isfinite(v)):
        raise ValueError("velocities must be finite, got non-finite entries at rows "
                         f"{np.flatnonzero(~np.isfinite(v).all(axis=1))[:5].tolist()}")
    return p, v


def neighbour_indices(neighbours, n: int) -> np.ndarray:
    """Check ``neighbours``: an integer array ``(n, k)``, ``1 <= k < n``, entries in ``[0, n)``,
    row ``i`` never containing ``i`` and no index twice in a row."""
    arr = np.asarray(neighbours)
    if arr.ndim != 2 or arr.shape[0] != n:
        raise ValueError(f"neighbours must have shape (N, k) = ({n}, k), got shape {arr.shape}")
    k = arr.shape[1]
    if not 1 <= k < n:
        raise ValueError(f"neighbours must have 1 <= k < N = {n} columns, got k={k}")
    if not np.issubdtype(arr.dtype, np.integer) or arr.dtype == bool:
        raise TypeError(f"neighbours must be an integer array, got dtype {arr.dtype}")
    arr = arr.astype(np.intp, copy=False)
    lo, hi = int(arr.min()), int(arr.max())
    if lo < 0 or hi >= n:
        raise ValueError(f"neighbours must hold indices in [0, {n}), got range [{lo}, {hi}]")
    own = arr == np.arange(n)[:, None]
    if own.any():
        i = int(np.flatnonzero(own.any(axis=1))[0])
        raise ValueError(f"neighbours row {i} contains the boid itself (i={i}); "
                         "a neighbourhood excludes its own boid")
    if k > 1:
        srt = np.sort(arr, axis=1)
        dup = (srt[:, 1:] == srt[:, :-1]).any(axis=1)
        if dup.any():
            i = int(np.flatnonzero(dup)[0])
            raise ValueError(f"neighbours row {i} repeats an index: {arr[i].tolist()}")
    return arr


def controls_like(name: str, value, shape: tuple[int, ...]) -> np.ndarray:
    """Finite float array of exactly ``shape``."""
    arr = _float_array(name, value)
    if arr.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got non-finite entries")
    return arr
