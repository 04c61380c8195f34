"""Tests of planner.baselines.olfati_saber: the functions of Algorithm 1 in closed form and
the pair equilibrium."""

from __future__ import annotations

import numpy as np

from planner.baselines import OlfatiSaber
from planner.baselines.olfati_saber import bump, phi, phi_alpha, sigma_grad, sigma_norm
from tests.planner.baselines.test_controllers import R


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
