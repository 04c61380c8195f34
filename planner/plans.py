"""The result of one replan: :class:`Plan`, its status and its exact constraint summary.

Statuses
--------
A plan's ``status`` is one of the keys of :data:`STATUSES`, which says what each means
(the table below is that mapping). ``message`` adds the detail of the one plan: which
candidate won, why a fallback was needed.

{statuses}

Structure
---------
A plan's structure is held in fields, not in a string to parse: ``structure`` names the
winning candidate of the planned stretch (``"coast"``, ``"terminal-touch"``,
``"touch-set[task]"``, ``"cubic>task-tracking"`` ...), ``safe_from`` and ``safe_until``
delimit the stretch over which safety and the limits hold, and ``stretch_status`` is the
status of the planned stretch of a partial or separating plan. A partial plan coasts from
``safe_until`` on; a separating plan pushes from ``t0`` to ``safe_from``.
:attr:`Plan.description` spells the whole in one line (``"partial@0.5s:touch-set[task]"``,
``"separating@0.25s:coast"``) for humans.
"""

from __future__ import annotations

import textwrap
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from planner.tolerances import LIMIT_RTOL, SAFETY_ATOL, TASK_ATOL
from primitives.trajectory import Trajectory

__all__ = ["STATUSES", "ConstraintSummary", "Plan"]

#: Every status a :class:`Plan` can have, and what it means (the ``message`` of a plan adds
#: the detail of that plan).
STATUSES: Mapping[str, str] = MappingProxyType({
    "optimal": (
        "Every hard constraint holds along the whole plan (task g <= 0, safety, speed and "
        "control limits, checked exactly) and the plan is the cheapest feasible candidate "
        "the planner built. The flag certified tells whether it is also provably the global "
        "optimum of Problem 1 (it is the optimum of a relaxation -- coasting, a terminal "
        "touch, a set of touch points -- and feasible, which for the convex task-only "
        "problem settles it)."),
    "slack": (
        "The hard problem has no feasible plan among the candidates (typically g(t0) > 0 "
        "right after a neighbourhood switch, or a boid on the circle moving outward); the "
        "task constraint is softened with the slack cost (alpha / 2) * integral of "
        "max(g, 0) and g is driven back to <= 0. Safety and the limits still hold."),
    "partial": (
        "No candidate keeps safety and the limits over the whole horizon, but one does over "
        "a first stretch [t0, safe_until] (the planner halves the horizon, at most "
        "SHORT_HORIZON_HALVINGS times, and plans it as above with the task softened); the "
        "trajectory coasts from safe_until to the end of the horizon. Safety and the limits "
        "hold up to safe_until only: the boid must plan again before then. This is the "
        "status of a boid boxed in by predictions it cannot escape for the whole horizon (a "
        "crowd whose predicted plans sweep through every place it can reach)."),
    "separating": (
        "Safety is already lost at t0 (a neighbour closer than 2R, or at 2R and closing "
        "in), so no plan is safe. The trajectory pushes the boid away from those neighbours "
        "with a constant control until it is at least 2R from each (planner.separation), "
        "then follows an optimal, slack or partial plan of the rest of the horizon. Safety "
        "and the limits hold from safe_from (the end of the push) to safe_until; the limits "
        "hold during the push too."),
    "infeasible": (
        "No candidate keeps safety and the limits even over the shortest stretch (e.g. a "
        "collision no admissible control avoids, or a boid in contact that no push of the "
        "ladder separates within the limits). The trajectory is the candidate with the "
        "smallest violation (a coast when safety is lost at t0), so a simulation can go on; "
        "message says why."),
})


def _statuses_table() -> str:
    rows = []
    for status, meaning in STATUSES.items():
        rows.append(f"``{status!r}``")
        rows.extend("    " + line for line in textwrap.wrap(meaning, 84))
    return "\n".join(rows)


if __doc__:  # None under python -OO
    __doc__ = __doc__.format(statuses=_statuses_table())


