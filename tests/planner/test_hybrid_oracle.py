"""The planner against the independent direct-transcription optimum (verification.oracle)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from planner.hybrid import plan
from planner.params import Params
from primitives import Coast, Cubic, Trajectory, junctions
from verification import oracle

GRID = 20
finite = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)


@st.composite
def cases(draw):
    T = draw(st.sampled_from([1.0, 1.5]))
    cv = np.array([draw(finite), draw(finite)])
    cu = 0.8 * np.array([draw(finite), draw(finite)])
    cj = 0.5 * np.array([draw(finite), draw(finite)])
    centre = Trajectory([Cubic(0.0, T, np.zeros(2), cv, cu, cj)])
    r = draw(st.floats(0.0, 0.95))
    ang = draw(st.floats(0.0, 2 * np.pi))
    p0 = r * np.array([np.cos(ang), np.sin(ang)])
    v0 = cv + 1.5 * np.array([draw(finite), draw(finite)])
    return p0, v0, centre, T


def _oracle(p0, v0, centre, T, **kw):
    return oracle.solve_with_error(p0, v0, T, lambda ts: centre.position(ts), n=GRID, D=1.0,
                                   **kw)


def _slack(orc) -> float:
    return 3.0 * orc.error + 1e-6 * (1.0 + orc.energy)


@settings(max_examples=8)
@given(cases())
def test_never_below_the_oracle_and_within_one_percent_without_sliding(case):
    p0, v0, centre, T = case
    pl = plan(p0, v0, t0=0.0, centre=centre, params=Params(R=0.1, D=1.0, horizon=T))
    orc = _oracle(p0, v0, centre, T)
    assert pl.status == "optimal" and pl.max_constraint.task <= 1e-7
    # Feasible in continuous time, so never cheaper than the optimum (up to the oracle's own
    # discretisation error).
    assert pl.energy >= orc.energy - _slack(orc)
    if oracle.contact_kind(orc.fine, 1.0) in ("none", "touch") and orc.fine.success:
        assert pl.energy <= 1.01 * orc.energy + _slack(orc)


def test_oracle_matches_the_terminal_touch_closed_form():
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    p0, v0 = np.array([0.2, 0.0]), np.array([1.5, 0.3])
    ref = junctions.terminal_touch(0.0, p0, v0, 1.0, np.zeros(2), 1.0).energy()
    orc = _oracle(p0, v0, centre, 1.0)
    assert abs(orc.energy - ref) <= 1e-6 * (1 + ref) + orc.error
    pl = plan(p0, v0, t0=0.0, centre=centre, params=Params(R=0.1, D=1.0))
    assert abs(pl.energy - ref) <= 1e-12 * (1 + ref)


def test_oracle_reaches_a_fixed_terminal_state():
    centre = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    p0, v0 = np.zeros(2), np.array([0.3, 0.0])
    pf, vf = np.array([0.4, 0.2]), np.zeros(2)
    ref = Cubic.between(0.0, p0, v0, 1.0, pf, vf).energy()
    orc = _oracle(p0, v0, centre, 1.0, terminal=(pf, vf))
    # Piecewise-linear control cannot represent the cubic's linear control exactly only
    # through rounding: the transcription is exact for this problem.
    assert abs(orc.energy - ref) <= 1e-7 * (1 + ref)
    np.testing.assert_allclose(orc.fine.positions[-1], pf, atol=1e-8)
    pl = plan(p0, v0, t0=0.0, centre=centre, params=Params(R=0.1, D=1.0), terminal=(pf, vf))
    assert abs(pl.energy - ref) <= 1e-12


def test_interior_touch_with_terminal_state_against_oracle():
    centre = Trajectory([Coast(0.0, 2.0, np.zeros(2), np.zeros(2))])
    p0, v0 = np.zeros(2), np.array([4.0, 0.0])
    pf, vf = np.array([0.0, 0.5]), np.zeros(2)
    pl = plan(p0, v0, t0=0.0, centre=centre, params=Params(R=0.1, D=1.0, horizon=2.0),
              terminal=(pf, vf))
    orc = _oracle(p0, v0, centre, 2.0, terminal=(pf, vf))
    assert pl.status == "optimal"
    assert pl.energy >= orc.energy - _slack(orc)
    assert pl.energy <= 1.01 * orc.energy + _slack(orc)


def test_control_limit_against_oracle():
    centre = Trajectory([Cubic(0.0, 2.0, np.zeros(2), np.array([1.05, 1.78]),
                               np.array([-2.04, -0.11]), np.array([0.51, 0.68]))])
    p0, v0 = np.array([-0.05, -0.11]), np.array([1.34, 2.33])
    params = Params(R=0.1, D=1.0, horizon=2.0, u_max=2.0)
    pl = plan(p0, v0, t0=0.0, centre=centre, params=params)
    orc = _oracle(p0, v0, centre, 2.0, u_max=2.0)
    assert orc.fine.success
    assert pl.status == "optimal" and pl.max_constraint.control <= 2.0 * (1 + 1e-9)
    assert pl.max_constraint.task <= 1e-7
    unlimited = plan(p0, v0, t0=0.0, centre=centre, params=Params(R=0.1, D=1.0, horizon=2.0))
    assert unlimited.max_constraint.control > 2.0  # the limit binds
    assert pl.energy >= orc.energy - _slack(orc)
    # Polynomial plans approximate the saturated arc: within a few per cent here.
    assert pl.energy <= 1.03 * orc.energy + _slack(orc)


@settings(max_examples=3)
@given(cases(), st.floats(0.0, 2 * np.pi))
def test_with_a_neighbour_never_below_a_local_optimum(case, ang):
    p0, v0, centre, T = case
    q0 = p0 + 0.35 * np.array([np.cos(ang), np.sin(ang)])
    nb = Trajectory([Coast(0.0, T, q0, v0 + 0.5 * np.array([np.cos(ang), -np.sin(ang)]))])
    params = Params(R=0.1, D=1.0, horizon=T)
    pl = plan(p0, v0, t0=0.0, centre=centre, params=params, neighbours=[nb])
    if pl.status != "optimal":
        return
    def nb_fn(ts):
        return nb.position(ts)[None]

    def start(ts):
        return pl.trajectory.control(ts)

    orcs = [_oracle(p0, v0, centre, T, R=0.1, neighbours_fn=nb_fn),
            _oracle(p0, v0, centre, T, R=0.1, neighbours_fn=nb_fn, initial=start)]
    ok = [o for o in orcs if o.fine.success]
    if ok:
        best = min(ok, key=lambda o: o.energy)
        assert pl.energy >= best.energy - _slack(best)


def _result(positions, centre):
    """An OracleResult with the given node positions (only what the classifiers read)."""
    n = positions.shape[0]
    task = np.sum((positions - centre) ** 2, axis=1) - 1.0
    z = np.zeros_like(positions)
    return oracle.OracleResult(0.0, 0.0, np.linspace(0.0, 1.0, n), positions, z, z, centre,
                               task, True, "")


def test_contact_kinds_of_the_discs():
    R = 0.5  # discs of radius 2R = 1 around the neighbour
    ang = np.linspace(0.0, 1.0, 11)
    far = np.full((11, 2), 5.0)
    nb = np.zeros((1, 11, 2))
    ring = np.stack([np.cos(ang), np.sin(ang)], axis=1)  # on the disc, turning by 1 rad
    on_ring = _result(ring, far)
    assert oracle.safety_contact_kind(on_ring, nb, R) == "slide"
    fixed = np.tile([1.0, 0.0], (11, 1))  # on the disc, one direction
    assert oracle.safety_contact_kind(_result(fixed, far), nb, R) == "fixed"
    one = np.tile([2.0, 0.0], (11, 1))
    one[6] = [1.0, 0.0]  # a single node on it
    assert oracle.safety_contact_kind(_result(one, far), nb, R) == "touch"
    assert oracle.safety_contact_kind(_result(far, far), nb, R) == "none"
    # node 0 (the given state) never counts, and the strongest neighbour wins
    start = np.tile([2.0, 0.0], (11, 1))
    start[0] = [1.0, 0.0]
    assert oracle.safety_contact_kind(_result(start, far), nb, R) == "none"
    both = np.concatenate([np.full((1, 11, 2), -5.0), nb])  # one far away, one slid round
    assert oracle.safety_contact_kind(_result(ring, far), both, R) == "slide"
    # the task circle (radius 1 around the centre) with the same runs
    assert oracle.contact_kind(_result(ring, np.zeros((11, 2))), 1.0) == "slide"
    assert oracle.contact_kind(_result(fixed, np.zeros((11, 2))), 1.0) == "fixed"
