"""Tests for planner.candidates: the candidate plans built from the paper's primitives.

Oracles: closed forms (the coast; the terminal touch ends at the point of the circle
nearest the coast's end with energy ``3 (|W| - D)^2 / (2 T^3)``; the constant control to a
terminal velocity; the two-point cubic's energy from its coefficients), an independent
method (energies by quadrature of the arcs' control) and invariants (a candidate's pieces
are its arcs; tracking arcs keep their distance).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import quad

from planner import candidates as cd
from planner.hybrid import prepare
from planner.params import Params
from primitives import Coast, Cubic, Trajectory

PARAMS = Params(R=0.1, D=1.0)
finite = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)
vec = st.tuples(finite, finite).map(np.array)
horizons = st.floats(0.5, 3.0)


def _coast(p, v, t0=0.0, t1=4.0):
    return Trajectory([Coast(t0, t1, np.asarray(p, float), np.asarray(v, float))])


def _centre():
    return Trajectory([Cubic(0.0, 4.0, np.array([0.2, -0.1]), np.array([0.5, 0.2]),
                             np.array([0.1, -0.3]), np.array([-0.05, 0.1]))])


def _problem(p0, v0, T, centre=None, neighbours=(), terminal=None, t0=0.0):
    return prepare(p0, v0, t0=t0, centre=_centre() if centre is None else centre,
                   params=PARAMS, neighbours=neighbours, horizon=T, terminal=terminal)


def _pieces_at(pieces, t: float) -> np.ndarray:
    """Evaluate ``(breaks, coeffs)`` pieces at ``t`` (local power basis, ascending)."""
    b, c = np.asarray(pieces.breaks), np.asarray(pieces.coeffs)
    k = int(np.clip(np.searchsorted(b, t, side="right") - 1, 0, c.shape[0] - 1))
    s = t - b[k]
    return sum(c[k, i] * s**i for i in range(c.shape[1]))


def _energy_by_quadrature(cand) -> float:
    return sum(quad(lambda t, a=a: 0.5 * float(np.sum(a.control(t) ** 2)), a.t0, a.t1,
                    limit=200, epsabs=1e-12)[0] for a in cand.arcs)


def _pieces_are_the_arcs(cand, t0, tf):
    traj = cand.trajectory()
    assert traj.t0 == pytest.approx(t0) and traj.t1 == pytest.approx(tf)
    for t in np.linspace(t0, tf, 23):
        np.testing.assert_allclose(_pieces_at(cand.pieces, t), traj.position(t),
                                   rtol=1e-10, atol=1e-10)


@given(p0=vec, v0=vec, T=horizons)
def test_coast_is_the_straight_line_at_no_cost(p0, v0, T):
    problem = _problem(p0, v0, T)
    cand = cd.coast(problem)
    assert cand.structure == "coast" and cand.energy == 0.0 and cand.relaxation
    for t in np.linspace(0.0, T, 5):
        np.testing.assert_allclose(cand.trajectory().position(t), p0 + v0 * t, atol=1e-12)
    _pieces_are_the_arcs(cand, 0.0, T)
    W = cd.coast_end_offset(problem)
    np.testing.assert_allclose(W, p0 + v0 * T - _centre().position(T), atol=1e-12)


@given(p0=vec, v0=vec, T=horizons)
def test_terminal_touch_ends_at_the_nearest_point_of_the_circle(p0, v0, T):
    problem = _problem(p0, v0, T)
    W = cd.coast_end_offset(problem)
    cand = cd.terminal_touch(problem)
    Wn = float(np.linalg.norm(W))
    if Wn <= PARAMS.D:
        assert cand is None
        return
    assert cand.structure == "terminal-touch" and cand.relaxation
    (arc,) = cand.arcs
    c = _centre().position(T)
    # free terminal velocity: u(tf) = 0, and the end is the point of the circle nearest the
    # coast's end, c + D W / |W|
    np.testing.assert_allclose(arc.control(T), 0.0, atol=1e-9 * (1.0 + Wn))
    np.testing.assert_allclose(arc.position(T), c + PARAMS.D * W / Wn, atol=1e-9 * (1 + Wn))
    np.testing.assert_allclose(arc.position(0.0), p0, atol=1e-12)
    np.testing.assert_allclose(arc.velocity(0.0), v0, atol=1e-12)
    # reaching an offset e from the coast's end with free velocity costs 3 |e|^2 / (2 T^3)
    assert cand.energy == pytest.approx(1.5 * (Wn - PARAMS.D) ** 2 / T**3, rel=1e-9,
                                        abs=1e-12)
    assert cand.energy == pytest.approx(_energy_by_quadrature(cand), rel=1e-7, abs=1e-12)
    # the offset argument is only a shortcut
    again = cd.terminal_touch(problem, W)
    np.testing.assert_array_equal(again.pieces.coeffs, cand.pieces.coeffs)


def test_terminal_touch_is_none_when_the_coast_ends_inside_or_at_the_centre():
    still = _coast([0.0, 0.0], [0.0, 0.0])
    assert cd.terminal_touch(_problem([0.3, 0.0], [0.1, 0.0], 1.0, still)) is None
    assert cd.terminal_touch(_problem([0.0, 0.0], [0.0, 0.0], 1.0, still)) is None
    assert cd.terminal_touch(_problem([1.0, 0.0], [0.5, 0.0], 1.0, still)) is not None


@given(p0=vec, v0=vec, pf=vec, vf=vec, T=horizons)
def test_boundary_bvp_reaches_the_terminal_state(p0, v0, pf, vf, T):
    cand = cd.boundary_bvp(_problem(p0, v0, T, terminal=(pf, vf)))
    (arc,) = cand.arcs
    assert cand.structure == "cubic" and cand.relaxation
    np.testing.assert_allclose(arc.position(T), pf, atol=1e-9)
    np.testing.assert_allclose(arc.velocity(T), vf, atol=1e-9)
    np.testing.assert_allclose(arc.position(0.0), p0, atol=1e-12)
    # the energy-optimal two-point cubic has a linear control u = a + b t: energy
    # 1/2 int |a + b t|^2 = 1/2 (|a|^2 T + a.b T^2 + |b|^2 T^3 / 3)
    a, b = arc.control(0.0), (arc.control(T) - arc.control(0.0)) / T
    closed = 0.5 * (a @ a * T + a @ b * T**2 + b @ b * T**3 / 3.0)
    assert cand.energy == pytest.approx(closed, rel=1e-9, abs=1e-12)
    _pieces_are_the_arcs(cand, 0.0, T)


@given(p0=vec, v0=vec, vf=vec, T=horizons)
def test_terminal_velocity_alone_is_reached_by_the_constant_control(p0, v0, vf, T):
    cand = cd.boundary_bvp(_problem(p0, v0, T, terminal=(None, vf)))
    (arc,) = cand.arcs
    assert cand.structure == "constant-control"
    u = (vf - v0) / T
    for t in (0.0, 0.3 * T, T):
        np.testing.assert_allclose(arc.control(t), u, atol=1e-9)
    np.testing.assert_allclose(arc.velocity(T), vf, atol=1e-9)
    assert cand.energy == pytest.approx(0.5 * float(u @ u) * T, rel=1e-9, abs=1e-12)


def _tracking_case():
    # The boid starts inside the unit circle round a centre moving at (0.5, 0), heading out
    # at 1.5 m/s: the coast leaves the circle; the cubic joins it at t = 1.98 s.
    centre = _coast([0.0, 0.0], [0.5, 0.0])
    return _problem([0.2, 0.0], [0.0, 1.5], 3.0, centre), centre


def test_task_tracking_candidates_join_the_circle_and_stay_on_it():
    problem, centre = _tracking_case()
    cands = cd.tracking(problem)
    assert cands
    for cand in cands:
        assert cand.structure == "cubic>task-tracking" and not cand.relaxation
        cubic, trk = cand.arcs
        t1 = cubic.t1
        # continuous in position and velocity at the junction
        np.testing.assert_allclose(cubic.position(t1), trk.position(t1), atol=1e-9)
        np.testing.assert_allclose(cubic.velocity(t1), trk.velocity(t1), atol=1e-9)
        for t in np.linspace(t1, 3.0, 9):
            r = float(np.linalg.norm(trk.position(t) - centre.position(t)))
            assert r == pytest.approx(PARAMS.D, abs=1e-9)
        assert cand.energy == pytest.approx(_energy_by_quadrature(cand), rel=1e-7, abs=1e-12)
        _pieces_are_the_arcs(cand, 0.0, 3.0)


def test_safety_tracking_keeps_2R_from_the_tracked_neighbour():
    nb = _coast([0.6, 0.3], [-0.2, 0.0])
    problem = _problem([0.0, 0.0], [1.0, 0.5], 1.5, _coast([0.0, 0.0], [0.5, 0.2]), [nb])
    cands = cd.tracking(problem, safety_with=0)
    assert cands
    for cand in cands:
        assert cand.structure == "cubic>safety-tracking"
        if len(cand.arcs) == 2:
            trk = cand.arcs[1]
            for t in np.linspace(trk.t0, trk.t1, 7):
                d = float(np.linalg.norm(trk.position(t) - nb.position(t)))
                assert d == pytest.approx(2 * PARAMS.R, abs=1e-9)
        _pieces_are_the_arcs(cand, 0.0, 1.5)


def test_tracking_to_a_fixed_terminal_state_leaves_the_circle_for_a_final_cubic():
    problem, centre = _tracking_case()
    pf, vf = np.array([1.5, 0.5]), np.array([0.5, 0.0])
    fixed = prepare([0.2, 0.0], [0.0, 1.5], t0=0.0, centre=centre, params=PARAMS,
                    horizon=3.0, terminal=(pf, vf))
    cands = cd.tracking(fixed, max_exit_times=3)
    assert cands and all(c.structure == "cubic>task-tracking>cubic" for c in cands)
    entries = len(cd.tracking(problem))
    assert len(cands) <= 3 * entries
    for cand in cands:
        last = cand.arcs[-1]
        np.testing.assert_allclose(last.position(3.0), pf, atol=1e-9)
        np.testing.assert_allclose(last.velocity(3.0), vf, atol=1e-9)
        _pieces_are_the_arcs(cand, 0.0, 3.0)
