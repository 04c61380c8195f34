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
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

from primitives.trajectory import Trajectory

from .hybrid import plan

__all__ = ["PlanLike", "PlanningController", "ReactiveController", "HybridPlanner"]


@runtime_checkable
class PlanLike(Protocol):
    """What the loop reads from a plan (``planner.Plan`` has all of it)."""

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
    """

    params: Any

    def plan(self, p0, v0, *, t0, centre, neighbours, horizon):
        return plan(p0, v0, t0=t0, centre=centre, params=self.params,
                    neighbours=tuple(neighbours), horizon=horizon)
