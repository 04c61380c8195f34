"""planner.touchset.solve_points: one finite problem over given points, checked exactly."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner import Params, touchset
from planner import candidates as cd
from planner.feasibility import check
from planner.hybrid import prepare
from planner.points import Point
from planner.touchset import solve_points
from primitives import mean_trajectory
from primitives import pieces as pc
from primitives.arcs import PolynomialArc
from primitives.trajectory import Trajectory
from verification.strategies import planning_cases

PARAMS = Params(R=0.25, D=1.5, k=4, alpha=10.0, horizon=2.0)


def _head_on():
    """A boid whose coast runs into a neighbour closing in head-on."""
    centre = Trajectory([PolynomialArc(0.0, 2.0, np.array([[0.2, 0.0], [0.5, 0.0]]))])
    nb = Trajectory([PolynomialArc(0.0, 2.0, np.array([[1.6, 0.02], [-0.6, 0.0]]))])
    return prepare(np.array([0.0, 0.0]), np.array([0.6, 0.0]), t0=0.0, centre=centre,
                   params=PARAMS, neighbours=(nb,), horizon=2.0)


def test_no_points_is_the_coast_and_too_few_points_are_infeasible():
    problem = _head_on()
    none = solve_points(problem, ())
    coast = cd.coast(problem)
    assert none.energy == 0.0 and none.rounds == 1
    assert np.allclose(none.pieces.coeffs[0], coast.pieces.coeffs[0], atol=1e-14)
    # the coast runs through the neighbour's disc: the empty point set is not enough
    assert not check(problem, coast.pieces).safety_ok
    assert not none.feasible and not none.certified
    assert none.check.safety < 0.0


def test_the_exchange_points_give_the_exchange_plan_in_one_solve():
    problem = _head_on()
    ts = touchset.plan_touch_set(problem)
    assert ts.feasible and any(p.kind == "safety" for p in ts.points)
    once = solve_points(_head_on(), ts.points)
    assert once.feasible and not once.certified and once.rounds == 1
    assert once.points == ts.points
    assert abs(once.energy - ts.energy) <= 1e-9 * ts.energy
    t = np.linspace(problem.t0, problem.tf, 41)
    assert np.allclose(pc.values(once.pieces, t), pc.values(ts.pieces, t), atol=1e-9)


@settings(deadline=None, max_examples=20)
@given(planning_cases(kinds=("entry",)), st.floats(0.3, 1.0))
def test_one_task_point_is_the_closed_form_touch(case, frac):
    """A single task point at time t is the paper's terminal touch of the horizon cut at t
    (:func:`primitives.symbolic.terminal_touch`, through ``planner.candidates``): the same
    energy, and a coast after it."""
    prm = Params(**case.params)
    centre = mean_trajectory(case.neighbours)
    H = prm.horizon * frac
    problem = prepare(case.p0, case.v0, t0=case.t0, centre=centre, params=prm, horizon=H)
    W = cd.coast_end_offset(problem)
    tt = cd.terminal_touch(problem, W)
    once = solve_points(problem, (Point("task", problem.tf),))
    if tt is None:  # the coast ends inside the circle: the point costs nothing
        assert float(W @ W) <= prm.D**2 * (1.0 + 1e-9)
        assert once.energy <= 1e-12
        return
    assert abs(once.energy - tt.energy) <= 1e-7 * tt.energy + 1e-12
    assert once.certified == once.feasible  # only a task point: a relaxation
