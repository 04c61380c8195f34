"""Exact distances along executed motions: the smallest pairwise distance, every collision.

A *motion* is :class:`primitives.pieces.Pieces` (or a pair ``(breaks, coeffs)``): ``breaks``
of shape (M + 1,) increasing and ``coeffs`` of shape (M, m + 1, d), the ascending position
coefficients of piece ``q`` in the local time ``tau = t - breaks[q]``. Nothing is sampled:
the squared distance of two motions is a polynomial on their merged breakpoints, minimised
exactly with :mod:`primitives.polynomial`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from primitives import pieces as pc
from primitives import polynomial as poly
from primitives.tolerances import instant_tol
from primitives.validation import finite_array, nonnegative_scalar, positive_scalar

from .alignment import nearest_distance

__all__ = ["CONTACT_ATOL", "DEFAULT_WINDOWS", "Contact", "ContactReport", "exact_contacts",
           "displacement_bound"]

#: A collision is a time interval on which ``|p_i - p_j| < 2R - CONTACT_ATOL`` (metres), so
#: motion that exactly tracks the safety circle ``|p_i - p_j| = 2R`` is not counted.
CONTACT_ATOL: float = 1e-7

#: Number of pruning windows :func:`exact_contacts` uses when it is given no time grid.
DEFAULT_WINDOWS: int = 256


def _motions(motions: Sequence[pc.Pieces]) -> list[pc.Pieces]:
    if isinstance(motions, np.ndarray | str) or not isinstance(motions, Sequence):
        raise TypeError(f"motions must be a sequence of (breaks, coeffs) pairs, got "
                        f"{type(motions).__name__}")
    out = []
    dim = None
    for i, item in enumerate(motions):
        try:
            breaks, coeffs = item
        except (TypeError, ValueError) as exc:
            raise TypeError(f"motions[{i}] must be a (breaks, coeffs) pair, got "
                            f"{type(item).__name__}") from exc
        b, c = pc.checked(breaks, coeffs, name=f"motions[{i}]")
        if dim is None:
            dim = c.shape[2]
        elif c.shape[2] != dim:
            raise ValueError(f"motions[{i}] has dimension {c.shape[2]}, expected {dim}")
        out.append((b, c))
    if len(out) < 2:
        raise ValueError(f"motions must hold at least 2 boids, got {len(out)}")
    return out


def displacement_bound(motion: pc.Pieces, grid: np.ndarray, vref: np.ndarray) -> np.ndarray:
    """Bound on ``|p(t) - p(a_w) - vref_w (t - a_w)|`` over every window: shape (K,).

    Parameters
    ----------
    motion : (breaks (M + 1,), coeffs (M, m + 1, d))
    grid : array, shape (K + 1,)
        Window boundaries ``a_0 < a_1 < ...`` inside the motion's span.
    vref : array, shape (K, d)
        A reference velocity per window (for example the flock's mean velocity).

    The window is cut at the motion's breakpoints; on each cut piece re-expanded at its
    start ``s`` with length ``L`` the deviation is at most
    ``|p'(s) - vref| L + sum_{k>=2} |c_k(s)| L^k`` and the bounds add up along the window.
    Subtracting the common velocity ``vref`` makes a flock that moves together prune as
    tightly as one at rest.
    """
    breaks = motion[0]
    inner = breaks[(breaks > grid[0]) & (breaks < grid[-1])]
    cuts = np.union1d(grid, inner)
    s, length = cuts[:-1], np.diff(cuts)
    taylor = pc.taylor_at(pc.Pieces(*motion), s, s + 0.5 * length)
    win = np.clip(np.searchsorted(grid, s, side="right") - 1, 0, grid.shape[0] - 2)
    bound = np.linalg.norm(taylor[:, 1] - vref[win], axis=1) * length
    for k in range(2, taylor.shape[1]):
        bound = bound + np.linalg.norm(taylor[:, k], axis=1) * length**k
    return np.bincount(win, weights=bound, minlength=grid.shape[0] - 1)


@dataclass(frozen=True, slots=True)
class Contact:
    """One collision: boids ``i < j`` closer than ``2R - CONTACT_ATOL`` on ``[start, end]``.

    ``depth`` is the smallest distance reached on the interval, at time ``time``.
    """

    i: int
    j: int
    start: float
    end: float
    depth: float
    time: float


@dataclass(frozen=True, slots=True)
class ContactReport:
    """Exact smallest distances and collisions along the executed motion.

    Attributes
    ----------
    min_distance : float
        ``min_t min_{i<j} |p_i(t) - p_j(t)|`` over the common time span.
    time : float
        When it occurs.
    pair : tuple of int
        ``(i, j)``, ``i < j``, the boids that come closest.
    window_times : array, shape (K + 1,)
        The pruning windows' boundaries.
    window_min : array, shape (K,)
        Exact smallest pairwise distance inside each window.
    contacts : tuple of Contact
        Every collision interval, sorted by start time; an interval that crosses piece or
        window boundaries is one contact.
    checked_pairs : int
        How many (pair, window) combinations survived the pruning and were solved exactly.
    """

    min_distance: float
    time: float
    pair: tuple[int, int]
    window_times: np.ndarray
    window_min: np.ndarray
    contacts: tuple[Contact, ...]
    checked_pairs: int

    @property
    def n_collisions(self) -> int:
        """Number of collision intervals."""
        return len(self.contacts)

    @property
    def n_colliding_pairs(self) -> int:
        """Number of distinct pairs that collide at least once."""
        return len({(c.i, c.j) for c in self.contacts})


def _pair_window(mi: pc.Pieces, mj: pc.Pieces, a: float, b: float, level: float | None):
    """Exact minimum of |p_i - p_j| on [a, b] and the sub-intervals below ``level``.

    Returns ``(distance, time, below)`` with ``below`` a list of
    ``[start, end, smallest squared distance, its time]`` entries.
    """
    cuts, ci, cj = pc.merged(pc.Pieces(*mi), pc.Pieces(*mj), a, b)
    dist = pc.sqnorm(ci - cj)
    best, best_t = np.inf, a
    below: list[list[float]] = []
    for s, e, q in zip(cuts[:-1].tolist(), cuts[1:].tolist(), dist, strict=True):
        length = e - s
        (vmin, tmin), _ = poly.extrema(q, 0.0, length)
        if vmin < best:
            best, best_t = vmin, s + tmin
        if level is None or vmin >= level:
            continue
        f = q.copy()
        f[0] -= level
        cand = np.concatenate(([0.0], poly.real_roots(f, 0.0, length), [length]))
        for lo, hi in zip(cand[:-1], cand[1:], strict=True):
            if hi - lo <= 0.0 or poly.polyval(f, 0.5 * (lo + hi)) >= 0.0:
                continue
            if lo <= tmin <= hi:
                depth, when = vmin, tmin
            else:
                (depth, when), _ = poly.extrema(q, lo, hi)
            if below and s + lo - below[-1][1] <= instant_tol(s):
                below[-1][1] = s + hi
                if depth < below[-1][2]:
                    below[-1][2:] = [depth, s + when]
            else:
                below.append([s + lo, s + hi, depth, s + when])
    return float(np.sqrt(max(best, 0.0))), float(best_t), below


def exact_contacts(motions: Sequence[pc.Pieces], R: float, *,
                   windows: int | ArrayLike | None = None,
                   atol: float = CONTACT_ATOL) -> ContactReport:
    """Exact smallest pairwise distance and every collision along polynomial motions.

    The common time span is cut into windows. In each window every boid's position at the
    window start and a bound on how far it can deviate inside the window from moving with
    the flock's mean velocity (from its pieces' Taylor coefficients) let a KD-tree keep only
    the pairs that can come closer than ``max(2R, d_w)``, where ``d_w`` is the smallest
    sampled distance at the window's ends. For those pairs the two motions are re-expanded
    onto their merged breakpoints (:func:`primitives.polynomial.taylor_shift`), and the
    squared distance, a polynomial, is minimised exactly
    (:func:`primitives.polynomial.extrema`); its crossings of ``(2R - atol)^2`` delimit the
    collisions (:func:`primitives.polynomial.real_roots`). So a contact between samples is
    found even when every sample is far apart, and the work per window is O(N log N) plus
    the surviving pairs.

    Parameters
    ----------
    motions : sequence of (breaks (M_i + 1,), coeffs (M_i, m_i + 1, d))
        Executed motion of every boid.
    R : float
        Boid radius; the safety distance is 2R.
    windows : int or array of shape (K + 1,), optional
        Pruning windows: a number of equal windows (default :data:`DEFAULT_WINDOWS`) or
        increasing window boundaries inside the common span (extended to cover it), for
        example the recording's sample times.
    atol : float
        Collision tolerance: a collision is an interval with distance ``< 2R - atol``.

    Returns
    -------
    ContactReport
    """
    mots = _motions(motions)
    R = positive_scalar("R", R)
    atol = nonnegative_scalar("atol", atol)
    t0 = max(float(b[0]) for b, _ in mots)
    t1 = min(float(b[-1]) for b, _ in mots)
    if not t1 > t0:
        raise ValueError(f"motions share no time interval: latest start {t0!r}, earliest end "
                         f"{t1!r}")
    if windows is None or isinstance(windows, int | np.integer):
        count = DEFAULT_WINDOWS if windows is None else int(windows)
        if count < 1:
            raise ValueError(f"windows must be >= 1, got {windows!r}")
        grid = np.linspace(t0, t1, count + 1)
    else:
        grid = finite_array("windows", windows, ndim=1)
        grid = grid[(grid > t0) & (grid < t1)]
        grid = np.unique(np.concatenate(([t0], grid, [t1])))
    taylor = [pc.taylor_at(pc.Pieces(*m), grid) for m in mots]
    samples = np.stack([tc[:, 0] for tc in taylor], axis=1)  # (K+1, N, d)
    vref = np.mean([tc[:-1, 1] for tc in taylor], axis=0)  # (K, d) mean velocity
    reach = np.stack([displacement_bound(m, grid, vref) for m in mots], axis=1)  # (K, N)
    # Windows in which a boid's motion is one polynomial: there its Taylor coefficients at
    # the window start describe the whole window, which gives a per-pair bound.
    m1 = max(tc.shape[1] for tc in taylor)
    coef = np.zeros((grid.shape[0], len(mots), m1, samples.shape[2]))
    single = np.empty((grid.shape[0] - 1, len(mots)), dtype=bool)
    for i, (tc, (b, _)) in enumerate(zip(taylor, mots, strict=True)):
        coef[:, i, : tc.shape[1]] = tc
        inside = np.searchsorted(b, grid[1:], "left") - np.searchsorted(b, grid[:-1], "right")
        single[:, i] = inside == 0
    sampled = np.atleast_1d(nearest_distance(samples))
    safety = 2.0 * R
    level = (safety - atol) ** 2 if safety > atol else None

    window_min = np.empty(grid.shape[0] - 1)
    best = (np.inf, t0, (0, 1))
    raw: dict[tuple[int, int], list[list[float]]] = {}  # [start, end, depth^2, time]
    checked = 0
    for w in range(grid.shape[0] - 1):
        a, b = float(grid[w]), float(grid[w + 1])
        upper = min(sampled[w], sampled[w + 1])
        rho = max(safety, upper)
        pts = samples[w]
        r = reach[w]
        pad = 1e-9 * (1.0 + rho)
        tree = cKDTree(pts)
        pairs = tree.query_pairs(rho + 2.0 * float(r.max()) + pad, output_type="ndarray")
        if pairs.size:
            gap = np.linalg.norm(pts[pairs[:, 0]] - pts[pairs[:, 1]], axis=1)
            pairs = pairs[gap - r[pairs[:, 0]] - r[pairs[:, 1]] <= rho + pad]
        if pairs.size:
            # |D(a + s)| >= min_s |D0 + D1 s| - sum_{k>=2} |Dk| L^k for a relative motion D
            # that is one polynomial on the window (both boids without a break inside).
            L = b - a
            both = single[w, pairs[:, 0]] & single[w, pairs[:, 1]]
            rel = coef[w, pairs[:, 0]] - coef[w, pairs[:, 1]]  # (P, m+1, d)
            bound = pc.segment_min(rel[:, 0], rel[:, 1], L)
            for k in range(2, m1):
                bound = bound - np.linalg.norm(rel[:, k], axis=1) * L**k
            pairs = pairs[~both | (bound <= rho + pad)]
        wmin = upper
        for i, j in pairs:
            i, j = (int(i), int(j)) if i < j else (int(j), int(i))
            checked += 1
            d, t, below = _pair_window(mots[i], mots[j], a, b, level)
            if d < wmin:
                wmin = d
            if d < best[0]:
                best = (d, t, (i, j))
            if below:
                chunks = raw.setdefault((i, j), [])
                for entry in below:
                    if chunks and entry[0] - chunks[-1][1] <= instant_tol(entry[0]):
                        chunks[-1][1] = max(chunks[-1][1], entry[1])
                        if entry[2] < chunks[-1][2]:
                            chunks[-1][2:] = entry[2:]
                    else:
                        chunks.append(list(entry))
        window_min[w] = wmin
    contacts = []
    for (i, j), chunks in raw.items():
        for lo, hi, depth2, when in chunks:
            contacts.append(Contact(i, j, float(lo), float(hi), float(np.sqrt(max(depth2, 0.0))),
                                    float(when)))
    contacts.sort(key=lambda c: (c.start, c.i, c.j))
    grid.flags.writeable = False
    window_min.flags.writeable = False
    return ContactReport(float(best[0]), float(best[1]), best[2], grid, window_min,
                         tuple(contacts), checked)
