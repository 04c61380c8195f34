"""The drop search over a touch-set plan's safety points (planner.drop_search)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner import FlockConfig
from planner.drop_search import drop_search, seed_normals
from planner.flock.controllers import HybridPlanner
from planner.hybrid import plan, prepare
from planner.params import Params
from planner.points import Point
from planner.tolerances import SAFETY_ATOL, TASK_ATOL
from primitives import Cubic, PolynomialArc, Trajectory, mean_trajectory
from verification import continuous, oracle
from verification.strategies import planning_cases


def _trajectory(arcs) -> Trajectory:
    return Trajectory([PolynomialArc(t0, t1, np.array(c)) for t0, t1, c in arcs])


# A replan recorded in the default flock (FlockConfig.default() with n = 100, seed 0, at
# t = 1.5 s): nine neighbours, the coast runs through neighbour 0's disc. The exchange
# iteration touches neighbour 0 where the coast cuts deepest and then neighbour 1 at the
# horizon's end, and ends in a feasible plan of 0.1287 J; the optimum touches neighbours 0
# and 6 at the horizon's end only and costs 0.0151 J (the direct transcription finds it
# too, and the exchange reaches it from those two points).
DETOUR = json.loads((Path(__file__).resolve().parents[1] / "data" / "detour_boid.json").read_text())
DETOUR_PARAMS = Params(R=0.25, D=1.5, k=6, alpha=10.0, horizon=2.0)


def _detour():
    c = DETOUR
    return (np.array(c["p0"]), np.array(c["v0"]), c["t0"], c["horizon"],
            _trajectory(c["centre"]), tuple(_trajectory(a) for a in c["neighbours"]))


def _exactly_feasible(pl, centre, nbs, params):
    """Independent exact check (verification.continuous): safety by polynomial roots, and the
    task constraint on the plan's own report."""
    margin, _, _ = continuous.safety_margin(pl.trajectory, nbs, params.R)
    assert margin >= -SAFETY_ATOL
    assert pl.max_constraint.task <= TASK_ATOL


def test_drop_search_finds_the_optimum_the_exchange_misses():
    p0, v0, t0, H, centre, nbs = _detour()
    first = plan(p0, v0, t0=t0, centre=centre, params=DETOUR_PARAMS, neighbours=nbs,
                 horizon=H, local_search=False)
    better = plan(p0, v0, t0=t0, centre=centre, params=DETOUR_PARAMS, neighbours=nbs,
                  horizon=H)
    assert first.status == better.status == "optimal"
    for pl in (first, better):
        _exactly_feasible(pl, centre, nbs, DETOUR_PARAMS)
    assert better.energy < 0.2 * first.energy, (better.energy, first.energy)
    # against the direct transcription (constraints at the nodes only: it may sit a little
    # below the continuous optimum, never far above a plan that is this close)
    times = t0 + np.linspace(0.0, H, 121)
    ref = oracle.solve(p0, v0, H, centre.position(times), D=DETOUR_PARAMS.D,
                       R=DETOUR_PARAMS.R, neighbours=np.stack([n.position(times) for n in nbs]),
                       t0=t0)
    assert ref.success
    assert abs(better.energy - ref.energy) <= 0.02 * ref.energy, (better.energy, ref.energy)
    assert first.energy > 5.0 * ref.energy
    # the neighbours the optimum touches, at the horizon's end
    assert {p.neighbour for p in better.touch_points if p.kind == "safety"} == {0, 6}


def test_drop_search_returns_none_without_an_improvement():
    p0, v0, t0, H, centre, nbs = _detour()
    problem = prepare(p0, v0, t0=t0, centre=centre, params=DETOUR_PARAMS, neighbours=nbs,
                      horizon=H)
    best = plan(p0, v0, t0=t0, centre=centre, params=DETOUR_PARAMS, neighbours=nbs, horizon=H)
    assert drop_search(problem, best.touch_points, best.energy) is None
    assert drop_search(problem, (), 1.0) is None  # nothing to drop
    assert seed_normals(()) is None
    n = np.array([0.0, 1.0])
    pts = (Point("task", t0 + 1.0), Point("safety", t0 + 0.5, 2, n),
           Point("safety", t0 + 1.5, 2, -n))
    assert list(seed_normals(pts)) == [2] and seed_normals(pts)[2] is n  # the first point's


