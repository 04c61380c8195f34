"""Tests of the reactive baseline flocking controllers (planner.baselines).

Oracles: closed forms (the Olfati-Saber functions, two-boid Reynolds), an independent
method (scipy's SLSQP / linprog for every small QP, solve_ivp for the step), and invariants on
random input (Hypothesis). Closed-loop runs through :func:`planner.simulate` are in
``tests/test_baselines_flock.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.integrate import solve_ivp
from scipy.optimize import linprog, minimize, nnls

import planner.baselines as bl
from planner import ReactiveController
from planner.baselines import (
    CBFQP,
    OPTIMAL,
    RELAXED,
    OlfatiSaber,
    Reynolds,
    applied_controls,
    clip_norm,
    min_norm_qp,
    zoh_coefficients,
    zoh_step,
)
from planner.baselines.olfati_saber import bump, phi, phi_alpha, sigma_grad, sigma_norm
from planner.neighbourhoods import knn

R = 0.5
FLOATS = {"allow_nan": False, "allow_infinity": False, "allow_subnormal": False}


# ----------------------------------------------------------------------------- helpers
def jittered_grid(rng: np.random.Generator, n: int, spacing: float, jitter: float,
                  d: int = 2) -> np.ndarray:
    """``n`` points on a square grid with uniform jitter: min distance >= spacing - 2 jitter."""
    side = int(np.ceil(n ** (1.0 / d)))
    axes = np.meshgrid(*[np.arange(side)] * d, indexing="ij")
    grid = np.stack(axes, axis=-1).reshape(-1, d)[:n] * spacing
    return grid + rng.uniform(-jitter, jitter, size=(n, d))


def random_flock(seed: int, n: int = 30, spacing: float = 1.8, speed: float = 1.0,
                 spread: float = np.pi, jitter: float = 0.2) -> tuple[np.ndarray, np.ndarray]:
    """A seeded 2-D flock without overlaps (jittered grid, jitter relative to the spacing);
    headings uniform in [-spread, spread]."""
    rng = np.random.default_rng(seed)
    p = jittered_grid(rng, n, spacing, jitter * spacing)
    angle = rng.uniform(-spread, spread, n)
    v = speed * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    return p, v


# ----------------------------------------------------------------------------- API
def test_all_is_explicit_and_complete():
    assert len(bl.__all__) == len(set(bl.__all__))
    for name in bl.__all__:
        assert hasattr(bl, name), name
    public = {n for n in vars(bl) if not n.startswith("_")} - {"annotations"}
    modules = {"cbf_qp", "olfati_saber", "reynolds", "small_qp", "stepping"}
    assert public - modules - set(bl.__all__) == set()


def test_controllers_share_the_calling_convention():
    p, v = random_flock(3, n=12)
    nb = knn(p, 4)
    for ctl in (Reynolds(R=R, u_max=3.0), OlfatiSaber(R=R, u_max=3.0),
                CBFQP(R=R, D=2.0, u_max=3.0, v_max=2.0)):
        assert isinstance(ctl, ReactiveController)
        u = ctl.control(p, v, nb)
        assert u.shape == p.shape and np.all(np.isfinite(u))
        assert np.all(np.linalg.norm(u, axis=1) <= 3.0 * (1 + 1e-12))
        with pytest.raises(AttributeError):
            ctl.R = 1.0  # frozen


# ----------------------------------------------------------------------------- validation
@pytest.mark.parametrize("factory, field, value", [
    (lambda: Reynolds(R=-1.0), "R", "-1.0"),
    (lambda: Reynolds(R=R, u_max=0.0), "u_max", "0.0"),
    (lambda: Reynolds(R=R, v_max=-2.0), "v_max", "-2.0"),
    (lambda: Reynolds(R=R, w_cohesion=-0.5), "w_cohesion", "-0.5"),
    (lambda: Reynolds(R=R, separation_radius=0.75), "separation_radius", "0.75"),
    (lambda: Reynolds(R=float("nan")), "R", "nan"),
    (lambda: OlfatiSaber(R=R, a=6.0, b=5.0), "a", "6.0"),
    (lambda: OlfatiSaber(R=R, eps=1.5), "eps", "1.5"),
    (lambda: OlfatiSaber(R=R, h=1.0), "h", "1.0"),
    (lambda: OlfatiSaber(R=R, kappa=0.9), "kappa", "0.9"),
    (lambda: OlfatiSaber(R=R, spacing_factor=0.8), "spacing_factor", "0.8"),
    (lambda: OlfatiSaber(R=R, c2=-1.0), "c2", "-1.0"),
    (lambda: CBFQP(R=R, D=0.0), "D", "0.0"),
    (lambda: CBFQP(R=R, D=2.0, safety_gain=-3.0), "safety_gain", "-3.0"),
    (lambda: CBFQP(R=R, D=2.0, margin=-0.1), "margin", "-0.1"),
    (lambda: CBFQP(R=R, D=2.0, polygon_sides=3), "polygon_sides", "3"),
    (lambda: CBFQP(R=R, D=2.0, slack_weight=0.0), "slack_weight", "0.0"),
])
def test_invalid_parameters_name_field_and_value(factory, field, value):
    with pytest.raises(ValueError) as info:
        factory()
    message = str(info.value)
    assert field in message and value in message, message


def test_wrong_types_raise_type_error():
    with pytest.raises(TypeError, match="R"):
        Reynolds(R="big")
    with pytest.raises(TypeError, match="polygon_sides"):
        CBFQP(R=R, D=2.0, polygon_sides=16.5)
    with pytest.raises(TypeError, match="reciprocal"):
        CBFQP(R=R, D=2.0, reciprocal="yes")


@pytest.mark.parametrize("positions, velocities, neighbours, match", [
    (np.zeros(6), np.zeros(6), np.zeros((6, 1), int), r"positions must have shape \(N, d\)"),
    (np.zeros((4, 2)), np.zeros((4, 3)), [[1], [0], [3], [2]], r"velocities must have shape \(4,"),
    (np.zeros((4, 2)), np.zeros((4, 2)), [[1, 2], [0, 2]], r"neighbours must have shape"),
    (np.zeros((4, 2)), np.zeros((4, 2)), [[1], [0], [2], [2]], "its own neighbour"),
    (np.zeros((4, 2)), np.zeros((4, 2)), [[1], [0], [7], [2]], r"indices in \[0, 4\)"),
    (np.zeros((4, 2)), np.zeros((4, 2)), [[1, 1], [0, 2], [0, 1], [0, 1]], "repeat an index"),
    (np.zeros((4, 2)), np.zeros((4, 2)), np.zeros((4, 4), int), "1 <= k < N"),
    (np.full((4, 2), np.nan), np.zeros((4, 2)), [[1], [0], [3], [2]], "positions must be finite"),
])
def test_wrong_shapes_and_contents_raise(positions, velocities, neighbours, match):
    for ctl in (Reynolds(R=R), OlfatiSaber(R=R), CBFQP(R=R, D=2.0)):
        with pytest.raises(ValueError, match=match):
            ctl.control(positions, velocities, neighbours)


def test_float_neighbours_raise_type_error():
    with pytest.raises(TypeError, match="integer"):
        Reynolds(R=R).control(np.eye(3), np.zeros((3, 3)), [[1.0], [0.0], [1.0]])


def test_step_rejects_bad_input():
    p, v = np.zeros((3, 2)), np.zeros((3, 2))
    with pytest.raises(ValueError, match="dt"):
        zoh_step(p, v, v, 0.0)
    with pytest.raises(ValueError, match=r"controls must have shape \(3, 2\)"):
        zoh_step(p, v, np.zeros((3, 3)), 0.1)
    with pytest.raises(ValueError, match=r"\|v_1\|"):
        zoh_step(p, [[0, 0], [3, 0], [0, 0]], v, 0.1, v_max=2.0)
    with pytest.raises(ValueError, match="G must have shape"):
        min_norm_qp(np.zeros((2, 3)), np.zeros((2,)))


# ----------------------------------------------------------------------------- limits, step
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


# ----------------------------------------------------------------------------- Reynolds
def test_reynolds_two_boids_closed_form():
    ctl = Reynolds(R=R, w_separation=2.0, w_alignment=1.5, w_cohesion=0.3)
    p = np.array([[0.0, 0.0], [1.5, 0.0]])           # inside r_sep = 2: separation active
    v = np.array([[1.0, 0.0], [0.0, 1.0]])
    u = ctl.control(p, v, [[1], [0]])
    sep0 = 2.0 * (2.0 / 1.5 - 1.0) * np.array([-1.0, 0.0])
    ali0 = 1.5 * (v[1] - v[0])
    coh0 = 0.3 * (p[1] - p[0])
    assert np.allclose(u[0], sep0 + ali0 + coh0)
    assert np.allclose(u[0] + u[1], 0.0)              # a symmetric pair: equal and opposite
    far = np.array([[0.0, 0.0], [5.0, 0.0]])
    assert np.allclose(ctl.control(far, v, [[1], [0]])[0], ali0 + 0.3 * far[1])


def test_reynolds_prioritised_allocation_favours_separation():
    ctl = Reynolds(R=R, u_max=1.0)
    p = np.array([[0.0, 0.0], [1.05, 0.0]])          # separation alone exceeds the budget
    v = np.array([[0.0, 1.0], [0.0, -1.0]])
    u = ctl.control(p, v, [[1], [0]])
    assert np.allclose(np.linalg.norm(u, axis=1), 1.0)
    assert np.allclose(u[0], [-1.0, 0.0]) and np.allclose(u[1], [1.0, 0.0])


# ----------------------------------------------------------------------------- Olfati-Saber
def test_olfati_saber_functions_closed_forms():
    eps, h, a, b = 0.1, 0.2, 3.0, 7.0
    assert bump(0.0, h) == 1.0 and bump(h, h) == 1.0 and bump(1.0, h) == 0.0
    assert bump(-0.1, h) == 0.0 and bump(1.1, h) == 0.0
    assert np.isclose(bump(0.6, h), 0.5)                       # midpoint of the cosine
    assert np.isclose(phi(0.0, a, b), 0.0)                     # c = |a-b|/sqrt(4ab)
    assert np.isclose(phi(1e6, a, b), a, rtol=1e-6) and np.isclose(phi(-1e6, a, b), -b,
                                                                   rtol=1e-6)
    z = np.array([[1.0, 2.0], [-3.0, 0.5]])
    assert np.allclose(sigma_norm(z, eps), (np.sqrt(1 + eps * (z**2).sum(1)) - 1) / eps)
    step = 1e-6
    for i in range(2):
        e = np.zeros(2)
        e[i] = step
        fd = (sigma_norm(z + e, eps) - sigma_norm(z - e, eps)) / (2 * step)
        assert np.allclose(fd, sigma_grad(z, eps)[:, i], atol=1e-7)
    ctl = OlfatiSaber(R=R, a=a, b=b)
    assert np.isclose(phi_alpha(ctl.d_alpha, ctl.r_alpha, ctl.d_alpha, h, a, b), 0.0)
    assert phi_alpha(ctl.r_alpha * 1.01, ctl.r_alpha, ctl.d_alpha, h, a, b) == 0.0


def test_olfati_saber_pair_equilibrium_repulsion_attraction():
    ctl = OlfatiSaber(R=R)
    v = np.zeros((2, 2))
    for dist, sign in [(ctl.d, 0), (0.8 * ctl.d, -1), (1.1 * ctl.d, +1), (1.05 * ctl.r, 0)]:
        p = np.array([[0.0, 0.0], [dist, 0.0]])
        u = ctl.control(p, v, [[1], [0]])
        assert np.allclose(u[0], -u[1])
        if sign == 0:
            assert np.allclose(u, 0.0, atol=1e-12)
        else:
            assert np.sign(u[0, 0]) == sign and abs(u[0, 1]) < 1e-12
    # at distance d the gradient term vanishes and u_i = a_ij (v_j - v_i)
    p = np.array([[0.0, 0.0], [ctl.d, 0.0]])
    v = np.array([[0.0, 1.0], [0.0, -1.0]])
    rho = bump(sigma_norm(p[1] - p[0], ctl.eps) / ctl.r_alpha, ctl.h)
    assert np.allclose(ctl.control(p, v, [[1], [0]])[0], rho * (v[1] - v[0]))


# ----------------------------------------------------------------------------- small QP
def slsqp_min_norm(G: np.ndarray, h: np.ndarray, x0: np.ndarray) -> np.ndarray:
    cons = [{"type": "ineq", "fun": lambda x: h - G @ x, "jac": lambda x: -G}] if len(h) else []
    res = minimize(lambda x: x @ x, x0, jac=lambda x: 2 * x, constraints=cons, method="SLSQP",
                   options={"ftol": 1e-14, "maxiter": 500})
    return res.x


@st.composite
def feasible_qps(draw, ring: bool = False):
    n = draw(st.integers(2, 4))
    m = draw(st.integers(0, 7))
    G = draw(arrays(float, (m, n), elements=st.floats(-3, 3, **FLOATS)))
    x0 = draw(arrays(float, (n,), elements=st.floats(-3, 3, **FLOATS)))
    gap = draw(arrays(float, (m,), elements=st.floats(0, 2, **FLOATS)))
    h = G @ x0 + gap
    n_ring = 0
    if ring:                                  # a polygon in the first two coordinates
        sides = draw(st.integers(4, 12))
        radius = draw(st.floats(0.2, 4.0))
        theta = 2 * np.pi * np.arange(sides) / sides + draw(st.floats(0, 1))
        Gr = np.zeros((sides, n))
        Gr[:, 0], Gr[:, 1] = np.cos(theta), np.sin(theta)
        x0 = x0.copy()
        x0[:2] = 0.0
        h = np.concatenate([G @ x0 + gap, np.full(sides, radius)])
        G = np.concatenate([G, Gr])
        n_ring = sides
    return G, h, x0, n_ring


def ldp_min_norm(G: np.ndarray, h: np.ndarray) -> np.ndarray | None:
    """Lawson & Hanson's least-distance programming (Solving Least Squares Problems, 1974,
    ch. 23): min |x| s.t. -G x >= -h through the NNLS problem min |M w - e|, w >= 0, with
    M = [-G^T; -h^T] and e = (0, ..., 0, 1); then x = -r[:n] / r[n] for r = M w - e
    (r = 0: infeasible)."""
    n = G.shape[1]
    if len(h) == 0:
        return np.zeros(n)
    M = np.vstack([-G.T, -h[None, :]])
    e = np.zeros(n + 1)
    e[-1] = 1.0
    w, _ = nnls(M, e, maxiter=50 * (M.shape[1] + 1))
    r = M @ w - e
    if np.linalg.norm(r) < 1e-12:
        return None
    return -r[:n] / r[n]


def check_against_independent(G, h, x0, n_ring):
    out = min_norm_qp(G[None], h[None], n_ring=n_ring)
    assert out.feasible[0]
    x = out.x[0]
    # the oracles see the same problem with rows scaled to max |g| = 1 (zero rows, here always
    # satisfied by construction, dropped): the solution is invariant to that scaling
    amax = np.abs(G).max(axis=1, initial=0.0)
    G, h = G[amax > 0] / amax[amax > 0, None], h[amax > 0] / amax[amax > 0]
    scale = 1.0 + np.abs(x0).max() + np.abs(x).max()            # |x*| <= |x0|
    row_tol = scale + np.abs(h)                                 # rows with huge h: trivially met
    assert np.all(G @ x - h <= 1e-8 * row_tol)
    # The optimum x* is the feasible point of least norm, and for this projection onto a
    # convex set |y - x*|^2 <= |y|^2 - |x*|^2 for every feasible y: a feasible oracle point
    # of no larger norm must be close to x.
    feasible = []
    for y in (ldp_min_norm(G, h), slsqp_min_norm(G, h, x0)):
        if y is None or np.any(G @ y - h > 1e-10 * row_tol):
            continue
        assert x @ x <= y @ y + 1e-9 * scale**2
        assert np.linalg.norm(x - y) <= np.sqrt(max(y @ y - x @ x, 0.0)) + 1e-6 * scale
        feasible.append(y)
    # At least one independent method finds the optimum. (Lawson & Hanson's NNLS can stop at
    # an infeasible point when the feasible set has an empty interior: the pinned example,
    # whose only feasible points are (1, 1, *).)
    assert feasible
    assert any(np.allclose(x, y, atol=1e-6 * scale) for y in feasible)


@settings(deadline=None)
@given(feasible_qps())
@example((np.array([[-0.00390625, 1.0, 0.0], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]]),
          np.array([0.99609375, -1.0, 1.0]), np.array([1.0, 1.0, 1.0]), 0))
def test_min_norm_qp_equals_independent_solutions(instance):
    check_against_independent(*instance)


@settings(deadline=None)
@given(feasible_qps(ring=True))
def test_min_norm_qp_with_polygon_ring_equals_independent_solutions(instance):
    check_against_independent(*instance)


def test_min_norm_qp_batches_and_reports_infeasibility():
    rng = np.random.default_rng(5)
    G = rng.normal(size=(200, 6, 3))
    x0 = rng.normal(size=(200, 3))
    h = np.einsum("bmn,bn->bm", G, x0) + rng.exponential(size=(200, 6))
    out = min_norm_qp(G, h)                                     # > 64: grouped path
    small = min_norm_qp(G[:20], h[:20])                         # <= 64: padded path
    assert out.feasible.all() and np.allclose(out.x[:20], small.x, atol=1e-12)
    for b in range(0, 200, 25):
        assert np.allclose(out.x[b], slsqp_min_norm(G[b], h[b], x0[b]), atol=1e-5)
    Gi = np.array([[[1.0, 0.0], [-1.0, 0.0]], [[0.0, 0.0], [1.0, 0.0]]])
    hi = np.array([[-1.0, -1.0], [-1.0, 0.0]])                  # x <= -1 & x >= 1;  0 <= -1
    bad = min_norm_qp(Gi, hi)
    assert not bad.feasible.any() and np.all(np.isfinite(bad.x))


# ----------------------------------------------------------------------------- CBF-QP
@st.composite
def cbf_instances(draw):
    n = draw(st.integers(5, 10))
    k = draw(st.integers(1, min(5, n - 1)))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    p = jittered_grid(rng, n, 1.3, 0.1)                         # min distance >= 1.1 > 2R
    v_max = draw(st.sampled_from([None, 2.0]))
    speed = rng.uniform(0.0, 1.9, n)
    angle = rng.uniform(-np.pi, np.pi, n)
    v = speed[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    ctl = CBFQP(R=R, D=draw(st.sampled_from([0.8, 2.0])), v_max=v_max,
                u_max=draw(st.sampled_from([None, 3.0, 20.0])),
                safety_gain=draw(st.sampled_from([1.0, 4.0])),
                slack_weight=draw(st.sampled_from([1.0, 10.0])),
                margin=draw(st.sampled_from([0.0, 0.05])),
                reciprocal=draw(st.booleans()))
    boid = draw(st.integers(0, n - 1))
    return ctl, p, v, knn(p, k), boid


@settings(deadline=None)
@given(cbf_instances())
def test_cbf_qp_satisfies_its_constraints_and_equals_slsqp(instance):
    ctl, p, v, nb, i = instance
    sol = ctl.solve(p, v, nb)
    C = ctl.constraints(p, v, nb)
    assert np.all(np.isfinite(sol.controls)) and np.all(sol.slack >= 0)
    if ctl.u_max is not None:
        assert np.all(np.linalg.norm(sol.controls, axis=1) <= ctl.u_max * (1 + 1e-12))
    res = C.residuals(sol.controls, sol.slack)
    ok = sol.status == OPTIMAL
    scale = 1.0 + np.abs(C.b).max(axis=1)
    assert np.all(res[ok] <= 1e-8 * scale[ok, None])
    A = np.concatenate([C.A[i], C.slack_coef[i][:, None]], axis=1)     # variables (u, delta)
    w = ctl.slack_weight
    if sol.status[i] == OPTIMAL:
        y = np.concatenate([sol.controls[i], [sol.slack[i]]])
        start = np.zeros(3)
        start[2] = max(0.0, -np.min(C.b[i][~C.hard]))
        res_s = minimize(lambda z: z[:2] @ z[:2] + w * z[2] ** 2, start,
                         jac=lambda z: np.array([2 * z[0], 2 * z[1], 2 * w * z[2]]),
                         constraints=[{"type": "ineq", "fun": lambda z: C.b[i] - A @ z,
                                       "jac": lambda z: -A}],
                         method="SLSQP", options={"ftol": 1e-14, "maxiter": 1000})
        ys = res_s.x
        cost = y[:2] @ y[:2] + w * y[2] ** 2
        cost_s = ys[:2] @ ys[:2] + w * ys[2] ** 2
        if np.max(A @ ys - C.b[i]) <= 1e-9 * scale[i]:
            assert cost <= cost_s + 1e-7 * scale[i] ** 2
            assert np.allclose(y, ys, atol=1e-4 * scale[i])
    else:
        # independently: the hard rows admit no control (an LP feasibility problem)
        hard = C.hard
        lp = linprog(np.zeros(2), A_ub=C.A[i][hard], b_ub=C.b[i][hard],
                     bounds=[(None, None)] * 2, method="highs")
        assert lp.status == 2
        assert sol.relaxation[i] > 0


def test_cbf_rows_are_the_exponential_cbf_conditions():
    """Each row's residual (at delta = 0) is -(h'' + 2 lam h' + lam^2 h) of its barrier,
    differentiated independently along the motion the QP assumes: boid i with constant u,
    its neighbours with constant velocity."""
    rng = np.random.default_rng(11)
    p = jittered_grid(rng, 9, 1.4, 0.15)
    v = rng.normal(size=(9, 2))
    nb = knn(p, 4)
    ctl = CBFQP(R=R, D=1.3, safety_gain=3.0, aggregation_gain=1.7, margin=0.02)
    C = ctl.constraints(p, v, nb)
    u = rng.normal(size=(9, 2))
    res = C.residuals(u, np.zeros(9))
    lam, mu, rho = 3.0, 1.7, 2 * R + 0.02
    P = np.polynomial.Polynomial
    for i in range(9):
        traj_i = [P([p[i, c], v[i, c], u[i, c] / 2]) for c in range(2)]
        for col, j in enumerate(nb[i]):
            s = [P([p[j, c], v[j, c]]) - traj_i[c] for c in range(2)]
            h = s[0] ** 2 + s[1] ** 2 - rho**2
            ecbf = h.deriv(2)(0) + 2 * lam * h.deriv(1)(0) + lam**2 * h(0)
            assert np.isclose(res[i, col], -ecbf, atol=1e-9)
        cen = p[nb[i]].mean(0)
        cvel = v[nb[i]].mean(0)
        e = [traj_i[c] - P([cen[c], cvel[c]]) for c in range(2)]
        h = 1.3**2 - e[0] ** 2 - e[1] ** 2
        ecbf = h.deriv(2)(0) + 2 * mu * h.deriv(1)(0) + mu**2 * h(0)
        assert np.isclose(res[i, 4], -ecbf, atol=1e-9)


def test_cbf_qp_reports_infeasibility_without_nan():
    # boid 0 squeezed between two neighbours closing in fast, with little control authority
    p = np.array([[0.0, 0.0], [1.05, 0.0], [-1.05, 0.0], [0.0, 3.0]])
    v = np.array([[0.0, 0.0], [-2.0, 0.0], [2.0, 0.0], [0.0, 0.0]])
    ctl = CBFQP(R=R, D=2.0, u_max=1.0)
    nb = knn(p, 2)
    sol = ctl.solve(p, v, nb)
    assert sol.status[0] == RELAXED and sol.n_relaxed >= 1 and "infeasible" in sol.message
    assert np.all(np.isfinite(sol.controls)) and np.all(np.isfinite(sol.relaxation))
    assert np.all(np.linalg.norm(sol.controls, axis=1) <= 1.0 * (1 + 1e-12))
    coincident = np.zeros((3, 2))
    sol = ctl.solve(coincident, np.zeros((3, 2)), knn(coincident, 2))
    assert np.all(np.isfinite(sol.controls)) and np.all(sol.status == RELAXED)


def test_three_dimensional_flocks():
    rng = np.random.default_rng(2)
    p = jittered_grid(rng, 27, 1.6, 0.2, d=3)
    v = rng.normal(size=(27, 3))
    nb = knn(p, 6)
    for ctl in (Reynolds(R=R, u_max=2.0), OlfatiSaber(R=R, u_max=2.0),
                CBFQP(R=R, D=2.0, u_max=2.0, v_max=3.0)):
        u = ctl.control(p, v, nb)
        assert u.shape == (27, 3) and np.all(np.isfinite(u))
        assert np.all(np.linalg.norm(u, axis=1) <= 2.0 * (1 + 1e-12))
    C = CBFQP(R=R, D=2.0, u_max=2.0).constraints(p, v, nb)
    assert C.kinds.count("control") == 6                        # the inscribed cube
