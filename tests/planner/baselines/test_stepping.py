"""Tests of planner.baselines.stepping and the limits: the norm clip, the exact zero-order-hold
step (energy, polynomial motion) against numerical integration."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.integrate import solve_ivp

from planner.baselines import applied_controls, clip_norm, zoh_coefficients, zoh_step
from tests.planner.baselines.test_controllers import FLOATS

vectors = arrays(float, st.tuples(st.integers(1, 6), st.integers(1, 3)),
                 elements=st.floats(-10, 10, **FLOATS))


@given(vectors, st.floats(0.1, 5.0))
def test_clip_norm_projects_onto_the_ball(x, limit):
    y = clip_norm(x, limit)
    nx, ny = np.linalg.norm(x, axis=1), np.linalg.norm(y, axis=1)
    assert np.all(ny <= limit * (1 + 1e-12))
    inside = nx <= limit
    assert np.array_equal(y[inside], x[inside])
    assert np.allclose(y[~inside] * nx[~inside, None], x[~inside] * limit)
    assert np.array_equal(clip_norm(x, None), x)


@st.composite
def step_inputs(draw):
    n = draw(st.integers(1, 6))
    d = draw(st.integers(1, 3))
    v_max = draw(st.sampled_from([None, 0.5, 2.0]))
    u_max = draw(st.sampled_from([None, 1.0, 4.0]))
    p = draw(arrays(float, (n, d), elements=st.floats(-5, 5, **FLOATS)))
    v = draw(arrays(float, (n, d), elements=st.floats(-2, 2, **FLOATS)))
    if v_max is not None:
        v = clip_norm(v, v_max)
    u = draw(arrays(float, (n, d), elements=st.floats(-8, 8, **FLOATS)))
    dt = draw(st.floats(0.01, 0.5))
    return p, v, u, dt, v_max, u_max


@given(step_inputs())
def test_zoh_step_limits_energy_and_polynomial(args):
    p, v, u, dt, v_max, u_max = args
    out = zoh_step(p, v, u, dt, v_max=v_max, u_max=u_max)
    ua = out.controls
    nu = np.linalg.norm(u, axis=1)
    nua = np.linalg.norm(ua, axis=1)
    assert np.all(nua <= nu * (1 + 1e-9) + 1e-12)             # never more than commanded
    if u_max is not None:
        assert np.all(nua <= u_max * (1 + 1e-9))
    if v_max is not None:
        assert np.all(np.linalg.norm(out.velocities, axis=1) <= v_max * (1 + 1e-12))
        # |v(tau)| is convex along the step: dense samples never beat the end points
        tau = np.linspace(0.0, dt, 41)[:, None, None]
        speeds = np.linalg.norm(v[None] + ua[None] * tau, axis=-1)
        assert np.all(speeds <= v_max * (1 + 1e-9))
    assert np.allclose(out.energy, nua**2 * dt)
    untouched = np.linalg.norm(v + u * dt, axis=1) <= (np.inf if v_max is None else v_max)
    if u_max is not None:
        untouched &= nu <= u_max
    assert np.array_equal(ua[untouched], u[untouched])
    # the polynomial is the same motion
    C = zoh_coefficients(p, v, u, dt, v_max=v_max, u_max=u_max)
    assert C.shape == (p.shape[0], 4, p.shape[1]) and np.all(C[:, 3] == 0.0)
    powers = dt ** np.arange(4)
    assert np.allclose(np.einsum("nmd,m->nd", C, powers), out.positions, atol=1e-12, rtol=1e-12)
    dpowers = np.arange(4) * dt ** np.maximum(np.arange(4) - 1, 0)
    assert np.allclose(np.einsum("nmd,m->nd", C, dpowers), out.velocities, atol=1e-12)
    assert np.array_equal(applied_controls(v, u, dt, v_max=v_max, u_max=u_max), ua)
    for arr in (out.positions, out.velocities, out.controls, out.energy):
        assert not arr.flags.writeable


def test_zoh_step_matches_numerical_integration():
    rng = np.random.default_rng(7)
    p, v, u = rng.normal(size=(3, 5, 2))
    dt = 0.3
    out = zoh_step(p, v, u, dt)

    def rhs(_t, y):
        return np.concatenate([y[10:], u.ravel()])

    sol = solve_ivp(rhs, (0.0, dt), np.concatenate([p.ravel(), v.ravel()]), rtol=1e-12,
                    atol=1e-12)
    assert np.allclose(sol.y[:10, -1].reshape(5, 2), out.positions, atol=1e-9)
    assert np.allclose(sol.y[10:, -1].reshape(5, 2), out.velocities, atol=1e-9)
