"""Many boids' plans as padded arrays of polynomial pieces, and exact queries on them.

The flock loop keeps every boid's latest plan in one :class:`PlanStore` (breaks and local
coefficients, padded, with a coast to ``inf`` after each plan and a version per boid) and
cuts the plans of many boids to one interval at once (:class:`Windows`), forms weighted
sums of them on the union of their breakpoints (a neighbourhood centre, a relative
motion), and finds the exact extremes of ``|x|^2`` on every row (companion eigenvalues of
the derivative, batched by degree). A plan that is not polynomial (an exponential slack
arc) is recorded as quintic Hermite pieces.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from primitives import kernels
from primitives import pieces as pc
from primitives import polynomial as poly
from primitives.arcs import PolynomialArc
from primitives.tolerances import TIME_ATOL, instant_tol
from primitives.trajectory import Trajectory

__all__ = [
    "HERMITE_PIECES",
    "PlanStore",
    "Windows",
    "trajectory_pieces",
    "pieces_trajectory",
]

#: An arc that is not polynomial (e.g. an exponential slack arc) is recorded as this many
#: quintic Hermite pieces (position, velocity and control matched at their ends).
HERMITE_PIECES: int = 8


def _hermite_pieces(arc, pieces: int) -> tuple[np.ndarray, np.ndarray]:
    """Quintic Hermite interpolant of a non-polynomial arc (p, v, u matched at the ends)."""
    breaks = np.linspace(arc.t0, arc.t1, pieces + 1)
    p, v, u = arc.position(breaks), arc.velocity(breaks), arc.control(breaks)
    h = np.diff(breaks)[:, None]
    c3, c4, c5 = kernels.quintic_hermite()(h, p[:-1], v[:-1], u[:-1], p[1:], v[1:], u[1:])
    coeffs = np.stack([p[:-1], v[:-1], 0.5 * u[:-1], c3, c4, c5], axis=1)
    return breaks, coeffs


def trajectory_pieces(traj: Trajectory) -> pc.Pieces:
    """Polynomial pieces of a trajectory (exact for polynomial arcs)."""
    arcs = traj.arcs
    single = PolynomialArc.polynomial_pieces
    if all(isinstance(a, PolynomialArc) and type(a).polynomial_pieces is single for a in arcs):
        # one piece per arc: its coefficients as they are
        w = max(a.coeffs.shape[0] for a in arcs)
        coeffs = np.zeros((len(arcs), w, traj.dim))
        for q, a in enumerate(arcs):
            coeffs[q, : a.coeffs.shape[0]] = a.coeffs
        return pc.Pieces(np.array(traj.breaks, dtype=float), coeffs)
    if traj.is_polynomial:
        return pc.Pieces(*traj.polynomial_pieces())
    parts = []
    for arc in traj.arcs:
        try:
            b, c = arc.polynomial_pieces()
        except NotImplementedError:
            b, c = _hermite_pieces(arc, HERMITE_PIECES)
        parts.append((b, c))
    return pc.concat(parts)


def speed_bound(pieces: pc.Pieces) -> float:
    """An upper bound of the speed along ``pieces`` (breaks (M + 1,), coeffs (M, W, d)) and
    the coast after them: on a piece of length ``h``, ``|v| <= sum_k k |c_k| h^(k - 1)``."""
    b = np.asarray(pieces[0], dtype=float)
    c = np.asarray(pieces[1], dtype=float)
    w = c.shape[1]
    if w < 2:
        return 0.0
    k = np.arange(1, w)
    mag = np.sqrt(np.sum(c[:, 1:] ** 2, axis=2))  # (M, W - 1)
    h = (b[1:] - b[:-1])[:, None]
    return float(np.max(np.sum(k * mag * h ** (k - 1), axis=1)))


def positions_along(pieces: pc.Pieces, times: np.ndarray) -> np.ndarray:
    """Positions along ``pieces`` at ``times (K,)``, none before the first break, coasting
    past the last: shape (K, d)."""
    b = np.asarray(pieces[0], dtype=float)
    c = np.asarray(pieces[1], dtype=float)
    m = c.shape[0]
    k = np.clip(np.searchsorted(b, times, side="right") - 1, 0, m - 1)
    tau = np.minimum(times, b[-1]) - b[k]
    p, v = pc.end_states(c[k], tau)
    return p + v * np.maximum(times - b[-1], 0.0)[:, None]


def pieces_trajectory(pieces: pc.Pieces) -> Trajectory:
    b, c = pieces
    return Trajectory([PolynomialArc._make(b[q], b[q + 1], c[q]) for q in range(c.shape[0])],
                      _check=False)


def _ranges(c: np.ndarray, length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact smallest and largest ``|x(tau)|^2`` on ``[0, L]`` for many pieces at once.

    ``c (R, W, d)`` are vector pieces and ``length (R,)`` their lengths: the extremes are
    taken over the ends and the real roots of the derivative in ``[0, L]``
    (:func:`primitives.polynomial.real_roots_batch`).
    """
    f = pc.sqnorm(c)
    if f.shape[1] == 1:  # constant pieces
        return f[:, 0], f[:, 0]
    roots = poly.real_roots_batch(pc.derivative(f), 0.0, length)
    cand = np.concatenate([np.zeros((f.shape[0], 1)), length[:, None],
                           np.where(np.isnan(roots), 0.0, roots)], axis=1)
    vals = poly.rowval(f, cand)
    return vals.min(axis=1), vals.max(axis=1)


