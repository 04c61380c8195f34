"""Hypothesis strategies shared by the primitives tests (imported by the other test files).

They build valid inputs directly -- chained cubics that meet in position and velocity,
neighbourhood centres as means of such plans -- so no test filters its examples.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from primitives import Cubic, Trajectory, mean_trajectory

__all__ = ["reals", "vectors", "unit_vectors", "dims", "plans", "centres"]

dims = st.sampled_from([2, 2, 3])


def reals(lo: float, hi: float):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False, width=64)


def vectors(d: int, scale: float = 3.0):
    return st.lists(reals(-scale, scale), min_size=d, max_size=d).map(np.array)


@st.composite
def unit_vectors(draw, d: int):
    """Unit vectors from a Gaussian-like draw bounded away from zero."""
    axis = draw(st.integers(0, d - 1))
    sign = draw(st.sampled_from([-1.0, 1.0]))
    w = draw(vectors(d, 1.0))
    w[axis] = sign * (1.0 + abs(w[axis]))
    return w / np.linalg.norm(w)


@st.composite
def plans(draw, d: int, t0: float = 0.0, t_end: float = 4.0, max_arcs: int = 3):
    """A continuous plan of 1..max_arcs cubics from ``t0``, coasting on to ``t_end``.

    Arc lengths are drawn as weights in [1, 3] (no arc is shorter than a fraction of the
    span), with a coast of the same kind of weight at the end.
    """
    n = draw(st.integers(1, max_arcs))
    w = np.array(draw(st.lists(reals(1.0, 3.0), min_size=n + 1, max_size=n + 1)))
    times = t0 + (t_end - t0) * np.concatenate(([0.0], np.cumsum(w) / np.sum(w)))[: n + 1]
    p, v = draw(vectors(d)), draw(vectors(d, 1.0))
    arcs = []
    for a, b in zip(times[:-1], times[1:], strict=True):
        p1, v1 = draw(vectors(d)), draw(vectors(d, 1.0))
        arcs.append(Cubic.between(float(a), p, v, float(b), p1, v1))
        p, v = arcs[-1].position(float(b)), arcs[-1].velocity(float(b))
    return Trajectory(arcs).extended(t_end)


@st.composite
def centres(draw, d: int, t0: float = 0.0, t_end: float = 4.0):
    """A neighbourhood centre: the mean of k = 1..3 plans on ``[t0, t_end]``."""
    k = draw(st.integers(1, 3))
    return mean_trajectory([draw(plans(d, t0, t_end)) for _ in range(k)])


@given(dims.flatmap(lambda d: centres(d)))
def test_centres_are_continuous_polynomial_trajectories(c):
    assert c.is_polynomial
    assert c.t0 == 0.0 and c.t1 == 4.0
    b = c.breaks
    for t in b[1:-1]:
        left = [a for a in c.arcs if a.t1 == t][0]
        right = [a for a in c.arcs if a.t0 == t][0]
        np.testing.assert_allclose(left.position(t), right.position(t), atol=1e-9)
        np.testing.assert_allclose(left.velocity(t), right.velocity(t), atol=1e-9)
