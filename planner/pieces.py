"""Piecewise-polynomial motion as plain arrays, aligned on common breakpoints.

The planner's inner loop compares a candidate plan with the predicted centre and with every
predicted neighbour, exactly, on the union of their breakpoints. This module holds the array
form used there -- :class:`Pieces`, ``breaks (M + 1,)`` in absolute time and
``coeffs (M, m + 1, d)`` ascending in the local time of each piece -- and the vectorised
operations on it: cutting a :class:`~primitives.trajectory.Trajectory` to the horizon
(coasting past its end, as the planner's contract says), re-expanding many pieces at once
(a batched Taylor shift), putting several motions on one grid, and the squared norm of
vector pieces. Nothing here assumes two spatial dimensions.
"""

from __future__ import annotations

from bisect import bisect_right
from functools import cache
from math import comb
from typing import NamedTuple

import numpy as np

from primitives.tolerances import TIME_ATOL
from primitives.trajectory import Trajectory

__all__ = [
    "Pieces",
    "shift",
    "from_trajectory",
    "from_polynomials",
    "stack_on_grid",
    "union_breaks",
    "on_grid",
    "sqnorm",
    "derivative",
    "evaluate",
    "evaluate_list",
    "values",
    "pad_degree",
]


class Pieces(NamedTuple):
    """Piecewise-polynomial motion.

    Attributes
    ----------
    breaks : array, shape (M + 1,)
        Increasing absolute times.
    coeffs : array, shape (M, m + 1, d)
        Ascending coefficients in ``tau = t - breaks[k]`` on piece ``k``.
    """

    breaks: np.ndarray
    coeffs: np.ndarray

    @property
    def t0(self) -> float:
        return float(self.breaks[0])

    @property
    def t1(self) -> float:
        return float(self.breaks[-1])


