"""The hybrid planner and the flock built on it.

Parameters, the single-boid hybrid planner that stitches the closed-form primitives at
their junctions, k-NN neighbourhoods, the decentralised flock simulation, metrics, plots
and the command line.
"""

from . import metrics, neighbourhoods
from .batched import plan_many
from .controllers import HybridPlanner, PlanningController, ReactiveController
from .flock import simulate
from .flock_config import FlockConfig, initial_flock
from .hybrid import plan
from .metrics import compute_metrics
from .params import Params
from .plans import STATUSES, ConstraintSummary, Plan
from .result import Event, FlockResult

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
    "neighbourhoods",
    "plan",
    "plan_many",
    "simulate",
]
