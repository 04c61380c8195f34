"""Measurements on planner output shared by the planner-based claims."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from primitives import exact as pex
from primitives.trajectory import Trajectory

from ..tolerances import CONTROL_JUMP_ATOL, CONTROL_JUMP_RTOL

TRACKING = ("task-tracking", "safety-tracking")


def control_scale(traj: Trajectory) -> float:
    """Largest ``|u|`` along a trajectory (one-sided limits included)."""
    if traj.is_polynomial:
        return float(pex.control_extrema(traj)[1].value)
    ts = np.linspace(traj.t0, traj.t1, 201)
    return float(np.max(np.linalg.norm(traj.control(ts), axis=1)))


def jump_tolerance(traj: Trajectory) -> float:
    return CONTROL_JUMP_ATOL + CONTROL_JUMP_RTOL * control_scale(traj)


def junction_report(traj: Trajectory, centre: Trajectory, D: float,
                    others: Sequence[Trajectory] = (), R: float = 0.0
                    ) -> list[tuple[float, float, str, bool]]:
    """``(time, jump, kind_after, on_circle)`` for every junction of ``traj``.

    ``on_circle`` is true when the junction lies on the task circle (``|g| <= 1e-6 D^2``) or
    on the safety circle of one of ``others`` (``| |p - p_j|^2 - 4R^2 | <= 1e-6 * 4R^2``).
    """
    out = []
    jumps = traj.control_jumps()
    for q, t in enumerate(traj.junctions):
        p = traj.position(t)
        s = p - centre.position(min(max(t, centre.t0), centre.t1))
        on = abs(float(s @ s) - D * D) <= 1e-6 * D * D
        for o in others:
            if o.t0 <= t <= o.t1:
                d = p - o.position(t)
                on = on or abs(float(d @ d) - 4 * R * R) <= 1e-6 * 4 * R * R
        out.append((float(t), float(jumps[q]), traj.kinds[q + 1], on))
    return out
