"""Tests for planner.hybrid: the arguments of plan()."""

from __future__ import annotations

import numpy as np
import pytest

from planner import Params, plan
from primitives import Coast, Trajectory


def _centre() -> Trajectory:
    return Trajectory([Coast(0.0, 1.0, np.array([0.5, 0.0]), np.array([1.0, 0.0]))])


def test_neighbours_none_is_no_neighbours():
    prm = Params(R=0.1, D=1.0, v_max=2.0, u_max=3.0)
    args = dict(t0=0.0, centre=_centre(), params=prm)
    a = plan(np.zeros(2), np.array([0.5, 0.0]), neighbours=None, **args)
    b = plan(np.zeros(2), np.array([0.5, 0.0]), neighbours=(), **args)
    assert (a.status, a.kinds, a.energy) == (b.status, b.kinds, b.energy)
    assert a.max_constraint.safety == np.inf


def test_neighbours_not_iterable_is_a_type_error_naming_it():
    prm = Params(R=0.1, D=1.0)
    with pytest.raises(TypeError, match="^neighbours must be a sequence of Trajectory .*got int"):
        plan(np.zeros(2), np.zeros(2), t0=0.0, centre=_centre(), params=prm, neighbours=3)


@pytest.mark.parametrize("p0", [np.zeros(0), np.zeros((2, 2)), 1.0])
def test_state_shape_wording(p0):
    prm = Params(R=0.1, D=1.0)
    with pytest.raises(ValueError, match=r"^p0 must have shape \(d,\) with d >= 1, got shape"):
        plan(p0, np.zeros(2), t0=0.0, centre=_centre(), params=prm)


def test_plain_numbers_in_messages():
    prm = Params(R=0.1, D=1.0)
    with pytest.raises(ValueError, match=r"^t0 must be a finite number, got nan$"):
        plan(np.zeros(2), np.zeros(2), t0=np.float64("nan"), centre=_centre(), params=prm)
    with pytest.raises(ValueError, match=r"^horizon must be > 0, got -2\.0$"):
        plan(np.zeros(2), np.zeros(2), t0=0.0, centre=_centre(), params=prm,
             horizon=np.float64(-2.0))
