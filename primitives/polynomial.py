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

from .tolerances import ROOT_IMAG_RTOL, ROOT_NEAR_REAL_RTOL, ROOT_RESIDUAL_RTOL

_At = tuple[float, float]  # (value, tau)

__all__ = [
    "polyval",
    "polyder",
    "taylor_shift",
    "taylor_shifts",
    "dot",
    "real_roots",
    "root_free",
    "bernstein_matrix",
    "extrema",
    "first_crossing",
    "norm_extrema",
    "distance_squared",
]


def polyval(c: np.ndarray, tau) -> np.ndarray:
    """Evaluate a (vector) polynomial with ascending coefficients ``c`` at ``tau``.

    Parameters
    ----------
    c : array, shape (m + 1,) or (m + 1, d)
    tau : float or array, shape (n,)

    Returns
    -------
    array, shape ``c.shape[1:]`` for scalar ``tau``, ``(n,) + c.shape[1:]`` otherwise.
    """
    c = np.asarray(c, dtype=float)
    tau = np.asarray(tau, dtype=float)
    t = tau.reshape(tau.shape + (1,) * (c.ndim - 1))
    out = np.zeros(tau.shape + c.shape[1:]) + c[-1]
    for k in range(c.shape[0] - 2, -1, -1):
        out = out * t + c[k]
    return out


def polyder(c: np.ndarray, m: int = 1) -> np.ndarray:
    """Derivative of order ``m`` (ascending coefficients, power axis first)."""
    c = np.asarray(c, dtype=float)
    for _ in range(m):
        if c.shape[0] <= 1:
            return np.zeros((1,) + c.shape[1:])
        k = np.arange(1, c.shape[0], dtype=float).reshape((-1,) + (1,) * (c.ndim - 1))
        c = c[1:] * k
    return c


def taylor_shift(c: np.ndarray, h: float) -> np.ndarray:
    """Coefficients of ``sigma -> x(sigma + h)``: the same polynomial re-expanded at ``h``,
    ``x(sigma + h) = sum_k c_k sum_j C(k, j) h^(k-j) sigma^j``."""
    c = np.asarray(c, dtype=float)
    C, E = _shift_parts(c.shape[0])
    return np.tensordot(C * float(h) ** E, c, axes=(0, 0))


def taylor_shifts(c: np.ndarray, h: np.ndarray) -> np.ndarray:
    """:func:`taylor_shift` of many pieces at once: ``c (K, n, ...)`` re-expanded at
    ``h (K,)``, piece by piece."""
    c = np.asarray(c, dtype=float)
    h = np.asarray(h, dtype=float)
    n = c.shape[1]
    C, E = _shift_parts(n)
    P = C[None] * h[:, None, None] ** E[None]  # P[k, i, j]: c_i's weight in sigma^j
    return np.einsum("kij,ki...->kj...", P, c)


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Scalar polynomial ``a(tau) . b(tau)`` for vector pieces of shape (m + 1, d)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    out = np.zeros(a.shape[0] + b.shape[0] - 1)
    for axis in range(a.shape[1]):
        out = out + np.convolve(a[:, axis], b[:, axis])
    return out


def distance_squared(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Scalar polynomial ``|a(tau) - b(tau)|^2`` for two vector pieces on the same interval."""
    m = max(a.shape[0], b.shape[0])
    diff = np.zeros((m, a.shape[1]))
    diff[: a.shape[0]] += a
    diff[: b.shape[0]] -= b
    return dot(diff, diff)


def _trim(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, dtype=float)
    scale = np.max(np.abs(c)) if c.size else 0.0
    if scale == 0.0:
        return c[:1] * 0.0
    keep = np.nonzero(np.abs(c) > 1e-14 * scale)[0]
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


@cache
def _shift_parts(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Binomials ``C(k, j)`` (zero for ``j > k``) and exponents ``max(k - j, 0)``, ``(n, n)``
    indexed ``[k, j]``: ``c @ (C * h**E)`` re-expands ``c`` at ``h`` (a Taylor shift)."""
    k = np.arange(n)[:, None]
    j = np.arange(n)[None, :]
    C = np.array([[comb(a, b) if b <= a else 0 for b in range(n)] for a in range(n)],
                 dtype=float)
    E = np.maximum(k - j, 0).astype(float)
    C.setflags(write=False)
    E.setflags(write=False)
    return C, E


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
    pad = 1e-12 * (1.0 + abs(hi - lo))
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

    Roots come from the companion-matrix eigenvalues, each polished by Newton steps; an
    identically zero polynomial has no isolated roots and returns an empty array. A multiple
    real root comes out of the eigenvalue solver as a cluster of nearly real values (a double
    root as a complex pair ``x +- i*O(sqrt(eps))``); such a value is kept, as its real part,
    when the polynomial nearly vanishes at the critical point next to it
    (``|c(x)| <= ROOT_RESIDUAL_RTOL`` times the size of its terms at ``x``), so tangential
    touches are found too, to about ``eps`` rather than ``sqrt(eps)``.
    """
    c = _trim(c)
    if c.shape[0] <= 1 or root_free(c, lo, hi):
        return np.empty(0)
    z = np.roots(c[::-1])
    near = np.abs(z.imag) <= ROOT_NEAR_REAL_RTOL * (1.0 + np.abs(z))
    real = np.abs(z.imag) <= ROOT_IMAG_RTOL * (1.0 + np.abs(z))
    x = z.real[near]
    dc = polyder(c)
    pair = ~real[near]
    if np.any(pair):
        # A multiple root's real part is only good to ~sqrt(eps); move it to the nearby
        # critical point of c (Newton on c', guarded), where c is smallest, then test c there.
        d2c = polyder(dc)
        y = x[pair]
        for _ in range(3):
            g, dg = polyval(dc, y), polyval(d2c, y)
            ok = np.abs(dg) > 0.0
            trial = y - np.where(ok, g / np.where(ok, dg, 1.0), 0.0)
            better = np.abs(polyval(c, trial)) <= np.abs(polyval(c, y))
            y = np.where(better & (np.abs(trial - y) <= 1e-3 * (1.0 + np.abs(y))), trial, y)
        x = x.copy()
        x[pair] = y
    size = polyval(np.abs(c), np.abs(x))
    keep = real[near] | (np.abs(polyval(c, x)) <= ROOT_RESIDUAL_RTOL * size)
    r = x[keep]
    if r.size == 0:
        return r
    for _ in range(2):
        # Newton polish, a step kept only where it lowers |c| (near a multiple root the
        # derivative is rounding noise and an unguarded step can throw the root away).
        f = polyval(c, r)
        df = polyval(dc, r)
        ok = np.abs(df) > 0.0
        trial = r - np.where(ok, f / np.where(ok, df, 1.0), 0.0)
        small = np.abs(trial - r) <= 1e-4 * (1.0 + np.abs(r))  # a polish, never a jump
        r = np.where(small & (np.abs(polyval(c, trial)) < np.abs(f)), trial, r)
    span = hi - lo
    pad = 1e-12 * (1.0 + abs(span))
    r = r[(r >= lo - pad) & (r <= hi + pad)]
    return np.sort(np.clip(r, lo, hi))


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
