"""Named tolerances and limits of the single-boid planner.

The general numerical tolerances (time, roots, continuity, feasibility) live in
:mod:`primitives.tolerances`; the ones here are specific to planning: how far the touch-set
iteration goes, when a dual solve counts as converged, when a plan counts as infeasible
because it would need an absurd amount of energy.
"""

from __future__ import annotations

from primitives.tolerances import FEASIBILITY_ATOL

__all__ = [
    "SIDE_SEARCH_NEIGHBOURS",
    "SIDE_GAP_RTOL",
    "TASK_ATOL",
    "SAFETY_ATOL",
    "LIMIT_RTOL",
    "TOUCH_MAX_POINTS",
    "TOUCH_MAX_ROUNDS",
    "TOUCH_TIME_ATOL",
    "TOUCH_MARGIN",
    "DUAL_GRAD_RTOL",
    "DUAL_MAX_ITER",
    "DUAL_MAX_EVALS",
    "DUAL_STALL",
    "DUAL_STEP_GROWTH",
    "ENERGY_CAP",
    "MIN_TOUCH_DELAY",
    "TANGENT_RTOL",
    "SLACK_RECOVERY_FRACTIONS",
    "SLACK_RELAX_STEPS",
    "EXCURSION_DIP",
    "DIP_SAMPLES",
    "REFINE_ITER",
    "REFINE_TIME_RTOL",
    "RELINEARISE_ROUNDS",
    "MAX_SAFETY_POINTS",
    "SHRINK_MAX",
    "CONTROL_KNOTS",
    "TANGENT_RESIDUAL_RTOL",
    "GRAM_RIDGE",
    "GRAM_CACHE",
    "COINCIDENT_ATOL",
    "MAX_SIDE_FLIPS",
    "DROP_PASSES",
    "DROP_RTOL",
    "SHORT_HORIZON_HALVINGS",
    "SEPARATION_MARGIN",
]

#: A plan satisfies the task constraint when ``max g <= TASK_ATOL`` (m^2).
TASK_ATOL: float = FEASIBILITY_ATOL

#: A plan is safe when ``min |p_j - p_i|^2 - 4R^2 >= -SAFETY_ATOL`` (m^2).
SAFETY_ATOL: float = FEASIBILITY_ATOL

#: Speed and control limits hold when ``|v| <= v_max (1 + LIMIT_RTOL)`` (likewise ``u``).
LIMIT_RTOL: float = 1e-9

#: Most constraint points one touch-set solve may hold (a sliding optimum needs infinitely
#: many; the iteration stops here and falls back to a shrunk radius).
TOUCH_MAX_POINTS: int = 10

#: Most exchange rounds (solve, check exactly, add or move points) of one touch-set plan.
TOUCH_MAX_ROUNDS: int = 20

#: Two constraint points of one kind closer than this (s) are merged.
TOUCH_TIME_ATOL: float = 1e-9

#: Plans are solved for a radius shrunk by this relative margin (task: ``D (1 - m)``,
#: safety: ``2R (1 + m)``) so that rounding cannot push an exact touch over the limit.
TOUCH_MARGIN: float = 1e-10

#: The dual solve stops when the projected gradient is below this, relative to the
#: constraint scale (``D^2``, ``4R^2``, ``v_max^2`` ...).
DUAL_GRAD_RTOL: float = 1e-12

#: Most projected-Newton iterations of one dual solve.
DUAL_MAX_ITER: int = 60

#: Most dual evaluations (iterations and backtracking steps) of one dual solve.
DUAL_MAX_EVALS: int = 80

#: A dual solve whose projected gradient has not halved over this many iterations has
#: stalled (points that cannot all be met, or a nearly singular problem) and stops.
DUAL_STALL: int = 4

#: The line search of a dual step starts where no multiplier grows by more than this
#: factor times the larger of its value and the mean positive multiplier (a nearly
#: singular Hessian otherwise asks for steps orders of magnitude too long).
DUAL_STEP_GROWTH: float = 4.0

#: A finite problem needing more energy than ``ENERGY_CAP`` times the problem's energy
#: scale ``(D + |v0 - c'(t0)| T)^2 / T^3`` (what it takes to move by the circle's radius plus
#: the relative drift within the horizon) is treated as infeasible: the points cannot be met
#: by a sensible control (e.g. a boid on the circle moving outward, limits that forbid it).
ENERGY_CAP: float = 1e6

