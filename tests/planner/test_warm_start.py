"""Warm-started replans: ``planner.plan(..., hint=...)`` and the flock loop's hints.

A hint is the touch points of a boid's previous plan. It may change which feasible plan the
touch-set search finds (the side a neighbour is passed on), never whether the plan is
feasible; with task points only, the plan is the same certified optimum.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from planner import FlockConfig
from planner.flock import loop as F
from planner.flock import workers
from planner.flock.loop import simulate
from planner.hybrid import HINT_KINDS, plan
from planner.params import Params
from planner.points import Point
from primitives import Coast, Cubic, Trajectory
from primitives.tolerances import FEASIBILITY_ATOL
from tests.planner.test_hybrid import independent_check


def _chase():
    """A centre that speeds off and brakes: the boid, at rest behind it, touches the circle
    mid-horizon (at t = 0.83 s) and coasts after."""
    centre = Trajectory([Cubic(0.0, 2.0, np.zeros(2), np.array([1.5, 0.0]),
                               np.array([-0.75, 0.0]), np.zeros(2))])
    return np.array([-0.5, 0.0]), np.zeros(2), centre, Params(R=0.1, D=1.0, horizon=2.0)


def test_plan_reports_its_touch_points():
    p0, v0, centre, prm = _chase()
    pl = plan(p0, v0, t0=0.0, centre=centre, params=prm)
    assert pl.structure.startswith("touch-set") and pl.certified
    assert pl.touch_points and all(p.kind in HINT_KINDS for p in pl.touch_points)
    assert all(0.0 < p.time <= pl.tf for p in pl.touch_points)
    coast = plan(p0, v0, t0=0.0, centre=Trajectory([Coast(0.0, 2.0, p0, v0)]), params=prm)
    assert coast.structure == "coast" and coast.touch_points == ()


@st.composite
def chase_cases(draw):
    """:func:`_chase` turned and scaled at random, the boid starting anywhere behind."""
    th = draw(st.floats(0.0, 2 * np.pi))
    e = np.array([np.cos(th), np.sin(th)])
    n = np.array([-e[1], e[0]])
    speed = draw(st.floats(1.0, 2.0))
    brake = draw(st.floats(0.3, 0.6)) * speed
    side = draw(st.floats(-0.3, 0.3))
    jerk = draw(st.floats(-0.2, 0.2))
    centre = Trajectory([Cubic(0.0, 2.0, np.zeros(2), speed * e, -brake * e + side * n,
                               jerk * n)])
    p0 = -draw(st.floats(0.2, 0.7)) * e + draw(st.floats(-0.3, 0.3)) * n
    v0 = draw(st.floats(-0.3, 0.3)) * e
    return p0, v0, centre, Params(R=0.1, D=1.0, horizon=2.0)


@settings(max_examples=15, deadline=None)
@given(chase_cases(), st.floats(-0.2, 0.2))
def test_task_hint_gives_the_same_certified_optimum(case, shift):
    """The finite problems are relaxations whatever points they start from, so the search
    ends at the same unique optimum: hinted with the plan's own points, or with those points
    moved in time."""
    p0, v0, centre, params = case
    cold = plan(p0, v0, t0=0.0, centre=centre, params=params)
    assume(cold.certified and cold.touch_points)
    for hint in (cold.touch_points,
                 tuple(dataclasses.replace(p, time=p.time + shift * params.horizon)
                       for p in cold.touch_points)):
        warm = plan(p0, v0, t0=0.0, centre=centre, params=params, hint=hint)
        assert warm.status == "optimal" and warm.certified
        assert warm.energy == pytest.approx(cold.energy, rel=1e-7, abs=1e-12)
        g, _ = independent_check(warm, centre, params, [])
        assert g <= FEASIBILITY_ATOL


def _head_on(offset: float = 0.15):
    """A neighbour flying at the boid, its path ``offset`` to the side of the boid's."""
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    nb = Trajectory([Coast(0.0, 1.0, np.array([0.8, offset]), np.array([-1.0, 0.0]))])
    return np.array([-0.2, 0.0]), np.array([0.4, 0.0]), centre, Params(R=0.1, D=1.0), [nb]


def _side(pl, nb, t):
    return np.sign((pl.trajectory.position(t) - nb.position(t))[1])


