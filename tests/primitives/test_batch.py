"""The whole-flock BVP: the generated weight kernel against SymPy, and ``cubic_coefficients``
against the boundary conditions, the one-pass generated kernel, and its input contract."""

from __future__ import annotations

import threading
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from primitives import batch, cubic_coefficients, kernels, symbolic
from tests.primitives.test_strategies import dims, reals

WEIGHTS = ("a_dp", "a_dv", "b_dp", "b_dv", "energy_dp_dp", "energy_dp_dv", "energy_dv_dv")


def _flock(rng, n, d, lead=None):
    lead = (n,) if lead is None else lead
    T = rng.uniform(0.1, 4.0, lead)
    return (T, *(rng.normal(size=lead + (d,)) for _ in range(4)))


def test_weights_derivation_reproduces_the_bvp():
    w = symbolic.cubic_bvp_weights()
    assert tuple(w.result) == WEIGHTS
    for k in ("a_residual", "b_residual", "energy_residual"):
        assert w.steps[k] == 0
    T = w.symbols["T"]
    assert all(expr.free_symbols == {T} for expr in w.result.values())


@given(reals(0.05, 4.0))
def test_weight_kernel_matches_sympy(T):
    w = symbolic.cubic_bvp_weights()
    got = kernels.cubic_bvp_weights()(np.array([T, 2.0 * T]))
    for name, g in zip(WEIGHTS, got, strict=True):
        for t, value in zip((T, 2.0 * T), g, strict=True):
            want = float(w[name].subs(w.symbols["T"], t).evalf(30))
            assert value == pytest.approx(want, rel=1e-13)


@given(st.integers(1, 30), dims, st.randoms(use_true_random=False))
def test_boundary_conditions_hold(n, d, rnd):
    rng = np.random.default_rng(rnd.randint(0, 2**31))
    T, p0, v0, p1, v1 = _flock(rng, n, d)
    u0, jerk, energy = cubic_coefficients(T, p0, v0, p1, v1)
    Tb = T[:, None]
    # u = u0 + jerk t: v(T) = v0 + u0 T + jerk T^2/2, p(T) = p0 + v0 T + u0 T^2/2 + jerk T^3/6
    scale = 1.0 + np.abs(p1) + np.abs(v1)
    np.testing.assert_allclose((v0 + u0 * Tb + jerk * Tb**2 / 2 - v1) / scale, 0, atol=1e-12)
    np.testing.assert_allclose((p0 + v0 * Tb + u0 * Tb**2 / 2 + jerk * Tb**3 / 6 - p1) / scale,
                               0, atol=1e-12)
    want = 0.5 * np.sum(u0**2 * Tb + u0 * jerk * Tb**2 + jerk**2 * Tb**3 / 3, axis=-1)
    np.testing.assert_allclose(energy, want, rtol=1e-11)


@pytest.mark.parametrize("n", [1, 7, 1000, 3 * batch._CHUNK + 5])
@pytest.mark.parametrize("d", [1, 2, 3])
def test_equals_the_one_pass_generated_kernel(n, d):
    """The weight form agrees with ``kernels.cubic_bvp_with_energy`` (per-axis closed form)."""
    rng = np.random.default_rng(n * 10 + d)
    T, p0, v0, p1, v1 = _flock(rng, n, d)
    a, b, e = kernels.cubic_bvp_with_energy()(T[:, None], p1 - p0 - v0 * T[:, None], v1 - v0)
    for validate in (True, False):
        u0, jerk, energy = cubic_coefficients(T, p0, v0, p1, v1, validate=validate)
        np.testing.assert_allclose(u0, b, rtol=1e-12, atol=1e-12 * np.max(np.abs(b)))
        np.testing.assert_allclose(jerk, a, rtol=1e-12, atol=1e-12 * np.max(np.abs(a)))
        np.testing.assert_allclose(energy, e.sum(axis=-1), rtol=1e-12)


