"""Exact minimum-norm solutions of many small, independent quadratic programs.

Problem, for every batch entry ``b`` (vectorised over the leading axis)::

    minimise |x|^2   subject to   G[b] x <= h[b],      x in R^n,  G[b] of shape (m, n).

This is the Euclidean projection of the origin onto a polyhedron. The solver enumerates
active sets. The optimum ``x*`` is the minimum-norm point of the affine set
``{x : G_S x = h_S}`` for some set ``S`` of at most ``n`` linearly independent constraints
(KKT: ``x* = -G_A^T lambda`` with ``lambda >= 0``; by Caratheodory's theorem the multipliers
can be carried by linearly independent rows, and then ``x*`` lies in their row space and
satisfies them with equality). Every candidate ``x_S = G_S^T (G_S G_S^T)^{-1} h_S`` that is
feasible has ``|x_S| >= |x*|``, and ``x*`` is one of them, so the feasible candidate of least
norm *is* the optimum: no iteration and no convergence test, exact up to rounding (each
candidate is computed through a QR factorisation, so nearly parallel rows lose accuracy like
``cond(G_S)``, and a candidate counts as feasible within ``QP_FEASIBILITY_ATOL/RTOL``). The
cost is the number of candidate sets, ``sum_{s <= n} C(m, s)``, which is small for the
problems met here (``n <= 4``, ``m <= ~12``), and two exact reductions keep it smaller: after
the sets of size 0 and 1, a row whose (unit-row) bound exceeds the best norm found so far can
never be active and is dropped; and the ring below.

Rows that form a convex polygon (e.g. an inner approximation of ``|u| <= u_max``) can be
passed as a *ring* of ``n_ring`` trailing rows in cyclic order: at most two ring rows, and
then adjacent ones, can be active at a feasible point, which prunes the enumeration from
``C(m, s)`` to a few hundred candidates.

Rows are scaled to unit norm first; a zero row ``0 <= h`` is never active and only makes the
problem infeasible when ``h < 0`` (likewise a row so small that ``h / |g|`` overflows).
Infeasible entries are reported (``feasible = False``) with ``x = 0``; nothing is ever NaN.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from itertools import combinations

import numpy as np
from numpy.typing import ArrayLike

from planner.baselines._limits import (
    QP_FEASIBILITY_ATOL,
    QP_FEASIBILITY_RTOL,
    QP_RANK_TOL,
    QP_STRICT_RTOL,
)
from primitives.validation import integer_at_least

__all__ = ["SmallQPResult", "min_norm_qp", "candidate_active_sets"]

#: Largest number of float64 entries of one intermediate (batch x candidates x rows) array.
_CHUNK_ENTRIES: int = 2_000_000

#: Up to this many problems are enumerated as one group (padded to the largest row count).
_SMALL_BATCH: int = 64

#: Relative room above the best norm^2 of the sets of size <= 1 within which larger sets are
#: still searched (rows beyond ``sqrt`` of it are dropped).
_CAP_RTOL: float = 1e-6


@dataclass(frozen=True, slots=True)
class SmallQPResult:
    """Solutions of a batch of minimum-norm QPs.

    Attributes
    ----------
    x : ndarray, shape (B, n)
        Optimal points (zeros where infeasible).
    feasible : ndarray of bool, shape (B,)
        Whether the constraints admit a point (within the feasibility tolerance).
    residual : ndarray, shape (B,)
        ``max_r (G x - h)_r`` of the returned point in the caller's row scaling
        (``<= 0`` up to tolerance when feasible).

    All arrays are read-only.
    """

    x: np.ndarray
    feasible: np.ndarray
    residual: np.ndarray


@lru_cache(maxsize=64)
def _active_sets(n_free: int, n_ring: int, n_vars: int) -> tuple[np.ndarray, ...]:
    by_size: list[list[tuple[int, ...]]] = [[] for _ in range(n_vars + 1)]
    ring = [()] + [(n_free + r,) for r in range(n_ring)]
    if n_ring >= 3:
        ring += [tuple(sorted((n_free + r, n_free + (r + 1) % n_ring))) for r in range(n_ring)]
    elif n_ring == 2:
        ring += [(n_free, n_free + 1)]
    for rc in ring:
        for s in range(0, n_vars - len(rc) + 1):
            for combo in combinations(range(n_free), s):
                by_size[s + len(rc)].append(combo + rc)
    out = []
    for s, sets in enumerate(by_size):
        arr = np.array(sets, dtype=np.intp).reshape(len(sets), s)
        arr.setflags(write=False)
        out.append(arr)
    return tuple(out)


def candidate_active_sets(n_rows: int, n_vars: int, n_ring: int = 0) -> tuple[np.ndarray, ...]:
    """The candidate active sets :func:`min_norm_qp` enumerates.

    Parameters
    ----------
    n_rows : int
        Number of constraints ``m`` (the last ``n_ring`` of them form the ring).
    n_vars : int
        Number of variables ``n``.
    n_ring : int
        Number of trailing ring rows.

    Returns
    -------
    tuple of ndarray
        Entry ``s`` has shape ``(C_s, s)``: the candidate sets of size ``s`` (``s = 0..n``).
    """
    n_rows = integer_at_least("n_rows", n_rows, 0)
    n_vars = integer_at_least("n_vars", n_vars, 1)
    n_ring = integer_at_least("n_ring", n_ring, 0)
    if n_ring > n_rows:
        raise ValueError(f"n_ring must be <= n_rows={n_rows}, got n_ring={n_ring}")
    return _active_sets(n_rows - n_ring, n_ring, n_vars)


def min_norm_qp(G: ArrayLike, h: ArrayLike, *, n_ring: int = 0) -> SmallQPResult:
    """Solve ``min |x|^2 s.t. G x <= h`` exactly for a batch of small problems.

    Parameters
    ----------
    G : array_like, shape (B, m, n)
        Constraint matrices (``m >= 0`` rows, ``n >= 1`` variables).
    h : array_like, shape (B, m)
        Right-hand sides.
    n_ring : int
        The last ``n_ring`` rows of every problem are the sides of a convex polygon in
        cyclic order (see the module notes); 0 for none. With ``n_ring > 0`` the result is
        exact only if that promise holds.

    Returns
    -------
    SmallQPResult
        Optimal points, feasibility flags and residuals.
    """
    G = np.asarray(G, dtype=float)
    h = np.asarray(h, dtype=float)
    if G.ndim != 3 or G.shape[2] < 1:
        raise ValueError(f"G must have shape (B, m, n) with n >= 1, got shape {G.shape}")
    if h.shape != G.shape[:2]:
        raise ValueError(f"h must have shape {G.shape[:2]} (B, m), got shape {h.shape}")
    if not (np.all(np.isfinite(G)) and np.all(np.isfinite(h))):
        raise ValueError("G and h must be finite")
    n_ring = integer_at_least("n_ring", n_ring, 0)
    if n_ring > G.shape[1]:
        raise ValueError(f"n_ring must be <= m={G.shape[1]}, got n_ring={n_ring}")
    return _solve(G, h, n_ring)


def _affine_min_norm(Gs: np.ndarray, hs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-norm solutions of ``G_S x = h_S`` for stacks of unit rows ``Gs (..., s, n)``.

    Modified Gram-Schmidt with one re-orthogonalisation, ``G_S^T = Q R``, then
    ``x = Q R^{-T} h_S``: the error grows like ``cond(G_S)``, not its square (as it would
    through the Gram matrix), which matters for nearly parallel constraints.

    Returns
    -------
    valid : ndarray of bool, shape (...)
        Rows independent (every ``r_tt > QP_RANK_TOL``).
    x : ndarray, shape (..., n)
        Solutions (zeros where not valid).
    """
    s, n = Gs.shape[-2:]
    comp = np.ascontiguousarray(np.moveaxis(Gs, (-2, -1), (0, 1)))   # (s, n, ...)
    rhs = np.moveaxis(hs, -1, 0)                                      # (s, ...)

    def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        out = a[0] * b[0]
        for k in range(1, n):
            out += a[k] * b[k]
        return out

    valid = np.ones(Gs.shape[:-2], dtype=bool)
    qs: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    for t in range(s):
        w = comp[t].copy()                                            # (n, ...)
        rs = [np.zeros(Gs.shape[:-2]) for _ in range(t)]
        for _ in range(2):
            for a, q in enumerate(qs):
                c = dot(q, w)
                w -= c * q
                rs[a] += c
        rtt = np.sqrt(dot(w, w))
        ok = rtt > QP_RANK_TOL
        valid &= ok
        inv = 1.0 / np.where(ok, rtt, 1.0)
        acc = rhs[t].copy()
        for a in range(t):
            acc -= rs[a] * ys[a]
        qs.append(w * inv)
        ys.append(acc * inv)
    x = ys[0] * qs[0]
    for t in range(1, s):
        x += ys[t] * qs[t]
    x = np.where(valid[..., None], np.moveaxis(x, 0, -1), 0.0)
    return valid, x


