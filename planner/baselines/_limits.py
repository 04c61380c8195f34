"""Norm limits shared by the baseline controllers and the flock step, and their tolerances.

The relative slack accepted when a state is checked against a norm limit is the planner's
:data:`planner.plan_tolerances.LIMIT_RTOL`.

Every baseline controller ends with :func:`clip_controls` (``|u_i| <= u_max``) and the
zero-order-hold step (:mod:`planner.baselines.stepping`) uses :func:`clip_velocities`
(``|v_i| <= v_max``), so the three methods do not repeat the clipping. Clipping is a
projection onto the ball: a row longer than the limit is scaled back onto the sphere, a row
inside it is returned unchanged, and nothing is done when the limit is ``None``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "QP_FEASIBILITY_ATOL",
    "QP_FEASIBILITY_RTOL",
    "QP_STRICT_RTOL",
    "QP_RANK_TOL",
    "clip_norm",
    "clip_controls",
    "clip_velocities",
]

#: A small-QP candidate ``x`` counts as feasible when every constraint residual ``g.x - h``
#: (row scaled to ``|g| = 1``) is at most
#: ``QP_FEASIBILITY_ATOL + QP_FEASIBILITY_RTOL * max(1, |h|, |x|)``.
QP_FEASIBILITY_ATOL: float = 1e-10
QP_FEASIBILITY_RTOL: float = 1e-9

#: Candidates feasible within the much tighter ``QP_STRICT_RTOL * max(1, |h|, |x|)`` are
#: preferred: only if none is, the loose tolerance above decides. Otherwise, with nearly
#: parallel rows, a point that exploits the loose tolerance could beat the true optimum by
#: a little and lie far from it.
QP_STRICT_RTOL: float = 1e-12

#: A candidate active set is skipped as linearly dependent when, in the QR factorisation of its
#: unit rows, a row's distance to the span of the previous ones falls below this.
QP_RANK_TOL: float = 1e-13


def clip_norm(x: np.ndarray, limit: float | None) -> np.ndarray:
    """Scale every row of ``x`` whose Euclidean norm exceeds ``limit`` back to norm ``limit``.

    Parameters
    ----------
    x : ndarray, shape (..., d)
        Vectors along the last axis.
    limit : float or None
        Largest allowed norm (``> 0``); ``None`` means unlimited.

    Returns
    -------
    ndarray, shape (..., d)
        A new array; rows with norm ``<= limit`` are unchanged, the others are
        ``x * limit / |x|`` (norm ``limit`` up to rounding).
    """
    x = np.asarray(x, dtype=float)
    if limit is None:
        return x.copy()
    norm = np.linalg.norm(x, axis=-1, keepdims=True)
    over = norm > limit
    scale = np.ones_like(norm)
    np.divide(limit, norm, out=scale, where=over)
    return x * scale


def clip_controls(u: np.ndarray, u_max: float | None) -> np.ndarray:
    """Clip controls by norm: ``|u_i| <= u_max`` (``None`` = unlimited). See :func:`clip_norm`."""
    return clip_norm(u, u_max)


def clip_velocities(v: np.ndarray, v_max: float | None) -> np.ndarray:
    """Clip velocities by norm: ``|v_i| <= v_max`` (``None`` = unlimited). See :func:`clip_norm`."""
    return clip_norm(v, v_max)