def test_a_hint_on_either_side_gives_a_safe_plan_on_that_side():
    # The coast would pass 0.15 m from the neighbour's centre (R < 0.15 < 2R): the cold
    # search ducks below it; hinted the other way, the plan goes round above, dearer.
    p0, v0, centre, prm, nbs = _head_on()
    cold = plan(p0, v0, t0=0.0, centre=centre, params=prm, neighbours=nbs)
    safety = [p for p in cold.touch_points if p.kind == "safety"]
    assert cold.status == "optimal" and safety
    t = safety[0].time
    assert _side(cold, nbs[0], t) == -1.0
    for sign in (1.0, -1.0):
        hint = tuple(dataclasses.replace(p, normal=sign * p.normal) for p in safety)
        warm = plan(p0, v0, t0=0.0, centre=centre, params=prm, neighbours=nbs, hint=hint)
        assert warm.status == "optimal"
        g, m = independent_check(warm, centre, prm, nbs)
        assert g <= FEASIBILITY_ATOL and m >= -FEASIBILITY_ATOL
        assert _side(warm, nbs[0], t) == -sign
        if sign == 1.0:
            assert warm.energy == pytest.approx(cold.energy, rel=1e-6)
        else:
            assert warm.energy > 2.0 * cold.energy


def test_a_deep_pass_still_tries_both_sides():
    # Through the middle of the disc (closer than R) either side may be the cheaper, and
    # the other side is tried whatever the hint says: both hints end on the cold plan's
    # side, at its energy to within the local search's spread (0.05 % here).
    p0, v0, centre, prm, nbs = _head_on(0.02)
    cold = plan(p0, v0, t0=0.0, centre=centre, params=prm, neighbours=nbs)
    safety = [p for p in cold.touch_points if p.kind == "safety"]
    t = safety[0].time
    for sign in (1.0, -1.0):
        hint = tuple(dataclasses.replace(p, normal=sign * p.normal) for p in safety)
        warm = plan(p0, v0, t0=0.0, centre=centre, params=prm, neighbours=nbs, hint=hint)
        assert _side(warm, nbs[0], t) == _side(cold, nbs[0], t)
        assert warm.energy == pytest.approx(cold.energy, rel=1e-2)
        _, m = independent_check(warm, centre, prm, nbs)
        assert m >= -FEASIBILITY_ATOL


def test_points_outside_the_horizon_are_dropped():
    p0, v0, centre, prm = _chase()
    cold = plan(p0, v0, t0=0.0, centre=centre, params=prm)
    stale = (Point("task", -0.5), Point("task", 0.0), Point("task", 7.0))
    warm = plan(p0, v0, t0=0.0, centre=centre, params=prm, hint=stale)
    assert warm.energy == cold.energy and warm.structure == cold.structure


@pytest.mark.parametrize(("hint", "exc", "pattern"), [
    ((0.5,), TypeError, r"hint\[0\] must be a planner.points.Point, got float"),
    ((Point("terminal", 0.5),), ValueError, r"hint\[0\].kind must be one of"),
    ((Point("task", float("nan")),), ValueError, r"hint\[0\].time must be a finite number"),
    ((Point("task", 0.5), Point("safety", 0.5, 3, np.array([1.0, 0.0]))), ValueError,
     r"hint\[1\].neighbour must index one of the 1 neighbours, got 3"),
    ((Point("safety", 0.5, 0, np.zeros(2)),), ValueError, r"hint\[0\].normal must be a non-zero"),
    ((Point("safety", 0.5, 0, np.ones(3)),), ValueError, r"hint\[0\].normal must have shape"),
])
def test_bad_hints_are_rejected(hint, exc, pattern):
    p0, v0, centre, prm, nbs = _head_on()
    with pytest.raises(exc, match=pattern):
        plan(p0, v0, t0=0.0, centre=centre, params=prm, neighbours=nbs, hint=hint)


# -- the flock loop ---------------------------------------------------------------------------
@dataclass
class _HintedPlan:
    trajectory: Trajectory
    touch_points: tuple
    status: str = "optimal"
    slack_cost: float = 0.0
    message: str = ""


