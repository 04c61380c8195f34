"""Tests for planner.params.Params and planner.plans: validation and records."""

from __future__ import annotations

import math

import numpy as np
import pytest

from planner.params import Params
from planner.plans import STATUSES, ConstraintSummary


def test_defaults_and_types():
    p = Params(R=0.1, D=1)
    assert p.R == 0.1 and p.D == 1.0 and isinstance(p.D, float)
    assert p.k == 6 and p.alpha == 10.0 and p.v_max is None and p.u_max is None
    assert p.horizon == 1.0
    q = Params(R=np.float32(0.5), D=np.int64(2), k=np.int32(3), v_max=2, u_max=3.0)
    assert isinstance(q.R, float) and isinstance(q.k, int) and q.v_max == 2.0


def test_frozen():
    p = Params(R=0.1, D=1.0)
    with pytest.raises(AttributeError):
        p.R = 2.0  # type: ignore[misc]


@pytest.mark.parametrize(("kw", "field"), [
    ({"R": 0.0}, "R"), ({"R": -1.0}, "R"), ({"R": math.nan}, "R"), ({"R": math.inf}, "R"),
    ({"D": 0.0}, "D"), ({"D": -0.5}, "D"), ({"D": math.nan}, "D"),
    ({"alpha": -1e-3}, "alpha"), ({"alpha": math.inf}, "alpha"),
    ({"v_max": 0.0}, "v_max"), ({"v_max": -2.0}, "v_max"), ({"v_max": math.nan}, "v_max"),
    ({"u_max": 0.0}, "u_max"), ({"u_max": math.inf}, "u_max"),
    ({"horizon": 0.0}, "horizon"), ({"horizon": -1.0}, "horizon"),
    ({"horizon": math.inf}, "horizon"),
    ({"k": 0}, "k"), ({"k": -3}, "k"),
    ({"k": 1, "D": 0.1, "R": 0.1}, "D"),
])
def test_bad_values_name_the_field(kw, field):
    args = {"R": 0.1, "D": 1.0} | kw
    with pytest.raises(ValueError, match=field):
        Params(**args)


@pytest.mark.parametrize(("kw", "field"), [
    ({"R": "1"}, "R"), ({"D": None}, "D"), ({"k": 2.0}, "k"), ({"k": True}, "k"),
    ({"alpha": [1.0]}, "alpha"), ({"v_max": "fast"}, "v_max"), ({"R": True}, "R"),
])
def test_bad_types_name_the_field(kw, field):
    args = {"R": 0.1, "D": 1.0} | kw
    with pytest.raises(TypeError, match=field):
        Params(**args)


def test_value_in_message():
    with pytest.raises(ValueError, match=r"-2\.5"):
        Params(R=-2.5, D=1.0)


def test_constraint_summary_unpacks():
    s = ConstraintSummary(-0.1, 1.0, 0.2, 0.5, 3, 1.0, 0.0, 2.0, 0.0)
    g, m = s
    assert (g, m) == (-0.1, 0.2)
    assert set(STATUSES) == {"optimal", "slack", "partial", "separating", "infeasible"}


def test_flocking_radius_below_2r():
    # k == 1: the centre is the one neighbour, at least 2R away from a safe boid.
    with pytest.raises(ValueError, match=r"D must be >= 2R when k == 1 .* got D=0\.5, R=1\.0"):
        Params(R=1.0, D=0.5, k=1)
    # k >= 2: reachable by neighbours on both sides, but not at a flock's edge: a warning
    # naming the values and the reason.
    with pytest.warns(UserWarning, match=r"D=0\.5 < 2R=2\.0: with k=6 .* edge of a flock"):
        p = Params(R=1.0, D=0.5)
    assert p.D == 0.5
    with pytest.warns(UserWarning, match="k=2"):
        Params(R=1.0, D=1.999, k=2)
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Params(R=1.0, D=2.0)  # D == 2R: no warning
        Params(R=1.0, D=2.0, k=1)


def test_flocking_radius_below_2r_is_kept_by_a_surrounded_boid():
    # What the warning says is possible: two neighbours on opposite sides, 2R from the boid,
    # put the centre on the boid (task g = -D^2 < 0 for any D > 0, safety margin 0).
    R, D = 1.0, 0.5
    boid, nbs = np.zeros(2), np.array([[2.0 * R, 0.0], [-2.0 * R, 0.0]])
    centre = nbs.mean(axis=0)
    assert np.sum((boid - centre) ** 2) - D**2 < 0.0
    assert np.min(np.sum((nbs - boid) ** 2, axis=1)) - 4.0 * R**2 >= 0.0


def test_docstring_examples():
    import doctest

    import planner.params
    result = doctest.testmod(planner.params)
    assert result.attempted >= 2 and result.failed == 0
