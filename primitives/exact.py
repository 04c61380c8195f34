"""Exact constraint checks along polynomial trajectories.

Every question the planner and the verification ask about motion along polynomial arcs --
when does the distance between two trajectories first cross a level, how close do they
come and when, how far does a boid stray outside its aggregation circle, how fast does it go
and how hard does it accelerate -- is answered on the merged breakpoints of the trajectories
involved, with real polynomial roots (:mod:`primitives.polynomial`), never by sampling.

The inputs are :class:`~primitives.trajectory.Trajectory` or single arcs whose motion is
polynomial (``polynomial_pieces()``); every tool takes an optional window ``[ta, tb]``
(default: the common interval) and returns times in absolute time.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from . import pieces as pc
from . import polynomial as poly
from .arcs import Arc
from .tolerances import break_tol
from .trajectory import Trajectory
from .validation import finite_scalar, interval, positive_scalar

__all__ = [
    "At",
    "pieces_on",
    "merged_pieces",
    "distance_polynomials",
    "first_distance_crossing",
    "distance_squared_extrema",
    "largest_violation",
    "speed_extrema",
    "control_extrema",
]


class At(NamedTuple):
    """A value and the (absolute) time at which it is taken."""

    value: float
    time: float


def _pieces(name: str, x) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(x, Trajectory | Arc):
        if not x.is_polynomial:
            raise ValueError(f"{name} must be polynomial in time, got a non-polynomial "
                             f"{type(x).__name__}")
        return x.polynomial_pieces()
    raise TypeError(f"{name} must be a Trajectory or an Arc, got {type(x).__name__}")


def _window(ta, tb, lo: float, hi: float) -> tuple[float, float]:
    ta = lo if ta is None else finite_scalar("ta", ta)
    tb = hi if tb is None else finite_scalar("tb", tb)
    ta, tb = interval(ta, tb, names=("ta", "tb")) if tb != ta else (ta, tb)
    tol = break_tol(lo, hi)
    if ta < lo - tol or tb > hi + tol:
        raise ValueError(f"[ta, tb] = [{ta!r}, {tb!r}] is not inside the common interval "
                         f"[{lo!r}, {hi!r}]")
    return max(ta, lo), min(tb, hi)


def pieces_on(x: Trajectory | Arc, ta: float | None = None, tb: float | None = None
              ) -> tuple[np.ndarray, np.ndarray]:
    """Polynomial pieces of ``x`` cut to ``[ta, tb]``: ``breaks (M+1,)``, ``coeffs (M, m+1, d)``.

    Coefficients are ascending in the local time of each piece (time since its break).
    """
    p = pc.Pieces(*_pieces("x", x))
    ta, tb = _window(ta, tb, p.t0, p.t1)
    b = pc.union_breaks(p.breaks, lo=ta, hi=tb)
    return b, pc.on_grid(p, b)


def merged_pieces(x: Trajectory | Arc, y: Trajectory | Arc, ta: float | None = None,
                  tb: float | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Both trajectories on the union of their breakpoints inside ``[ta, tb]``.

    Returns
    -------
    breaks : array, shape (M + 1,)
    cx, cy : array, shape (M, m + 1, d)
        Ascending local coefficients of ``x`` and ``y`` on each merged piece (zero-padded to
        a common degree).
    """
    bx, cx = _pieces("x", x)
    by, cy = _pieces("y", y)
    if cx.shape[2] != cy.shape[2]:
        raise ValueError(f"x and y must share one dimension, got {cx.shape[2]} and {cy.shape[2]}")
    lo, hi = max(bx[0], by[0]), min(bx[-1], by[-1])
    if not hi > lo:
        raise ValueError(f"x and y share no time interval: [{bx[0]!r}, {bx[-1]!r}] and "
                         f"[{by[0]!r}, {by[-1]!r}]")
    ta, tb = _window(ta, tb, float(lo), float(hi))
    return pc.merged(pc.Pieces(bx, cx), pc.Pieces(by, cy), ta, tb)


