"""Exact tools on polynomial pieces.

A *vector polynomial piece* is an array ``c`` of shape ``(m + 1, d)`` holding ascending
coefficients in local time, ``x(tau) = sum_k c[k] tau**k``; a *scalar polynomial* is a 1-D
array of ascending coefficients. Everything the planner and the verification need to know
about constraints along polynomial motion (first crossing of a level, largest and smallest
value, extrema of speed and control) is answered here with real polynomial roots, never by
sampling. An interval on which a polynomial's Bernstein coefficients keep one sign has no
root there (:func:`root_free`), and :func:`real_roots` skips the eigenvalues then.
"""

from __future__ import annotations

from functools import cache
from math import comb

import numpy as np
from numpy.typing import ArrayLike

from . import pieces as _pc
from .tolerances import (
    ROOT_IMAG_RTOL,
    ROOT_MOVE_RTOL,
    ROOT_NEAR_REAL_RTOL,
    ROOT_PAD_RTOL,
    ROOT_POLISH_RTOL,
    ROOT_RESIDUAL_RTOL,
    TRIM_RTOL,
)

_At = tuple[float, float]  # (value, tau)

__all__ = [
    "polyval",
    "polyder",
    "taylor_shift",
    "dot",
    "real_roots",
    "real_roots_batch",
    "rowval",
    "root_free",
    "bernstein_matrix",
    "extrema",
    "first_crossing",
    "norm_extrema",
    "distance_squared",
]


def polyval(c: ArrayLike, tau: ArrayLike) -> np.ndarray:
    """Evaluate a (vector) polynomial with ascending coefficients ``c`` at ``tau``.

    Parameters
    ----------
    c : array, shape (m + 1,) or (m + 1, d)
    tau : float or array, shape (n,)

    Returns
    -------
    array, shape ``c.shape[1:]`` for scalar ``tau``, ``(n,) + c.shape[1:]`` otherwise.

    Examples
    --------
    >>> polyval([1.0, 0.0, 2.0], [0.0, 1.0, 2.0])          # 1 + 2 t^2
    array([1., 3., 9.])
    """
    c = np.asarray(c, dtype=float)
    tau = np.asarray(tau, dtype=float)
    return _pc.horner(c[None], tau.reshape(1, -1))[0].reshape(tau.shape + c.shape[1:])


def rowval(f: np.ndarray, tau: ArrayLike) -> np.ndarray:
    """Row-wise evaluation of scalar polynomials: ``f (n, q)`` at ``tau (n,)`` or ``(n, r)``
    (Horner's rule, :func:`primitives.pieces.horner`).

    Examples
    --------
    >>> import numpy as np
    >>> rowval(np.array([[0.0, 1.0], [1.0, 1.0]]), np.array([[1.0, 2.0], [1.0, 2.0]]))
    array([[1., 2.],
           [2., 3.]])
    """
    return _pc.horner(np.asarray(f, dtype=float), tau)


def polyder(c: np.ndarray, m: int = 1) -> np.ndarray:
    """Derivative of order ``m`` (ascending coefficients, power axis first).

    Examples
    --------
    >>> polyder([1.0, 2.0, 3.0])
    array([2., 6.])
    """
    return _pc.derivative(np.asarray(c, dtype=float)[None], m)[0]


