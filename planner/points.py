"""Touch points and touch-set plans: the records the touch-set method works on.

A :class:`Point` is one place where a constraint of Problem 1 is imposed (the task circle, a
neighbour's disc, the speed or control limit, a terminal state); a :class:`TouchSet` is the
plan through a set of them with its exact check (:mod:`planner.touchset`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.plans import ConstraintSummary
from primitives import pieces as pc
from primitives.arcs import Cubic

__all__ = ["SEED_KINDS", "TERMINAL_KINDS", "Point", "TouchSet"]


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
