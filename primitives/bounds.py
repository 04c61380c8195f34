"""Exact extrema of many scalar polynomials at once, with Bernstein bounds to skip work.

Every constraint the planner checks along a piecewise-polynomial plan is a scalar polynomial
per piece (``g = |p - c|^2 - D^2``, ``|p - p_j|^2 - 4R^2``, ``|v|^2``, ``|u|^2``). The
question is always "what is the largest (or smallest) value over all pieces, and when", and
it is answered exactly: at the interval ends or at a real root of the derivative.

Root finding is the expensive part, so it is done only where it can matter. On ``[0, h]``
the Bernstein coefficients of a polynomial enclose its range, the first and last of them are
the end values, so

* a row whose largest Bernstein coefficient is an end value has its maximum at that end
  (no root needed), and
* a row whose Bernstein upper bound is below the best value already known cannot hold the
  maximum (pruned).

The remaining rows get the real roots of their derivative from the eigenvalues of a batch of
companion matrices, polished by Newton steps.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache
from math import comb

import numpy as np

from .pieces import derivative
from .polynomial import bernstein_matrix, real_roots_batch, rowval
from .tolerances import BERNSTEIN_END_RTOL

__all__ = ["SUBDIVISIONS", "bernstein", "powers", "upper_bounds", "max_over", "min_over",
           "grouped_max", "grouped_max_lists"]


#: Halvings tried on a row whose Bernstein bound is inconclusive before its roots are found.
SUBDIVISIONS: int = 4


@cache
def _split_matrix(n: int) -> np.ndarray:
    """``(n, 2n)`` matrix taking Bernstein coefficients on ``[0, h]`` (degree ``n - 1``) to
    those on ``[0, h/2]`` and ``[h/2, h]`` side by side (de Casteljau at the midpoint)."""
    deg = n - 1
    S = np.zeros((n, 2 * n))
    for i in range(n):
        for k in range(i + 1):
            S[k, i] = comb(i, k) / 2.0**i
        for k in range(i, n):
            S[k, n + i] = comb(deg - i, k - i) / 2.0 ** (deg - i)
    return S


def _subdivided_bounds(b: np.ndarray, level: list, slack: list) -> tuple[list, list]:
    """Which rows of Bernstein coefficients ``b (n, q)`` stay at or below ``level (n,)``
    everywhere, settled by up to :data:`SUBDIVISIONS` halvings; and a bound of each.

    A half is settled when its largest coefficient is at most ``level``, or when that
    coefficient is an end value (within ``slack``) that is at most ``level`` (the half's
    maximum is then that end value). Returns ``settled (n,)`` and, for settled rows, an
    upper bound of the row (``-inf`` elsewhere), as lists."""
    n, q = b.shape
    S = _split_matrix(q)
    owner = list(range(n))
    bound = [-np.inf] * n
    cur = b
    for _ in range(SUBDIVISIONS):
        cur = (cur @ S).reshape(-1, q)
        owner = [o for o in owner for _ in (0, 1)]
        keep = []
        for i, (o, row) in enumerate(zip(owner, cur.tolist(), strict=True)):
            u, e, lv = max(row), max(row[0], row[-1]), level[o]
            if u <= lv:  # below the level everywhere
                bound[o] = max(bound[o], u)
            elif u <= e + slack[o] and e <= lv:  # the half's maximum is an end value
                bound[o] = max(bound[o], e)
            else:
                keep.append(i)
        if not keep:
            owner = []
            break
        if len(keep) < len(owner):
            cur = cur[keep]
            owner = [owner[i] for i in keep]
    open_ = set(owner)
    settled = [o not in open_ for o in range(n)]
    return settled, [bd if ok else -np.inf for bd, ok in zip(bound, settled, strict=True)]


def bernstein(f: np.ndarray, h: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
    """Bernstein coefficients of the rows of ``f (n, q)`` (ascending) on ``[0, h_r]``.

    ``scale`` is ``h[:, None] ** arange(q)`` (:func:`powers`) when the caller has it."""
    q = f.shape[1]
    scaled = f * (powers(h, q) if scale is None else scale)
    return scaled @ bernstein_matrix(q)


def powers(h: np.ndarray, q: int) -> np.ndarray:
    """``h[:, None] ** arange(q)``, shape (n, q): the scaling :func:`bernstein` applies."""
    return h[:, None] ** _exponents(q)


@cache
def _exponents(q: int) -> np.ndarray:
    return np.arange(q)


def upper_bounds(f: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Rigorous upper bound of every row of ``f (n, q)`` on ``[0, h_r]``, shape (n,)."""
    return np.max(bernstein(f, h), axis=1)


