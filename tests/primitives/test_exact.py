"""Exact trajectory-level checks against dense sampling and closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from primitives import (
    Trajectory,
    control_extrema,
    distance_squared_extrema,
    first_distance_crossing,
    largest_violation,
    merged_pieces,
    speed_extrema,
)
from primitives import polynomial as poly
from tests.primitives.test_strategies import centres, dims, plans, reals

pairs = dims.flatmap(lambda d: st.tuples(plans(d), centres(d)))
GRID = np.linspace(0.0, 4.0, 8001)


def sampled_d2(x, y, t=GRID):
    return np.sum((x.position(t) - y.position(t)) ** 2, axis=1)


@given(pairs)
def test_merged_pieces_reproduce_both(pair):
    x, y = pair
    b, cx, cy = merged_pieces(x, y)
    assert set(np.round(x.breaks, 12)) | set(np.round(y.breaks, 12)) >= set(np.round(b, 12))
    for k in range(b.shape[0] - 1):
        t = np.linspace(b[k], b[k + 1], 5)
        np.testing.assert_allclose(poly.polyval(cx[k], t - b[k]), x.position(t), atol=1e-9)
        np.testing.assert_allclose(poly.polyval(cy[k], t - b[k]), y.position(t), atol=1e-9)


@given(pairs)
def test_distance_extrema_bound_samples(pair):
    x, y = pair
    lo, hi = distance_squared_extrema(x, y)
    d2 = sampled_d2(x, y)
    assert lo.value <= d2.min() + 1e-9 and hi.value >= d2.max() - 1e-9
    assert lo.value == pytest.approx(float(sampled_d2(x, y, np.array([lo.time]))[0]), abs=1e-9)


@given(pairs, reals(0.1, 9.0), st.booleans())
def test_first_crossing_against_samples(pair, level, above):
    x, y = pair
    t = first_distance_crossing(x, y, level, above=above)
    d2 = sampled_d2(x, y)
    bad = d2 > level if above else d2 < level
    if t is None:
        assert not np.any(bad & (np.abs(d2 - level) > 1e-9))
        return
    assert not np.any(bad[GRID < t - 1e-9] & (np.abs(d2[GRID < t - 1e-9] - level) > 1e-9))
    v = float(sampled_d2(x, y, np.array([t]))[0])
    assert t == 0.0 or v == pytest.approx(level, abs=1e-7 * (1 + level))


@given(pairs, reals(0.2, 3.0))
def test_largest_violation(pair, D):
    x, c = pair
    g = largest_violation(x, c, D)
    assert g.value >= np.max(sampled_d2(x, c) - D**2) - 1e-9


@given(dims.flatmap(plans))
def test_speed_and_control_extrema(x):
    v = np.linalg.norm(x.velocity(GRID), axis=1)
    u = np.linalg.norm(x.control(GRID), axis=1)
    (vmin, _), (vmax, tv) = speed_extrema(x)
    (umin, _), (umax, _) = control_extrema(x)
    assert vmin <= v.min() + 1e-7 and vmax >= v.max() - 1e-9
    assert vmax == pytest.approx(float(np.linalg.norm(x.velocity(tv))), abs=1e-9)
    assert umax >= u.max() - 1e-9 and umin <= u.min() + 1e-7
    (w, _), _ = speed_extrema(x, 1.0, 2.0)
    assert w >= vmin - 1e-7


def test_closed_forms():
    a = Trajectory.coast(0.0, 2.0, [0.0, 0.0], [1.0, 0.0])
    b = Trajectory.coast(0.0, 2.0, [2.0, 1.0], [-1.0, 0.0])
    lo, hi = distance_squared_extrema(a, b)
    assert lo == (pytest.approx(1.0), pytest.approx(1.0))
    assert hi.value == pytest.approx(5.0)
    assert first_distance_crossing(a, b, 2.0) == pytest.approx(1.0 - np.sqrt(0.25))
    assert first_distance_crossing(a, b, 0.5) is None
    assert first_distance_crossing(a, b, 4.0, above=True) == 0.0
    g = largest_violation(a, b, 1.0, ta=0.5, tb=1.5)
    assert g.value == pytest.approx(1.0) and g.time in (0.5, 1.5)


def test_bad_input_names_the_argument():
    a = Trajectory.coast(0.0, 2.0, [0.0, 0.0], [1.0, 0.0])
    with pytest.raises(TypeError, match="y"):
        distance_squared_extrema(a, 3.0)
    with pytest.raises(ValueError, match="ta"):
        distance_squared_extrema(a, a, ta=-1.0)
    with pytest.raises(ValueError, match="tb"):
        speed_extrema(a, 1.0, np.nan)
    with pytest.raises(ValueError, match="radius"):
        largest_violation(a, a, -1.0)
    with pytest.raises(ValueError, match="level"):
        first_distance_crossing(a, a, np.inf)
    b = Trajectory.coast(3.0, 4.0, [0.0, 0.0], [1.0, 0.0])
    with pytest.raises(ValueError, match="no time interval"):
        merged_pieces(a, b)
