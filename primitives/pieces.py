"""The piecewise-polynomial core: motion as breakpoints and local coefficients.

Every trajectory the library reasons about exactly -- a candidate plan, a neighbour's
predicted plan, the neighbourhood centre, an executed motion -- is, or is recorded as,
polynomial pieces: :class:`Pieces` ``(breaks, coeffs)``, ``breaks (M + 1,)`` increasing
absolute times and ``coeffs (M, m + 1, d)`` the ascending coefficients of piece ``k`` in its
local time ``tau = t - breaks[k]``. This module holds the one implementation of every
operation on that layout that the rest of the library uses:

* evaluation (Horner's rule) of many pieces or many rows at once, :func:`horner`,
  :func:`values`, :func:`evaluate`; derivatives, :func:`derivative`;
* the Taylor shift (re-expansion of a piece at another origin), :func:`shift`, and the
  pieces of a motion re-expanded at given times, :func:`taylor_at`;
* products: :func:`dot` and :func:`sqnorm` of vector pieces, scalar polynomials row by row;
* breakpoints: :func:`union_breaks`, cutting a motion to a window (coasting past its end),
  :func:`from_polynomials`, putting many motions on one grid, :func:`stack_on_grid`,
  :func:`on_grid`, :func:`merged`, joining and compacting pieces, :func:`concat`,
  :func:`compact`.

Scalar-polynomial questions (real roots, extrema, first crossings) are in
:mod:`primitives.polynomial`, Bernstein bounds in :mod:`primitives.bounds`; both are built on
the kernels here. Nothing here assumes two spatial dimensions.

Examples
--------
>>> import numpy as np
>>> from primitives import pieces
>>> p = pieces.Pieces(np.array([0.0, 1.0, 2.0]),
...                   np.array([[[0.0], [1.0]], [[1.0], [2.0]]]))   # x = t, then 1 + 2 tau
>>> pieces.values(p, np.array([0.5, 1.5]))
array([[0.5],
       [2. ]])
>>> pieces.shift(p.coeffs[:1], np.array([1.0]))[0, :, 0]           # x(1 + sigma) = 1 + sigma
array([1., 1.])
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Sequence
from functools import cache
from math import comb
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .tolerances import break_tol
from .validation import finite_array

if TYPE_CHECKING:  # the arcs and trajectories import this module
    from .arcs import Arc
    from .trajectory import Trajectory

__all__ = [
    "Pieces",
    "checked",
    "horner",
    "derivative",
    "antiderivative",
    "shift",
    "taylor_at",
    "pad_degree",
    "dot",
    "sqnorm",
    "evaluate",
    "evaluate_list",
    "values",
    "end_states",
    "locate",
    "union_breaks",
    "from_polynomials",
    "from_trajectory",
    "stack_on_grid",
    "on_grid",
    "merged",
    "concat",
    "compact",
    "segment_min",
]


class Pieces(NamedTuple):
    """Piecewise-polynomial motion (immutable; unpacks as ``breaks, coeffs``).

    Build it with :func:`checked` from user input (validated, arrays made read-only);
    ``Pieces(breaks, coeffs)`` trusts its arguments, for inner loops.

    Attributes
    ----------
    breaks : array, shape (M + 1,)
        Increasing absolute times.
    coeffs : array, shape (M, m + 1, d)
        Ascending coefficients in ``tau = t - breaks[k]`` on piece ``k``.

    Examples
    --------
    >>> import numpy as np
    >>> p = Pieces(np.array([0.0, 2.0]), np.array([[[1.0, 0.0], [0.0, 1.0]]]))
    >>> p.t0, p.t1, p.dim, p.degree
    (0.0, 2.0, 2, 1)
    """

    breaks: np.ndarray
    coeffs: np.ndarray

    @property
    def t0(self) -> float:
        """Start time."""
        return float(self.breaks[0])

    @property
    def t1(self) -> float:
        """End time."""
        return float(self.breaks[-1])

    @property
    def dim(self) -> int:
        """Spatial dimension ``d``."""
        return int(self.coeffs.shape[2])

    @property
    def degree(self) -> int:
        """Polynomial degree ``m`` of the (zero-padded) pieces."""
        return int(self.coeffs.shape[1]) - 1


def checked(breaks: ArrayLike, coeffs: ArrayLike, *, name: str = "pieces") -> Pieces:
    """Validated, read-only :class:`Pieces` from user input.

    Parameters
    ----------
    breaks : array_like, shape (M + 1,)
        Strictly increasing finite times.
    coeffs : array_like, shape (M, m + 1, d)
        Finite ascending local coefficients.
    name : str
        Used in error messages.

    Raises
    ------
    ValueError
        On non-finite values, inconsistent shapes or breaks that do not increase.

    Examples
    --------
    >>> checked([0.0, 1.0], [[[0.0], [1.0]]]).t1
    1.0
    >>> checked([0.0, 0.0], [[[0.0]]])
    Traceback (most recent call last):
    ...
    ValueError: pieces breaks must be strictly increasing, got [0.0, 0.0]
    """
    b = finite_array(f"{name} breaks", breaks, ndim=1)
    c = finite_array(f"{name} coeffs", coeffs, ndim=3)
    if b.shape[0] < 2 or c.shape[0] != b.shape[0] - 1 or c.shape[1] < 1:
        raise ValueError(f"{name} must have breaks (M+1,) and coeffs (M, m+1, d), got "
                         f"shapes {b.shape} and {c.shape}")
    if np.any(np.diff(b) <= 0.0):
        raise ValueError(f"{name} breaks must be strictly increasing, got {b.tolist()!r}")
    b, c = b.copy(), c.copy()
    b.setflags(write=False)
    c.setflags(write=False)
    return Pieces(b, c)


# -- evaluation and derivatives ------------------------------------------------------------
def horner(c: np.ndarray, tau: ArrayLike) -> np.ndarray:
    """Row-wise Horner evaluation: row ``r`` of ``c`` at the local time(s) ``tau[r]``.

    Parameters
    ----------
    c : array, shape (n, q, ...)
        ``n`` polynomials (scalar rows ``(n, q)`` or vector pieces ``(n, q, d)``), power
        axis 1, ascending.
    tau : array, shape (n,) or (n, r)
        One time per row, or ``r`` times per row.

    Returns
    -------
    array, shape ``(n,) + c.shape[2:]`` or ``(n, r) + c.shape[2:]``

    Examples
    --------
    >>> import numpy as np
    >>> horner(np.array([[1.0, 2.0], [0.0, 1.0]]), np.array([3.0, 4.0]))   # 1 + 2t, t
    array([7., 4.])
    """
    tau = np.asarray(tau, dtype=float)
    cols = np.moveaxis(c, 1, 0)  # (q, n, ...)
    if tau.ndim == 2:
        cols = cols[:, :, None]  # (q, n, 1, ...)
    t = tau.reshape(tau.shape + (1,) * (c.ndim - 2))
    out = np.zeros(np.broadcast_shapes(t.shape, cols.shape[1:])) + cols[-1]
    for k in range(cols.shape[0] - 2, -1, -1):
        out = out * t + cols[k]
    return out


def derivative(coeffs: np.ndarray, order: int = 1) -> np.ndarray:
    """Derivative of ``order`` of the polynomials ``coeffs (n, q, ...)`` (power axis 1).

    Examples
    --------
    >>> import numpy as np
    >>> derivative(np.array([[1.0, 2.0, 3.0]]))       # d/dt (1 + 2t + 3t^2)
    array([[2., 6.]])
    """
    c = coeffs
    for _ in range(order):
        if c.shape[1] <= 1:
            return np.zeros_like(c[:, :1])
        k = np.arange(1, c.shape[1], dtype=float).reshape((1, -1) + (1,) * (c.ndim - 2))
        c = c[:, 1:] * k
    return c


def antiderivative(coeffs: np.ndarray) -> np.ndarray:
    """The antiderivative vanishing at ``tau = 0`` of ``coeffs (n, q, ...)`` (power axis 1):
    shape (n, q + 1, ...).

    Examples
    --------
    >>> import numpy as np
    >>> antiderivative(np.array([[2.0, 6.0]]))        # integral of 2 + 6t
    array([[0., 2., 3.]])
    """
    k = np.arange(1, coeffs.shape[1] + 1, dtype=float).reshape((1, -1) + (1,) * (coeffs.ndim - 2))
    return np.concatenate([np.zeros_like(coeffs[:, :1]), coeffs / k], axis=1)


@cache
def _shift_tables(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Binomials ``C(k, j)``, exponents ``k - j`` and the mask ``k >= j`` for degree ``n - 1``."""
    j = np.arange(n)[:, None]
    k = np.arange(n)[None, :]
    binom = np.array([[comb(kk, jj) if kk >= jj else 0 for kk in range(n)] for jj in range(n)],
                     dtype=float)
    for a in (binom,):
        a.setflags(write=False)
    return binom, np.clip(k - j, 0, None), (k >= j)


