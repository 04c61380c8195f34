"""One exact zero-order-hold step of the double integrator for a whole flock.

Every boid follows ``p' = v, v' = u`` with the control held constant over the step
``[t, t + dt]`` (zero-order hold). The step is exact, not an integration scheme:

    p(t + tau) = p + v tau + u tau^2 / 2,   v(t + tau) = v + u tau,   0 <= tau <= dt,

and the energy spent by a boid, with the paper's energy model ``e' = |u|^2`` (its eq. for
the rate of energy consumption), is ``|u|^2 dt``. (Problem 1's cost carries a factor 1/2;
this energy does not.)

Limits
------
``u_max``: the commanded control is first clipped by norm (:func:`clip_controls`).

``v_max``: along the step ``v(tau)`` is affine in ``tau``, so ``|v(tau)|`` is convex and its
maximum over ``[0, dt]`` is attained at an end point. With ``|v(0)| <= v_max`` it is therefore
enough that the end speed is within the limit. When ``|v + u dt| > v_max`` the end velocity is
replaced by its projection onto the ball, ``v_end = v_max (v + u dt) / |v + u dt|``, and the
control actually applied on the step is ``u' = (v_end - v) / dt``. Projection onto a convex
set is non-expansive and ``v`` lies in the ball, so ``|u' dt| = |P(v + u dt) - P(v)| <= |u dt|``:
the applied control never exceeds the commanded one (hence still ``|u'| <= u_max``), it
keeps the turning part of ``u`` and only removes what would speed the boid up beyond
``v_max``. Rows that do not hit the limit keep ``u`` bit for bit.

:func:`zoh_coefficients` returns the same step as polynomial coefficients in local time, so
continuous-time checks (e.g. a pair's minimum distance within the step, a quartic in
``tau``) can be run exactly on it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from planner.baselines._limits import clip_controls
from planner.tolerances import LIMIT_RTOL
from primitives.validation import finite_array, flock_state, optional_positive, positive_scalar

__all__ = ["ZOHStep", "applied_controls", "zoh_step", "zoh_coefficients"]


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True)
class ZOHStep:
    """The state after one zero-order-hold step, the control applied and the energy spent.

    Attributes
    ----------
    positions : ndarray, shape (N, d)
        ``p + v dt + u' dt^2 / 2``.
    velocities : ndarray, shape (N, d)
        ``v + u' dt``; ``|v_i| <= v_max`` (up to rounding, ~1e-16 relative).
    controls : ndarray, shape (N, d)
        The control ``u'`` actually applied (after the ``u_max`` clip and the ``v_max``
        reduction described in :mod:`planner.baselines.stepping`).
    energy : ndarray, shape (N,)
        ``|u'_i|^2 dt``, the energy spent by each boid on the step.
    dt : float
        Step length.

    All arrays are read-only.
    """

    positions: np.ndarray
    velocities: np.ndarray
    controls: np.ndarray
    energy: np.ndarray
    dt: float


def _check(positions, velocities, controls, dt, v_max, u_max):
    p, v = flock_state(positions, velocities, min_boids=1)
    u = finite_array("controls", controls, shape=p.shape)
    dt = positive_scalar("dt", dt)
    v_max = optional_positive("v_max", v_max)
    u_max = optional_positive("u_max", u_max)
    if v_max is not None:
        speed = np.linalg.norm(v, axis=1)
        bad = speed > v_max * (1.0 + LIMIT_RTOL)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(f"velocities must satisfy |v_i| <= v_max={v_max!r} at the start "
                             f"of a step, got |v_{i}|={float(speed[i])!r}")
    return p, v, u, dt, v_max, u_max


def _applied(v: np.ndarray, u: np.ndarray, dt: float, v_max: float | None,
             u_max: float | None) -> tuple[np.ndarray, np.ndarray]:
    """Applied control and end velocity (validated inputs)."""
    u1 = clip_controls(u, u_max)
    v_end = v + u1 * dt
    if v_max is None:
        return u1, v_end
    speed = np.linalg.norm(v_end, axis=1)
    over = speed > v_max
    if over.any():
        v_clip = v_end[over] * (v_max / speed[over])[:, None]
        u1[over] = (v_clip - v[over]) / dt
        v_end[over] = v_clip
    return u1, v_end


def applied_controls(velocities: ArrayLike, controls: ArrayLike, dt: float, *,
                     v_max: float | None = None, u_max: float | None = None) -> np.ndarray:
    """The control a zero-order-hold step actually applies, given the limits.

    Parameters
    ----------
    velocities : array_like, shape (N, d)
        Velocities at the start of the step, ``|v_i| <= v_max``.
    controls : array_like, shape (N, d)
        Commanded controls.
    dt : float
        Step length, ``> 0``.
    v_max, u_max : float or None
        Speed and control limits (``None`` = unlimited).

    Returns
    -------
    ndarray, shape (N, d)
        ``u'`` with ``|u'_i| <= min(|u_i|, u_max)`` and ``|v_i + u'_i dt| <= v_max``.
    """
    v = np.asarray(velocities, dtype=float)
    _, v, u, dt, v_max, u_max = _check(np.zeros_like(v), v, controls, dt, v_max, u_max)
    return _applied(v, u, dt, v_max, u_max)[0]


def zoh_step(positions: ArrayLike, velocities: ArrayLike, controls: ArrayLike, dt: float, *,
             v_max: float | None = None, u_max: float | None = None) -> ZOHStep:
    """Advance a whole flock by one exact zero-order-hold step.

    Parameters
    ----------
    positions, velocities : array_like, shape (N, d)
        State at the start of the step (``N >= 1``); ``|v_i| <= v_max`` is required
        (``ValueError``).
    controls : array_like, shape (N, d)
        Commanded controls, held constant over the step.
    dt : float
        Step length, ``> 0``.
    v_max, u_max : float or None
        Speed and control limits (``None`` = unlimited), enforced as described in
        :mod:`planner.baselines.stepping`.

    Returns
    -------
    ZOHStep
        New positions and velocities, the applied controls and the energy ``|u'|^2 dt``.
    """
    p, v, u, dt, v_max, u_max = _check(positions, velocities, controls, dt, v_max, u_max)
    u1, v_end = _applied(v, u, dt, v_max, u_max)
    p_end = p + v * dt + 0.5 * dt * dt * u1
    energy = np.einsum("nd,nd->n", u1, u1) * dt
    return ZOHStep(_readonly(p_end), _readonly(v_end), _readonly(u1), _readonly(energy), dt)


def zoh_coefficients(positions: ArrayLike, velocities: ArrayLike, controls: ArrayLike,
                     dt: float, *, v_max: float | None = None,
                     u_max: float | None = None) -> np.ndarray:
    """The motion of one zero-order-hold step as polynomials in local time ``tau``.

    Parameters
    ----------
    positions, velocities, controls, dt, v_max, u_max
        As for :func:`zoh_step` (the limits are applied the same way, so the polynomial is
        the motion :func:`zoh_step` takes).

    Returns
    -------
    ndarray, shape (N, 4, d)
        Ascending-power coefficients ``(p, v, u'/2, 0)``: boid ``i`` is at
        ``sum_m C[i, m] * tau**m`` for ``tau`` in ``[0, dt]`` (cubic slot kept, always zero,
        so the array has the layout of a cubic arc).
    """
    p, v, u, dt, v_max, u_max = _check(positions, velocities, controls, dt, v_max, u_max)
    u1, _ = _applied(v, u, dt, v_max, u_max)
    coeffs = np.zeros((p.shape[0], 4, p.shape[1]))
    coeffs[:, 0] = p
    coeffs[:, 1] = v
    coeffs[:, 2] = 0.5 * u1
    return coeffs
