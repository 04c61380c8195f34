"""The finite problem of the touch-set method: Problem 1 imposed at finitely many points.

The points become linear functionals of the control (:mod:`planner.dual`): the rows of one
finite problem, its dual solve (cached per problem and warm-started from a previous solve),
the plan it gives (a chain of cubics), its multipliers, and the state and tangency residual
at a point from the representer responses without building the plan.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from planner import dual
from planner.feasibility import check
from planner.plans import ConstraintSummary
from planner.points import Point
from planner.problem import Problem
from planner.tolerances import (
    TOUCH_MARGIN,
)
from primitives import pieces as pc
from primitives.arcs import Cubic

__all__ = ["Solved", "solve", "built", "multipliers", "carried", "warm_dict", "point_key",
           "energy_scale", "residual"]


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

def energy_scale(problem: Problem) -> float:
    """``(D + |v0 - c'(t0)| T)^2 / T^3``: the energy of moving by about the radius."""
    T = problem.horizon
    w = problem.v0 - problem.centre.coeffs[0, 1]
    return (problem.params.D + float(np.sqrt(w @ w)) * T) ** 2 / T**3

@dataclass(slots=True)
class Solved:
    """One finite problem solved; ``built`` and ``checks`` keep its plan and the plan's
    checks (by ``task_from``) once made (:func:`built`)."""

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

def solve(problem: Problem, points: Sequence[Point], warm: dict | None,
          radius_scale: float = 1.0) -> Solved:
    mu0, nu0 = _warm_vectors(points, warm)
    memo = _solved_memo(problem)
    key = _solve_key(points, mu0, nu0, radius_scale)
    s = memo.get(key)
    if s is not None:
        return s
    f, where = _functionals(problem, points)
    if f.n == 0:
        s = Solved(list(points), f, None, 0.0)
    else:
        G = dual.gram(f)
        rows = _rows(problem, points, f, where, G, radius_scale)
        sol = dual.solve(G, rows, mu0, nu0, energy_scale(problem))
        s = Solved(list(points), f, sol, sol.energy)
    memo[key] = s
    return s

def built(problem: Problem, s: Solved, task_from: float | None
          ) -> tuple[pc.Pieces, tuple[Cubic, ...], ConstraintSummary]:
    """``(pieces, arcs, check)`` of the plan of ``s``, made once per solve (and check)."""
    if s.built is None:
        s.built = _build(problem, s)
    chk = s.checks.get(task_from)
    if chk is None:
        chk = s.checks[task_from] = check(problem, s.built[0], task_from=task_from)
    return s.built[0], s.built[1], chk

def _build(problem: Problem, s: Solved):
    if s.sol is None:
        z = 0.0 * problem.p0
        arc = Cubic._from_state(problem.t0, problem.tf, problem.p0, problem.v0, z, z)
        return pc.Pieces(np.array([problem.t0, problem.tf]), arc.coeffs[None]), (arc,)
    return dual.build_pieces(problem.t0, problem.tf, problem.p0, problem.v0, s.f, s.sol.lam)

def point_key(p: Point) -> tuple:
    return (p.kind, p.neighbour, round(p.time, 12), p.left)

def multipliers(s: Solved) -> list[float]:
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

def warm_dict(s: Solved) -> dict:
    return {point_key(p): m for p, m in zip(s.points, multipliers(s), strict=True)}

def carried(warm: dict, old: Point, new: Point) -> dict:
    """``warm`` with the multiplier of point ``old`` carried over to ``new`` (the same
    point moved in time: its multiplier changes little, and starting it at zero costs the
    dual solve several Newton steps)."""
    m = warm.get(point_key(old))
    if m is None:
        return warm
    return {**warm, point_key(new): m}

def _warm_vectors(points, warm: dict | None):
    if not warm:
        return None, None
    mb = [warm.get(point_key(p), 0.0) for p in points if p.kind in ("task", "speed", "control")]
    nh = [warm.get(point_key(p), 0.0) for p in points if p.kind == "safety"]
    return np.array(mb, dtype=float), np.array(nh, dtype=float)

# -- the state at a point, from the representer responses ---------------------------------
def _state_at(problem: Problem, s: Solved, t: float) -> tuple[np.ndarray, np.ndarray]:
    tau = np.array([t - problem.t0, t - problem.t0])
    if s.sol is None:
        return problem.p0 + problem.v0 * tau[0], problem.v0.copy()
    K = dual.responses(np.array([dual.POS, dual.VEL]), tau, s.f) @ s.sol.lam
    return problem.p0 + problem.v0 * tau[0] + K[0], problem.v0 + K[1]

def residual(problem: Problem, s: Solved, pt: Point) -> float:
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