@dataclass(frozen=True, slots=True)
class ConstraintSummary:
    """Exact extreme constraint values along a plan (or a candidate), and when they occur.

    The one record of constraint values: the planner's exact checks
    (:func:`planner.feasibility.check`) return it for every candidate, and
    :attr:`Plan.max_constraint` is the one of the plan.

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
    v_max, u_max : float or None
        The limits the values are judged against (:attr:`speed_ok`, :attr:`control_ok`);
        ``None``: unlimited.
    exact : bool
        Every value is the exact extremum over the whole horizon. A check run in bound mode
        (``exact=False``) may report, on the safe side of a limit, only a bound (its time is
        then ``NaN``), and over a limit any value over it (for safety,
        ``safety_neighbour`` is still the one that comes closest).

    Unpacking gives the two headline numbers: ``g_max, margin = plan.max_constraint``.
    All times are absolute.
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
    v_max: float | None = None
    u_max: float | None = None
    exact: bool = True

    def __iter__(self):
        yield self.task
        yield self.safety

    @property
    def task_ok(self) -> bool:
        """``task <= TASK_ATOL``."""
        return self.task <= TASK_ATOL

    @property
    def safety_ok(self) -> bool:
        """``safety >= -SAFETY_ATOL``."""
        return self.safety >= -SAFETY_ATOL

    @property
    def speed_ok(self) -> bool:
        """``speed <= v_max (1 + LIMIT_RTOL)`` (always, without a limit)."""
        vm = self.v_max
        return vm is None or self.speed <= vm * (1.0 + LIMIT_RTOL)

    @property
    def control_ok(self) -> bool:
        """``control <= u_max (1 + LIMIT_RTOL)`` (always, without a limit)."""
        um = self.u_max
        return um is None or self.control <= um * (1.0 + LIMIT_RTOL)

    @property
    def feasible(self) -> bool:
        """Every constraint holds."""
        return self.task_ok and self.safety_ok and self.speed_ok and self.control_ok

    @property
    def hard_but_task(self) -> bool:
        """Every constraint except the task one holds (what a slack plan must satisfy)."""
        return self.safety_ok and self.speed_ok and self.control_ok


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
        One of :data:`STATUSES` (a ``ValueError`` otherwise).
    message : str
        Human-readable detail: which candidate won, why a fallback was needed.
    summary : ConstraintSummary, or a function returning it
        What :attr:`max_constraint` returns (the function is called on first access).
    certified : bool
        The plan is provably the global optimum (see the module notes).
    structure : str
        Name of the candidate structure that won the planned stretch, e.g. ``"coast"``,
        ``"terminal-touch"``, ``"touch-set[task]"``, ``"cubic>task-tracking"``. For a
        partial plan it is the structure of its first stretch (the coast after
        ``safe_until`` is not part of it), for a separating one that of the rest after
        the push (:attr:`description` spells out the whole).
    safe_until : float or None
        End of the stretch over which safety and the limits hold: ``tf`` for an optimal or
        a slack plan, the end of the planned stretch for a partial one (and for the rest of
        a separating one), ``None`` for an infeasible one.
    safe_from : float or None
        Start of that stretch: ``t0``, except for a separating plan (the end of its push);
        ``None`` for an infeasible plan.
    touch_points : tuple of planner.points.Point
        The active touch points of a touch-set plan (times absolute, safety points naming
        the neighbour by its index in the call's ``neighbours``); empty for the other
        structures. Passed back as ``hint`` to the next plan of the same boid, they
        warm-start its touch-set search (:func:`planner.plan`).
    stretch_status : str or None
        Status of the planned stretch of a ``"partial"`` or ``"separating"`` plan
        (``"optimal"`` or ``"slack"``: the first stretch of a partial plan, the plan of the
        rest after a separating push, or of that rest's first stretch when it is partial
        itself, i.e. when ``safe_until < tf``); ``None`` for the other statuses.
    max_constraint : ConstraintSummary
        Exact extreme constraint values along the plan (computed on first access when the
        planner did not need all of them to decide; the value is the same).
    """

    trajectory: Trajectory
    energy: float
    slack_cost: float
    status: str
    message: str
    summary: ConstraintSummary | Callable[[], ConstraintSummary] | None = field(
        repr=False, default=None)
    certified: bool = False
    structure: str = ""
    safe_until: float | None = None
    safe_from: float | None = None
    touch_points: tuple = field(default=(), repr=False)
    stretch_status: str | None = None
    _cache: list = field(default_factory=list, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {', '.join(map(repr, STATUSES))}, got "
                             f"{self.status!r}")

    @property
    def max_constraint(self) -> ConstraintSummary:
        if not self._cache:
            s = self.summary
            self._cache.append(s() if callable(s) else s)
        return self._cache[0]

    @property
    def description(self) -> str:
        """The structure in one line: ``"partial@{h}s:"`` for a plan that coasts after a
        first stretch of ``h`` seconds and ``"separating@{tau}s:"`` for one that starts with
        a push of ``tau`` seconds, before :attr:`structure` (``"touch-set[task]"``,
        ``"partial@0.5s:coast"``, ``"separating@0.25s:partial@0.375s:coast"``)."""
        parts = []
        start = self.t0
        if self.status == "separating" and self.safe_from is not None:
            parts.append(f"separating@{self.safe_from - self.t0:.3g}s")
            start = self.safe_from
        if (self.status in ("partial", "separating") and self.safe_until is not None
                and self.safe_until < self.tf):
            parts.append(f"partial@{self.safe_until - start:.3g}s")
        return ":".join([*parts, self.structure])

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
