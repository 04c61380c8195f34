"""Tests for planner.metrics: closed forms, exact contacts, invariants."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from planner import metrics as M
from planner.neighbourhoods import knn
from primitives import pieces as pc


def line(p0, v0, t0=0.0, t1=10.0, cuts=()):
    """A straight line p0 + v0 (t - t0) as polynomial pieces (optionally cut into pieces)."""
    p0, v0 = np.asarray(p0, float), np.asarray(v0, float)
    breaks = np.array([t0, *cuts, t1], dtype=float)
    coeffs = np.zeros((len(breaks) - 1, 4, p0.shape[0]))
    for q, b in enumerate(breaks[:-1]):
        coeffs[q, 0] = p0 + v0 * (b - t0)
        coeffs[q, 1] = v0
    return breaks, coeffs


def cubic(p0, v0, a0, j0, t0=0.0, t1=4.0):
    """p0 + v0 tau + a0 tau^2 / 2 + j0 tau^3 / 6 as one piece."""
    c = np.array([p0, v0, np.asarray(a0) / 2, np.asarray(j0) / 6], dtype=float)
    return np.array([t0, t1]), c[None]


def rot(theta):
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


def test_all_is_exported():
    for name in M.__all__:
        assert hasattr(M, name)


# -- alignment ----------------------------------------------------------------------------
def test_aligned_flock():
    v = np.tile([3.0, 4.0], (7, 1)) * np.arange(1, 8)[:, None]
    assert M.polarization(v) == pytest.approx(1.0)
    assert M.velocity_correlation(v) == pytest.approx(1.0)
    assert M.speed_spread(v) == pytest.approx(6 * 5.0)
    assert M.velocity_dispersion(np.tile([3.0, 4.0], (7, 1))) == pytest.approx(0.0)


def test_opposed_pair_and_square():
    v = np.array([[1.0, 0.0], [-1.0, 0.0]])
    assert M.polarization(v) == pytest.approx(0.0)
    assert M.velocity_correlation(v) == pytest.approx(-1.0)
    assert M.velocity_dispersion(v) == pytest.approx(1.0)
    sq = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    # pairs: 4 orthogonal (0), 2 opposite (-1) per ordered count -> (2 * -2) / 12
    assert M.velocity_correlation(sq) == pytest.approx(-1.0 / 3.0)
    assert M.polarization(np.zeros((3, 2))) == 0.0


def test_connected_correlation_removes_common_motion():
    rng = np.random.default_rng(1)
    v = rng.normal(size=(9, 2))
    a = M.velocity_correlation(v, connected=True)
    b = M.velocity_correlation(v + [50.0, -20.0], connected=True)
    assert a == pytest.approx(b)
    # brute force over pairs
    dev = v - v.mean(axis=0)
    e = dev / np.linalg.norm(dev, axis=1, keepdims=True)
    brute = np.mean([e[i] @ e[j] for i in range(9) for j in range(9) if i != j])
    assert a == pytest.approx(brute)


def test_time_series_shapes():
    v = np.random.default_rng(0).normal(size=(5, 6, 2))
    for f in (M.polarization, M.velocity_correlation, M.velocity_dispersion, M.speed_spread,
              M.nearest_distance, M.flock_radius):
        assert f(v).shape == (5,)


# -- exact distances ----------------------------------------------------------------------
def test_two_lines_closed_form():
    # A moves right along y=0, B moves left along y=1: closest at t=5 with distance 1.
    a = line([-5.0, 0.0], [1.0, 0.0])
    b = line([5.0, 1.0], [-1.0, 0.0])
    rep = M.exact_contacts([a, b], R=0.25, windows=7)
    assert rep.min_distance == pytest.approx(1.0, abs=1e-12)
    assert rep.time == pytest.approx(5.0, abs=1e-9)
    assert rep.pair == (0, 1)
    assert rep.n_collisions == 0


def test_contact_between_samples_is_caught():
    # With R = 1 the pair is closer than 2R = 2 while |10 - 2t| < sqrt(3).
    a = line([-5.0, 0.0], [1.0, 0.0], cuts=(2.5, 7.0))
    b = line([5.0, 1.0], [-1.0, 0.0], cuts=(4.0,))
    samples = np.array([0.0, 10.0])  # both samples 10 m apart
    at_samples = [pc.values(pc.Pieces(*m), samples) for m in (a, b)]
    assert M.nearest_distance(np.stack(at_samples, 1)).min() > 9
    rep = M.exact_contacts([a, b], R=1.0, windows=samples)
    assert rep.n_collisions == 1 and rep.n_colliding_pairs == 1
    c = rep.contacts[0]
    half = np.sqrt((2.0 - M.CONTACT_ATOL) ** 2 - 1.0) / 2.0  # |10 - 2t| < sqrt((2R - atol)^2 - 1)
    assert (c.i, c.j) == (0, 1)
    assert c.start == pytest.approx(5.0 - half, abs=1e-9)
    assert c.end == pytest.approx(5.0 + half, abs=1e-9)
    assert c.depth == pytest.approx(1.0) and c.time == pytest.approx(5.0)
    # one interval although it spans a piece boundary of boid a (t = 2.5 is outside, 4 too)
    rep2 = M.exact_contacts([line([-5.0, 0.0], [1.0, 0.0], cuts=(5.0,)), b], R=1.0,
                            windows=np.array([0.0, 4.9, 10.0]))
    assert rep2.n_collisions == 1
    assert rep2.contacts[0].end - rep2.contacts[0].start == pytest.approx(2 * half)


def test_touching_safety_circle_is_not_a_collision():
    a = line([0.0, 0.0], [1.0, 0.0])
    b = line([2.0, 0.0], [1.0, 0.0])  # |p_b - p_a| = 2R exactly, held
    rep = M.exact_contacts([a, b], R=1.0)
    assert rep.min_distance == pytest.approx(2.0)
    assert rep.n_collisions == 0


def test_cubic_closest_approach_matches_dense_sampling():
    rng = np.random.default_rng(7)
    mots = [cubic(rng.normal(size=2) * 3, rng.normal(size=2), rng.normal(size=2),
                  rng.normal(size=2)) for _ in range(6)]
    rep = M.exact_contacts(mots, R=0.1, windows=5)
    tt = np.linspace(0.0, 4.0, 40001)
    P = np.stack([pc.values(pc.Pieces(*m), tt) for m in mots], axis=1)
    dense = min(np.linalg.norm(P[:, i] - P[:, j], axis=1).min()
                for i in range(6) for j in range(i + 1, 6))
    assert rep.min_distance <= dense + 1e-12
    assert rep.min_distance == pytest.approx(dense, abs=1e-5)
    i, j = rep.pair
    at = np.linalg.norm(pc.values(pc.Pieces(*mots[i]), np.array([rep.time]))
                        - pc.values(pc.Pieces(*mots[j]), np.array([rep.time])))
    assert at == pytest.approx(rep.min_distance, abs=1e-12)


def test_exact_contacts_prunes_far_pairs():
    # 100 boids on a coarse lattice moving in parallel: only a few pairs per window checked.
    g = np.stack(np.meshgrid(np.arange(10.0), np.arange(10.0)), -1).reshape(-1, 2) * 5.0
    g[0] += [0.1, 0.0]
    mots = [line(p, [1.0, 0.5]) for p in g]
    rep = M.exact_contacts(mots, R=0.5, windows=20)
    assert rep.checked_pairs == 20  # only the one close pair, once per window
    assert rep.min_distance == pytest.approx(4.9)
    np.testing.assert_allclose(rep.window_min, 4.9)


def test_exact_contacts_rejects_bad_input():
    a = line([0.0, 0.0], [1.0, 0.0])
    with pytest.raises(ValueError, match="at least 2"):
        M.exact_contacts([a], R=1.0)
    with pytest.raises(ValueError, match="R must be"):
        M.exact_contacts([a, a], R=-1.0)
    with pytest.raises(ValueError, match="motions\\[1\\]"):
        M.exact_contacts([a, (np.array([0.0, 1.0, 0.5]), np.zeros((2, 2, 2)))], R=1.0)
    with pytest.raises(TypeError, match="motions"):
        M.exact_contacts(np.zeros((2, 2)), R=1.0)
    with pytest.raises(ValueError, match="share no time"):
        M.exact_contacts([a, line([0.0, 3.0], [0.0, 0.0], t0=20.0, t1=30.0)], R=1.0)


@given(st.integers(0, 2**31), st.floats(0, 2 * np.pi), st.floats(-50, 50), st.floats(-50, 50),
       st.randoms(use_true_random=False))
def test_exact_contacts_invariant(seed, theta, sx, sy, rnd):
    rng = np.random.default_rng(seed)
    n = 5
    base = [cubic(rng.normal(size=2) * 2, rng.normal(size=2), rng.normal(size=2),
                  rng.normal(size=2), t1=2.0) for _ in range(n)]
    rep = M.exact_contacts(base, R=0.3, windows=4)
    Q, s = rot(theta), np.array([sx, sy])
    moved = []
    for b, c in base:
        c2 = c @ Q.T
        c2[:, 0] += s
        moved.append((b, c2))
    perm = rnd.sample(range(n), n)
    rep2 = M.exact_contacts([moved[q] for q in perm], R=0.3, windows=4)
    assert rep2.min_distance == pytest.approx(rep.min_distance, abs=1e-7)
    assert rep2.n_collisions == rep.n_collisions
    assert {tuple(sorted((perm[c.i], perm[c.j]))) for c in rep2.contacts} == {
        (c.i, c.j) for c in rep.contacts}


# -- task constraint, connectivity, energy, radius ----------------------------------------
def test_task_constraint_closed_form():
    p = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]])
    nb = np.array([[1, 2], [0, 2], [0, 1]])
    g = M.task_constraint(p, nb, D=1.0)
    np.testing.assert_allclose(g, [2 - 1, 4 + 1 - 1, 1 + 4 - 1])
    largest, frac = M.task_violation(np.array([[-1.0, 0.5], [-2.0, -1.0]]))
    np.testing.assert_allclose(largest, [0.5, -1.0])
    assert frac == pytest.approx(0.25)


def test_energy_exact():
    # u = b + a tau on [0, T]: 1/2 (|b|^2 T + a.b T^2 + |a|^2 T^3 / 3)
    b_, a_ = np.array([1.0, -2.0]), np.array([0.5, 3.0])
    T = 1.7
    mot = cubic([0.0, 0.0], [0.0, 0.0], b_, a_, t1=T)
    expect = 0.5 * (b_ @ b_ * T + a_ @ b_ * T**2 + a_ @ a_ * T**3 / 3)
    coast = line([5.0, 5.0], [1.0, 0.0], t1=T)
    e = M.energy_per_boid([mot, coast])
    np.testing.assert_allclose(e, [expect, 0.0])
    cum = M.cumulative_energy([mot, coast], np.array([0.0, T / 2, T]))
    np.testing.assert_allclose(cum[[0, 2], 0], [0.0, expect])
    half = 0.5 * (b_ @ b_ * T / 2 + a_ @ b_ * (T / 2) ** 2 + a_ @ a_ * (T / 2) ** 3 / 3)
    assert cum[1, 0] == pytest.approx(half)


def test_flock_radius_hand_case():
    # Equilateral triangle of side s: circumradius s / sqrt(3); a point inside changes nothing.
    s = 2.0
    tri = np.array([[0.0, 0.0], [s, 0.0], [s / 2, s * np.sqrt(3) / 2], [s / 2, 0.5]])
    assert M.flock_radius(tri) == pytest.approx(s / np.sqrt(3), rel=1e-9)
    # Two points: half their distance.
    assert M.flock_radius(np.array([[0.0, 0.0], [3.0, 4.0]])) == pytest.approx(2.5)
    with pytest.raises(ValueError, match="planar"):
        M.flock_radius(np.zeros((3, 3)))


def test_connectivity():
    tri = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    p = np.vstack([tri, tri + 100.0])
    nb = np.stack([knn(p, 2), knn(p, 3)[:, :2]])
    np.testing.assert_array_equal(M.connectivity(nb), [3, 3])


# -- invariants on random flocks ----------------------------------------------------------
flock = st.integers(2, 12).flatmap(
    lambda n: st.tuples(
        arrays(np.float64, (n, 2), elements=st.floats(-20, 20, allow_nan=False)),
        arrays(np.float64, (n, 2), elements=st.floats(-5, 5, allow_nan=False)),
    )
)


@given(flock, st.floats(0, 2 * np.pi), st.floats(-100, 100), st.floats(-100, 100))
def test_sampled_metrics_rigid_motion_invariant(pv, theta, sx, sy):
    p, v = pv
    Q = rot(theta)
    p2, v2 = p @ Q.T + [sx, sy], v @ Q.T
    for f, x, x2 in ((M.polarization, v, v2), (M.velocity_correlation, v, v2),
                     (M.velocity_dispersion, v, v2), (M.speed_spread, v, v2),
                     (M.nearest_distance, p, p2), (M.flock_radius, p, p2)):
        assert f(x2) == pytest.approx(f(x), abs=1e-6 * (1 + abs(f(x)))), f.__name__


@given(flock, st.randoms(use_true_random=False))
def test_sampled_metrics_permutation_invariant(pv, rnd):
    p, v = pv
    n = p.shape[0]
    perm = rnd.sample(range(n), n)
    for f, x in ((M.polarization, v), (M.velocity_correlation, v),
                 (M.velocity_dispersion, v), (M.speed_spread, v),
                 (M.nearest_distance, p), (M.flock_radius, p)):
        assert f(x[perm]) == pytest.approx(f(x), abs=1e-9 * (1 + abs(f(x)))), f.__name__


@given(flock)
def test_metric_ranges(pv):
    p, v = pv
    n = p.shape[0]
    assert 0.0 <= M.polarization(v) <= 1.0 + 1e-12
    assert -1.0 / (n - 1) - 1e-12 <= M.velocity_correlation(v) <= 1.0 + 1e-12
    assert M.velocity_dispersion(v) >= 0.0
    # the minimum bounding circle holds every point
    r = M.flock_radius(p)
    assert r <= np.max(np.linalg.norm(p - p.mean(0), axis=1)) + 1e-9


# -- assembly -----------------------------------------------------------------------------
def test_compute_metrics_is_json_serialisable():
    rng = np.random.default_rng(2)
    n, T = 6, 11
    p0 = np.stack(np.meshgrid(np.arange(3.0), np.arange(2.0)), -1).reshape(-1, 2) * 3
    v0 = np.tile([1.0, 0.0], (n, 1)) + rng.normal(scale=0.1, size=(n, 2))
    mots = [line(p0[i], v0[i], t1=2.0) for i in range(n)]
    t = np.linspace(0, 2, T)
    P = np.stack([pc.values(pc.Pieces(*m), t) for m in mots], 1)
    V = np.broadcast_to(v0, (T, n, 2))
    nb = np.stack([knn(P[s], 2) for s in range(T)])
    out = M.compute_metrics(t, P, V, nb, R=0.5, D=2.0, motions=mots, slack_cost=[0.0, 1.5])
    text = json.dumps(out)
    back = json.loads(text)
    assert back["min_distance_exact"] is True
    assert back["energy_total"] == pytest.approx(0.0)
    assert back["slack_cost"] == pytest.approx(1.5)
    assert len(back["polarization"]) == T
    assert back["min_distance"] <= min(back["nearest_distance"]) + 1e-12
    sampled = M.compute_metrics(t, P, V, nb, R=0.5, D=2.0, energy=np.ones(n))
    json.dumps(sampled)
    assert sampled["min_distance_exact"] is False
    assert sampled["energy_total"] == pytest.approx(n)
    with pytest.raises(ValueError, match="neighbours"):
        M.compute_metrics(t, P, V, nb[:, :, :1][:3], R=0.5, D=2.0)
