"""Tests for planner.flock.loop: configuration, initial flock, the loop with every
controller kind."""

from __future__ import annotations

import dataclasses
import re
from dataclasses import dataclass

import numpy as np
import pytest

from planner import FlockConfig, initial_flock
from planner.flock import loop as F
from planner.flock import planning
from planner.flock.config import SAMPLES_PER_REPLAN
from planner.flock.loop import simulate
from planner.flock.neighbourhoods import knn, knn_graph
from planner.flock.result import FlockResult
from planner.metrics import task_constraint
from primitives import Cubic, Trajectory


@dataclass
class StubPlan:
    trajectory: Trajectory | None
    status: str = "optimal"
    slack_cost: float = 0.0
    message: str = ""


class CoastPlanner:
    """Plans a coast every time and remembers what it was asked."""

    def __init__(self):
        self.calls = []

    def plan(self, p0, v0, *, t0, centre, neighbours, horizon):
        self.calls.append({"t0": t0, "p0": np.array(p0), "centre": centre,
                           "neighbours": tuple(neighbours), "horizon": horizon})
        return StubPlan(Trajectory.coast(t0, t0 + horizon, p0, v0))


class SeekPlanner:
    """Energy-optimal cubic to the predicted centre state at the horizon (not the planner)."""

    def plan(self, p0, v0, *, t0, centre, neighbours, horizon):
        t1 = t0 + horizon
        arc = Cubic.between(t0, p0, v0, t1, centre.position(t1), centre.velocity(t1))
        g = float(np.sum((p0 - centre.position(t0)) ** 2))
        status = "slack" if g > 4.0 else "optimal"
        return StubPlan(Trajectory([arc]), status=status, slack_cost=max(g - 4.0, 0.0))


class FailingPlanner:
    def plan(self, p0, v0, *, t0, centre, neighbours, horizon):
        return StubPlan(None, status="infeasible", message="no feasible arc sequence")


#: The initial spreads and grid these tests were written for (not the default scenario's).
SPREAD = dict(heading_spread=0.5, speed_spread=0.0, grid_spacing=3.0)


def small(**kw) -> FlockConfig:
    base = dict(n=6, k=2, R=0.2, D=1.5, horizon=1.0, replan_period=0.5, duration=1.5,
                **SPREAD)
    base.update(kw)
    return FlockConfig(**base)


def test_all_is_exported():
    for name in F.__all__:
        assert hasattr(F, name)


# -- configuration -------------------------------------------------------------------------
def _near_copy() -> np.ndarray:
    """Six points, the last 1e-13 from the fifth (coincident for the planner)."""
    pts = np.arange(12.0).reshape(6, 2)
    pts[5] = pts[4] + [1e-13, 0.0]
    return pts


@pytest.mark.parametrize(("change", "pattern"), [
    ({"n": 1}, r"n must be >= 2, got 1"),
    ({"k": 6}, r"k must be < n = 6, got 6"),
    ({"k": 0}, r"k must be >= 1, got 0"),
    ({"R": -1.0}, r"R must be > 0, got -1.0"),
    ({"duration": 0.0}, r"duration must be > 0, got 0.0"),
    ({"replan_period": 2.0}, r"replan_period must be <= horizon"),
    ({"dt": 1.0}, r"dt must be <= replan_period"),
    ({"policy": "lazy"}, r"policy must be one of 'event', 'periodic', got 'lazy'"),
    ({"order": "random"}, r"order must be one of .* got 'random'"),
    ({"topology": "radius"}, r"topology must be one of .* got 'radius'"),
    ({"alpha": -1.0}, r"alpha must be >= 0"),
    ({"initial": (np.zeros((5, 2)), np.zeros((5, 2)))}, r"initial positions must have shape"),
    ({"initial": (np.zeros((6, 2)), np.ones((6, 2))), "v_max": 0.5}, r"\|v_i\| <= v_max"),
    ({"initial": (np.arange(12.0).reshape(6, 2) % 6, np.zeros((6, 2)))},
     r"^initial positions must hold distinct points, got rows 0 and 3 at distance 0\.0$"),
    ({"initial": (_near_copy(), np.zeros((6, 2)))},
     r"rows 4 and 5 at distance \d\.\d*e-1[34]$"),
])
def test_config_rejects_bad_values(change, pattern):
    with pytest.raises(ValueError, match=pattern):
        small(**change)


