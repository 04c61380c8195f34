"""Exact continuous-time checks against two independent estimates: shapely and sampling."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from primitives.arcs import Coast, Cubic
from primitives.trajectory import Trajectory
from verification.exact import (
    CentreSegment,
    closest_approach,
    g_and_rate,
    largest_g,
    min_distance,
    safety_margin,
    shapely_max_offset,
    shapely_min_distance,
)

finite = st.floats(-3, 3)


@st.composite
def motions(draw):
    """A cubic then a coast on [0, 2], random state and control."""
    p = np.array([draw(finite), draw(finite)])
    v = np.array([draw(finite), draw(finite)])
    u = np.array([draw(finite), draw(finite)])
    j = np.array([draw(finite), draw(finite)])
    ta = draw(st.floats(0.2, 1.8))
    cub = Cubic(0.0, ta, p, v, u, j)
    return Trajectory([cub, Coast(ta, 2.0, cub.position(ta), cub.velocity(ta))])


def _dense(a, b, n=20001):
    ts = np.linspace(0.0, 2.0, n)
    d = np.linalg.norm(a.position(ts) - b.position(ts), axis=1)
    return d, ts


@settings(max_examples=30)
@given(motions(), motions())
def test_min_distance_is_below_every_sample_and_matches_shapely(a, b):
    exact = min_distance(a, b)
    d, ts = _dense(a, b)
    assert exact.value <= d.min() + 1e-12
    # the dense samples bracket the exact minimum up to the sampling step's chord error
    vel = np.max(np.linalg.norm(a.velocity(ts) - b.velocity(ts), axis=1))
    assert d.min() - exact.value <= vel * (ts[1] - ts[0]) + 1e-12
    assert abs(np.linalg.norm(a.position(exact.time) - b.position(exact.time))
               - exact.value) <= 1e-9
    shp = shapely_min_distance(a, b, samples=4000)
    assert shp.value <= shp.vertex_value + 1e-12
    assert exact.value <= shp.vertex_value + 1e-12
    assert exact.value - shp.chord_bound - 1e-9 <= shp.value <= shp.vertex_value + 1e-12


@settings(max_examples=30)
@given(motions(), motions(), st.floats(0.1, 3.0))
def test_largest_g_matches_shapely_disc(p, c, D):
    g = largest_g(p, [CentreSegment(0.0, 2.0, c)], D)
    shp = shapely_max_offset(p, c, samples=4000)
    exact_offset = np.sqrt(g.value + D * D)
    assert shp.value <= exact_offset + 1e-9
    assert exact_offset - shp.chord_bound - 1e-9 <= shp.value
    gt, _ = g_and_rate(p, c, D, g.time)
    assert abs(gt - g.value) <= 1e-9 * (1 + abs(g.value))
    import shapely

    # the buffered polygon is inscribed in the circle: widen it by its sagitta
    disc = shapely.Point(0.0, 0.0).buffer(exact_offset / np.cos(np.pi / 2048) + 1e-9,
                                          quad_segs=512)
    rel = p.position(np.linspace(0, 2, 801)) - c.position(np.linspace(0, 2, 801))
    assert disc.contains(shapely.LineString(rel))


def test_switched_centre_takes_each_segment():
    p = Trajectory([Coast(0.0, 2.0, np.zeros(2), np.zeros(2))])
    c1 = Trajectory([Coast(0.0, 1.0, np.array([1.0, 0.0]), np.zeros(2))])
    c2 = Trajectory([Coast(1.0, 2.0, np.array([3.0, 0.0]), np.zeros(2))])
    g = largest_g(p, [CentreSegment(0.0, 1.0, c1), CentreSegment(1.0, 2.0, c2)], 1.0)
    assert g.value == 8.0 and 1.0 <= g.time <= 2.0


def test_closest_approach_and_safety_margin():
    a = Trajectory([Coast(0.0, 2.0, np.array([-1.0, 0.0]), np.array([1.0, 0.0]))])
    b = Trajectory([Coast(0.0, 2.0, np.array([0.0, 0.5]), np.zeros(2))])
    c = Trajectory([Coast(0.0, 2.0, np.array([0.0, 2.0]), np.zeros(2))])
    best, who = closest_approach(a, [c, b])
    assert who == 1 and abs(best.value - 0.5) < 1e-12 and abs(best.time - 1.0) < 1e-9
    margin, t, j = safety_margin(a, [c, b], R=0.3)
    assert j == 1 and abs(margin - (0.25 - 0.36)) < 1e-12
    assert closest_approach(a, []) [1] == -1
