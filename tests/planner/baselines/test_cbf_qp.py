"""Tests of planner.baselines.cbf_qp: the CBF-QP satisfies its constraints and equals SLSQP,
its rows are the exponential CBF conditions, infeasibility without NaN."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog, minimize

from planner.baselines import CBFQP, OPTIMAL, RELAXED
from planner.neighbourhoods import knn
from tests.planner.baselines.test_controllers import R, jittered_grid


@st.composite
def cbf_instances(draw):
    n = draw(st.integers(5, 10))
    k = draw(st.integers(1, min(5, n - 1)))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    p = jittered_grid(rng, n, 1.3, 0.1)                         # min distance >= 1.1 > 2R
    v_max = draw(st.sampled_from([None, 2.0]))
    speed = rng.uniform(0.0, 1.9, n)
    angle = rng.uniform(-np.pi, np.pi, n)
    v = speed[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    ctl = CBFQP(R=R, D=draw(st.sampled_from([0.8, 2.0])), v_max=v_max,
                u_max=draw(st.sampled_from([None, 3.0, 20.0])),
                safety_gain=draw(st.sampled_from([1.0, 4.0])),
                slack_weight=draw(st.sampled_from([1.0, 10.0])),
                margin=draw(st.sampled_from([0.0, 0.05])),
                reciprocal=draw(st.booleans()))
    boid = draw(st.integers(0, n - 1))
    return ctl, p, v, knn(p, k), boid


@settings(deadline=None)
@given(cbf_instances())
def test_cbf_qp_satisfies_its_constraints_and_equals_slsqp(instance):
    ctl, p, v, nb, i = instance
    sol = ctl.solve(p, v, nb)
    C = ctl.constraints(p, v, nb)
    assert np.all(np.isfinite(sol.controls)) and np.all(sol.slack >= 0)
    if ctl.u_max is not None:
        assert np.all(np.linalg.norm(sol.controls, axis=1) <= ctl.u_max * (1 + 1e-12))
    res = C.residuals(sol.controls, sol.slack)
    ok = sol.status == OPTIMAL
    scale = 1.0 + np.abs(C.b).max(axis=1)
    assert np.all(res[ok] <= 1e-8 * scale[ok, None])
    A = np.concatenate([C.A[i], C.slack_coef[i][:, None]], axis=1)     # variables (u, delta)
    w = ctl.slack_weight
    if sol.status[i] == OPTIMAL:
        y = np.concatenate([sol.controls[i], [sol.slack[i]]])
        start = np.zeros(3)
        start[2] = max(0.0, -np.min(C.b[i][~C.hard]))
        res_s = minimize(lambda z: z[:2] @ z[:2] + w * z[2] ** 2, start,
                         jac=lambda z: np.array([2 * z[0], 2 * z[1], 2 * w * z[2]]),
                         constraints=[{"type": "ineq", "fun": lambda z: C.b[i] - A @ z,
                                       "jac": lambda z: -A}],
                         method="SLSQP", options={"ftol": 1e-14, "maxiter": 1000})
        ys = res_s.x
        cost = y[:2] @ y[:2] + w * y[2] ** 2
        cost_s = ys[:2] @ ys[:2] + w * ys[2] ** 2
        if np.max(A @ ys - C.b[i]) <= 1e-9 * scale[i]:
            assert cost <= cost_s + 1e-7 * scale[i] ** 2
            assert np.allclose(y, ys, atol=1e-4 * scale[i])
    else:
        # independently: the hard rows admit no control (an LP feasibility problem)
        hard = C.hard
        lp = linprog(np.zeros(2), A_ub=C.A[i][hard], b_ub=C.b[i][hard],
                     bounds=[(None, None)] * 2, method="highs")
        assert lp.status == 2
        assert sol.relaxation[i] > 0


def test_cbf_rows_are_the_exponential_cbf_conditions():
    """Each row's residual (at delta = 0) is -(h'' + 2 lam h' + lam^2 h) of its barrier,
    differentiated independently along the motion the QP assumes: boid i with constant u,
    its neighbours with constant velocity."""
    rng = np.random.default_rng(11)
    p = jittered_grid(rng, 9, 1.4, 0.15)
    v = rng.normal(size=(9, 2))
    nb = knn(p, 4)
    ctl = CBFQP(R=R, D=1.3, safety_gain=3.0, aggregation_gain=1.7, margin=0.02)
    C = ctl.constraints(p, v, nb)
    u = rng.normal(size=(9, 2))
    res = C.residuals(u, np.zeros(9))
    lam, mu, rho = 3.0, 1.7, 2 * R + 0.02
    P = np.polynomial.Polynomial
    for i in range(9):
        traj_i = [P([p[i, c], v[i, c], u[i, c] / 2]) for c in range(2)]
        for col, j in enumerate(nb[i]):
            s = [P([p[j, c], v[j, c]]) - traj_i[c] for c in range(2)]
            h = s[0] ** 2 + s[1] ** 2 - rho**2
            ecbf = h.deriv(2)(0) + 2 * lam * h.deriv(1)(0) + lam**2 * h(0)
            assert np.isclose(res[i, col], -ecbf, atol=1e-9)
        cen = p[nb[i]].mean(0)
        cvel = v[nb[i]].mean(0)
        e = [traj_i[c] - P([cen[c], cvel[c]]) for c in range(2)]
        h = 1.3**2 - e[0] ** 2 - e[1] ** 2
        ecbf = h.deriv(2)(0) + 2 * mu * h.deriv(1)(0) + mu**2 * h(0)
        assert np.isclose(res[i, 4], -ecbf, atol=1e-9)


def test_cbf_qp_reports_infeasibility_without_nan():
    # boid 0 squeezed between two neighbours closing in fast, with little control authority
    p = np.array([[0.0, 0.0], [1.05, 0.0], [-1.05, 0.0], [0.0, 3.0]])
    v = np.array([[0.0, 0.0], [-2.0, 0.0], [2.0, 0.0], [0.0, 0.0]])
    ctl = CBFQP(R=R, D=2.0, u_max=1.0)
    nb = knn(p, 2)
    sol = ctl.solve(p, v, nb)
    assert sol.status[0] == RELAXED and sol.n_relaxed >= 1 and "infeasible" in sol.message
    assert np.all(np.isfinite(sol.controls)) and np.all(np.isfinite(sol.relaxation))
    assert np.all(np.linalg.norm(sol.controls, axis=1) <= 1.0 * (1 + 1e-12))
    coincident = np.zeros((3, 2))
    sol = ctl.solve(coincident, np.zeros((3, 2)), knn(coincident, 2))
    assert np.all(np.isfinite(sol.controls)) and np.all(sol.status == RELAXED)
