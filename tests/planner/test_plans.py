"""Tests for planner.plans: the one constraint-summary record, the status table, and a
plan's structure as fields."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import planner
from planner import feasibility, plans
from planner.hybrid import prepare
from planner.params import Params
from planner.plan_tolerances import LIMIT_RTOL
from planner.plans import STATUSES, ConstraintSummary, Plan
from primitives import Coast, Trajectory

_STILL = Trajectory([Coast(0.0, 2.0, np.zeros(2), np.zeros(2))])
NINE = ("task", "task_time", "safety", "safety_time", "safety_neighbour", "speed",
        "speed_time", "control", "control_time")


def _coast(t1: float = 2.0) -> Trajectory:
    return Trajectory([Coast(0.0, t1, np.zeros(2), np.array([0.1, 0.0]))])


def test_one_constraint_summary_record():
    assert not hasattr(feasibility, "Check")
    names = tuple(f.name for f in dataclasses.fields(ConstraintSummary))
    assert names[:9] == NINE and names[9:] == ("v_max", "u_max", "exact")
    prm = Params(R=0.25, D=1.5, v_max=2.0, u_max=3.0, horizon=2.0)
    nb = Trajectory([Coast(0.0, 2.0, np.array([1.0, 0.0]), np.zeros(2))])
    problem = prepare(np.zeros(2), np.zeros(2), t0=0.0, centre=_STILL, params=prm,
                      neighbours=[nb])
    chk = feasibility.check(problem, feasibility.pc.from_trajectory(_coast(), 0.0, 2.0))
    assert type(chk) is ConstraintSummary and chk.exact and chk.feasible
    assert (chk.v_max, chk.u_max, chk.safety_neighbour) == (2.0, 3.0, 0)
    pl = planner.plan(np.zeros(2), np.zeros(2), t0=0.0, centre=_STILL, params=prm,
                      neighbours=[nb])
    assert type(pl.max_constraint) is ConstraintSummary
    assert planner.ConstraintSummary is ConstraintSummary


def test_limits_are_judged_with_the_limit_tolerance():
    base = ConstraintSummary(-1.0, 0.0, 1.0, 0.0, 0, 2.0, 0.0, 3.0, 0.0)
    assert base.feasible  # no limits
    at = dataclasses.replace(base, v_max=2.0 / (1 + LIMIT_RTOL), u_max=3.0)
    assert at.speed_ok and at.control_ok
    over = dataclasses.replace(base, v_max=2.0 / (1 + 2 * LIMIT_RTOL), u_max=2.9)
    assert not over.speed_ok and not over.control_ok and over.task_ok and over.safety_ok
    assert not dataclasses.replace(base, safety=-1.0).hard_but_task
    assert not dataclasses.replace(base, task=1.0).feasible
    assert dataclasses.replace(base, task=1.0).hard_but_task


def test_statuses_table():
    assert list(STATUSES) == ["optimal", "slack", "partial", "separating", "infeasible"]
    assert all(isinstance(m, str) and len(m) > 40 for m in STATUSES.values())
    with pytest.raises(TypeError):
        STATUSES["new"] = "no"  # type: ignore[index]
    # the module's documentation is that table
    doc = " ".join(plans.__doc__.split())
    for status, meaning in STATUSES.items():
        assert f"``{status!r}`` {meaning}" in doc


def test_plan_validates_its_status():
    with pytest.raises(ValueError, match="^status must be one of 'optimal', .*got 'great'$"):
        Plan(_coast(), 0.0, 0.0, "great", "")
    for status in STATUSES:
        assert Plan(_coast(), 0.0, 0.0, status, "").status == status


def test_description_is_built_from_the_fields():
    traj = _coast()
    full = Plan(traj, 0.0, 0.0, "optimal", "", structure="touch-set[task]", safe_until=2.0,
                safe_from=0.0)
    assert full.description == "touch-set[task]"
    part = Plan(traj, 0.0, 0.0, "partial", "", structure="coast", safe_until=0.5, safe_from=0.0,
                stretch_status="slack")
    assert part.description == "partial@0.5s:coast"
    sep = Plan(traj, 0.0, 0.0, "separating", "", structure="coast", safe_until=2.0,
               safe_from=0.25, stretch_status="optimal")
    assert sep.description == "separating@0.25s:coast"
    both = dataclasses.replace(sep, safe_until=1.125, stretch_status="slack")
    assert both.description == "separating@0.25s:partial@0.875s:coast"
    none = Plan(traj, 0.0, 0.0, "infeasible", "", structure="coast")
    assert none.description == "coast"


def test_summary_is_computed_once_when_lazy():
    calls = []
    s = ConstraintSummary(-1.0, 0.0, 1.0, 0.0, 0, 0.0, 0.0, 0.0, 0.0)

    def later():
        calls.append(1)
        return s

    pl = Plan(_coast(), 0.0, 0.0, "optimal", "", later)
    assert pl.max_constraint is s and pl.max_constraint is s and calls == [1]
