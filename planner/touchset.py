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

from collections import OrderedDict
from dataclasses import dataclass, field, replace

import numpy as np

from planner import dual
from planner.feasibility import check
from planner.plans import ConstraintSummary
from planner.problem import Problem
from planner.tolerances import (
    CONTROL_KNOTS,
    DIP_SAMPLES,
    EXCURSION_DIP,
    MAX_SAFETY_POINTS,
    MIN_TOUCH_DELAY,
    REFINE_ITER,
    REFINE_TIME_RTOL,
    RELINEARISE_ROUNDS,
    SAFETY_ATOL,
    SHRINK_MAX,
    SIDE_GAP_RTOL,
    SIDE_SEARCH_NEIGHBOURS,
    TANGENT_RESIDUAL_RTOL,
    TASK_ATOL,
    TOUCH_MARGIN,
    TOUCH_MAX_POINTS,
    TOUCH_MAX_ROUNDS,
    TOUCH_TIME_ATOL,
)
from primitives import pieces as pc
from primitives.arcs import Cubic
from primitives.tolerances import CONTINUITY_ATOL, CONTINUITY_RTOL

__all__ = ["Point", "TouchSet", "SEED_KINDS", "TERMINAL_KINDS", "plan_touch_set", "plan_with_sides",
           "search_sides", "solve_points", "terminal_points"]

#: Point kinds that can seed an exchange iteration (the constraint touches of an earlier
#: plan; the terminal condition and the control knots are rebuilt by every iteration).
SEED_KINDS: tuple[str, ...] = ("task", "safety", "speed")

#: Point kinds of a fixed terminal condition (equalities: they carry no multiplier).
TERMINAL_KINDS: tuple[str, ...] = ("terminal", "terminal-velocity")

@dataclass(frozen=True, slots=True)
class Point:
    """One constraint point.

    Attributes
    ----------
    kind : str
        ``"task"``, ``"safety"``, ``"speed"``, ``"control"``, ``"terminal"`` (the fixed
        terminal state), ``"terminal-velocity"`` (the fixed terminal velocity of a plan
        whose terminal position is free) or ``"knot"``
        (a free ramp representer ending at ``time``, no constraint: it lets the control
        bend there, which the control limit needs).
    time : float
        Absolute time.
    neighbour : int
        For ``"safety"``: which neighbour.
    normal : array (d,) or None
        For ``"safety"``: unit normal of the half-space (from the neighbour to the boid).
    left : bool
        For ``"control"``: the left limit ``u(t-)`` (else ``u(t+)``).
    """

    kind: str
    time: float
    neighbour: int = -1
    normal: np.ndarray | None = None
    left: bool = False


@dataclass(frozen=True, slots=True)
class TouchSet:
    """Result of the exchange iteration.

    Attributes
    ----------
    pieces : Pieces
    arcs : tuple of Cubic
    energy : float
    check : ConstraintSummary
        Exact constraint values of the final plan (the task only from ``task_from`` on).
    points : tuple of Point
        The active points.
    feasible : bool
    certified : bool
        Feasible and the optimum of a relaxation (no safety or control point, no shrink).
    shrunk : bool
        The task radius had to be shrunk (a sliding optimum).
    infeasible : bool
        The points cannot be met (the dual diverged).
    rounds : int
        Finite problems solved.
    """

    pieces: pc.Pieces
    arcs: tuple[Cubic, ...]
    energy: float
    check: ConstraintSummary
    points: tuple[Point, ...]
    feasible: bool
    certified: bool
    shrunk: bool
    infeasible: bool
    rounds: int = 0