def shift(coeffs: np.ndarray, h: ArrayLike) -> np.ndarray:
    """Batched Taylor shift: ``sigma -> x_r(sigma + h_r)`` for every row ``r``.

    ``x(sigma + h) = sum_k c_k sum_j C(k, j) h^(k-j) sigma^j``, one matrix product per row.

    Parameters
    ----------
    coeffs : array, shape (..., m + 1) or (..., m + 1, d)
        Scalar rows or vector pieces, with any leading axes ``...``.
    h : array, shape (...)

    Returns
    -------
    array, the shape of ``coeffs``

    Examples
    --------
    >>> import numpy as np
    >>> shift(np.array([[0.0, 0.0, 1.0]]), np.array([2.0]))   # t^2 at t = 2 + sigma
    array([[4., 4., 1.]])
    """
    coeffs = np.asarray(coeffs, dtype=float)
    h = np.asarray(h, dtype=float)
    m1 = coeffs.shape[h.ndim]
    if m1 == 1:
        return coeffs.copy()
    binom, expo, mask = _shift_tables(m1)
    powers = h[..., None] ** np.arange(m1)  # (..., m + 1)
    S = binom * np.where(mask, powers[..., expo], 0.0)  # (..., m + 1, m + 1)
    if coeffs.ndim == h.ndim + 1:  # scalar rows
        return (S @ coeffs[..., None])[..., 0]
    return S @ coeffs


