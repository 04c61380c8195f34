"""The two kinds of controller the flock loop can run, and the default one.

* a **planning controller** (:class:`PlanningController`): ``plan(p0, v0, *, t0, centre,
  neighbours, horizon)`` for one boid, returning a :class:`PlanLike`; the default,
  :class:`HybridPlanner`, calls :func:`planner.plan`;
* a **reactive controller** (:class:`ReactiveController`): ``control(positions,
  velocities, neighbours) -> u`` for the whole flock, held constant over each step (the
  baselines of :mod:`planner.baselines`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol, runtime_checkable

import numpy as np

from planner.flock.config import TERMINALS
from planner.hybrid import plan, prepare, solve_problem
from planner.plans import Plan
from planner.points import Point
from primitives import pieces as pc
from primitives.trajectory import Trajectory

__all__ = ["PlanLike", "PlanningController", "ReactiveController", "HybridPlanner"]


@runtime_checkable
class PlanLike(Protocol):
    """What the loop reads from a plan (``planner.Plan`` has all of it).

    A plan may also have ``safe_until`` (``planner.Plan.safe_until``): a plan with status
    ``"partial"`` keeps safety only up to then, and the loop plans the boid again before
    it. Without it, a plan that is not ``"infeasible"`` counts as safe over the horizon.
    """

    trajectory: Trajectory | None
    status: str
    slack_cost: float
    message: str


@runtime_checkable
class PlanningController(Protocol):
    """A planner the loop calls for one boid at a time."""

    def plan(self, p0: np.ndarray, v0: np.ndarray, *, t0: float, centre: Trajectory,
             neighbours: Sequence[Trajectory], horizon: float) -> PlanLike:
        """Plan boid motion from ``(p0, v0)`` at ``t0`` over ``horizon`` seconds.

        ``centre`` is the predicted neighbourhood centre and ``neighbours`` the predicted
        motions of the boids it must keep ``2R`` away from, all over ``[t0, t0 + horizon]``.

        A controller with a true ``warm_start`` attribute is also passed ``hint=``: the
        ``touch_points`` of the boid's previous plan that lie ahead, each safety point's
        ``neighbour`` re-indexed into ``neighbours`` (points of boids no longer there
        dropped), or ``None`` for the boid's first plan.
        """


@runtime_checkable
class ReactiveController(Protocol):
    """A whole-flock feedback law, held constant over each step (zero-order hold)."""

    def control(self, positions: np.ndarray, velocities: np.ndarray,
                neighbours: np.ndarray) -> np.ndarray:
        """Controls ``(N, d)`` for the state ``(N, d)``, ``(N, d)`` and neighbours ``(N, k)``."""


@dataclass(frozen=True, slots=True)
class HybridPlanner:
    """The default planning controller: :func:`planner.plan` with fixed parameters.

    Parameters
    ----------
    params : planner.params.Params
    terminal : {"free", "centre-velocity"}
        ``"free"``: the paper's Problem 1 (free terminal state). ``"centre-velocity"``:
        plan to end at the predicted centre's velocity, ``terminal = (None, c'(t0 + T))``
        (terminal position free): a boid then matches, at the end of every plan, the mean
        velocity it predicts for its neighbours, a consensus step Problem 1 lacks. When
        that problem has no hard-feasible plan (status other than ``"optimal"``), the
        plan of Problem 1 is returned instead, so safety and the slack behave as in
        Problem 1.
    warm_start : bool
        Take ``hint=`` (the touch points of the boid's previous plan, mapped to this call's
        neighbours by the loop) and start the touch-set search from it
        (:func:`planner.hybrid.solve_problem`): replans are cheaper and keep passing each
        neighbour on the same side. ``False`` plans every call from scratch.
    local_search : bool
        Improve touch-set plans with safety points by the drop search
        (:mod:`planner.drop_search`, see :func:`planner.plan`). Off by default here, on in
        :func:`planner.plan` alone: in a flock it costs planner time without making the
        flight cheaper (the measurements are in ``docs/flock.md``, "Drop search").
    """

    params: Any
    terminal: str = "free"
    warm_start: bool = True
    local_search: bool = False

    def __post_init__(self) -> None:
        if self.terminal not in TERMINALS:
            raise ValueError(f"terminal must be one of {', '.join(map(repr, TERMINALS))}, "
                             f"got {self.terminal!r}")

    def plan(self, p0: np.ndarray, v0: np.ndarray, *, t0: float, centre: Trajectory,
             neighbours: Sequence[Trajectory], horizon: float,
             hint: Sequence[Point] | None = None) -> Plan:
        neighbours = tuple(neighbours)
        hint = hint if self.warm_start else None
        if self.terminal == "centre-velocity":
            problem = prepare(p0, v0, t0=t0, centre=centre, params=self.params,
                              neighbours=neighbours, horizon=horizon)
            vf = pc.evaluate(problem.centre, problem.tf, 1)
            out = solve_problem(replace(problem, terminal=(None, vf)), partial=False,
                                separate=False, hint=hint, local_search=self.local_search)
            if out.status == "optimal":
                return out
            return solve_problem(problem, hint=hint, local_search=self.local_search)
        return plan(p0, v0, t0=t0, centre=centre, params=self.params,
                    neighbours=neighbours, horizon=horizon, hint=hint,
                    local_search=self.local_search)
