"""The task constraint, connectivity, energy and size of a flock, and every metric at once
(:func:`compute_metrics`). Only :func:`flock_radius` (shapely) assumes the plane.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from planner.flock.neighbourhoods import largest_component_size, neighbourhood_centres
from primitives import pieces as pc
from primitives import polynomial as poly
from primitives.tolerances import FEASIBILITY_ATOL
from primitives.validation import finite_array, nonnegative_scalar, points, positive_scalar

from .alignment import (
    _scalar_or_series,
    nearest_distance,
    polarization,
    speed_spread,
    velocity_correlation,
    velocity_dispersion,
)
from .contacts import CONTACT_ATOL, _motions, exact_contacts

__all__ = ["task_constraint", "task_violation", "connectivity", "energy_per_boid",
           "cumulative_energy", "flock_radius", "compute_metrics"]


def task_constraint(positions: ArrayLike, neighbours: ArrayLike, D: float) -> np.ndarray:
    """Task-constraint values g_i = |p_i - c_i|^2 - D^2 at the samples.

    Parameters
    ----------
    positions : array, shape (N, d) or (T, N, d)
    neighbours : array of int, shape (N, k) or (T, N, k)
        The recorded neighbourhoods (c_i is the mean of the neighbours' positions).
    D : float
        Flocking radius.

    Returns
    -------
    array, shape (N,) or (T, N)
    """
    D = positive_scalar("D", D)
    p = points("positions", positions, series=True)
    c = neighbourhood_centres(p, neighbours)
    return np.sum((p - c) ** 2, axis=-1) - D**2


def task_violation(g: ArrayLike, *, atol: float = FEASIBILITY_ATOL) -> tuple[np.ndarray, float]:
    """Largest g_i over the boids at each sample and the violated fraction of boid-time.

    Parameters
    ----------
    g : array, shape (T, N)
        As from :func:`task_constraint`.
    atol : float
        A value ``g_i <= atol`` counts as satisfied.

    Returns
    -------
    largest : array, shape (T,)
    fraction : float
        Share of the (sample, boid) entries with ``g_i > atol``.
    """
    g = finite_array("g", g, ndim=2)
    atol = nonnegative_scalar("atol", atol)
    return g.max(axis=1), float(np.mean(g > atol))


def connectivity(neighbours: ArrayLike) -> np.ndarray:
    """Largest connected component of the undirected k-NN graph at each sample.

    Parameters
    ----------
    neighbours : array of int, shape (T, N, k)

    Returns
    -------
    array of int, shape (T,)
    """
    nb = np.asarray(neighbours)
    if nb.ndim != 3:
        raise ValueError(f"neighbours must have shape (T, N, k), got shape {nb.shape}")
    return largest_component_size(nb)


def _energy_rate(coeffs: np.ndarray) -> np.ndarray:
    """|u|^2 of every piece as scalar polynomials (ascending), shape (M, 2m - 3)."""
    return pc.sqnorm(pc.derivative(coeffs, 2))


def _integral(rate: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """``integral_0^tau rate`` row by row, shape (M,)."""
    return poly.rowval(pc.antiderivative(rate), tau)


def energy_per_boid(motions: Sequence[pc.Pieces]) -> np.ndarray:
    """Exact energy ``1/2 * integral |u|^2 dt`` of every motion (the planner's convention).

    Parameters
    ----------
    motions : sequence of N (breaks, coeffs)

    Returns
    -------
    array, shape (N,)
    """
    mots = _motions(motions)
    return np.array([0.5 * float(np.sum(_integral(_energy_rate(c), np.diff(b))))
                     for b, c in mots])


def cumulative_energy(motions: Sequence[pc.Pieces], times: ArrayLike) -> np.ndarray:
    """Exact energy ``1/2 * integral_{t0}^{t} |u|^2`` spent by every boid up to ``times``.

    Parameters
    ----------
    motions : sequence of N (breaks, coeffs)
    times : array, shape (T,)
        Inside every motion's span (clipped to it).

    Returns
    -------
    array, shape (T, N)
    """
    mots = _motions(motions)
    t = finite_array("times", times, ndim=1)
    out = np.empty((t.shape[0], len(mots)))
    for i, (b, c) in enumerate(mots):
        rate = _energy_rate(c)
        full = np.concatenate(([0.0], np.cumsum(_integral(rate, np.diff(b)))))
        tt = np.clip(t, b[0], b[-1])
        idx = pc.locate(b, tt)
        part = _integral(rate[idx], tt - b[idx])
        out[:, i] = 0.5 * (full[idx] + part)
    return out


def flock_radius(positions: ArrayLike) -> float | np.ndarray:
    """Radius of the smallest circle enclosing the flock (shapely, planar).

    Parameters
    ----------
    positions : array, shape (N, 2) or (T, N, 2)

    Returns
    -------
    float, or array of shape (T,)
    """
    p = points("positions", positions, series=True)
    if p.shape[-1] != 2:
        raise ValueError(f"positions must be planar (last axis 2) for flock_radius, got shape "
                         f"{p.shape}")
    stack = p.reshape((-1,) + p.shape[-2:])
    with np.errstate(divide="ignore", invalid="ignore"):  # degenerate (coincident) flocks
        radius = shapely.minimum_bounding_radius(shapely.multipoints(stack))
    return _scalar_or_series(np.asarray(radius, dtype=float).reshape(p.shape[:-2]))


def _floats(x) -> list[float]:
    return [float(v) for v in np.asarray(x, dtype=float).ravel()]


def compute_metrics(times: ArrayLike, positions: ArrayLike, velocities: ArrayLike,
                    neighbours: ArrayLike, *, R: float, D: float,
                    motions: Sequence[pc.Pieces] | None = None,
                    energy: ArrayLike | None = None,
                    slack_cost: float | ArrayLike | None = None) -> dict:
    """All flock metrics of one recording as a JSON-serialisable dict.

    Parameters
    ----------
    times : array, shape (T,)
    positions, velocities : array, shape (T, N, d)
    neighbours : array of int, shape (T, N, k)
        Neighbourhoods in force at each sample.
    R, D : float
        Boid radius and flocking radius.
    motions : sequence of N (breaks, coeffs), optional
        Executed motions; with them the smallest distance and the collisions are exact and
        the energy is integrated exactly, without them they are sampled.
    energy : array, shape (N,), optional
        Energy per boid reported by the controller; used when ``motions`` is not given.
    slack_cost : float or array, optional
        Slack cost reported by the planner (passed through, summed if an array).

    Returns
    -------
    dict
        Time series (lists of T floats) ``polarization``, ``velocity_correlation``,
        ``velocity_dispersion``, ``speed_spread``, ``nearest_distance``, ``largest_g``,
        ``largest_component``, ``flock_radius``, ``cumulative_energy`` (flock total);
        summaries ``min_distance``, ``min_distance_time``, ``min_distance_pair``,
        ``min_distance_exact``, ``collisions``, ``colliding_pairs``, ``max_g``,
        ``violated_fraction``, ``energy_per_boid`` (list of N), ``energy_total``,
        ``slack_cost``, ``min_largest_component``, ``final_polarization``,
        ``mean_polarization``, ``mean_velocity_correlation``; and, when exact,
        ``window_min_distance`` (list of T - 1) and ``contacts`` (list of dicts).
    """
    R = positive_scalar("R", R)
    D = positive_scalar("D", D)
    t = finite_array("times", times, ndim=1)
    p = points("positions", positions, series=True)
    v = points("velocities", velocities, series=True)
    if p.ndim != 3 or p.shape != v.shape or p.shape[0] != t.shape[0]:
        raise ValueError(f"times, positions and velocities must have shapes (T,), (T, N, d), "
                         f"(T, N, d), got {t.shape}, {p.shape}, {v.shape}")
    nb = np.asarray(neighbours)
    if nb.shape[:2] != p.shape[:2]:
        raise ValueError(f"neighbours must have shape (T, N, k) = ({p.shape[0]}, {p.shape[1]}, "
                         f"k), got {nb.shape}")
    pol = np.atleast_1d(polarization(v))
    corr = np.atleast_1d(velocity_correlation(v))
    g = task_constraint(p, nb, D)
    largest_g, frac = task_violation(g)
    comp = connectivity(nb)
    near = np.atleast_1d(nearest_distance(p))
    out: dict = {
        "times": _floats(t),
        "polarization": _floats(pol),
        "velocity_correlation": _floats(corr),
        "velocity_dispersion": _floats(np.atleast_1d(velocity_dispersion(v))),
        "speed_spread": _floats(np.atleast_1d(speed_spread(v))),
        "nearest_distance": _floats(near),
        "largest_g": _floats(largest_g),
        "largest_component": [int(x) for x in comp],
        "max_g": float(largest_g.max()),
        "violated_fraction": frac,
        "min_largest_component": int(comp.min()),
        "final_polarization": float(pol[-1]),
        "mean_polarization": float(pol.mean()),
        "mean_velocity_correlation": float(corr.mean()),
    }
    if p.shape[-1] == 2:
        out["flock_radius"] = _floats(np.atleast_1d(flock_radius(p)))
    if motions is not None:
        report = exact_contacts(motions, R, windows=t)
        e = energy_per_boid(motions)
        cum = cumulative_energy(motions, t).sum(axis=1)
        out.update({
            "min_distance": report.min_distance,
            "min_distance_time": report.time,
            "min_distance_pair": [int(report.pair[0]), int(report.pair[1])],
            "min_distance_exact": True,
            "collisions": report.n_collisions,
            "colliding_pairs": report.n_colliding_pairs,
            "window_min_distance": _floats(report.window_min),
            "contacts": [{"i": c.i, "j": c.j, "start": c.start, "end": c.end,
                          "depth": c.depth, "time": c.time} for c in report.contacts],
        })
    else:
        w = int(np.argmin(near))
        pts = p[w]
        dist, idx = cKDTree(pts).query(pts, k=2)
        i = int(np.argmin(dist[:, 1]))
        pair = sorted((i, int(idx[i, 1])))
        below = near < 2.0 * R - CONTACT_ATOL
        e = None if energy is None else finite_array("energy", energy, shape=(p.shape[1],))
        cum = None
        out.update({
            "min_distance": float(near[w]),
            "min_distance_time": float(t[w]),
            "min_distance_pair": pair,
            "min_distance_exact": False,
            # sampled: count runs of consecutive samples below 2R
            "collisions": int(np.sum(below[1:] & ~below[:-1]) + int(below[0])),
            "colliding_pairs": None,
        })
    if e is None and energy is not None:
        e = finite_array("energy", energy, shape=(p.shape[1],))
    out["energy_per_boid"] = None if e is None else _floats(e)
    out["energy_total"] = None if e is None else float(np.sum(e))
    out["cumulative_energy"] = None if cum is None else _floats(cum)
    if slack_cost is None:
        out["slack_cost"] = None
    else:
        out["slack_cost"] = float(np.sum(finite_array("slack_cost", slack_cost)))
    return out
