"""The result of one replan: :class:`Plan`, its status and its exact constraint summary.

Statuses
--------
``"optimal"``
    Every hard constraint holds along the whole plan (task ``g <= 0``, safety, speed and
    control limits, checked exactly) and the plan is the cheapest feasible candidate the
    planner built. ``certified`` tells whether it is also provably the global optimum of
    Problem 1 (it is the optimum of a relaxation -- coasting, a terminal touch, a set of
    touch points -- and feasible, which for the convex task-only problem settles it).
``"slack"``
    The hard problem has no feasible plan among the candidates (typically ``g(t0) > 0``
    right after a neighbourhood switch, or a boid on the circle moving outward); the task
    constraint is softened with the slack cost ``(alpha / 2) * integral of max(g, 0)`` and
    ``g`` is driven back to ``<= 0``. Safety and the limits still hold.
``"partial"``
    No candidate keeps safety and the limits over the whole horizon, but one does over a
    first stretch ``[t0, safe_until]`` (the planner halves the horizon, at most
    :data:`planner.plan_tolerances.SHORT_HORIZON_HALVINGS` times, and plans it as above with
    the task softened); the trajectory coasts from ``safe_until`` to the end of the horizon.
    Safety and the limits hold up to ``safe_until`` only: the boid must plan again before
    then. This is the status of a boid boxed in by predictions it cannot escape for the
    whole horizon (a crowd whose predicted plans sweep through every place it can reach).
``"separating"``
    Safety is already lost at ``t0`` (a neighbour closer than ``2R``, or at ``2R`` and
    closing in), so no plan is safe. The trajectory pushes the boid away from those
    neighbours with a constant control until it is at least ``2R`` from each
    (:mod:`planner.separation`), then follows an optimal, slack or partial plan of the
    rest of the horizon. Safety and the limits hold from ``safe_from`` (the end of the
    push) to ``safe_until``; the limits hold during the push too.
``"infeasible"``
    No candidate keeps safety and the limits even over the shortest stretch (e.g. a
    collision no admissible control avoids, or a boid in contact that no push of the
    ladder separates within the limits). The trajectory is the candidate with the
    smallest violation (a coast when safety is lost at ``t0``), so a simulation can go
    on; ``message`` says why.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from primitives.trajectory import Trajectory

__all__ = ["STATUSES", "ConstraintSummary", "Plan"]

#: Every status a :class:`Plan` can have.
STATUSES: tuple[str, ...] = ("optimal", "slack", "partial", "separating", "infeasible")


@dataclass(frozen=True, slots=True)
class ConstraintSummary:
    """Exact extreme constraint values along a plan, and when they occur.

    Attributes
    ----------
    task : float
        Largest ``g = |p - c|^2 - D^2`` over the horizon (m^2); ``<= 0`` when satisfied.
    task_time : float
    safety : float
        Smallest ``|p_j - p|^2 - 4R^2`` over the neighbours and the horizon (m^2);
        ``>= 0`` when safe, ``+inf`` without neighbours.
    safety_time : float
        ``NaN`` without neighbours.
    safety_neighbour : int
        Index (into ``neighbours``) of the closest neighbour, ``-1`` without neighbours.
    speed, speed_time : float
        Largest ``|v|`` and when.
    control, control_time : float
        Largest ``|u|`` and when.

    Unpacking gives the two headline numbers: ``g_max, margin = plan.max_constraint``.
    """

    task: float
    task_time: float
    safety: float
    safety_time: float
    safety_neighbour: int
    speed: float
    speed_time: float
    control: float
    control_time: float

    def __iter__(self):
        yield self.task
        yield self.safety


@dataclass(frozen=True, slots=True)
class Plan:
    """One boid's plan over ``[t0, t0 + horizon]``.

    Attributes
    ----------
    trajectory : Trajectory
        The planned motion (continuous position and velocity).
    energy : float
        ``1/2 * integral of |u|^2`` (exact).
    slack_cost : float
        ``(alpha / 2) * integral of max(g, 0)`` (exact for polynomial plans); 0 unless the
        status is ``"slack"`` (or ``"infeasible"`` with a task violation).
    status : str
        One of :data:`STATUSES`.
    message : str
        Human-readable detail: which candidate won, why a fallback was needed.
    certified : bool
        The plan is provably the global optimum (see the module notes).
    structure : str
        Name of the candidate structure that won, e.g. ``"coast"``, ``"terminal-touch"``,
        ``"touch-set[task]"``, ``"cubic>task-tracking"``; ``"partial@0.5s:..."`` for a
        partial plan (safe over its first 0.5 s, then the structure of that stretch);
        ``"separating@0.25s:..."`` for a separating one (a push of 0.25 s, then the
        structure of the rest).
    safe_until : float or None
        End of the stretch over which safety and the limits hold: ``tf`` for an optimal or
        a slack plan, the end of the planned stretch for a partial one (and for the rest of
        a separating one), ``None`` for an infeasible one.
    safe_from : float or None
        Start of that stretch: ``t0``, except for a separating plan (the end of its push);
        ``None`` for an infeasible plan.
    touch_points : tuple of planner.touchset.Point
        The active touch points of a touch-set plan (times absolute, safety points naming
        the neighbour by its index in the call's ``neighbours``); empty for the other
        structures. Passed back as ``hint`` to the next plan of the same boid, they
        warm-start its touch-set search (:func:`planner.plan`).
    max_constraint : ConstraintSummary
        Exact extreme constraint values along the plan (computed on first access when the
        planner did not need all of them to decide; the value is the same).
    """

    trajectory: Trajectory
    energy: float
    slack_cost: float
    status: str
    message: str
    summary: object = field(repr=False, default=None)
    certified: bool = False
    structure: str = ""
    safe_until: float | None = None
    safe_from: float | None = None
    touch_points: tuple = field(default=(), repr=False)
    _cache: list = field(default_factory=list, repr=False, compare=False)

    @property
    def max_constraint(self) -> ConstraintSummary:
        if not self._cache:
            s = self.summary
            if callable(s):
                s = s()
            if not isinstance(s, ConstraintSummary):
                s = ConstraintSummary(s.task, s.task_time, s.safety, s.safety_time,
                                      s.neighbour, s.speed, s.speed_time, s.control,
                                      s.control_time)
            self._cache.append(s)
        return self._cache[0]

    @property
    def kinds(self) -> tuple[str, ...]:
        """Arc kinds in order (e.g. ``("cubic", "task-tracking")``)."""
        return self.trajectory.kinds

    @property
    def junctions(self) -> np.ndarray:
        """Times where one arc hands over to the next, shape (len(kinds) - 1,)."""
        return self.trajectory.junctions

    @property
    def cost(self) -> float:
        """``energy + slack_cost``: the objective of Problem 1."""
        return self.energy + self.slack_cost

    @property
    def t0(self) -> float:
        return self.trajectory.t0

    @property
    def tf(self) -> float:
        return self.trajectory.t1

    @property
    def ok(self) -> bool:
        """Safety and the limits hold over the whole horizon (status ``"optimal"`` or
        ``"slack"``)."""
        return self.status in ("optimal", "slack")