def test_config_type_errors_and_defaults():
    with pytest.raises(TypeError, match="n must be an integer, got 2.5"):
        small(n=2.5)
    with pytest.raises(TypeError, match="initial must be"):
        small(initial=5)
    cfg = FlockConfig.default()
    assert cfg.k < cfg.n
    assert small().step == pytest.approx(0.5 / SAMPLES_PER_REPLAN)
    changed = dataclasses.replace(cfg, policy="periodic")
    assert changed.policy == "periodic"
    params = small(v_max=2.0).params()
    assert (params.R, params.D, params.k, params.v_max, params.horizon) == (0.2, 1.5, 2, 2.0, 1.0)
    import json
    json.dumps(small(initial=initial_flock(6, 0.2, 1.5)).to_dict())


# -- initial flock --------------------------------------------------------------------------
@pytest.mark.parametrize(("n", "R", "D", "k"), [(20, 0.25, 1.5, 6), (50, 0.5, 3.0, 7),
                                                (7, 0.5, 2.0, 3), (100, 0.1, 1.0, 5)])
def test_initial_flock_has_no_overlaps_and_mostly_satisfies_the_task(n, R, D, k):
    for seed in range(3):
        p, v = initial_flock(n, R, D, seed=seed)
        dist, _ = __import__("scipy.spatial", fromlist=["cKDTree"]).cKDTree(p).query(p, k=2)
        assert dist[:, 1].min() > 2 * R
        g = task_constraint(p, knn(p, k), D)
        assert np.mean(g <= 0.0) >= 0.7
    p2, v2 = initial_flock(n, R, D, seed=0)
    p3, v3 = initial_flock(n, R, D, seed=0)
    np.testing.assert_array_equal(p2, p3)
    _, vlim = initial_flock(n, R, D, seed=1, v_max=0.4)
    assert np.linalg.norm(vlim, axis=1).max() <= 0.2 + 1e-12


# -- the planning loop -------------------------------------------------------------------------
def test_coast_planner_moves_exactly_in_straight_lines():
    cfg = small(policy="periodic")
    planner = CoastPlanner()
    res = simulate(cfg, controller=planner)
    assert isinstance(res, FlockResult)
    p0, v0 = initial_flock(6, 0.2, 1.5, seed=0, **SPREAD)
    t = res.times
    np.testing.assert_allclose(res.positions, p0[None] + t[:, None, None] * v0[None],
                               atol=1e-12)
    np.testing.assert_allclose(res.velocities, np.broadcast_to(v0, res.positions.shape))
    np.testing.assert_allclose(res.energy, 0.0, atol=1e-15)
    # 3 rounds (t = 0, 0.5, 1.0) of 6 plans
    assert len(planner.calls) == 18
    assert sorted({round(c["t0"], 9) for c in planner.calls}) == [0.0, 0.5, 1.0]
    call = planner.calls[-1]
    assert call["centre"].t0 == pytest.approx(call["t0"])
    assert call["centre"].t1 == pytest.approx(call["t0"] + 1.0)
    assert len(res.events_of("replan")) == 18
    # executed motion is exact polynomial pieces covering [0, duration]
    for i in range(6):
        b, c = res.motion(i)
        assert b[0] == 0.0 and b[-1] == pytest.approx(1.5)
    assert res.metrics["min_distance_exact"] is True
    assert res.config["controller"] == "CoastPlanner"


