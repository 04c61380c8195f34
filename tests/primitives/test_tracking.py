"""Tracking arcs: p = r(t) + offset, u = r'', exact energy, pieces, restriction, validation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import quad

from primitives import SafetyTracking, TaskTracking, Trajectory
from primitives import polynomial as poly
from tests.primitives.test_strategies import centres, dims, reals, unit_vectors


@st.composite
def tracking_arcs(draw):
    d = draw(dims)
    c = draw(centres(d))
    t0 = draw(reals(0.0, 2.0))
    t1 = draw(reals(t0 + 0.1, 4.0))
    D = draw(reals(0.2, 3.0))
    cls = draw(st.sampled_from([TaskTracking, SafetyTracking]))
    return cls(t0, t1, c, D * draw(unit_vectors(d))), c, D


@given(tracking_arcs())
def test_tracking_holds_the_offset_and_copies_the_control(data):
    arc, c, D = data
    t = np.linspace(arc.t0, arc.t1, 41)
    np.testing.assert_allclose(arc.position(t) - c.position(t), np.broadcast_to(
        arc.offset, (41, arc.dim)), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(arc.position(t) - c.position(t), axis=1), D)
    np.testing.assert_allclose(arc.velocity(t), c.velocity(t), atol=1e-12)
    # the control may jump at a break of c: compare away from the breaks (within the time
    # tolerance of a break either side is right)
    away = np.min(np.abs(t[:, None] - c.breaks[None, :]), axis=1) > 1e-9
    np.testing.assert_allclose(arc.control(t[away]), c.control(t[away]), atol=1e-12)


@given(tracking_arcs())
def test_energy_is_exact(data):
    arc, _, _ = data
    pts = [b for b in arc.reference.breaks[1:-1]]
    want = quad(lambda t: 0.5 * float(np.sum(arc.control(t) ** 2)), arc.t0, arc.t1,
                points=pts or None, limit=200, epsabs=1e-13, epsrel=1e-11)[0]
    assert arc.energy() == pytest.approx(want, rel=1e-8, abs=1e-11)


@given(tracking_arcs())
def test_pieces_and_restrict(data):
    arc, _, _ = data
    b, co = arc.polynomial_pieces()
    for k in range(co.shape[0]):
        t = np.linspace(b[k], b[k + 1], 7)
        np.testing.assert_allclose(poly.polyval(co[k], t - b[k]), arc.position(t), atol=1e-10)
    mid = 0.5 * (arc.t0 + arc.t1)
    r = arc.restrict(mid, arc.t1)
    assert type(r) is type(arc)
    np.testing.assert_allclose(r.position(arc.t1), arc.position(arc.t1))
    np.testing.assert_array_equal(r.offset, arc.offset)
    assert r.energy() <= arc.energy() + 1e-12
    with pytest.raises(ValueError):
        arc.offset[0] = 1.0


def test_names_and_sign_convention():
    other = Trajectory.coast(0.0, 2.0, [0.0, 0.0], [1.0, 0.0])
    arc = SafetyTracking(0.0, 1.0, other, [0.0, -2.0])
    assert arc.other is arc.reference and arc.kind == "safety-tracking"
    np.testing.assert_allclose(arc.separation, arc.other.position(0.5) - arc.position(0.5))
    task = TaskTracking(0.5, 1.5, other, [1.0, 0.0])
    assert task.centre.t0 == 0.5 and task.centre.t1 == 1.5
    assert task.energy() == 0.0


@pytest.mark.parametrize(("args", "name"), [
    ((1.0, 1.0), "t1"), ((0.0, np.nan), "t1"), ((0.0, 3.0), "tb"),
])
def test_bad_interval(args, name):
    other = Trajectory.coast(0.0, 2.0, [0.0, 0.0], [1.0, 0.0])
    with pytest.raises(ValueError, match=name):
        TaskTracking(*args, other, [1.0, 0.0])


@pytest.mark.parametrize(("ref", "offset", "name", "exc"), [
    ("c", [1.0, np.inf], "offset", ValueError),
    ("c", [1.0, 0.0, 0.0], "offset", ValueError),
    ("c", [[1.0, 0.0]], "offset", ValueError),
    (None, [1.0, 0.0], "centre", TypeError),
])
def test_bad_reference_and_offset(ref, offset, name, exc):
    c = Trajectory.coast(0.0, 2.0, [0.0, 0.0], [1.0, 0.0]) if ref == "c" else 3.0
    with pytest.raises(exc, match=name):
        TaskTracking(0.0, 1.0, c, offset)
    with pytest.raises(exc, match=name.replace("centre", "other")):
        SafetyTracking(0.0, 1.0, c, offset)