def max_over(f: np.ndarray, h: np.ndarray, *, floor: float = -np.inf
             ) -> tuple[float, float, int]:
    """Exact largest value of the rows of ``f (n, q)``, row ``r`` on ``[0, h_r]``.

    Parameters
    ----------
    f : array, shape (n, q)
    h : array, shape (n,)
    floor : float
        Values below ``floor`` are of no interest: if every row stays below it the result
        is only an upper bound ``<= floor`` (found without roots).

    Returns
    -------
    value, tau, row : float, float, int
        The maximum, where (local time in the row's interval) and which row.
    """
    if f.shape[0] == 0:
        return -np.inf, np.nan, -1
    b = bernstein(f, h)
    ub = np.max(b, axis=1)
    ends = np.stack([b[:, 0], b[:, -1]], axis=1)
    endmax = np.max(ends, axis=1)
    r = int(np.argmax(endmax))
    best, tau = float(endmax[r]), (0.0 if ends[r, 0] >= ends[r, 1] else float(h[r]))
    top = float(np.max(ub))
    if top <= best:  # the largest end value is the maximum
        return best, tau, r
    if top <= floor:  # everything is below the floor: a bound is all that is asked for
        return top, np.nan, int(np.argmax(ub))
    slack = BERNSTEIN_END_RTOL * (1.0 + np.max(np.abs(b), axis=1))
    need = (ub > endmax + slack) & (ub > max(best, floor))
    rows = np.nonzero(need)[0]
    if rows.size:
        fr = f[rows]
        roots = real_roots_batch(derivative(fr), 0.0, h[rows])
        nan = np.isnan(roots)
        vals = np.where(nan, -np.inf, rowval(fr, np.where(nan, 0.0, roots)))
        i, j = np.unravel_index(int(np.argmax(vals)), vals.shape)
        if vals[i, j] > best:
            best, tau, r = float(vals[i, j]), float(roots[i, j]), int(rows[i])
    return best, tau, r


def min_over(f: np.ndarray, h: np.ndarray, *, ceiling: float = np.inf
             ) -> tuple[float, float, int]:
    """Exact smallest value of the rows of ``f (n, q)`` (see :func:`max_over`)."""
    v, tau, r = max_over(-f, h, floor=-ceiling)
    return -v, tau, r


