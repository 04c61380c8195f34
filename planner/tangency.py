"""Moving a touch point onto the tangency of its constraint.

At the largest violation of a constraint the touch-set method either adds a point or, when
the violation lies in the same excursion as an active point of that constraint, moves that
point onto the tangency (``g' = 0`` for the task, ``d/dt |p - p_j|^2 = 0`` for safety) by a
bracketed secant (Illinois) iteration on the residual of :mod:`planner.finite`. This module
holds the constraint values along a plan, the excursion test, the pass-side normals and the
refinement.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from planner.finite import Solved, carried, multipliers, residual, solve
from planner.points import Point
from planner.problem import Problem
from planner.tolerances import (
    DIP_SAMPLES,
    EXCURSION_DIP,
    REFINE_ITER,
    REFINE_TIME_RTOL,
    TANGENT_RESIDUAL_RTOL,
    TOUCH_TIME_ATOL,
)
from primitives import pieces as pc

__all__ = ["bearing", "side_normal", "owner", "refine"]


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

def owner(problem: Problem, s: Solved, pieces: pc.Pieces, mults: Sequence[float], kind: str,
          j: int, t_star: float) -> int | None:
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
    r = residual(problem, s, points[k])
    if np.sign(r) != np.sign(t_star - points[k].time) or abs(r) <= _tangent_tol(problem, kind):
        return None
    ts = np.linspace(lo, hi, DIP_SAMPLES)
    vals = _constraint_values(problem, pieces, kind, j, ts)
    return k if float(np.min(vals)) > -EXCURSION_DIP else None

def side_normal(problem: Problem, pieces: pc.Pieces, t: float, j: int,
                 side: np.ndarray) -> np.ndarray:
    """The half-space normal for neighbour ``j`` at ``t``: from the neighbour to the plan at
    ``t`` (the disc's tangent there), kept on the side of ``side`` (a pass must not switch
    sides; where the plan at ``t`` lies across the neighbour, ``side`` itself)."""
    n = bearing(problem, pieces, t, j)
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
        out[k] = replace(p, time=t, normal=side_normal(problem, pieces, t, p.neighbour,
                                                        p.normal))
    else:
        out[k] = replace(p, time=t)
    for i, p in enumerate(points):
        if p.kind == "control" and abs(p.time - old) <= TOUCH_TIME_ATOL:
            out[i] = replace(p, time=t)
    return out

def refine(problem: Problem, pieces: pc.Pieces, points: Sequence[Point], k: int, t_star: float,
           warm: dict, bounds: tuple[float, float], fa: float) -> list:
    """Move point ``k`` onto the tangency of its constraint (bracketed secant, Illinois);
    ``pieces`` is the current plan (a moved safety point is re-linearised on it)."""
    lo_b, hi_b = bounds

    def phi(t):
        pts = _moved(problem, pieces, points, k, t)
        s = solve(problem, pts, carried(warm, points[k], pts[k]))
        if s.sol is not None and (s.sol.infeasible or multipliers(s)[k] <= 0.0):
            return np.nan, pts
        return residual(problem, s, pts[k]), pts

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

def bearing(problem: Problem, pieces: pc.Pieces, t: float, j: int) -> np.ndarray:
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