def pad_degree(coeffs: np.ndarray, m1: int) -> np.ndarray:
    """Zero-pad ``coeffs (M, k, d)`` to ``(M, m1, d)`` (``m1 >= k``)."""
    if coeffs.shape[1] == m1:
        return coeffs
    out = np.zeros((coeffs.shape[0], m1) + coeffs.shape[2:])
    out[:, : coeffs.shape[1]] = coeffs
    return out


@cache
def _sqnorm_index(n: int) -> np.ndarray:
    """Matrix summing the ``n x n`` outer products along anti-diagonals, shape (n*n, 2n - 1)."""
    A = np.zeros((n * n, 2 * n - 1))
    for i in range(n):
        for j in range(n):
            A[i * n + j, i + j] = 1.0
    A.setflags(write=False)
    return A


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a(tau) . b(tau)`` of vector pieces as scalar polynomials.

    Parameters
    ----------
    a, b : array, shape (..., m + 1, d)

    Returns
    -------
    array, shape (..., 2m + 1)

    Examples
    --------
    >>> import numpy as np
    >>> dot(np.array([[1.0, 0.0], [0.0, 1.0]]), np.array([[0.0, 1.0], [1.0, 0.0]]))
    array([0., 2., 0.])
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    n = max(a.shape[-2], b.shape[-2])
    if a.shape[-2] != n:
        a = np.concatenate([a, np.zeros(a.shape[:-2] + (n - a.shape[-2], a.shape[-1]))], -2)
    if b.shape[-2] != n:
        b = np.concatenate([b, np.zeros(b.shape[:-2] + (n - b.shape[-2], b.shape[-1]))], -2)
    return _products(a, b)


