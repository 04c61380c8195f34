"""Exact k-nearest-neighbour schedules along polynomial motion, and the jumps they cause.

Along polynomial trajectories the order of the squared distances ``|p_j - p_i|^2`` can only
change where two of them are equal, i.e. at a real root of a difference of polynomials. Those
roots cut time into intervals on which the k-NN set of boid ``i`` is constant; the set on each
interval is read at its midpoint with :func:`planner.flock.neighbourhoods.knn`. Consecutive
intervals with the same set are merged, so the boundaries that remain are exactly the
switches, with one-sided sets ``N_i(t1-)`` and ``N_i(t1+)``. What happens *at* a tie
instant (the index tie-break of :func:`~planner.flock.neighbourhoods.knn`) is deliberately not
represented: the claims speak of one-sided limits.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from planner.flock.neighbourhoods import knn
from primitives import exact as pex
from primitives import polynomial as poly
from primitives.tolerances import break_tol, instant_tol
from primitives.trajectory import Trajectory, mean_trajectory

from .continuous import CentreSegment
from .tolerances import JUMP_ATOL, JUMP_RTOL

__all__ = [
    "Schedule",
    "Switch",
    "knn_schedule",
    "centre_segments",
    "switches",
    "definition2_sums",
    "is_symmetric",
    "Jump",
    "centre_jumps",
]


@dataclass(frozen=True, slots=True)
class Schedule:
    """The k-NN sets of one boid over a window.

    Attributes
    ----------
    boid : int
    k : int
    breaks : array, shape (S + 2,)
        Window start, the S switch times, window end.
    sets : tuple of tuple of int
        ``sets[q]`` is ``N_i`` on ``(breaks[q], breaks[q + 1])`` (sorted indices).
    """

    boid: int
    k: int
    breaks: np.ndarray
    sets: tuple[tuple[int, ...], ...]

    @property
    def switch_times(self) -> np.ndarray:
        return self.breaks[1:-1]


@dataclass(frozen=True, slots=True)
class Switch:
    """One switch of ``N_i`` at ``time``, with the jumps of the centre it causes.

    ``leaving`` is the paper's O, ``entering`` its P. ``dc`` and ``dcv`` are the jumps
    ``c(t1+) - c(t1-)`` and ``c'(t1+) - c'(t1-)`` *measured* on the two centre segments;
    ``sum_p`` and ``sum_v`` are ``sum_P - sum_O`` of positions and velocities (Definition 2).
    """

    time: float
    boid: int
    leaving: tuple[int, ...]
    entering: tuple[int, ...]
    dc: np.ndarray
    dcv: np.ndarray
    sum_p: np.ndarray
    sum_v: np.ndarray
    scale: float


def _common_breaks(trajs: Sequence[Trajectory], ta: float, tb: float) -> np.ndarray:
    inner = [tr.breaks[(tr.breaks > ta) & (tr.breaks < tb)] for tr in trajs]
    b = np.unique(np.concatenate([[ta, tb]] + inner))
    tol = instant_tol(ta, tb)
    b = b[np.concatenate(([True], np.diff(b) > tol))]
    b[-1] = tb
    return b


def _window(trajs: Sequence[Trajectory], ta, tb) -> tuple[float, float]:
    lo = max(tr.t0 for tr in trajs) if ta is None else float(ta)
    hi = min(tr.t1 for tr in trajs) if tb is None else float(tb)
    if not hi > lo:
        raise ValueError(f"the trajectories share no window: [{lo!r}, {hi!r}]")
    return lo, hi


def knn_schedule(trajectories: Sequence[Trajectory], boid: int, k: int,
                 ta: float | None = None, tb: float | None = None) -> Schedule:
    """The exact k-NN schedule of ``boid`` among ``trajectories`` on ``[ta, tb]``.

    Parameters
    ----------
    trajectories : sequence of N polynomial Trajectory
        One per boid, all covering the window.
    boid : int
    k : int, 1 <= k <= N - 1
    ta, tb : float, optional
        Window (default: the common interval).
    """
    trajs = list(trajectories)
    n = len(trajs)
    if not 0 <= boid < n:
        raise ValueError(f"boid must be in [0, {n}), got {boid!r}")
    if not 1 <= k <= n - 1:
        raise ValueError(f"k must be in [1, {n - 1}], got {k!r}")
    ta, tb = _window(trajs, ta, tb)
    b = _common_breaks(trajs, ta, tb)
    cand = [ta, tb]
    others = [j for j in range(n) if j != boid]
    for q in range(b.shape[0] - 1):
        a, e = b[q], b[q + 1]
        cand.append(a)
        d2 = {}
        for j in others:
            _, f = pex.distance_polynomials(trajs[j], trajs[boid], a, e)
            d2[j] = f[0]
        for x in range(len(others)):
            for y in range(x + 1, len(others)):
                fj, fl = d2[others[x]], d2[others[y]]
                m = max(fj.shape[0], fl.shape[0])
                diff = np.zeros(m)
                diff[: fj.shape[0]] += fj
                diff[: fl.shape[0]] -= fl
                cand.extend((a + poly.real_roots(diff, 0.0, e - a)).tolist())
    cand = np.unique(np.asarray(cand))
    tol = break_tol(ta, tb)
    cand = cand[np.concatenate(([True], np.diff(cand) > tol))]
    cand[-1] = tb
    mids = 0.5 * (cand[:-1] + cand[1:])
    sets = []
    for t in mids:
        pts = np.stack([tr.position(t) for tr in trajs])
        sets.append(tuple(sorted(int(j) for j in knn(pts, k)[boid])))
    keep_b, keep_s = [cand[0]], [sets[0]]
    for q in range(1, len(sets)):
        if sets[q] != keep_s[-1]:
            keep_b.append(cand[q])
            keep_s.append(sets[q])
    keep_b.append(cand[-1])
    return Schedule(boid, k, np.asarray(keep_b, dtype=float), tuple(keep_s))


def centre_segments(trajectories: Sequence[Trajectory], schedule: Schedule) -> list[CentreSegment]:
    """The centre ``c_i = (1/k) sum_{j in N_i} p_j`` on every interval of ``schedule``."""
    out = []
    for q, members in enumerate(schedule.sets):
        ta, tb = float(schedule.breaks[q]), float(schedule.breaks[q + 1])
        centre = mean_trajectory([trajectories[j].restrict(ta, tb) for j in members])
        out.append(CentreSegment(ta, tb, centre))
    return out


def definition2_sums(trajectories: Sequence[Trajectory], leaving: Iterable[int],
                     entering: Iterable[int],
                     t: float) -> tuple[np.ndarray, np.ndarray]:
    """``sum_P p - sum_O p`` and ``sum_P v - sum_O v`` at ``t`` (Definition 2's two sums)."""
    d = trajectories[0].dim
    sp, sv = np.zeros(d), np.zeros(d)
    for j in entering:
        sp += trajectories[j].position(t)
        sv += trajectories[j].velocity(t)
    for j in leaving:
        sp -= trajectories[j].position(t)
        sv -= trajectories[j].velocity(t)
    return sp, sv


def _tol(scale: float) -> float:
    return JUMP_ATOL + JUMP_RTOL * scale


def is_symmetric(sum_p: np.ndarray, sum_v: np.ndarray, scale: float) -> bool:
    """Definition 2: both sums of the entering boids equal those of the leaving boids."""
    tol = _tol(scale)
    return bool(np.max(np.abs(sum_p)) <= tol and np.max(np.abs(sum_v)) <= tol)


def switches(trajectories: Sequence[Trajectory], schedule: Schedule) -> list[Switch]:
    """Every switch of ``schedule`` with its measured centre jumps and Definition 2 sums."""
    segs = centre_segments(trajectories, schedule)
    out = []
    for q in range(len(segs) - 1):
        t = float(schedule.breaks[q + 1])
        left, right = segs[q].centre, segs[q + 1].centre
        dc = right.position(t) - left.position(t)
        dcv = right.velocity(t) - left.velocity(t)
        before, after = set(schedule.sets[q]), set(schedule.sets[q + 1])
        leaving = tuple(sorted(before - after))
        entering = tuple(sorted(after - before))
        sp, sv = definition2_sums(trajectories, leaving, entering, t)
        pts = [trajectories[j].position(t) for j in before | after]
        vel = [trajectories[j].velocity(t) for j in before | after]
        scale = float(np.max(np.abs(np.concatenate(pts + vel)))) * max(len(before), 1)
        out.append(Switch(t, schedule.boid, leaving, entering, dc, dcv, sp, sv, scale))
    return out


@dataclass(frozen=True, slots=True)
class Jump:
    """A jump of the centre ``|c(t+) - c(t-)|`` and of its velocity at an instant."""

    time: float
    dc: float
    dcv: float
    at_switch: bool


def centre_jumps(segments: Sequence[CentreSegment], atol: float) -> list[Jump]:
    """Every instant where the switched centre or its velocity jumps by more than ``atol``.

    All breakpoints are inspected: the segment boundaries (switches) and the breaks inside
    each segment's centre (where a neighbour changes arc).
    """
    out = []
    for q, seg in enumerate(segments):
        arcs = seg.centre.arcs
        for a, b in zip(arcs[:-1], arcs[1:], strict=True):
            dc = float(np.linalg.norm(b.position(b.t0) - a.position(a.t1)))
            dcv = float(np.linalg.norm(b.velocity(b.t0) - a.velocity(a.t1)))
            if dc > atol or dcv > atol:
                out.append(Jump(float(a.t1), dc, dcv, False))
        if q + 1 < len(segments):
            nxt = segments[q + 1].centre
            t = seg.tb
            dc = float(np.linalg.norm(nxt.position(t) - seg.centre.position(t)))
            dcv = float(np.linalg.norm(nxt.velocity(t) - seg.centre.velocity(t)))
            if dc > atol or dcv > atol:
                out.append(Jump(float(t), dc, dcv, True))
    return out
