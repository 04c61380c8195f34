"""planner.plan_store: plans as padded polynomial pieces (exact for polynomial arcs, quintic
Hermite pieces for the others), cut, combined and searched by the flock loop."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from planner import plan_store as ps
from primitives import Cubic, Saturated, Trajectory, kernels, symbolic
from primitives.tracking import TaskTracking


def _eval(pieces, t):
    """Position and velocity of pieces ``(breaks, coeffs)`` at times ``t`` (n,)."""
    b, c = pieces
    k = np.clip(np.searchsorted(b, t, side="right") - 1, 0, c.shape[0] - 1)
    tau = t - b[k]
    w = c.shape[1]
    pos = sum(c[k, j] * tau[:, None] ** j for j in range(w))
    vel = sum(j * c[k, j] * tau[:, None] ** (j - 1) for j in range(1, w))
    return pos, vel


def test_hermite_kernel_meets_the_end_conditions_of_its_derivation():
    d = symbolic.quintic_hermite()
    s = d.symbols
    rng = np.random.default_rng(3)
    vals = rng.normal(size=6)
    h = 0.7
    c3, c4, c5 = kernels.quintic_hermite()(h, *vals)
    x = s["p0"] + s["v0"] * s["tau"] + s["u0"] * s["tau"] ** 2 / 2 \
        + c3 * s["tau"] ** 3 + c4 * s["tau"] ** 4 + c5 * s["tau"] ** 5
    sub = dict(zip((s["p0"], s["v0"], s["u0"]), vals[:3], strict=True))
    at_h = [float(sp.diff(x, s["tau"], n).subs(sub).subs(s["tau"], h)) for n in range(3)]
    assert at_h == pytest.approx(vals[3:], rel=1e-12, abs=1e-12)


def test_polynomial_arcs_are_recorded_exactly():
    arc1 = Cubic.between(0.0, [0.0, 0.0], [1.0, 0.0], 1.0, [1.2, 0.3], [0.5, 0.5])
    arc2 = Cubic.between(1.0, arc1.position(1.0), arc1.velocity(1.0), 2.5, [2.0, 2.0], [0.0, 1.0])
    traj = Trajectory([arc1, arc2])
    t = np.linspace(0.0, 2.5, 41)
    pos, vel = _eval(ps.trajectory_pieces(traj), t)
    np.testing.assert_allclose(pos, traj.position(t), atol=1e-12)
    np.testing.assert_allclose(vel, traj.velocity(t), atol=1e-12)


def test_tracking_arcs_are_recorded_exactly():
    centre = Trajectory([Cubic.between(0.0, [0.0, 0.0], [1.0, 0.0], 1.0, [1.0, 0.5], [1.0, 1.0]),
                         Cubic.between(1.0, [1.0, 0.5], [1.0, 1.0], 2.0, [2.0, 1.0], [0.0, 0.0])])
    arc = TaskTracking(0.0, 2.0, centre, [0.6, -0.8])
    t = np.linspace(0.0, 2.0, 33)
    pos, vel = _eval(ps.trajectory_pieces(Trajectory([arc])), t)
    np.testing.assert_allclose(pos, arc.position(t), atol=1e-12)
    np.testing.assert_allclose(vel, arc.velocity(t), atol=1e-12)


def test_non_polynomial_arcs_become_hermite_pieces():
    arc = Saturated(0.0, 2.0, [0.0, 0.0], [1.0, 0.0], [1.0, -0.5], [0.2, 1.0], 1.5)
    b, c = ps.trajectory_pieces(Trajectory([arc]))
    assert b.size == ps.HERMITE_PIECES + 1 and c.shape[1] == 6
    # position, velocity and control match the arc at every break (both sides) ...
    pos, vel = _eval((b, c), b)
    np.testing.assert_allclose(pos, arc.position(b), atol=1e-10)
    np.testing.assert_allclose(vel, arc.velocity(b), atol=1e-10)
    h = np.diff(b)
    k = np.arange(c.shape[0])
    end_u = sum(j * (j - 1) * c[k, j] * h[:, None] ** (j - 2) for j in range(2, 6))
    np.testing.assert_allclose(end_u, arc.control(b[1:]), atol=1e-9)
    np.testing.assert_allclose(2.0 * c[:, 2], arc.control(b[:-1]), atol=1e-12)
    # ... and the motion in between to the interpolation error of eight quintics
    t = np.linspace(0.0, 2.0, 201)
    pos, _ = _eval((b, c), t)
    assert np.max(np.abs(pos - arc.position(t))) < 1e-5


def test_store_windows_and_extremes_are_exact():
    p = np.array([[0.0, 0.0], [3.0, 0.0]])
    v = np.array([[1.0, 0.0], [-1.0, 0.0]])
    store = ps.PlanStore(p, v)
    arc = Cubic.between(0.0, p[0], v[0], 1.0, [0.8, 0.4], [0.0, 1.0])
    store.store(0, ps.trajectory_pieces(Trajectory([arc])))
    win = store.windows(np.array([0, 1]), 0.25, 1.75)
    rel = win.combine(np.array([[0, 1]]), np.array([1.0, -1.0]))
    low, high = rel.extremes()
    # the independent answer: dense evaluation of the same relative motion, refined
    t = np.linspace(0.25, 1.75, 200001)
    p0 = np.where(t[:, None] <= 1.0, arc.position(np.minimum(t, 1.0)),
                  arc.position(1.0) + arc.velocity(1.0) * (t[:, None] - 1.0))
    p1 = p[1] + v[1] * t[:, None]
    d2 = np.sum((p0 - p1) ** 2, axis=1)
    assert low[0] == pytest.approx(d2.min(), abs=1e-8)
    assert high[0] == pytest.approx(d2.max(), abs=1e-8)
    assert low[0] <= d2.min() + 1e-12


def _random_plan(seed):
    rng = np.random.default_rng(seed)
    arcs, t, p, v = [], 0.3, rng.normal(size=2), rng.normal(size=2)
    for _ in range(3):
        h = rng.uniform(0.1, 0.8)
        arc = Cubic(t, t + h, p, v, rng.normal(size=2), rng.normal(size=2) * 3.0)
        arcs.append(arc)
        t, p, v = t + h, arc.position(t + h), arc.velocity(t + h)
    return Trajectory(arcs)


@pytest.mark.parametrize("seed", range(5))
def test_positions_along_pieces_match_the_trajectory_and_coast_past_its_end(seed):
    traj = _random_plan(seed)
    pieces = ps.trajectory_pieces(traj)
    inside = np.linspace(traj.t0, traj.t1, 23)
    np.testing.assert_allclose(ps.positions_along(pieces, inside), traj.position(inside),
                               atol=1e-12)
    late = traj.t1 + np.array([0.0, 0.5, 2.0])
    coast = traj.position(traj.t1) + np.outer(late - traj.t1, traj.velocity(traj.t1))
    np.testing.assert_allclose(ps.positions_along(pieces, late), coast, atol=1e-12)


@pytest.mark.parametrize("seed", range(5))
def test_speed_bound_is_at_least_the_exact_largest_speed(seed):
    from primitives import exact

    traj = _random_plan(seed)
    top = exact.speed_extrema(traj)[1].value
    bound = ps.speed_bound(ps.trajectory_pieces(traj))
    assert top <= bound * (1 + 1e-12)
    coast = Trajectory.coast(0.0, 1.0, np.zeros(2), np.array([3.0, 4.0]))
    assert ps.speed_bound(ps.trajectory_pieces(coast)) == pytest.approx(5.0)
