"""Tests for planner.hybrid: plan's feasibility (checked independently), structures, statuses,
validation and degenerate input; the problem prepare builds, the hint points a warm start
keeps, and solve_problem with and without its fallbacks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from planner.hybrid import HINT_KINDS, hint_points, plan, prepare, solve_problem
from planner.params import Params
from planner.points import Point
from planner.separation import push_direction
from primitives import Coast, Cubic, Trajectory, exact, junctions
from primitives.tolerances import FEASIBILITY_ATOL
from verification import continuous as vexact

finite = st.floats(-1.5, 1.5, allow_nan=False, allow_infinity=False)


@st.composite
def task_cases(draw, neighbours: int = 0):
    """A centre moving as a cubic, the boid inside its circle, optional coasting neighbours."""
    D = draw(st.sampled_from([0.8, 1.0, 2.0]))
    T = draw(st.sampled_from([0.5, 1.0, 2.0]))
    cv = np.array([draw(finite), draw(finite)])
    cu = 0.6 * np.array([draw(finite), draw(finite)])
    cj = 0.4 * np.array([draw(finite), draw(finite)])
    centre = Trajectory([Cubic(0.0, T, np.zeros(2), cv, cu, cj)])
    r = draw(st.floats(0.0, 0.99)) * D
    ang = draw(st.floats(0.0, 2 * np.pi))
    p0 = r * np.array([np.cos(ang), np.sin(ang)])
    v0 = cv + np.array([draw(finite), draw(finite)])
    nbs = []
    R = 0.1
    for j in range(neighbours):
        a = ang + np.pi + 2 * np.pi * j / max(neighbours, 1)
        q0 = p0 + draw(st.floats(3.0, 6.0)) * R * np.array([np.cos(a), np.sin(a)])
        qv = cv + 0.5 * np.array([draw(finite), draw(finite)])
        nbs.append(Trajectory([Coast(0.0, T, q0, qv)]))
    return p0, v0, centre, Params(R=R, D=D, horizon=T), nbs


def independent_check(pl, centre, params, neighbours):
    """Feasibility of a plan through primitives.exact (not the planner's own checks)."""
    tr = pl.trajectory
    c = centre.extended(tr.t1).restrict(tr.t0, tr.t1)
    g = exact.largest_violation(tr, c, params.D)
    margins = [exact.distance_squared_extrema(tr, n.extended(tr.t1).restrict(tr.t0, tr.t1))[0]
               .value - 4 * params.R**2 for n in neighbours]
    return g.value, min(margins, default=np.inf)


@settings(max_examples=25)
@given(task_cases())
@example((np.zeros(2), np.zeros(2), Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))]),
          Params(R=0.1, D=1.0), []))
def test_task_only_plans_are_feasible_and_certified(case):
    p0, v0, centre, params, nbs = case
    pl = plan(p0, v0, t0=0.0, centre=centre, params=params)
    assert pl.status == "optimal"
    g, _ = independent_check(pl, centre, params, nbs)
    assert g <= FEASIBILITY_ATOL
    assert abs(pl.max_constraint.task - g) <= 1e-9 * (1 + abs(g))
    assert pl.trajectory.t0 == 0.0 and abs(pl.trajectory.t1 - params.horizon) < 1e-12
    np.testing.assert_allclose(pl.trajectory.position(0.0), p0, atol=1e-12)
    np.testing.assert_allclose(pl.trajectory.velocity(0.0), v0, atol=1e-12)
    assert abs(pl.energy - pl.trajectory.energy()) <= 1e-9 * (1 + pl.energy)
    assert pl.slack_cost == 0.0
    Trajectory(pl.trajectory.arcs)  # the validating constructor: arcs meet in p and v
    # Free terminal state: the plan ends with u(tf) = 0 unless it is a tracking arc.
    if "tracking" not in pl.structure:
        assert np.linalg.norm(pl.trajectory.control(pl.tf)) <= 1e-6 * (1 + pl.energy)


