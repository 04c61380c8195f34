"""Candidate plans built from the paper's primitives.

Each function returns :class:`Candidate` objects -- a sequence of arcs over the whole
horizon with its exact energy and its polynomial pieces -- or nothing when the structure
does not apply. None of them is checked here; :mod:`planner.hybrid` checks every candidate
exactly (:func:`planner.feasibility.check`) and keeps the cheapest feasible one.

* :func:`coast` -- ``u = 0`` over the horizon (the optimum whenever it is feasible);
* :func:`terminal_touch` -- the horizon ends first: one cubic that ends on the task circle
  with ``u(tf) = 0`` (closed form :func:`primitives.symbolic.terminal_touch`);
* :func:`boundary_bvp` -- a fixed terminal state: the two-point cubic
  (:meth:`primitives.arcs.Cubic.between`);
* :func:`tracking` -- cubic -> task-tracking (``u = c''``, ``s`` fixed on the circle of
  radius ``D``) or cubic -> safety-tracking against a neighbour (``u = u_j``, at ``2R``), with
  the junction times from :func:`primitives.junctions.tracking_entries` (polynomial roots),
  and, for a fixed terminal state, a final two-point cubic leaving the tracking arc.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.problem import Problem
from primitives import kernels
from primitives import pieces as pc
from primitives.arcs import Arc, Coast, Cubic, PolynomialArc
from primitives.junctions import tracking_entries
from primitives.tracking import SafetyTracking, TaskTracking
from primitives.trajectory import Trajectory

__all__ = ["Candidate", "coast", "coast_end_offset", "terminal_touch", "boundary_bvp",
           "tracking"]


@dataclass(frozen=True, slots=True)
class Candidate:
    """A candidate plan.

    Attributes
    ----------
    structure : str
        Name of the arc structure, e.g. ``"coast"``, ``"cubic>task-tracking"``.
    arcs : tuple of Arc
    pieces : Pieces
        The plan's polynomial pieces on ``[t0, tf]``.
    energy : float
        Exact ``1/2 integral |u|^2``.
    relaxation : bool
        The candidate is the optimum of a relaxation of Problem 1 (so, if feasible, the
        global optimum).
    points : tuple of planner.points.Point
        The active touch points of a touch-set candidate (empty for the others).
    """

    structure: str
    arcs: tuple[Arc, ...]
    pieces: pc.Pieces
    energy: float
    relaxation: bool = False
    points: tuple = ()

    def trajectory(self) -> Trajectory:
        return Trajectory(self.arcs, _check=False)


def _cubic_pieces(arc: Cubic) -> pc.Pieces:
    return pc.Pieces(np.array([arc.t0, arc.t1]), arc.coeffs[None])


def coast(problem: Problem) -> Candidate:
    """Coasting over the whole horizon."""
    arc = Coast._fast(problem.t0, problem.tf, problem.p0, problem.v0)
    return Candidate("coast", (arc,), _cubic_pieces(arc), 0.0, True)


def coast_end_offset(problem: Problem) -> np.ndarray:
    """``W = p0 + v0 T - c(tf)``: where the coast ends relative to the centre, shape (d,)."""
    T = problem.horizon
    c = pc.evaluate_list(problem.centre, problem.tf)
    return np.array([p + v * T - x for p, v, x in zip(problem.p0.tolist(), problem.v0.tolist(),
                                                      c, strict=True)])


def terminal_touch(problem: Problem, offset: np.ndarray | None = None) -> Candidate | None:
    """The cubic ending on the task circle at ``tf`` with ``u(tf) = 0`` (``None`` if the
    coast ends inside the circle or exactly at the centre); ``offset`` is
    :func:`coast_end_offset` when the caller has it."""
    T = problem.horizon
    W = coast_end_offset(problem) if offset is None else offset
    Wn = math.sqrt(float(W @ W))
    D = problem.params.D
    if Wn <= D or Wn == 0.0:
        return None
    f = kernels.terminal_touch_scalar()
    ab = [f(T, w, Wn, D)[:2] for w in W.tolist()]
    arc = Cubic._from_state(problem.t0, problem.tf, problem.p0, problem.v0,
                            [b for _, b in ab], [a for a, _ in ab])
    return Candidate("terminal-touch", (arc,), _cubic_pieces(arc), arc.energy(), True)


def boundary_bvp(problem: Problem) -> Candidate:
    """The unconstrained optimum to the fixed terminal condition: the two-point cubic to a
    terminal state, or the constant control to a terminal velocity with the position free
    (:func:`primitives.symbolic.free_position_fixed_velocity`)."""
    arc = _to_terminal(problem.t0, problem.tf, problem.p0, problem.v0, problem.terminal)
    name = "cubic" if problem.terminal[0] is not None else "constant-control"
    return Candidate(name, (arc,), _cubic_pieces(arc), arc.energy(), True)


def _to_terminal(t0: float, tf: float, p0, v0, terminal) -> Cubic:
    """The unconstrained arc from ``(p0, v0)`` at ``t0`` to ``terminal`` at ``tf``."""
    pf, vf = terminal
    T = tf - t0
    if pf is None:
        a, b = kernels.free_position_fixed_velocity()(T, vf - v0)
    else:
        a, b = kernels.cubic_bvp()(T, pf - p0 - v0 * T, vf - v0)
    z = np.zeros_like(np.asarray(v0, float))
    return Cubic._from_state(t0, tf, p0, v0, z + np.asarray(b, float), z + np.asarray(a, float))


def _ref_trajectory(p: pc.Pieces) -> Trajectory:
    arcs = [PolynomialArc._make(p.breaks[k], p.breaks[k + 1], p.coeffs[k])
            for k in range(p.coeffs.shape[0])]
    return Trajectory(arcs, _check=False)


def tracking(problem: Problem, *, safety_with: int | None = None,
             max_exit_times: int = 6) -> list[Candidate]:
    """Cubic -> tracking-arc candidates (every junction root in the horizon).

    Parameters
    ----------
    problem : Problem
    safety_with : int, optional
        Track neighbour ``safety_with`` at ``2R`` (safety tracking); by default track the
        centre at ``D`` (task tracking).
    max_exit_times : int
        With a fixed terminal state, how many exit times of the tracking arc are tried for
        the final two-point cubic.
    """
    prm = problem.params
    if safety_with is None:
        ref_pieces, radius, cls = problem.centre, prm.D, TaskTracking
        label = "task-tracking"
    else:
        ref_pieces, radius, cls = problem.neighbours[safety_with], 2.0 * prm.R, SafetyTracking
        label = "safety-tracking"
    ref = _ref_trajectory(ref_pieces)
    T = problem.horizon
    out: list[Candidate] = []
    tol = 1e-9 * (1.0 + T)
    for entry in tracking_entries(problem.t0, problem.p0, problem.v0, ref, radius, T):
        t1 = entry.time
        cubic = entry.cubic
        if problem.terminal is None:
            if t1 >= problem.tf - tol:
                arcs: tuple[Arc, ...] = (cubic,)
            else:
                trk = cls._make(t1, problem.tf, ref.restrict(t1, problem.tf), entry.offset)
                arcs = (cubic, trk)
            out.append(_candidate(problem, f"cubic>{label}", arcs, safety_with))
            continue
        # Fixed terminal condition: leave the tracking arc at t2 with its unconstrained arc.
        for t2 in np.linspace(t1, problem.tf, max_exit_times + 2)[1:-1]:
            if t2 - t1 <= tol or problem.tf - t2 <= tol:
                continue
            trk = cls._make(t1, t2, ref.restrict(t1, t2), entry.offset)
            p2 = pc.evaluate(ref_pieces, t2) + entry.offset
            v2 = pc.evaluate(ref_pieces, t2, 1)
            last = _to_terminal(t2, problem.tf, p2, v2, problem.terminal)
            out.append(_candidate(problem, f"cubic>{label}>cubic", (cubic, trk, last),
                                  safety_with))
    return out


def _candidate(problem: Problem, name: str, arcs, safety_with) -> Candidate:
    breaks, coeffs = [np.array([arcs[0].t0])], []
    for a in arcs:
        if isinstance(a, Cubic):
            breaks.append(np.array([a.t1]))
            coeffs.append(a.coeffs[None])
            continue
        ref = problem.centre if safety_with is None else problem.neighbours[safety_with]
        cut = pc.from_polynomials(ref.breaks, ref.coeffs, a.t0, a.t1)
        c = cut.coeffs.copy()
        c[:, 0] += a.offset
        breaks.append(cut.breaks[1:])
        coeffs.append(c)
    m1 = max(c.shape[1] for c in coeffs)
    pieces = pc.Pieces(np.concatenate(breaks),
                       np.concatenate([pc.pad_degree(c, m1) for c in coeffs]))
    energy = float(sum(a.energy() for a in arcs))
    return Candidate(name, tuple(arcs), pieces, energy, False)