# -- assembling one finite problem --------------------------------------------------------
def _functionals(problem: Problem, points) -> tuple[dual.Functionals, list[int]]:
    """Unique (kind, time) functionals of the points; index of each point's functional."""
    keys: dict[tuple[int, float], int] = {}
    kinds, taus, where = [], [], []

    def key_of(kind, tau):
        key = (kind, tau)
        if key not in keys:
            keys[key] = len(kinds)
            kinds.append(kind)
            taus.append(tau)
        return keys[key]

    T = problem.tf - problem.t0
    for pt in points:
        if pt.kind == "control":
            where.append(-1)
        elif pt.kind == "knot":
            where.append(key_of(dual.POS, pt.time - problem.t0))
        elif pt.kind == "terminal-velocity":
            where.append(key_of(dual.VEL, T))
        elif pt.kind == "terminal":
            where.append(key_of(dual.POS, T))
            key_of(dual.VEL, T)
        else:
            kind = dual.VEL if pt.kind == "speed" else dual.POS
            where.append(key_of(kind, pt.time - problem.t0))
    return dual.Functionals(np.array(kinds, dtype=int), np.array(taus, dtype=float)), where


def _rows(problem: Problem, points, f: dual.Functionals, where, G, radius_scale: float):
    """Constraint rows of the points, balls and half-spaces each in the order of ``points``."""
    prm = problem.params
    d = problem.dim
    n = f.n
    T = problem.tf - problem.t0
    where = np.asarray(where)
    kinds = [pt.kind for pt in points]
    times = np.array([pt.time for pt in points])
    xbar = np.where((f.kind == dual.POS)[:, None],
                    problem.p0 + np.outer(f.tau, problem.v0), problem.v0)
    ball = [k for k, kind in enumerate(kinds) if kind in ("task", "speed", "control")]
    Cb = np.zeros((len(ball), n))
    wb = np.zeros((len(ball), d))
    rb = np.zeros(len(ball))
    task = [i for i, k in enumerate(ball) if kinds[k] == "task"]
    if task:
        ks = np.array([ball[i] for i in task])
        Cb[task] = G[where[ks]]
        wb[task] = pc.values(problem.centre, times[ks]) - xbar[where[ks]]
        rb[task] = prm.D * (1.0 - TOUCH_MARGIN) * radius_scale
    speed = [i for i, k in enumerate(ball) if kinds[k] == "speed"]
    if speed:
        ks = np.array([ball[i] for i in speed])
        Cb[speed] = G[where[ks]]
        wb[speed] = -xbar[where[ks]]
        rb[speed] = prm.v_max * (1.0 - TOUCH_MARGIN)
    ctrl = [i for i, k in enumerate(ball) if kinds[k] == "control"]
    if ctrl:
        ks = [ball[i] for i in ctrl]
        Cb[ctrl] = dual.control_rows(times[ks] - problem.t0,
                                      np.array([points[k].left for k in ks]), f)
        rb[ctrl] = prm.u_max * (1.0 - TOUCH_MARGIN)
    half = [k for k, kind in enumerate(kinds) if kind == "safety"]
    Ch = G[where[half]] if half else np.zeros((0, n))
    wh = np.zeros((len(half), d))
    for i, k in enumerate(half):
        wh[i] = pc.evaluate(problem.neighbours[points[k].neighbour], times[k]) - xbar[where[k]]
    nh = np.array([points[k].normal for k in half], dtype=float).reshape(-1, d)
    bh = np.full(len(half), 2.0 * prm.R * (1.0 + TOUCH_MARGIN) / radius_scale)
    Ce = np.zeros((0, n))
    we = np.zeros((0, d))
    if "terminal" in kinds or "terminal-velocity" in kinds:
        pf, vf = problem.terminal
        iv = int(np.nonzero((f.kind == dual.VEL) & (f.tau == T))[0][0])
        if pf is None:  # the terminal velocity alone
            Ce = G[[iv]]
            we = (vf - xbar[iv])[None, :]
        else:
            i = where[kinds.index("terminal")]
            Ce = G[[i, iv]]
            we = np.stack([pf - xbar[i], vf - xbar[iv]])
    return dual.Rows(Cb, wb, rb, Ch, wh, nh, bh, Ce, we)


