"""primitives.bounds: Bernstein bounds and the batched exact extrema the planner's exact
check is built on, against the scalar exact extrema of primitives.polynomial."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from primitives import bounds as pb
from primitives import polynomial as poly

coef = st.floats(-5, 5, allow_nan=False, allow_infinity=False)
seeds = st.integers(0, 2**32 - 1)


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


@given(st.integers(1, 4), st.integers(1, 4), st.integers(3, 7), seeds,
       st.floats(-2.0, 2.0), st.booleans())
def test_grouped_max_names_the_owner_of_the_maximum(owners, pieces_, q, seed, floor,
                                                    decide):
    """A multi-owner group (the safety rows of several neighbours) in bound mode: on the
    same side of the floor as the exact maximum, and over the floor the row returned
    belongs to the owner of the exact maximum (the closest neighbour)."""
    rng = np.random.default_rng(seed)
    f = rng.normal(size=(owners * pieces_, q))
    h = rng.uniform(0.05, 1.0, owners * pieces_)
    extra = rng.normal(size=(2, q))  # a second group, always exact
    F = np.concatenate([f, extra])
    Hh = np.concatenate([h, [0.5, 0.7]])
    v, tau, r = pb.grouped_max_lists(F, Hh, [0, f.shape[0], F.shape[0]],
                                          [floor, -np.inf], [decide, False], [pieces_, 2])
    exact = [poly.extrema(f[i], 0.0, h[i])[1][0] for i in range(f.shape[0])]
    ref = max(exact)
    tol = 1e-9 * (1 + abs(ref))
    if ref <= floor - tol:
        assert v[0] <= floor + tol
    elif ref > floor + tol:
        assert v[0] > floor
        assert decide or v[0] == pytest.approx(ref, abs=tol)
        best = [i // pieces_ for i, e in enumerate(exact) if e >= ref - tol]
        assert r[0] // pieces_ in best
    ref2 = max(poly.extrema(extra[i], 0.0, Hh[-2 + i])[1][0] for i in range(2))
    assert v[1] == pytest.approx(ref2, abs=1e-9 * (1 + abs(ref2)))
    assert r[1] in (f.shape[0], f.shape[0] + 1)
    # The array form says the same.
    va, ta, ra = pb.grouped_max(F, Hh, np.array([0, f.shape[0], F.shape[0]]),
                                     np.array([floor, -np.inf]), np.array([decide, False]),
                                     [pieces_, 2])
    np.testing.assert_array_equal(va, v)
    np.testing.assert_array_equal(ta, tau)
    np.testing.assert_array_equal(ra, r)


@pytest.mark.parametrize("pieces_", [1, 3])
def test_bound_mode_keeps_the_owner_whose_interior_peak_is_larger(pieces_):
    """Owner 0 is over the floor at an end; owner 1 peaks higher inside its interval: the
    group's row must be owner 1's (the closest neighbour), not the larger end value's."""
    h, floor = 1.0, 0.5
    flat = np.array([floor + 1.0, 0.0, 0.0])
    peak = np.array([floor - 1.0, 12.0, -12.0])  # ends at floor - 1, peak floor + 2 at h/2
    low = np.array([-5.0, 0.0, 0.0])
    f = np.stack([flat] + [low] * (pieces_ - 1) + [low] * (pieces_ - 1) + [peak])
    n = f.shape[0]
    v, tau, r = pb.grouped_max_lists(f, np.full(n, h), [0, n], [floor], [True],
                                          [pieces_])
    assert r[0] // pieces_ == 1
    assert v[0] == pytest.approx(floor + 2.0) and tau[0] == pytest.approx(0.5 * h)


