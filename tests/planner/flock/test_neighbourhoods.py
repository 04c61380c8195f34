"""Tests for planner.neighbourhoods: k-NN, switches, colouring, components."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from planner import neighbourhoods as nbh
from planner.neighbourhoods import (
    colour_classes,
    greedy_colouring,
    knn,
    knn_graph,
    largest_component_size,
    neighbourhood_centres,
    neighbourhood_switches,
)


def brute_knn(pts: np.ndarray, k: int) -> np.ndarray:
    n = pts.shape[0]
    out = np.empty((n, k), dtype=int)
    for i in range(n):
        others = np.array([j for j in range(n) if j != i])
        d2 = np.sum((pts[others] - pts[i]) ** 2, axis=1)
        out[i] = others[np.lexsort((others, d2))][:k]
    return out


@st.composite
def flocks(draw, integer: bool = False, max_n: int = 25):
    n = draw(st.integers(2, max_n))
    d = draw(st.sampled_from([2, 2, 3]))
    if integer:
        # Small integer grid: many exactly tied distances and coincident boids.
        elements = st.integers(-3, 3).map(float)
    else:
        elements = st.floats(-10, 10, allow_nan=False, allow_infinity=False, width=64)
    pts = draw(arrays(np.float64, (n, d), elements=elements))
    k = draw(st.integers(1, n - 1))
    return pts, k


def test_all_is_exported():
    for name in nbh.__all__:
        assert hasattr(nbh, name)
    assert set(nbh.__all__) >= {"knn", "greedy_colouring", "largest_component_size"}


def test_knn_line_closed_form():
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [6.0, 0.0]])
    np.testing.assert_array_equal(knn(pts, 1), [[1], [0], [1], [2]])
    np.testing.assert_array_equal(knn(pts, 2), [[1, 2], [0, 2], [1, 0], [2, 1]])


def test_knn_ties_broken_by_index():
    # Boid 0 at the centre of a square: all four others at the same distance.
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    np.testing.assert_array_equal(knn(pts, 2)[0], [1, 2])
    # Reversed labels: the result follows the labels, not the insertion order of the tree.
    rev = pts[::-1]
    np.testing.assert_array_equal(knn(rev, 2)[4], [0, 1])


def test_knn_coincident_boids_exclude_self():
    pts = np.zeros((5, 2))
    out = knn(pts, 3)
    for i in range(5):
        assert i not in out[i]
        np.testing.assert_array_equal(out[i], [j for j in range(5) if j != i][:3])


@given(flocks())
def test_knn_matches_brute_force(case):
    pts, k = case
    np.testing.assert_array_equal(knn(pts, k), brute_knn(pts, k))


@given(flocks(integer=True))
@example((np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]]), 1))
def test_knn_matches_brute_force_with_ties(case):
    pts, k = case
    np.testing.assert_array_equal(knn(pts, k), brute_knn(pts, k))


@given(flocks(), st.floats(0, 2 * np.pi), st.floats(-100, 100))
def test_knn_invariant_under_rigid_motion(case, angle, shift):
    pts, k = case
    if pts.shape[1] != 2:
        return
    rot = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    moved = pts @ rot.T + shift
    # Exact ties can be broken by rounding after a rotation: compare neighbour distances.
    a, b = knn(pts, k), knn(moved, k)
    da = np.sort(np.linalg.norm(pts[a] - pts[:, None], axis=2), axis=1)
    db = np.sort(np.linalg.norm(pts[b] - pts[:, None], axis=2), axis=1)
    np.testing.assert_allclose(da, db, atol=1e-9 * (1 + np.abs(pts).max() + abs(shift)))


@given(flocks(), st.randoms(use_true_random=False))
def test_knn_equivariant_under_permutation(case, rnd):
    pts, k = case
    n = pts.shape[0]
    perm = np.array(rnd.sample(range(n), n))
    inv = np.argsort(perm)
    a = knn(pts, k)
    b = knn(pts[perm], k)  # boid q of the new labelling is boid perm[q] of the old
    da = np.sum((pts[a] - pts[:, None]) ** 2, axis=2)
    db = np.sum((pts[perm][b] - pts[perm][:, None]) ** 2, axis=2)
    np.testing.assert_array_equal(np.sort(da, axis=1), np.sort(db, axis=1)[inv])


def test_knn_rejects_bad_input():
    pts = np.zeros((4, 2)) + np.arange(4)[:, None]
    with pytest.raises(ValueError, match="k must be"):
        knn(pts, 4)
    with pytest.raises(ValueError, match="k must be"):
        knn(pts, 0)
    with pytest.raises(TypeError, match="k must be an integer"):
        knn(pts, 1.5)
    with pytest.raises(ValueError, match="positions"):
        knn(np.zeros((1, 2)), 1)
    with pytest.raises(ValueError, match="positions"):
        knn(np.array([[0.0, np.nan], [1.0, 1.0]]), 1)
    with pytest.raises(ValueError, match="positions"):
        knn(np.zeros(4), 1)


def test_centres():
    pts = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]])
    nb = np.array([[1, 2], [0, 2], [0, 1]])
    np.testing.assert_allclose(neighbourhood_centres(pts, nb), [[1, 1], [0, 1], [1, 0]])
    stack = neighbourhood_centres(np.stack([pts, 2 * pts]), np.stack([nb, nb]))
    np.testing.assert_allclose(stack[1], 2 * neighbourhood_centres(pts, nb))
    with pytest.raises(ValueError, match="neighbours"):
        neighbourhood_centres(pts, nb + 5)


def test_switches():
    old = np.array([[1, 2], [0, 2], [0, 1], [2, 1]])
    new = np.array([[2, 1], [0, 3], [0, 1], [2, 0]])
    sw = neighbourhood_switches(old, new)
    np.testing.assert_array_equal(sw.boids, [1, 3])
    np.testing.assert_array_equal(sw.changed, [False, True, False, True])
    np.testing.assert_array_equal(sw.entering[0], [3])
    np.testing.assert_array_equal(sw.leaving[0], [2])
    np.testing.assert_array_equal(sw.entering[1], [0])
    np.testing.assert_array_equal(sw.leaving[1], [1])
    assert len(sw) == 2
    assert [b for b, _, _ in sw] == [1, 3]
    assert not sw.boids.flags.writeable
    assert len(neighbourhood_switches(old, old)) == 0
    with pytest.raises(ValueError, match="same shape"):
        neighbourhood_switches(old, new[:, :1])
    with pytest.raises(ValueError, match="own neighbour"):
        neighbourhood_switches(old, np.array([[0, 1], [0, 2], [0, 1], [2, 1]]))


def test_switch_changes_centre_by_entering_minus_leaving():
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(12, 2))
    old = knn(pts, 3)
    new = knn(pts + rng.normal(scale=0.5, size=pts.shape), 3)
    sw = neighbourhood_switches(old, new)
    c_old = neighbourhood_centres(pts, old)
    c_new = neighbourhood_centres(pts, new)
    for b, ent, lea in sw:
        expected = (pts[ent].sum(axis=0) - pts[lea].sum(axis=0)) / 3
        np.testing.assert_allclose(c_new[b] - c_old[b], expected, atol=1e-12)


@given(flocks(), st.randoms(use_true_random=False))
def test_colouring_is_proper_and_greedy(case, rnd):
    pts, k = case
    nb = knn(pts, k)
    n = pts.shape[0]
    order = np.array(rnd.sample(range(n), n))
    col = greedy_colouring(nb, order)
    graph = knn_graph(nb).tocoo()
    assert np.all(col[graph.row] != col[graph.col])
    assert col[order[0]] == 0
    degree = np.asarray(knn_graph(nb).sum(axis=1)).ravel()
    assert col.max() <= degree.max()
    # Greedy: every boid of colour c > 0 has a neighbour of each smaller colour.
    csr = knn_graph(nb)
    for i in range(n):
        adj = set(col[csr.indices[csr.indptr[i]:csr.indptr[i + 1]]].tolist())
        assert set(range(col[i])) <= adj
    classes = colour_classes(col)
    assert sorted(np.concatenate(classes).tolist()) == list(range(n))
    for c, members in enumerate(classes):
        assert np.all(col[members] == c)


def test_colouring_rejects_bad_order():
    nb = np.array([[1], [0], [1]])
    with pytest.raises(ValueError, match="order"):
        greedy_colouring(nb, [0, 0, 1])


def test_largest_component():
    # Two far-apart triangles with k = 2: two components of size 3.
    tri = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    pts = np.vstack([tri, tri + 100.0])
    nb = knn(pts, 2)
    assert largest_component_size(nb) == 3
    assert largest_component_size(knn(pts, 3)) == 6
    np.testing.assert_array_equal(largest_component_size(np.stack([nb, knn(pts, 3)[:, :2]])),
                                  [3, 3])


@given(flocks())
def test_largest_component_at_least_k_plus_one(case):
    pts, k = case
    assert k + 1 <= largest_component_size(knn(pts, k)) <= pts.shape[0]


def test_knn_large_flock_is_fast():
    import time

    pts = np.random.default_rng(0).uniform(size=(20000, 2))
    start = time.perf_counter()
    out = knn(pts, 7)
    assert time.perf_counter() - start < 2.0
    assert out.shape == (20000, 7)
