"""Plans to a fixed terminal velocity with the terminal position free: ``terminal=(None, v_f)``.

Checked against the closed form of :func:`primitives.symbolic.free_position_fixed_velocity`
(no active constraint), the direct-transcription oracle (the task constraint active) and,
in a flock, the consensus it brings to a fixed topology.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.controllers import HybridPlanner
from planner.flock import FlockConfig, simulate
from planner.hybrid import plan
from planner.params import Params
from primitives import Coast, Cubic, Trajectory, kernels
from tests.planner.flock.test_acceptance import FIXED, FIXED_SEEDS
from verification import oracle

finite = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)


def _still(T=1.0):
    return Trajectory([Coast(0.0, T, np.zeros(2), np.zeros(2))])


def test_unconstrained_plan_is_the_constant_control_closed_form():
    p0, v0, vf = np.array([0.1, 0.0]), np.array([0.2, -0.1]), np.array([-0.3, 0.4])
    T = 1.5
    pl = plan(p0, v0, t0=0.0, centre=_still(T), params=Params(R=0.1, D=5.0, horizon=T),
              terminal=(None, vf))
    a, b = kernels.free_position_fixed_velocity()(T, vf - v0)
    assert np.allclose(a, 0.0)
    assert pl.status == "optimal" and pl.certified
    assert abs(pl.energy - 0.5 * T * float(np.sum(np.asarray(b) ** 2))) <= 1e-12
    assert abs(pl.energy - float(np.sum((vf - v0) ** 2)) / (2 * T)) <= 1e-12
    np.testing.assert_allclose(pl.trajectory.velocity(T), vf, atol=1e-12)


def test_terminal_velocity_is_validated():
    with pytest.raises(ValueError, match=r"terminal\[1\]"):
        plan(np.zeros(2), np.zeros(2), t0=0.0, centre=_still(), params=Params(R=0.1, D=1.0),
             terminal=(None, [np.nan, 0.0]))
    with pytest.raises(ValueError, match=r"terminal\[1\]"):
        plan(np.zeros(2), np.zeros(2), t0=0.0, centre=_still(), params=Params(R=0.1, D=1.0),
             terminal=(None, [1.0, 0.0, 0.0]))


@st.composite
def cases(draw):
    T = draw(st.sampled_from([1.0, 1.5]))
    cv = np.array([draw(finite), draw(finite)])
    cu = 0.8 * np.array([draw(finite), draw(finite)])
    centre = Trajectory([Cubic(0.0, T, np.zeros(2), cv, cu, np.zeros(2))])
    r = draw(st.floats(0.0, 0.9))
    ang = draw(st.floats(0.0, 2 * np.pi))
    p0 = r * np.array([np.cos(ang), np.sin(ang)])
    v0 = cv + 1.5 * np.array([draw(finite), draw(finite)])
    vf = centre.velocity(T) + 0.5 * np.array([draw(finite), draw(finite)])
    return p0, v0, centre, T, vf


@settings(max_examples=8, deadline=None)
@given(cases())
def test_against_the_oracle(case):
    """Feasible in continuous time, at the terminal velocity, and never cheaper than the
    transcription optimum of the same problem (beyond its discretisation error); within
    1 % of it when that optimum does not slide along the circle."""
    p0, v0, centre, T, vf = case
    pl = plan(p0, v0, t0=0.0, centre=centre, params=Params(R=0.1, D=1.0, horizon=T),
              terminal=(None, vf))
    orc = oracle.solve_with_error(p0, v0, T, lambda ts: centre.position(ts), n=20, D=1.0,
                                  terminal=(None, vf))
    slack = 3.0 * orc.error + 1e-6 * (1.0 + orc.energy)
    assert orc.fine.success
    np.testing.assert_allclose(orc.fine.velocities[-1], vf, atol=1e-7)
    assert pl.status == "optimal", pl.message
    assert pl.max_constraint.task <= 1e-7
    np.testing.assert_allclose(pl.trajectory.velocity(T), vf, atol=1e-9)
    assert pl.energy >= orc.energy - slack
    if oracle.contact_kind(orc.fine, 1.0) in ("none", "touch"):
        assert pl.energy <= 1.01 * orc.energy + slack


def test_controller_falls_back_to_problem_1_without_a_hard_plan():
    """A boid outside its circle has no hard-feasible plan: the controller returns the
    slack plan of Problem 1 (free terminal state)."""
    params = Params(R=0.1, D=1.0)
    centre = _still(2.0)
    p0, v0 = np.array([1.5, 0.0]), np.array([0.5, 0.0])
    got = HybridPlanner(params, terminal="centre-velocity").plan(
        p0, v0, t0=0.0, centre=centre, neighbours=(), horizon=2.0)
    ref = plan(p0, v0, t0=0.0, centre=centre, params=params, horizon=2.0)
    assert got.status == ref.status == "slack"
    assert got.energy == ref.energy and got.slack_cost == ref.slack_cost


def test_controller_and_config_validate_the_option():
    with pytest.raises(ValueError, match="terminal"):
        HybridPlanner(Params(R=0.1, D=1.0), terminal="fixed")
    with pytest.raises(ValueError, match="terminal"):
        FlockConfig(n=4, k=2, R=0.1, D=1.0, terminal="centre")


def test_fixed_topology_consensus_with_the_terminal_velocity():
    """8 boids, k = 4, fixed connected topology (the acceptance scenario): matching the
    predicted centre's velocity at the end of every plan brings the velocity dispersion
    down by at least 100x within 20 s on every seed, without a collision (exact check).
    Problem 1 alone does not (the strict xfail in tests/planner/flock/test_acceptance.py)."""
    for seed in FIXED_SEEDS:
        res = simulate(FlockConfig(**FIXED, terminal="centre-velocity", seed=seed))
        m = res.metrics
        disp = np.asarray(m["velocity_dispersion"])
        assert m["min_distance_exact"] is True
        assert m["collisions"] == 0, m["contacts"]
        assert disp[0] / max(disp[-1], 1e-300) >= 100.0, (seed, disp[0] / disp[-1])
