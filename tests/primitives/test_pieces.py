"""primitives.pieces: the piecewise-polynomial core, checked against NumPy's independent
polynomial evaluation and against invariants on random input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from numpy.polynomial import polynomial as npoly

from primitives import Coast, Cubic, Trajectory
from primitives import pieces as pc
from primitives.tolerances import BREAK_RTOL

coef = st.floats(-3.0, 3.0, allow_nan=False, allow_subnormal=False, width=64)


def _ref_rows(c: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Row r of ``c (n, q, d)`` at ``tau[r]`` by numpy.polynomial (an independent evaluator)."""
    return np.stack([npoly.polyval(tau[r], c[r]) for r in range(c.shape[0])])


@given(arrays(float, st.tuples(st.integers(1, 4), st.integers(1, 7), st.integers(1, 3)),
              elements=coef),
       st.lists(st.floats(-2.0, 2.0), min_size=4, max_size=4))
def test_horner_is_numpy_polyval_row_by_row(c, ts):
    tau = np.array(ts[: c.shape[0]])
    np.testing.assert_allclose(pc.horner(c, tau), _ref_rows(c, tau), rtol=1e-12, atol=1e-12)


@given(arrays(float, st.tuples(st.integers(1, 4), st.integers(1, 7), st.integers(1, 3)),
              elements=coef),
       st.lists(st.floats(-2.0, 2.0), min_size=4, max_size=4),
       st.floats(-1.0, 1.0))
def test_shift_re_expands_each_row_at_its_offset(c, hs, sigma):
    h = np.array(hs[: c.shape[0]])
    shifted = pc.shift(c, h)
    at = np.full(c.shape[0], sigma)
    np.testing.assert_allclose(pc.horner(shifted, at), _ref_rows(c, at + h),
                               rtol=1e-10, atol=1e-10)
    # scalar rows (n, q) are re-expanded the same way (to rounding)
    np.testing.assert_allclose(pc.shift(c[:, :, 0], h), shifted[:, :, 0], rtol=1e-14,
                               atol=1e-14)


@given(arrays(float, st.tuples(st.integers(1, 3), st.integers(1, 6), st.integers(1, 3)),
              elements=coef),
       arrays(float, st.tuples(st.integers(1, 3), st.integers(1, 6), st.integers(1, 3)),
              elements=coef),
       st.floats(-1.5, 1.5))
