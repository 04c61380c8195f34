"""Junction solves: cubic -> tracking entry, terminal touch, free-terminal variants."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from primitives import (
    Cubic,
    SafetyTracking,
    TaskTracking,
    Trajectory,
    cubic_to_position,
    cubic_to_velocity,
    kernels,
    symbolic,
    terminal_touch,
    tracking_entries,
)
from primitives import pieces as pc
from primitives import polynomial as poly
from primitives.junctions import junction_polynomial
from tests.primitives.test_strategies import centres, dims, plans, reals, unit_vectors, vectors


def design_offset(T, p0, v0, r, dr, ddr):
    """The entry offset q(T) in closed form, typed independently of the derivation."""
    return p0 + v0 * T - r + (2 * T / 3) * (dr - v0) - (T**2 / 6) * ddr


@st.composite
def entry_problems(draw):
    """A centre, a start state and a planted junction ``(T*, s*)`` with ``|s*| = D``."""
    d = draw(dims)
    c = draw(centres(d))
    t0 = draw(reals(0.0, 2.0))
    T = draw(reals(0.2, 3.9 - t0))
    D = draw(reals(0.3, 3.0))
    s = D * draw(unit_vectors(d))
    v0 = draw(vectors(d, 2.0))
    t1 = t0 + T
    r, dr, ddr = c.position(t1), c.velocity(t1), c.control(t1)
    # q(T*) = s*: p0 solves the junction equation at T* by construction.
    p0 = s + r - v0 * T - (2 * T / 3) * (dr - v0) + (T**2 / 6) * ddr
    return c, t0, p0, v0, D, t1


def test_offset_formula_is_derived_not_assumed():
    d = symbolic.tracking_entry()
    assert d.steps["offset_minus_design"] == 0
    s = d.symbols
    a, b = d["a"], d["b"]
    u_end = b + a * s["T"]
    assert sp.simplify(u_end - s["ddr"]) == 0


@given(reals(0.05, 5.0), vectors(1), vectors(1), vectors(1), vectors(1), vectors(1))
def test_entry_kernel_matches_sympy(T, p0, v0, r, dr, ddr):
    d = symbolic.tracking_entry()
    s = d.symbols
    vals = {s["T"]: T, s["p0"]: p0[0], s["v0"]: v0[0], s["r"]: r[0], s["dr"]: dr[0],
            s["ddr"]: ddr[0]}
    got = kernels.tracking_entry()(T, p0[0], v0[0], r[0], dr[0], ddr[0])
    for name, g in zip(("a", "b", "offset"), got, strict=True):
        want = float(d[name].subs(vals).evalf(30))
        assert g == pytest.approx(want, rel=1e-10, abs=1e-10)
    assert got[2] == pytest.approx(design_offset(T, p0[0], v0[0], r[0], dr[0], ddr[0]),
                                   rel=1e-12, abs=1e-12)


@given(dims.flatmap(lambda d: st.tuples(vectors(d), vectors(d), st.lists(
    vectors(d), min_size=4, max_size=4))), reals(0.0, 3.0))
def test_junction_polynomial_equals_formula(data, T):
    p0, v0, ref = data
    ref = np.array(ref)
    q = junction_polynomial(p0, v0, ref)
    r = poly.polyval(ref, T)
    dr = poly.polyval(poly.polyder(ref), T)
    ddr = poly.polyval(poly.polyder(ref, 2), T)
    np.testing.assert_allclose(poly.polyval(q, T), design_offset(T, p0, v0, r, dr, ddr),
                               rtol=1e-10, atol=1e-9)


@given(entry_problems())
def test_entries_meet_theorem_1_and_find_the_planted_root(problem):
    c, t0, p0, v0, D, t1 = problem
    entries = tracking_entries(t0, p0, v0, c, D, 4.0 - t0)
    times = np.array([e.time for e in entries])
    assert np.all(np.diff(times) > 0)
    if not any(e.degenerate for e in entries):
        assert np.min(np.abs(times - t1)) < 1e-6 * (1 + t1)
    for e in entries:
        cu, t = e.cubic, e.time
        assert t0 < t <= 4.0 + 1e-12
        scale = 1.0 + float(np.max(np.abs(c.position(t))))
        np.testing.assert_allclose(cu.position(t), c.position(t) + e.offset, atol=1e-8 * scale)
        np.testing.assert_allclose(cu.velocity(t), c.velocity(t), atol=1e-8 * scale)
        np.testing.assert_allclose(cu.control(t), c.control(t), atol=1e-7 * scale)
        assert np.linalg.norm(e.offset) == pytest.approx(D, rel=1e-7, abs=1e-8)
        np.testing.assert_allclose(cu.u0, e.u0)
        assert e.energy() == pytest.approx(cu.energy())


@given(entry_problems())
def test_no_root_is_missed(problem):
    """Every sign change of |q(T)| - D on a fine grid lies next to a reported root."""
    c, t0, p0, v0, D, _ = problem
    entries = tracking_entries(t0, p0, v0, c, D, 4.0 - t0)
    if any(e.degenerate for e in entries):
        return
    times = np.array([e.time for e in entries])
    t = np.linspace(t0, 4.0, 4001)[1:]
    T = t - t0
    q = design_offset(T[:, None], p0, v0, c.position(t), c.velocity(t), c.control(t))
    g = np.linalg.norm(q, axis=1) - D
    big = np.maximum(np.abs(g[:-1]), np.abs(g[1:])) > 1e-9
    flips = np.nonzero((np.sign(g[:-1]) * np.sign(g[1:]) < 0) & big)[0]
    for k in flips:
        if np.any((c.breaks > t[k]) & (c.breaks <= t[k + 1])):
            continue  # q jumps where the reference's control jumps: not a root
        assert np.any((times >= t[k] - 1e-9) & (times <= t[k + 1] + 1e-9)), (t[k], times)


@given(entry_problems())
def test_entry_then_tracking_is_a_continuous_plan(problem):
    c, t0, p0, v0, D, t1 = problem
    e = min(tracking_entries(t0, p0, v0, c, D, 4.0 - t0), key=lambda e: abs(e.time - t1))
    if e.time >= 4.0 - 1e-9:
        return
    arc = TaskTracking(e.time, 4.0, c, e.offset)
    plan = Trajectory([e.cubic, arc])
    assert plan.control_jumps()[0] < 1e-6 * (1 + float(np.max(np.abs(c.control(e.time)))))
    t = np.linspace(e.time, 4.0, 50)
    np.testing.assert_allclose(np.linalg.norm(arc.position(t) - c.position(t), axis=1), D,
                               rtol=1e-7)


@given(dims.flatmap(lambda d: st.tuples(plans(d), unit_vectors(d), vectors(d, 2.0))),
       reals(0.2, 1.5), reals(0.2, 3.0))
def test_safety_entry_uses_the_same_solve(data, T, R2):
    other, direction, v0 = data
    s = R2 * direction
    t0 = 0.5
    t1 = t0 + T
    r, dr, ddr = other.position(t1), other.velocity(t1), other.control(t1)
    p0 = s + r - v0 * T - (2 * T / 3) * (dr - v0) + (T**2 / 6) * ddr
    entries = tracking_entries(t0, p0, v0, other, R2, 3.0)
    e = min(entries, key=lambda e: abs(e.time - t1))
    assert e.degenerate or abs(e.time - t1) < 1e-6 * (1 + t1)
    assert np.linalg.norm(e.offset) == pytest.approx(R2, rel=1e-8)
    arc = SafetyTracking(e.time, e.time + 0.5, other, e.offset)
    np.testing.assert_allclose(arc.separation, other.position(e.time) - e.cubic.position(e.time),
                               atol=1e-7)
    np.testing.assert_allclose(arc.control(e.time + 0.25), other.control(e.time + 0.25),
                               atol=1e-12)


def test_entries_empty_when_out_of_reach_or_outside_reference():
    c = Trajectory.coast(0.0, 1.0, [0.0, 0.0], [0.0, 0.0])
    assert tracking_entries(0.0, [100.0, 0.0], [0.0, 0.0], c, 1.0, 0.5) == ()
    assert tracking_entries(2.0, [0.0, 0.0], [0.0, 0.0], c, 1.0, 0.5) == ()


def test_entry_closed_form_at_rest():
    """Centre at rest at the origin, boid at rest at x = 2D: q(T) = p0 (constant) -> no root;
    moving towards the centre at speed w: q(T) = p0 + v0 T / 3, root at T = 3 D / w."""
    c = Trajectory.coast(0.0, 10.0, [0.0, 0.0], [0.0, 0.0])
    assert tracking_entries(0.0, [2.0, 0.0], [0.0, 0.0], c, 1.0, 9.0) == ()
    (e,) = tracking_entries(0.0, [2.0, 0.0], [-1.0, 0.0], c, 1.0, 8.0)
    assert e.time == pytest.approx(3.0)
    np.testing.assert_allclose(e.offset, [1.0, 0.0])
    np.testing.assert_allclose(e.cubic.control(3.0), [0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"radius": -1.0}, "radius"), ({"radius": np.nan}, "radius"), ({"t_max": 0.0}, "t_max"),
    ({"p0": [np.inf, 0.0]}, "p0"), ({"v0": [0.0]}, "v0"), ({"t0": "a"}, "t0"),
    ({"reference": 3.0}, "reference"),
])
def test_entry_bad_input_names_the_argument(kwargs, name):
    args = {"t0": 0.0, "p0": [0.0, 0.0], "v0": [0.0, 0.0],
            "reference": Trajectory.coast(0.0, 1.0, [0.0, 0.0], [0.0, 0.0]),
            "radius": 1.0, "t_max": 1.0}
    args.update(kwargs)
    with pytest.raises((ValueError, TypeError), match=name):
        tracking_entries(**args)


# -- terminal touch --------------------------------------------------------------------


def test_terminal_touch_derivation():
    d = symbolic.terminal_touch()
    s = d.symbols
    T, W, Wn, D = s["T"], s["W"], s["Wn"], s["D"]
    assert sp.simplify(d["multiplier"] - 3 * (Wn - D) / (2 * D * T**3)) == 0
    assert sp.simplify(d["a"] - 3 * (Wn - D) * W / (Wn * T**3)) == 0
    assert sp.simplify(d["b"] + d["a"] * T) == 0  # u(tf) = 0


@given(dims.flatmap(lambda d: st.tuples(vectors(d), vectors(d, 2.0), vectors(d))),
       reals(0.1, 4.0), reals(0.2, 3.0))
def test_terminal_touch_ends_on_the_sphere_at_least_energy(data, T, D):
    p0, v0, cf = data
    W = p0 + v0 * T - cf
    if np.linalg.norm(W) < 1e-6:
        W = W + 1e-3
        cf = p0 + v0 * T - W
    touch = terminal_touch(1.0, p0, v0, 1.0 + T, cf, D)
    cu = touch.cubic
    tf = 1.0 + T
    np.testing.assert_allclose(cu.control(tf), 0.0, atol=1e-9 * (1 + np.max(np.abs(cu.u0))))
    np.testing.assert_allclose(cu.position(tf) - cf, touch.offset, atol=1e-9 * (1 + D))
    assert np.linalg.norm(touch.offset) == pytest.approx(D, rel=1e-9)
    Wn = float(np.linalg.norm(W))
    assert touch.energy() == pytest.approx(3 * (Wn - D) ** 2 / (2 * T**3), rel=1e-8, abs=1e-12)
    assert (touch.multiplier >= 0) == (Wn >= D)
    # Any other touch point of the sphere (free end velocity) costs at least as much.
    rng = np.random.default_rng(0)
    dirs = rng.normal(size=(64, len(p0)))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    for e in dirs:
        other = cubic_to_position(1.0, p0, v0, tf, cf + D * e)
        assert other.energy() >= touch.energy() * (1 - 1e-9) - 1e-12


def test_terminal_touch_matches_scipy_minimum_over_touch_points():
    from scipy.optimize import minimize

    p0, v0, cf, T, D = np.array([0.0, 0.0]), np.array([2.0, 1.0]), np.array([1.0, -1.0]), 2.0, 1.5
    touch = terminal_touch(0.0, p0, v0, T, cf, D)

    def cost(theta):
        e = np.array([np.cos(theta[0]), np.sin(theta[0])])
        return cubic_to_position(0.0, p0, v0, T, cf + D * e).energy()

    best = min((minimize(cost, [th], method="Nelder-Mead", options={"xatol": 1e-10,
                                                                      "fatol": 1e-14})
                for th in np.linspace(0, 2 * np.pi, 8, endpoint=False)), key=lambda r: r.fun)
    assert touch.energy() == pytest.approx(best.fun, rel=1e-8)


def test_terminal_touch_accepts_a_trajectory_and_rejects_a_centred_coast():
    c = Trajectory.coast(0.0, 3.0, [0.0, 0.0], [1.0, 0.0])
    t = terminal_touch(0.0, [0.0, 5.0], [0.0, 0.0], 2.0, c, 1.0)
    assert np.linalg.norm(t.cubic.position(2.0) - c.position(2.0)) == pytest.approx(1.0)
    with pytest.raises(ValueError, match="undefined"):
        terminal_touch(0.0, [2.0, 0.0], [0.0, 0.0], 1.0, [2.0, 0.0], 1.0)
    with pytest.raises(ValueError, match="tf"):
        terminal_touch(0.0, [2.0, 0.0], [0.0, 0.0], 0.0, [2.0, 0.0], 1.0)


@given(dims.flatmap(lambda d: st.tuples(vectors(d), vectors(d), vectors(d), vectors(d))),
       reals(0.1, 4.0))
def test_free_terminal_variants(data, T):
    p0, v0, p1, v1 = data
    a = cubic_to_position(0.0, p0, v0, T, p1)
    np.testing.assert_allclose(a.position(T), p1, atol=1e-9 * (1 + np.max(np.abs(p1))))
    np.testing.assert_allclose(a.control(T), 0.0, atol=1e-8 * (1 + np.max(np.abs(a.u0))))
    fixed = Cubic.between(0.0, p0, v0, T, p1, v1)
    assert a.energy() <= fixed.energy() * (1 + 1e-9) + 1e-12
    b = cubic_to_velocity(0.0, p0, v0, T, v1)
    np.testing.assert_allclose(b.velocity(T), v1, atol=1e-9 * (1 + np.max(np.abs(v1))))
    np.testing.assert_allclose(b.jerk, 0.0)
    assert b.energy() <= fixed.energy() * (1 + 1e-9) + 1e-12


@given(st.integers(1, 8), st.integers(0, 2**32 - 1))
def test_batched_junction_polynomials_match_one_piece_at_a_time(n, seed):
    """tracking_entries forms every piece's |q(T)|^2 at once from linear maps built by
    junction_polynomial itself; the pieces one at a time give the same polynomials."""
    from primitives import junctions

    rng = np.random.default_rng(seed)
    coeffs = rng.normal(size=(4, n, 2))
    h = rng.uniform(-2.0, 2.0, size=4)
    local = pc.shift(coeffs, h)
    p0, v0 = rng.normal(size=2), rng.normal(size=2)
    squares = junctions._junction_squares(p0, v0, local)
    for k in range(4):
        np.testing.assert_allclose(local[k], poly.taylor_shift(coeffs[k], h[k]), rtol=1e-12,
                                   atol=1e-12)
        q = junction_polynomial(p0, v0, local[k])
        one = poly.dot(q, q)
        want = np.zeros(squares.shape[1])
        want[: one.shape[0]] = one
        np.testing.assert_allclose(squares[k], want, rtol=1e-12,
                                   atol=1e-12 * float(np.max(np.abs(one))))
