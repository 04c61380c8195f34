"""Plans of one colour batch made in worker processes.

A batch of simultaneous first plans is independent of itself, so its plans may be made in
parallel: :class:`Workers` holds a process pool with the controller, and the loop takes
each plan (a :class:`Planned`, what the loop reads of a plan) in order as it is made.
"""

from __future__ import annotations

import dataclasses
import logging
import multiprocessing
from collections.abc import Iterator
from typing import TYPE_CHECKING

from primitives.trajectory import Trajectory

if TYPE_CHECKING:
    from planner.flock.controllers import PlanningController

_log = logging.getLogger(__name__)

__all__ = ["Planned", "Workers", "init_worker", "plan_call", "same_points"]


@dataclasses.dataclass(frozen=True, slots=True)
class Planned:
    """What the loop reads of a plan (:class:`~planner.flock.controllers.PlanLike`), as a
    worker sends it back."""

    trajectory: Trajectory | None
    status: str
    slack_cost: float
    message: str
    safe_until: float | None
    touch_points: tuple

_WORKER_CONTROLLER = None

def init_worker(controller: PlanningController) -> None:
    global _WORKER_CONTROLLER
    _WORKER_CONTROLLER = controller

def plan_call(call: tuple) -> Planned:
    """One controller call in a worker: ``call = (p0, v0, t0, centre, neighbours, horizon,
    hint_kw)``."""
    p0, v0, t0, centre, others, horizon, kw = call
    r = _WORKER_CONTROLLER.plan(p0, v0, t0=t0, centre=centre, neighbours=others,
                                horizon=horizon, **kw)
    return Planned(getattr(r, "trajectory", None), str(getattr(r, "status", "optimal")),
                    float(getattr(r, "slack_cost", 0.0) or 0.0),
                    str(getattr(r, "message", "")), getattr(r, "safe_until", None),
                    tuple(getattr(r, "touch_points", ())))

def same_points(a: list, b: list) -> bool:
    """Whether two lists of predictions hold the very same objects."""
    return len(a) == len(b) and all(x is y for x, y in zip(a, b, strict=True))

class Workers:
    """A pool of ``n`` processes, each with its own copy of the controller (forked where the
    platform can, so nothing but the calls and plans is pickled)."""

    def __init__(self, controller, n: int):
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("fork" if "fork" in methods else None)
        self.n = n
        self.pool = ctx.Pool(n, initializer=init_worker, initargs=(controller,))

    def imap(self, calls: list) -> Iterator[Planned]:
        """The plans of ``calls``, in order, each as soon as it is made (the caller works
        on the first plans while the workers make the later ones)."""
        return self.pool.imap(plan_call, calls)

    def close(self) -> None:
        self.pool.close()
        self.pool.join()