def test_broadcasting_and_shapes():
    rng = np.random.default_rng(3)
    T, p0, v0, p1, v1 = _flock(rng, 0, 3, lead=(4, 5))
    u0, jerk, energy = cubic_coefficients(T, p0, v0, p1, v1)
    assert u0.shape == jerk.shape == (4, 5, 3) and energy.shape == (4, 5)
    for i, j in [(0, 0), (3, 4), (2, 1)]:
        one = cubic_coefficients(T[i, j], p0[i, j], v0[i, j], p1[i, j], v1[i, j])
        np.testing.assert_array_equal(one[0], u0[i, j])
        np.testing.assert_array_equal(one[1], jerk[i, j])
        assert one[2] == energy[i, j] and np.ndim(one[2]) == 0
    # a scalar T and a shared start state broadcast against the leading axes
    got = cubic_coefficients(2.0, p0[0, 0], v0[0, 0], p1, v1)
    want = cubic_coefficients(np.full((4, 5), 2.0), np.broadcast_to(p0[0, 0], p1.shape),
                              np.broadcast_to(v0[0, 0], p1.shape), p1, v1)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_array_equal(g, w)
    # T per row of a (n, 1, d) stack; empty flocks and zero-dimensional space
    got = cubic_coefficients(T[:, :1], p0, v0, p1, v1)
    assert got[2].shape == (4, 5)
    e = cubic_coefficients(np.ones(0), *(np.zeros((0, 2)),) * 4)
    assert e[0].shape == (0, 2) and e[2].shape == (0,)
    e = cubic_coefficients(np.ones(3), *(np.zeros((3, 0)),) * 4)
    assert e[0].shape == (3, 0) and np.all(e[2] == 0.0)


NAMES = ("T", "p0", "v0", "p1", "v1")


@given(st.sampled_from(NAMES), st.sampled_from([np.nan, np.inf, -np.inf]),
       st.integers(0, 10**6), st.integers(1, 3))
def test_non_finite_input_is_named(name, bad, where, d):
    rng = np.random.default_rng(where)
    n = 1 + where % 50
    args = dict(zip(NAMES, _flock(rng, n, d), strict=True))
    flat = args[name].reshape(-1)
    flat[where % flat.size] = bad
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no floating-point warnings on the way to the error
        with pytest.raises(ValueError, match=f"^{name} must be finite"):
            cubic_coefficients(**args)


@pytest.mark.parametrize(("args", "message"), [
    ((0.0, [0.0], [0.0], [1.0], [0.0]), "T must be > 0, got min"),
    ((np.array([1.0, -2.0]), np.zeros((2, 2)), np.zeros((2, 2)), np.ones((2, 2)),
      np.zeros((2, 2))), r"T must be > 0, got min\(T\) = -2.0"),
    ((1.0, [0.0, 0.0], [0.0], [1.0, 0.0], [0.0, 0.0]), "v0 must have last axis 2"),
    ((1.0, 0.0, 0.0, 1.0, 0.0), "p0 must have a last"),
    # the first bad argument in the order p0, v0, p1, v1, T is named
    ((-1.0, [np.nan], [0.0], [1.0], [0.0]), "p0 must be finite"),
    ((np.inf, [0.0], [0.0], [1.0], [np.inf]), "v1 must be finite"),
    ((np.inf, *(np.zeros((3, 0)),) * 4), "T must be finite"),
])
def test_invalid_inputs(args, message):
    with pytest.raises(ValueError, match=message):
        cubic_coefficients(*args)


def test_type_error_names_the_argument():
    with pytest.raises(TypeError, match="v1 must be a real array"):
        cubic_coefficients(1.0, [0.0], [0.0], [1.0], ["x"])


def test_overflowing_results_of_valid_inputs_are_returned():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        u0, jerk, energy = cubic_coefficients(1e-120, [0.0], [1.0], [1.0], [0.0])
    assert np.isinf(energy) and caught  # the usual RuntimeWarning, and no ValueError


def test_blocks_in_threads():
    """Per-thread scratch: concurrent calls on different flocks do not interfere."""
    rng = np.random.default_rng(11)
    flocks = [_flock(rng, 2 * batch._CHUNK + 3 * k, 2) for k in range(4)]
    want = [cubic_coefficients(*f) for f in flocks]
    got = [None] * len(flocks)

    def run(k):
        for _ in range(5):
            got[k] = cubic_coefficients(*flocks[k])

    threads = [threading.Thread(target=run, args=(k,)) for k in range(len(flocks))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for g, w in zip(got, want, strict=True):
        for x, y in zip(g, w, strict=True):
            np.testing.assert_array_equal(x, y)