@settings(max_examples=6)
@given(task_cases(neighbours=6))
def test_plans_with_neighbours_are_safe(case):
    p0, v0, centre, params, nbs = case
    pl = plan(p0, v0, t0=0.0, centre=centre, params=params, neighbours=nbs)
    g, m = independent_check(pl, centre, params, nbs)
    if pl.status == "optimal":
        assert g <= FEASIBILITY_ATOL
    if pl.status != "infeasible":
        assert m >= -FEASIBILITY_ATOL
        assert abs(pl.max_constraint.safety - m) <= 1e-8 * (1 + abs(m))
    Trajectory(pl.trajectory.arcs)


def test_coast_when_feasible():
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.array([1.0, 0.0]))])
    pl = plan([0.3, 0.1], [1.0, 0.0], t0=0.0, centre=centre, params=Params(R=0.1, D=1.0))
    assert pl.structure == "coast" and pl.kinds == ("coast",) and pl.energy == 0.0
    assert pl.certified and pl.status == "optimal"
    assert pl.junctions.shape == (0,)


def test_terminal_touch_matches_primitive():
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    p0, v0 = np.array([0.2, 0.0]), np.array([1.5, 0.3])
    pl = plan(p0, v0, t0=0.0, centre=centre, params=Params(R=0.1, D=1.0))
    ref = junctions.terminal_touch(0.0, p0, v0, 1.0, np.zeros(2), 1.0)
    assert pl.structure == "terminal-touch" and pl.certified
    assert abs(pl.energy - ref.energy()) <= 1e-12
    assert abs(pl.max_constraint.task) <= 1e-9


def test_interior_touch_keeps_control_continuous():
    # The centre accelerates away and then back: the optimum touches the circle mid-horizon.
    centre = Trajectory([Cubic(0.0, 2.0, np.zeros(2), np.array([0.5, 0.8]),
                               np.array([-1.2, 0.4]), np.array([0.3, -0.8]))])
    p0, v0 = np.array([0.4, -0.2]), np.array([2.0, 0.4])
    pl = plan(p0, v0, t0=0.0, centre=centre, params=Params(R=0.1, D=1.0, horizon=2.0))
    assert pl.structure.startswith("touch-set") and pl.certified
    assert len(pl.junctions) >= 1
    assert np.max(pl.trajectory.control_jumps()) <= 1e-8
    assert pl.max_constraint.task <= FEASIBILITY_ATOL


def test_terminal_state_is_reached():
    centre = Trajectory([Coast(0.0, 2.0, np.zeros(2), np.array([1.0, 0.0]))])
    pf, vf = np.array([2.3, 0.4]), np.array([1.0, 0.2])
    pl = plan([0.0, 0.0], [1.0, 0.0], t0=0.0, centre=centre,
              params=Params(R=0.1, D=1.0, horizon=2.0), terminal=(pf, vf))
    assert pl.status == "optimal"
    np.testing.assert_allclose(pl.trajectory.position(2.0), pf, atol=1e-9)
    np.testing.assert_allclose(pl.trajectory.velocity(2.0), vf, atol=1e-9)


def test_terminal_state_with_interior_touch():
    centre = Trajectory([Coast(0.0, 2.0, np.zeros(2), np.zeros(2))])
    pf, vf = np.array([0.0, 0.5]), np.zeros(2)
    # Heading out fast: must turn back inside the circle before going to pf.
    pl = plan([0.0, 0.0], [4.0, 0.0], t0=0.0, centre=centre,
              params=Params(R=0.1, D=1.0, horizon=2.0), terminal=(pf, vf))
    assert pl.status == "optimal"
    assert pl.max_constraint.task <= FEASIBILITY_ATOL
    np.testing.assert_allclose(pl.trajectory.position(2.0), pf, atol=1e-9)
    unconstrained = Cubic.between(0.0, np.zeros(2), np.array([4.0, 0.0]), 2.0, pf, vf)
    assert pl.energy > unconstrained.energy()


def test_slack_when_starting_outside():
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    pl = plan([1.5, 0.0], [0.0, 0.0], t0=0.0, centre=centre, params=Params(R=0.1, D=1.0))
    assert pl.status == "slack"
    assert pl.slack_cost > 0.0
    assert pl.trajectory.position(1.0) @ pl.trajectory.position(1.0) <= 1.0 + 1e-7


def test_boundary_moving_outward_needs_slack():
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    pl = plan([1.0, 0.0], [0.5, 0.0], t0=0.0, centre=centre, params=Params(R=0.1, D=1.0))
    assert pl.status == "slack"