#: Constraint points are never placed closer than this (s) to the plan's start: the state
#: at ``t0`` is given, so a violation there can only be softened, not removed.
MIN_TOUCH_DELAY: float = 1e-6

#: A constraint active at ``t0`` is worsening when its rate exceeds this, relative to
#: ``radius * (|relative velocity| + radius / horizon)``.
TANGENT_RTOL: float = 1e-9

#: Recovery times tried by the slack planner, as fractions of the horizon.
SLACK_RECOVERY_FRACTIONS: tuple[float, ...] = (0.15, 0.4, 1.0)

#: Bisection steps on the widening ``D'^2 - D^2`` of the task circle when no recovery time
#: is feasible (one touch-set plan each).
SLACK_RELAX_STEPS: int = 5

#: Relative depth (of ``D^2`` or ``4R^2``) by which a constraint must drop between a touch
#: point and a violation for the two to count as separate excursions (each needs a point).
EXCURSION_DIP: float = 1e-3

#: Evaluations used to look for such a dip (a heuristic choice of which point to move, not a
#: feasibility check).
DIP_SAMPLES: int = 9

#: Most secant iterations of one tangency refinement.
REFINE_ITER: int = 40

#: A tangency refinement stops when the touch time is bracketed to this fraction of the
#: horizon (the overshoot past the circle is second order in the time error).
REFINE_TIME_RTOL: float = 1e-6

#: Re-linearisations of the safety half-spaces once a plan is feasible.
RELINEARISE_ROUNDS: int = 3

#: Most safety points of one touch set (a pass that slides along a neighbour's disc needs
#: many; after these the radii are adjusted instead).
MAX_SAFETY_POINTS: int = 5

#: Largest remaining circle violation (relative to ``D^2`` or ``4R^2``) the radius shrink
#: tries to absorb.
SHRINK_MAX: float = 0.02

#: Free knots spread over the horizon when the control limit binds.
CONTROL_KNOTS: int = 6

#: A touch point's tangency residual below this times ``scale / horizon`` (``scale`` =
#: ``D^2``, ``4R^2`` or ``v_max^2``) means it already sits on its tangency.
TANGENT_RESIDUAL_RTOL: float = 1e-7

#: Relative ridge added to the diagonal of ``Gamma + C^T M C`` (touch points very close in
#: time make the Gram matrix nearly singular).
GRAM_RIDGE: float = 1e-13

#: Gram matrices of touch-point sets kept for reuse (a replan solves the same set several
#: times; how often is measured in ``docs/flock.md``).
GRAM_CACHE: int = 1024

#: Two boids closer than this (m) at ``t0`` are coincident: the input is rejected.
COINCIDENT_ATOL: float = 1e-12

#: When a touch set against several neighbours fails, each of the first this many binding
#: neighbours is also tried passed on its other side.
MAX_SIDE_FLIPS: int = 3

#: Improvements the drop search (:mod:`planner.drop_search`) makes at most on a touch-set
#: plan with safety points (each pass runs one exchange per safety point of the plan).
DROP_PASSES: int = 2

#: The drop search keeps a plan only when it is cheaper than the one it replaces by more
#: than this fraction of its energy (smaller savings, which re-touching a dropped point at
#: a slightly better tangency often gives, are not worth another pass; the measurement
#: behind the value is in ``docs/flock.md``).
DROP_RTOL: float = 1e-3

#: When no plan keeps safety over the whole horizon, the planner looks for one that keeps it
#: over the first half, then the first quarter, ..., at most this many halvings (a
#: ``"partial"`` plan, :mod:`planner.plans`); 3 stops at an eighth of the horizon.
SHORT_HORIZON_HALVINGS: int = 3

#: A separating plan (:mod:`planner.separation`) pushes a boid that is already closer than
#: ``2R`` to a neighbour until it is ``2R (1 + SEPARATION_MARGIN)`` away, so that the plan
#: after the push does not start at ``2R`` and closing in.
SEPARATION_MARGIN: float = 0.01

#: Neighbours whose pass sides :func:`planner.touchset.search_sides` tries on their other
#: side, one at a time, when a touch-set plan is not certified.
SIDE_SEARCH_NEIGHBOURS: int = 3

#: The side search stops when the plan is within this fraction of the energy scale
#: ``(D + |v0 - c'(t0)| T)^2 / T^3`` (plus the bound itself) above a lower bound.
SIDE_GAP_RTOL: float = 1e-3
