"""Closed-form Hamiltonian motion primitives of constraint-driven flocking.

The arcs of the paper's Problem 1 as exact, immutable, vectorised objects whose formulas
come from the SymPy derivations in :mod:`primitives.symbolic`; continuous piecewise
trajectories; the neighbourhood centre; the junction solves that stitch arcs together; and
the one piecewise-polynomial core every package uses (:mod:`primitives.pieces` for motion as
breakpoints and coefficients, :mod:`primitives.polynomial` for real roots, extrema and first
crossings, :mod:`primitives.bounds` for Bernstein bounds and batched exact extrema) on which
the continuous-time constraint checks of :mod:`primitives.exact` are built.
"""

from . import bounds, exact, junctions, kernels, pieces, polynomial, symbolic, tolerances
from .arcs import Arc, Coast, Cubic, PolynomialArc
from .batch import cubic_coefficients
from .exact import (
    At,
    control_extrema,
    distance_squared_extrema,
    first_distance_crossing,
    largest_violation,
    merged_pieces,
    speed_extrema,
)
from .junctions import (
    TerminalTouch,
    TrackingEntry,
    cubic_to_position,
    cubic_to_velocity,
    terminal_touch,
    tracking_entries,
)
from .saturated import Saturated
from .slack import SlackArc, slack_beta
from .tracking import SafetyTracking, TaskTracking
from .trajectory import Trajectory, mean_trajectory

__all__ = [
    "Arc",
    "At",
    "bounds",
    "Coast",
    "Cubic",
    "PolynomialArc",
    "SafetyTracking",
    "Saturated",
    "SlackArc",
    "TaskTracking",
    "TerminalTouch",
    "TrackingEntry",
    "Trajectory",
    "control_extrema",
    "cubic_coefficients",
    "cubic_to_position",
    "cubic_to_velocity",
    "distance_squared_extrema",
    "exact",
    "first_distance_crossing",
    "junctions",
    "kernels",
    "largest_violation",
    "mean_trajectory",
    "merged_pieces",
    "pieces",
    "polynomial",
    "slack_beta",
    "speed_extrema",
    "symbolic",
    "terminal_touch",
    "tolerances",
    "tracking_entries",
]
