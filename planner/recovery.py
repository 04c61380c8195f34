"""Soft task constraint: plans that drive ``g`` back to ``<= 0`` at the least total cost.

When the hard problem has no feasible plan -- ``g(t0) > 0`` right after a neighbourhood
switch, a boid on the circle moving outward, limits that forbid turning in time -- Problem 1
softens the task constraint with the slack ``eta^2 >= g``; the cost becomes

    J = 1/2 integral |u|^2 dt + (alpha / 2) integral max(g, 0) dt,

(the scaling of the penalty-arc derivation: the Hamiltonian's running cost carries
``alpha/2 * (|s|^2 - D^2)`` where ``g > 0``, which gives ``s'''' = -alpha s - c''''`` on the
penalty arc). Safety and the limits stay hard.

Recovery plans (polynomial)
---------------------------
The planner offers *recovery* candidates: the touch-set plan (:mod:`planner.touchset`) with
the task constraint imposed only from a recovery time ``t_r`` on, and safety and the limits
over the whole horizon. Before ``t_r`` the boid may stay outside the circle; from ``t_r``
on ``g <= 0``. The slack integral is exact (roots of ``g`` on each piece). ``t_r`` is chosen
among :data:`~planner.tolerances.SLACK_RECOVERY_FRACTIONS` of the horizon and refined by
a golden-section step around the best one; the cheapest total cost wins. This family is
polynomial and exact to check; it is not the penalty arc of the paper's primitives (whose
optimum is cheaper when ``alpha`` is small): that arc is non-polynomial, and the planner
uses the recovery family until the primitives provide a closed form and an exact check for
it.

When no recovery time works (the limits forbid it, a fixed terminal state lies outside
the circle, neighbours wedge the boid outside it before the horizon ends) two plans are
compared with the recovery family's: the plan that keeps only safety and the limits
(structure ``"unrecovered"``; typically a coast along which ``g`` keeps growing) and the
touch-set plan for the circle widened to ``D'^2 = D^2 + delta`` over the whole horizon
(structure ``"relaxed@D'=..."``), with the smallest workable ``delta`` found by bisection
between ``max(g(t0), 0)`` and the largest ``g`` of the unrecovered plan (which meets the
widened constraint, so the search has a feasible end). Every plan is priced with the true
``D``: energy plus the exact slack integral. The widened plan stays within ``D'`` instead of
drifting away, but is still not the soft optimum when that one keeps ``g <= 0`` until the
boid is wedged and leaves the circle only then.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from planner import candidates as cd
from planner.feasibility import check, slack_integral
from planner.plans import ConstraintSummary
from planner.points import TERMINAL_KINDS
from planner.problem import Problem
from planner.tolerances import (
    MIN_TOUCH_DELAY,
    SLACK_RECOVERY_FRACTIONS,
    SLACK_RELAX_STEPS,
    TASK_ATOL,
)
from planner.touchset import plan_touch_set, plan_with_sides, terminal_points
from primitives import pieces as pc

__all__ = ["plan_slack", "integral", "recovery", "relaxed"]


def _unrecovered(problem: Problem):
    """No recovery time works: the cheapest plan that keeps safety and the limits only."""
    initial = terminal_points(problem)
    ts = plan_touch_set(problem, initial, use_task=False)
    if not ts.feasible:
        return None
    cand = cd.Candidate("unrecovered", ts.arcs, ts.pieces, ts.energy, False)
    return cand, ts.check, 0.5 * problem.params.alpha * integral(problem, ts.pieces)


def integral(problem: Problem, pieces: pc.Pieces) -> float:
    """Exact ``integral of max(g, 0) dt`` of a polynomial plan (m^2 s)."""
    return slack_integral(problem, pieces)


def recovery(problem: Problem, t_r: float, *, normals: dict | None = None,
             search: bool = True) -> tuple[cd.Candidate, ConstraintSummary, float] | None:
    """The touch-set plan with ``g <= 0`` required from ``t_r`` on; ``None`` if infeasible.

    Parameters
    ----------
    problem : Problem
    t_r : float
        Recovery time (absolute).
    normals : dict, optional
        Pass sides of the neighbours (:func:`planner.touchset.plan_with_sides`).
    search : bool
        Search the pass sides when none are given.

    Returns
    -------
    (candidate, check, slack_cost)
    """
    return _recovery(problem, t_r, normals, search)[0]


def _recovery(problem: Problem, t_r: float, normals, search: bool, seed=()):
    """:func:`recovery` and the pass sides its plan was built with; ``seed`` are points
    to start the exchange iteration from (the active points of a plan for a nearby
    recovery time: task points before ``t_r`` are dropped)."""
    initial = terminal_points(problem) + tuple(
        p for p in seed if p.kind not in TERMINAL_KINDS and (p.kind != "task" or p.time >= t_r))
    ts, sides = plan_with_sides(problem, initial, task_from=t_r, normals=normals or None,
                                search=search)
    if not ts.feasible:
        return None, sides, ts
    name = f"recovery@{t_r - problem.t0:.3g}s"
    cand = cd.Candidate(name, ts.arcs, ts.pieces, ts.energy, False)
    cost = 0.5 * problem.params.alpha * integral(problem, ts.pieces)
    return (cand, ts.check, cost), sides, ts


def relaxed(problem: Problem, delta: float, *, normals: dict | None = None,
            search: bool = False) -> tuple[cd.Candidate, ConstraintSummary, float] | None:
    """The touch-set plan for the task circle widened to ``D'^2 = D^2 + delta``.

    The widened task constraint ``|p - c|^2 - D'^2 <= 0`` is imposed over the whole horizon
    (from ``t0 + MIN_TOUCH_DELAY`` on, where a point may be placed), safety and the limits
    as in Problem 1. The plan is solved on the widened problem; its check (safety, limits,
    and the task value ``max g`` with the true ``D``) and its slack cost are exact on the
    real one. ``None`` if the touch-set iteration finds no feasible plan.

    Returns
    -------
    (candidate, exact check, slack_cost)
    """
    r = _relaxed(problem, delta, normals, search)
    return None if r is None else (r[0], check(problem, r[0].pieces, exact=True), r[2])


def _relaxed(problem: Problem, delta: float, normals, search: bool):
    """:func:`relaxed` without the final exact check (``None`` in its place)."""
    prm = problem.params
    # Problem caches nothing derived from D (its grids hold the centre and the neighbours
    # only), so swapping the parameters is the whole widened problem.
    wide = replace(problem, params=replace(prm, D=float(np.sqrt(prm.D ** 2 + delta))))
    initial = terminal_points(problem)
    ts, _ = plan_with_sides(wide, initial, task_from=problem.t0 + MIN_TOUCH_DELAY,
                            normals=normals or None, search=search)
    if not ts.feasible:
        return None
    name = f"relaxed@D'={wide.params.D:.4g}"
    cand = cd.Candidate(name, ts.arcs, ts.pieces, ts.energy, False)
    return cand, None, 0.5 * prm.alpha * integral(problem, ts.pieces)


def _relaxed_search(problem: Problem, unrecovered, sides: dict):
    """The cheapest widened-circle plan (:func:`relaxed`) found by bisection on ``delta``
    (its check is ``None``: the caller checks the plan it keeps on the real problem).

    ``delta`` is searched in ``(lo, hi]``: ``hi`` is the largest ``g`` of the unrecovered
    plan (which satisfies the widened constraint, so the widened problem is feasible there),
    ``lo`` is ``max(g(t0), 0)`` (no plan can be inside a circle narrower than where it
    starts). :data:`~planner.tolerances.SLACK_RELAX_STEPS` midpoints are tried; a
    feasible one lowers ``hi``, an infeasible one raises ``lo``. Every feasible plan is
    priced with the true ``D`` (energy plus exact slack cost) and the cheapest is returned
    (``None`` if none was feasible).
    """
    if unrecovered is None:
        return None
    hi = check(problem, unrecovered[0].pieces, exact=True, neighbours=False).task
    x0 = problem.centre_at(problem.t0) - problem.p0
    lo = max(float(x0 @ x0) - problem.params.D ** 2, 0.0)
    best = None
    for _ in range(SLACK_RELAX_STEPS):
        if hi - lo <= TASK_ATOL:
            break
        mid = 0.5 * (lo + hi)
        r = _relaxed(problem, mid, sides, False)
        if r is None:
            lo = mid
            continue
        hi = mid
        if _total(r) < _total(best):
            best = r
    return best


def _total(r) -> float:
    return np.inf if r is None else r[0].energy + r[2]


def plan_slack(problem: Problem) -> tuple[cd.Candidate, ConstraintSummary, float] | None:
    """Cheapest recovery plan (energy + slack cost), or ``None`` if none keeps safety.

    The recovery time is scanned over :data:`~planner.tolerances.
    SLACK_RECOVERY_FRACTIONS` of the horizon with the exchange iteration's own pass sides,
    then refined by two golden-section steps on the bracket round the best fraction (three
    more plans: the second step reuses a point of the first). Only when every recovery time
    fails are the pass sides searched (:func:`planner.touchset.search_sides`), at the latest
    recovery time, where the task constraint asks least; the sides found are kept for the
    rest of the search.

    When every recovery time fails on the searched sides too, the cheapest of the
    unrecovered plan and the widened-circle plans (:func:`relaxed`, at most
    :data:`~planner.tolerances.SLACK_RELAX_STEPS` of them, on the sides found) is
    returned.

    Returns
    -------
    (candidate, exact check, slack_cost)
    """
    T = problem.horizon
    t0 = problem.t0
    results: dict[float, tuple] = {}
    sides: dict = {}

    seeds: dict[float, tuple] = {}  # active points of the feasible plans, by fraction

    def cost_at(frac: float, search: bool = False) -> float:
        nonlocal sides
        frac = float(np.clip(frac, MIN_TOUCH_DELAY / T, 1.0))
        if frac not in results or search:
            near = min(seeds, key=lambda f: abs(f - frac), default=None)
            r, used, ts = _recovery(problem, t0 + frac * T, sides, search,
                                    seeds[near] if near is not None else ())
            if r is not None:
                seeds[frac] = ts.points
            if search and r is not None:
                sides = used
            if frac not in results or _total(r) < _total(results[frac]):
                results[frac] = r
        return _total(results[frac])

    fr = list(SLACK_RECOVERY_FRACTIONS)
    costs = [cost_at(f) for f in fr]
    fallback = None
    if not np.isfinite(min(costs)):
        # The iteration's first guesses of the pass sides failed at every recovery time.
        costs[-1] = cost_at(fr[-1], search=True)
        fallback = _unrecovered(problem)  # keeping only safety may still be cheaper
        if not np.isfinite(costs[-1]):
            # No recovery time: between recovering and ignoring g, a widened circle.
            wide = _relaxed_search(problem, fallback, sides)
            if wide is not None and _total(wide) < _total(fallback):
                cand, _, cost = wide
                return cand, check(problem, cand.pieces, exact=True), cost
            return fallback
        if sides:  # the earlier recovery times again, on the sides found
            for i in range(len(fr) - 1):
                results.pop(_clip(fr[i], T), None)
                costs[i] = cost_at(fr[i])
    k = int(np.argmin(costs))
    lo = fr[k - 1] if k > 0 else 0.5 * fr[0]
    hi = fr[k + 1] if k + 1 < len(fr) else fr[k]
    # Golden-section steps on [lo, hi]: the interior point kept by one step is an interior
    # point of the next, so each step after the first costs one plan.
    g = 0.5 * (np.sqrt(5.0) - 1.0)
    a, b = lo, hi
    x1, x2 = b - g * (b - a), a + g * (b - a)
    f1, f2 = cost_at(x1), cost_at(x2)
    for step in range(2):
        if f1 <= f2:
            b, x2, f2 = x2, x1, f1
            if step == 1:
                break
            x1 = b - g * (b - a)
            f1 = cost_at(x1)
        else:
            a, x1, f1 = x1, x2, f2
            if step == 1:
                break
            x2 = a + g * (b - a)
            f2 = cost_at(x2)
    best = min((v for v in results.values() if v is not None), key=_total)
    if fallback is not None and _total(fallback) < _total(best):
        best = fallback
    cand, chk, cost = best
    if np.isnan(chk.speed) or np.isnan(chk.control):
        chk = check(problem, cand.pieces, exact=True)
    return cand, chk, cost


def _clip(frac: float, T: float) -> float:
    return float(np.clip(frac, MIN_TOUCH_DELAY / T, 1.0))