def test_dot_and_sqnorm_are_the_pointwise_products(a, b, t):
    n, d = min(a.shape[0], b.shape[0]), min(a.shape[2], b.shape[2])
    a, b = a[:n, :, :d], b[:n, :, :d]
    tau = np.full(n, t)
    pa, pb = pc.horner(a, tau), pc.horner(b, tau)
    np.testing.assert_allclose(pc.horner(pc.dot(a, b), tau), np.sum(pa * pb, axis=1),
                               rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(pc.horner(pc.sqnorm(a), tau), np.sum(pa * pa, axis=1),
                               rtol=1e-10, atol=1e-10)


@given(arrays(float, st.tuples(st.integers(1, 3), st.integers(1, 6), st.integers(1, 2)),
              elements=coef))
def test_antiderivative_undoes_the_derivative(c):
    np.testing.assert_allclose(pc.derivative(pc.antiderivative(c)), c, rtol=1e-14, atol=0)
    assert np.all(pc.antiderivative(c)[:, 0] == 0.0)


def _random_pieces(rng, m=3, d=2, t0=0.0, t1=2.0, n=4):
    inner = np.sort(rng.uniform(t0, t1, size=n - 1))
    breaks = np.concatenate(([t0], inner, [t1]))
    return pc.Pieces(breaks, rng.normal(size=(n, m + 1, d)))


@pytest.mark.parametrize("seed", range(5))
def test_union_breaks_merges_near_duplicates_and_keeps_the_ends(seed):
    rng = np.random.default_rng(seed)
    a = np.sort(np.concatenate(([0.0, 3.0], rng.uniform(0, 3, 5))))
    tol = BREAK_RTOL * (1.0 + 3.0)
    b = np.concatenate(([0.0], a[1:-1] + 0.3 * tol, [3.0 - 0.5 * tol]))
    u = pc.union_breaks(a, b)
    assert u[0] == 0.0 and u[-1] == 3.0
    assert np.all(np.diff(u) > tol)
    np.testing.assert_array_equal(u, a)  # every shifted copy is the same breakpoint


@pytest.mark.parametrize("seed", range(5))
def test_stack_on_grid_keeps_every_motion_and_coasts_past_its_end(seed):
    rng = np.random.default_rng(seed)
    parts = [_random_pieces(rng, t1=1.5 + 0.5 * j, n=2 + j) for j in range(3)]
    grid, coeffs = pc.stack_on_grid(parts, 0.25, 2.5)
    assert grid[0] == 0.25 and grid[-1] == 2.5
    for j, p in enumerate(parts):
        stacked = pc.Pieces(grid, coeffs[j])
        inside = np.linspace(0.25, min(p.t1, 2.5), 17)
        np.testing.assert_allclose(pc.values(stacked, inside), pc.values(p, inside),
                                   rtol=1e-10, atol=1e-10)
        if p.t1 < 2.5:
            late = np.linspace(p.t1, 2.5, 5)
            pe, ve = pc.values(p, np.array([p.t1])), pc.values(p, np.array([p.t1]), 1)
            np.testing.assert_allclose(pc.values(stacked, late),
                                       pe + ve * (late - p.t1)[:, None], rtol=1e-9, atol=1e-9)


def test_from_polynomials_rejects_a_motion_that_starts_late():
    p = pc.Pieces(np.array([1.0, 2.0]), np.zeros((1, 2, 2)))
    with pytest.raises(ValueError, match="starts at t=1.0"):
        pc.from_polynomials(p.breaks, p.coeffs, 0.0, 2.0)


@pytest.mark.parametrize("seed", range(4))
def test_merged_puts_two_motions_on_their_common_breaks(seed):
    rng = np.random.default_rng(seed)
    a, b = _random_pieces(rng, n=3), _random_pieces(rng, m=1, n=4)
    grid, ca, cb = pc.merged(a, b, 0.1, 1.9)
    assert set(grid[1:-1]) == {t for t in np.concatenate((a.breaks, b.breaks))
                               if 0.1 < t < 1.9}
    ts = np.linspace(0.1, 1.9, 23)
    np.testing.assert_allclose(pc.values(pc.Pieces(grid, ca), ts), pc.values(a, ts), atol=1e-10)
    np.testing.assert_allclose(pc.values(pc.Pieces(grid, cb), ts), pc.values(b, ts), atol=1e-10)


def test_concat_and_compact_keep_the_motion():
    rng = np.random.default_rng(3)
    a = _random_pieces(rng, t0=0.0, t1=1.0, n=2)
    b = _random_pieces(rng, m=1, t0=1.0, t1=2.0, n=2)
    whole = pc.concat([a, b])
    assert whole.coeffs.shape == (4, 4, 2) and whole.t0 == 0.0 and whole.t1 == 2.0
    # a sliver piece is absorbed by its neighbour; trailing zero coefficients are dropped
    br = np.array([0.0, 1e-14, 1.0])
    co = np.zeros((2, 5, 2))
    co[1, :2] = [[1.0, 2.0], [3.0, 4.0]]
    small = pc.compact(br, co, 1e-12)
    assert small.breaks.tolist() == [0.0, 1.0] and small.coeffs.shape == (1, 2, 2)
    ts = np.array([0.5, 1.0])
    np.testing.assert_allclose(pc.values(small, ts), pc.values(pc.Pieces(br, co), ts),
                               atol=1e-12)


def test_checked_validates_and_freezes():
    p = pc.checked([0.0, 1.0, 2.0], np.ones((2, 3, 2)))
    assert not p.breaks.flags.writeable and not p.coeffs.flags.writeable
    with pytest.raises(ValueError, match="strictly increasing"):
        pc.checked([0.0, 2.0, 1.0], np.ones((2, 3, 2)))
    with pytest.raises(ValueError, match=r"shapes \(3,\) and \(1, 3, 2\)"):
        pc.checked([0.0, 1.0, 2.0], np.ones((1, 3, 2)))
    with pytest.raises(ValueError, match="finite"):
        pc.checked([0.0, np.nan], np.ones((1, 3, 2)))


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
