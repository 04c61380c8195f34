"""Tests for the planner's building blocks: exact extrema, aligned pieces, the representer
form of touch constraints and its dual solve, and the batched planner."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from planner import touch
from planner.batched import plan_many
from planner.hybrid import plan
from planner.params import Params
from primitives import Coast, Cubic, Trajectory, mean_trajectory

coef = st.floats(-5, 5, allow_nan=False, allow_infinity=False)


def test_gram_is_the_response_and_the_energy():
    f = touch.Functionals(np.array([touch.POS, touch.VEL, touch.POS, touch.VEL]),
                          np.array([0.4, 0.7, 1.1, 1.5]))
    G = touch.gram(f)
    np.testing.assert_allclose(G, G.T, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(G) > 0)
    rng = np.random.default_rng(2)
    lam = rng.normal(size=(4, 2))
    p0, v0 = rng.normal(size=2), rng.normal(size=2)
    pieces, arcs = touch.build_pieces(0.0, 1.5, p0, v0, f, lam)
    tr = Trajectory(arcs)
    got = np.stack([tr.position(0.4) - p0 - 0.4 * v0, tr.velocity(0.7) - v0,
                    tr.position(1.1) - p0 - 1.1 * v0, tr.velocity(1.5) - v0])
    np.testing.assert_allclose(got, G @ lam, atol=1e-12)
    assert abs(tr.energy() - 0.5 * np.sum(lam * (G @ lam))) <= 1e-12


@settings(max_examples=20)
@given(st.integers(0, 10_000))
def test_dual_solve_matches_a_generic_solver(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 4))
    f = touch.Functionals(np.zeros(n, dtype=int), np.sort(rng.uniform(0.2, 2.0, n)))
    G = touch.gram(f)
    wb = rng.normal(size=(n, 2)) * 2
    rb = rng.uniform(0.5, 1.5, n)
    nh = rng.normal(size=(1, 2))
    nh /= np.linalg.norm(nh)
    Ch, wh, bh = G[[n - 1]], rng.normal(size=(1, 2)), np.array([0.2])
    z = np.zeros
    rows = touch.Rows(G.copy(), wb, rb, Ch, wh, nh, bh, z((0, n)), z((0, 2)))
    sol = touch.solve(G, rows)

    def obj(x):
        lam = x.reshape(n, 2)
        return 0.5 * np.sum(lam * (G @ lam))

    cons = [{"type": "ineq", "fun": (lambda x, k=k: rb[k] ** 2 - np.sum(
        (G[k] @ x.reshape(n, 2) - wb[k]) ** 2))} for k in range(n)]
    cons.append({"type": "ineq",
                 "fun": lambda x: nh[0] @ (Ch[0] @ x.reshape(n, 2) - wh[0]) - bh[0]})
    ref = minimize(obj, np.zeros(2 * n), constraints=cons, method="SLSQP",
                   options={"ftol": 1e-14, "maxiter": 500})
    if ref.success:
        assert sol.converged
        assert abs(sol.energy - ref.fun) <= 1e-6 * (1 + ref.fun)


def _flock_case(seed):
    rng = np.random.default_rng(seed)
    nbs = [Trajectory([Cubic(0.0, 1.0, q, np.array([1.0, 0.0]) + 0.5 * rng.normal(size=2),
                             0.3 * rng.normal(size=2), 0.2 * rng.normal(size=2))])
           for q in (0.7 * np.array([np.cos(a), np.sin(a)])
                     for a in np.linspace(0, 2 * np.pi, 6, endpoint=False))]
    return (0.1 * rng.normal(size=2), np.array([1.0, 0.0]) + 0.7 * rng.normal(size=2),
            mean_trajectory(nbs), nbs)


def test_plan_many_equals_one_call_per_boid():
    cases = [_flock_case(s) for s in range(8)]
    params = Params(R=0.1, D=1.0)
    P0 = np.array([c[0] for c in cases])
    V0 = np.array([c[1] for c in cases])
    many = plan_many(P0, V0, t0=0.0, centres=[c[2] for c in cases], params=params,
                     neighbours=[c[3] for c in cases])
    for (p0, v0, c, nb), pm in zip(cases, many, strict=True):
        ps = plan(p0, v0, t0=0.0, centre=c, params=params, neighbours=nb)
        assert pm.structure == ps.structure and pm.status == ps.status
        assert abs(pm.energy - ps.energy) <= 1e-12 * (1 + ps.energy)
        assert tuple(pm.max_constraint) == pytest.approx(tuple(ps.max_constraint), abs=1e-12)


def test_plan_many_validates():
    c = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    with pytest.raises(ValueError, match="centres"):
        plan_many(np.zeros((2, 2)), np.zeros((2, 2)), t0=0.0, centres=[c],
                  params=Params(R=0.1, D=1.0))
    with pytest.raises(ValueError, match="v0"):
        plan_many(np.zeros((2, 2)), np.zeros((3, 2)), t0=0.0, centres=[c, c],
                  params=Params(R=0.1, D=1.0))