def test_centre_prediction_is_the_mean_of_the_neighbours_plans():
    planner = CoastPlanner()
    res = simulate(small(policy="periodic"), controller=planner)
    p0, v0 = initial_flock(6, 0.2, 1.5, seed=0, **SPREAD)
    first = planner.calls[:6]  # the initial round: everyone's latest plan is its coast
    nb = res.neighbours[0]
    for call in first:
        i = int(np.argmin(np.linalg.norm(p0 - call["p0"], axis=1)))
        expect = (p0[nb[i]] + 0.7 * v0[nb[i]]).mean(axis=0)
        np.testing.assert_allclose(call["centre"].position(0.7), expect, atol=1e-12)
        # safety neighbours include the k-NN
        assert len(call["neighbours"]) >= 2


def test_sequential_batches_are_independent_sets():
    cfg = small(n=12, k=3, policy="periodic", duration=1.0)
    res = simulate(cfg, controller=CoastPlanner())
    by_time: dict[float, dict[int, list[int]]] = {}
    for e in res.events_of("replan"):
        batch = int(re.search(r"batch (\d+)", e.detail).group(1))
        by_time.setdefault(round(e.time, 9), {}).setdefault(batch, []).append(e.boid)
    for t, batches in by_time.items():
        s = int(np.argmin(np.abs(res.times - t)))
        graph = knn_graph(res.neighbours[s]).toarray()
        assert sorted(sum(batches.values(), [])) == list(range(12))
        for members in batches.values():
            assert not graph[np.ix_(members, members)].any()
        assert len(batches) > 1


def test_asynchronous_clocks_are_distinct_and_periodic():
    cfg = small(order="asynchronous", policy="periodic", duration=2.0)
    res = simulate(cfg, controller=CoastPlanner())
    times = {}
    for e in res.events_of("replan"):
        times.setdefault(e.boid, []).append(e.time)
    later = sorted(ts[1] for ts in times.values())
    assert len(set(np.round(later, 9))) == 6  # own clocks: no two boids at once
    for ts in times.values():
        gaps = np.diff(ts[1:])
        np.testing.assert_allclose(gaps, 0.5, atol=1e-9)
        assert 0.0 < ts[1] <= 0.5 + 1e-9
    again = simulate(cfg, controller=CoastPlanner())
    assert again.same_as(res)  # seeded


def test_event_policy_replans_on_switch_and_logs_slack():
    cfg = small(n=8, k=3, policy="event", duration=1.5, replan_period=0.5, horizon=1.0)
    res = simulate(cfg, controller=SeekPlanner())
    switches = res.events_of("switch")
    reasons = [e.detail.split(";")[0] for e in res.events_of("replan")]
    if switches:
        assert "switch" in reasons
        first = switches[0]
        assert any(e.boid == first.boid and e.time == first.time
                   for e in res.events_of("replan"))
    # the motion is continuous and exact: samples lie on the executed pieces
    for i in range(8):
        b, c = res.motion(i)
        for s, t in enumerate(res.times):
            q = min(np.searchsorted(b, t, side="right") - 1, c.shape[0] - 1)
            tau = t - b[q]
            pos = sum(c[q, m] * tau**m for m in range(c.shape[1]))
            np.testing.assert_allclose(pos, res.positions[s, i], atol=1e-9)
    assert res.metrics["energy_total"] > 0.0
    np.testing.assert_allclose(res.energy, res.metrics["energy_per_boid"])
    assert (res.metrics["slack_cost"] > 0) == bool(res.events_of("slack"))


