"""Local search over a touch-set plan's safety points: drop one, run the exchange again.

The exchange iteration (:mod:`planner.touchset`) adds a safety point where the current
iterate cuts deepest into a neighbour's ``2R`` disc, with the half-space tangent where the
iterate is at that time. The first iterate is the coast, which may pass right through a
disc, so the first half-spaces can ask for a detour that the optimum does not make: it
touches that neighbour later (often at the horizon's end), or passes between two other
neighbours. Re-linearising the half-spaces at the touch moves them only locally, and a
point with a positive multiplier is never dropped, so the iteration ends in a plan that
is feasible and a local optimum of its own active set, but can cost several times the
optimum, which the same exchange reaches when started from the optimum's touch points (the
gaps measured on the flock's hardest replans are in ``docs/replan_optimality.md``).

:func:`drop_search` is the standard remedy, a descent over active sets: from the plan's
touch points, each safety point in turn is removed, and the exchange iteration is run
again from the others, every neighbour of the plan kept on its side (no side search); the
neighbour whose point was removed is touched again, on the same side, wherever the new
iterate violates it. The search therefore stays among plans that pass every neighbour as
the given plan does (a warm start's hinted sides hold), and moves only the touches.
The cheapest exactly-feasible result replaces the plan when it saves more than
:data:`~planner.tolerances.DROP_RTOL`, and the search repeats from it, for at most
:data:`~planner.tolerances.DROP_PASSES` passes. Every result goes through the same
exact check as any candidate, so the search changes the energy of a plan, never its
feasibility.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from planner.points import SEED_KINDS, Point, TouchSet
from planner.problem import Problem
from planner.tolerances import DROP_PASSES, DROP_RTOL
from planner.touchset import plan_touch_set

__all__ = ["drop_search", "seed_normals"]


def seed_normals(points: Iterable[Point]) -> dict[int, np.ndarray] | None:
    """The pass side of every neighbour with a safety point among ``points``: the normal of
    its first point (``None`` when there is none)."""
    normals: dict[int, np.ndarray] = {}
    for p in points:
        if p.kind == "safety":
            normals.setdefault(p.neighbour, p.normal)
    return normals or None


def drop_search(problem: Problem, points: tuple[Point, ...], energy: float,
                initial: tuple[Point, ...] = (), *, passes: int = DROP_PASSES
                ) -> TouchSet | None:
    """A cheaper feasible touch-set plan found by dropping safety points, or ``None``.

    Parameters
    ----------
    problem : Problem
    points : tuple of Point
        The touch points of a feasible plan (its ``touch_points``).
    energy : float
        That plan's energy.
    initial : tuple of Point
        The points every exchange starts from (a fixed terminal condition).
    passes : int
        Improvements made at most (each tries every safety point of the current plan).
        The pass side of each neighbour is the normal of its first safety point among
        ``points`` (:func:`seed_normals`), for every attempt.

    Returns
    -------
    TouchSet or None
        The cheapest feasible plan found, when it is cheaper than ``energy`` by more than
        ``DROP_RTOL`` of it (and of each plan it improved on); ``None`` otherwise.
    """
    seed = tuple(p for p in points if p.kind in SEED_KINDS)
    best: TouchSet | None = None
    for _ in range(passes):
        safety = [k for k, p in enumerate(seed) if p.kind == "safety"]
        sides = seed_normals(seed)
        found: TouchSet | None = None
        for k in safety:
            rest = seed[:k] + seed[k + 1:]
            ts = plan_touch_set(problem, initial + rest, normals=sides,
                                sides=False)
            if ts.feasible and ts.energy < energy * (1.0 - DROP_RTOL) and (
                    found is None or ts.energy < found.energy):
                found = ts
        if found is None:
            break
        best, energy = found, found.energy
        seed = tuple(p for p in found.points if p.kind in SEED_KINDS)
    return best
