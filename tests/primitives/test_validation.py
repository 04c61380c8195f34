"""Tests for primitives.validation: one wording per kind of error, plain numbers."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from planner import metrics
from planner.baselines import Reynolds
from planner.baselines.stepping import zoh_step
from planner.neighbourhoods import knn, knn_graph, neighbourhood_centres
from primitives import validation as V

NUMPY_REALS = [np.float64, np.float32, np.int64, np.int32]


def test_doctests():
    result = doctest.testmod(V, raise_on_error=False, verbose=False)
    assert result.attempted >= 8 and result.failed == 0


@given(st.floats(allow_nan=False, allow_infinity=False, width=32, max_value=-1.0),
       st.sampled_from([np.float64, np.float32]))
def test_messages_print_plain_numbers(x, kind):
    value = kind(x)
    with pytest.raises(ValueError) as err:
        V.positive_scalar("R", value)
    assert str(err.value) == f"R must be > 0, got {float(value)!r}"
    assert "np." not in str(err.value)


@pytest.mark.parametrize("kind", NUMPY_REALS)
def test_numpy_scalars_are_described_as_python_numbers(kind):
    assert V.describe(kind(3)) == repr(kind(3).item())
    assert V.describe([kind(1), kind(2)]) == repr([kind(1).item(), kind(2).item()])
    with pytest.raises(ValueError, match=r"^x must be >= 0, got -3(\.0)?$"):
        V.nonnegative_scalar("x", kind(-3))


def test_integer_messages_are_plain():
    with pytest.raises(TypeError, match=r"^k must be an integer, got 2\.5$"):
        V.integer_at_least("k", np.float64(2.5), 1)
    with pytest.raises(ValueError, match=r"^k must be >= 1 and <= 4, got 5$"):
        V.integer_at_least("k", np.int64(5), 1, high=4)


def test_finite_number_wording():
    for bad in (math.nan, np.float64("inf"), np.array(-np.inf)):
        with pytest.raises(ValueError, match=r"^t0 must be a finite number, got (nan|inf|-inf)$"):
            V.finite_scalar("t0", bad)
    for bad in ("1.0", True, 1j, [1.0, 2.0]):
        with pytest.raises(TypeError, match="^t0 must be a real number, got "):
            V.finite_scalar("t0", bad)


def test_array_wordings():
    with pytest.raises(ValueError, match=r"^p0 must have shape \(3,\), got shape \(2,\)$"):
        V.finite_array("p0", [0.0, 1.0], shape=(3,))
    with pytest.raises(ValueError, match=r"^p0 must have shape \(\.\.\., 2\), got shape \(3,\)$"):
        V.finite_array("p0", [0.0, 1.0, 2.0], last=2)
    with pytest.raises(ValueError, match=r"^x must have shape \(n0, n1\), got shape \(3,\)$"):
        V.finite_array("x", [0.0, 1.0, 2.0], ndim=2)
    bad = np.zeros((6, 2))
    bad[[1, 4], 0] = np.nan
    for fn in (V.finite_array, V.finite_view, V.points):
        with pytest.raises(ValueError, match=r"^x must be finite, got non-finite entries in "
                                             r"rows \[1, 4\]$"):
            fn("x", bad)
    with pytest.raises(ValueError, match=r"indices \[2\]$"):
        V.finite_array("x", [0.0, 1.0, np.inf])
    with pytest.raises(TypeError, match="^x must be a real array, got "):
        V.finite_array("x", ["a"])


def test_points_and_flock_state():
    with pytest.raises(ValueError, match=r"^positions must have shape \(N, d\) with N >= 2, "
                                         r"got shape \(1, 2\)$"):
        V.points("positions", [[0.0, 0.0]], min_points=2)
    assert V.points("v", np.zeros((3, 4, 2)), series=True).shape == (3, 4, 2)
    with pytest.raises(ValueError, match=r"\(N, d\) or \(T, N, d\)"):
        V.points("v", np.zeros(3), series=True)
    p = np.zeros((3, 2))
    assert V.flock_state(p, p)[0] is p  # no copy of float64 input
    with pytest.raises(ValueError, match=r"^velocities must have shape \(3, 2\), "
                                         r"got shape \(3, 3\)$"):
        V.flock_state(p, np.zeros((3, 3)))


def test_neighbour_indices():
    good = np.array([[1, 2], [0, 2], [0, 1]])
    assert V.neighbour_indices("nb", good, 3, k_min=1, distinct=True).dtype == np.intp
    cases = [
        ([[1], [0]], 3, ValueError, r"^nb must have shape \(3, k\), got shape \(2, 1\)$"),
        (np.zeros((3, 3), int), 3, ValueError, r"with 1 <= k < N = 3"),
        ([[1.0], [0.0], [0.0]], 3, TypeError, r"^nb must be an integer array, got dtype"),
        ([[1], [3], [0]], 3, ValueError, r"^nb must hold indices in \[0, 3\), got range \[0, 3\]$"),
        ([[1], [1], [2]], 3, ValueError, r"^nb must not list a boid as its own neighbour, got "
                                         r"rows \[1, 2\]$"),
        ([[1, 1], [0, 2], [0, 1]], 3, ValueError, r"^nb must not repeat an index within a row, "
                                                  r"got row 0 = \[1, 1\]$"),
    ]
    for value, n, exc, pattern in cases:
        with pytest.raises(exc, match=pattern):
            V.neighbour_indices("nb", value, n, k_min=1, distinct=True)


def test_distinct_points():
    V.distinct_points("p", np.array([[0.0, 0.0], [1e-9, 0.0]]))
    with pytest.raises(ValueError, match=r"^p must hold distinct points, got rows 0 and 1 at "
                                         r"distance 1e-09$"):
        V.distinct_points("p", np.array([[0.0, 0.0], [1e-9, 0.0]]), atol=1e-8)
    with pytest.raises(ValueError, match="rows 1 and 3 at distance 0.0"):
        V.distinct_points("p", np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 0.0], [1.0, 2.0]]))


# one wording, whichever module validates ------------------------------------------------------
def _message(fn, *args, **kw) -> str:
    with pytest.raises((ValueError, TypeError)) as err:
        fn(*args, **kw)
    return str(err.value)


def test_one_wording_for_bad_positions_across_modules():
    flat = np.zeros(6)
    want = "positions must have shape (N, d) with N >= 2, got shape (6,)"
    assert _message(knn, flat, 1) == want
    assert _message(Reynolds(R=0.1).control, flat, flat, np.zeros((6, 1), int)) == want
    assert _message(metrics.nearest_distance, flat) == (
        "positions must have shape (N, d) or (T, N, d) with N >= 2, got shape (6,)")
    bad = np.zeros((4, 2))
    bad[2, 1] = np.nan
    want = "positions must be finite, got non-finite entries in rows [2]"
    nb = np.array([[1], [0], [3], [2]])
    assert _message(knn, bad, 1) == want
    assert _message(Reynolds(R=0.1).control, bad, np.zeros((4, 2)), nb) == want
    assert _message(metrics.nearest_distance, bad) == want
    assert _message(neighbourhood_centres, bad, nb) == want


def test_one_wording_for_bad_neighbours_across_modules():
    p = np.eye(3)
    own = [[0], [0], [1]]
    want = "neighbours must not list a boid as its own neighbour, got rows [0]"
    assert _message(knn_graph, own) == want
    assert _message(Reynolds(R=0.1).control, p, np.zeros((3, 3)), own) == want
    out_of_range = [[1], [5], [0]]
    want = "neighbours must hold indices in [0, 3), got range [0, 5]"
    assert _message(knn_graph, out_of_range) == want
    assert _message(neighbourhood_centres, p, out_of_range) == want
    assert _message(Reynolds(R=0.1).control, p, np.zeros((3, 3)), out_of_range) == want


def test_step_speed_message_is_plain():
    p = np.zeros((3, 2))
    text = _message(zoh_step, p, [[0, 0], [3, 0], [0, 0]], p, 0.1, v_max=2.0)
    assert text.endswith("got |v_1|=3.0") and "np." not in text


def test_no_other_validation_helpers_are_left():
    import pathlib

    import planner.metrics
    import planner.neighbourhoods

    root = pathlib.Path(V.__file__).resolve().parents[1]
    assert not (root / "planner" / "baselines" / "_validation.py").exists()
    assert not (root / "primitives" / "_validate.py").exists()
    for name in ("_positions", "_count", "_neighbour_array"):
        assert not hasattr(planner.neighbourhoods, name)
    assert not hasattr(planner.metrics, "_states")
