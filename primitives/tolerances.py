"""Named numerical tolerances used across the library.

Every check that compares floating-point results accepts ``atol``/``rtol`` arguments whose
defaults come from here, so there is one place to read (and change) what "equal",
"on the boundary" and "feasible" mean numerically.
"""

from __future__ import annotations

__all__ = [
    "TIME_ATOL",
    "BREAK_RTOL",
    "instant_tol",
    "break_tol",
    "TRIM_RTOL",
    "ROOT_PAD_RTOL",
    "ROOT_POLISH_RTOL",
    "ROOT_MOVE_RTOL",
    "BERNSTEIN_END_RTOL",
    "ROOT_IMAG_RTOL",
    "ROOT_NEAR_REAL_RTOL",
    "ROOT_RESIDUAL_RTOL",
    "CONTINUITY_ATOL",
    "CONTINUITY_RTOL",
    "FEASIBILITY_ATOL",
    "ENERGY_RTOL",
    "JUNCTION_FLAT_RTOL",
    "JUNCTION_MERGE_RTOL",
]

#: Two times ``s, t`` with ``|s - t| <= TIME_ATOL * (1 + |s| + |t|)`` are the same instant
#: (the rounding of sums of times): :func:`instant_tol`.
TIME_ATOL: float = 1e-12

#: Breakpoints and window ends given by callers carry more rounding than one sum (they are
#: computed from junction roots, predictions cut at replan times, ...): two of them closer
#: than ``BREAK_RTOL * (1 + |t0| + |tf|)`` on an interval ``[t0, tf]`` are one breakpoint, a
#: piece shorter than that is merged into its neighbour, and a time that far outside an
#: interval is taken as its end (:func:`break_tol`).
BREAK_RTOL: float = 1e3 * TIME_ATOL

#: A polynomial's leading coefficients below ``TRIM_RTOL`` times its largest coefficient are
#: rounding noise: they are dropped before its roots are found (the effective degree).
TRIM_RTOL: float = 1e-14

#: A polynomial root whose imaginary part is below ``ROOT_IMAG_RTOL * (1 + |root|)`` is real.
ROOT_IMAG_RTOL: float = 1e-7

#: A root with a larger imaginary part, but below ``ROOT_NEAR_REAL_RTOL * (1 + |root|)``, is
#: a candidate multiple real root (double roots split into ``x +- i*O(sqrt(eps))``) ...
ROOT_NEAR_REAL_RTOL: float = 1e-4

#: ... kept when the polynomial at its real part is below this times the size of its terms.
ROOT_RESIDUAL_RTOL: float = 1e-11

#: A root found up to ``ROOT_PAD_RTOL * (1 + |hi - lo|)`` outside ``[lo, hi]`` is on the
#: interval (clipped to its end); Bernstein root exclusion widens the interval as much.
ROOT_PAD_RTOL: float = 1e-12

#: A Newton polish step moves a root by at most ``ROOT_POLISH_RTOL * (1 + |x|)`` (a polish,
#: never a jump to another root) ...
ROOT_POLISH_RTOL: float = 1e-4

#: ... and moving a near-real pair to its critical point by at most ``ROOT_MOVE_RTOL * (1 + |x|)``.
ROOT_MOVE_RTOL: float = 1e-3

#: A row's Bernstein bound within ``BERNSTEIN_END_RTOL * (1 + max |b|)`` of its larger end
#: value is that end value (the maximum is at the end; no root is needed).
BERNSTEIN_END_RTOL: float = 1e-13

#: Position/velocity mismatch allowed where two arcs of a trajectory meet.
CONTINUITY_ATOL: float = 1e-8
CONTINUITY_RTOL: float = 1e-8

#: A constraint value up to this (in the constraint's own units, e.g. m^2) counts as satisfied.
FEASIBILITY_ATOL: float = 1e-7

#: Relative tolerance used when two exact energies are compared.
ENERGY_RTOL: float = 1e-9

#: A junction polynomial whose coefficients are all below this times its scale vanishes
#: identically (the boid already rides the reference at the junction radius).
JUNCTION_FLAT_RTOL: float = 1e-12

#: Two junction roots closer than this (relative to ``1 + T``) are one junction (the two
#: halves of a polished double root).
JUNCTION_MERGE_RTOL: float = 1e-7


def instant_tol(*times: float) -> float:
    """Tolerance below which times near ``times`` are one instant,
    ``TIME_ATOL * (1 + sum |t|)``."""
    return TIME_ATOL * (1.0 + sum(abs(t) for t in times))


def break_tol(*times: float) -> float:
    """Tolerance below which breakpoints near ``times`` are one, and by which a time may
    fall outside an interval and still be its end, ``BREAK_RTOL * (1 + sum |t|)``."""
    return BREAK_RTOL * (1.0 + sum(abs(t) for t in times))
