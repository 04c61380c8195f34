"""The single-boid hybrid planner for Problem 1: :func:`plan`.

One call plans boid i over ``[t0, t0 + horizon]`` from its state ``(p0, v0)`` against the
predicted neighbourhood centre ``c_i(t)`` and the predicted neighbours (all polynomial
:class:`~primitives.trajectory.Trajectory` objects, coasted past their end when shorter than
the horizon). It builds candidate arc structures from the primitives, checks each exactly
over the whole horizon against every constraint (polynomial roots, never sampling) and
returns the cheapest feasible one as a :class:`~planner.plans.Plan`:

1. coasting (free terminal state), the two-point cubic (fixed terminal state) or the
   constant control to a fixed terminal velocity (free terminal position);
2. the terminal touch (the horizon ends before a junction);
3. the touch-set plan (:mod:`planner.touchset`): interior touch points of the task circle,
   chained, tangency ``g = g' = 0`` at each, control continuous; the speed limit as touch
   points of the velocity, the control limit at the points where ``|u|`` peaks; a
   neighbour's safety constraint as a half-space touch; a fixed terminal state;
4. cubic -> task-tracking and cubic -> safety-tracking (junction times from the roots of
   ``|q(T)|^2 - r^2``), with a final two-point cubic for a fixed terminal state.

The cheapest feasible candidate wins. Coasting, the terminal touch and a touch-set plan
without safety points are optima of relaxations, so when one of them is feasible the plan is
certified globally optimal. If no candidate is feasible, the task constraint is softened
(:mod:`planner.recovery`, status ``"slack"``); safety is never relaxed. When no plan keeps
safety over the whole horizon, the same search runs on the first half of the horizon, the
first quarter, ... (status ``"partial"``: safe up to ``Plan.safe_until``, coasting after
it), and the status is ``"infeasible"`` only when even the shortest stretch fails.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike

from planner import candidates as cd
from planner import recovery, separation
from planner.drop_search import drop_search, seed_normals
from planner.feasibility import check, summary_of
from planner.params import Params
from planner.plans import ConstraintSummary, Plan
from planner.points import SEED_KINDS, Point
from planner.problem import Problem
from planner.tolerances import (
    COINCIDENT_ATOL,
    MAX_SIDE_FLIPS,
    MIN_TOUCH_DELAY,
    SAFETY_ATOL,
    SHORT_HORIZON_HALVINGS,
    TANGENT_RTOL,
    TASK_ATOL,
)
from planner.touchset import plan_touch_set, terminal_points
from primitives import pieces as pc
from primitives.arcs import Coast, Cubic, PolynomialArc
from primitives.trajectory import Trajectory
from primitives.validation import describe, finite_array, finite_scalar, positive_scalar

__all__ = ["HINT_KINDS", "hint_points", "plan", "prepare", "solve_problem"]

#: Arc types whose ``coeffs`` are the whole motion (one polynomial piece).
_SINGLE_PIECE = (PolynomialArc, Cubic, Coast)



def _name(j: int) -> str:
    """Name of part ``j`` of a problem in error messages: the centre, then the neighbours."""
    return "centre" if j == 0 else f"neighbours[{j - 1}]"


class _Names:
    """``names[j]`` of :func:`primitives.pieces.stack_on_grid`, built only for a message."""

    __slots__ = ()

    def __getitem__(self, j: int) -> str:
        return _name(j)


def _part(j: int, traj, d: int) -> tuple[np.ndarray, np.ndarray]:
    """Check part ``j`` (:func:`_name`) of a problem, a polynomial Trajectory of dimension
    ``d``, and return its pieces ``(breaks, coeffs)``: ``traj.polynomial_pieces()``, read
    straight from the arcs when they are single polynomial pieces (cubics, coasts: the
    common case of a prediction)."""
    if not isinstance(traj, Trajectory):
        raise TypeError(f"{_name(j)} must be a primitives.Trajectory, got "
                        f"{type(traj).__name__}")
    arcs = traj.arcs
    if len(arcs) == 1 and type(arcs[0]) in _SINGLE_PIECE:  # one polynomial piece
        c = arcs[0].coeffs
        if c.shape[1] != d:
            raise ValueError(f"{_name(j)} must have dimension {d}, got {traj.dim}")
        return traj.breaks, c[None]
    if traj.dim != d:
        raise ValueError(f"{_name(j)} must have dimension {d}, got {traj.dim}")
    if not traj.is_polynomial:
        raise ValueError(f"{_name(j)} must be polynomial in time, got arc kinds {traj.kinds}")
    if all(type(a) in _SINGLE_PIECE for a in arcs):
        m1 = max(a.coeffs.shape[0] for a in arcs)
        coeffs = np.zeros((len(arcs), m1, arcs[0].coeffs.shape[1]))
        for k, a in enumerate(arcs):
            coeffs[k, : a.coeffs.shape[0]] = a.coeffs
        return traj.breaks, coeffs
    breaks, coeffs = traj.polynomial_pieces()
    return np.asarray(breaks, dtype=float), np.asarray(coeffs, dtype=float)


def _start_gaps(problem: Problem) -> list[float]:
    """``|x(t0) - p0|^2`` of every reference (the centre, then each neighbour) as Python
    floats, kept in ``problem.memo``."""
    out = problem.memo.get("gaps")
    if out is None:
        out = []
        for row in (problem.refs[:, 0, 0] - problem.p0).tolist():
            s = 0.0
            for dd in row:
                s += dd * dd
            out.append(s)
        problem.memo["gaps"] = out
    return out


def _start_rate(problem: Problem, j: int) -> tuple[float, float]:
    """``2 (x - p0).(x' - v0)`` and ``|x' - v0|`` at ``t0`` of reference ``j``."""
    (x, w) = problem.refs[j, 0, :2].tolist()
    r = u = 0.0
    for xa, wa, pa, va in zip(x, w, problem.p0.tolist(), problem.v0.tolist(), strict=True):
        dd, dw = xa - pa, wa - va
        r += dd * dw
        u += dw * dw
    return 2.0 * r, math.sqrt(u)


def prepare(p0: ArrayLike, v0: ArrayLike, *, t0: float, centre: Trajectory, params: Params,
            neighbours: Sequence[Trajectory] | None = (), horizon: float | None = None,
            terminal: tuple[ArrayLike | None, ArrayLike] | None = None) -> Problem:
    """Validate the arguments of :func:`plan` and build the :class:`Problem`.

    Raises
    ------
    TypeError, ValueError
        Naming the argument and its value; ``ValueError`` also for a neighbour coincident
        with the boid at ``t0``.
    """
    if not isinstance(params, Params):
        raise TypeError(f"params must be a planner.Params, got {type(params).__name__}")
    p0 = finite_array("p0", p0, ndim=1, wanted="(d,) with d >= 1")
    d = p0.shape[0]
    if d < 1:
        raise ValueError(f"p0 must have shape (d,) with d >= 1, got shape {p0.shape}")
    v0 = finite_array("v0", v0, shape=(d,))
    t0 = finite_scalar("t0", t0)
    T = params.horizon if horizon is None else positive_scalar("horizon", horizon)
    tf = t0 + T
    if not tf > t0:
        raise ValueError(f"horizon must be resolvable at t0={t0!r}, got horizon={T!r}")
    return _problem(p0, v0, t0, tf, centre, neighbours, params, terminal)


def _problem(p0: np.ndarray, v0: np.ndarray, t0: float, tf: float, centre, neighbours,
             params: Params, terminal) -> Problem:
    """:func:`prepare` after its checks of ``params``, ``p0``, ``v0``, ``t0`` and the
    horizon (the rest: the predictions, the terminal state, coincident neighbours)."""
    d = p0.shape[0]
    parts = [_part(0, centre, d)]
    if neighbours is None:
        neighbours = ()
    elif isinstance(neighbours, Trajectory):
        neighbours = (neighbours,)
    elif not isinstance(neighbours, Sequence | tuple):
        try:
            neighbours = tuple(neighbours)
        except TypeError as exc:
            raise TypeError(f"neighbours must be a sequence of Trajectory (or None), got "
                            f"{type(neighbours).__name__}") from exc
    for j, traj in enumerate(neighbours, 1):
        parts.append(_part(j, traj, d))
    term = None
    if terminal is not None:
        if not isinstance(terminal, Sequence | tuple | np.ndarray) or len(terminal) != 2:
            raise ValueError(f"terminal must be a pair (p_f, v_f), got {terminal!r}")
        term = (None if terminal[0] is None else
                finite_array("terminal[0]", terminal[0], shape=(d,)),
                finite_array("terminal[1]", terminal[1], shape=(d,)))
    problem = Problem.build(t0, tf, p0, v0, parts, params, term, _Names())
    if len(parts) > 1:
        gaps = _start_gaps(problem)[1:]
        g = min(gaps)
        if g <= (COINCIDENT_ATOL * (1.0 + params.R)) ** 2:
            j = gaps.index(g)
            raise ValueError(f"neighbours[{j}] coincides with the boid at t0={t0!r} "
                             f"(distance {math.sqrt(g)!r})")
    return problem


def plan(p0: ArrayLike, v0: ArrayLike, *, t0: float, centre: Trajectory, params: Params,
         neighbours: Sequence[Trajectory] | None = (), horizon: float | None = None,
         terminal: tuple[ArrayLike | None, ArrayLike] | None = None,
         hint: Iterable[Point] | None = None, local_search: bool = True) -> Plan:
    """Plan one boid over ``[t0, t0 + horizon]`` (Problem 1).

    Parameters
    ----------
    p0, v0 : array, shape (d,)
        State at ``t0``.
    t0 : float
        Start of the plan.
    centre : Trajectory
        Predicted neighbourhood centre ``c_i(t)``, polynomial, starting at or before ``t0``;
        coasted past its end when it is shorter than the horizon.
    params : Params
    neighbours : sequence of Trajectory, or None
        Predicted neighbours for the safety constraint ``|p_j - p_i| >= 2R`` (same rules);
        ``None`` or empty: no neighbours.
    horizon : float, optional
        ``tf - t0`` (default ``params.horizon``).
    terminal : (p_f, v_f), optional
        Fixed terminal state at ``tf``; ``None`` is the paper's free terminal state;
        ``(None, v_f)`` fixes the terminal velocity alone (the terminal position free).
    hint : sequence of planner.points.Point, optional
        Touch points to start the touch-set search from, typically the ``touch_points`` of
        the boid's previous plan with the safety points' neighbour indices mapped to this
        call's ``neighbours`` (a model-predictive warm start, see :func:`solve_problem`).
        Points outside ``(t0, tf]`` are dropped.
    local_search : bool
        Improve the cheapest touch-set plan with safety points by the drop search
        (:mod:`planner.drop_search`): cheaper plans, never less safe, at the cost of one
        exchange iteration per safety point and pass. ``False`` keeps the first local
        optimum of the exchange iteration.

    Returns
    -------
    Plan
        ``trajectory`` over ``[t0, tf]``, exact energy, slack cost, status, message, arc
        kinds and junctions, the exact constraint extremes ``max_constraint`` and the
        active ``touch_points``.

    Examples
    --------
    >>> from planner import Params, plan
    >>> from primitives import Trajectory
    >>> params = Params(R=0.25, D=1.0, k=6, alpha=10.0, horizon=3.0)
    >>> centre = Trajectory.coast(0.0, 3.0, p0=[0.0, 0.0], v0=[1.0, 0.0])
    >>> result = plan([0.5, 0.0], [0.0, 0.5], t0=0.0, centre=centre, params=params)
    >>> result.status, result.kinds
    ('optimal', ('cubic',))
    >>> round(result.energy, 4), result.max_constraint.task <= 1e-7
    (0.2038, True)
    >>> neighbour = Trajectory.coast(0.0, 3.0, p0=[3.0, 0.3], v0=[-0.5, 0.0])
    >>> safe = plan([0.5, 0.0], [0.0, 0.5], t0=0.0, centre=centre, params=params,
    ...             neighbours=[neighbour])
    >>> safe.status, round(safe.energy, 4), safe.max_constraint.safety >= -1e-7
    ('optimal', 0.2546, True)
    """
    problem = prepare(p0, v0, t0=t0, centre=centre, params=params, neighbours=neighbours,
                      horizon=horizon, terminal=terminal)
    return solve_problem(problem, hint=hint, local_search=local_search)


#: Point kinds a hint may carry (the constraint touches; the terminal condition and the
#: control knots are rebuilt by every plan).
HINT_KINDS: tuple[str, ...] = SEED_KINDS


def hint_points(problem: Problem, hint: Iterable[Point] | None) -> tuple[Point, ...]:
    """The points of ``hint`` that can start this problem's touch-set search.

    Raises on what cannot be a hint (not a :class:`~planner.points.Point`, an unknown
    kind, a time that is not finite, a safety point naming no neighbour of the problem or
    with a normal that is not a finite non-zero vector); drops, silently, the points
    outside ``(t0 + MIN_TOUCH_DELAY, tf]`` (a previous plan's past). Safety normals are
    normalised.
    """
    if hint is None:
        return ()
    out = []
    lo = problem.t0 + MIN_TOUCH_DELAY
    J = len(problem.neighbours)
    d = problem.p0.shape[0]
    for k, p in enumerate(hint):
        if not isinstance(p, Point):
            raise TypeError(f"hint[{k}] must be a planner.points.Point, got "
                            f"{type(p).__name__}")
        if p.kind not in HINT_KINDS:
            raise ValueError(f"hint[{k}].kind must be one of {', '.join(map(repr, HINT_KINDS))}"
                             f", got {p.kind!r}")
        t = finite_scalar(f"hint[{k}].time", p.time)
        if not lo < t <= problem.tf:
            continue
        if p.kind == "safety":
            if not (isinstance(p.neighbour, (int, np.integer)) and 0 <= p.neighbour < J):
                raise ValueError(f"hint[{k}].neighbour must index one of the {J} neighbours, "
                                 f"got {describe(p.neighbour)}")
            n = finite_array(f"hint[{k}].normal", p.normal, shape=(d,))
            size = float(np.linalg.norm(n))
            if not size > 0.0:
                raise ValueError(f"hint[{k}].normal must be a non-zero vector, got {n!r}")
            p = replace(p, time=t, neighbour=int(p.neighbour), normal=n / size)
        else:
            p = replace(p, time=t, neighbour=-1, normal=None)
        out.append(p)
    return tuple(sorted(out, key=lambda p: p.time))


def _finish(problem: Problem, cand: cd.Candidate, chk: ConstraintSummary | None, status: str,
            message: str, certified: bool, slack_cost: float = 0.0,
            safe_until: float | None = None, safe_from: float | None = None,
            stretch_status: str | None = None) -> Plan:
    if status != "infeasible":
        safe_until = problem.tf if safe_until is None else safe_until
        safe_from = problem.t0 if safe_from is None else safe_from
    return Plan(cand.trajectory(), float(cand.energy), float(slack_cost), status, message,
                summary_of(problem, cand.pieces, chk), certified, cand.structure,
                None if safe_until is None else float(safe_until),
                None if safe_from is None else float(safe_from), cand.points, stretch_status)


def _initial_state(problem: Problem) -> tuple[float, float, bool, bool]:
    """``g(t0)``, the smallest ``|p_j(t0) - p0|^2 - 4R^2``, and whether either constraint is
    active at ``t0`` and worsening (``g = 0, g' > 0`` or margin ``0``, margin' ``< 0``): no
    finite control can keep it then, since ``u`` enters only at second order."""
    prm = problem.params
    # Squared offsets of the centre (entry 0) and of every neighbour from the boid at t0;
    # their rates only where the constraint is active.
    sq = _start_gaps(problem)
    g0 = sq[0] - prm.D**2
    task_lost = False
    if g0 > -TASK_ATOL:
        rate, speed = _start_rate(problem, 0)
        task_lost = rate > TANGENT_RTOL * prm.D * (speed + prm.D / problem.horizon)
    m0, safety_lost = np.inf, False
    if len(sq) > 1:
        r2 = 4.0 * prm.R**2
        m0 = min(sq[1:]) - r2
        if m0 < SAFETY_ATOL:
            tol = TANGENT_RTOL * prm.R
            for j in range(1, len(sq)):
                if sq[j] - r2 < SAFETY_ATOL:
                    rate, speed = _start_rate(problem, j)
                    if rate < -tol * (speed + prm.R / problem.horizon):
                        safety_lost = True
                        break
    return g0, m0, task_lost, safety_lost


def _touch_candidate(problem: Problem, ts) -> cd.Candidate:
    name = "touch-set" if ts.points else "coast"
    kinds = sorted({p.kind for p in ts.points})
    if kinds:
        name = "touch-set[" + ",".join(kinds) + "]"
    return cd.Candidate(name, ts.arcs, ts.pieces, ts.energy, ts.certified,
                        tuple(p for p in ts.points if p.kind in HINT_KINDS))


def _deep(problem: Problem, point: Point) -> bool:
    """Whether the coast passes neighbour ``point.neighbour`` closer than ``R`` at the point's
    time (then either side may be the cheaper one to pass it on)."""
    t = point.time
    q = pc.evaluate(problem.neighbours[point.neighbour], t)
    x = problem.p0 + problem.v0 * (t - problem.t0)
    return float(np.linalg.norm(x - q)) < problem.params.R


def _hard_candidates(problem: Problem, hint: tuple[Point, ...] = (),
                     local_search: bool = True
                     ) -> tuple[list[tuple[cd.Candidate, ConstraintSummary]], list]:
    """Feasible hard candidates (cheapest first) and the infeasible ones with their checks
    (the check is ``None`` for a coast known infeasible from its end point when the
    terminal touch won: it was not needed). ``hint``: points (:func:`hint_points`) to start
    the touch-set search from; ``local_search``: run the drop search on the cheapest touch-set
    plan with safety points; see :func:`solve_problem`."""
    feasible: list[tuple[cd.Candidate, ConstraintSummary]] = []
    rejected: list[tuple[cd.Candidate, ConstraintSummary]] = []

    def consider(cand: cd.Candidate | None, chk: ConstraintSummary | None = None) -> bool:
        if cand is None:
            return False
        if chk is None:
            chk = check(problem, cand.pieces, exact=False)
        ok = chk.feasible
        (feasible if ok else rejected).append((cand, chk))
        return ok

    if problem.terminal is None:
        base = cd.coast(problem)
        W = cd.coast_end_offset(problem)
        if float(W @ W) - problem.params.D ** 2 > 2.0 * TASK_ATOL:
            # The coast ends outside the circle, so it is infeasible: try the terminal touch
            # first and check the coast only if that fails too (for its binding neighbour).
            tt = cd.terminal_touch(problem, W)
            rejected.append((base, None))
            if consider(tt):
                return feasible, rejected
            rejected[0] = (base, check(problem, base.pieces, exact=False))
        else:
            if consider(base):
                return feasible, rejected
            if consider(cd.terminal_touch(problem, W)):
                return feasible, rejected
        initial: tuple[Point, ...] = ()
    else:
        if consider(cd.boundary_bvp(problem)):
            return feasible, rejected
        initial = terminal_points(problem)
    ts = None
    if hint:
        # Warm start: the hint's points, and its safety points' sides, with no side search.
        # Kept only when the plan it leads to is feasible; else the search starts afresh.
        warm = plan_touch_set(problem, initial + hint, normals=seed_normals(hint), sides=False)
        if warm.feasible:
            ts = warm
    if ts is None:
        ts = plan_touch_set(problem, initial)
    tsc = _touch_candidate(problem, ts)
    consider(tsc, ts.check)
    if ts.feasible and ts.certified:
        return feasible, rejected
    binding = {p.neighbour for p in ts.points if p.kind == "safety"}
    binding |= {chk.safety_neighbour for _, chk in rejected if not chk.safety_ok}
    flipped = {p.neighbour: -p.normal for p in ts.points
               if p.kind == "safety" and (not ts.feasible or _deep(problem, p))}
    if flipped:
        # Pass the neighbours on the other side as well (the side is ambiguous when the
        # coast would go through the middle of a disc, or the first choice failed).
        ts2 = plan_touch_set(problem, initial, normals=flipped)
        consider(_touch_candidate(problem, ts2), ts2.check)
    if not any(c.structure.startswith("touch-set") for c, _ in feasible) and len(flipped) > 1:
        # Several neighbours: flip one at a time (at most MAX_SIDE_FLIPS of them).
        normals = {p.neighbour: p.normal for p in ts.points if p.kind == "safety"}
        for j in sorted(flipped)[:MAX_SIDE_FLIPS]:
            one = dict(normals)
            one[j] = -normals[j]
            tsj = plan_touch_set(problem, initial, normals=one)
            if consider(_touch_candidate(problem, tsj), tsj.check):
                break
    if local_search:
        touch = [c for c, _ in feasible if c.structure.startswith("touch-set") and
                 any(p.kind == "safety" for p in c.points)]
        if touch:
            top = min(touch, key=lambda c: c.energy)
            better = drop_search(problem, top.points, top.energy, initial)
            if better is not None:
                consider(_touch_candidate(problem, better), better.check)
    best = min((c.energy for c, _ in feasible), default=np.inf)
    for cand in cd.tracking(problem):
        if cand.energy < best:
            consider(cand)
    for j in sorted(binding):
        for cand in cd.tracking(problem, safety_with=j):
            if cand.energy < best:
                consider(cand)
    feasible.sort(key=lambda x: x[0].energy)
    return feasible, rejected


def solve_problem(problem: Problem, *, partial: bool = True, separate: bool = True,
                  hint: Iterable[Point] | None = None, local_search: bool = True) -> Plan:
    """Plan for a validated :class:`Problem` (see :func:`plan`); ``partial=False`` skips
    the search over shorter stretches (:func:`_partial`), ``separate=False`` the separating
    plan when safety is lost at ``t0`` (:func:`_separating`).

    ``hint`` (see :func:`plan` and :func:`hint_points`) warm-starts the touch-set search:
    the exchange iteration starts from the hinted points, passes each hinted neighbour on
    the hinted side and does not search the other sides
    (:func:`planner.touchset.search_sides`). That touch-set plan is kept when it is feasible
    (exactly checked, like every candidate), and the search starts afresh when it is not.
    The other candidates still compete with it as without a hint: the other side of a
    neighbour the coast passes closer than ``R`` (either side may be the cheaper then), and
    the tracking candidates. A hint therefore changes which feasible plan is found, never
    whether it is feasible: with safety points the touch-set search is a local one (the side
    of each neighbour is a guess), and keeping a replanned boid on the sides of its
    previous plan is the usual model-predictive warm start. With task points only, the
    result is the same certified optimum (the finite problems are relaxations whatever the
    starting points).

    ``local_search`` runs :func:`planner.drop_search.drop_search` on the cheapest feasible
    touch-set plan with safety points (the first local optimum of the exchange iteration
    can cost several times the optimum); its result competes as one more candidate.
    """
    hint = hint_points(problem, hint)
    prm = problem.params
    g0, m0, task_lost, safety_lost = _initial_state(problem)
    if m0 < -SAFETY_ATOL or safety_lost:
        why = ("a neighbour is already closer than 2R at t0" if m0 < -SAFETY_ATOL else
               "a neighbour is at 2R at t0 and closing in")
        why = f"{why} (margin {m0:.3g} m^2); no plan can be safe"
        if separate:
            sep = _separating(problem, why)
            if sep is not None:
                return sep
        cand = cd.coast(problem) if problem.terminal is None else cd.boundary_bvp(problem)
        return _finish(problem, cand, None, "infeasible",
                       why + ("" if not separate else ", and no push of the ladder separates "
                              "the boid within the limits"), False)
    rejected: list = []
    if g0 <= TASK_ATOL and not task_lost:
        feasible, rejected = _hard_candidates(problem, hint, local_search)
        if feasible:
            cand, chk = feasible[0]
            cert = cand.relaxation
            msg = (f"{cand.structure}: cheapest feasible of {len(feasible) + len(rejected)} "
                   f"candidates" + (" (certified optimal)" if cert else ""))
            return _finish(problem, cand, chk, "optimal", msg, cert)
        reason = "no hard-feasible candidate"
    elif task_lost and g0 <= TASK_ATOL:
        reason = "the boid is on the circle at t0 and moving outward"
    else:
        reason = f"g(t0) = {g0:.3g} > 0"
    sp = recovery.plan_slack(problem)
    if sp is None:
        sp = _safety_only(problem, rejected)
    if sp is not None:
        cand, _, cost = sp
        return _finish(problem, cand, None, "slack",
                       f"{reason}: task constraint softened ({cand.structure}), slack cost "
                       f"{cost:.3g}, alpha = {prm.alpha:g}", False, cost)
    if partial:
        part = _partial(problem, reason)
        if part is not None:
            return part
    cand = _least_unsafe(problem, rejected)
    return _finish(problem, cand, None, "infeasible",
                   f"{reason}, and no candidate keeps safety and the limits against the "
                   f"predictions ({cand.structure} is the one with the largest safety margin "
                   "that respects the limits)", False,
                   0.5 * prm.alpha * recovery.integral(problem, cand.pieces))


def _safety_only(problem: Problem, rejected: list
                 ) -> tuple[cd.Candidate, ConstraintSummary, float] | None:
    """The cheapest candidate that keeps safety and the limits with the task ignored, or
    ``None``; the last resort before a plan is declared infeasible.

    The slack plans keep the touch-set iteration's task rows (recovery times, a widened
    circle), and the plan that drops them (``"unrecovered"``) is a single touch-set solve.
    When all of those fail, a safe plan may still exist: the whole candidate search of the
    hard problem (:func:`_hard_candidates`: coast, terminal touch, touch sets with the side
    search, safety tracking) is run on the problem with the task circle widened to a
    radius no plan of the horizon comes near, ``D' = 10 (D + |s(t0)| + T |w(t0)|)`` (``s``,
    ``w`` the offset and relative velocity from the centre). Each candidate is checked
    exactly on the true problem for safety and the limits; the cheapest that passes is
    returned with its slack cost (true ``D``). The candidates it checks are added to
    ``rejected`` for :func:`_least_unsafe`.
    """
    prm = problem.params
    s0 = problem.p0 - problem.refs[0, 0, 0]
    w0 = problem.v0 - problem.refs[0, 0, 1]
    far = 10.0 * (prm.D + float(np.linalg.norm(s0)) + problem.horizon * float(np.linalg.norm(w0)))
    wide = replace(problem, params=replace(prm, D=far))
    feasible, more = _hard_candidates(wide)
    best = None
    for cand, _ in feasible + more:
        chk = check(problem, cand.pieces)
        if chk.safety_ok and chk.speed_ok and chk.control_ok:
            if best is None or cand.energy < best[0].energy:
                best = (cand, chk)
        else:
            rejected.append((cand, chk))
    if best is None:
        return None
    cand, chk = best
    cand = cd.Candidate(f"safety-only:{cand.structure}", cand.arcs, cand.pieces, cand.energy,
                        False)
    return cand, chk, 0.5 * prm.alpha * recovery.integral(problem, cand.pieces)


def _partial(problem: Problem, reason: str) -> Plan | None:
    """A plan that keeps safety and the limits over the first ``T / 2^m`` of the horizon
    (``m = 1 .. SHORT_HORIZON_HALVINGS``, the longest stretch that has one), then coasts;
    ``None`` when no stretch has one.

    Each stretch is planned as a problem of its own (the whole search: hard candidates, the
    slack plans, the safety-only search; a fixed terminal state is dropped, since the plan
    no longer reaches ``tf``). The coast after the stretch is unchecked: the plan says
    ``safe_until`` and its ``max_constraint`` is the exact summary over the whole horizon.
    """
    prm = problem.params
    for m in range(1, SHORT_HORIZON_HALVINGS + 1):
        th = problem.t0 + problem.horizon / 2.0**m
        sub = solve_problem(problem.restricted(problem.t0, th, problem.p0, problem.v0),
                            partial=False)
        if sub.status not in ("optimal", "slack"):
            continue
        arcs = sub.trajectory.arcs
        last = arcs[-1]
        pe, ve = last.position(last.t1), last.velocity(last.t1)
        arcs = (*arcs, Coast._fast(last.t1, problem.tf, pe, ve))
        pieces = pc.from_trajectory(sub.trajectory, problem.t0, problem.tf)
        cand = cd.Candidate(sub.structure, arcs, pieces, float(sub.energy), False)
        cost = 0.5 * prm.alpha * recovery.integral(problem, pieces)
        return _finish(problem, cand, None, "partial",
                       f"{reason}, and no plan keeps safety and the limits over the whole "
                       f"horizon: this one keeps them over its first {th - problem.t0:.3g} s "
                       f"(to t = {th:.6g}, {sub.structure}, {sub.status}), then coasts",
                       False, cost, safe_until=th, stretch_status=sub.status)
    return None


def _separating(problem: Problem, why: str) -> Plan | None:
    """The separating plan (:mod:`planner.separation`) against the neighbours closer than
    ``2R + `` tolerance at ``t0``, status ``"separating"``; ``None`` when there is none."""
    r2 = 4.0 * problem.params.R ** 2
    gaps = _start_gaps(problem)[1:]
    offenders = [j for j, g in enumerate(gaps) if g - r2 < SAFETY_ATOL]
    sep = separation.separate(problem, offenders,
                              lambda sub: solve_problem(sub, separate=False))
    if sep is None:
        return None
    rest = sep.rest
    arcs = (sep.push, *rest.trajectory.arcs)
    traj = Trajectory(arcs)
    pieces = pc.from_trajectory(traj, problem.t0, problem.tf)
    energy = 0.5 * sep.magnitude ** 2 * sep.tau + float(rest.energy)
    t1 = problem.t0 + sep.tau
    cand = cd.Candidate(rest.structure, arcs, pieces, energy, False)
    cost = 0.5 * problem.params.alpha * recovery.integral(problem, pieces)
    return _finish(problem, cand, None, "separating",
                   f"{why}: pushed away from neighbours {offenders} with |u| = "
                   f"{sep.magnitude:.3g} for {sep.tau:.3g} s (at least 2R away at t = {t1:.6g}),"
                   f" then {rest.description} ({rest.status})", False, cost,
                   safe_until=rest.safe_until, safe_from=t1,
                   stretch_status=rest.stretch_status or rest.status)


def _least_unsafe(problem: Problem, rejected) -> cd.Candidate:
    """Among checked candidates that respect the speed and control limits, the one with the
    largest safety margin (the coast, or the two-point cubic, when there is none)."""
    base = cd.coast(problem) if problem.terminal is None else cd.boundary_bvp(problem)
    best, margin = base, check(problem, base.pieces).safety
    for cand, chk in rejected:
        if chk.speed_ok and chk.control_ok:
            if not chk.exact:  # a violated margin from a bound-mode check is not the least
                chk = check(problem, cand.pieces)
            if chk.safety > margin + 1e-12:
                best, margin = cand, chk.safety
    return best
