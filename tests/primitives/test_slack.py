"""Slack (penalty) arcs: the ODE, boundary conditions, continuity, exact energy."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad, solve_ivp

from primitives import SlackArc, Trajectory, slack_beta
from tests.primitives.test_strategies import centres, dims, reals, vectors


@st.composite
def slack_problems(draw):
    d = draw(dims)
    c = draw(centres(d))
    t0 = draw(reals(0.0, 1.5))
    t1 = draw(reals(t0 + 0.2, 4.0))
    alpha = draw(reals(0.05, 8.0))
    states = [draw(vectors(d, 2.0)) for _ in range(4)]
    return c, t0, t1, alpha, states


def _quad_piecewise(f, arc):
    pts = [b for b in arc.breaks[1:-1]]
    return quad(f, arc.t0, arc.t1, points=pts or None, limit=400, epsabs=1e-12,
                epsrel=1e-11)[0]


#: The ODE and quadrature oracles are slow; half the profile's examples is plenty.
HALF = settings(max_examples=max(10, settings.default.max_examples // 2))


@HALF
@given(slack_problems())
def test_initial_value_form(problem):
    c, t0, t1, alpha, (p0, v0, u0, du0) = problem
    arc = SlackArc(t0, t1, c, alpha, p0, v0, u0, du0)
    np.testing.assert_allclose(arc.position(t0), p0, atol=1e-9)
    np.testing.assert_allclose(arc.velocity(t0), v0, atol=1e-9)
    np.testing.assert_allclose(arc.control(t0), u0, atol=1e-9)
    np.testing.assert_allclose(arc.control_rate(t0), du0, atol=1e-9)
    # independent oracle: integrate the 4th-order ODE p'''' = -alpha (p - c(t))
    d = len(p0)

    def rhs(t, y):
        p = y[:d]
        return np.concatenate([y[d:2 * d], y[2 * d:3 * d], y[3 * d:],
                               -alpha * (p - c.position(t))])

    sol = solve_ivp(rhs, (t0, t1), np.concatenate([p0, v0, u0, du0]), method="DOP853",
                    rtol=1e-10, atol=1e-10, dense_output=True)
    t = np.linspace(t0, t1, 9)
    ref = sol.sol(t)
    scale = 1.0 + np.max(np.abs(ref))
    np.testing.assert_allclose(arc.position(t), ref[:d].T, atol=1e-6 * scale)
    np.testing.assert_allclose(arc.control(t), ref[2 * d:3 * d].T, atol=1e-6 * scale)


@given(slack_problems())
def test_two_point_and_free_end_forms(problem):
    c, t0, t1, alpha, (p0, v0, p1, v1) = problem
    arc = SlackArc.between(t0, t1, c, alpha, p0, v0, p1, v1)
    for t, p, v in ((t0, p0, v0), (t1, p1, v1)):
        np.testing.assert_allclose(arc.position(t), p, atol=1e-8)
        np.testing.assert_allclose(arc.velocity(t), v, atol=1e-8)
    free = SlackArc.free_end(t0, t1, c, alpha, p0, v0)
    scale = 1.0 + np.max(np.abs(free.control(np.linspace(t0, t1, 5))))
    np.testing.assert_allclose(free.control(t1), 0.0, atol=1e-8 * scale)
    np.testing.assert_allclose(free.control_rate(t1), 0.0, atol=1e-8 * scale)


@given(slack_problems())
def test_continuity_at_centre_breaks(problem):
    c, t0, t1, alpha, (p0, v0, p1, v1) = problem
    arc = SlackArc.between(t0, t1, c, alpha, p0, v0, p1, v1)
    for b in arc.breaks[1:-1]:
        lo, hi = b - 1e-7, b + 1e-7
        for f in (arc.position, arc.velocity, arc.control, arc.control_rate):
            np.testing.assert_allclose(f(lo), f(hi), atol=1e-5 * (1 + np.max(np.abs(f(lo)))))


@HALF
@given(slack_problems(), reals(0.1, 3.0))
def test_energy_and_penalty_are_exact(problem, D):
    c, t0, t1, alpha, (p0, v0, p1, v1) = problem
    arc = SlackArc.between(t0, t1, c, alpha, p0, v0, p1, v1)
    e = _quad_piecewise(lambda t: 0.5 * float(np.sum(arc.control(t) ** 2)), arc)
    assert arc.energy() == pytest.approx(e, rel=1e-7, abs=1e-9)
    pen = _quad_piecewise(
        lambda t: 0.5 * alpha * (float(np.sum((arc.position(t) - c.position(t)) ** 2)) - D**2),
        arc)
    assert arc.penalty(D) == pytest.approx(pen, rel=1e-7, abs=1e-9)
    assert arc.cost(D) == pytest.approx(arc.energy() + arc.penalty(D))
    np.testing.assert_allclose(arc.offset(t1), arc.position(t1) - c.position(t1), atol=1e-12)


@given(slack_problems())
def test_restrict(problem):
    c, t0, t1, alpha, (p0, v0, p1, v1) = problem
    arc = SlackArc.between(t0, t1, c, alpha, p0, v0, p1, v1)
    ta, tb = t0 + 0.25 * (t1 - t0), t0 + 0.75 * (t1 - t0)
    r = arc.restrict(ta, tb)
    t = np.linspace(ta, tb, 5)
    scale = 1.0 + np.max(np.abs(arc.position(t)))
    np.testing.assert_allclose(r.position(t), arc.position(t), atol=1e-7 * scale)
    assert r.energy() <= arc.energy() * (1 + 1e-7) + 1e-9


def test_beta_and_closed_form_against_centre_at_rest():
    assert slack_beta(4.0) == pytest.approx(1.0)
    # centre at rest at the origin, 1-D: p = e^{-t} cos t is a decaying solution (beta = 1)
    c = Trajectory.coast(0.0, 3.0, [0.0], [0.0])
    arc = SlackArc(0.0, 3.0, c, 4.0, [1.0], [-1.0], [0.0], [2.0])
    t = np.linspace(0, 3, 7)
    np.testing.assert_allclose(arc.position(t)[:, 0], np.exp(-t) * np.cos(t), atol=1e-12)


@pytest.mark.parametrize(("kwargs", "name", "exc"), [
    ({"alpha": -1.0}, "alpha", ValueError), ({"alpha": np.nan}, "alpha", ValueError),
    ({"t1": 0.0}, "t1", ValueError), ({"p0": [np.nan, 0.0]}, "p0", ValueError),
    ({"v0": [0.0]}, "v0", ValueError), ({"du0": "x"}, "du0", TypeError),
    ({"centre": 1.0}, "centre", TypeError),
])
def test_bad_input_names_the_argument(kwargs, name, exc):
    args = {"t0": 0.0, "t1": 1.0, "centre": Trajectory.coast(0.0, 2.0, [0.0, 0.0], [1.0, 0.0]),
            "alpha": 1.0, "p0": [0.0, 0.0], "v0": [0.0, 0.0], "u0": [0.0, 0.0],
            "du0": [0.0, 0.0]}
    args.update(kwargs)
    with pytest.raises(exc, match=name):
        SlackArc(**args)


def test_rejects_non_cubic_centre():
    from primitives import PolynomialArc

    quartic = PolynomialArc(0.0, 1.0, np.array([[0.0], [0.0], [0.0], [0.0], [1.0]]))
    with pytest.raises(ValueError, match="degree"):
        SlackArc(0.0, 1.0, quartic, 1.0, [0.0], [0.0], [0.0], [0.0])
