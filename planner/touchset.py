"""The touch-set candidate: an exchange iteration over touch points, checked exactly.

The optimum of Problem 1 with the constraints imposed only at finitely many points is a
chain of cubics (:mod:`planner.dual`). This module finds the points. Starting from the
given ones (none, or a fixed terminal state), it repeats

1. solve the finite problem (dual projected Newton),
2. check the resulting plan exactly over the whole horizon (:func:`planner.feasibility.
   check`),
3. at the largest violation of each constraint: if it lies in the same excursion as an
   active point of that constraint (the constraint does not drop clearly below its limit
   in between), that point is moved onto the tangency -- ``g' = 0`` for the task,
   ``d/dt |p - p_j|^2 = 0`` for safety -- by a bracketed secant (Illinois) iteration on the
   tangency residual; otherwise a point is added there,

until the plan is feasible. Each move solves the finite problem again, warm-started, and
evaluates the residual from the representer responses, without a full check.

With the task constraint and the speed limit only (a convex problem) every finite problem
is a relaxation of Problem 1, so a feasible result is the global optimum: the plan is
*certified*. A neighbour's safety constraint is imposed as the half-space tangent to its
``2R`` disc (outside it, a conservative restriction), re-linearised at the touch once the
plan is feasible; the control limit is imposed at the points where ``|u|`` peaks (within
the representer span, also a restriction). Such plans are feasible but not certified.

When the true optimum slides along the circle (a boundary arc on which ``s = p - c``
rotates) no finite set of points is enough; after :data:`~planner.tolerances.
TOUCH_MAX_POINTS` points (or :data:`~planner.tolerances.TOUCH_MAX_ROUNDS` rounds) the
task radius is shrunk until the plan is feasible, which costs a little energy (measured in
``docs/optimality.md``).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from planner.finite import (
    Solved,
    built,
    carried,
    energy_scale,
    multipliers,
    point_key,
    residual,
    solve,
    warm_dict,
)
from planner.plans import ConstraintSummary
from planner.points import TERMINAL_KINDS, Point, TouchSet
from planner.problem import Problem
from planner.tangency import bearing, owner, refine, side_normal
from planner.tolerances import (
    CONTROL_KNOTS,
    MAX_SAFETY_POINTS,
    MIN_TOUCH_DELAY,
    REFINE_TIME_RTOL,
    RELINEARISE_ROUNDS,
    SAFETY_ATOL,
    SHRINK_MAX,
    SIDE_GAP_RTOL,
    SIDE_SEARCH_NEIGHBOURS,
    TASK_ATOL,
    TOUCH_MAX_POINTS,
    TOUCH_MAX_ROUNDS,
    TOUCH_TIME_ATOL,
)
from primitives import pieces as pc
from primitives.tolerances import CONTINUITY_ATOL, CONTINUITY_RTOL

__all__ = ["plan_touch_set", "plan_with_sides", "search_sides", "solve_points", "terminal_points"]


# -- the exchange iteration ------------------------------------------------------------------
def _terminal_ok(problem: Problem, pieces: pc.Pieces) -> bool:
    """A fixed terminal state (or velocity) is met (the saddle solve enforces it unless it
    is singular)."""
    if problem.terminal is None:
        return True
    pf, vf = problem.terminal
    v = pc.evaluate(pieces, problem.tf, 1)
    ok = np.max(np.abs(v - vf)) <= CONTINUITY_ATOL + CONTINUITY_RTOL * (
        1.0 + float(np.max(np.abs(vf))))
    if pf is not None:
        p = pc.evaluate(pieces, problem.tf)
        tol = CONTINUITY_ATOL + CONTINUITY_RTOL * (1.0 + float(np.max(np.abs(pf))))
        ok = ok and np.max(np.abs(p - pf)) <= tol
    return bool(ok)

def _unmet(problem: Problem, s: Solved, pieces: pc.Pieces) -> bool:
    """The points of ``s`` cannot be met: the dual diverged, or the fixed terminal state is
    missed (a singular saddle solve)."""
    return bool(s.sol is not None and s.sol.infeasible) or not _terminal_ok(problem, pieces)

def _relaxation(points) -> bool:
    """A plan over ``points`` is the optimum of a relaxation of Problem 1: no safety
    half-space, control-limit point or control knot among them."""
    return not any(p.kind in ("safety", "control", "knot") for p in points)

def terminal_points(problem: Problem) -> tuple[Point, ...]:
    """The points a plan of ``problem`` starts from: none for a free terminal state, the
    terminal state, or the terminal velocity alone (``problem.terminal = (None, v_f)``)."""
    if problem.terminal is None:
        return ()
    kind = "terminal-velocity" if problem.terminal[0] is None else "terminal"
    return (Point(kind, problem.tf),)

def _violations(problem: Problem, chk: ConstraintSummary, use_safety: bool, use_task: bool = True):
    """The worst violated constraints of a plan: (kind, time, neighbour)."""
    out = []
    prm = problem.params
    if use_task and chk.task > TASK_ATOL:
        out.append(("task", chk.task_time, -1))
    if use_safety and chk.safety < -SAFETY_ATOL:
        out.append(("safety", chk.safety_time, chk.safety_neighbour))
    if prm.v_max is not None and not chk.speed_ok:
        out.append(("speed", chk.speed_time, -1))
    if prm.u_max is not None and not chk.control_ok:
        out.append(("control", chk.control_time, -1))
    return out

def _left_side(pieces: pc.Pieces, t: float) -> bool:
    """Whether the larger one-sided ``|u|`` at ``t`` is the left limit (a piece's end)."""
    b = pieces.breaks
    k = int(np.searchsorted(b, t, side="left"))
    if 0 < k < b.shape[0] and abs(b[k] - t) <= TOUCH_TIME_ATOL * 10:
        ul = np.linalg.norm(pc.evaluate(pc.Pieces(b[k - 1:k + 1], pieces.coeffs[k - 1:k]),
                                        t, 2))
        ur = np.linalg.norm(pc.evaluate(pieces, t, 2))
        return bool(ul > ur)
    return False

def _control_knots(problem: Problem) -> list:
    """Free knots at even times, with the control limit imposed at ``t0`` and at each knot.

    ``|u|`` is convex on each affine piece, so on the span of the representers its largest
    value is at ``t0``, at a knot or at a point; bending the control at the knots lets the
    plan approach the saturated optimum ``u = u_max (b + a t)/|b + a t|`` while staying
    polynomial (and exactly checkable).
    """
    T = problem.horizon
    out = [Point("control", problem.t0)]
    for k in range(1, CONTROL_KNOTS + 1):
        t = problem.t0 + T * k / (CONTROL_KNOTS + 1)
        out += [Point("knot", t), Point("control", t)]
    return out

def _prune(s: Solved) -> list:
    """Drop inactive points (keep terminal ones)."""
    m = multipliers(s)
    return [p for p, mk in zip(s.points, m, strict=True)
            if mk > 0.0 or p.kind in TERMINAL_KINDS + ("knot",)]

def solve_points(problem: Problem, points: tuple[Point, ...]) -> TouchSet:
    """The plan through exactly ``points``: one finite problem solved (cold) and its plan
    checked exactly, with no exchange iteration (no point moved, added or dropped).

    The least work any plan over these points takes; ``feasible`` says whether they were
    enough. The points keep their times and (safety) normals; add
    :func:`terminal_points` for a fixed terminal state.
    """
    s = solve(problem, list(points), None)
    pieces, arcs, chk = built(problem, s, None)
    bad = _unmet(problem, s, pieces)
    ok = not bad and not _violations(problem, chk, True)
    cert = ok and _relaxation(s.points)
    return TouchSet(pieces, arcs, s.energy, chk, tuple(s.points), ok, cert, False, bad, 1)

def plan_touch_set(problem: Problem, initial: tuple[Point, ...] = (), *,
                   use_safety: bool = True, normals: dict[int, np.ndarray] | None = None,
                   task_from: float | None = None, use_task: bool = True,
                   sides: bool = True) -> TouchSet:
    """Run the exchange iteration (see the module notes).

    Parameters
    ----------
    problem : Problem
    initial : tuple of Point
        Points to start from (e.g. ``Point("terminal", tf)`` for a fixed terminal state).
    use_safety : bool
        Impose the neighbours' safety constraints (linearised); ``False`` plans for the
        task constraint and the limits only.
    normals : dict, optional
        Prescribed pass side per neighbour, as a unit vector from the neighbour towards the
        boid (the first half-space of that neighbour is normal to it); by default the
        normal points from the neighbour to the current iterate.
    task_from : float, optional
        Impose the task constraint only from this time on (slack plans).
    use_task : bool
        ``False`` leaves the task constraint out altogether (a plan that only keeps safety
        and the limits).
    sides : bool
        Without ``normals``: also try the other pass side of each of the first
        :data:`~planner.tolerances.SIDE_SEARCH_NEIGHBOURS` neighbours the iteration
        touched, one at a time, and keep the cheapest feasible plan (:func:`search_sides`).
    """
    return plan_with_sides(problem, initial, use_safety=use_safety, normals=normals,
                           task_from=task_from, use_task=use_task, search=sides)[0]

def plan_with_sides(problem: Problem, initial: tuple[Point, ...] = (), *,
                    use_safety: bool = True, normals: dict[int, np.ndarray] | None = None,
                    task_from: float | None = None, use_task: bool = True,
                    search: bool = True) -> tuple[TouchSet, dict[int, np.ndarray]]:
    """:func:`plan_touch_set`, and the pass sides the plan was built with.

    Returns
    -------
    (TouchSet, sides)
        ``sides`` maps a neighbour to the side it was prescribed (``normals``) or given by
        the side search; pass it as ``normals`` to plan a related problem (another
        recovery time) on the same sides without searching again. Empty when the first
        iteration's guesses were kept.
    """
    touched: dict = {}
    ts = _exchange(problem, initial, use_safety, normals, task_from, use_task, touched)
    if not (use_safety and search and normals is None and touched) or ts.certified:
        return ts, dict(normals or {})
    return search_sides(problem, ts, touched, initial, task_from=task_from,
                        use_task=use_task)

def _pass_sides(problem: Problem, pieces: pc.Pieces, t: float, j: int):
    """The two ways of passing neighbour ``j``, as unit normals from it towards the boid.

    The first is the bearing of the plan from the neighbour at ``t`` (the time of its
    violation); the second is its mirror image across the bearing at ``t0``, where the boid
    starts (safe): the boid leaves that bearing turning the other way round the disc. For a
    pass through the disc's middle (no bearing, :func:`~planner.tangency.bearing`) the two are
    the sides of the relative motion; for a neighbour closing in while sliding round the
    boid's side of the disc, the second keeps the boid on the side it starts on.
    """
    n = bearing(problem, pieces, t, j)
    d0 = problem.p0 - pc.evaluate(problem.neighbours[j], problem.t0)
    n0 = d0 / float(np.linalg.norm(d0))
    m = 2.0 * float(n @ n0) * n0 - n
    return (n, m / float(np.linalg.norm(m)))

def _lower_bound(problem: Problem, ts: TouchSet) -> float:
    """A lower bound on the optimum: the finite problem over the task points of ``ts`` alone
    (a relaxation of Problem 1: safety, the speed and the control limit dropped, the task
    constraint kept at finitely many points). ``0`` when there are none or it fails."""
    task = [p for p in ts.points if p.kind in ("task",) + TERMINAL_KINDS]
    if not task:
        return 0.0
    s = solve(problem, task, None)
    return 0.0 if s.sol is None or s.sol.infeasible else float(s.energy)

def _better(ts: TouchSet, best: TouchSet) -> bool:
    return ts.feasible and (not best.feasible or ts.energy < best.energy)

def search_sides(problem: Problem, first: TouchSet, touched: dict,
                 initial: tuple[Point, ...] = (), *,
                 task_from: float | None = None, use_task: bool = True
                 ) -> tuple[TouchSet, dict[int, np.ndarray]]:
    """The cheapest feasible plan found over pass-side assignments, and its sides.

    The exchange iteration picks the side of a neighbour from the iterate at the time the
    neighbour is first violated, which is a guess: with several neighbours close at once the
    guess can be wrong for some and the plan far above the optimum (or infeasible). Here the
    neighbours are taken in the order the iteration touched them (at most
    :data:`~planner.tolerances.SIDE_SEARCH_NEIGHBOURS`); each is tried on its other
    side (:func:`_pass_sides`) with the sides chosen so far kept, and the side of the
    cheaper exactly-feasible plan is kept (one exchange iteration per neighbour). The search
    stops once the best plan is within :data:`~planner.tolerances.SIDE_GAP_RTOL` of a
    lower bound (:func:`_lower_bound`), and does not start
    when ``first`` already is. No plan with a safety point is certified.
    """
    lb = _lower_bound(problem, first) if use_task and task_from is None else 0.0
    tol = SIDE_GAP_RTOL * (lb + energy_scale(problem))

    def close_enough(ts: TouchSet) -> bool:
        return ts.feasible and ts.energy <= lb + tol

    best, sides, chosen = first, dict(touched), {}
    for _ in range(SIDE_SEARCH_NEIGHBOURS):
        if close_enough(best):
            break
        free = [j for j in sides if j not in chosen]
        if not free:
            break
        j = free[0]
        normals = {**chosen, j: sides[j][1]}
        seen: dict = {}
        ts = _exchange(problem, initial, True, normals, task_from, use_task, seen)
        if _better(ts, best):
            best, chosen = ts, normals
            sides = {**seen, **{k: sides[k] for k in chosen if k in sides}}
        else:
            chosen = {**chosen, j: sides[j][0]}
    return best, chosen

def _exchange(problem: Problem, initial, use_safety: bool, normals, task_from, use_task,
              touched: dict) -> TouchSet:
    """The exchange iteration (see the module notes); ``touched`` collects, for every
    neighbour given a safety point, its two pass sides (:func:`_pass_sides`)."""
    points = list(initial)
    lo_t = problem.t0 + MIN_TOUCH_DELAY
    lo_task = lo_t if task_from is None else max(lo_t, task_from)
    warm: dict = {}
    relinearised = 0
    rounds = 0
    best: TouchSet | None = None  # cheapest feasible plan met so far (before a relinearisation)
    s = solve(problem, points, warm)
    for _ in range(TOUCH_MAX_ROUNDS):
        rounds += 1
        pieces, arcs, chk = built(problem, s, task_from)
        if _unmet(problem, s, pieces):
            return _cheaper(best, TouchSet(pieces, arcs, s.energy, chk, tuple(s.points),
                                           False, False, False, True, rounds))
        viol = _violations(problem, chk, use_safety, use_task)
        warm = warm_dict(s)
        if not viol:
            active = _prune(s)
            cert = _relaxation(active)
            best = _cheaper(best, TouchSet(pieces, arcs, s.energy, chk, tuple(active), True,
                                           cert, False, False, rounds))
            has_safety = any(p.kind == "safety" for p in active)
            if has_safety and relinearised < RELINEARISE_ROUNDS:
                # Re-linearise the half-spaces where the plan passes. The new plan is
                # cheaper, but its closest approach moves off the points' times, so it may
                # cut into a disc: the exchange iteration then moves the points onto the
                # new tangencies (re-linearising them at their new times).
                relinearised += 1
                moved = [replace(p, normal=bearing(problem, pieces, p.time, p.neighbour))
                         if p.kind == "safety" else p for p in active]
                s2 = solve(problem, moved, warm)
                if s2.sol is not None and not s2.sol.infeasible and s2.energy < s.energy:
                    s = s2
                    continue
            return best
        mults = multipliers(s)
        points = list(s.points)
        for kind, t, j in viol:
            if kind == "control" and not any(p.kind == "knot" for p in points):
                points = points + _control_knots(problem)
                continue
            lo = lo_task if kind == "task" else (problem.t0 if kind == "control" else lo_t)
            t = float(np.clip(t, lo, problem.tf))
            k = None if kind == "control" else owner(problem, s, pieces, mults, kind, j, t)
            if k is not None and kind in ("task", "safety", "speed"):
                same = sorted(p.time for i, p in enumerate(points)
                              if p.kind == kind and p.neighbour == j and i != k)
                left = max([x for x in same if x < points[k].time], default=lo)
                right = min([x for x in same if x > points[k].time], default=problem.tf)
                bounds = (max(lo, left + TOUCH_TIME_ATOL), min(problem.tf, right -
                                                               TOUCH_TIME_ATOL))
                moved = refine(problem, pieces, points, k, t, warm, bounds,
                                residual(problem, s, points[k]))
                if abs(moved[k].time - points[k].time) > REFINE_TIME_RTOL * problem.horizon:
                    warm = carried(warm, points[k], moved[k])
                    points = moved
                    continue
                # No progress: the violation is not this point's tangency; add a point.
            normal = None
            if kind == "safety":
                # One side per neighbour: a new point of a neighbour already passed on one
                # side keeps that side (the normals of one pass must not flip, or the
                # half-spaces contradict each other), as does a preferred side; within the
                # side the half-space is tangent where the plan is at ``t``.
                side = (normals or {}).get(j)
                same = [p for p in points if p.kind == "safety" and p.neighbour == j]
                if j not in touched:
                    touched[j] = _pass_sides(problem, pieces, t, j)
                if side is not None and not same:
                    # The first half-space of a prescribed side faces that side whole: the
                    # tangent where the iterate happens to be may lie far round the disc
                    # (even across it), which asks for a different pass.
                    normal = np.asarray(side, dtype=float)
                else:
                    if side is None and same:
                        side = min(same, key=lambda p: abs(p.time - t)).normal
                    normal = (bearing(problem, pieces, t, j) if side is None else
                              side_normal(problem, pieces, t, j, side))
            left = kind == "control" and _left_side(pieces, t)
            new = Point(kind, t, j, normal, left)
            if any(point_key(p) == point_key(new) for p in points):
                continue
            points = points + [new]
        if sum(p.kind in ("task", "safety", "speed") for p in points) > TOUCH_MAX_POINTS or \
                sum(p.kind == "safety" for p in points) > MAX_SAFETY_POINTS:
            s = solve(problem, points, warm)
            break
        s = solve(problem, points, warm)
    if not use_task:
        pieces, arcs, chk = built(problem, s, task_from)
        bad = _unmet(problem, s, pieces)
        ok = not bad and not _violations(problem, chk, use_safety, False)
        return _cheaper(best, TouchSet(pieces, arcs, s.energy, chk, tuple(s.points), ok,
                                       False, False, bad, rounds))
    return _cheaper(best, _shrink(problem, s, use_safety, task_from, rounds))

def _cheaper(best: TouchSet | None, ts: TouchSet) -> TouchSet:
    """``ts`` unless ``best`` (a feasible plan found earlier) is feasible and no dearer."""
    if best is None or (ts.feasible and ts.energy < best.energy):
        return ts
    return best

def _overshoot(problem: Problem, chk: ConstraintSummary, use_safety: bool) -> float:
    """Largest relative violation of the circle constraints (task and safety)."""
    prm = problem.params
    over = max(chk.task, 0.0) / prm.D**2
    if use_safety and np.isfinite(chk.safety):
        over = max(over, -chk.safety / (4 * prm.R**2))
    return over

def _shrink(problem: Problem, s: Solved, use_safety: bool, task_from, rounds) -> TouchSet:
    """Shrink the task radius (and widen the safety radius) until the plan over the points is
    feasible: the fallback for an optimum that slides along one of the circles."""
    pieces, arcs, chk = built(problem, s, task_from)
    viol = _violations(problem, chk, use_safety)
    infeasible = _unmet(problem, s, pieces)
    if not viol and not infeasible:
        return TouchSet(pieces, arcs, s.energy, chk, tuple(s.points), True, False, False,
                        False, rounds)
    if any(v[0] not in ("task", "safety") for v in viol) or infeasible or \
            _overshoot(problem, chk, use_safety) > SHRINK_MAX:
        # A limit is violated, or far from a sliding optimum: shrinking will not do.
        return TouchSet(pieces, arcs, s.energy, chk, tuple(s.points), False, False, False,
                        infeasible, rounds)
    scale = 1.0
    warm = warm_dict(s)
    for _ in range(12):
        rounds += 1
        scale *= 1.0 - max(0.6 * _overshoot(problem, chk, use_safety), 1e-9)
        s = solve(problem, s.points, warm, scale)
        pieces, arcs, chk = built(problem, s, task_from)
        if s.sol is not None and s.sol.infeasible:
            break
        viol = _violations(problem, chk, use_safety)
        if not viol and _terminal_ok(problem, pieces):
            return TouchSet(pieces, arcs, s.energy, chk, tuple(s.points), True, False, True,
                            False, rounds)
        if any(v[0] not in ("task", "safety") for v in viol):
            break
        warm = warm_dict(s)
    return TouchSet(pieces, arcs, s.energy, chk, tuple(s.points), False, False, True, False,
                    rounds)