class _Recorder:
    """Coasts, and names every neighbour it is given in a safety point (with a task point),
    so the next call's hint shows how the loop re-indexed them. Boids are told apart by
    their straight-line motion."""

    warm_start = True

    def __init__(self, p, v):
        self.p, self.v = p, v
        self.calls = []

    def who(self, x, t):
        return int(np.argmin(np.linalg.norm(self.p + self.v * t - x, axis=1)))

    def plan(self, p0, v0, *, t0, centre, neighbours, horizon, hint=None):
        ids = [self.who(nb.position(t0), t0) for nb in neighbours]
        self.calls.append((self.who(p0, t0), t0, ids, hint))
        pts = (Point("task", t0 + 0.9 * horizon),) + tuple(
            Point("safety", t0 + 0.9 * horizon, k, np.array([1.0, 0.0]))
            for k in range(len(neighbours)))
        return _HintedPlan(Trajectory.coast(t0, t0 + horizon, p0, v0), pts)


def test_the_loop_passes_each_boid_its_previous_points_reindexed():
    cfg = FlockConfig(n=8, k=3, R=0.1, D=2.0, horizon=1.0, replan_period=0.5, duration=3.0,
                      policy="periodic", seed=3)
    p, v = F._initial_state(cfg)
    ctrl = _Recorder(p, v)
    simulate(cfg, controller=ctrl)
    last: dict[int, tuple] = {}
    remapped = 0
    for boid, _t0, ids, hint in ctrl.calls:
        if boid not in last:
            assert hint is None
        else:
            prev_ids = last[boid]
            kinds = [q.kind for q in hint]
            assert kinds.count("task") == 1
            named = sorted(ids[q.neighbour] for q in hint if q.kind == "safety")
            assert named == sorted(set(prev_ids) & set(ids))  # the same boids, re-indexed
            remapped += any(ids[q.neighbour] != prev_ids[q.neighbour] if
                            q.neighbour < len(prev_ids) else True
                            for q in hint if q.kind == "safety")
        last[boid] = ids
    assert remapped > 0  # some neighbour changed place in the list


def test_warm_start_is_a_config_switch():
    with pytest.raises(TypeError, match="warm_start must be True or False, got 'yes'"):
        FlockConfig(n=4, k=2, R=0.1, D=1.0, warm_start="yes")
    cfg = FlockConfig(n=4, k=2, R=0.1, D=1.0, duration=1.0, warm_start=False)
    res = simulate(cfg)
    assert res.config["warm_start"] is False and res.metrics["collisions"] == 0
    from planner.cli import build_simulate_parser, config_from_args
    args = build_simulate_parser().parse_args(["--warm-start", "false"])
    assert config_from_args(args).warm_start is False


# -- parallel batches ---------------------------------------------------------------------------
def test_parallel_batches_give_the_same_flock(monkeypatch):
    """With workers the batch's first plans are made in other processes; every boid still
    plans against the plans from before its batch (or, when an earlier batch-mate's horizon
    check refreshed one of its predictions, again in turn), so the run is the same."""
    cfg = FlockConfig(n=12, k=4, R=0.25, D=1.5, duration=2.0, seed=1)
    one = simulate(cfg)
    sent = []
    real = workers.Workers.imap

    def counted(self, calls):
        sent.append(len(calls))
        return real(self, calls)

    monkeypatch.setattr(workers.Workers, "imap", counted)
    two = simulate(dataclasses.replace(cfg, workers=2))
    assert sent and sum(sent) >= 12  # the pool planned whole batches
    assert np.array_equal(one.positions, two.positions)
    assert np.array_equal(one.energy, two.energy)
    assert [(e.time, e.boid, e.kind, e.detail) for e in one.events] == \
        [(e.time, e.boid, e.kind, e.detail) for e in two.events]
    assert two.config["workers"] == 2


class _Raising:
    def plan(self, p0, v0, *, t0, centre, neighbours, horizon):
        raise ValueError("this controller cannot plan")


def test_workers_are_validated_and_pass_errors_on():
    with pytest.raises(ValueError, match="workers must be >= 1, got 0"):
        FlockConfig(n=4, k=2, R=0.1, D=1.0, workers=0)
    with pytest.raises(TypeError, match="workers must be an integer"):
        FlockConfig(n=4, k=2, R=0.1, D=1.0, workers=1.5)
    cfg = FlockConfig(n=6, k=2, R=0.1, D=1.0, duration=0.5, workers=2)
    with pytest.raises(ValueError, match="this controller cannot plan"):
        simulate(cfg, controller=_Raising())