def _energy_scale(problem: Problem) -> float:
    """``(D + |v0 - c'(t0)| T)^2 / T^3``: the energy of moving by about the radius."""
    T = problem.horizon
    w = problem.v0 - problem.centre.coeffs[0, 1]
    return (problem.params.D + float(np.sqrt(w @ w)) * T) ** 2 / T**3


@dataclass(slots=True)
class _Solved:
    """One finite problem solved; ``built`` and ``checks`` keep its plan and the plan's
    checks (by ``task_from``) once made (:func:`_built`)."""

    points: list
    f: dual.Functionals
    sol: dual.Solution | None
    energy: float
    built: tuple | None = None
    checks: dict = field(default_factory=dict)


#: Solved finite problems of the last few problems, by problem identity (each entry holds
#: the problem, so its id is not reused while the entry lives).
_SOLVED: OrderedDict = OrderedDict()
_SOLVED_PROBLEMS = 8
_SOLVED_PER_PROBLEM = 4096


def _solved_memo(problem: Problem) -> dict:
    """The finite problems of ``problem`` solved so far, by :func:`_solve_key`.

    The exchange iterations of one plan repeat one another's rounds exactly: the side
    search and the flipped sides start from the same points as the first iteration and
    go the same way until the neighbour whose side differs is first touched, the secant
    steps of a moved point return to a time already tried, and the slack scan plans the
    same problem again and again. A solve is a deterministic function of its points, the
    warm start and the radius scale, so a repeated one is looked up instead.
    """
    key = id(problem)
    entry = _SOLVED.get(key)
    if entry is not None and entry[0] is problem:
        _SOLVED.move_to_end(key)
        memo = entry[1]
        if len(memo) > _SOLVED_PER_PROBLEM:
            memo.clear()
        return memo
    memo: dict = {}
    _SOLVED[key] = (problem, memo)
    _SOLVED.move_to_end(key)
    while len(_SOLVED) > _SOLVED_PROBLEMS:
        _SOLVED.popitem(last=False)
    return memo


def _solve_key(points, mu0, nu0, radius_scale: float):
    """Everything a solve depends on besides the problem, exactly (no rounding)."""
    pts = tuple((p.kind, p.time, p.neighbour, p.left,
                 None if p.normal is None else np.asarray(p.normal, dtype=float).tobytes())
                for p in points)
    warm = None if mu0 is None else (mu0.tobytes(), nu0.tobytes())
    return radius_scale, pts, warm


def _solve(problem: Problem, points, warm: dict | None, radius_scale: float = 1.0) -> _Solved:
    mu0, nu0 = _warm_vectors(points, warm)
    memo = _solved_memo(problem)
    key = _solve_key(points, mu0, nu0, radius_scale)
    s = memo.get(key)
    if s is not None:
        return s
    f, where = _functionals(problem, points)
    if f.n == 0:
        s = _Solved(list(points), f, None, 0.0)
    else:
        G = dual.gram(f)
        rows = _rows(problem, points, f, where, G, radius_scale)
        sol = dual.solve(G, rows, mu0, nu0, _energy_scale(problem))
        s = _Solved(list(points), f, sol, sol.energy)
    memo[key] = s
    return s


def _built(problem: Problem, s: _Solved, task_from: float | None):
    """``(pieces, arcs, check)`` of the plan of ``s``, made once per solve (and check)."""
    if s.built is None:
        s.built = _build(problem, s)
    chk = s.checks.get(task_from)
    if chk is None:
        chk = s.checks[task_from] = check(problem, s.built[0], task_from=task_from)
    return s.built[0], s.built[1], chk


def _build(problem: Problem, s: _Solved):
    if s.sol is None:
        z = 0.0 * problem.p0
        arc = Cubic._from_state(problem.t0, problem.tf, problem.p0, problem.v0, z, z)
        return pc.Pieces(np.array([problem.t0, problem.tf]), arc.coeffs[None]), (arc,)
    return dual.build_pieces(problem.t0, problem.tf, problem.p0, problem.v0, s.f, s.sol.lam)


