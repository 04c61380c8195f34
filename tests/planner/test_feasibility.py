"""Tests for planner.feasibility: the exact constraint check of a candidate plan.

Oracles: closed forms (a coast against a static centre and a coasting neighbour: every
constraint is a quadratic in t), an independent method (dense sampling of the candidate's
own arcs, scipy's quad for the slack integral) and invariants (bound mode decides like the
exact mode, the batched check equals one check per plan, restricting the problem to some
neighbours equals building it with those alone).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import quad

from planner import candidates as cd
from planner.feasibility import check, check_many, slack_integral, summary_of
from planner.hybrid import prepare
from planner.params import Params
from primitives import Coast, Cubic, Trajectory

PARAMS = Params(R=0.2, D=1.0, v_max=3.0, u_max=4.0)
T = 1.0
finite = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
vec = st.tuples(finite, finite).map(np.array)


def _coast(p, v, t0=0.0, t1=T):
    return Trajectory([Coast(t0, t1, np.asarray(p, float), np.asarray(v, float))])


def _closest(chk) -> int:
    """The neighbour a check names as coming closest."""
    return chk.safety_neighbour


def _problem(p0, v0, centre, neighbours=(), terminal=None, params=PARAMS):
    return prepare(p0, v0, t0=0.0, centre=centre, params=params, neighbours=neighbours,
                   horizon=T, terminal=terminal)


def _cubic_candidate(p0, v0, pf, vf, centre, neighbours=()):
    """A general cubic plan (the two-point cubic to (pf, vf)) and its arc."""
    cand = cd.boundary_bvp(_problem(p0, v0, centre, neighbours, terminal=(pf, vf)))
    (arc,) = cand.arcs
    return cand, arc


def test_coast_against_a_static_centre_and_a_coasting_neighbour_closed_form():
    # boid: p(t) = (-0.5, 0) + (1, 0.5) t; centre at rest at the origin, D = 1;
    # neighbour: q(t) = (0.6, 0.6) + (-0.2, 0) t.
    p0, v0 = np.array([-0.5, 0.0]), np.array([1.0, 0.5])
    q0, w = np.array([0.6, 0.6]), np.array([-0.2, 0.0])
    problem = _problem(p0, v0, _coast([0.0, 0.0], [0.0, 0.0]), [_coast(q0, w)])
    chk = check(problem, cd.coast(problem).pieces)
    # g(t) = |p0 + v0 t|^2 - 1 is convex: largest at an end of [0, 1]
    g = [p0 @ p0 - 1.0, (p0 + v0) @ (p0 + v0) - 1.0]
    assert chk.task == pytest.approx(max(g), abs=1e-12)
    assert chk.task_time == pytest.approx(float(np.argmax(g)) * T)
    # |r0 + s t|^2 with r = q - p: smallest at t* = -r0.s / |s|^2 (inside [0, 1] here)
    r0, s = q0 - p0, w - v0
    ts = -float(r0 @ s) / float(s @ s)
    assert 0.0 < ts < T
    margin = float((r0 + s * ts) @ (r0 + s * ts)) - 4 * PARAMS.R**2
    assert chk.safety == pytest.approx(margin, abs=1e-12)
    assert chk.safety_time == pytest.approx(ts, abs=1e-9) and _closest(chk) == 0
    assert chk.speed == pytest.approx(float(np.linalg.norm(v0)), abs=1e-12)
    assert chk.control == pytest.approx(0.0, abs=1e-12)
    assert chk.exact and chk.feasible == (max(g) <= 0.0 and margin >= 0.0)


@given(p0=vec, v0=vec, pf=vec, vf=vec, q0=vec, w=vec)
def test_exact_values_bracket_dense_samples_and_happen_when_reported(p0, v0, pf, vf, q0, w):
    centre = Trajectory([Cubic(0.0, T, np.zeros(2), np.array([0.3, 0.1]),
                               np.array([0.2, -0.4]), np.array([0.5, 0.0]))])
    nb = _coast(q0 + np.array([0.0, 2.5]), w)
    cand, arc = _cubic_candidate(p0, v0, pf, vf, centre, [nb])
    problem = _problem(p0, v0, centre, [nb])
    chk = check(problem, cand.pieces)
    t = np.linspace(0.0, T, 2001)
    p, v, u = arc.position(t), arc.velocity(t), arc.control(t)
    c, q = centre.position(t), nb.position(t)
    g = np.sum((p - c) ** 2, axis=1) - PARAMS.D**2
    m = np.sum((q - p) ** 2, axis=1) - 4 * PARAMS.R**2
    speed, control = np.linalg.norm(v, axis=1), np.linalg.norm(u, axis=1)
    tol = 1e-9
    # the exact extremum is at least the largest sample, and the samples come close to it
    assert chk.task >= g.max() - tol and chk.task <= g.max() + 1e-4
    assert chk.safety <= m.min() + tol and chk.safety >= m.min() - 1e-4
    assert chk.speed >= speed.max() - tol and chk.speed <= speed.max() + 1e-4
    assert chk.control >= control.max() - tol and chk.control <= control.max() + 1e-4
    # each value is the constraint at its reported time
    tt = chk.task_time
    assert float(np.sum((arc.position(tt) - centre.position(tt)) ** 2)) - PARAMS.D**2 == \
        pytest.approx(chk.task, abs=1e-9)
    ts = chk.safety_time
    assert float(np.sum((nb.position(ts) - arc.position(ts)) ** 2)) - 4 * PARAMS.R**2 == \
        pytest.approx(chk.safety, abs=1e-9)
    assert float(np.linalg.norm(arc.velocity(chk.speed_time))) == pytest.approx(chk.speed,
                                                                                 abs=1e-9)
    assert float(np.linalg.norm(arc.control(chk.control_time))) == pytest.approx(
        chk.control, abs=1e-9)


@given(p0=vec, v0=vec, pf=vec, vf=vec, q0=vec, w=vec)
def test_bound_mode_decides_feasibility_like_the_exact_check(p0, v0, pf, vf, q0, w):
    centre = _coast([0.0, 0.0], [0.2, 0.0])
    nb = _coast(q0 * 0.6 + np.array([0.4, 0.0]), w)
    cand, _ = _cubic_candidate(p0 * 0.5, v0, pf, vf, centre, [nb])
    problem = _problem(p0 * 0.5, v0, centre, [nb])
    full, fast = check(problem, cand.pieces), check(problem, cand.pieces, exact=False)
    for name in ("task_ok", "safety_ok", "speed_ok", "control_ok", "feasible"):
        assert getattr(fast, name) == getattr(full, name), name
    if not full.safety_ok:
        assert _closest(fast) == _closest(full)


def test_check_many_equals_one_check_per_plan():
    rng = np.random.default_rng(3)
    items, singles = [], []
    for _ in range(6):
        p0, v0, pf, vf = (rng.uniform(-1.0, 1.0, 2) for _ in range(4))
        centre = _coast(rng.uniform(-0.3, 0.3, 2), rng.uniform(-0.5, 0.5, 2))
        nbs = [_coast(rng.uniform(-2.0, 2.0, 2), rng.uniform(-1.0, 1.0, 2))
               for _ in range(rng.integers(0, 3))]
        cand, _ = _cubic_candidate(p0, v0, pf, vf, centre, nbs)
        problem = _problem(p0, v0, centre, nbs)
        items.append((problem, cand.pieces))
        singles.append(check(problem, cand.pieces))
    many = check_many(items)
    assert len(many) == len(singles)
    for a, b in zip(many, singles, strict=True):
        for name in ("task", "safety", "speed", "control"):
            assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-12, abs=1e-12)
        assert _closest(a) == _closest(b)
    assert check_many([]) == []


def test_without_neighbours_or_safety_the_margin_is_infinite():
    problem = _problem([0.0, 0.0], [0.5, 0.0], _coast([0.0, 0.0], [0.0, 0.0]))
    assert check(problem, cd.coast(problem).pieces).safety == np.inf
    nb = _coast([0.1, 0.0], [0.0, 0.0])
    crowded = _problem([0.0, 0.5], [0.5, 0.0], _coast([0.0, 0.0], [0.0, 0.0]), [nb])
    skipped = check(crowded, cd.coast(crowded).pieces, neighbours=False)
    assert skipped.safety == np.inf and skipped.safety_ok


def test_task_from_asks_the_task_constraint_only_after_that_time():
    # p(t) = (-1.5 + 1.5 t, 0) against the unit circle at the origin: g = p^2 - 1 falls from
    # 1.25 at t = 0 to -1 at t = 1; from t = 0.5 on its largest value is g(0.5) = -0.4375.
    problem = _problem([-1.5, 0.0], [1.5, 0.0], _coast([0.0, 0.0], [0.0, 0.0]))
    plan = cd.coast(problem).pieces
    full = check(problem, plan)
    assert full.task == pytest.approx(1.25, abs=1e-12) and full.task_time == 0.0
    late = check(problem, plan, task_from=0.5)
    assert late.task == pytest.approx(-0.4375, abs=1e-12)
    assert late.task_time == pytest.approx(0.5, abs=1e-12) and late.task_ok


def test_summary_of_keeps_exact_checks_and_defers_the_others():
    problem = _problem([0.0, 0.0], [0.5, 0.2], _coast([0.0, 0.0], [0.0, 0.0]),
                       [_coast([1.0, 1.0], [0.0, -0.5])])
    plan = cd.coast(problem).pieces
    exact = check(problem, plan)
    assert summary_of(problem, plan, exact) is exact
    bound = check(problem, plan, exact=False)
    deferred = summary_of(problem, plan, bound)
    assert callable(deferred)
    later = deferred()
    assert later.exact and later.feasible == exact.feasible
    assert later.task == exact.task and later.safety == exact.safety


@pytest.mark.parametrize("p0, v0", [([0.5, 0.0], [1.0, 0.0]), ([0.0, 0.9], [0.3, 0.6]),
                                    ([0.0, 0.0], [0.2, 0.1])])
def test_slack_integral_is_the_integral_of_the_positive_part_of_g(p0, v0):
    p0, v0 = np.array(p0), np.array(v0)
    problem = _problem(p0, v0, _coast([0.0, 0.0], [0.0, 0.0]))

    def positive_g(t):
        x = p0 + v0 * t
        return max(float(x @ x) - 1.0, 0.0)

    # g is a quadratic: the integral is exact between its roots, the reference from quad
    ref, _ = quad(positive_g, 0.0, T, limit=200, epsabs=1e-13)
    assert slack_integral(problem, cd.coast(problem).pieces) == pytest.approx(ref, abs=1e-10)


def test_restricted_to_some_neighbours_is_the_problem_built_with_them():
    centre = _coast([0.0, 0.0], [0.3, 0.0])
    nbs = [_coast([0.8, 0.1], [-0.4, 0.0]), _coast([-0.2, 0.7], [0.3, -0.6]),
           _coast([0.5, -0.6], [0.0, 0.5])]
    full = prepare([0.0, 0.0], [0.6, 0.0], t0=0.0, centre=centre, params=PARAMS,
                   neighbours=nbs, horizon=2.0)
    p1, v1 = np.array([0.3, 0.05]), np.array([0.5, 0.1])
    part = full.restricted(0.5, 2.0, p1, v1, keep=[0, 2])
    direct = prepare(p1, v1, t0=0.5, centre=centre, params=PARAMS,
                     neighbours=[nbs[0], nbs[2]], horizon=1.5)
    assert part.t0 == 0.5 and part.tf == 2.0 and len(part.neighbours) == 2
    a, b = check(part, cd.coast(part).pieces), check(direct, cd.coast(direct).pieces)
    for name in ("task", "safety", "speed", "control"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-12, abs=1e-12), name
    assert _closest(a) == _closest(b)