def _tolerance(hn: np.ndarray, xnorm: np.ndarray, rtol: float = QP_FEASIBILITY_RTOL,
               atol: float = QP_FEASIBILITY_ATOL) -> np.ndarray:
    """Per-row feasibility tolerance ``atol + rtol * max(1, |h_r|, |x|)``."""
    return atol + rtol * np.maximum(np.maximum(1.0, np.abs(hn)), xnorm[..., None])


class _Best:
    """Running best candidate per problem, strictly feasible ones first."""

    def __init__(self, B: int, n: int) -> None:
        self.val = np.full((2, B), np.inf)                       # [strict, loose]
        self.x = np.zeros((2, B, n))

    def offer(self, x: np.ndarray, xx: np.ndarray, res: np.ndarray, hn: np.ndarray,
              valid: np.ndarray, rows: np.ndarray | None = None,
              cap: np.ndarray | None = None) -> None:
        """Candidates ``x (B, c, n)`` with squared norms ``xx (B, c)`` and residuals
        ``res (B, c, m)`` against bounds ``hn (B, 1, m)``; ``rows`` selects the problems and
        candidates with ``xx > cap`` (per problem) are ignored."""
        xn = np.sqrt(xx)
        if cap is not None:
            valid = valid & (xx <= cap[:, None])
        for level, (rtol, atol) in enumerate(((QP_STRICT_RTOL, 0.0),
                                              (QP_FEASIBILITY_RTOL, QP_FEASIBILITY_ATOL))):
            feas = valid & np.all(res <= _tolerance(hn, xn, rtol, atol), axis=-1)
            val = np.where(feas, xx, np.inf)
            j = np.argmin(val, axis=1)
            vj = val[np.arange(val.shape[0]), j]
            cur = self.val[level] if rows is None else self.val[level, rows]
            better = vj < cur
            if better.any():
                target = np.flatnonzero(better) if rows is None else rows[better]
                self.val[level, target] = vj[better]
                self.x[level, target] = x[better, j[better]]

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        strict = np.isfinite(self.val[0])
        val = np.where(strict, self.val[0], self.val[1])
        x = np.where(strict[:, None], self.x[0], self.x[1])
        return val, x


