"""Cubic, Coast, PolynomialArc, Trajectory and the batch BVP: boundary conditions, energy,
batch vs per-boid, validation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import quad

from primitives import Coast, Cubic, PolynomialArc, Trajectory, cubic_coefficients, kernels
from tests.primitives.test_strategies import dims, plans, reals, vectors


@given(dims.flatmap(lambda d: st.tuples(*[vectors(d)] * 4)), reals(-2, 2), reals(0.05, 5.0))
def test_cubic_between_meets_its_boundary_conditions(states, t0, T):
    p0, v0, p1, v1 = states
    c = Cubic.between(t0, p0, v0, t0 + T, p1, v1)
    scale = 1 + max(np.max(np.abs(x)) for x in states) / min(T, 1.0) ** 3
    np.testing.assert_allclose(c.position(t0), p0, atol=1e-12 * scale)
    np.testing.assert_allclose(c.velocity(t0), v0, atol=1e-12 * scale)
    np.testing.assert_allclose(c.position(t0 + T), p1, atol=1e-9 * scale)
    np.testing.assert_allclose(c.velocity(t0 + T), v1, atol=1e-9 * scale)
    e = quad(lambda t: 0.5 * float(np.sum(c.control(t) ** 2)), t0, t0 + T, epsrel=1e-12)[0]
    assert c.energy() == pytest.approx(e, rel=1e-9, abs=1e-12)
    assert c.energy() == pytest.approx(PolynomialArc.energy(c), rel=1e-9, abs=1e-12)


@given(st.integers(1, 40), dims, st.randoms(use_true_random=False))
def test_batch_equals_per_boid(n, d, rnd):
    rng = np.random.default_rng(rnd.randint(0, 2**31))
    T = rng.uniform(0.1, 4.0, n)
    p0, v0, p1, v1 = (rng.normal(size=(n, d)) for _ in range(4))
    u0, jerk, energy = cubic_coefficients(T, p0, v0, p1, v1)
    assert u0.shape == (n, d) and jerk.shape == (n, d) and energy.shape == (n,)
    for i in range(n):
        c = Cubic.between(0.0, p0[i], v0[i], T[i], p1[i], v1[i])
        np.testing.assert_allclose(u0[i], c.u0, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(jerk[i], c.jerk, rtol=1e-12, atol=1e-12)
        assert energy[i] == pytest.approx(c.energy(), rel=1e-12)
    u0s, jerks, _ = cubic_coefficients(T, p0, v0, p1, v1, validate=False)
    np.testing.assert_array_equal(u0s, u0)
    np.testing.assert_array_equal(jerks, jerk)


def test_scalar_kernel_equals_batch():
    f = kernels.cubic_bvp_scalar()
    a, b = f(2.0, 1.5, -0.5)
    u0, jerk, _ = cubic_coefficients(2.0, [0.0], [0.0], [1.5], [-0.5])
    assert b == pytest.approx(u0[0]) and a == pytest.approx(jerk[0])


@given(dims.flatmap(plans))
def test_trajectory_energy_and_continuity(x):
    pts = list(x.junctions)
    e = quad(lambda t: 0.5 * float(np.sum(x.control(t) ** 2)), x.t0, x.t1,
             points=pts or None, limit=200, epsrel=1e-12)[0]
    assert x.energy() == pytest.approx(e, rel=1e-8, abs=1e-12)
    for t in x.junctions:
        np.testing.assert_allclose(x.position(t - 1e-9), x.position(t + 1e-9), atol=1e-7)
    r = x.restrict(1.0, 3.0)
    np.testing.assert_allclose(r.position(2.0), x.position(2.0), atol=1e-12)


def test_coast_and_polynomial_arc():
    c = Coast(0.0, 2.0, [1.0, 2.0], [0.5, 0.0])
    np.testing.assert_allclose(c.position(2.0), [2.0, 2.0])
    assert c.energy() == 0.0 and c.kind == "coast"
    np.testing.assert_allclose(c.position(np.array([0.0, 1.0])), [[1.0, 2.0], [1.5, 2.0]])
    with pytest.raises(ValueError):
        c.coeffs[0, 0] = 3.0


@pytest.mark.parametrize(("call", "name", "exc"), [
    (lambda: Cubic.between(0.0, [0.0], [0.0], 0.0, [1.0], [0.0]), "t1", ValueError),
    (lambda: Cubic.between(0.0, [np.nan], [0.0], 1.0, [1.0], [0.0]), "p0", ValueError),
    (lambda: Cubic.between(0.0, [0.0], [0.0, 1.0], 1.0, [1.0], [0.0]), "v0", ValueError),
    (lambda: Coast(0.0, 1.0, [0.0, 0.0], [np.inf, 0.0]), "v0", ValueError),
    (lambda: Cubic(0.0, 1.0, [0.0], [0.0], [0.0], ["a"]), "jerk", TypeError),
    (lambda: cubic_coefficients(-1.0, [0.0], [0.0], [1.0], [0.0]), "T", ValueError),
    (lambda: cubic_coefficients(1.0, [0.0], [0.0], [1.0, 2.0], [0.0]), "p1", ValueError),
    (lambda: cubic_coefficients(1.0, 0.0, [0.0], [1.0], [0.0]), "p0", ValueError),
    (lambda: cubic_coefficients(np.nan, [0.0], [0.0], [1.0], [0.0]), "T", ValueError),
    (lambda: Trajectory([]), "arcs", ValueError),
    (lambda: Trajectory([3]), "arcs", TypeError),
    (lambda: Coast(0.0, 1.0, [0.0], [0.0]).position(2.0), "t", ValueError),
])
def test_bad_input_names_the_argument(call, name, exc):
    with pytest.raises(exc, match=name):
        call()


def test_batch_blocks_equal_one_pass():
    """Above the block size the batch path works in blocks; results are unchanged."""
    from primitives import batch

    rng = np.random.default_rng(5)
    n = 3 * batch._CHUNK + 17
    T = rng.uniform(0.1, 4.0, n)
    states = [rng.normal(size=(n, 3)) for _ in range(4)]
    got = cubic_coefficients(T, *states)
    want = batch._solve(T[:, None], *states)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_array_equal(g, w)
    # broadcasting a scalar T and a leading batch shape
    got2 = cubic_coefficients(2.0, *(s.reshape(n, 1, 3) for s in states))
    assert got2[0].shape == (n, 1, 3) and got2[2].shape == (n, 1)