def _point_key(p: Point):
    return (p.kind, p.neighbour, round(p.time, 12), p.left)


def _multipliers(s: _Solved) -> list[float]:
    """Multiplier of every point (``inf`` for terminal points, 0 without a solve)."""
    out = []
    ib = ih = 0
    for p in s.points:
        if s.sol is None:
            out.append(0.0)
        elif p.kind in ("task", "speed", "control"):
            out.append(float(s.sol.mu[ib]))
            ib += 1
        elif p.kind == "safety":
            out.append(float(s.sol.nu[ih]))
            ih += 1
        else:  # terminal and knot points carry no multiplier
            out.append(np.inf)
    return out


def _warm_dict(s: _Solved) -> dict:
    return {_point_key(p): m for p, m in zip(s.points, _multipliers(s), strict=True)}


def _carried(warm: dict, old: Point, new: Point) -> dict:
    """``warm`` with the multiplier of point ``old`` carried over to ``new`` (the same
    point moved in time: its multiplier changes little, and starting it at zero costs the
    dual solve several Newton steps)."""
    m = warm.get(_point_key(old))
    if m is None:
        return warm
    return {**warm, _point_key(new): m}


def _warm_vectors(points, warm: dict | None):
    if not warm:
        return None, None
    mb = [warm.get(_point_key(p), 0.0) for p in points if p.kind in ("task", "speed", "control")]
    nh = [warm.get(_point_key(p), 0.0) for p in points if p.kind == "safety"]
    return np.array(mb, dtype=float), np.array(nh, dtype=float)


# -- the state at a point, from the representer responses ---------------------------------
def _state_at(problem: Problem, s: _Solved, t: float) -> tuple[np.ndarray, np.ndarray]:
    tau = np.array([t - problem.t0, t - problem.t0])
    if s.sol is None:
        return problem.p0 + problem.v0 * tau[0], problem.v0.copy()
    K = dual.responses(np.array([dual.POS, dual.VEL]), tau, s.f) @ s.sol.lam
    return problem.p0 + problem.v0 * tau[0] + K[0], problem.v0 + K[1]


def _residual(problem: Problem, s: _Solved, pt: Point) -> float:
    """Tangency residual at the point: ``> 0`` means the constraint still worsens after it."""
    p, v = _state_at(problem, s, pt.time)
    if pt.kind == "task":
        return float((p - problem.centre_at(pt.time)) @ (v - problem.centre_at(pt.time, 1)))
    if pt.kind == "safety":
        nb = problem.neighbours[pt.neighbour]
        return -float((p - pc.evaluate(nb, pt.time)) @ (v - pc.evaluate(nb, pt.time, 1)))
    if pt.kind == "speed":
        # d/dt |v|^2 = 2 v . u: use the mean of the one-sided controls.
        tau = np.array([pt.time - problem.t0] * 2)
        U = dual.control_rows(tau, np.array([True, False]), s.f) @ s.sol.lam
        return float(v @ (0.5 * (U[0] + U[1])))
    return 0.0


# -- constraint values along a plan (for the excursion heuristic) ---------------------------
def _constraint_values(problem: Problem, pieces: pc.Pieces, kind: str, j: int,
                       ts: np.ndarray) -> np.ndarray:
    """Signed constraint values at ``ts`` (``> 0`` violated), relative to their scale."""
    prm = problem.params
    if kind == "task":
        s = pc.values(pieces, ts) - pc.values(problem.centre, ts)
        return (np.sum(s * s, axis=1) - prm.D**2) / prm.D**2
    if kind == "safety":
        s = pc.values(pieces, ts) - pc.values(problem.neighbours[j], ts)
        return (4 * prm.R**2 - np.sum(s * s, axis=1)) / (4 * prm.R**2)
    if kind == "speed":
        v = pc.values(pieces, ts, 1)
        return (np.sum(v * v, axis=1) - prm.v_max**2) / prm.v_max**2
    u = pc.values(pieces, ts, 2)
    return (np.sum(u * u, axis=1) - prm.u_max**2) / prm.u_max**2


