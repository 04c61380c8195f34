"""The hybrid planner and the flock built on it, laid out by product.

* the single-boid planner, at the package level: :mod:`~planner.params`,
  :mod:`~planner.problem` (one replan's data), :mod:`~planner.plans` (the result, its
  constraint summary and the statuses), :mod:`~planner.feasibility` (the exact check),
  :mod:`~planner.candidates`, the touch-set method (:mod:`~planner.dual`, the Gram responses
  and the dual solve; :mod:`~planner.touchset`, the exchange; :mod:`~planner.drop_search`),
  the fallbacks (:mod:`~planner.recovery`, :mod:`~planner.separation`), :mod:`~planner.hybrid`
  (:func:`plan`) and :mod:`~planner.many` (:func:`plan_many`), with one tolerance table,
  :mod:`~planner.tolerances`;
* :mod:`planner.flock` -- the decentralised flock (config, loop, controllers,
  neighbourhoods, plan store, result);
* :mod:`planner.metrics`, :mod:`planner.plotting`, :mod:`planner.cli` and the reactive
  :mod:`planner.baselines`.

Every public name has one import path: its module, and this package for the names below.
"""

from . import metrics
from .flock.config import FlockConfig, initial_flock
from .flock.controllers import HybridPlanner, PlanningController, ReactiveController
from .flock.loop import simulate
from .flock.result import Event, FlockResult
from .hybrid import plan
from .many import plan_many
from .metrics import compute_metrics
from .params import Params
from .plans import STATUSES, ConstraintSummary, Plan

__all__ = [
    "STATUSES",
    "ConstraintSummary",
    "Event",
    "FlockConfig",
    "FlockResult",
    "HybridPlanner",
    "Params",
    "Plan",
    "PlanningController",
    "ReactiveController",
    "compute_metrics",
    "initial_flock",
    "metrics",
    "plan",
    "plan_many",
    "simulate",
]
