"""The touch-set plans' memo of solved finite problems: it changes no plan."""

from __future__ import annotations

import numpy as np

from planner import Params, dual, finite, touchset
from planner.hybrid import prepare
from primitives.arcs import PolynomialArc
from primitives.trajectory import Trajectory

PARAMS = Params(R=0.25, D=1.5, k=4, alpha=10.0, horizon=2.0)


def _problem(shift: float = 0.0):
    """A boid whose coast passes a neighbour closing in head-on (a safety touch)."""
    centre = Trajectory([PolynomialArc(0.0, 2.0, np.array([[0.2 + shift, 0.0], [0.5, 0.0]]))])
    nb = Trajectory([PolynomialArc(0.0, 2.0, np.array([[1.6, 0.02], [-0.6, 0.0]]))])
    return prepare(np.array([0.0, 0.0]), np.array([0.6, 0.0]), t0=0.0, centre=centre,
                   params=PARAMS, neighbours=(nb,), horizon=2.0)


def _counting(monkeypatch) -> list:
    calls = []
    solve = dual.solve

    def counted(*args, **kwargs):
        calls.append(1)
        return solve(*args, **kwargs)

    monkeypatch.setattr(dual, "solve", counted)
    return calls


def test_a_repeated_plan_is_looked_up_and_unchanged(monkeypatch):
    problem = _problem()
    calls = _counting(monkeypatch)
    first = touchset.plan_touch_set(problem)
    assert calls, "the plan solves finite problems"
    assert any(p.kind == "safety" for p in first.points)
    solved = len(calls)
    again = touchset.plan_touch_set(problem)
    assert len(calls) == solved  # every finite problem was looked up
    assert again.energy == first.energy and again.feasible == first.feasible
    assert [(p.kind, p.time) for p in again.points] == [(p.kind, p.time) for p in first.points]


def test_the_memo_is_per_problem_and_bounded():
    first = _problem()
    ts = touchset.plan_touch_set(first)
    # an equal problem built anew is solved anew (the memo is by identity) to the same plan
    assert touchset.plan_touch_set(_problem()).energy == ts.energy
    for k in range(finite._SOLVED_PROBLEMS + 2):
        touchset.plan_touch_set(_problem(0.01 * (k + 1)))
    assert len(finite._SOLVED) <= finite._SOLVED_PROBLEMS
    assert all(entry[0] is not first for entry in finite._SOLVED.values())