def distance_polynomials(x: Trajectory | Arc, y: Trajectory | Arc, ta: float | None = None,
                         tb: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``|x - y|^2`` per merged piece: ``breaks (M+1,)`` and scalar coefficients ``(M, 2m+1)``."""
    b, cx, cy = merged_pieces(x, y, ta, tb)
    return b, pc.sqnorm(cx - cy)


def first_distance_crossing(x: Trajectory | Arc, y: Trajectory | Arc, level: float, *,
                            above: bool = False, ta: float | None = None,
                            tb: float | None = None, atol: float = 0.0) -> float | None:
    """Earliest time in ``[ta, tb]`` at which ``|x - y|^2`` goes past ``level``.

    ``above=False`` (default) is the safety question -- first time the squared distance drops
    below ``level`` (e.g. ``4 R^2``); ``above=True`` is the task question -- first time it
    exceeds ``level`` (e.g. ``D^2`` with ``y`` the centre). Semantics as
    :func:`primitives.polynomial.first_crossing`; ``None`` if it never happens.
    """
    level = finite_scalar("level", level)
    b, f = distance_polynomials(x, y, ta, tb)
    for k in range(f.shape[0]):
        tau = poly.first_crossing(f[k], level, 0.0, b[k + 1] - b[k], above=above, atol=atol)
        if tau is not None:
            return float(b[k] + tau)
    return None


def _extrema_pieces(b: np.ndarray, f: np.ndarray) -> tuple[At, At]:
    best_lo, best_hi = At(np.inf, np.nan), At(-np.inf, np.nan)
    for k in range(f.shape[0]):
        (mn, tmn), (mx, tmx) = poly.extrema(f[k], 0.0, b[k + 1] - b[k])
        if mn < best_lo.value:
            best_lo = At(mn, float(b[k] + tmn))
        if mx > best_hi.value:
            best_hi = At(mx, float(b[k] + tmx))
    return best_lo, best_hi


def distance_squared_extrema(x: Trajectory | Arc, y: Trajectory | Arc, ta: float | None = None,
                             tb: float | None = None) -> tuple[At, At]:
    """Smallest and largest ``|x - y|^2`` on ``[ta, tb]`` and when: ``(At(min), At(max))``."""
    return _extrema_pieces(*distance_polynomials(x, y, ta, tb))


def largest_violation(x: Trajectory | Arc, centre: Trajectory | Arc, radius: float,
                      ta: float | None = None, tb: float | None = None) -> At:
    """Largest ``g(t) = |x(t) - c(t)|^2 - D^2`` on ``[ta, tb]`` and when (``> 0``: violated)."""
    radius = positive_scalar("radius", radius)
    _, hi = distance_squared_extrema(x, centre, ta, tb)
    return At(hi.value - radius * radius, hi.time)


def _norm_extrema(x, order: int, ta, tb) -> tuple[At, At]:
    b, c = pieces_on(x, ta, tb)
    lo, hi = _extrema_pieces(b, pc.sqnorm(pc.derivative(c, order)))
    return (At(float(np.sqrt(max(lo.value, 0.0))), lo.time),
            At(float(np.sqrt(max(hi.value, 0.0))), hi.time))


def speed_extrema(x: Trajectory | Arc, ta: float | None = None, tb: float | None = None
                  ) -> tuple[At, At]:
    """Smallest and largest speed ``|v|`` on ``[ta, tb]`` and when."""
    return _norm_extrema(x, 1, ta, tb)


def control_extrema(x: Trajectory | Arc, ta: float | None = None, tb: float | None = None
                    ) -> tuple[At, At]:
    """Smallest and largest ``|u|`` on ``[ta, tb]`` and when (one-sided limits at breaks)."""
    return _norm_extrema(x, 2, ta, tb)