def taylor_shift(c: np.ndarray, h: float) -> np.ndarray:
    """Coefficients of ``sigma -> x(sigma + h)``: the same polynomial re-expanded at ``h``,
    ``x(sigma + h) = sum_k c_k sum_j C(k, j) h^(k-j) sigma^j``.

    Examples
    --------
    >>> taylor_shift([0.0, 0.0, 1.0], 1.0)                  # t^2 = (1 + sigma)^2
    array([1., 2., 1.])
    """
    return _pc.shift(np.asarray(c, dtype=float)[None], np.array([float(h)]))[0]


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Scalar polynomial ``a(tau) . b(tau)`` for vector pieces of shape (m + 1, d).

    Examples
    --------
    >>> dot([[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 1.0]])   # |(1, t)|^2
    array([1., 0., 1.])
    """
    return _pc.dot(np.asarray(a, dtype=float), np.asarray(b, dtype=float))


def distance_squared(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Scalar polynomial ``|a(tau) - b(tau)|^2`` for two vector pieces on the same interval.

    Examples
    --------
    >>> distance_squared([[0.0, 0.0], [1.0, 0.0]], [[1.0, 0.0]])   # |(t - 1, 0)|^2
    array([ 1., -2.,  1.])
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    m = max(a.shape[0], b.shape[0])
    diff = np.zeros((m, a.shape[1]))
    diff[: a.shape[0]] += a
    diff[: b.shape[0]] -= b
    return _pc.sqnorm(diff)


def _trim(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=float)
    scale = np.max(np.abs(c)) if c.size else 0.0
    if scale == 0.0:
        return c[:1] * 0.0
    keep = np.nonzero(np.abs(c) > TRIM_RTOL * scale)[0]
    return c[: keep[-1] + 1]


@cache
def bernstein_matrix(n: int) -> np.ndarray:
    """``(n, n)`` matrix ``B`` taking the coefficients of a polynomial of degree ``n - 1`` on
    ``[0, 1]`` (ascending) to its Bernstein coefficients: ``b = c @ B``, with
    ``B[i, k] = C(k, i) / C(n - 1, i)`` for ``i <= k``. The Bernstein coefficients enclose
    the polynomial's range on ``[0, 1]`` (the first and last are its end values). Read-only.
    """
    deg = n - 1
    B = np.zeros((n, n))
    for k in range(n):
        for i in range(k + 1):
            B[i, k] = comb(k, i) / comb(deg, i)
    B.setflags(write=False)
    return B


def root_free(c: np.ndarray, lo: float, hi: float) -> bool:
    """Whether the scalar polynomial ``c`` provably has no real root in ``[lo, hi]``.

    True when its Bernstein coefficients on ``[lo, hi]`` (widened by the pad of
    :func:`real_roots`) all have one sign and clear zero by ``ROOT_RESIDUAL_RTOL`` times the
    size of its terms: the polynomial is then bounded away from zero there (the Bernstein
    coefficients enclose its range), so it has no root, simple or multiple, nor a near-double
    root that :func:`real_roots` would keep. ``False`` says nothing (a root may or may not
    be there). Costs a few small matrix products, far less than the eigenvalues.
    """
    c = np.asarray(c, dtype=float)
    n = c.shape[0]
    if n <= 1:
        return bool(n == 0 or c[0] != 0.0)
    pad = ROOT_PAD_RTOL * (1.0 + abs(hi - lo))
    a, h = lo - pad, (hi - lo) + 2.0 * pad
    local = taylor_shift(c, a) * h ** np.arange(n)
    b = (local @ bernstein_matrix(n)).tolist()
    X = max(abs(a), abs(a + h))
    size = 0.0  # sum_k |c_k| X^k: the size of c's terms anywhere on the interval
    for ck in reversed(c.tolist()):
        size = size * X + abs(ck)
    size = max(size, sum(map(abs, local.tolist())))
    margin = 2.0 * ROOT_RESIDUAL_RTOL * size
    return min(b) > margin or max(b) < -margin


def real_roots(c: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Sorted real roots of the scalar polynomial ``c`` in the closed interval ``[lo, hi]``.

    The rule is :func:`real_roots_batch`'s, on one row; an interval on which the Bernstein
    coefficients keep one sign (:func:`root_free`) is settled without eigenvalues. An
    identically zero polynomial has no isolated roots and returns an empty array.

    Examples
    --------
    >>> real_roots([-1.0, 0.0, 1.0], -2.0, 0.5)               # t^2 - 1
    array([-1.])
    >>> real_roots([1.0, -2.0, 1.0], 0.0, 2.0)       # (t - 1)^2: a double root, twice
    array([1., 1.])
    """
    c = _trim(c)
    if c.shape[0] <= 1 or root_free(c, lo, hi):
        return np.empty(0)
    r = real_roots_batch(c[None], lo, hi)[0]
    return r[~np.isnan(r)]