def _tangent_tol(problem: Problem, kind: str) -> float:
    """A residual below this means the point already sits on its tangency."""
    prm = problem.params
    scale = {"task": prm.D**2, "safety": 4 * prm.R**2}.get(kind)
    if scale is None:
        scale = prm.v_max**2 if kind == "speed" and prm.v_max else 1.0
    return TANGENT_RESIDUAL_RTOL * scale / problem.horizon


def _owner(problem: Problem, s: _Solved, pieces, mults, kind, j, t_star) -> int | None:
    """The active point of the same constraint whose tangency the violation reveals.

    That is the nearest active point of the constraint with no other one in between (a
    point at ``tf`` never moves: the horizon's end needs no tangency), whose
    tangency residual points towards the violation (``g`` still rises after it when the
    violation is later, falls before it when earlier), and with no clear dip of the
    constraint between the two (separate excursions need a point each).
    """
    points = s.points
    end = problem.tf - REFINE_TIME_RTOL * problem.horizon
    same = [k for k, p in enumerate(points)
            if p.kind == kind and p.neighbour == j and mults[k] > 0.0]
    if not same:
        return None
    k = min(same, key=lambda k: abs(points[k].time - t_star))
    if points[k].time >= end:  # a touch at the horizon's end needs no tangency: add a point
        return None
    lo, hi = sorted((points[k].time, t_star))
    if any(lo < points[i].time < hi for i in same if i != k):
        return None
    if hi - lo <= TOUCH_TIME_ATOL:
        return k
    r = _residual(problem, s, points[k])
    if np.sign(r) != np.sign(t_star - points[k].time) or abs(r) <= _tangent_tol(problem, kind):
        return None
    ts = np.linspace(lo, hi, DIP_SAMPLES)
    vals = _constraint_values(problem, pieces, kind, j, ts)
    return k if float(np.min(vals)) > -EXCURSION_DIP else None


def _side_normal(problem: Problem, pieces: pc.Pieces, t: float, j: int,
                 side: np.ndarray) -> np.ndarray:
    """The half-space normal for neighbour ``j`` at ``t``: from the neighbour to the plan at
    ``t`` (the disc's tangent there), kept on the side of ``side`` (a pass must not switch
    sides; where the plan at ``t`` lies across the neighbour, ``side`` itself)."""
    n = _normal(problem, pieces, t, j)
    return n if float(n @ side) > 0.0 else np.asarray(side, dtype=float)


def _moved(problem: Problem, pieces: pc.Pieces, points, k: int, t: float) -> list:
    """Points with point ``k`` moved to ``t`` (control points at its old time move along).

    A safety point moved in time is re-linearised at its new time against ``pieces`` (the
    plan it is moved from): a half-space keeps its meaning -- tangent to the ``2R`` disc
    where the plan passes -- only at the time it was linearised, and the same normal at a
    different time asks for a different, possibly absurd, pass (the boid directly beside
    the neighbour, long before the two come close)."""
    old = points[k].time
    out = list(points)
    p = points[k]
    if p.kind == "safety" and p.normal is not None:
        out[k] = replace(p, time=t, normal=_side_normal(problem, pieces, t, p.neighbour,
                                                        p.normal))
    else:
        out[k] = replace(p, time=t)
    for i, p in enumerate(points):
        if p.kind == "control" and abs(p.time - old) <= TOUCH_TIME_ATOL:
            out[i] = replace(p, time=t)
    return out


