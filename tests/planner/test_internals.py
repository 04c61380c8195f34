"""Tests for the planner's building blocks: exact extrema, aligned pieces, the representer
form of touch constraints and its dual solve, and the batched planner."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.optimize import minimize

from planner import touch
from planner.batched import plan_many
from planner.hybrid import plan
from planner.params import Params
from primitives import Coast, Cubic, Trajectory, mean_trajectory
from primitives import bounds as pb
from primitives import pieces as pc
from primitives import polynomial as poly

coef = st.floats(-5, 5, allow_nan=False, allow_infinity=False)


@given(arrays(float, st.tuples(st.integers(1, 5), st.integers(1, 8)), elements=coef),
       st.lists(st.floats(0.05, 3.0), min_size=5, max_size=5))
def test_grouped_max_is_the_exact_maximum(f, hs):
    h = np.array(hs[: f.shape[0]] + [1.0] * max(0, f.shape[0] - 5))[: f.shape[0]]
    bounds = np.array([0, f.shape[0]])
    v, tau, r = pb.grouped_max(f, h, bounds, np.array([-np.inf]))
    ref = max(poly.extrema(f[i], 0.0, h[i])[1][0] for i in range(f.shape[0]))
    assert abs(v[0] - ref) <= 1e-9 * (1 + abs(ref))
    assert abs(poly.polyval(f[r[0]], tau[0]) - v[0]) <= 1e-9 * (1 + abs(v[0]))
    m, _, _ = pb.min_over(f, h)
    assert abs(m - min(poly.extrema(f[i], 0.0, h[i])[0][0] for i in range(f.shape[0]))) \
        <= 1e-9 * (1 + abs(m))


@given(arrays(float, st.tuples(st.integers(1, 5), st.integers(2, 8)), elements=coef),
       st.floats(0.05, 3.0), st.floats(-3.0, 3.0), st.booleans())
def test_grouped_max_bound_mode_decides_like_the_exact_maximum(f, h0, floor, decide):
    """With a floor, the value may be a bound (or, for a ``decide`` group, any value over
    the floor), but it is on the same side of the floor as the exact maximum."""
    h = np.full(f.shape[0], h0)
    bounds = np.array([0, f.shape[0]])
    v, tau, r = pb.grouped_max(f, h, bounds, np.array([floor]), np.array([decide]))
    ref = max(poly.extrema(f[i], 0.0, h[i])[1][0] for i in range(f.shape[0]))
    tol = 1e-9 * (1 + abs(ref))
    if ref <= floor - tol:  # below the floor: a bound of the maximum, still below it
        assert ref - tol <= v[0] <= floor + tol
    elif ref > floor + tol:  # over the floor: a value over it (the maximum unless decide)
        assert v[0] > floor
        assert decide or abs(v[0] - ref) <= tol
    if not np.isnan(tau[0]):
        assert abs(poly.polyval(f[r[0]], tau[0]) - v[0]) <= tol


def test_split_matrix_gives_the_halves():
    rng = np.random.default_rng(1)
    f = rng.normal(size=(20, 7))
    h = rng.uniform(0.1, 2.0, size=20)
    halves = (pb.bernstein(f, h) @ pb._split_matrix(7)).reshape(40, 7)
    left = pb.bernstein(f, h / 2)
    right = pb.bernstein(np.stack([poly.taylor_shift(f[i], h[i] / 2) for i in range(20)]),
                              h / 2)
    assert np.allclose(halves[0::2], left, atol=1e-12)
    assert np.allclose(halves[1::2], right, atol=1e-12)


def test_bernstein_bound_encloses():
    rng = np.random.default_rng(0)
    f = rng.normal(size=(50, 6))
    h = rng.uniform(0.1, 2.0, size=50)
    ub = pb.upper_bounds(f, h)
    for i in range(50):
        assert poly.extrema(f[i], 0.0, h[i])[1][0] <= ub[i] + 1e-12


def test_stack_on_grid_reproduces_the_motions():
    rng = np.random.default_rng(1)
    trajs = [Trajectory([Cubic(-0.5, 0.3, *rng.normal(size=(4, 2))),
                         Coast(0.3, 0.9, np.zeros(2), np.ones(2))], _check=False),
             Trajectory([Cubic(0.0, 2.0, *rng.normal(size=(4, 2)))]),
             Trajectory([Coast(0.0, 0.4, np.ones(2), np.ones(2))])]
    grid, C = pc.stack_on_grid([t.polynomial_pieces() for t in trajs], 0.1, 1.5)
    ts = np.linspace(0.1, 1.5, 41)
    for j, t in enumerate(trajs):
        np.testing.assert_allclose(pc.values(pc.Pieces(grid, C[j]), ts),
                                   t.extended(1.5).position(ts), atol=1e-12)
    with pytest.raises(ValueError, match="starts"):
        pc.stack_on_grid([trajs[1].polynomial_pieces()], -1.0, 1.0)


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
