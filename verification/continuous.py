"""Continuous-time constraint checks on piecewise-polynomial plans, with a shapely cross-check.

The exact side is built on :mod:`primitives.exact`: every value here is an extremum or a
crossing of a polynomial found from real roots, with the time at which it happens. What this
module adds is what the claims need on top of it:

* distances to a whole flock (:func:`closest_approach`), the safety verdict of a plan
  (:func:`safety_margin`);
* the task constraint against a *switched* centre -- a centre that jumps at neighbourhood
  switches and so is no single continuous trajectory (:class:`CentreSegment`,
  :func:`largest_g`);
* one-sided values of ``g`` and ``g'`` at an instant (:func:`g_and_rate`);
* an independent geometric estimate with shapely (:func:`shapely_min_distance`,
  :func:`shapely_max_offset`): the relative motion sampled into a polyline, its distance
  from the origin (a point buffered into a disc), together with the chord-error bound
  ``h**2 / 8 * max|r''|`` within which the two must agree. Tests use it as the cross-check.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import shapely

from primitives import exact as pex
from primitives import polynomial as poly
from primitives.trajectory import Trajectory

__all__ = [
    "At",
    "min_distance",
    "closest_approach",
    "safety_margin",
    "CentreSegment",
    "largest_g",
    "g_and_rate",
    "relative_motion",
    "ShapelyEstimate",
    "shapely_min_distance",
    "shapely_max_offset",
]

At = pex.At


def min_distance(a: Trajectory, b: Trajectory, ta: float | None = None,
                 tb: float | None = None) -> At:
    """Smallest ``|a(t) - b(t)|`` on ``[ta, tb]`` (default: the common interval) and when."""
    lo, _ = pex.distance_squared_extrema(a, b, ta, tb)
    return At(float(np.sqrt(max(lo.value, 0.0))), lo.time)


def closest_approach(plan: Trajectory, others: Sequence[Trajectory], ta: float | None = None,
                     tb: float | None = None) -> tuple[At, int]:
    """Smallest distance from ``plan`` to any of ``others`` and when, with the index.

    Returns ``(At(inf, nan), -1)`` when ``others`` is empty.
    """
    best, who = At(np.inf, np.nan), -1
    for j, other in enumerate(others):
        d = min_distance(plan, other, ta, tb)
        if d.value < best.value:
            best, who = d, j
    return best, who


def safety_margin(plan: Trajectory, others: Sequence[Trajectory], R: float,
                  ta: float | None = None, tb: float | None = None) -> tuple[float, float, int]:
    """Smallest ``|p - p_j|^2 - 4 R^2`` along ``plan`` over every other boid, exactly.

    Returns
    -------
    margin : float
        ``>= -planner.tolerances.SAFETY_ATOL`` means safe.
    time : float
        When the smallest value is taken.
    index : int
        Which of ``others`` (``-1`` if there are none).
    """
    best, t_best, who = np.inf, np.nan, -1
    for j, other in enumerate(others):
        lo, _ = pex.distance_squared_extrema(plan, other, ta, tb)
        if lo.value - 4.0 * R * R < best:
            best, t_best, who = lo.value - 4.0 * R * R, lo.time, j
    return float(best), float(t_best), who


@dataclass(frozen=True, slots=True)
class CentreSegment:
    """The neighbourhood centre on ``[ta, tb]`` between two switches: one polynomial motion."""

    ta: float
    tb: float
    centre: Trajectory


def largest_g(p: Trajectory, segments: Sequence[CentreSegment], D: float) -> At:
    """Largest ``g = |p - c|^2 - D^2`` along ``p`` against a (possibly switched) centre."""
    best = At(-np.inf, np.nan)
    for seg in segments:
        if seg.tb <= seg.ta:
            continue
        g = pex.largest_violation(p, seg.centre, D, seg.ta, seg.tb)
        if g.value > best.value:
            best = g
    return best


def g_and_rate(p: Trajectory, centre: Trajectory, D: float, t: float) -> tuple[float, float]:
    """``g(t)`` and ``g'(t) = 2 s . s'`` with ``s = p - c`` evaluated on the given centre."""
    s = p.position(t) - centre.position(t)
    ds = p.velocity(t) - centre.velocity(t)
    return float(s @ s - D * D), float(2.0 * s @ ds)


def relative_motion(a: Trajectory, b: Trajectory, ta: float | None = None,
                    tb: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Pieces of ``a - b`` on the merged breakpoints: ``breaks (M+1,)``, ``coeffs (M, m+1, d)``."""
    breaks, ca, cb = pex.merged_pieces(a, b, ta, tb)
    return breaks, ca - cb


@dataclass(frozen=True, slots=True)
class ShapelyEstimate:
    """A sampled geometric estimate and the bound within which it must match the exact value.

    Attributes
    ----------
    value : float
        The shapely distance (min) or offset (max).
    vertex_value : float
        The same quantity over the sample points only (points on the true curve).
    chord_bound : float
        ``h**2 / 8 * max|r''|``: the polyline is within this of the true curve.
    """

    value: float
    vertex_value: float
    chord_bound: float


def _sample(a: Trajectory, b: Trajectory, samples: int, ta, tb):
    breaks, coeffs = relative_motion(a, b, ta, tb)
    pts, acc, h_max = [], 0.0, 0.0
    for k in range(coeffs.shape[0]):
        h = breaks[k + 1] - breaks[k]
        n = max(2, int(np.ceil(samples * h / max(breaks[-1] - breaks[0], 1e-300))) + 1)
        tau = np.linspace(0.0, h, n)
        pts.append(poly.polyval(coeffs[k], tau))
        (_, _), (amax, _) = poly.norm_extrema(poly.polyder(coeffs[k], 2), 0.0, h)
        acc = max(acc, amax)
        h_max = max(h_max, h / (n - 1))
    xy = np.concatenate(pts)
    return xy, h_max * h_max / 8.0 * acc


def shapely_min_distance(a: Trajectory, b: Trajectory, *, samples: int = 2000,
                         ta: float | None = None, tb: float | None = None) -> ShapelyEstimate:
    """Smallest ``|a - b|`` from shapely: distance of the origin to the sampled relative path."""
    xy, bound = _sample(a, b, samples, ta, tb)
    if xy.shape[1] != 2:
        raise ValueError(f"the shapely cross-check is planar, got dimension {xy.shape[1]}")
    line = shapely.LineString(xy)
    origin = shapely.Point(0.0, 0.0)
    vert = float(np.min(np.linalg.norm(xy, axis=1)))
    return ShapelyEstimate(float(shapely.distance(origin, line)), vert, bound)


def shapely_max_offset(p: Trajectory, centre: Trajectory, *, samples: int = 2000,
                       ta: float | None = None, tb: float | None = None) -> ShapelyEstimate:
    """Largest ``|p - c|`` from shapely: Hausdorff distance of the origin to the sampled path.

    ``disc.contains(path)`` with ``disc = origin.buffer(D)`` is then ``value <= D``.
    """
    xy, bound = _sample(p, centre, samples, ta, tb)
    if xy.shape[1] != 2:
        raise ValueError(f"the shapely cross-check is planar, got dimension {xy.shape[1]}")
    line = shapely.LineString(xy)
    origin = shapely.Point(0.0, 0.0)
    vert = float(np.max(np.linalg.norm(xy, axis=1)))
    return ShapelyEstimate(float(shapely.hausdorff_distance(origin, line)), vert, bound)