@cache
def _shift_tables(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Binomials ``C(k, j)``, exponents ``k - j`` and the mask ``k >= j`` for degree ``n - 1``."""
    j = np.arange(n)[:, None]
    k = np.arange(n)[None, :]
    binom = np.array([[comb(kk, jj) if kk >= jj else 0 for kk in range(n)] for jj in range(n)],
                     dtype=float)
    return binom, np.clip(k - j, 0, None), (k >= j)


def shift(coeffs: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Batched Taylor shift: ``sigma -> x_r(sigma + h_r)`` for every row ``r``.

    Parameters
    ----------
    coeffs : array, shape (n, m + 1, d)
    h : array, shape (n,)

    Returns
    -------
    array, shape (n, m + 1, d)
    """
    m1 = coeffs.shape[1]
    if m1 == 1:
        return coeffs.copy()
    binom, expo, mask = _shift_tables(m1)
    powers = h[:, None] ** np.arange(m1)  # (n, m + 1)
    S = binom * np.where(mask, powers[:, expo], 0.0)  # (n, m + 1, m + 1)
    return S @ coeffs


def pad_degree(coeffs: np.ndarray, m1: int) -> np.ndarray:
    """Zero-pad ``coeffs (M, k, d)`` to ``(M, m1, d)`` (``m1 >= k``)."""
    if coeffs.shape[1] == m1:
        return coeffs
    out = np.zeros((coeffs.shape[0], m1, coeffs.shape[2]))
    out[:, : coeffs.shape[1]] = coeffs
    return out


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
    k = np.clip(np.searchsorted(p.breaks, ts, side="right") - 1, 0, p.coeffs.shape[0] - 1)
    c = derivative(p.coeffs, order)[k]  # (n, m + 1, d)
    tau = (ts - p.breaks[k])[:, None]
    out = c[:, -1].copy()
    for i in range(c.shape[1] - 2, -1, -1):
        out = out * tau + c[:, i]
    return out


def derivative(coeffs: np.ndarray, order: int = 1) -> np.ndarray:
    """Derivative of ``order`` of the pieces ``coeffs (M, m + 1, ...)`` (power axis 1)."""
    c = coeffs
    for _ in range(order):
        if c.shape[1] <= 1:
            return np.zeros_like(c[:, :1])
        k = np.arange(1, c.shape[1], dtype=float).reshape((1, -1) + (1,) * (c.ndim - 2))
        c = c[:, 1:] * k
    return c


def from_polynomials(breaks: np.ndarray, coeffs: np.ndarray, t0: float, tf: float) -> Pieces:
    """Cut the pieces ``(breaks, coeffs)`` to ``[t0, tf]``, coasting past their end.

    ``breaks[0]`` must not be later than ``t0`` (up to the time tolerance).

    Raises
    ------
    ValueError
        If the motion starts after ``t0``.
    """
    tol = TIME_ATOL * (1.0 + abs(t0) + abs(tf)) * 1e3
    if breaks[0] > t0 + tol:
        raise ValueError(f"the prediction starts at t={float(breaks[0])!r}, after the plan's "
                         f"start t0={t0!r}")
    b_end = float(breaks[-1])
    if b_end < tf - tol:
        # Coast from the end state (position and velocity of the last piece at its end).
        last = Pieces(breaks[-2:], coeffs[-1:])
        pe, ve = evaluate(last, b_end, 0), evaluate(last, b_end, 1)
        tail = np.zeros((1,) + coeffs.shape[1:])
        tail[0, 0] = pe
        if coeffs.shape[1] > 1:
            tail[0, 1] = ve
        else:  # constant pieces: make room for the velocity term
            tail = np.zeros((1, 2, coeffs.shape[2]))
            tail[0, 0], tail[0, 1] = pe, ve
            coeffs = pad_degree(coeffs, 2)
        coeffs = np.concatenate([coeffs, tail])
        breaks = np.concatenate([breaks, [tf]])
        if b_end <= t0 + tol:  # the prediction ends before the horizon starts
            breaks = np.array([b_end, tf])
            coeffs = tail
    inner = breaks[(breaks > t0 + tol) & (breaks < tf - tol)]
    new_breaks = np.concatenate(([t0], inner, [tf]))
    starts = new_breaks[:-1]
    mids = 0.5 * (new_breaks[:-1] + new_breaks[1:])
    idx = np.clip(np.searchsorted(breaks, mids, side="right") - 1, 0, coeffs.shape[0] - 1)
    return Pieces(new_breaks, shift(coeffs[idx], starts - breaks[idx]))


def from_trajectory(traj: Trajectory, t0: float, tf: float) -> Pieces:
    """The polynomial pieces of ``traj`` on ``[t0, tf]``, coasting past its end.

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


def _end_states(last: np.ndarray, h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity at ``sigma = h_r`` of every piece ``last[r]`` (rows
    ``(m + 1, d)``), by Horner's rule on all rows at once: row by row the same operations,
    in the same order, as on each piece alone."""
    m = last.shape[1]
    hc = h[:, None]
    pe = last[:, -1]
    for i in range(m - 2, -1, -1):
        pe = pe * hc + last[:, i]
    if m == 1:
        return pe, np.zeros_like(pe)
    ve = last[:, -1] * (m - 1)
    for i in range(m - 2, 0, -1):
        ve = ve * hc + last[:, i] * i
    return pe, ve


def stack_on_grid(parts, t0: float, tf: float, names=None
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
    tol = TIME_ATOL * (1.0 + abs(t0) + abs(tf)) * 1e3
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
        allc = np.concatenate([c if c.shape[1] == m1 else pad_degree(c, m1)
                               for _, c in parts])
        h = [t0 - b0 for b0 in starts_at]
        if any(h):
            allc = shift(allc, np.array(h))
        return np.array([t0, tf]), allc[:, None]
    if short_parts:
        # Coast each short motion from its end state up to tf (all of them at once).
        m1 = max(m1, 2)
        last = np.stack([pad_degree(parts[j][1][-1:], m1)[0] for j in short_parts])
        h = np.array([float(parts[j][0][-1]) - float(parts[j][0][-2]) for j in short_parts])
        pe, ve = _end_states(last, h)
        tails = np.zeros((len(short_parts), 1, m1, last.shape[2]))
        tails[:, 0, 0], tails[:, 0, 1] = pe, ve
        for k, j in enumerate(short_parts):
            b, c = parts[j]
            parts[j] = (np.concatenate((b, (tf,))),
                        np.concatenate([pad_degree(c, m1), tails[k]]))
    allb = np.concatenate([b for b, _ in parts])
    inner = allb[(allb > t0 + tol) & (allb < tf - tol)]
    grid = np.unique(np.concatenate(([t0], inner, [tf])))
    grid = grid[np.concatenate(([True], np.diff(grid) > tol))]
    if grid.shape[0] == 1:
        grid = np.array([t0, tf])
    grid[0], grid[-1] = t0, tf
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


def union_breaks(*all_breaks: np.ndarray) -> np.ndarray:
    """Sorted union of breakpoint arrays sharing first and last entries, near-duplicates merged."""
    b = np.unique(np.concatenate(all_breaks))
    t0, tf = float(all_breaks[0][0]), float(all_breaks[0][-1])
    tol = TIME_ATOL * (1.0 + abs(t0) + abs(tf)) * 1e3
    keep = np.concatenate(([True], np.diff(b) > tol))
    b = b[keep]
    if b.shape[0] > 1 and b[-1] != tf:
        b[-1] = tf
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
    mids = 0.5 * (grid[:-1] + grid[1:])
    idx = np.clip(np.searchsorted(p.breaks, mids, side="right") - 1, 0, p.coeffs.shape[0] - 1)
    h = starts - p.breaks[idx]
    if not h.any():  # already expanded at the grid's starts (a zero shift is the identity)
        return c[idx]
    return shift(c[idx], h)


@cache
def _sqnorm_index(n: int) -> np.ndarray:
    """Matrix summing the ``n x n`` outer products along anti-diagonals, shape (n*n, 2n - 1)."""
    A = np.zeros((n * n, 2 * n - 1))
    for i in range(n):
        for j in range(n):
            A[i * n + j, i + j] = 1.0
    return A


def sqnorm(c: np.ndarray) -> np.ndarray:
    """``|x(tau)|^2`` of vector pieces as scalar polynomials.

    Parameters
    ----------
    c : array, shape (..., m + 1, d)

    Returns
    -------
    array, shape (..., 2m + 1)
    """
    n = c.shape[-2]
    outer = c @ c.swapaxes(-1, -2)  # (..., n, n)
    return outer.reshape(c.shape[:-2] + (n * n,)) @ _sqnorm_index(n)
