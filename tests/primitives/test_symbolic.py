"""The derivations themselves: identities that must hold exactly, and kernels vs SymPy.

Kernels are checked against ``expr.subs(...).evalf()`` at random points, independently of
``lambdify``.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp
from hypothesis import given

from primitives import kernels, symbolic
from tests.primitives.test_strategies import reals

DERIVATIONS = [symbolic.unconstrained_arc, symbolic.cubic_bvp, symbolic.cubic_bvp_weights,
               symbolic.coast, symbolic.fixed_position_free_velocity,
               symbolic.free_position_fixed_velocity,
               symbolic.tracking_entry, symbolic.terminal_touch, symbolic.tracking_arc,
               symbolic.slack_arc, symbolic.saturated_arc, symbolic.speed_limit_arc,
               symbolic.quintic_hermite, symbolic.tangency, symbolic.theorem_1]


@pytest.mark.parametrize("fn", DERIVATIONS, ids=lambda f: f.__name__)
def test_derivations_are_cached_records(fn):
    d = fn()
    assert fn() is d
    assert isinstance(d, symbolic.Derivation) and d.name and d.result
    with pytest.raises(TypeError):
        d.result["x"] = 1  # read-only mapping
    for expr in d.result.values():
        assert not any(isinstance(a, sp.Float) for a in sp.preorder_traversal(expr)), \
            "derivations use Rational, not floats"


def test_theorem_1_reduces_exactly():
    d = symbolic.theorem_1()
    assert sp.simplify(d["residual"]) == 0
    du = d.symbols["u_plus"] - d.symbols["u_minus"]
    assert sp.expand(d["reduced"].lhs - du.dot(du)) == 0


def test_tangency_matches_the_paper():
    d = symbolic.tangency()
    assert d.steps["dNdt_minus_paper"] == sp.zeros(2, 1)
    assert d.steps["dNdx_minus_paper"] == sp.zeros(2, 4)


def test_tracking_arc_identities():
    d = symbolic.tracking_arc()
    r = d.steps["normal_part_residual"]
    s, D = d.symbols["s_value"], d.symbols["D"]
    assert sp.expand(r.subs(s[0], sp.sqrt(D**2 - s[1] ** 2))) == 0
    assert d["control_held"] == d.symbols["rddot"]


def test_coast_is_zero_control():
    d = symbolic.coast()
    assert d["control"] == 0 and d["energy"] == 0


def test_slack_arc_identities():
    d = symbolic.slack_arc()
    assert all(sp.simplify(r) == 0 for r in d.steps["ode_residual"])
    assert sp.simplify(d.steps["second_derivative_residual"]) == sp.zeros(4, 1)
    assert d.steps["particular_residual"] == 0
    alpha = d.symbols["alpha"]
    beta = d.result["beta"]
    # characteristic roots are beta * (+-1 +- i), beta = (alpha/4)^(1/4)
    for root in d.steps["characteristic_roots"]:
        z = complex(root.subs(alpha, 3).evalf())
        b = float(beta.subs(alpha, 3).evalf())
        assert abs(abs(z.real) - b) < 1e-12 and abs(abs(z.imag) - b) < 1e-12
    # The paper's cost 1/2 (|u|^2 + alpha eta^2) with eta^2 = g gives u'' = -alpha s.
    H = d.steps["hamiltonian"]
    assert sp.diff(H, d.symbols["u"]).subs(d.symbols["u"], 0) == d.symbols["lambda_v"]


def test_exp_trig_antiderivative():
    x, k, m, F = symbolic._exp_trig_antiderivative()
    assert sp.simplify(sp.diff(F["cos"], x) - sp.exp(k * x) * sp.cos(m * x)) == 0
    assert sp.simplify(sp.diff(F["sin"], x) - sp.exp(k * x) * sp.sin(m * x)) == 0


def test_saturated_and_speed_limit():
    d = symbolic.saturated_arc()
    assert all(c == 0 for c in d.steps["antiderivative_checks"])
    s = symbolic.speed_limit_arc()
    assert s.steps["perpendicularity"] == 0


def _evalf(expr, vals):
    return float(expr.subs(vals).evalf(30))


@given(reals(0.05, 4.0), reals(-3, 3), reals(-3, 3))
def test_cubic_bvp_kernels_match_sympy(T, dp, dv):
    d = symbolic.cubic_bvp()
    s = d.symbols
    vals = {s["T"]: T, s["dp"]: dp, s["dv"]: dv}
    a, b = kernels.cubic_bvp()(T, dp, dv)
    a2, b2 = kernels.cubic_bvp_scalar()(T, dp, dv)
    for got in ((a, b), (a2, b2)):
        assert got[0] == pytest.approx(_evalf(d["a"], vals), rel=1e-11, abs=1e-11)
        assert got[1] == pytest.approx(_evalf(d["b"], vals), rel=1e-11, abs=1e-11)
    e = kernels.cubic_energy()(T, a, b)
    u = symbolic.unconstrained_arc()
    su = u.symbols
    assert e == pytest.approx(_evalf(u["energy"], {su["T"]: T, su["a"]: a, su["b"]: b}),
                              rel=1e-10, abs=1e-12)


@given(reals(0.05, 4.0), reals(-3, 3), reals(0.1, 5.0), reals(0.1, 3.0))
def test_terminal_and_free_end_kernels_match_sympy(T, w, wn_extra, D):
    d = symbolic.terminal_touch()
    s = d.symbols
    Wn = abs(w) + wn_extra
    vals = {s["T"]: T, s["W"]: w, s["Wn"]: Wn, s["D"]: D}
    got = kernels.terminal_touch()(T, w, Wn, D)
    for name, g in zip(("a", "b", "offset", "multiplier"), got, strict=True):
        assert g == pytest.approx(_evalf(d[name], vals), rel=1e-10, abs=1e-10)
    f = symbolic.fixed_position_free_velocity()
    a, b = kernels.fixed_position_free_velocity()(T, w)
    assert a == pytest.approx(_evalf(f["a"], {f.symbols["T"]: T, f.symbols["dp"]: w}), rel=1e-11)
    assert b == pytest.approx(_evalf(f["b"], {f.symbols["T"]: T, f.symbols["dp"]: w}), rel=1e-11)


@given(reals(0.1, 3.0), reals(0.05, 6.0), reals(0.0, 1.0))
def test_slack_kernels_match_sympy(beta, h, frac):
    d = symbolic.slack_arc()
    s = d.symbols
    sigma = frac * h
    vals = {s["beta"]: beta, s["h"]: h, s["sigma"]: sigma}
    B = kernels.slack_basis()(beta, h, sigma)
    M0, Mh, G, G2 = kernels.slack_boundary()(beta, h)
    for i, j in [(0, 0), (1, 2), (2, 3), (3, 1)]:
        assert B[i, j] == pytest.approx(_evalf(d["derivatives"][i, j], vals), rel=1e-9, abs=1e-12)
        assert Mh[i, j] == pytest.approx(_evalf(d["Mh"][i, j], vals), rel=1e-9, abs=1e-12)
        assert G[i, j] == pytest.approx(_evalf(d["gram"][i, j], vals), rel=1e-8, abs=1e-12)
        assert G2[i, j] == pytest.approx(_evalf(d["gram2"][i, j], vals), rel=1e-8, abs=1e-11)


@given(reals(-5.0, 5.0), reals(0.01, 3.0))
def test_saturated_kernels_match_sympy(x, h):
    d = symbolic.saturated_arc()
    vals = {d.symbols["x"]: x, d.symbols["h"]: h}
    got = kernels.saturated_integrals()(x, h)
    names = ("velocity_along", "velocity_across", "position_along", "position_across")
    for name, g in zip(names, got, strict=True):
        assert float(g) == pytest.approx(_evalf(d[name], vals), rel=1e-10, abs=1e-12)


def test_gram_against_quadrature():
    from scipy.integrate import quad

    beta, h = 0.8, 2.5
    _, _, G, G2 = kernels.slack_boundary()(beta, h)
    B = kernels.slack_basis()
    for j in range(4):
        for k in range(4):
            want = quad(lambda s, j=j, k=k: B(beta, h, s)[0, j] * B(beta, h, s)[0, k], 0, h)[0]
            want2 = quad(lambda s, j=j, k=k: B(beta, h, s)[2, j] * B(beta, h, s)[2, k], 0, h)[0]
            assert G[j, k] == pytest.approx(want, rel=1e-10, abs=1e-13)
            assert G2[j, k] == pytest.approx(want2, rel=1e-10, abs=1e-13)


def test_polynomial_weights_rejects_nonlinear():
    with pytest.raises(ValueError, match="not linear"):
        symbolic.polynomial_weights(symbolic.cubic_bvp(), "energy", "T", ("dp", "dv"))


def test_generated_numpy_kernel_broadcasts():
    T = np.array([1.0, 2.0])[:, None]
    a, b = kernels.cubic_bvp()(T, np.ones((2, 3)), np.zeros((2, 3)))
    assert a.shape == (2, 3) and b.shape == (2, 3)
