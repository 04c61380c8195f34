"""The planner's common case -- one-piece predictions, plans that end as a coast or a
terminal touch -- against the general code and against independent quantities.

The common case takes cheap routes through the general functions (the problem's grid is the
horizon itself, a one-piece candidate needs no re-expansion, the row layout of a check is
shared between replans, small arrays are handled on Python floats). The same motions given
as two-piece predictions go the general way (merged grids, Taylor shifts, a layout per
grid); both must give the same checks and plans.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planner import candidates as cd
from planner import feasibility as fe
from planner import hybrid
from planner.batched import plan_many
from planner.hybrid import plan, prepare
from planner.params import Params
from planner.plans import ConstraintSummary
from primitives import Cubic, Trajectory, kernels, mean_trajectory
from primitives import pieces as pc
from primitives import polynomial as poly

R, D, T = 0.1, 1.0, 1.0
PARAMS = Params(R=R, D=D, horizon=T)
seeds = st.integers(0, 2**32 - 1)


def _case(seed: int, d: int = 2):
    """One boid at ``t0``, six neighbours with cubic plans at least ``2.5R`` apart at ``t0``,
    their mean as the centre (as in ``benchmarks/bench_planner.py``); the predictions start
    before ``t0`` (so they are re-expanded at ``t0``) and end after ``t0 + T``. Returns
    ``t0, p0, v0, neighbours`` and a time inside the horizon to split them at."""
    rng = np.random.default_rng(seed)
    t0 = float(rng.choice([0.0, rng.uniform(0.0, 0.4)]))
    flock_v = rng.normal(size=d)
    nbs: list[Trajectory] = []
    while len(nbs) < 6:
        q = rng.normal(size=d)
        q *= rng.uniform(3 * R, 0.9 * D) / np.linalg.norm(q)
        if any(np.linalg.norm(q - n.position(t0)) < 2.5 * R for n in nbs):
            continue
        arc = Cubic(t0, t0 + T, q, flock_v + 0.3 * rng.normal(size=d),
                    0.3 * rng.normal(size=d), 0.2 * rng.normal(size=d))
        start = t0 - float(rng.choice([0.0, 0.5]))
        nbs.append(Trajectory([Cubic._make(start, t0 + T + 0.5,
                                           poly.taylor_shift(arc.coeffs, start - t0))]))
    v0 = flock_v + 0.6 * rng.normal(size=d)
    return t0, np.zeros(d), v0, nbs, t0 + float(rng.uniform(0.2, 0.8)) * T


def _split(nbs, s: float) -> list[Trajectory]:
    """The same motions as two pieces each, split at ``s``."""
    return [Trajectory([n.arcs[0].restrict(n.t0, s), n.arcs[0].restrict(s, n.t1)])
            for n in nbs]


def _problems(seed: int, d: int = 2):
    t0, p0, v0, nbs, s = _case(seed, d)
    split = _split(nbs, s)
    one = prepare(p0, v0, t0=t0, centre=mean_trajectory(nbs), params=PARAMS, neighbours=nbs)
    two = prepare(p0, v0, t0=t0, centre=mean_trajectory(split), params=PARAMS,
                  neighbours=split)
    return one, two


def _same_check(a: ConstraintSummary, b: ConstraintSummary, tol: float | None = 1e-9) -> None:
    """Same decisions, and (unless ``tol`` is ``None``) the same values."""
    assert (a.task_ok, a.safety_ok, a.speed_ok, a.control_ok) == \
        (b.task_ok, b.safety_ok, b.speed_ok, b.control_ok)
    if tol is not None:
        for name in ("task", "safety", "speed", "control"):
            x, y = getattr(a, name), getattr(b, name)
            assert x == pytest.approx(y, rel=tol, abs=tol), name


@given(seeds, st.sampled_from([2, 2, 3]))
def test_one_piece_checks_equal_the_general_grid(seed, d):
    """Coast and terminal touch checked on the horizon's own grid (the fast route) and on
    the grid of two-piece predictions (merged breaks, shifted references): same decisions,
    same exact values."""
    one, two = _problems(seed, d)
    assert one.grid.shape[0] == 2 and two.grid.shape[0] == 3
    pairs = [(cd.coast(one), cd.coast(two))]
    tt = cd.terminal_touch(one), cd.terminal_touch(two)
    assert (tt[0] is None) == (tt[1] is None)
    if tt[0] is not None:
        pairs.append(tt)
        assert tt[0].energy == pytest.approx(tt[1].energy, rel=1e-12)
    for a, b in pairs:
        exact_a = fe.check(one, a.pieces)
        _same_check(exact_a, fe.check(two, b.pieces))
        bound_a = fe.check(one, a.pieces, exact=False)
        _same_check(bound_a, fe.check(two, b.pieces, exact=False), tol=None)
        # Bound mode decides like the exact check and names the same closest neighbour
        # when safety fails.
        assert bound_a.feasible == exact_a.feasible
        assert bound_a.task_ok == exact_a.task_ok and bound_a.safety_ok == exact_a.safety_ok
        if not exact_a.safety_ok:
            assert bound_a.safety_neighbour == exact_a.safety_neighbour


@settings(max_examples=25)
@given(seeds)
def test_common_case_plans_equal_the_general_route(seed):
    """A plan that ends as a coast or a terminal touch is the same plan when the predictions
    come in two pieces; plan_many gives it too."""
    t0, p0, v0, nbs, s = _case(seed)
    c = mean_trajectory(nbs)
    a = plan(p0, v0, t0=t0, centre=c, params=PARAMS, neighbours=nbs)
    [m] = plan_many(p0[None], v0[None], t0=t0, centres=[c], params=PARAMS, neighbours=[nbs])
    assert (m.status, m.structure, m.message) == (a.status, a.structure, a.message)
    assert m.energy == pytest.approx(a.energy, rel=1e-12, abs=1e-15)
    assert tuple(m.max_constraint) == pytest.approx(tuple(a.max_constraint), abs=1e-12)
    if a.structure not in ("coast", "terminal-touch"):
        return
    split = _split(nbs, s)
    b = plan(p0, v0, t0=t0, centre=mean_trajectory(split), params=PARAMS, neighbours=split)
    assert (b.status, b.structure, b.certified) == (a.status, a.structure, a.certified)
    assert b.energy == pytest.approx(a.energy, rel=1e-12, abs=1e-15)
    ma, mb = a.max_constraint, b.max_constraint
    for name in ("task", "safety", "speed", "control"):
        assert getattr(ma, name) == pytest.approx(getattr(mb, name), rel=1e-9, abs=1e-9)
    assert ma.safety_neighbour == mb.safety_neighbour


@settings(max_examples=20)
@given(seeds)
def test_summary_brackets_dense_samples(seed):
    """The exact constraint extremes of a coast or terminal touch against dense sampling of
    the trajectory (an independent cross-check): never beaten, and close."""
    one, _ = _problems(seed)
    W = cd.coast_end_offset(one)
    cand = cd.terminal_touch(one, W) or cd.coast(one)
    chk = fe.check(one, cand.pieces)
    traj = cand.trajectory()
    ts = np.linspace(one.t0, one.tf, 2001)
    x, v, u = traj.position(ts), traj.velocity(ts), traj.control(ts)
    g = np.sum((x - pc.values(one.centre, ts)) ** 2, axis=1) - D**2
    margins = np.stack([np.sum((x - pc.values(n, ts)) ** 2, axis=1) - 4 * R**2
                        for n in one.neighbours])
    tol = 1e-5  # a dense grid misses the extremum by O(dt^2)
    assert g.max() - 1e-12 <= chk.task <= g.max() + tol
    assert margins.min() - tol <= chk.safety <= margins.min() + 1e-12
    j = int(np.unravel_index(margins.argmin(), margins.shape)[0])
    assert chk.safety_neighbour == j or margins[chk.safety_neighbour].min() <= margins.min() + tol
    for got, ref in ((chk.speed, np.linalg.norm(v, axis=1)), (chk.control,
                                                              np.linalg.norm(u, axis=1))):
        assert ref.max() - 1e-12 <= got <= ref.max() + tol


@given(seeds, st.sampled_from([2, 3]))
def test_offsets_at_t0_and_evaluation_on_floats(seed, d):
    """The float paths -- offsets at t0, pieces.evaluate, the coast's end offset -- against
    the array forms they replace."""
    one, two = _problems(seed, d)
    x0 = one.refs[:, 0]
    dd, dw = x0[:, 0] - one.p0, x0[:, 1] - one.v0
    np.testing.assert_allclose(hybrid._start_gaps(one), np.einsum("jd,jd->j", dd, dd),
                               rtol=1e-15, atol=0)
    for j in range(x0.shape[0]):
        rate, speed = hybrid._start_rate(one, j)
        assert rate == pytest.approx(2.0 * dd[j] @ dw[j], rel=1e-14, abs=1e-15)
        assert speed == pytest.approx(np.linalg.norm(dw[j]), rel=1e-14, abs=1e-15)
    ts = one.t0 + np.array([0.0, 0.3, 0.5, T])
    for p in (one.centre, two.centre, *two.neighbours):
        for order in (0, 1, 2):
            vals = pc.values(p, ts, order)
            for t, ref in zip(ts, vals, strict=True):
                np.testing.assert_array_equal(pc.evaluate(p, t, order), ref)
    np.testing.assert_array_equal(
        cd.coast_end_offset(one),
        one.p0 + one.v0 * one.horizon - pc.values(one.centre, np.array([one.tf]))[0])
    # The one-piece predictions were re-expanded at t0 on the horizon's own grid.
    for n, piece in zip(_case(seed, d)[3], one.neighbours, strict=True):
        np.testing.assert_allclose(pc.values(piece, ts), n.position(ts), rtol=1e-12,
                                   atol=1e-12)


@given(seeds, st.integers(1, 9))
def test_float_closed_forms_equal_the_numpy_kernels(seed, d):
    """Cubic.energy and the terminal touch per axis on floats against the NumPy kernels of
    the same derivations, and the energy against quadrature."""
    rng = np.random.default_rng(seed)
    Tc = float(rng.uniform(0.1, 3.0))
    arc = Cubic(0.5, 0.5 + Tc, *rng.normal(size=(4, d)))
    ref = float(np.sum(kernels.cubic_energy()(Tc, arc.jerk, arc.u0)))
    assert arc.energy() == pytest.approx(ref, rel=1e-15, abs=0)
    tau, w = np.polynomial.legendre.leggauss(4)  # exact for the quadratic |u|^2
    ts = 0.5 + 0.5 * Tc * (tau + 1.0)
    quad = 0.25 * Tc * np.sum(w * np.sum(arc.control(ts) ** 2, axis=1))
    assert arc.energy() == pytest.approx(quad, rel=1e-12)
    W = rng.normal(size=d) * 2.0
    Wn = float(np.sqrt(W @ W))
    a, b, _, _ = kernels.terminal_touch()(Tc, W, Wn, 0.5 * Wn)
    f = kernels.terminal_touch_scalar()
    got = np.array([f(Tc, x, Wn, 0.5 * Wn)[:2] for x in W.tolist()])
    np.testing.assert_array_equal(got[:, 0], np.broadcast_to(a, (d,)))
    np.testing.assert_array_equal(got[:, 1], np.broadcast_to(b, (d,)))


coef = st.floats(-5, 5, allow_nan=False, allow_infinity=False)


def test_layouts_are_shared_read_only_and_do_not_leak_between_problems():
    one, two = _problems(3)
    cand = cd.coast(one)
    first = fe.check(one, cand.pieces, exact=False)
    lay = fe._rows(one, cand.pieces, False, True, None).layout
    assert fe._rows(one, cd.coast(one).pieces, False, True, None).layout is lay
    for a in (lay.h, lay.sign, lay.offset, lay.scale(7)):
        with pytest.raises(ValueError):
            a[...] = 0.0
    fe._layout.cache_clear()
    again = fe.check(one, cand.pieces, exact=False)
    assert dataclasses.astuple(again) == dataclasses.astuple(first)
    # A problem with other parameters (as the slack stage builds with dataclasses.replace)
    # gets its own memo and layout: g moves by the change of D^2.
    wide = dataclasses.replace(one, params=Params(R=R, D=1.5 * D, horizon=T))
    assert wide.memo == {}
    for x, y in zip(wide.neighbours, one.neighbours, strict=True):
        assert np.array_equal(x.coeffs, y.coeffs) and x.breaks is y.breaks
        assert np.shares_memory(x.coeffs, one.neighbour_grid)
    a, b = fe.check(one, cand.pieces), fe.check(wide, cand.pieces)
    assert b.task == pytest.approx(a.task - 1.25 * D**2, abs=1e-12)
    assert b.safety == a.safety


@pytest.mark.parametrize("n", [2, 64, 65, 500])
def test_finiteness_checks_on_small_and_large_arrays(n):
    from primitives.validation import finite_array, finite_scalar, finite_view
    x = np.linspace(0.0, 1.0, n)
    assert finite_array("x", x) is not x and finite_view("x", x) is x
    for bad in (np.nan, np.inf, -np.inf):
        y = x.copy()
        y[-1] = bad
        for fn in (finite_array, finite_view):
            with pytest.raises(ValueError, match="^x must be finite"):
                fn("x", y)
    assert finite_scalar("t", 0.5) == 0.5
    with pytest.raises(ValueError, match="^t must be a finite number"):
        finite_scalar("t", float("nan"))
