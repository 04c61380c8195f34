"""Control-saturated arcs: against numerical integration, exact energy, validation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import quad, solve_ivp

from primitives import Saturated
from tests.primitives.test_strategies import dims, reals, vectors


@st.composite
def saturated_arcs(draw):
    d = draw(dims)
    p0, v0 = draw(vectors(d)), draw(vectors(d, 2.0))
    a, b = draw(vectors(d, 2.0)), draw(vectors(d, 2.0))
    kind = draw(st.sampled_from(["general", "parallel", "constant"]))
    if kind == "parallel":
        b = draw(reals(-2.0, 2.0)) * a
    elif kind == "constant":
        a = np.zeros(d)
    if not np.any(b) and not np.any(a):
        b = np.ones(d)
    T = draw(reals(0.1, 3.0))
    return Saturated(0.5, 0.5 + T, p0, v0, a, b, draw(reals(0.1, 3.0)))


@given(saturated_arcs())
def test_matches_numerical_integration(arc):
    d = arc.dim

    def rhs(t, y):
        w = arc.b + arc.a * (t - arc.t0)
        w = w / max(float(np.max(np.abs(w))), 1e-300)  # direction only; avoid underflow
        n = np.linalg.norm(w)
        return np.concatenate([y[d:], arc.u_max * w / n if n > 0 else np.zeros(d)])

    sol = solve_ivp(rhs, (arc.t0, arc.t1), np.concatenate([arc.p0, arc.v0]), rtol=1e-11,
                    atol=1e-11, dense_output=True)
    t = np.linspace(arc.t0, arc.t1, 9)
    ref = sol.sol(t)
    scale = 1.0 + np.max(np.abs(ref))
    np.testing.assert_allclose(arc.position(t), ref[:d].T, atol=1e-6 * scale)
    np.testing.assert_allclose(arc.velocity(t), ref[d:].T, atol=1e-6 * scale)
    np.testing.assert_allclose(np.linalg.norm(arc.control(t), axis=1), arc.u_max, rtol=1e-12)
    np.testing.assert_allclose(arc.position(arc.t0), arc.p0, atol=1e-12)
    np.testing.assert_allclose(arc.velocity(arc.t0), arc.v0, atol=1e-12)


@given(saturated_arcs())
def test_energy_and_restrict(arc):
    e = quad(lambda t: 0.5 * float(np.sum(arc.control(t) ** 2)), arc.t0, arc.t1)[0]
    assert arc.energy() == pytest.approx(e, rel=1e-9)
    mid = 0.5 * (arc.t0 + arc.t1)
    r = arc.restrict(mid, arc.t1)
    t = np.linspace(mid, arc.t1, 5)
    np.testing.assert_allclose(r.position(t), arc.position(t), atol=1e-9)
    np.testing.assert_allclose(r.control(t), arc.control(t), atol=1e-9)


def test_derivative_consistency():
    arc = Saturated(0.0, 2.0, [0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [-1.0, 0.5], 1.5)
    t, eps = np.linspace(0.1, 1.9, 7), 1e-6
    dv = (arc.velocity(t + eps) - arc.velocity(t - eps)) / (2 * eps)
    dp = (arc.position(t + eps) - arc.position(t - eps)) / (2 * eps)
    np.testing.assert_allclose(dv, arc.control(t), atol=1e-7)
    np.testing.assert_allclose(dp, arc.velocity(t), atol=1e-7)


@pytest.mark.parametrize(("kwargs", "name", "exc"), [
    ({"u_max": 0.0}, "u_max", ValueError), ({"u_max": -1.0}, "u_max", ValueError),
    ({"t1": -1.0}, "t1", ValueError), ({"a": [np.inf, 0.0]}, "a", ValueError),
    ({"b": [1.0]}, "b", ValueError), ({"p0": [[0.0, 0.0]]}, "p0", ValueError),
    ({"a": [0.0, 0.0], "b": [0.0, 0.0]}, "a and b", ValueError),
    ({"v0": None}, "v0", ValueError),
])
def test_bad_input_names_the_argument(kwargs, name, exc):
    args = {"t0": 0.0, "t1": 1.0, "p0": [0.0, 0.0], "v0": [0.0, 0.0], "a": [1.0, 0.0],
            "b": [0.0, 1.0], "u_max": 1.0}
    args.update(kwargs)
    with pytest.raises(exc, match=name):
        Saturated(**args)


@given(reals(-4.0, 4.0), reals(0.0, 3.0), st.sampled_from([0.0, 1e-3, 0.3, 2.0]))
def test_stable_velocity_difference_equals_generated_kernel(x0, tau, h):
    dVa, dVc = Saturated._velocity_difference(tau, x0, h)
    if h == 0.0:
        assert float(dVa) == pytest.approx(abs(x0 + tau) - abs(x0), abs=1e-12)
        return
    Va, Vc, _, _ = Saturated._integrals(np.asarray(x0 + tau), h)
    Va0, Vc0, _, _ = Saturated._integrals(np.asarray(x0), h)
    assert float(dVa) == pytest.approx(float(Va - Va0), abs=1e-11)
    assert float(dVc) == pytest.approx(float(Vc - Vc0), abs=1e-11)
