"""planner.dual: the representer form of touch constraints (Gram responses) and its dual
solve."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import minimize

from planner import dual
from primitives import Trajectory

coef = st.floats(-5, 5, allow_nan=False, allow_infinity=False)


def test_gram_is_the_response_and_the_energy():
    f = dual.Functionals(np.array([dual.POS, dual.VEL, dual.POS, dual.VEL]),
                          np.array([0.4, 0.7, 1.1, 1.5]))
    G = dual.gram(f)
    np.testing.assert_allclose(G, G.T, atol=1e-15)
    assert np.all(np.linalg.eigvalsh(G) > 0)
    rng = np.random.default_rng(2)
    lam = rng.normal(size=(4, 2))
    p0, v0 = rng.normal(size=2), rng.normal(size=2)
    pieces, arcs = dual.build_pieces(0.0, 1.5, p0, v0, f, lam)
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
    f = dual.Functionals(np.zeros(n, dtype=int), np.sort(rng.uniform(0.2, 2.0, n)))
    G = dual.gram(f)
    wb = rng.normal(size=(n, 2)) * 2
    rb = rng.uniform(0.5, 1.5, n)
    nh = rng.normal(size=(1, 2))
    nh /= np.linalg.norm(nh)
    Ch, wh, bh = G[[n - 1]], rng.normal(size=(1, 2)), np.array([0.2])
    z = np.zeros
    rows = dual.Rows(G.copy(), wb, rb, Ch, wh, nh, bh, z((0, n)), z((0, 2)))
    sol = dual.solve(G, rows)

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