def _solve(G: np.ndarray, h: np.ndarray, n_ring: int = 0) -> SmallQPResult:
    """Exact solve of validated inputs (see :func:`min_norm_qp`); the last ``n_ring`` rows are
    the ring. Rows with huge scaled bounds may overflow to inf in intermediate norms; such
    candidates simply never win."""
    with np.errstate(over="ignore"):
        return _solve_impl(G, h, n_ring)


def _solve_impl(G: np.ndarray, h: np.ndarray, n_ring: int) -> SmallQPResult:
    B, m, n = G.shape
    n_free = m - n_ring
    amax = np.max(np.abs(G), axis=2, initial=0.0)                # (B, m); scaled first so
    zero = amax == 0.0                                           # tiny rows do not underflow
    amax = np.where(zero, 1.0, amax)
    Ga = G / amax[..., None]
    norms = np.where(zero, 1.0, np.linalg.norm(Ga, axis=2))      # in [1, sqrt(n)]
    Gn = Ga / norms[..., None]
    with np.errstate(under="ignore"):
        hn = (h / amax) / norms
    # rows that can never be active: zero rows and rows whose scaled bound overflowed
    inactive = zero | ~np.isfinite(hn)
    rows_ok = np.all(~inactive | (hn >= 0.0) | (zero & (h >= -QP_FEASIBILITY_ATOL)), axis=1)
    hchk = np.where(inactive, np.inf, hn)                        # what the checks compare to

    # candidate sets of size 0 and 1, checked against every row
    best = _Best(B, n)
    best.offer(np.zeros((B, 1, n)), np.zeros((B, 1)), -hchk[:, None, :], hchk[:, None, :],
               np.ones((B, 1), dtype=bool))
    if m:
        x1 = np.where(inactive, 0.0, hchk)[..., None] * Gn                # (B, m, n)
        xn1 = np.where(inactive, 0.0, np.abs(hchk))
        res = x1 @ np.swapaxes(Gn, 1, 2) - hchk[:, None, :]
        best.offer(x1, xn1 * xn1, res, hchk[:, None, :], ~inactive)
    best_val, _ = best.result()

    # Larger sets. A free row with h > sqrt(cap) >= |x_best| can never be active at the
    # optimum (for unit rows g.x <= |x| <= sqrt(cap) < h) and is satisfied by every candidate
    # with |x|^2 <= cap, the only ones considered, so it is dropped; problems are then
    # grouped by how many free rows they keep.
    # (The cap leaves room above a best point that is only loosely feasible: the true optimum
    # may be a little longer than it.)
    if n >= 2 and m >= 2:
        cap = best_val * (1.0 + _CAP_RTOL) + QP_FEASIBILITY_ATOL**2
        keep = ~inactive[:, :n_free] & (hchk[:, :n_free] <= np.sqrt(cap)[:, None])
        count = keep.sum(axis=1)
        todo = (best_val > 0.0) & (count + n_ring >= 2)
        # few problems: one padded group (less overhead); many: one group per count
        groups = [todo] if todo.sum() <= _SMALL_BATCH else [
            todo & (count == c) for c in np.unique(count[todo])]
        for group in groups:
            sel = np.flatnonzero(group)
            if sel.size == 0:
                continue
            c = int(count[sel].max())
            order = np.argsort(~keep[sel], axis=1, kind="stable")[:, :c]      # kept rows first
            pad = np.arange(c)[None, :] >= count[sel][:, None]
            rows = np.concatenate([order, np.broadcast_to(np.arange(n_free, m),
                                                          (sel.size, n_ring))], axis=1)
            Gs = np.take_along_axis(Gn[sel], rows[..., None], axis=1)
            hs = np.take_along_axis(hchk[sel], rows, axis=1)
            off = np.take_along_axis(inactive[sel], rows, axis=1)
            off[:, :c] |= pad
            _larger_sets(Gs, hs, off, _active_sets(c, n_ring, n), best, sel, cap[sel])
    best_val, best_x = best.result()
    feasible = np.isfinite(best_val) & rows_ok
    x = np.where(feasible[:, None], best_x, 0.0)
    residual = np.max(np.einsum("bmn,bn->bm", G, x) - h, axis=1, initial=-np.inf)
    for arr in (x, feasible, residual):
        arr.setflags(write=False)
    return SmallQPResult(x, feasible, residual)