def _refine(problem: Problem, pieces: pc.Pieces, points, k: int, t_star: float, warm: dict,
            bounds: tuple[float, float], fa: float) -> list:
    """Move point ``k`` onto the tangency of its constraint (bracketed secant, Illinois);
    ``pieces`` is the current plan (a moved safety point is re-linearised on it)."""
    lo_b, hi_b = bounds

    def phi(t):
        pts = _moved(problem, pieces, points, k, t)
        s = _solve(problem, pts, _carried(warm, points[k], pts[k]))
        if s.sol is not None and (s.sol.infeasible or _multipliers(s)[k] <= 0.0):
            return np.nan, pts
        return _residual(problem, s, pts[k]), pts

    a = points[k].time
    pa = list(points)
    b = float(np.clip(t_star, lo_b, hi_b))
    fb, pb = phi(b)
    if np.isnan(fa) or np.isnan(fb):
        return pb if not np.isnan(fb) else _moved(problem, pieces, points, k, b)
    # Walk outwards until the residual changes sign (or a bound is hit).
    for _ in range(8):
        if np.sign(fa) != np.sign(fb):
            break
        step = b - a
        a, fa, pa = b, fb, pb
        b = float(np.clip(b + 1.5 * step, lo_b, hi_b))
        if b == a:
            return pa  # the tangency lies beyond the bound: the touch sits at the bound
        fb, pb = phi(b)
        if np.isnan(fb):
            return pa
    else:
        return pb
    side = 0
    tol = REFINE_TIME_RTOL * problem.horizon
    ftol = _tangent_tol(problem, points[k].kind)
    best = (abs(fb), pb) if abs(fb) <= abs(fa) else (abs(fa), pa)
    for _ in range(REFINE_ITER):
        if abs(b - a) <= tol or best[0] <= ftol:
            break
        c = (a * fb - b * fa) / (fb - fa) if fb != fa else 0.5 * (a + b)
        if not (min(a, b) < c < max(a, b)):
            c = 0.5 * (a + b)
        fc, pcs = phi(c)
        if np.isnan(fc):
            break
        if abs(fc) < best[0]:
            best = (abs(fc), pcs)
        if fc == 0.0:
            break
        if np.sign(fc) == np.sign(fb):
            b, fb = c, fc
            if side == -1:
                fa *= 0.5
            side = -1
        else:
            a, fa = c, fc
            if side == +1:
                fb *= 0.5
            side = +1
    return best[1]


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


def _unmet(problem: Problem, s: _Solved, pieces: pc.Pieces) -> bool:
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


def _normal(problem: Problem, pieces: pc.Pieces, t: float, j: int) -> np.ndarray:
    """Unit vector from neighbour ``j`` to the plan at ``t`` (a fixed perpendicular if equal)."""
    nb = problem.neighbours[j]
    d = pc.evaluate(pieces, t) - pc.evaluate(nb, t)
    n = float(np.linalg.norm(d))
    if n > 1e-9 * problem.params.R:
        return d / n
    rel = pc.evaluate(pieces, t, 1) - pc.evaluate(nb, t, 1)
    if problem.dim >= 2 and float(np.linalg.norm(rel)) > 0.0:
        perp = np.zeros_like(rel)
        perp[0], perp[1] = -rel[1], rel[0]
        return perp / np.linalg.norm(perp)
    e = np.zeros(problem.dim)
    e[-1] = 1.0
    return e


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


def _prune(s: _Solved) -> list:
    """Drop inactive points (keep terminal ones)."""
    m = _multipliers(s)
    return [p for p, mk in zip(s.points, m, strict=True)
            if mk > 0.0 or p.kind in TERMINAL_KINDS + ("knot",)]