def real_roots_batch(f: np.ndarray, lo: ArrayLike = 0.0, hi: ArrayLike = 1.0) -> np.ndarray:
    """Real roots of every row of ``f (n, q)`` in ``[lo_r, hi_r]``, sorted, ``NaN``-padded.

    The one root finder of the library. Leading coefficients below ``TRIM_RTOL`` times a
    row's largest are dropped (its effective degree); rows are grouped by degree and the
    roots are the eigenvalues of each group's companion matrices. A value whose imaginary
    part is below ``ROOT_IMAG_RTOL * (1 + |z|)`` is real. A multiple real root comes out as a
    cluster of nearly real values (a double root as ``x +- i*O(sqrt(eps))``): a value with
    an imaginary part below ``ROOT_NEAR_REAL_RTOL * (1 + |z|)`` is moved to the nearby
    critical point (guarded Newton steps on ``f'``) and kept, as a root, when the polynomial
    nearly vanishes there (``|f(x)| <= ROOT_RESIDUAL_RTOL`` times the size of its terms), so
    tangential touches are found to about ``eps`` rather than ``sqrt(eps)``. Two guarded
    Newton steps polish every root; roots within ``ROOT_PAD_RTOL (1 + |hi - lo|)`` outside the
    interval are clipped to it.

    Parameters
    ----------
    f : array, shape (n, q)
        Ascending coefficients, one polynomial per row.
    lo, hi : float or array, shape (n,)
        The interval of each row.

    Returns
    -------
    array, shape (n, max(q - 1, 1))
        Row ``r`` holds the roots of row ``r`` in increasing order, then ``NaN``.

    Examples
    --------
    >>> import numpy as np
    >>> real_roots_batch(np.array([[-1.0, 0.0, 1.0], [-1.0, 1.0, 0.0]]), -2.0, 2.0)
    array([[-1.,  1.],
           [ 1., nan]])
    """
    f = np.asarray(f, dtype=float)
    n, q = f.shape
    out = np.full((n, max(q - 1, 1)), np.nan)
    if q <= 1 or n == 0:
        return out
    lo = np.broadcast_to(np.asarray(lo, dtype=float), (n,))
    hi = np.broadcast_to(np.asarray(hi, dtype=float), (n,))
    scale = np.max(np.abs(f), axis=1)
    big = np.abs(f) > TRIM_RTOL * scale[:, None]
    deg = np.where(big.any(axis=1), q - 1 - np.argmax(big[:, ::-1], axis=1), 0)
    for d in np.unique(deg).tolist():
        if d < 1:
            continue
        rows = np.nonzero(deg == d)[0]
        # Rejected Newton trials may overflow; the guards below discard them.
        with np.errstate(over="ignore", invalid="ignore"):
            out[rows, :d] = _roots_of_degree(f[rows, : d + 1], lo[rows], hi[rows])
    return out