def test_violation_trigger_fires_on_new_information():
    # Boid 0 plans first (colour 0) against boid 1's coast; boid 1 then plans (colour 1) a
    # course that runs into boid 0. At the next tick boid 0 sees the new plan and replans.
    class Swerve(CoastPlanner):
        def plan(self, p0, v0, *, t0, centre, neighbours, horizon):
            super().plan(p0, v0, t0=t0, centre=centre, neighbours=neighbours, horizon=horizon)
            if p0[0] > 0 and t0 == 0.0:
                arc = Cubic.between(t0, p0, v0, t0 + horizon, [-0.8, 0.0], [-2.0, 0.0])
                return StubPlan(Trajectory([arc]))
            return StubPlan(Trajectory.coast(t0, t0 + horizon, p0, v0))

    init = (np.array([[-1.0, 0.0], [1.0, 0.0], [0.0, 3.0]]),
            np.array([[0.0, 0.0], [0.4, 0.0], [0.0, 0.0]]))
    cfg = FlockConfig(n=3, k=1, R=0.3, D=2.0, horizon=1.0, replan_period=1.0, dt=0.25,
                      duration=1.0, initial=init, topology="fixed", policy="event")
    res = simulate(cfg, controller=Swerve())
    replans = [(e.time, e.boid, e.detail.split(";")[0]) for e in res.events_of("replan")]
    assert (0.25, 0, "violation") in replans
    # boid 0's new plan is new information for boid 1, whose own plan still crashes
    assert any(b == 1 and t > 0.25 and why == "violation" for t, b, why in replans)
    # with the periodic policy nobody replans before t = 1
    res2 = simulate(dataclasses.replace(cfg, policy="periodic"), controller=Swerve())
    assert {e.time for e in res2.events_of("replan")} == {0.0}
    assert res2.metrics["collisions"] >= 1  # ... and the exact check sees the crash


def test_infeasible_plans_keep_the_previous_plan():
    res = simulate(small(duration=1.0), controller=FailingPlanner())
    assert len(res.events_of("infeasible")) == len(res.events_of("replan")) > 0
    p0, v0 = initial_flock(6, 0.2, 1.5, seed=0, **SPREAD)
    np.testing.assert_allclose(res.positions[-1], p0 + 1.0 * v0, atol=1e-12)


def test_fixed_topology_freezes_neighbourhoods():
    res = simulate(small(topology="fixed", duration=1.0), controller=SeekPlanner())
    assert np.all(res.neighbours == res.neighbours[0])
    assert not res.events_of("switch")


def test_result_round_trip(tmp_path):
    res = simulate(small(duration=1.0), controller=CoastPlanner())
    res.save(tmp_path / "r")
    assert FlockResult.load(tmp_path / "r").same_as(res)


# -- reactive controllers through the same loop ----------------------------------------------
def test_reactive_baseline_through_the_same_loop():
    from planner.baselines import Reynolds

    cfg = small(n=8, k=3, duration=1.0, v_max=2.0, u_max=3.0)
    res = simulate(cfg, controller=Reynolds(R=0.2, v_max=2.0, u_max=3.0))
    assert res.positions.shape == (res.times.shape[0], 8, 2)
    assert np.linalg.norm(res.velocities, axis=2).max() <= 2.0 + 1e-9
    # the zero-order-hold pieces reproduce the samples and the exact energy
    for i in range(8):
        b, c = res.motion(i)
        np.testing.assert_allclose(c[:, 0], res.positions[:-1, i])
        assert np.all(np.linalg.norm(2 * c[:, 2], axis=1) <= 3.0 + 1e-9)
    assert res.config["controller"] == "Reynolds"
    assert "min_distance" in res.metrics


def test_zero_controller_is_a_coast():
    class Zero:
        def control(self, positions, velocities, neighbours):
            return np.zeros_like(positions)

    res = simulate(small(duration=1.0), controller=Zero())
    p0, v0 = initial_flock(6, 0.2, 1.5, seed=0, **SPREAD)
    np.testing.assert_allclose(res.positions[-1], p0 + v0, atol=1e-12)
    assert res.metrics["energy_total"] == 0.0


def test_rejects_unknown_controller_and_config():
    with pytest.raises(TypeError, match="controller must have"):
        simulate(small(), controller=object())
    with pytest.raises(TypeError, match="config must be a FlockConfig"):
        simulate({"n": 3})