def _products(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``sum_i a_i b_j`` gathered on ``i + j``: the scalar polynomial ``a . b`` of two vector
    pieces of one degree, shape (..., 2m + 1)."""
    n = a.shape[-2]
    outer = a @ b.swapaxes(-1, -2)  # (..., n, n)
    return outer.reshape(outer.shape[:-2] + (n * n,)) @ _sqnorm_index(n)


def sqnorm(c: np.ndarray) -> np.ndarray:
    """``|x(tau)|^2`` of vector pieces as scalar polynomials.

    Parameters
    ----------
    c : array, shape (..., m + 1, d)

    Returns
    -------
    array, shape (..., 2m + 1)

    Examples
    --------
    >>> import numpy as np
    >>> sqnorm(np.array([[1.0, 0.0], [0.0, 1.0]]))       # |(1, t)|^2 = 1 + t^2
    array([1., 0., 1.])
    """
    return _products(c, c)


def locate(breaks: np.ndarray, t: ArrayLike) -> np.ndarray:
    """Index of the piece holding each time in ``t`` (right-continuous at breaks; times
    before the start or past the end map to the first or last piece)."""
    return np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, breaks.shape[0] - 2)


def evaluate(p: Pieces, t: float, order: int = 0) -> np.ndarray:
    """Value (or derivative of ``order``) of the motion at the scalar time ``t``, shape (d,).

    Uses the piece that starts at or before ``t`` (right-continuous at breaks), the last
    piece at the final time.
    """
    return np.array(evaluate_list(p, t, order), dtype=float)


def evaluate_list(p: Pieces, t: float, order: int = 0) -> list[float]:
    """:func:`evaluate` as a list of ``d`` Python floats (for callers computing on floats)."""
    breaks = p.breaks.tolist()
    k = min(max(bisect_right(breaks, t) - 1, 0), p.coeffs.shape[0] - 1)
    c = derivative(p.coeffs[k: k + 1], order)[0] if order else p.coeffs[k]
    tau = float(t - breaks[k])
    # Horner's rule on floats, axis by axis (the same operations as on the (d,) rows).
    rows = c.tolist()
    out = rows[-1]
    for row in reversed(rows[:-1]):
        out = [x * tau + a for x, a in zip(out, row, strict=True)]
    return out


def values(p: Pieces, ts: np.ndarray, order: int = 0) -> np.ndarray:
    """Values (or derivatives of ``order``) at the times ``ts (n,)``, shape (n, d)."""
    k = locate(p.breaks, ts)
    return horner(derivative(p.coeffs, order)[k], ts - p.breaks[k])


def end_states(last: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity at ``sigma = h_r`` of every piece ``last[r]`` (rows
    ``(m + 1, d)``), shapes (n, d) and (n, d)."""
    return horner(last, h), horner(derivative(last), h)


def taylor_at(p: Pieces, t: np.ndarray, at: np.ndarray | None = None) -> np.ndarray:
    """The motion re-expanded at each time of ``t (n,)``: shape (n, m + 1, d).

    Row ``q`` is the piece that holds ``at[q]`` (default ``t[q]``) re-expanded at ``t[q]``,
    so ``[:, 0]`` are positions and ``[:, 1]`` velocities there.
    """
    idx = locate(p.breaks, t if at is None else at)
    return shift(p.coeffs[idx], t - p.breaks[idx])


# -- breakpoints, windows and grids -------------------------------------------------------
def union_breaks(*all_breaks: np.ndarray, lo: float | None = None,
                 hi: float | None = None) -> np.ndarray:
    """Sorted union of breakpoint arrays on ``[lo, hi]``, near-duplicates merged.

    ``lo`` and ``hi`` default to the first and last entries of ``all_breaks[0]``; breaks
    within :func:`~primitives.tolerances.break_tol` of each other (or of the ends) are one.

    Examples
    --------
    >>> import numpy as np
    >>> union_breaks(np.array([0.0, 1.0, 3.0]), np.array([0.0, 2.0, 3.0 - 1e-13]))
    array([0., 1., 2., 3.])
    """
    lo = float(all_breaks[0][0]) if lo is None else lo
    hi = float(all_breaks[0][-1]) if hi is None else hi
    tol = break_tol(lo, hi)
    inner = [b[(b > lo + tol) & (b < hi - tol)] for b in all_breaks]
    b = np.unique(np.concatenate([[lo]] + inner + [[hi]]))
    b = b[np.concatenate(([True], np.diff(b) > tol))]
    if b.shape[0] == 1:
        b = np.array([lo, hi])
    b[0], b[-1] = lo, hi
    return b


def on_grid(p: Pieces, grid: np.ndarray, m1: int | None = None, *,
            copy: bool = True) -> np.ndarray:
    """Coefficients of ``p`` re-expanded at the start of every interval of ``grid``.

    Parameters
    ----------
    p : Pieces
        Covering ``[grid[0], grid[-1]]``; every break of ``p`` should be in ``grid``.
    grid : array, shape (G + 1,)
    m1 : int, optional
        Pad to this many coefficients.
    copy : bool
        ``False`` returns ``p.coeffs`` itself when ``p`` is already on ``grid`` (for callers
        that only read the result).

    Returns
    -------
    array, shape (G, m1, d)
    """
    c = p.coeffs if m1 is None else pad_degree(p.coeffs, m1)
    if p.breaks.shape[0] == grid.shape[0] and p.breaks.tolist() == grid.tolist():
        return c if c is not p.coeffs or not copy else c.copy()
    starts = grid[:-1]
    idx = locate(p.breaks, 0.5 * (grid[:-1] + grid[1:]))
    h = starts - p.breaks[idx]
    if not h.any():  # already expanded at the grid's starts (a zero shift is the identity)
        return c[idx]
    return shift(c[idx], h)


def merged(a: Pieces, b: Pieces, lo: float, hi: float
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two motions on the union of their breakpoints inside ``[lo, hi]``.

    Returns
    -------
    breaks : array, shape (M + 1,)
    ca, cb : array, shape (M, m + 1, d)
        Local coefficients of ``a`` and ``b`` on each merged piece, zero-padded to a common
        degree.
    """
    grid = union_breaks(a.breaks, b.breaks, lo=lo, hi=hi)
    m1 = max(a.coeffs.shape[1], b.coeffs.shape[1])
    return grid, on_grid(a, grid, m1), on_grid(b, grid, m1)


def _coast_tail(c_last: np.ndarray, h: float) -> np.ndarray:
    """A coasting piece ``(1, max(m + 1, 2), d)`` from the end state of the piece ``c_last``
    of length ``h``."""
    pe, ve = end_states(c_last[None], np.array([h]))
    tail = np.zeros((1, max(c_last.shape[0], 2), c_last.shape[1]))
    tail[0, 0], tail[0, 1] = pe[0], ve[0]
    return tail


def from_polynomials(breaks: np.ndarray, coeffs: np.ndarray, t0: float, tf: float) -> Pieces:
    """Cut the pieces ``(breaks, coeffs)`` to ``[t0, tf]``, coasting past their end.

    ``breaks[0]`` must not be later than ``t0`` (up to :func:`~primitives.tolerances.break_tol`).

    Raises
    ------
    ValueError
        If the motion starts after ``t0``.
    """
    tol = break_tol(t0, tf)
    if breaks[0] > t0 + tol:
        raise ValueError(f"the prediction starts at t={float(breaks[0])!r}, after the plan's "
                         f"start t0={t0!r}")
    b_end = float(breaks[-1])
    if b_end < tf - tol:
        # Coast from the end state (position and velocity of the last piece at its end).
        tail = _coast_tail(coeffs[-1], b_end - float(breaks[-2]))
        coeffs = np.concatenate([pad_degree(coeffs, tail.shape[1]), tail])
        breaks = np.concatenate([breaks, [tf]])
        if b_end <= t0 + tol:  # the prediction ends before the horizon starts
            breaks = np.array([b_end, tf])
            coeffs = tail
    inner = breaks[(breaks > t0 + tol) & (breaks < tf - tol)]
    new_breaks = np.concatenate(([t0], inner, [tf]))
    idx = locate(breaks, 0.5 * (new_breaks[:-1] + new_breaks[1:]))
    return Pieces(new_breaks, shift(coeffs[idx], new_breaks[:-1] - breaks[idx]))


def from_trajectory(traj: Trajectory | Arc, t0: float, tf: float) -> Pieces:
    """The polynomial pieces of a trajectory on ``[t0, tf]``, coasting past its end.

    Parameters
    ----------
    traj : Trajectory or Arc
        Anything with ``polynomial_pieces()``.

    Raises
    ------
    ValueError
        If ``traj`` is not polynomial in time or starts after ``t0``.
    """
    try:
        breaks, coeffs = traj.polynomial_pieces()
    except NotImplementedError as exc:
        raise ValueError(f"predictions must be polynomial in time, got arc kinds "
                         f"{traj.kinds}") from exc
    return from_polynomials(np.asarray(breaks, dtype=float), np.asarray(coeffs, dtype=float),
                            t0, tf)


def stack_on_grid(parts: Sequence[tuple[ArrayLike, ArrayLike]], t0: float, tf: float,
                  names: Sequence[str] | None = None
                  ) -> tuple[np.ndarray, np.ndarray]:
    """Several motions cut to ``[t0, tf]`` (coasting past their ends) on one common grid.

    Parameters
    ----------
    parts : sequence of (breaks (M_j + 1,), coeffs (M_j, m_j + 1, d))
        Polynomial pieces of each motion; each must start at or before ``t0``.
    t0, tf : float
    names : sequence of str, optional
        Names used in error messages.

    Returns
    -------
    grid : array, shape (G + 1,)
        Union of all breakpoints inside ``(t0, tf)``, with ``t0`` and ``tf``.
    coeffs : array, shape (J, G, m + 1, d)
        Every motion re-expanded at the start of every grid interval (common degree).

    Raises
    ------
    ValueError
        If a motion starts after ``t0``.
    """
    tol = break_tol(t0, tf)
    parts = list(parts)
    single = True  # every motion is one piece covering the horizon
    starts_at = []
    short_parts = []  # motions that end before tf: a coasting piece is appended
    late, short = t0 + tol, tf - tol
    m1 = 0
    for j, (b, c) in enumerate(parts):
        bl = b.tolist()
        if bl[0] > late:
            name = names[j] if names is not None else f"parts[{j}]"
            raise ValueError(f"{name} starts at t={bl[0]!r}, after the plan's start "
                             f"t0={t0!r}")
        starts_at.append(bl[0])
        if bl[-1] < short:
            short_parts.append(j)
            single = False
        elif len(bl) != 2:
            single = False
        m1 = max(m1, c.shape[1])
    if single:  # the common case of predictions: the grid is the horizon itself
        allc = np.concatenate([pad_degree(c, m1) for _, c in parts])
        h = [t0 - b0 for b0 in starts_at]
        if any(h):
            allc = shift(allc, np.array(h))
        return np.array([t0, tf]), allc[:, None]
    if short_parts:
        # Coast each short motion from its end state up to tf (all of them at once).
        m1 = max(m1, 2)
        last = np.stack([pad_degree(parts[j][1][-1:], m1)[0] for j in short_parts])
        h = np.array([float(parts[j][0][-1]) - float(parts[j][0][-2]) for j in short_parts])
        pe, ve = end_states(last, h)
        tails = np.zeros((len(short_parts), 1, m1, last.shape[2]))
        tails[:, 0, 0], tails[:, 0, 1] = pe, ve
        for k, j in enumerate(short_parts):
            b, c = parts[j]
            parts[j] = (np.concatenate((b, (tf,))),
                        np.concatenate([pad_degree(c, m1), tails[k]]))
    grid = union_breaks(*(b for b, _ in parts), lo=t0, hi=tf)
    starts = grid[:-1]
    mids = 0.5 * (grid[:-1] + grid[1:])
    J = len(parts)
    lo = min(float(b[0]) for b, _ in parts)
    hi = max(float(b[-1]) for b, _ in parts)
    off = 2.0 * (hi - lo) + 1.0
    sizes = np.array([c.shape[0] for _, c in parts])
    base = np.concatenate(([0], np.cumsum(sizes)[:-1]))
    keys = np.concatenate([b[:-1] - lo + j * off for j, (b, _) in enumerate(parts)])
    q = (mids - lo)[None, :] + off * np.arange(J)[:, None]
    idx = np.searchsorted(keys, q.ravel(), side="right") - 1
    first = np.repeat(base, grid.shape[0] - 1)
    last = np.repeat(base + sizes - 1, grid.shape[0] - 1)
    idx = np.minimum(np.maximum(idx, first), last)
    allc = np.concatenate([pad_degree(c, m1) for _, c in parts])
    alls = np.concatenate([b[:-1] for b, _ in parts])
    h = np.broadcast_to(starts, (J, starts.shape[0])).reshape(-1) - alls[idx]
    out = shift(allc[idx], h)
    return grid, out.reshape(J, grid.shape[0] - 1, m1, allc.shape[2])


def concat(parts: Sequence[tuple[np.ndarray, np.ndarray]]) -> Pieces:
    """Consecutive motions ``(breaks, coeffs)`` joined into one (common degree); each part
    starts where the previous one ends."""
    m1 = max(c.shape[1] for _, c in parts)
    breaks = [parts[0][0][:1]] + [b[1:] for b, _ in parts]
    return Pieces(np.concatenate(breaks), np.concatenate([pad_degree(c, m1) for _, c in parts]))


def compact(b: np.ndarray, c: np.ndarray, tol: float) -> Pieces:
    """Drop pieces not longer than ``tol`` (a neighbour absorbs them; the polynomial is
    evaluated at most ``tol`` past its end) and trailing zero coefficients (at least two
    coefficients are kept)."""
    keep = np.diff(b) > tol
    if not keep.all():
        if not keep.any():
            keep[np.argmax(np.diff(b))] = True
        starts, coeffs = b[:-1][keep], c[keep]
        if starts[0] > b[0]:
            coeffs = coeffs.copy()
            coeffs[0] = shift(coeffs[:1], np.array([b[0] - starts[0]]))[0]
            starts = starts.copy()
            starts[0] = b[0]
        b, c = np.concatenate((starts, b[-1:])), coeffs
    used = np.nonzero(np.any(c != 0.0, axis=(0, 2)))[0]
    w = max(2, int(used[-1]) + 1 if used.size else 2)
    return Pieces(b, c[:, :w])


def segment_min(d0: np.ndarray, d1: np.ndarray, length: float) -> np.ndarray:
    """``min over tau in [0, L] of |d0 + d1 tau|`` for rows of ``(P, d)`` arrays (the
    closest approach of a linear relative motion).

    Examples
    --------
    >>> import numpy as np
    >>> segment_min(np.array([[-1.0, 1.0]]), np.array([[1.0, 0.0]]), 2.0)
    array([1.])
    """
    dd = np.sum(d1 * d1, axis=1)
    tau = np.where(dd > 0.0, -np.sum(d0 * d1, axis=1) / np.where(dd > 0.0, dd, 1.0), 0.0)
    tau = np.clip(tau, 0.0, length)
    return np.linalg.norm(d0 + d1 * tau[:, None], axis=1)