def test_boundary_moving_tangentially_is_hard_feasible():
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    pl = plan([1.0, 0.0], [0.0, 0.5], t0=0.0, centre=centre, params=Params(R=0.1, D=1.0))
    assert pl.status == "optimal"
    assert pl.max_constraint.task <= FEASIBILITY_ATOL


def test_zero_relative_velocity_and_static_centre():
    centre = Trajectory([Coast(0.0, 1.0, np.array([1.0, 1.0]), np.zeros(2))])
    pl = plan([1.5, 1.0], [0.0, 0.0], t0=0.0, centre=centre, params=Params(R=0.1, D=1.0))
    assert pl.structure == "coast" and pl.energy == 0.0


def test_short_centre_prediction_is_coasted():
    centre = Trajectory([Coast(0.0, 0.2, np.zeros(2), np.array([1.0, 0.0]))])
    pl = plan([0.0, 0.0], [1.0, 0.0], t0=0.1, centre=centre, params=Params(R=0.1, D=1.0),
              horizon=3.0)
    assert pl.structure == "coast" and abs(pl.tf - 3.1) < 1e-12


def test_very_short_horizon():
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    pl = plan([0.9, 0.0], [5.0, 0.0], t0=0.0, centre=centre, params=Params(R=0.1, D=1.0),
              horizon=1e-3)
    assert pl.status == "optimal" and pl.max_constraint.task <= FEASIBILITY_ATOL


def test_coincident_neighbour_is_rejected():
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    nb = Trajectory([Coast(0.0, 1.0, np.array([0.2, 0.0]), np.zeros(2))])
    with pytest.raises(ValueError, match="neighbours\\[0\\]"):
        plan([0.2, 0.0], [0.0, 0.0], t0=0.0, centre=centre, params=Params(R=0.1, D=1.0),
             neighbours=[nb])


def test_neighbour_already_too_close_gets_a_separating_plan():
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    nb = Trajectory([Coast(0.0, 1.0, np.array([0.25, 0.0]), np.zeros(2))])
    pl = plan([0.2, 0.0], [0.0, 0.0], t0=0.0, centre=centre, params=Params(R=0.1, D=1.0),
              neighbours=[nb])
    assert pl.status == "separating" and not pl.ok and "2R" in pl.message
    # no limits: the shortest push of the ladder, an eighth of the horizon
    assert pl.safe_from == pytest.approx(0.125) and pl.safe_until == pytest.approx(1.0)
    margin, _, _ = vexact.safety_margin(pl.trajectory, [nb], 0.1, pl.safe_from, pl.safe_until)
    assert margin >= -FEASIBILITY_ATOL


def test_head_on_neighbour_is_avoided():
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    nb = Trajectory([Coast(0.0, 1.0, np.array([0.8, 0.0]), np.array([-1.0, 0.0]))])
    pl = plan([-0.2, 0.0], [0.4, 0.0], t0=0.0, centre=centre, params=Params(R=0.1, D=1.0),
              neighbours=[nb])
    assert pl.status == "optimal"
    assert pl.max_constraint.safety >= -FEASIBILITY_ATOL


@pytest.mark.parametrize(("kw", "exc", "word"), [
    ({"p0": [np.nan, 0.0]}, ValueError, "p0"),
    ({"p0": [0.0, 0.0, 0.0], "v0": [0.0, 0.0, 0.0]}, ValueError, "dimension"),
    ({"v0": [0.0]}, ValueError, "v0"),
    ({"t0": "now"}, TypeError, "t0"),
    ({"horizon": -1.0}, ValueError, "horizon"),
    ({"params": {"R": 0.1}}, TypeError, "params"),
    ({"centre": "c"}, TypeError, "centre"),
    ({"neighbours": ["x"]}, TypeError, "neighbours"),
    ({"terminal": ([0.0, 0.0],)}, ValueError, "terminal"),
    ({"terminal": ([0.0, np.inf], [0.0, 0.0])}, ValueError, "terminal"),
])
def test_validation(kw, exc, word):
    args = {"p0": [0.0, 0.0], "v0": [0.0, 0.0], "t0": 0.0,
            "centre": Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))]),
            "params": Params(R=0.1, D=1.0)} | kw
    p0, v0 = args.pop("p0"), args.pop("v0")
    with pytest.raises(exc, match=word):
        plan(p0, v0, **args)