def _roots_of_degree(c: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """:func:`real_roots_batch` on rows ``c (g, d + 1)`` of exact degree ``d``: (g, d)."""
    g, n1 = c.shape
    d = n1 - 1
    comp = np.zeros((g, d, d))
    comp[:, 0, :] = -c[:, d - 1:: -1] / c[:, d: d + 1]
    if d > 1:
        comp[:, np.arange(1, d), np.arange(d - 1)] = 1.0
    z = np.linalg.eigvals(comp)  # (g, d)
    az = 1.0 + np.abs(z)
    # Values far outside the interval are no candidates: the Newton steps below move a value
    # by at most (ROOT_MOVE_RTOL + 2 ROOT_POLISH_RTOL) (1 + |x|), well inside this margin.
    margin = (10.0 * ROOT_MOVE_RTOL * (1.0 + np.abs(lo) + np.abs(hi)))[:, None]
    inside = (z.real >= lo[:, None] - margin) & (z.real <= hi[:, None] + margin)
    near = inside & (np.abs(z.imag) <= ROOT_NEAR_REAL_RTOL * az)
    real = near & (np.abs(z.imag) <= ROOT_IMAG_RTOL * az)
    x = np.where(near, z.real, 0.0)
    dc = _pc.derivative(c)
    pair = near & ~real
    if pair.any():
        # A multiple root's real part is only good to ~sqrt(eps); move it to the nearby
        # critical point of c (Newton on c', guarded), where |c| is smallest, and test c there.
        d2c = _pc.derivative(dc)
        y = x
        for _ in range(3):
            gv, dg = rowval(dc, y), rowval(d2c, y)
            ok = np.abs(dg) > 0.0
            trial = y - np.where(ok, gv / np.where(ok, dg, 1.0), 0.0)
            better = np.abs(rowval(c, trial)) <= np.abs(rowval(c, y))
            near_y = np.abs(trial - y) <= ROOT_MOVE_RTOL * (1.0 + np.abs(y))
            y = np.where(better & near_y, trial, y)
        x = np.where(pair, y, x)
        size = rowval(np.abs(c), np.abs(x))
        keep = near & (real | (np.abs(rowval(c, x)) <= ROOT_RESIDUAL_RTOL * size))
    else:
        keep = real
    for _ in range(2):
        # Newton polish, a step kept only where it lowers |c| (near a multiple root the
        # derivative is rounding noise and an unguarded step can throw the root away).
        fv = rowval(c, x)
        dv = rowval(dc, x)
        ok = np.abs(dv) > 0.0
        trial = x - np.where(ok, fv / np.where(ok, dv, 1.0), 0.0)
        small = np.abs(trial - x) <= ROOT_POLISH_RTOL * (1.0 + np.abs(x))
        x = np.where(small & (np.abs(rowval(c, trial)) < np.abs(fv)), trial, x)
    pad = (ROOT_PAD_RTOL * (1.0 + np.abs(hi - lo)))[:, None]
    keep &= (x >= lo[:, None] - pad) & (x <= hi[:, None] + pad)
    x = np.where(keep, np.clip(x, lo[:, None], hi[:, None]), np.nan)
    return np.sort(x, axis=1)


def extrema(c: np.ndarray, lo: float, hi: float) -> tuple[_At, _At]:
    """Smallest and largest value of a scalar polynomial on ``[lo, hi]``.

    Returns
    -------
    ((min_value, tau_min), (max_value, tau_max))
    """
    c = np.asarray(c, dtype=float)
    cand = np.concatenate(([lo, hi], real_roots(polyder(c), lo, hi)))
    vals = polyval(c, cand)
    i, j = int(np.argmin(vals)), int(np.argmax(vals))
    return (float(vals[i]), float(cand[i])), (float(vals[j]), float(cand[j]))


def first_crossing(c: np.ndarray, level: float, lo: float, hi: float, *,
                   above: bool = True, atol: float = 0.0) -> float | None:
    """Earliest ``tau`` in ``[lo, hi]`` at which the scalar polynomial goes past ``level``.

    With ``above=True`` this is the first time at which ``c(tau) > level + atol`` is about to
    hold (the start of the first sub-interval where the polynomial exceeds the level); with
    ``above=False`` the first time it drops below ``level - atol``. Returns ``None`` when it
    never does. If the level is already exceeded at ``lo`` the answer is ``lo``.
    """
    c = np.array(c, dtype=float)
    sign = 1.0 if above else -1.0
    f = sign * c
    f[0] -= sign * level + atol
    # f > 0 marks a violation; look at every root and at the interval ends.
    cand = np.concatenate(([lo], real_roots(f, lo, hi), [hi]))
    if polyval(f, lo) > 0.0:
        return float(lo)
    for a, b in zip(cand[:-1], cand[1:], strict=True):
        if b - a <= 0.0:
            continue
        if polyval(f, 0.5 * (a + b)) > 0.0:
            return float(a)
    return None


def norm_extrema(c: np.ndarray, lo: float, hi: float) -> tuple[_At, _At]:
    """Smallest and largest Euclidean norm of a vector piece on ``[lo, hi]``, with the times."""
    (mn, tmn), (mx, tmx) = extrema(dot(c, c), lo, hi)
    return (float(np.sqrt(max(mn, 0.0))), tmn), (float(np.sqrt(max(mx, 0.0))), tmx)
