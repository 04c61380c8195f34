"""Whole-flock closed forms: the two-point boundary value problem for many boids at once."""

from __future__ import annotations

import math
import threading

import numpy as np
from numpy.typing import ArrayLike

from . import kernels
from .validation import finite_view

__all__ = ["cubic_coefficients"]

#: Boids per block on the batch path (keeps every temporary inside the CPU caches).
_CHUNK = 8192


def cubic_coefficients(T: ArrayLike, p0: ArrayLike, v0: ArrayLike, p1: ArrayLike, v1: ArrayLike,
                       *, validate: bool = True
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Energy-optimal cubics from ``(p0, v0)`` to ``(p1, v1)`` in time ``T``, vectorised.

    Parameters
    ----------
    T : float or array, shape (...,)
        Durations, ``T > 0``; broadcast against the leading axes of the states.
    p0, v0, p1, v1 : array, shape (..., d)
        Initial and final positions and velocities.
    validate : bool
        Check finiteness, shapes and ``T > 0`` (on by default; the planner's inner loop
        passes already-validated arrays with ``validate=False``).

    Returns
    -------
    u0 : array, shape (..., d)
        Control at the start (``b`` in :func:`primitives.symbolic.cubic_bvp`).
    jerk : array, shape (..., d)
        Constant jerk (``a``), so ``u(t) = u0 + jerk * (t - t0)``.
    energy : array, shape (...,)
        ``1/2 * integral of |u|^2`` over ``[0, T]``.

    Notes
    -----
    Evaluated from :func:`primitives.symbolic.cubic_bvp_weights` in blocks of ``_CHUNK``
    boids; the three results are views of one array.

    Examples
    --------
    >>> from primitives import Cubic, cubic_coefficients
    >>> p0 = np.zeros((3, 2)); v0 = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    >>> p1 = np.ones((3, 2)); v1 = np.zeros((3, 2))
    >>> u0, jerk, energy = cubic_coefficients(2.0, p0, v0, p1, v1)
    >>> u0.shape, jerk.shape, energy.shape
    ((3, 2), (3, 2), (3,))
    >>> print(np.round(energy, 4))
    [1.  1.  1.5]
    >>> one = Cubic.between(0.0, p0[0], v0[0], 2.0, p1[0], v1[0])
    >>> bool(np.allclose(u0[0], one.u0)), round(one.energy(), 4)
    (True, 1.0)
    """
    if not validate:
        return _blocks(T, p0, v0, p1, v1, _CHUNK)
    T, p0, v0, p1, v1 = (_as_real(name, x) for name, x in
                         (("T", T), ("p0", p0), ("v0", v0), ("p1", p1), ("v1", v1)))
    if (p0.ndim == 0 or any(x.shape[-1:] != p0.shape[-1:] for x in (v0, p1, v1))
            or not 0.0 < T.min(initial=np.inf) <= T.max(initial=0.0) < np.inf):
        _check(T, p0, v0, p1, v1)
    # With T finite and positive, the states' finiteness is checked on the result: a
    # non-finite state makes dp or dv non-finite on some axis (IEEE arithmetic never turns
    # inf or nan back into a finite number), hence |dp|^2 or |dv|^2 and the energy. That is
    # one reduction over n numbers instead of a pass over every input; only when it fails
    # are the inputs examined, to name the culprit.
    with np.errstate(all="ignore"):
        out = _blocks(T, p0, v0, p1, v1, _CHUNK)
        if out[2].size and np.isfinite(out[2].sum()):
            return out
    _check(T, p0, v0, p1, v1)
    if out[2].size == 0:
        return out
    # Finite inputs whose results overflow: recompute with the usual floating-point warnings.
    return _blocks(T, p0, v0, p1, v1, _CHUNK)


def _as_real(name, value):
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return finite_view(name, value)  # raises the TypeError naming the argument


def _check(T, p0, v0, p1, v1):
    """The full checks, in argument order; raise ``ValueError`` naming the first bad one."""
    p0 = finite_view("p0", p0)
    if p0.ndim == 0:
        raise ValueError(f"p0 must have a last (space) axis, got shape {p0.shape}")
    v0 = finite_view("v0", v0)
    p1 = finite_view("p1", p1)
    v1 = finite_view("v1", v1)
    for name, arr in (("v0", v0), ("p1", p1), ("v1", v1)):
        if arr.shape[-1:] != p0.shape[-1:]:
            raise ValueError(f"{name} must have last axis {p0.shape[-1]}, got {arr.shape}")
    T = finite_view("T", T)
    if np.any(T <= 0.0):
        raise ValueError(f"T must be > 0, got min(T) = {float(np.min(T))!r}")


def _solve(Tb, p0, v0, p1, v1):
    """One block, no splitting: ``Tb`` carries the trailing unit axis, ``T[..., None]``."""
    return _blocks(np.asarray(Tb, dtype=float)[..., 0], p0, v0, p1, v1, None)


def _blocks(T, p0, v0, p1, v1, chunk):
    T, p0, v0, p1, v1 = (np.asarray(x, dtype=float) for x in (T, p0, v0, p1, v1))
    shape = p0.shape
    if not (p0.ndim and v0.shape == p1.shape == v1.shape == shape and T.shape == shape[:-1]):
        shape = np.broadcast_shapes(T.shape + (1,), p0.shape, v0.shape, p1.shape, v1.shape)
    lead, d = shape[:-1], shape[-1]
    n = math.prod(lead)
    Tf = (T if T.shape == lead else np.broadcast_to(T, lead)).reshape(n)
    states = [(x if x.shape == shape else np.broadcast_to(x, shape)).reshape(n, d)
              for x in (p0, v0, p1, v1)]
    # One allocation for the three results: separate multi-megabyte blocks are returned to
    # the system when the caller drops them and page-fault back in on the next call.
    buf = np.empty(n * (2 * d + 1))
    u0, jerk = buf[:n * d].reshape(n, d), buf[n * d:2 * n * d].reshape(n, d)
    energy = buf[2 * n * d:]
    # Large flocks: work through cache-sized blocks; whole-array temporaries would be fresh
    # multi-megabyte allocations (page faults) for every operation.
    m = n if chunk is None else max(1, min(chunk, n))
    scratch = _scratch(d, m) if chunk is None else _scratch(d, chunk, keep=True)
    for lo in range(0, n, m):
        sl = slice(lo, lo + m)
        k = min(m, n - lo)
        _solve_into(Tf[sl], *(x[sl] for x in states), u0[sl], jerk[sl], energy[sl],
                    *(s[..., :k] for s in scratch))
    return u0.reshape(shape), jerk.reshape(shape), energy.reshape(lead)[()]


_local = threading.local()


def _scratch(d, m, keep=False):
    """Work arrays ``(d, m) x 3`` and ``(m,)``; with ``keep``, reused by later calls.

    Fresh block-sized arrays sit near the allocator's threshold for handing memory back to
    the system, so without reuse each call can page-fault them in again. The cache is per
    thread (NumPy releases the GIL inside the loops) and holds one block size.
    """
    cached = getattr(_local, "scratch", None) if keep else None
    if cached is not None and cached[0] == (d, m):
        return cached[1]
    flat = np.empty((3 * d + 1) * m)
    views = tuple(flat[i * d * m:(i + 1) * d * m].reshape(d, m) for i in range(3)) \
        + (flat[3 * d * m:],)
    if keep:
        _local.scratch = ((d, m), views)
    return views


def _solve_into(T, p0, v0, p1, v1, u0, jerk, energy, dp, dv, tmp, tmp1):
    """Fill ``u0, jerk`` (m, d) and ``energy`` (m,) for one block of ``m`` boids.

    ``dp, dv, tmp`` (d, m) and ``tmp1`` (m,) are scratch. The weights of
    :func:`primitives.symbolic.cubic_bvp_weights` are computed once per boid and the per-axis
    work runs on axis-major ``(d, m)`` views: NumPy runs an ``(m, d) * (m, 1)`` broadcast as
    ``m`` inner loops of length ``d``, about ten times slower than length-``m`` loops.
    """
    a_dp, a_dv, b_dp, b_dv, e_pp, e_pv, e_vv = kernels.cubic_bvp_weights()(T)
    np.multiply(v0.T, T, out=tmp)  # dp = p1 - p0 - v0 T, dv = v1 - v0
    np.subtract(p1.T, p0.T, out=dp)
    np.subtract(dp, tmp, out=dp)
    np.subtract(v1.T, v0.T, out=dv)
    for out, w_p, w_v in ((jerk.T, a_dp, a_dv), (u0.T, b_dp, b_dv)):
        np.multiply(dp, w_p, out=out)
        np.multiply(dv, w_v, out=tmp)
        np.add(out, tmp, out=out)
    # energy = e_pp |dp|^2 + e_pv dp.dv + e_vv |dv|^2
    for i, (x, y, w) in enumerate(((dp, dp, e_pp), (dp, dv, e_pv), (dv, dv, e_vv))):
        np.multiply(x, y, out=tmp)
        np.add.reduce(tmp, axis=0, out=tmp1)
        if i == 0:
            np.multiply(tmp1, w, out=energy)
        else:
            np.multiply(tmp1, w, out=tmp1)
            np.add(energy, tmp1, out=energy)