class Windows:
    """Several boids' plans cut to one interval ``[lo, hi]``, as padded arrays.

    ``breaks (G, Q + 1)`` are non-decreasing from ``lo`` to ``hi`` and ``coeffs (G, Q, W, d)``
    the local coefficients of each piece; rows with fewer pieces end in pieces of length
    zero at ``hi``. :meth:`combine` forms weighted sums of rows (a centre, a relative
    motion) on the union of their breaks, for many groups of rows at once.
    """

    __slots__ = ("breaks", "coeffs")

    def __init__(self, breaks: np.ndarray, coeffs: np.ndarray):
        self.breaks, self.coeffs = breaks, coeffs

    def all_pieces(self) -> list[pc.Pieces]:
        """Every row as compact pieces: no piece shorter than the time tolerance (its
        neighbour absorbs it), no trailing zero coefficients."""
        b, c = self.breaks, self.coeffs
        length = np.diff(b, axis=1)
        tol = TIME_ATOL * (1.0 + np.abs(b[:, :1]) + np.abs(b[:, -1:]))
        keep = length > tol
        used = np.any(c != 0.0, axis=(1, 3))  # (G, W)
        width = np.maximum(2, c.shape[2] - np.argmax(used[:, ::-1], axis=1))
        whole = keep.all(axis=1)
        out = []
        for g in range(b.shape[0]):
            w = width[g]
            if whole[g]:
                out.append((b[g], c[g, :, :w]))
                continue
            kg = keep[g]
            starts = b[g, :-1][kg]
            if starts.size and starts[0] == b[g, 0]:  # only pieces of length zero dropped
                out.append((np.append(starts, b[g, -1]), c[g, kg, :w]))
            else:
                out.append(pc.compact(b[g], c[g, :, :w], float(tol[g, 0])))
        return out

    def combine(self, members: np.ndarray, weights: np.ndarray) -> Windows:
        """Row q of the result is ``sum_s weights[s] * row members[q, s]``.

        Parameters
        ----------
        members : array of int, shape (G, S)
        weights : array, shape (S,)
        """
        bm = self.breaks[members]  # (G, S, Q + 1)
        g, s, q1 = bm.shape
        merged = np.sort(bm.reshape(g, s * q1), axis=1)
        start = merged[:, :-1]
        mid = 0.5 * (start + merged[:, 1:])  # (G, K)
        inner = bm[:, :, 1:-1]
        idx = np.sum(inner[:, :, None, :] <= mid[:, None, :, None], axis=3)  # (G, S, K)
        rows = self.coeffs[members[:, :, None], idx]  # (G, S, K, W, d)
        offset = start[:, None, :] - np.take_along_axis(bm, idx, axis=2)
        shifted = pc.shift(rows, offset)
        return Windows(merged, np.einsum("s,gskwd->gkwd", weights, shifted))

    def max_speed(self) -> np.ndarray:
        """Exact largest ``|x'|`` of every row on ``[lo, hi]``: shape (G,)."""
        c = self.coeffs
        w = c.shape[2]
        vel = c[:, :, 1:] * np.arange(1, w)[None, None, :, None] if w > 1 else c * 0.0
        _, high = Windows(self.breaks, vel).extremes()
        return np.sqrt(np.maximum(high, 0.0))

    @staticmethod
    def stack(parts: Sequence[Windows]) -> Windows:
        """The rows of several Windows on the same ``[lo, hi]``, in order, as one."""
        q = max(w.coeffs.shape[1] for w in parts)
        width = max(w.coeffs.shape[2] for w in parts)
        breaks, coeffs = [], []
        for w in parts:
            g, qw, ww, _ = w.coeffs.shape
            breaks.append(np.pad(w.breaks, ((0, 0), (0, q - qw)), mode="edge"))
            coeffs.append(np.pad(w.coeffs, ((0, 0), (0, q - qw), (0, width - ww), (0, 0))))
        return Windows(np.concatenate(breaks), np.concatenate(coeffs))

    def extremes(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact smallest and largest ``|x|^2`` of every row on ``[lo, hi]``: (G,), (G,)."""
        g, q, w, d = self.coeffs.shape
        length = np.diff(self.breaks, axis=1)
        live = length > 0.0
        low = np.full((g, q), np.inf)
        high = np.full((g, q), -np.inf)
        if live.any():
            mn, mx = _ranges(self.coeffs[live], length[live])
            low[live], high[live] = mn, mx
        return low.min(axis=1), high.max(axis=1)


class PlanStore:
    """Every boid's latest plan as polynomial pieces followed by a coast to ``inf``.

    Stored padded: ``breaks (N, M + 1)`` (``inf`` past the plan), ``coeffs (N, M, W, d)`` and
    ``acc (N, M)``, a bound on ``|u|`` over the rest of the plan from each piece on. All
    queries are vectorised over boids.
    """

    def __init__(self, p: np.ndarray, v: np.ndarray):
        n, d = p.shape
        self.breaks = np.full((n, 2), np.inf)
        self.breaks[:, 0] = 0.0
        self.coeffs = np.zeros((n, 1, 2, d))
        self.coeffs[:, 0, 0], self.coeffs[:, 0, 1] = p, v
        self.acc = np.zeros((n, 1))
        self.version = np.zeros(n, dtype=np.int64)

    def store(self, i: int, pieces: pc.Pieces) -> None:
        """Make ``pieces`` (breaks (M + 1,), coeffs (M, m + 1, d)) boid i's plan."""
        b = np.asarray(pieces[0], dtype=float)
        c = np.asarray(pieces[1], dtype=float)
        length = b[1:] - b[:-1]
        tol = instant_tol(float(b[0]), float(b[-1]))
        if length.min() <= tol:
            b, c = pc.compact(b, c, tol)
            length = b[1:] - b[:-1]
        m, w = c.shape[0], c.shape[1]
        grow_m = m + 1 - self.coeffs.shape[1]
        grow_w = w - self.coeffs.shape[2]
        if grow_m > 0 or grow_w > 0:
            gm, gw = max(grow_m, 0), max(grow_w, 0)
            self.breaks = np.pad(self.breaks, ((0, 0), (0, gm)), constant_values=np.inf)
            self.coeffs = np.pad(self.coeffs, ((0, 0), (0, gm), (0, gw), (0, 0)))
            self.acc = np.pad(self.acc, ((0, 0), (0, gm)))
        row = self.breaks[i]
        row[: m + 1] = b
        row[m + 1:] = np.inf
        cf = self.coeffs[i]
        cf[:] = 0.0
        cf[:m, :w] = c
        # The coast after the plan starts at its end state.
        pe, ve = pc.end_states(c[-1:], length[-1:])
        cf[m, 0] = pe[0]
        if w > 1:
            cf[m, 1] = ve[0]
        acc = self.acc[i]
        acc[:] = 0.0
        if w > 2:
            k = np.arange(2, w)
            mag = np.sqrt(np.sum(c[:, 2:] ** 2, axis=2)) * (k * (k - 1))  # (m, w - 2)
            bound = np.sum(mag * length[:, None] ** (k - 2), axis=1)
            acc[:m] = np.maximum.accumulate(bound[::-1])[::-1]
        self.version[i] += 1

    def states(self, t: float, rows: np.ndarray | None = None
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Positions, velocities and the ``|u|`` bound from ``t`` on, of boids ``rows``."""
        if rows is None:
            rows = np.arange(self.breaks.shape[0])
        b = self.breaks[rows]
        k = np.sum(b[:, 1:] <= t, axis=1)
        p, v = pc.end_states(self.coeffs[rows, k], t - b[np.arange(rows.shape[0]), k])
        return p, v, self.acc[rows, k]

    def positions(self, times: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """Positions of boids ``rows`` at ``times (K,)`` (each at or after its plan's start):
        shape (len(rows), K, d)."""
        if rows is None:
            rows = np.arange(self.breaks.shape[0])
        b = self.breaks[rows]  # (R, M + 1)
        k = np.sum(b[:, None, 1:] <= times[None, :, None], axis=2)  # (R, K)
        c = self.coeffs[rows[:, None], k]  # (R, K, W, d)
        tau = times[None, :] - np.take_along_axis(b, k, axis=1)  # (R, K)
        p, _ = pc.end_states(c.reshape((-1,) + c.shape[2:]), tau.ravel())
        return p.reshape(c.shape[:2] + (c.shape[3],))

    def max_speed(self, lo: float, hi: float) -> np.ndarray:
        """Exact largest speed of every boid on ``[lo, hi]`` along its plan: shape (N,)."""
        return self.windows(np.arange(self.breaks.shape[0]), lo, hi).max_speed()

    def windows(self, rows: np.ndarray, lo: float | np.ndarray, hi: float | np.ndarray
                ) -> Windows:
        """The plans of boids ``rows`` cut to ``[lo, hi]``, at or after their start.

        ``lo`` and ``hi`` are floats or arrays of shape (G,), one interval per row.
        """
        b = self.breaks[rows]
        lo = np.broadcast_to(np.asarray(lo, dtype=float), rows.shape)[:, None]
        hi = np.broadcast_to(np.asarray(hi, dtype=float), rows.shape)[:, None]
        first = np.sum(b[:, 1:] <= lo, axis=1)
        last = np.sum(b[:, 1:] < hi, axis=1)
        q = int(np.max(last - first)) + 1 if rows.size else 1
        qi = first[:, None] + np.arange(q)
        valid = qi <= last[:, None]
        qi = np.minimum(qi, last[:, None])
        bs = np.take_along_axis(b, qi, axis=1)
        cs = np.where(valid, np.maximum(bs, lo), hi)
        coeffs = pc.shift(self.coeffs[rows[:, None], qi], np.where(valid, cs - bs, 0.0))
        return Windows(np.concatenate((cs, hi), axis=1), coeffs)