def grouped_max(f: np.ndarray, h: np.ndarray, bounds: np.ndarray, floors: np.ndarray,
                decide: np.ndarray | None = None,
                strides: Sequence[int] | np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact largest value of each group of rows (one call for several constraints).

    Parameters
    ----------
    f : array, shape (n, q)
        Scalar polynomials, row ``r`` on ``[0, h_r]``.
    h : array, shape (n,)
    bounds : array of int, shape (g + 1,)
        Group ``k`` is the rows ``bounds[k]:bounds[k + 1]`` (non-empty).
    floors : array, shape (g,)
        Values below the group's floor need not be exact (see :func:`max_over`).
    decide : array of bool, shape (g,), optional
        Groups for which only the side of the floor and the row holding the maximum
        matter: once an end value is above the floor, that value is returned (a lower bound
        of the maximum) without roots, unless a row of another owner might exceed it.
    strides : sequence of int, shape (g,), optional
        Row ``r`` of group ``k`` belongs to owner ``(r - bounds[k]) // strides[k]`` (e.g.
        one neighbour's pieces); by default every row of a group has the same owner.

    Returns
    -------
    values, taus, rows : arrays, shape (g,)
        Per group: the maximum (or an upper bound ``<= floor``, or for a ``decide`` group a
        value above the floor), where (local time, ``NaN`` for a bound) and which row.

    See Also
    --------
    grouped_max_lists : the same on Python sequences (what the planner's checks call).
    """
    v, t, r = grouped_max_lists(f, h, np.asarray(bounds).tolist(),
                                np.asarray(floors, dtype=float).tolist(),
                                None if decide is None else np.asarray(decide).tolist(),
                                None if strides is None else list(strides))
    return np.array(v, dtype=float), np.array(t, dtype=float), np.array(r, dtype=int)


def grouped_max_lists(f: np.ndarray, h: np.ndarray, bounds: list, floors: list,
                      decide: list | None = None, strides: list | None = None, *,
                      scale: np.ndarray | None = None, hl: list | None = None
                      ) -> tuple[list, list, list]:
    """:func:`grouped_max` with the per-group data as lists and the results as lists.

    The vector work (Bernstein coefficients, subdivision, roots) is done on arrays; the
    bookkeeping per group and per row is done on Python floats, which for the few rows of
    one candidate is several times cheaper than NumPy calls on tiny arrays.

    Parameters
    ----------
    f, h : arrays, shapes (n, q) and (n,)
    bounds : list of int, length g + 1
    floors : list of float, length g
    decide : list of bool, length g, optional
    strides : list of int, length g, optional
    scale : array, shape (n, q), optional
        ``h[:, None] ** arange(q)`` when the caller has it (see :func:`bernstein`).
    hl : list of float, length n, optional
        ``h.tolist()`` when the caller has it.

    Returns
    -------
    values, taus, rows : lists, length g
    """
    b = bernstein(f, h, scale)
    q = b.shape[1]
    ub = b.max(axis=1).tolist()
    ends = (b[:, ::q - 1] if q > 1 else b[:, [0, 0]]).tolist()  # end values per row
    em = [e0 if e0 >= e1 else e1 for e0, e1 in ends]
    if hl is None:
        hl = h.tolist()
    ng = len(bounds) - 1
    best, top, low = [], [], True  # per group: best end value, Bernstein top; all below
    for k in range(ng):
        a, z = bounds[k], bounds[k + 1]
        best.append(max(em[a:z]))
        t = max(ub[a:z])
        top.append(t)
        low = low and t <= floors[k]
    taus: dict[int, float] = {}  # times that are not the end holding the row's end value
    if not low:
        _refine(f, h, b, bounds, floors, decide, strides, ub, em, best, taus)
    # Each group's largest value, where and which row (its Bernstein top instead when the
    # group is below its floor and the top is larger: a bound).
    out_v, out_t, out_r = [], [], []
    for k in range(ng):
        a = bounds[k]
        seg = em[a:bounds[k + 1]]
        v = max(seg)
        r = a + seg.index(v)
        if top[k] <= floors[k] and top[k] > v:  # below the floor: a bound suffices
            out_v.append(top[k])
            out_t.append(np.nan)
        else:
            out_v.append(v)
            out_t.append(taus[r] if r in taus else (0.0 if ends[r][0] >= ends[r][1] else hl[r]))
        out_r.append(r)
    return out_v, out_t, out_r


def _refine(f, h, b, bounds, floors, decide, strides, ub, vals, best, taus) -> None:
    """The rows of :func:`grouped_max_lists` whose maximum may be interior and matter:
    settle them by subdivision or find their roots, updating ``vals`` (per row, the end
    value on entry) and ``taus`` (time of a row's value when it is not an end) in place."""
    # Rows whose bound exceeds their group's level (its best end value or its floor).
    over = []
    for k in range(len(bounds) - 1):
        lv = max(best[k], floors[k])
        for r in range(bounds[k], bounds[k + 1]):
            if ub[r] > lv:
                over.append((r, k, lv))
    if not over:
        return
    sub = b[[r for r, _, _ in over]] if len(over) > 1 else b[over[0][0]:over[0][0] + 1]
    # Of those, the rows whose bound is not an end value, up to a slack relative to the size
    # of their Bernstein coefficients: (position in sub, row, group, level, slack).
    need = []
    for i, ((r, k, lv), row) in enumerate(zip(over, sub.tolist(), strict=True)):
        sl = BERNSTEIN_END_RTOL * (1.0 + max(map(abs, row)))
        if ub[r] > vals[r] + sl:
            need.append((i, r, k, lv, sl))
    if decide is not None:
        drop = set()
        for k in sorted({x[2] for x in need}):
            if decide[k] and best[k] > floors[k]:
                # Over the floor already: settled unless another owner's row may be larger.
                if strides is not None:
                    a, s = bounds[k], strides[k]
                    seg = vals[a:bounds[k + 1]]
                    own = seg.index(max(seg)) // s
                    if any((x[1] - a) // s != own for x in need if x[2] == k):
                        continue
                drop.add(k)
        if drop:
            need = [x for x in need if x[2] not in drop]
    if not need:
        return
    # Halving settles most rows that only touch their level at an end, or stay below it,
    # without roots.
    settled, bnd = _subdivided_bounds(sub if len(need) == len(over) else sub[[x[0] for x in need]],
                                      [x[3] for x in need], [x[4] for x in need])
    open_rows = []
    for (_, r, k, _, _), done, bd in zip(need, settled, bnd, strict=True):
        if not done:
            open_rows.append(r)
        elif bd > vals[r] and floors[k] > best[k]:
            # A row settled against the floor (above its group's best end value) reports
            # its bound, not a point value: the group's result is then a bound too.
            vals[r] = bd
            taus[r] = np.nan
    if not open_rows:
        return
    fr = f[open_rows]
    roots = real_roots_batch(derivative(fr), 0.0, h[open_rows])
    nan = np.isnan(roots)
    rv = np.where(nan, -np.inf, rowval(fr, np.where(nan, 0.0, roots)))
    j = np.argmax(rv, axis=1)
    ar = np.arange(len(open_rows))
    for r, v, t in zip(open_rows, rv[ar, j].tolist(), roots[ar, j].tolist(), strict=True):
        if v > vals[r]:
            vals[r] = v
            taus[r] = t