def _larger_sets(Gn: np.ndarray, hn: np.ndarray, off: np.ndarray,
                 sets: tuple[np.ndarray, ...], best: _Best, rows: np.ndarray,
                 cap: np.ndarray) -> None:
    """Offer the candidates of the sets of size >= 2 of problems ``rows`` to ``best`` (unit
    rows ``Gn (b, m, n)``; rows flagged ``off`` are never active and not checked, which is
    sound for candidates with ``|x|^2 <= cap``, the only ones offered)."""
    B, m, n = Gn.shape
    GnT = np.swapaxes(Gn, 1, 2)                                  # (b, n, m)
    hchk = np.where(off, np.inf, hn)
    for s in range(2, len(sets)):
        idx_all = sets[s]
        if idx_all.shape[0] == 0:
            continue
        step = max(1, _CHUNK_ENTRIES // max(1, B * max(m, s * n)))
        for start in range(0, idx_all.shape[0], step):
            idx = idx_all[start:start + step]                    # (c, s)
            valid, x = _affine_min_norm(Gn[:, idx], np.where(off[:, idx], 0.0, hn[:, idx]))
            valid &= ~np.any(off[:, idx], axis=-1)
            xx = np.einsum("bcn,bcn->bc", x, x)
            res = x @ GnT - hchk[:, None, :]                     # (b, c, m)
            best.offer(x, xx, res, hchk[:, None, :], valid, rows, cap)