def solve_points(problem: Problem, points: tuple[Point, ...]) -> TouchSet:
    """The plan through exactly ``points``: one finite problem solved (cold) and its plan
    checked exactly, with no exchange iteration (no point moved, added or dropped).

    The least work any plan over these points takes; ``feasible`` says whether they were
    enough. The points keep their times and (safety) normals; add
    :func:`terminal_points` for a fixed terminal state.
    """
    s = _solve(problem, list(points), None)
    pieces, arcs, chk = _built(problem, s, None)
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
    pass through the disc's middle (no bearing, :func:`_normal`) the two are the sides of the
    relative motion; for a neighbour closing in while sliding round the boid's side of the
    disc, the second keeps the boid on the side it starts on.
    """
    n = _normal(problem, pieces, t, j)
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
    s = _solve(problem, task, None)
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
    tol = SIDE_GAP_RTOL * (lb + _energy_scale(problem))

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
    s = _solve(problem, points, warm)
    for _ in range(TOUCH_MAX_ROUNDS):
        rounds += 1
        pieces, arcs, chk = _built(problem, s, task_from)
        if _unmet(problem, s, pieces):
            return _cheaper(best, TouchSet(pieces, arcs, s.energy, chk, tuple(s.points),
                                           False, False, False, True, rounds))
        viol = _violations(problem, chk, use_safety, use_task)
        warm = _warm_dict(s)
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
                moved = [replace(p, normal=_normal(problem, pieces, p.time, p.neighbour))
                         if p.kind == "safety" else p for p in active]
                s2 = _solve(problem, moved, warm)
                if s2.sol is not None and not s2.sol.infeasible and s2.energy < s.energy:
                    s = s2
                    continue
            return best
        mults = _multipliers(s)
        points = list(s.points)
        for kind, t, j in viol:
            if kind == "control" and not any(p.kind == "knot" for p in points):
                points = points + _control_knots(problem)
                continue
            lo = lo_task if kind == "task" else (problem.t0 if kind == "control" else lo_t)
            t = float(np.clip(t, lo, problem.tf))
            k = None if kind == "control" else _owner(problem, s, pieces, mults, kind, j, t)
            if k is not None and kind in ("task", "safety", "speed"):
                same = sorted(p.time for i, p in enumerate(points)
                              if p.kind == kind and p.neighbour == j and i != k)
                left = max([x for x in same if x < points[k].time], default=lo)
                right = min([x for x in same if x > points[k].time], default=problem.tf)
                bounds = (max(lo, left + TOUCH_TIME_ATOL), min(problem.tf, right -
                                                               TOUCH_TIME_ATOL))
                moved = _refine(problem, pieces, points, k, t, warm, bounds,
                                _residual(problem, s, points[k]))
                if abs(moved[k].time - points[k].time) > REFINE_TIME_RTOL * problem.horizon:
                    warm = _carried(warm, points[k], moved[k])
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
                    normal = (_normal(problem, pieces, t, j) if side is None else
                              _side_normal(problem, pieces, t, j, side))
            left = kind == "control" and _left_side(pieces, t)
            new = Point(kind, t, j, normal, left)
            if any(_point_key(p) == _point_key(new) for p in points):
                continue
            points = points + [new]
        if sum(p.kind in ("task", "safety", "speed") for p in points) > TOUCH_MAX_POINTS or \
                sum(p.kind == "safety" for p in points) > MAX_SAFETY_POINTS:
            s = _solve(problem, points, warm)
            break
        s = _solve(problem, points, warm)
    if not use_task:
        pieces, arcs, chk = _built(problem, s, task_from)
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


def _shrink(problem: Problem, s: _Solved, use_safety: bool, task_from, rounds) -> TouchSet:
    """Shrink the task radius (and widen the safety radius) until the plan over the points is
    feasible: the fallback for an optimum that slides along one of the circles."""
    pieces, arcs, chk = _built(problem, s, task_from)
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
    warm = _warm_dict(s)
    for _ in range(12):
        rounds += 1
        scale *= 1.0 - max(0.6 * _overshoot(problem, chk, use_safety), 1e-9)
        s = _solve(problem, s.points, warm, scale)
        pieces, arcs, chk = _built(problem, s, task_from)
        if s.sol is not None and s.sol.infeasible:
            break
        viol = _violations(problem, chk, use_safety)
        if not viol and _terminal_ok(problem, pieces):
            return TouchSet(pieces, arcs, s.energy, chk, tuple(s.points), True, False, True,
                            False, rounds)
        if any(v[0] not in ("task", "safety") for v in viol):
            break
        warm = _warm_dict(s)
    return TouchSet(pieces, arcs, s.energy, chk, tuple(s.points), False, False, True, False,
                    rounds)
