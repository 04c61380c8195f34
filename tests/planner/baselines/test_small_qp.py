"""Tests of planner.baselines.small_qp: every small minimum-norm QP against independent
solutions (SLSQP, NNLS on the dual), batching and infeasibility."""

from __future__ import annotations

import numpy as np
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.optimize import minimize, nnls

from planner.baselines import min_norm_qp
from tests.planner.baselines.test_controllers import FLOATS


def slsqp_min_norm(G: np.ndarray, h: np.ndarray, x0: np.ndarray) -> np.ndarray:
    cons = [{"type": "ineq", "fun": lambda x: h - G @ x, "jac": lambda x: -G}] if len(h) else []
    res = minimize(lambda x: x @ x, x0, jac=lambda x: 2 * x, constraints=cons, method="SLSQP",
                   options={"ftol": 1e-14, "maxiter": 500})
    return res.x


@st.composite
def feasible_qps(draw, ring: bool = False):
    n = draw(st.integers(2, 4))
    m = draw(st.integers(0, 7))
    G = draw(arrays(float, (m, n), elements=st.floats(-3, 3, **FLOATS)))
    x0 = draw(arrays(float, (n,), elements=st.floats(-3, 3, **FLOATS)))
    gap = draw(arrays(float, (m,), elements=st.floats(0, 2, **FLOATS)))
    h = G @ x0 + gap
    n_ring = 0
    if ring:                                  # a polygon in the first two coordinates
        sides = draw(st.integers(4, 12))
        radius = draw(st.floats(0.2, 4.0))
        theta = 2 * np.pi * np.arange(sides) / sides + draw(st.floats(0, 1))
        Gr = np.zeros((sides, n))
        Gr[:, 0], Gr[:, 1] = np.cos(theta), np.sin(theta)
        x0 = x0.copy()
        x0[:2] = 0.0
        h = np.concatenate([G @ x0 + gap, np.full(sides, radius)])
        G = np.concatenate([G, Gr])
        n_ring = sides
    return G, h, x0, n_ring


def ldp_min_norm(G: np.ndarray, h: np.ndarray) -> np.ndarray | None:
    """Lawson & Hanson's least-distance programming (Solving Least Squares Problems, 1974,
    ch. 23): min |x| s.t. -G x >= -h through the NNLS problem min |M w - e|, w >= 0, with
    M = [-G^T; -h^T] and e = (0, ..., 0, 1); then x = -r[:n] / r[n] for r = M w - e
    (r = 0: infeasible)."""
    n = G.shape[1]
    if len(h) == 0:
        return np.zeros(n)
    M = np.vstack([-G.T, -h[None, :]])
    e = np.zeros(n + 1)
    e[-1] = 1.0
    w, _ = nnls(M, e, maxiter=50 * (M.shape[1] + 1))
    r = M @ w - e
    if np.linalg.norm(r) < 1e-12:
        return None
    return -r[:n] / r[n]


def check_against_independent(G, h, x0, n_ring):
    out = min_norm_qp(G[None], h[None], n_ring=n_ring)
    assert out.feasible[0]
    x = out.x[0]
    # the oracles see the same problem with rows scaled to max |g| = 1 (zero rows, here always
    # satisfied by construction, dropped): the solution is invariant to that scaling
    amax = np.abs(G).max(axis=1, initial=0.0)
    G, h = G[amax > 0] / amax[amax > 0, None], h[amax > 0] / amax[amax > 0]
    scale = 1.0 + np.abs(x0).max() + np.abs(x).max()            # |x*| <= |x0|
    row_tol = scale + np.abs(h)                                 # rows with huge h: trivially met
    assert np.all(G @ x - h <= 1e-8 * row_tol)
    # The optimum x* is the feasible point of least norm, and for this projection onto a
    # convex set |y - x*|^2 <= |y|^2 - |x*|^2 for every feasible y: a feasible oracle point
    # of no larger norm must be close to x.
    feasible = []
    for y in (ldp_min_norm(G, h), slsqp_min_norm(G, h, x0)):
        if y is None or np.any(G @ y - h > 1e-10 * row_tol):
            continue
        assert x @ x <= y @ y + 1e-9 * scale**2
        assert np.linalg.norm(x - y) <= np.sqrt(max(y @ y - x @ x, 0.0)) + 1e-6 * scale
        feasible.append(y)
    # At least one independent method finds the optimum. (Lawson & Hanson's NNLS can stop at
    # an infeasible point when the feasible set has an empty interior: the pinned example,
    # whose only feasible points are (1, 1, *).)
    assert feasible
    assert any(np.allclose(x, y, atol=1e-6 * scale) for y in feasible)


@settings(deadline=None)
@given(feasible_qps())
@example((np.array([[-0.00390625, 1.0, 0.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]),
          np.array([0.99609375, -1.0, 1.0]), np.array([1.0, 1.0, 1.0]), 0))
def test_min_norm_qp_equals_independent_solutions(instance):
    check_against_independent(*instance)


@settings(deadline=None)
@given(feasible_qps(ring=True))
def test_min_norm_qp_with_polygon_ring_equals_independent_solutions(instance):
    check_against_independent(*instance)


def test_min_norm_qp_batches_and_reports_infeasibility():
    rng = np.random.default_rng(5)
    G = rng.normal(size=(200, 6, 3))
    x0 = rng.normal(size=(200, 3))
    h = np.einsum("bmn,bn->bm", G, x0) + rng.exponential(size=(200, 6))
    out = min_norm_qp(G, h)                                     # > 64: grouped path
    small = min_norm_qp(G[:20], h[:20])                         # <= 64: padded path
    assert out.feasible.all() and np.allclose(out.x[:20], small.x, atol=1e-12)
    for b in range(0, 200, 25):
        assert np.allclose(out.x[b], slsqp_min_norm(G[b], h[b], x0[b]), atol=1e-5)
    Gi = np.array([[[1.0, 0.0], [-1.0, 0.0]], [[0.0, 0.0], [1.0, 0.0]]])
    hi = np.array([[-1.0, -1.0], [-1.0, 0.0]])                  # x <= -1 & x >= 1;  0 <= -1
    bad = min_norm_qp(Gi, hi)
    assert not bad.feasible.any() and np.all(np.isfinite(bad.x))