def test_prediction_starting_late_is_rejected():
    centre = Trajectory([Coast(1.0, 2.0, np.zeros(2), np.zeros(2))])
    with pytest.raises(ValueError, match="starts"):
        plan([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=centre, params=Params(R=0.1, D=1.0))


def test_three_dimensions():
    centre = Trajectory([Cubic(0.0, 1.0, np.zeros(3), np.array([1.0, 0.0, 0.5]),
                               np.array([0.0, 0.5, 0.0]), np.zeros(3))])
    pl = plan([0.1, 0.2, -0.1], [2.0, -0.5, 0.5], t0=0.0, centre=centre,
              params=Params(R=0.1, D=1.0))
    assert pl.status == "optimal" and pl.trajectory.dim == 3
    assert pl.max_constraint.task <= FEASIBILITY_ATOL


# A boid at rest with |u| <= 0.4 can move at most 0.2 t^2 by time t. A neighbour closing
# head-on at 2 m/s from x = x0 is at the boid's start at t = x0 / 2; when that is <= 1.58 s
# every reachable place is then within 2R = 0.5 m of it, so no plan reaching that time is
# safe. Before it, the neighbour is far enough for staying put to be safe.
_BOXED_PARAMS = Params(R=0.25, D=1.0, u_max=0.4, horizon=2.0)
_STILL = Trajectory([Coast(0.0, 2.0, np.zeros(2), np.zeros(2))])


@pytest.mark.parametrize(("x0", "expect"), [(2.0, 0.5), (3.0, 1.0)])
def test_boxed_in_boid_gets_a_plan_safe_over_the_longest_stretch_that_has_one(x0, expect):
    # x0 = 2: met at t = 1 (reach 0.2 m), so no stretch of 1 s or more is safe; over the
    # first 0.5 s the neighbour stays >= 1 m away: the quarter, 0.5 s.
    # x0 = 3: met at t = 1.5 (reach 0.45 m); at t = 1 it is still 1 m away: the half, 1 s.
    nb = Trajectory([Coast(0.0, 2.0, np.array([x0, 0.0]), np.array([-2.0, 0.0]))])
    pl = plan([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=_STILL, params=_BOXED_PARAMS,
              neighbours=[nb])
    assert pl.status == "partial" and not pl.ok, pl.message
    assert pl.safe_until == pytest.approx(expect)
    # the structure in fields: the first stretch's own structure and status
    assert pl.stretch_status in ("optimal", "slack") and "@" not in pl.structure
    assert pl.description == f"partial@{expect:g}s:{pl.structure}"
    assert f"first {expect:g} s" in pl.message
    assert pl.trajectory.t0 == 0.0 and pl.trajectory.t1 == pytest.approx(2.0)
    # safe and within the limits up to safe_until (exact closest approach), not after
    margin, _, _ = vexact.safety_margin(pl.trajectory, [nb], _BOXED_PARAMS.R, 0.0,
                                        pl.safe_until)
    assert margin >= -FEASIBILITY_ATOL
    assert pl.max_constraint.safety < 0.0  # over the whole horizon: it cannot be kept
    times = np.linspace(0.0, 2.0, 2001)
    assert np.linalg.norm(pl.trajectory.control(times), axis=-1).max() <= 0.4 + 1e-9
    # after safe_until the plan coasts
    late = times[times > pl.safe_until + 1e-9]
    np.testing.assert_allclose(pl.trajectory.control(late), 0.0, atol=1e-12)


def test_boid_boxed_in_from_the_start_is_infeasible():
    # Contact at t = 0.09 s, before the shortest stretch (an eighth of 2 s) ends.
    nb = Trajectory([Coast(0.0, 2.0, np.array([1.4, 0.0]), np.array([-10.0, 0.0]))])
    pl = plan([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=_STILL, params=_BOXED_PARAMS,
              neighbours=[nb])
    assert pl.status == "infeasible" and pl.safe_until is None


def test_full_plans_are_safe_until_the_horizon_ends():
    pl = plan([0.0, 0.0], [0.1, 0.0], t0=0.5, centre=_STILL, params=_BOXED_PARAMS)
    assert pl.status == "optimal" and pl.ok and pl.safe_until == pytest.approx(2.5)


_SEPARATE = Params(R=0.25, D=1.5, u_max=2.0, v_max=2.0, horizon=2.0)


@pytest.mark.parametrize("gap, closing, tau", [(0.3, 0.4, 1.0), (0.5, 0.4, 0.5), (0.3, 0.0, 0.5)])
def test_boid_in_contact_is_pushed_apart_then_plans_safely(gap, closing, tau):
    # A neighbour `gap` ahead on the x axis (closer than 2R = 0.5, or at 2R) coming at
    # `closing` m/s. Pushing straight back with |u| = a for tau puts it
    # gap - closing * tau + a tau^2 / 2 away, so the push to 2R (1 + 1%) = 0.505 needs
    # a = 2 (0.505 - gap + closing tau) / tau^2: (0.3, 0.4): 9.76, 3.24, 1.21 for
    # tau = 0.25, 0.5, 1 -- the first within u_max = 2 is tau = 1; (0.5, 0.4): 3.36, 1.64
    # -> 0.5; (0.3, 0): 6.56, 1.64 -> 0.5.
    nb = Trajectory([Coast(0.0, 2.0, np.array([gap, 0.0]), np.array([-closing, 0.0]))])
    pl = plan([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=_STILL, params=_SEPARATE, neighbours=[nb])
    assert pl.status == "separating" and not pl.ok, pl.message
    assert pl.stretch_status in ("optimal", "slack", "partial") and "@" not in pl.structure
    assert pl.description.startswith(f"separating@{tau:g}s:")
    assert pl.description.endswith(pl.structure)
    assert pl.safe_from == pytest.approx(tau) and pl.safe_until == pytest.approx(2.0)
    a = 2.0 * (0.505 - gap + closing * tau) / tau**2
    push = np.linspace(0.0, tau, 9)[:-1]
    np.testing.assert_allclose(pl.trajectory.control(push), np.tile([-a, 0.0], (8, 1)),
                               atol=1e-9)
    # at least 2R apart from the end of the push on (exact closest approach), within the
    # limits over the whole plan (exact extrema)
    margin, _, _ = vexact.safety_margin(pl.trajectory, [nb], 0.25, pl.safe_from, 2.0)
    assert margin >= -FEASIBILITY_ATOL
    assert exact.control_extrema(pl.trajectory)[1].value <= 2.0 * (1 + 1e-9)
    assert exact.speed_extrema(pl.trajectory)[1].value <= 2.0 * (1 + 1e-9)
    energy = 0.5 * a**2 * tau
    assert pl.energy >= energy - 1e-9


def test_boid_in_contact_that_no_push_separates_is_infeasible():
    # u_max = 0.1: the push of 1 s would need |u| = 1.21 (see above)
    nb = Trajectory([Coast(0.0, 2.0, np.array([0.3, 0.0]), np.array([-0.4, 0.0]))])
    prm = Params(R=0.25, D=1.5, u_max=0.1, horizon=2.0)
    pl = plan([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=_STILL, params=prm, neighbours=[nb])
    assert pl.status == "infeasible" and pl.safe_until is None and pl.safe_from is None
    assert "no push" in pl.message


def test_push_is_away_from_the_neighbours_or_from_the_closest_when_they_cancel():
    np.testing.assert_allclose(push_direction(np.zeros(2), np.array([[1.0, 0.0], [0.0, 1.0]])),
                               -np.ones(2) / np.sqrt(2.0))
    # squeezed between two: the sum nearly cancels, so away from the closer one
    np.testing.assert_allclose(push_direction(np.zeros(2), np.array([[0.3, 0.0], [-0.31, 0.0]])),
                               [-1.0, 0.0])


# ----------------------------------------------------------------------------- the pieces of plan
# prepare (the validated problem), hint_points (a warm start's points) and solve_problem (plan
# on a built problem, with the partial and separating fallbacks as switches).
def _pieces_at(pieces, t: float) -> np.ndarray:
    b, c = np.asarray(pieces.breaks), np.asarray(pieces.coeffs)
    k = int(np.clip(np.searchsorted(b, t, side="right") - 1, 0, c.shape[0] - 1))
    return sum(c[k, i] * (t - b[k]) ** i for i in range(c.shape[1]))


def test_prepare_builds_the_problem_on_the_horizon_from_the_predictions():
    first = Cubic(0.0, 0.6, np.zeros(2), np.array([1.0, 0.0]), np.array([0.0, 0.5]),
                  np.zeros(2))
    centre = Trajectory([first, Coast(0.6, 0.8, first.position(0.6), first.velocity(0.6))])
    nb = Trajectory([Coast(-1.0, 0.5, np.array([1.0, 1.0]), np.array([0.0, -1.0]))])
    problem = prepare([0.1, 0.0], [0.0, 0.2], t0=0.25, centre=centre,
                      params=Params(R=0.1, D=1.0), neighbours=[nb], horizon=1.0)
    assert problem.t0 == 0.25 and problem.tf == 1.25 and problem.horizon == 1.0
    grid = np.asarray(problem.grid)
    assert grid[0] == 0.25 and grid[-1] == 1.25 and np.all(np.diff(grid) > 0)
    assert {0.5, 0.6, 0.8} <= set(np.round(grid, 12).tolist())  # every prediction's breaks
    np.testing.assert_array_equal(problem.p0, [0.1, 0.0])
    assert problem.terminal is None and len(problem.neighbours) == 1
    # the predictions on the horizon, coasted past their ends
    for t in np.linspace(0.25, 1.25, 11):
        c = centre.position(min(t, 0.8)) + (t - min(t, 0.8)) * centre.velocity(0.8)
        np.testing.assert_allclose(_pieces_at(problem.centre, t), c, atol=1e-12)
        q = nb.position(min(t, 0.5)) + (t - min(t, 0.5)) * nb.velocity(0.5)
        np.testing.assert_allclose(_pieces_at(problem.neighbours[0], t), q, atol=1e-12)


def test_prepare_defaults_to_the_params_horizon_and_validates_the_terminal_state():
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    prm = Params(R=0.1, D=1.0, horizon=1.5)
    problem = prepare([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=centre, params=prm,
                      terminal=(None, [1.0, 0.0]))
    assert problem.tf == 1.5
    assert problem.terminal[0] is None
    np.testing.assert_array_equal(problem.terminal[1], [1.0, 0.0])
    with pytest.raises(ValueError, match=r"terminal\[1\]"):
        prepare([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=centre, params=prm,
                terminal=([0.0, 0.0], [0.0, 0.0, 0.0]))
    with pytest.raises(ValueError, match="horizon"):
        prepare([0.0, 0.0], [0.0, 0.0], t0=1e20, centre=centre, params=prm, horizon=1e-9)


def test_plan_is_solve_problem_on_the_prepared_problem():
    rng = np.random.default_rng(11)
    for _ in range(5):
        cv = rng.uniform(-1.0, 1.0, 2)
        centre = Trajectory([Cubic(0.0, 1.0, np.zeros(2), cv, rng.uniform(-0.5, 0.5, 2),
                                   np.zeros(2))])
        nbs = [Trajectory([Coast(0.0, 1.0, rng.uniform(-1.5, 1.5, 2), cv)]) for _ in range(3)]
        p0, v0 = rng.uniform(-0.5, 0.5, 2), cv + rng.uniform(-1.0, 1.0, 2)
        prm = Params(R=0.1, D=1.0)
        if min(np.linalg.norm(n.position(0.0) - p0) for n in nbs) < 0.25:
            continue
        a = plan(p0, v0, t0=0.0, centre=centre, params=prm, neighbours=nbs)
        b = solve_problem(prepare(p0, v0, t0=0.0, centre=centre, params=prm, neighbours=nbs))
        assert (a.status, a.structure, a.energy) == (b.status, b.structure, b.energy)


def test_hint_points_sort_drop_the_past_and_normalise():
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    nb = Trajectory([Coast(0.0, 1.0, np.array([0.8, 0.0]), np.array([-1.0, 0.0]))])
    problem = prepare([0.0, 0.0], [0.2, 0.0], t0=0.5, centre=centre,
                      params=Params(R=0.1, D=1.0), neighbours=[nb], horizon=1.0)
    hint = (Point("safety", 1.2, np.int64(0), np.array([0.0, -3.0])),
            Point("task", 0.5),                      # at t0: the past, dropped
            Point("task", 1.6),                      # after tf: dropped
            Point("speed", 0.9, 4, np.array([1.0, 0.0])),
            Point("task", 1.5))                      # at tf: kept
    pts = hint_points(problem, hint)
    assert [p.kind for p in pts] == ["speed", "safety", "task"]
    assert [p.time for p in pts] == [0.9, 1.2, 1.5]
    speed, safety, _ = pts
    assert speed.neighbour == -1 and speed.normal is None
    assert safety.neighbour == 0 and type(safety.neighbour) is int
    np.testing.assert_allclose(safety.normal, [0.0, -1.0])
    assert hint_points(problem, None) == () and hint_points(problem, ()) == ()
    assert set(HINT_KINDS) >= {"task", "safety", "speed"}


def test_solve_problem_without_the_fallbacks_reports_infeasible():
    # in contact at t0: the separating plan, or infeasible without it
    nb = Trajectory([Coast(0.0, 2.0, np.array([0.3, 0.0]), np.array([-0.4, 0.0]))])
    contact = prepare([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=_STILL, params=_SEPARATE,
                      neighbours=[nb])
    assert solve_problem(contact).status == "separating"
    off = solve_problem(contact, separate=False)
    assert off.status == "infeasible" and "no plan can be safe" in off.message
    assert "no push" not in off.message
    # boxed in from t = 1 s on: a partial plan, or infeasible without the shorter stretches
    boxed_nb = Trajectory([Coast(0.0, 2.0, np.array([2.0, 0.0]), np.array([-2.0, 0.0]))])
    boxed = prepare([0.0, 0.0], [0.0, 0.0], t0=0.0, centre=_STILL, params=_BOXED_PARAMS,
                    neighbours=[boxed_nb])
    assert solve_problem(boxed).status == "partial"
    whole = solve_problem(boxed, partial=False)
    assert whole.status == "infeasible" and whole.safe_until is None


def _moving_centre() -> Trajectory:
    return Trajectory([Coast(0.0, 1.0, np.array([0.5, 0.0]), np.array([1.0, 0.0]))])


def test_neighbours_none_is_no_neighbours():
    prm = Params(R=0.1, D=1.0, v_max=2.0, u_max=3.0)
    args = dict(t0=0.0, centre=_moving_centre(), params=prm)
    a = plan(np.zeros(2), np.array([0.5, 0.0]), neighbours=None, **args)
    b = plan(np.zeros(2), np.array([0.5, 0.0]), neighbours=(), **args)
    assert (a.status, a.kinds, a.energy) == (b.status, b.kinds, b.energy)
    assert a.max_constraint.safety == np.inf


def test_neighbours_not_iterable_is_a_type_error_naming_it():
    prm = Params(R=0.1, D=1.0)
    with pytest.raises(TypeError, match="^neighbours must be a sequence of Trajectory .*got int"):
        plan(np.zeros(2), np.zeros(2), t0=0.0, centre=_moving_centre(), params=prm, neighbours=3)


@pytest.mark.parametrize("p0", [np.zeros(0), np.zeros((2, 2)), 1.0])
def test_state_shape_wording(p0):
    prm = Params(R=0.1, D=1.0)
    with pytest.raises(ValueError, match=r"^p0 must have shape \(d,\) with d >= 1, got shape"):
        plan(p0, np.zeros(2), t0=0.0, centre=_moving_centre(), params=prm)


def test_plain_numbers_in_messages():
    prm = Params(R=0.1, D=1.0)
    with pytest.raises(ValueError, match=r"^t0 must be a finite number, got nan$"):
        plan(np.zeros(2), np.zeros(2), t0=np.float64("nan"), centre=_moving_centre(), params=prm)
    with pytest.raises(ValueError, match=r"^horizon must be > 0, got -2\.0$"):
        plan(np.zeros(2), np.zeros(2), t0=0.0, centre=_moving_centre(), params=prm,
             horizon=np.float64(-2.0))
