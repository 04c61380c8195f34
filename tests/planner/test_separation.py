"""Tests for planner.separation: the push out of contact and the plan after it.

Oracles: closed forms (the push magnitude that puts the binding offender exactly
``2R (1 + SEPARATION_MARGIN)`` away along the push direction; the first length of the
ladder within the control limit), invariants (the direction is a unit vector, equivariant
under rotations and blind to the offenders' order; the rest starts where the push ends)
and the planner itself (:func:`planner.plan` returns the same push as a separating plan).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from planner.hybrid import plan, prepare, solve_problem
from planner.params import Params
from planner.plan_tolerances import SEPARATION_MARGIN, SHORT_HORIZON_HALVINGS
from planner.separation import Separation, push_direction, separate
from primitives import Coast, Trajectory

finite = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)
STILL = Trajectory([Coast(0.0, 2.0, np.zeros(2), np.zeros(2))])
PARAMS = Params(R=0.25, D=1.5, u_max=2.0, v_max=2.0, horizon=2.0)


def _coast(p, v):
    return Trajectory([Coast(0.0, 2.0, np.asarray(p, float), np.asarray(v, float))])


@st.composite
def offender_sets(draw):
    d = draw(st.sampled_from([2, 3]))
    m = draw(st.integers(1, 4))
    p0 = np.array(draw(st.lists(finite, min_size=d, max_size=d)))
    pts = []
    for _ in range(m):
        off = np.array(draw(st.lists(finite, min_size=d, max_size=d)))
        if np.linalg.norm(off) < 0.05:
            off = off + 0.1
        pts.append(p0 + off)
    return p0, np.array(pts)


def _rotation(d: int, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    rot = np.eye(d)
    rot[:2, :2] = [[c, -s], [s, c]]
    return rot


@given(offender_sets(), st.floats(0.0, 2 * np.pi), st.randoms())
def test_push_direction_is_a_unit_vector_equivariant_and_blind_to_order(case, angle, rnd):
    p0, pts = case
    n = push_direction(p0, pts)
    assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-12)
    rot = _rotation(p0.shape[0], angle)
    np.testing.assert_allclose(push_direction(rot @ p0, pts @ rot.T), rot @ n, atol=1e-9)
    order = list(range(len(pts)))
    rnd.shuffle(order)
    np.testing.assert_allclose(push_direction(p0, pts[order]), n, atol=1e-12)


@given(offender_sets())
def test_one_offender_is_pushed_straight_away(case):
    p0, pts = case
    away = (p0 - pts[0]) / np.linalg.norm(p0 - pts[0])
    np.testing.assert_allclose(push_direction(p0, pts[:1]), away, atol=1e-12)


@pytest.mark.parametrize("gap, closing", [(0.3, 0.4), (0.45, 0.0), (0.2, -0.1)])
def test_the_push_is_the_smallest_that_separates_along_its_direction(gap, closing):
    nb = _coast([gap, 0.0], [-closing, 0.0])
    problem = prepare([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=STILL, params=PARAMS,
                      neighbours=[nb])
    sep = separate(problem, [0], solve_problem)
    assert isinstance(sep, Separation)
    T = PARAMS.horizon
    assert sep.tau in [T / 2.0**m for m in range(1, SHORT_HORIZON_HALVINGS + 1)]
    target = 2.0 * PARAMS.R * (1.0 + SEPARATION_MARGIN)
    # push straight back (-x); along it the neighbour is gap - closing t + a t^2 / 2 away:
    # the magnitude that reaches the target exactly at tau, and the shortest tau of the
    # ladder whose magnitude is within u_max
    need = {tau: max(0.0, 2.0 * (target - gap + closing * tau) / tau**2)
            for tau in (T / 2.0**m for m in range(SHORT_HORIZON_HALVINGS, 0, -1))}
    first = next(tau for tau, a in need.items() if a <= PARAMS.u_max)
    assert sep.tau == pytest.approx(first)
    assert sep.magnitude == pytest.approx(need[first], rel=1e-12, abs=1e-12)
    t1 = sep.tau
    np.testing.assert_allclose(sep.push.control(0.5 * t1), [-sep.magnitude, 0.0], atol=1e-12)
    along = -(sep.push.position(t1) - nb.position(t1))[0]
    assert along == pytest.approx(target, abs=1e-12) or sep.magnitude == 0.0
    # the rest is planned from where the push ends, over the rest of the horizon
    rest = sep.rest.trajectory
    assert rest.t0 == pytest.approx(t1) and rest.t1 == pytest.approx(T)
    np.testing.assert_allclose(rest.position(t1), sep.push.position(t1), atol=1e-12)
    np.testing.assert_allclose(rest.velocity(t1), sep.push.velocity(t1), atol=1e-12)
    assert sep.rest.status in ("optimal", "slack", "partial")


def test_plan_returns_the_push_and_its_rest_as_one_separating_plan():
    nb = _coast([0.3, 0.0], [-0.4, 0.0])
    problem = prepare([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=STILL, params=PARAMS,
                      neighbours=[nb])
    sep = separate(problem, [0], solve_problem)
    pl = plan([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=STILL, params=PARAMS, neighbours=[nb])
    assert pl.status == "separating" and pl.safe_from == pytest.approx(sep.tau)
    for t in np.linspace(0.0, PARAMS.horizon, 17):
        ref = sep.push if t <= sep.tau else sep.rest.trajectory
        np.testing.assert_allclose(pl.trajectory.position(t), ref.position(t), atol=1e-9)
    assert pl.energy == pytest.approx(0.5 * sep.magnitude**2 * sep.tau + sep.rest.energy,
                                      rel=1e-9)


def test_no_push_within_the_control_limit_gives_none():
    nb = _coast([0.3, 0.0], [-0.4, 0.0])
    weak = Params(R=0.25, D=1.5, u_max=0.1, horizon=2.0)
    problem = prepare([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=STILL, params=weak,
                      neighbours=[nb])
    assert separate(problem, [0], solve_problem) is None


def test_a_push_into_another_neighbour_is_not_taken():
    # A standing offender 0.3 ahead: every push of the ladder moves the boid back by
    # 0.505 - 0.3 = 0.205 (alone, the half-second push, |u| = 1.64, is taken). A second
    # neighbour standing at x = -0.62 is then 0.415 < 2R away at the end of any push: none
    # is taken.
    offender = _coast([0.3, 0.0], [0.0, 0.0])
    behind = _coast([-0.62, 0.0], [0.0, 0.0])
    alone = prepare([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=STILL, params=PARAMS,
                    neighbours=[offender])
    free = separate(alone, [0], solve_problem)
    assert free.tau == pytest.approx(0.5) and free.magnitude == pytest.approx(1.64)
    np.testing.assert_allclose(free.push.position(0.5), [-0.205, 0.0], atol=1e-12)
    boxed = prepare([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=STILL, params=PARAMS,
                    neighbours=[offender, behind])
    assert separate(boxed, [0], solve_problem) is None
    # ... while one standing at x = -1.2 leaves room for the push and the rest
    roomy = prepare([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=STILL, params=PARAMS,
                    neighbours=[offender, _coast([-1.2, 0.0], [0.0, 0.0])])
    assert separate(roomy, [0], solve_problem).tau == pytest.approx(0.5)