def test_progress_bar_on_stderr(capsys):
    simulate(small(duration=0.5), controller=CoastPlanner(), progress=True)
    err = capsys.readouterr().err
    assert "cdflock" in err and "0/4" in err and "step" in err


def test_default_controller_is_the_hybrid_planner():
    res = simulate(small(n=3, k=1, duration=0.5))  # one round of three plans
    assert res.config["controller"] == "HybridPlanner"
    assert res.metrics["collisions"] == 0
    assert len(res.events_of("replan")) == 3


class DodgePlanner(CoastPlanner):
    """Coasts unless the coast comes within 2R of a neighbour it is given; then a cubic that
    ends the horizon 0.7 m to the left of the coast, at the same velocity."""

    R = 0.25

    def plan(self, p0, v0, *, t0, centre, neighbours, horizon):
        super().plan(p0, v0, t0=t0, centre=centre, neighbours=neighbours, horizon=horizon)
        coast = Trajectory.coast(t0, t0 + horizon, p0, v0)
        times = np.linspace(t0, t0 + horizon, 401)
        x = coast.position(times)
        if any(np.linalg.norm(nb.position(times) - x, axis=1).min() < 2 * self.R
               for nb in neighbours):
            left = np.array([-v0[1], v0[0]]) / np.linalg.norm(v0)
            arc = Cubic.between(t0, p0, v0, t0 + horizon, x[-1] + 0.7 * left, v0)
            return StubPlan(Trajectory([arc]))
        return StubPlan(coast)


def _head_on() -> FlockConfig:
    # Boids 0 and 1 fly head-on along y = 0 and would meet at t = 3; each one's nearest
    # neighbour (k = 1) is a boid flying beside it 1.5 m away, and they are 6 m apart, far
    # beyond what either can cover in one replanning period: neither is in the other's
    # safety set when they plan at t = 0.
    p = np.array([[-3.0, 0.0], [3.0, 0.0], [-3.0, -1.5], [3.0, 1.5]])
    v = np.array([[1.0, 0.0], [-1.0, 0.0], [1.0, 0.0], [-1.0, 0.0]])
    return FlockConfig(n=4, k=1, R=0.25, D=3.0, horizon=4.0, replan_period=0.5, dt=0.25,
                       duration=4.0, initial=(p, v), topology="fixed", policy="periodic")


def test_horizon_check_replans_against_boids_the_plan_would_meet():
    ctrl = DodgePlanner()
    res = simulate(_head_on(), controller=ctrl)
    first = [c for c in ctrl.calls if c["t0"] == 0.0 and c["p0"][0] == -3.0
             and c["p0"][1] == 0.0]
    # boid 0's first plan (a coast) runs into boid 1's coast at t = 3: planned again with
    # boid 1 added, it dodges; boid 1's coast then clears boid 0's new plan
    assert [len(c["neighbours"]) for c in first] == [1, 2]
    detail = [e.detail for e in res.events_of("replan") if e.time == 0.0 and e.boid == 0]
    assert detail == ["initial; status optimal; batch 0; horizon check added [1]"]
    assert res.metrics["collisions"] == 0
    assert res.metrics["min_distance"] >= 2 * 0.25 - 1e-9


def test_horizon_check_trusts_the_controller_for_the_boids_it_was_given(monkeypatch):
    # A controller that ignores its neighbours (the coast): boid 0's second plan at t = 0 is
    # checked against boid 1 by the controller alone, and adopted; the crash happens and the
    # exact metrics see it.
    ctrl = CoastPlanner()
    res = simulate(_head_on(), controller=ctrl)
    first = [c for c in ctrl.calls if c["t0"] == 0.0 and c["p0"][0] == -3.0
             and c["p0"][1] == 0.0]
    assert [len(c["neighbours"]) for c in first] == [1, 2]
    assert res.metrics["collisions"] >= 1
    # with no extra plan allowed, the conflicting plan is rejected like an infeasible one
    # and the boid keeps its previous plan (the initial coast)
    monkeypatch.setattr(planning, "HORIZON_ROUNDS", 0)
    ctrl = CoastPlanner()
    res = simulate(_head_on(), controller=ctrl)
    assert len([c for c in ctrl.calls if c["t0"] == 0.0 and c["p0"][0] == -3.0
                and c["p0"][1] == 0.0]) == 1
    bad = [e for e in res.events_of("infeasible") if e.time == 0.0 and e.boid == 0]
    assert len(bad) == 1 and "outside its safety set" in bad[0].detail


