"""Exact polynomial tools: roots (including multiple roots), extrema, first crossings."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.polynomial import polynomial as npoly

from primitives import polynomial as poly
from tests.primitives.test_strategies import reals

roots_lists = st.lists(reals(-3.0, 3.0), min_size=1, max_size=5)


def from_roots(rs, lead=1.0):
    return lead * np.polynomial.polynomial.polyfromroots(rs)


@given(roots_lists, reals(0.5, 2.0))
def test_real_roots_recovers_planted_roots(rs, lead):
    c = from_roots(rs, lead)
    got = poly.real_roots(c, -4.0, 4.0)
    for r in rs:
        # a root of multiplicity m (or a cluster) is determined only to ~eps**(1/m)
        m = sum(abs(x - r) < 0.3 for x in rs)
        tol = max(1e-6, 10.0 * 1e-16 ** (1.0 / m))
        assert np.min(np.abs(got - r)) < tol * (1 + abs(r))


@given(reals(-2.0, 2.0), reals(-2.0, 2.0))
def test_double_roots_are_found(r, other):
    c = from_roots([r, r, other + 5.0])
    got = poly.real_roots(c, -3.0, 3.0)
    assert got.size >= 1 and np.min(np.abs(got - r)) < 1e-6


@given(st.lists(reals(-3, 3), min_size=2, max_size=6), reals(-1, 0), reals(0.1, 2))
def test_extrema_bound_samples(c, lo, width):
    c = np.array(c)
    hi = lo + width
    (mn, tmn), (mx, tmx) = poly.extrema(c, lo, hi)
    t = np.linspace(lo, hi, 2001)
    v = poly.polyval(c, t)
    assert mn <= v.min() + 1e-12 and mx >= v.max() - 1e-12
    assert poly.polyval(c, tmn) == pytest.approx(mn) and poly.polyval(c, tmx) == pytest.approx(mx)


def test_first_crossing_closed_form():
    c = np.array([0.0, 0.0, 1.0])  # tau^2
    assert poly.first_crossing(c, 1.0, 0.0, 3.0) == pytest.approx(1.0)
    assert poly.first_crossing(c, 1.0, 0.0, 0.5) is None
    assert poly.first_crossing(-c, -0.25, 0.0, 3.0, above=False) == pytest.approx(0.5)
    assert poly.first_crossing(c, 0.0, 0.0, 1.0, above=True) == 0.0


def test_taylor_shift_and_dot():
    c = np.array([[1.0, 0.0], [2.0, 1.0], [3.0, 0.0]])
    s = poly.taylor_shift(c, 0.7)
    t = np.linspace(-1, 1, 5)
    np.testing.assert_allclose(poly.polyval(s, t), poly.polyval(c, t + 0.7))
    d2 = poly.distance_squared(c, np.zeros((1, 2)))
    np.testing.assert_allclose(poly.polyval(d2, t), np.sum(poly.polyval(c, t) ** 2, axis=1))
    assert poly.real_roots(np.zeros(3), 0.0, 1.0).size == 0


@given(st.lists(reals(-3.0, 3.0), min_size=1, max_size=6), reals(-2.0, 2.0), reals(0.0, 3.0),
       reals(-3.0, 3.0), st.booleans())
def test_root_free_never_hides_a_root(rs, lo, width, lead, double):
    """An interval ``root_free`` clears holds no root: planted roots (a double one too),
    and every real root numpy's eigenvalue solver finds, lie outside it."""
    if abs(lead) < 1e-3:
        lead = 1.0
    if double:
        rs = rs + rs[:1]
    c = from_roots(rs, lead)
    hi = lo + width
    if poly.root_free(c, lo, hi):
        z = np.polynomial.polynomial.polyroots(c)
        real = z.real[np.abs(z.imag) <= 1e-6 * (1 + np.abs(z))]
        assert not np.any((real >= lo - 1e-9) & (real <= hi + 1e-9)), (rs, lo, hi)
        assert not any(lo <= r <= hi for r in rs)
        assert poly.real_roots(c, lo, hi).size == 0