def _six_neighbours(seed: int):
    """One boid among six neighbours on cubic plans, the centre their mean (as in a flock)."""
    rng = np.random.default_rng(seed)
    R, T = 0.1, 1.0
    flock_v = rng.normal(size=2)
    nbs = []
    while len(nbs) < 6:
        ang, r = rng.uniform(0, 2 * np.pi), rng.uniform(3 * R, 0.9)
        q = r * np.array([np.cos(ang), np.sin(ang)])
        if any(np.linalg.norm(q - n.position(0.0)) < 2.5 * R for n in nbs):
            continue
        nbs.append(Trajectory([Cubic(0.0, T, q, flock_v + 0.3 * rng.normal(size=2),
                                     0.3 * rng.normal(size=2), 0.2 * rng.normal(size=2))]))
    return np.zeros(2), flock_v + 0.6 * rng.normal(size=2), mean_trajectory(nbs), tuple(nbs)


@settings(deadline=None, max_examples=15)
@given(st.integers(0, 2**32 - 1))
def test_local_search_never_costs_energy_or_safety(seed):
    p0, v0, centre, nbs = _six_neighbours(seed)
    prm = Params(R=0.1, D=1.0, horizon=1.0)
    first = plan(p0, v0, t0=0.0, centre=centre, params=prm, neighbours=nbs, local_search=False)
    better = plan(p0, v0, t0=0.0, centre=centre, params=prm, neighbours=nbs)
    assert better.status == first.status
    if first.status == "optimal":
        _exactly_feasible(better, centre, nbs, prm)
        assert better.energy <= first.energy * (1.0 + 1e-12)


def test_local_search_is_a_switch_of_the_controller_and_the_config():
    # off by default in the flock (it costs planner time there for little energy), on for
    # a single plan
    assert HybridPlanner(DETOUR_PARAMS).local_search is False
    with pytest.raises(TypeError, match="local_search must be True or False, got 'no'"):
        FlockConfig(n=4, k=2, R=0.1, D=1.0, local_search="no")
    assert FlockConfig(n=4, k=2, R=0.1, D=1.0).local_search is False
    from planner.cli import build_simulate_parser, config_from_args
    args = build_simulate_parser().parse_args(["--local-search", "true"])
    assert config_from_args(args).local_search is True
    p0, v0, t0, H, centre, nbs = _detour()
    off = HybridPlanner(DETOUR_PARAMS)
    on = HybridPlanner(DETOUR_PARAMS, local_search=True)
    e_off = off.plan(p0, v0, t0=t0, centre=centre, neighbours=nbs, horizon=H).energy
    e_on = on.plan(p0, v0, t0=t0, centre=centre, neighbours=nbs, horizon=H).energy
    assert e_on < 0.2 * e_off


@settings(deadline=None, max_examples=8)
@given(planning_cases(kinds=("safety", "limits")), st.booleans())
def test_local_search_keeps_the_limits_and_a_terminal_velocity(case, matched):
    """Cases of verification.strategies (a neighbour sent across the boid's path; speed and
    control limits), free or with the centre's terminal velocity fixed (the flock's
    ``terminal="centre-velocity"``): the drop search keeps the status, never costs energy,
    and its plan is exactly safe, within the limits and ends at the fixed velocity."""
    prm = Params(**case.params)
    centre = mean_trajectory(case.neighbours)
    kw = dict(t0=case.t0, centre=centre, params=prm, neighbours=case.neighbours)
    if matched:
        kw["terminal"] = (None, centre.velocity(case.t0 + prm.horizon))
    first = plan(case.p0, case.v0, local_search=False, **kw)
    better = plan(case.p0, case.v0, **kw)
    assert better.status == first.status
    if first.status != "optimal":
        return
    assert better.energy <= first.energy * (1.0 + 1e-12) + 1e-15
    _exactly_feasible(better, centre, case.neighbours, prm)
    mc = better.max_constraint
    if prm.v_max is not None:
        assert mc.speed <= prm.v_max * (1.0 + 1e-9)
    if prm.u_max is not None:
        assert mc.control <= prm.u_max * (1.0 + 1e-9)
    if matched:
        vf = better.trajectory.velocity(case.t0 + prm.horizon)
        assert np.allclose(vf, kw["terminal"][1], atol=1e-8)


def test_plan_many_passes_the_switch_on():
    from planner.many import plan_many

    p0, v0, t0, H, centre, nbs = _detour()
    for ls in (False, True):
        [many] = plan_many(p0[None], v0[None], t0=t0, centres=[centre], params=DETOUR_PARAMS,
                           neighbours=[nbs], horizon=H, local_search=ls)
        one = plan(p0, v0, t0=t0, centre=centre, params=DETOUR_PARAMS, neighbours=nbs,
                   horizon=H, local_search=ls)
        assert many.energy == one.energy
