"""The separating plan: what a boid does when safety is already lost at ``t0``.

When a neighbour is closer than ``2R`` at ``t0``, or exactly at ``2R`` and closing in, no
plan is safe: the constraint is broken now, or is broken at once whatever the (finite)
control, since ``u`` enters the distance only at second order. Problem 1 has no answer
there, and a boid that keeps its previous plan keeps the motion that brought it into
contact. The separating plan gets it out:

1. *Push.* A constant control ``u = a n`` over ``[t0, t0 + tau]``, ``n`` the unit vector
   away from the offending neighbours at ``t0`` (the sum of the unit vectors from each of
   them; away from the closest one when those cancel), and ``a >= 0`` the smallest
   magnitude that puts every offender at least ``2R (1 + SEPARATION_MARGIN)`` away *along*
   ``n`` at ``t0 + tau``, against its predicted position then -- so at least that far away.
   ``tau`` is the shortest of ``T / 2^m`` (``m = SHORT_HORIZON_HALVINGS .. 1``, the ladder of
   the partial plans) for which the push respects the control and speed limits (``|v|^2`` is
   convex along a constant control, so its ends decide) and keeps ``2R`` from every other
   neighbour (exact check).
2. *Then plan.* From the state at ``t0 + tau`` the boid plans Problem 1 over the rest of the
   horizon with the same predictions (:func:`planner.hybrid.solve_problem`, partial plans
   allowed); the first ``tau`` of the ladder whose rest has an optimal, slack or partial
   plan is taken.

The push is not optimal in any sense of Problem 1, and during it the boid is closer than
``2R`` to the offenders: the plan's status is ``"separating"`` and its ``safe_from`` is
``t0 + tau``. ``None`` when no ``tau`` of the ladder works.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from primitives import Cubic
from primitives import pieces as pc

from .feasibility import Problem, check
from .plan_tolerances import LIMIT_RTOL, SEPARATION_MARGIN, SHORT_HORIZON_HALVINGS

__all__ = ["Separation", "push_direction", "separate"]


@dataclass(frozen=True, slots=True)
class Separation:
    """A push and the plan that follows it (see the module notes).

    Attributes
    ----------
    push : primitives.Cubic
        The constant-control arc over ``[t0, t0 + tau]``.
    tau : float
        Length of the push.
    magnitude : float
        ``|u|`` during the push.
    rest : planner.plans.Plan
        The plan from ``t0 + tau`` to the end of the horizon.
    """

    push: Cubic
    tau: float
    magnitude: float
    rest: Any


def push_direction(p0: np.ndarray, offenders: np.ndarray) -> np.ndarray:
    """Unit vector away from the points ``offenders (m, d)`` as seen from ``p0 (d,)``: the
    normalised sum of the unit vectors ``(p0 - q_j) / |p0 - q_j|``, or the one from the
    closest point when the sum is shorter than 1/2 (the pushes nearly cancel)."""
    away = p0[None, :] - offenders
    dist = np.linalg.norm(away, axis=1)
    units = away / dist[:, None]
    n = units.sum(axis=0)
    size = float(np.linalg.norm(n))
    if size < 0.5:
        return units[int(np.argmin(dist))]
    return n / size


def separate(problem: Problem, offenders: list[int],
             solve: Callable[[Problem], object]) -> Separation | None:
    """The separating plan of ``problem`` against the neighbours ``offenders`` (indices into
    ``problem.neighbours``), planning the rest with ``solve``; ``None`` when the ladder of
    push lengths has none (see the module notes)."""
    prm = problem.params
    t0, T, p0, v0 = problem.t0, problem.horizon, problem.p0, problem.v0
    nbs = problem.neighbours
    n = push_direction(p0, np.stack([pc.evaluate(nbs[j], t0) for j in offenders]))
    hit = set(offenders)
    others = [j for j in range(len(nbs)) if j not in hit]
    target = 2.0 * prm.R * (1.0 + SEPARATION_MARGIN)
    zero = np.zeros_like(p0)
    for m in range(SHORT_HORIZON_HALVINGS, 0, -1):
        tau = T / 2.0**m
        t1 = t0 + tau
        # n . (p(t1) - q_j(t1)) = n . (p0 + v0 tau - q_j(t1)) + a tau^2 / 2 >= target
        ahead = [float(n @ (p0 + v0 * tau - pc.evaluate(nbs[j], t1))) for j in offenders]
        a = max(0.0, max(2.0 * (target - x) / tau**2 for x in ahead))
        if prm.u_max is not None and a > prm.u_max * (1.0 + LIMIT_RTOL):
            continue
        push = Cubic(t0, t1, p0, v0, a * n, zero)
        p1, v1 = push.position(t1), push.velocity(t1)
        if prm.v_max is not None and float(np.linalg.norm(v1)) > max(
                prm.v_max * (1.0 + LIMIT_RTOL), float(np.linalg.norm(v0))):
            continue
        if others:
            first = problem.restricted(t0, t1, p0, v0, keep=others)
            if not check(first, pc.Pieces(np.array([t0, t1]), push.coeffs[None]),
                         exact=False).safety_ok:
                continue
        rest = solve(problem.restricted(t1, problem.tf, p1, v1, terminal=problem.terminal))
        if rest.status in ("optimal", "slack", "partial"):
            return Separation(push, tau, a, rest)
    return None
