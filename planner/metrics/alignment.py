"""Sampled alignment and spread of a flock: polarization, velocity correlation and
dispersion, speed spread, nearest-neighbour distance.

Sampled quantities take arrays whose last axis is space and whose second-to-last axis runs
over the N boids, so a single state ``(N, d)`` gives a scalar and a recording ``(T, N, d)``
gives a time series ``(T,)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from primitives.validation import points

__all__ = ["SPEED_ATOL", "polarization", "velocity_correlation", "velocity_dispersion",
           "speed_spread", "nearest_distance"]

#: A velocity shorter than this (m/s) has no direction: it adds nothing to the polarization
#: and the velocity correlation.
SPEED_ATOL: float = 1e-12


def _unit(v: np.ndarray) -> np.ndarray:
    speed = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.where(speed > SPEED_ATOL, v / np.where(speed > SPEED_ATOL, speed, 1.0), 0.0)


def _scalar_or_series(x: np.ndarray):
    return float(x) if np.ndim(x) == 0 else x


def polarization(velocities: ArrayLike) -> float | np.ndarray:
    """Polarization ``|(1/N) sum_i v_i / |v_i||``.

    Parameters
    ----------
    velocities : array, shape (N, d) or (T, N, d)

    Returns
    -------
    float, or array of shape (T,)
        1 for an aligned flock, near 0 for random headings. A boid slower than
        :data:`SPEED_ATOL` contributes a zero vector (but still counts in N).
    """
    v = points("velocities", velocities, series=True)
    return _scalar_or_series(np.linalg.norm(_unit(v).mean(axis=-2), axis=-1))


def velocity_correlation(velocities: ArrayLike, *, connected: bool = False
                         ) -> float | np.ndarray:
    """Mean pairwise velocity correlation.

    With ``connected=False`` (default) this is the velocity-correlation order parameter of
    Vasarhelyi et al., "Optimized flocking of autonomous drones in confined environments",
    Science Robotics 3(20), eaat3536 (2018), at one instant (their phi_corr before its time
    average)::

        (1 / (N (N - 1))) * sum_i sum_{j != i} v_i . v_j / (|v_i| |v_j|)

    With ``connected=True`` the velocities are taken relative to the flock mean
    ``v_mean = (1/N) sum_i v_i`` first (the fluctuations ``v_i - v_mean``), which removes
    the common motion and measures whether the deviations are aligned.

    The double sum is evaluated as ``(|sum_i e_i|^2 - sum_i |e_i|^2) / (N (N - 1))`` with
    ``e_i`` the unit vectors, so the cost is O(N). Vectors shorter than :data:`SPEED_ATOL`
    count as zero.

    Parameters
    ----------
    velocities : array, shape (N, d) or (T, N, d), N >= 2
    connected : bool

    Returns
    -------
    float in [-1/(N-1), 1], or array of shape (T,)
    """
    v = points("velocities", velocities, min_points=2, series=True)
    n = v.shape[-2]
    if connected:
        v = v - v.mean(axis=-2, keepdims=True)
    e = _unit(v)
    total = np.sum(e.sum(axis=-2) ** 2, axis=-1)
    self_terms = np.sum(e**2, axis=(-1, -2))
    return _scalar_or_series((total - self_terms) / (n * (n - 1)))


def velocity_dispersion(velocities: ArrayLike) -> float | np.ndarray:
    """Velocity dispersion ``(1/N) sum_i |v_i - v_mean|^2`` (m^2/s^2).

    Parameters
    ----------
    velocities : array, shape (N, d) or (T, N, d)

    Returns
    -------
    float, or array of shape (T,)
    """
    v = points("velocities", velocities, series=True)
    dev = v - v.mean(axis=-2, keepdims=True)
    return _scalar_or_series(np.mean(np.sum(dev**2, axis=-1), axis=-1))


def speed_spread(velocities: ArrayLike) -> float | np.ndarray:
    """Spread of the speeds, ``max_i |v_i| - min_i |v_i|`` (m/s).

    Parameters
    ----------
    velocities : array, shape (N, d) or (T, N, d)

    Returns
    -------
    float, or array of shape (T,)
    """
    s = np.linalg.norm(points("velocities", velocities, series=True), axis=-1)
    return _scalar_or_series(s.max(axis=-1) - s.min(axis=-1))


def nearest_distance(positions: ArrayLike) -> float | np.ndarray:
    """Smallest pairwise distance at each sample (KD-tree, O(N log N) per sample).

    This is the sampled value; :func:`exact_contacts` gives the exact minimum along the
    motion between samples.

    Parameters
    ----------
    positions : array, shape (N, d) or (T, N, d), N >= 2

    Returns
    -------
    float, or array of shape (T,)
    """
    p = points("positions", positions, min_points=2, series=True)
    stack = p.reshape((-1,) + p.shape[-2:])
    out = np.empty(stack.shape[0])
    for t, pts in enumerate(stack):
        dist, _ = cKDTree(pts).query(pts, k=2)
        out[t] = dist[:, 1].min()
    return _scalar_or_series(out.reshape(p.shape[:-2]))
