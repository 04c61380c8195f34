"""cdflock: constraint-driven cluster flocking, the main API in one namespace.

``import cdflock`` gives the single-boid planner and the flock simulation without knowing
the packages they live in::

    import cdflock

    result = cdflock.simulate(cdflock.FlockConfig(n=12, duration=2.0))
    print(result.metrics["collisions"])

The library itself is three packages, importable on their own: :mod:`primitives` (the
closed-form motion primitives and the piecewise-polynomial core), :mod:`planner` (the
hybrid planner, the flock loop, metrics, plots, baselines and the command line) and
:mod:`verification` (the paper's claims as property tests). ``cdflock`` imports them; they
never import ``cdflock``.
"""

from importlib.metadata import PackageNotFoundError, version

import planner
import primitives
import verification
from planner import (
    STATUSES,
    Event,
    FlockConfig,
    FlockResult,
    HybridPlanner,
    Params,
    Plan,
    ReactiveController,
    plan,
    plan_many,
    simulate,
)

try:
    __version__: str = version("cdflock")
except PackageNotFoundError:  # run from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = [
    "__version__",
    "STATUSES",
    "Event",
    "FlockConfig",
    "FlockResult",
    "HybridPlanner",
    "Params",
    "Plan",
    "ReactiveController",
    "plan",
    "plan_many",
    "planner",
    "primitives",
    "simulate",
    "verification",
]