@dataclass
class PartialPlan(StubPlan):
    safe_until: float | None = None


class PartialCoastPlanner(CoastPlanner):
    """Coasts, and says the coast is safe only over its first ``stretch`` seconds."""

    def __init__(self, stretch):
        super().__init__()
        self.stretch = stretch

    def plan(self, p0, v0, *, t0, centre, neighbours, horizon):
        out = super().plan(p0, v0, t0=t0, centre=centre, neighbours=neighbours,
                           horizon=horizon)
        return PartialPlan(out.trajectory, status="partial", safe_until=t0 + self.stretch)


def test_partial_plans_are_checked_to_safe_until_and_replanned_before_it_ends():
    # Boids 0 and 1 coast into each other at t = 3. A plan safe over its first 1 s is
    # horizon-checked over that second only, so the coming crash adds nobody (checked over
    # the whole horizon it adds boid 1: test_horizon_check_trusts_the_controller_...).
    ctrl = PartialCoastPlanner(1.0)
    res = simulate(_head_on(), controller=ctrl)
    first = [c for c in ctrl.calls if c["t0"] == 0.0 and c["p0"][0] == -3.0
             and c["p0"][1] == 0.0]
    assert [len(c["neighbours"]) for c in first] == [1]
    reasons = {e.detail.split(";")[0] for e in res.events_of("replan")}
    assert reasons == {"initial", "periodic"}  # replanned every 0.5 s < 1 s anyway
    # Safe over 0.3 s only: the boids plan again at the last sample (every 0.25 s) before
    # the stretch ends instead of waiting for the period (0.5 s).
    res = simulate(_head_on(), controller=PartialCoastPlanner(0.3))
    times = sorted({e.time for e in res.events_of("replan") if e.boid == 0})
    np.testing.assert_allclose(times, np.arange(0.0, 4.0, 0.25))
    why = [e.detail.split(";")[0] for e in res.events_of("replan")
           if e.boid == 0 and e.time == 0.25]
    assert why == ["expiring"]


def test_boids_that_start_in_contact_are_pushed_apart_and_stay_apart():
    # Boids 0 and 1 start 0.3 m apart (2R = 0.5) and closing at 0.4 m/s: every plan of
    # theirs would be infeasible, and keeping the previous plan (the initial coast) would
    # drive them through each other. The separating plans push them apart.
    p = np.array([[0.0, 0.0], [0.3, 0.0], [2.0, 0.5], [0.5, 1.2]])
    v = np.array([[0.2, 0.0], [-0.2, 0.0], [0.0, 0.0], [0.0, 0.0]])
    cfg = FlockConfig(n=4, k=2, R=0.25, D=1.5, duration=3.0, initial=(p, v), u_max=5.0,
                      v_max=2.0)
    res = simulate(cfg)
    first = [e for e in res.events_of("replan") if e.time == 0.0 and e.boid in (0, 1)]
    assert len(first) == 2 and all("status separating" in e.detail for e in first)
    assert not res.events_of("infeasible")
    # one contact, the one they started in; from t = 1 s on every pair is >= 2R apart
    # (exact smallest distance per sample interval)
    assert res.metrics["collisions"] == 1 and res.metrics["min_distance_pair"] == [0, 1]
    windows = np.asarray(res.metrics["window_min_distance"])
    late = np.asarray(res.times[:-1]) >= 1.0 - 1e-9
    assert windows[late].min() >= 2 * 0.25 - 1e-7