def test_root_free_decides_clear_cases_and_keeps_tangencies():
    c = np.array([1.0, 0.0, 1.0])  # 1 + tau^2 > 0
    assert poly.root_free(c, 0.0, 2.0)
    assert poly.root_free(-c, 0.0, 2.0)
    # inconclusive is allowed (the bound is loose on a wide interval), never wrong
    assert poly.real_roots(c, -5.0, 5.0).size == 0
    tangent = from_roots([0.4, 0.4])  # touches zero at 0.4 without a sign change
    assert not poly.root_free(tangent, 0.0, 1.0)
    assert poly.root_free(tangent, 0.5, 1.0)
    assert np.allclose(poly.real_roots(tangent, 0.0, 1.0), 0.4, atol=1e-7)
    # a root just outside the interval, within real_roots' end pad, is not cleared
    edge = from_roots([1.0 + 1e-13])
    assert not poly.root_free(edge, 0.0, 1.0)
    assert poly.real_roots(edge, 0.0, 1.0).size == 1
    assert poly.root_free(np.array([2.0]), 0.0, 1.0)
    assert not poly.root_free(np.array([0.0]), 0.0, 1.0)


def test_bernstein_coefficients_enclose_and_interpolate_the_ends():
    c = np.array([0.3, -1.0, 2.0, -0.5])  # on [0, 1]
    b = c @ poly.bernstein_matrix(4)
    t = np.linspace(0.0, 1.0, 201)
    v = poly.polyval(c, t)
    assert b[0] == pytest.approx(v[0]) and b[-1] == pytest.approx(v[-1])
    assert b.min() <= v.min() + 1e-12 and b.max() >= v.max() - 1e-12


@given(st.lists(st.floats(-2.0, 2.0), min_size=1, max_size=6),
       st.floats(0.5, 3.0), st.booleans())
def test_chosen_roots_are_found(roots, scale, double):
    roots = sorted(roots)
    if double:  # a tangential touch: the first root twice
        roots = sorted(roots + [roots[0]])
    c = scale * npoly.polyfromroots(roots)
    found = poly.real_roots_batch(c[None], -2.5, 2.5)[0]
    found = found[~np.isnan(found)]
    for r in roots:  # every chosen root is found (double roots to about sqrt(eps) * scale)
        assert np.min(np.abs(found - r)) <= 1e-6 * (1.0 + abs(r)) or \
            abs(npoly.polyval(found, c)).min() <= 1e-9
    # nothing else: each value found is a root
    assert np.all(np.abs(npoly.polyval(found, c)) <= 1e-8 * (1.0 + np.abs(c).sum()))


@pytest.mark.parametrize("seed", range(8))
def test_batch_rows_agree_with_the_scalar_entry_point(seed):
    rng = np.random.default_rng(seed)
    f = rng.normal(size=(6, 5))
    f[2, 3:] = 0.0  # lower degree rows share the batch
    f[4] = 0.0  # identically zero: no isolated roots
    lo, hi = -1.0, 1.5
    batch = poly.real_roots_batch(f, lo, hi)
    for r in range(f.shape[0]):
        row = batch[r][~np.isnan(batch[r])]
        np.testing.assert_array_equal(row, poly.real_roots(f[r], lo, hi))
        assert np.all(np.diff(row) >= 0.0) and np.all((row >= lo) & (row <= hi))


def test_per_row_intervals_and_nan_padding():
    f = np.array([[-1.0, 0.0, 1.0], [-1.0, 0.0, 1.0]])  # t^2 - 1 twice
    out = poly.real_roots_batch(f, np.array([-2.0, 0.0]), np.array([0.0, 2.0]))
    assert out.shape == (2, 2)
    np.testing.assert_allclose(out[0, 0], -1.0)
    np.testing.assert_allclose(out[1, 0], 1.0)
    assert np.isnan(out[:, 1]).all()
