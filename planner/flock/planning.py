"""The decentralised MPC engine of the flock loop: predictions, replans, checks.

:class:`Planning` keeps every boid's adopted plan (:class:`~planner.flock.store.PlanStore`),
predicts each neighbour's motion from it, replans the boids that are due in colour batches,
checks every new plan exactly over its horizon against the others before it is adopted
(:data:`HORIZON_ROUNDS`, :data:`HORIZON_WINDOWS`), and finds the predicted violations and
neighbourhood switches that trigger replans.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from planner.flock.config import (
    FlockConfig,
)
from planner.flock.controllers import PlanLike
from planner.flock.recording import Recorder
from planner.flock.result import Event
from planner.flock.store import (
    PlanStore,
    Windows,
    pieces_trajectory,
    positions_along,
    speed_bound,
    trajectory_pieces,
)
from planner.flock.workers import Workers, same_points
from planner.metrics import CONTACT_ATOL
from primitives.pieces import Pieces, segment_min
from primitives.tolerances import FEASIBILITY_ATOL, break_tol, instant_tol
from primitives.trajectory import Trajectory

_log = logging.getLogger(__name__)

__all__ = ["HORIZON_ROUNDS", "HORIZON_WINDOWS", "Planning"]


#: How many times a boid is planned again, with the boids its new plan would meet added to
#: its safety set, before the plan is rejected (see :meth:`Planning.replan`).
HORIZON_ROUNDS: int = 2

#: The horizon check's prefilter splits the horizon into this many windows: a boid can come
#: within ``2R`` of the new plan in a window only if, at the window's start, it is within
#: ``2R + (s_i + s_j) H / HORIZON_WINDOWS`` of it (``s`` the largest speeds over the
#: horizon); only those boids are checked exactly (see :meth:`Planning.horizon_conflicts`).
HORIZON_WINDOWS: int = 8

class Planning:
    """State of the decentralised MPC loop with a planning controller.

    The latest plans live in one :class:`PlanStore` with a version per boid, and every
    derived object is cached on those versions: a boid's prediction over ``[t, t + H]`` is
    cut and turned into a Trajectory once per planning instant and plan; a boid's centre is
    recomputed only when its neighbourhood or one of its neighbours' plans changed, and the
    centres of a whole batch are formed in one vectorised step.
    """

    def __init__(self, config: FlockConfig, controller, rec: Recorder, p, v):
        self.config = config
        self.controller = controller
        self.rec = rec
        self.H = config.horizon
        self.P = config.replan_period
        n = p.shape[0]
        self.n = n
        self.store = PlanStore(p, v)
        self.start = np.zeros(n)  # when the current plan began to be executed
        self.segments: list[list[Pieces]] = [[] for _ in range(n)]
        self.last_plan = np.full(n, -np.inf)  # time of the latest plan
        self.safe_until = np.full(n, np.inf)  # end of the checked stretch of the plan
        self.planned_seq = np.full(n, -1)  # batch number of the latest plan of each boid
        # touch points of each boid's current plan, safety points naming boids (not indices)
        self.hints: list[tuple | None] = [None] * n
        self.warm = bool(getattr(controller, "warm_start", False))
        self.workers: Workers | None = None  # set by _run_planning for config.workers > 1
        self.changed_seq = np.full(n, -1)  # batch number of the latest new trajectory
        self.seq = 0
        k = config.k
        self._pred: list[Trajectory | None] = [None] * n
        self._pred_key = np.full((n, 2), -1.0)  # (t, version) of the cached prediction
        self._centre: list[Trajectory | None] = [None] * n
        self._centre_t = np.full(n, np.nan)
        self._centre_nb = np.full((n, k), -1, dtype=np.int64)
        self._centre_ver = np.full((n, k), -1, dtype=np.int64)
        self.slack_total = 0.0
        # largest speeds over [t, t + H] and positions at t, for the horizon check, made on
        # first use at each planning instant t
        self._speed_t, self._speed, self._where, self._tick = np.nan, np.zeros(n), p, 0.0
        self._at = np.zeros((n, HORIZON_WINDOWS, p.shape[1]))  # positions at the windows
        self._at_times = np.zeros(HORIZON_WINDOWS)
        self.rng = np.random.default_rng(config.seed + 1)
        self.priority = self.rng.permutation(n)

    # -- predictions and centres ----------------------------------------------------------
    def predictions(self, rows: np.ndarray, t: float) -> list[Trajectory]:
        """Boids ``rows``' latest plans over ``[t, t + H]`` (coasting past their end)."""
        ver = self.store.version[rows]
        stale = rows[(self._pred_key[rows, 0] != t) | (self._pred_key[rows, 1] != ver)]
        if stale.size:
            pieces = self.store.windows(stale, t, t + self.H).all_pieces()
            for j, pc in zip(stale.tolist(), pieces, strict=True):
                self._pred[j] = pieces_trajectory(pc)
            self._pred_key[stale, 0] = t
            self._pred_key[stale, 1] = self.store.version[stale]
        return [self._pred[j] for j in rows.tolist()]

    def centres(self, batch: np.ndarray, t: float) -> list[Trajectory]:
        """Mean of the neighbours' predictions for every boid of ``batch``."""
        nb = self.rec.nb[batch]
        ver = self.store.version[nb]
        stale = (self._centre_t[batch] != t) | np.any(self._centre_nb[batch] != nb, axis=1) \
            | np.any(self._centre_ver[batch] != ver, axis=1)
        if stale.any():
            todo = batch[stale]
            need, inv = np.unique(self.rec.nb[todo], return_inverse=True)
            win = self.store.windows(need, t, t + self.H)
            k = nb.shape[1]
            mean = win.combine(inv.reshape(todo.shape[0], k), np.full(k, 1.0 / k))
            for i, pc in zip(todo.tolist(), mean.all_pieces(), strict=True):
                self._centre[i] = pieces_trajectory(pc)
            self._centre_t[todo] = t
            self._centre_nb[todo] = nb[stale]
            self._centre_ver[todo] = ver[stale]
        return [self._centre[i] for i in batch.tolist()]

    # -- one planning instant ----------------------------------------------------------------
    def begin(self, t: float, p: np.ndarray, v: np.ndarray, acc: np.ndarray) -> None:
        """Spatial index of the instant: candidate pairs for safety within one period.

        ``s_i`` is boid i's largest speed over the next ``replan_period`` P along its
        current plan (exact, from the roots of the speed's derivative; ``v_max`` when there
        is a speed limit). Boids i and j are candidates when ``|p_i - p_j| <= 2R + (s_i +
        s_j) P``: found from the faster one's ball of radius ``2R + 2 s P`` in one KD-tree
        query. A boid's safety set is its candidates and its k nearest neighbours.
        """
        cfg = self.config
        n = self.n
        if cfg.v_max is not None:
            speed = np.full(n, cfg.v_max)
        else:
            speed = self.store.max_speed(t, t + self.P)
        safe = 2.0 * cfg.R
        balls = cKDTree(p).query_ball_point(p, safe + 2.0 * speed * self.P)
        rows = np.repeat(np.arange(n), [len(b) for b in balls])
        cols = np.fromiter((j for b in balls for j in b), dtype=np.int64, count=rows.size)
        gap = np.linalg.norm(p[rows] - p[cols], axis=1)
        keep = (rows != cols) & (gap <= safe + (speed[rows] + speed[cols]) * self.P)
        rows, cols = rows[keep], cols[keep]
        code = np.unique(np.concatenate((rows * n + cols, cols * n + rows)))  # symmetric
        rows, cols = code // n, code % n
        self.adj_cols = cols
        self.adj_ptr = np.concatenate(([0], np.cumsum(np.bincount(rows, minlength=n))))
        # who may not plan in one batch: safety candidates and k-NN neighbours either way
        nb = self.rec.nb
        ki, kj = np.repeat(np.arange(n), nb.shape[1]), nb.ravel()
        both = np.unique(np.concatenate((code, ki * n + kj, kj * n + ki)))
        self.conflict_cols = both % n
        self.conflict_ptr = np.concatenate(([0], np.cumsum(np.bincount(both // n,
                                                                       minlength=n))))
        self._safety: dict[int, np.ndarray] = {}
        self._p, self._v, self._acc = p, v, acc
        self._tick = t

    def safety_set(self, i: int) -> np.ndarray:
        hit = self._safety.get(i)
        if hit is None:
            near = self.adj_cols[self.adj_ptr[i]: self.adj_ptr[i + 1]]
            hit = np.union1d(near, self.rec.nb[i])
            self._safety[i] = hit
        return hit

    def replan(self, batch: Sequence[int], t: float, reasons: dict[int, str],
               label: str = "", at_tick: bool = True) -> None:
        """One batch of simultaneous plans: all see the plans from before the batch.

        Every plan is adopted only after the horizon check (:meth:`horizon_conflicts`): a
        boid whose new plan comes closer than ``2R`` to the current plan of a boid outside
        its safety set (a later batch-mate's new plan included) is planned again with
        those boids added, at most :data:`HORIZON_ROUNDS` times; a plan that still
        conflicts is not adopted, like an infeasible one.
        """
        rows = np.asarray(batch, dtype=np.int64)
        if at_tick:
            p0s, v0s = self._p[rows], self._v[rows]
        else:
            p0s, v0s, _ = self.store.states(t, rows)
        centres = self.centres(rows, t)
        self.predictions(np.unique(np.concatenate([self.safety_set(i) for i in batch])), t)
        # First plans of the whole batch in the worker processes: every boid plans against
        # the predictions from before the batch. A boid whose predictions have changed by
        # its turn (a batch-mate's new plan refreshed by an earlier horizon check) is
        # planned here again, so the result is the one of planning in turn.
        ahead = None  # (the predictions used, the plan) per boid, in batch order
        if self.workers is not None and rows.shape[0] > 1:
            calls = []
            for q, i in enumerate(rows.tolist()):
                safety = self.safety_set(i)
                calls.append((p0s[q], v0s[q], t, centres[q],
                              [self._pred[j] for j in safety.tolist()], self.H,
                              self.hint_kwargs(i, safety)))
            ahead = zip([c[4] for c in calls], self.workers.imap(calls), strict=True)
        for q, i in enumerate(rows.tolist()):
            safety = self.safety_set(i)
            others = [self._pred[j] for j in safety.tolist()]  # fresh: see above
            added: list[int] = []
            rejected = ""
            for rnd in range(HORIZON_ROUNDS + 1):
                result = None  # a worker's plan, when it used this boid's predictions
                if rnd == 0 and ahead is not None:
                    used, made = next(ahead)
                    if same_points(used, others):
                        result = made
                if result is None:
                    result = self.controller.plan(p0s[q], v0s[q], t0=t, centre=centres[q],
                                                  neighbours=others, horizon=self.H,
                                                  **self.hint_kwargs(i, safety))
                status = str(getattr(result, "status", "optimal"))
                traj = getattr(result, "trajectory", None)
                if traj is None or status == "infeasible":
                    break
                if abs(traj.t0 - t) > break_tol(t):
                    raise ValueError(f"controller returned a trajectory starting at "
                                     f"{traj.t0!r}, expected t0 = {t!r}")
                pieces = trajectory_pieces(traj)
                until = getattr(result, "safe_until", None)
                until = t + self.H if until is None else min(float(until), t + self.H)
                hit, speed = self.horizon_conflicts(i, pieces, t, safety, until)
                if not hit.size:
                    break
                if rnd == HORIZON_ROUNDS:
                    status, traj = "infeasible", None
                    rejected = (f"the plan still comes closer than 2R to boids {hit.tolist()} "
                                f"outside its safety set after {HORIZON_ROUNDS} more plans")
                    break
                added += hit.tolist()
                safety = np.union1d(safety, hit)
                self._safety[i] = safety
                self.predictions(hit, t)  # a batch-mate's new plan, if it is one
                others = [self._pred[j] for j in safety.tolist()]
            cost = getattr(result, "slack_cost", 0.0) or 0.0
            more = f"; horizon check added {sorted(added)}" if added else ""
            self.rec.events.append(Event(t, i, "replan", f"{reasons.get(i, 'periodic')}; "
                                                         f"status {status}{label}{more}",
                                         str(status)))
            if traj is None or status == "infeasible":
                msg = rejected or str(getattr(result, "message", ""))
                self.rec.events.append(Event(t, i, "infeasible", msg or status, str(status)))
            else:
                if cost > 0.0 or status == "slack":
                    self.slack_total += float(cost)
                    self.rec.events.append(Event(t, i, "slack",
                                                 f"slack cost {float(cost)!r}", str(status)))
                self.adopt(i, pieces, t, speed, until)
                if self.warm:
                    self.keep_hint(i, result, safety)
            self.last_plan[i] = t
            self.planned_seq[i] = self.seq
        self.seq += 1

    def hint_kwargs(self, i: int, safety: np.ndarray) -> dict:
        """``{"hint": ...}`` for a warm-starting controller (nothing for another one): boid
        i's previous touch points for a plan against the boids ``safety`` (in that order),
        safety points re-indexed, those of boids not in ``safety`` dropped; ``None`` before
        its first plan."""
        if not self.warm:
            return {}
        kept = self.hints[i]
        if kept is None:
            return {"hint": None}
        index = {b: k for k, b in enumerate(safety.tolist())}
        out = []
        for p in kept:
            if p.kind == "safety":
                k = index.get(p.neighbour)
                if k is None:
                    continue
                p = dataclasses.replace(p, neighbour=k)
            out.append(p)
        return {"hint": tuple(out)}

    def keep_hint(self, i: int, result: PlanLike, safety: np.ndarray) -> None:
        """Keep the touch points of boid i's adopted plan (``()`` when it has none), safety
        points naming boids."""
        pts = getattr(result, "touch_points", ())
        ids = safety.tolist()
        self.hints[i] = tuple(dataclasses.replace(p, neighbour=ids[p.neighbour])
                              if p.kind == "safety" else p for p in pts)

    def adopt(self, i: int, pieces: Pieces, t: float, speed: float,
              until: float | None = None) -> None:
        """Make ``pieces`` boid i's plan from ``t`` on (the executed part of the old one is
        kept in ``segments``); ``speed`` is its largest speed over ``[t, t + H]``, ``until``
        the end of its checked stretch (``t + H`` when not given)."""
        if t > self.start[i] + instant_tol(t):
            done = self.store.windows(np.array([i]), self.start[i], t).all_pieces()
            self.segments[i].append(done[0])
        self.store.store(i, pieces)
        self.safe_until[i] = t + self.H if until is None else until
        if self._speed_t == t:
            self._speed[i] = speed
            self._at[i] = self.store.positions(self._at_times, np.array([i]))[0]
        self.start[i] = t
        self.changed_seq[i] = self.seq

    def horizon_conflicts(self, i: int, pieces: Pieces, t: float, safety: np.ndarray,
                          until: float | None = None) -> tuple[np.ndarray, float]:
        """Boids outside ``safety`` whose current plans come closer than ``2R`` to boid
        i's plan ``pieces`` on ``[t, until]`` (``until`` defaults to ``t + H``; exact,
        polynomial roots), and a bound of the plan's largest speed
        (``planner.flock.store.speed_bound``).

        The plan was checked only against ``safety``, the boids that can reach boid i
        within one replanning period; a plan lasts a whole horizon and is kept when the
        next plans fail, so it is checked here against every boid whose plan can come
        within ``2R`` of it before the horizon ends: ``|p_i - p_j| <= 2R + (s_i + s_j) H``
        with ``s`` the largest speeds over the horizon (a bound for boid i's new plan, the
        exact value for the others' current plans), and then, window by window
        (:data:`HORIZON_WINDOWS`), ``|p_i(t_k) - p_j(t_k)| <= 2R + (s_i + s_j) H / K`` at
        some window start ``t_k``. Plans are compared as the predictions are, coasting past
        their ends.
        """
        H, safe = self.H, 2.0 * self.config.R
        if self._speed_t != t:  # once per planning instant (and adopted plans updated)
            self._speed, self._speed_t = self.store.max_speed(t, t + H), t
            self._where = self._p if t == self._tick else self.store.states(t)[0]
            self._at_times = t + H * np.arange(HORIZON_WINDOWS) / HORIZON_WINDOWS
            self._at = self.store.positions(self._at_times)
        s_i = speed_bound(pieces)
        gap = np.linalg.norm(self._where - self._where[i], axis=1)
        near = gap <= safe + (s_i + self._speed) * H
        near[i] = False
        near[safety] = False
        cand = np.nonzero(near)[0]
        if cand.size:
            # Window by window: a boid within 2R of the plan at some time of a window was,
            # at the window's start, within 2R + (s_i + s_j) * (window length) of it.
            at = positions_along(pieces, self._at_times)  # (K, d)
            reach = safe + (s_i + self._speed[cand]) * (H / HORIZON_WINDOWS)
            dist = np.linalg.norm(self._at[cand] - at[None], axis=2)  # (C, K)
            cand = cand[np.any(dist <= reach[:, None], axis=1)]
        if not cand.size:
            return cand, s_i
        own = PlanStore(self._p[i: i + 1], self._v[i: i + 1])
        own.store(0, pieces)
        end = t + H if until is None else until
        mine = own.windows(np.zeros(1, dtype=np.int64), t, end)
        both = Windows.stack([mine, self.store.windows(cand, t, end)])
        members = np.stack((np.zeros(cand.size, dtype=np.int64),
                            np.arange(1, cand.size + 1)), axis=1)
        low, _ = both.combine(members, np.array([1.0, -1.0])).extremes()
        return cand[low < (safe - CONTACT_ATOL) ** 2], s_i


    # -- event trigger --------------------------------------------------------------------
    def violations(self, t: float, skip: np.ndarray) -> list[int]:
        """Boids whose plan breaks a constraint within ``[t, t + P]`` against new plans.

        Only a boid that sees new information (a watched boid -- a k-NN neighbour or a
        safety candidate -- changed its plan after the boid last planned) is checked. A
        bound from the current relative position and velocity and the largest ``|u|`` left
        in the plans prunes most checks; the rest are exact (:meth:`Windows.extremes`),
        all at once. Call :meth:`begin` for this instant first.
        """
        n, nb = self.n, self.rec.nb
        k = nb.shape[1]
        degree = np.diff(self.adj_ptr)
        rows = np.concatenate((np.repeat(np.arange(n), k), np.repeat(np.arange(n), degree)))
        cols = np.concatenate((nb.ravel(), self.adj_cols))
        fresh = self.changed_seq[cols] > self.planned_seq[rows]
        seen = np.zeros(n, dtype=bool)
        seen[rows[fresh]] = True
        cand = np.nonzero(seen & ~skip)[0]
        if cand.size == 0:
            return []
        p, v, acc = self._p, self._v, self._acc
        P, D, safe = self.P, self.config.D, 2.0 * self.config.R
        curve = 0.5 * P * P
        # task: |s(t + tau)| <= max(|s0|, |s0 + w0 P|) + (P^2 / 2) (A_i + mean_j A_j)
        nbc = nb[cand]
        s0 = p[cand] - p[nbc].mean(axis=1)
        w0 = v[cand] - v[nbc].mean(axis=1)
        reach = np.maximum(np.linalg.norm(s0, axis=1), np.linalg.norm(s0 + w0 * P, axis=1))
        reach += curve * (acc[cand] + acc[nbc].mean(axis=1))
        pad = 1e-9 * (1.0 + D * D)
        task = cand[reach**2 > D * D + FEASIBILITY_ATOL - pad]
        # safety: |d(t + tau)| >= min_tau |d0 + w tau| - (P^2 / 2) (A_i + A_j)
        counts = degree[cand]
        pi = np.repeat(cand, counts)
        first = np.repeat(self.adj_ptr[cand] - (np.cumsum(counts) - counts), counts)
        pj = self.adj_cols[first + np.arange(pi.size)]
        if pi.size:
            near = segment_min(p[pi] - p[pj], v[pi] - v[pj], P) - curve * (acc[pi] + acc[pj])
            keep = near < safe + 1e-9 * (1.0 + safe)
            pi, pj = pi[keep], pj[keep]
        if task.size == 0 and pi.size == 0:
            return []
        involved = np.unique(np.concatenate((task, nb[task].ravel(), pi, pj)))
        win = self.store.windows(involved, t, t + P)
        out: set[int] = set()
        if task.size:
            members = np.searchsorted(involved, np.concatenate((task[:, None], nb[task]), axis=1))
            rel = win.combine(members, np.concatenate(([1.0], np.full(k, -1.0 / k))))
            _, high = rel.extremes()
            out.update(task[high - D * D > FEASIBILITY_ATOL].tolist())
        if pi.size:
            members = np.searchsorted(involved, np.stack((pi, pj), axis=1))
            low, _ = win.combine(members, np.array([1.0, -1.0])).extremes()
            out.update(pi[low < (safe - CONTACT_ATOL) ** 2].tolist())
        return sorted(out)

    # -- the schedule ------------------------------------------------------------------------
    def batches(self, due: np.ndarray) -> list[list[int]]:
        """Order the boids due at one instant into batches of simultaneous planners.

        Sequential order: a greedy colouring (in index order) of the due boids in the graph
        of k-NN neighbourhoods (either way) and safety candidates of :meth:`begin`, colour
        by colour; no boid plans against the old plan of a boid that could reach it or that
        is its neighbour. Call :meth:`begin` for this instant first.
        """
        if not due.size:
            return []
        if self.config.order == "asynchronous":
            rank = np.empty_like(self.priority)
            rank[self.priority] = np.arange(self.priority.size)
            return [[int(i)] for i in due[np.argsort(rank[due])]]
        colour = np.full(self.n, -1, dtype=np.int64)
        ptr, cols = self.conflict_ptr, self.conflict_cols
        for i in np.sort(due).tolist():
            taken = colour[cols[ptr[i]: ptr[i + 1]]]
            used = np.zeros(taken.size + 1, dtype=bool)
            used[taken[(taken >= 0) & (taken <= taken.size)]] = True
            colour[i] = int(np.argmin(used))
        picked = colour[due]
        return [sorted(due[picked == c].tolist()) for c in range(int(picked.max()) + 1)
                if np.any(picked == c)]
