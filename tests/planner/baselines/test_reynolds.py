"""Tests of planner.baselines.reynolds: the two-boid closed form and the prioritised
allocation."""

from __future__ import annotations

import numpy as np

from planner.baselines import Reynolds
from tests.planner.baselines.test_controllers import R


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
