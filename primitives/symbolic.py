"""SymPy derivations of the optimal arcs and their junction conditions.

This is the one module of the library that imports SymPy at run time. Every closed form the
numeric code uses is derived here from the Hamiltonian of the paper's Problem 1, and the
numeric kernels in :mod:`primitives.kernels` are generated from these expressions with
``lambdify(cse=True)`` -- never typed in a second time.

Each derivation is a cached function without arguments that returns a :class:`Derivation`:
a read-only record of the symbols, the intermediate equations (costate equations,
stationarity, boundary conditions) and the closed-form result, ready to be displayed in a
notebook. The unconstrained dynamics decouple by spatial axis, so the per-axis derivations
use scalar symbols and hold for any spatial dimension.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cache
from types import MappingProxyType
from typing import Any

import sympy as sp

__all__ = [
    "Derivation",
    "generate",
    "polynomial_weights",
    "unconstrained_arc",
    "cubic_bvp",
    "cubic_bvp_weights",
    "fixed_position_free_velocity",
    "free_position_fixed_velocity",
    "tracking_entry",
    "terminal_touch",
    "coast",
    "quintic_hermite",
    "tracking_arc",
    "slack_arc",
    "saturated_arc",
    "speed_limit_arc",
    "tangency",
    "theorem_1",
]


@dataclass(frozen=True)
class Derivation:
    """A derivation: named symbols, named intermediate equations, named results.

    Attributes
    ----------
    name : str
        What is derived.
    symbols : Mapping[str, sympy.Symbol]
    steps : Mapping[str, sympy.Basic]
        Intermediate equations in the order they are used.
    result : Mapping[str, sympy.Expr]
        The closed forms the numeric code is generated from.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.cubic_bvp()
    >>> d.name
    'two-point boundary value problem'
    >>> sorted(d.result), sorted(d.steps)[:3]
    (['a', 'b', 'energy'], ['boundary_conditions', 'solution'])
    >>> d["a"] == d.result["a"]
    True
    """

    name: str
    symbols: MappingProxyType
    steps: MappingProxyType
    result: MappingProxyType
    notes: str = field(default="")

    def __getitem__(self, key: str) -> sp.Basic:
        return self.result[key]


def _derivation(name, symbols, steps, result, notes="") -> Derivation:
    return Derivation(name, MappingProxyType(dict(symbols)), MappingProxyType(dict(steps)),
                      MappingProxyType(dict(result)), notes)


@cache
def unconstrained_arc() -> Derivation:
    """Pontryagin analysis of an arc on which no constraint is active (one spatial axis).

    ``H = u**2/2 + lam_p*v + lam_v*u``. The costate equations give a constant ``lam_p`` and
    an affine ``lam_v``; stationarity ``dH/du = 0`` gives ``u = -lam_v``, i.e. the control is
    affine in time, ``u = b + a*tau`` with ``tau = t - t0``, and the position is a cubic.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.unconstrained_arc()
    >>> d.name
    'unconstrained arc'
    >>> sorted(d.result)
    ['control', 'energy', 'jerk', 'position', 'velocity']
    >>> d["control"]
    a*tau + b
    """
    t, t0 = sp.symbols("t t_0", real=True)
    tau = sp.Symbol("tau", nonnegative=True)
    p, v, u, lp, lv = sp.symbols("p v u lambda_p lambda_v", real=True)
    p0, v0, a, b = sp.symbols("p_0 v_0 a b", real=True)
    lam_p, lam_v = sp.Function("lambda_p", real=True), sp.Function("lambda_v", real=True)

    H = u**2 / 2 + lp * v + lv * u
    costate = [sp.Eq(lam_p(tau).diff(tau), -sp.diff(H, p)),
               sp.Eq(lam_v(tau).diff(tau), -sp.diff(H, v).subs(lp, lam_p(tau)))]
    stationarity = sp.Eq(sp.diff(H, u), 0)
    u_of_lv = sp.solve(stationarity, u)[0]
    # lam_p(0) = a and lam_v(0) = -b name the integration constants so that u = b + a tau.
    sol = sp.dsolve(costate, [lam_p(tau), lam_v(tau)], ics={lam_p(0): a, lam_v(0): -b})
    lv_sol = next(s.rhs for s in sol if s.lhs == lam_v(tau))
    u_tau = sp.expand(u_of_lv.subs(lv, lv_sol))
    v_tau = v0 + sp.integrate(u_tau, (tau, 0, tau))
    p_tau = p0 + sp.integrate(v_tau, (tau, 0, tau))
    T = sp.Symbol("T", positive=True)
    energy = sp.integrate(u_tau**2, (tau, 0, T)) / 2
    return _derivation(
        "unconstrained arc",
        {"t": t, "t0": t0, "tau": tau, "p0": p0, "v0": v0, "a": a, "b": b, "T": T,
         "p": p, "v": v, "u": u, "lambda_p": lp, "lambda_v": lv},
        {"hamiltonian": H, "costate": costate, "stationarity": stationarity,
         "costate_solution": sol},
        {"control": u_tau, "velocity": sp.expand(v_tau), "position": sp.expand(p_tau),
         "jerk": sp.diff(u_tau, tau), "energy": sp.expand(energy)},
        notes="u = -lambda_v; lambda_p constant; the coast u = 0 is the case a = b = 0.",
    )


@cache
def cubic_bvp() -> Derivation:
    """Fixed-time two-point boundary value problem of the unconstrained arc (one axis).

    Given ``p(t0) = p0, v(t0) = v0, p(t0 + T) = p1, v(t0 + T) = v1``, solve the linear
    equations for ``(a, b)``; the result is written in the offsets
    ``dp = p1 - p0 - v0*T`` (position error of coasting) and ``dv = v1 - v0``.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.cubic_bvp()
    >>> d.name
    'two-point boundary value problem'
    >>> sorted(d.result)
    ['a', 'b', 'energy']
    >>> d["a"]
    6*(T*dv - 2*dp)/T**3
    >>> d["b"]
    2*(-T*dv + 3*dp)/T**2
    """
    arc = unconstrained_arc()
    s = arc.symbols
    tau, T, a, b, p0, v0 = s["tau"], s["T"], s["a"], s["b"], s["p0"], s["v0"]
    p1, v1, dp, dv = sp.symbols("p_1 v_1 dp dv", real=True)
    conds = [sp.Eq(arc["position"].subs(tau, T), p1), sp.Eq(arc["velocity"].subs(tau, T), v1)]
    sol = sp.solve(conds, [a, b], dict=True)[0]
    subs_offsets = {p1: dp + p0 + v0 * T, v1: dv + v0}
    a_sol = sp.simplify(sol[a].subs(subs_offsets))
    b_sol = sp.simplify(sol[b].subs(subs_offsets))
    energy = sp.factor(arc["energy"].subs({a: a_sol, b: b_sol}))
    return _derivation(
        "two-point boundary value problem",
        {**s, "p1": p1, "v1": v1, "dp": dp, "dv": dv},
        {"boundary_conditions": conds, "solution": sol},
        {"a": a_sol, "b": b_sol, "energy": energy},
        notes="energy = (1/2) * integral of u**2 over [t0, t0 + T], per axis; sum over axes.",
    )


@cache
def cubic_bvp_weights() -> Derivation:
    """The two-point BVP as weights in ``T`` alone on the offsets ``dp``, ``dv``.

    :func:`cubic_bvp` is linear in the offsets and its energy is a quadratic form in them::

        a = a_dp(T) dp + a_dv(T) dv,   b = b_dp(T) dp + b_dv(T) dv,
        energy = energy_dp_dp(T) dp**2 + energy_dp_dv(T) dp dv + energy_dv_dv(T) dv**2.

    The linear weights are read off with ``linear_eq_to_matrix``, the quadratic ones as the
    coefficients of the energy as a homogeneous polynomial of degree 2 in ``(dp, dv)``. No
    weight depends on the axis, so in ``d`` dimensions the summed energy is
    ``energy_dp_dp |dp|**2 + energy_dp_dv dp.dv + energy_dv_dv |dv|**2``: a whole flock needs
    the seven weights once per boid (not per axis) and three dot products.
    ``*_residual`` (each form minus the :func:`cubic_bvp` result) are zero.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.cubic_bvp_weights()
    >>> d.name
    'two-point boundary value problem: weights on the offsets'
    >>> sorted(d.result)
    ['a_dp', 'a_dv', 'b_dp', 'b_dv', 'energy_dp_dp', 'energy_dp_dv', 'energy_dv_dv']
    >>> d["a_dp"], d["a_dv"]
    (-12/T**3, 6/T**2)
    """
    bvp = cubic_bvp()
    s = bvp.symbols
    dp, dv = s["dp"], s["dv"]
    K, rest = sp.linear_eq_to_matrix([bvp["a"], bvp["b"]], [dp, dv])
    if rest != sp.zeros(2, 1):
        raise ArithmeticError(f"a, b are not homogeneous in (dp, dv): {rest}")
    K = K.applyfunc(sp.factor)
    form = sp.Poly(bvp["energy"], dp, dv)
    if not (form.is_homogeneous and form.total_degree() == 2):
        raise ArithmeticError("the energy is not a quadratic form in (dp, dv)")
    q = {name: sp.factor(form.coeff_monomial(m)) for name, m in
         (("energy_dp_dp", dp**2), ("energy_dp_dv", dp * dv), ("energy_dv_dv", dv**2))}
    x = sp.Matrix([dp, dv])
    linear = K * x
    quadratic = q["energy_dp_dp"] * dp**2 + q["energy_dp_dv"] * dp * dv \
        + q["energy_dv_dv"] * dv**2
    residual = {"a_residual": sp.simplify(linear[0] - bvp["a"]),
                "b_residual": sp.simplify(linear[1] - bvp["b"]),
                "energy_residual": sp.simplify(quadratic - bvp["energy"])}
    return _derivation(
        "two-point boundary value problem: weights on the offsets",
        s,
        {"linear_map": sp.Eq(sp.Matrix([s["a"], s["b"]]), sp.MatMul(K, x, evaluate=False)),
         "quadratic_form": sp.Eq(sp.Symbol("energy"), quadratic), **residual},
        {"a_dp": K[0, 0], "a_dv": K[0, 1], "b_dp": K[1, 0], "b_dv": K[1, 1], **q},
        notes="Summed over axes: energy = energy_dp_dp |dp|^2 + energy_dp_dv dp.dv "
              "+ energy_dv_dv |dv|^2.",
    )


@cache
def fixed_position_free_velocity() -> Derivation:
    """Unconstrained arc to a fixed terminal position with a free terminal velocity (one axis).

    Transversality for a free ``v(t0 + T)`` is ``lambda_v(t0 + T) = 0``, i.e. ``u = 0`` at the
    end: ``b + a*T = 0``. With ``p(t0 + T) = p1`` and ``dp = p1 - p0 - v0*T`` this gives
    ``a = -3*dp/T**3``, ``b = 3*dp/T**2``.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.fixed_position_free_velocity()
    >>> d.name
    'fixed terminal position, free terminal velocity'
    >>> sorted(d.result)
    ['a', 'b', 'energy']
    >>> d["a"], d["b"]
    (-3*dp/T**3, 3*dp/T**2)
    """
    arc = unconstrained_arc()
    s = arc.symbols
    tau, T, a, b, p0, v0 = s["tau"], s["T"], s["a"], s["b"], s["p0"], s["v0"]
    p1, dp = sp.symbols("p_1 dp", real=True)
    conds = [sp.Eq(arc["control"].subs(tau, T), 0), sp.Eq(arc["position"].subs(tau, T), p1)]
    sol = sp.solve(conds, [a, b], dict=True)[0]
    a_sol = sp.factor(sol[a].subs(p1, dp + p0 + v0 * T))
    b_sol = sp.factor(sol[b].subs(p1, dp + p0 + v0 * T))
    energy = sp.factor(arc["energy"].subs({a: a_sol, b: b_sol}))
    return _derivation(
        "fixed terminal position, free terminal velocity",
        {**s, "p1": p1, "dp": dp},
        {"transversality": sp.Eq(s["lambda_v"], 0), "boundary_conditions": conds,
         "solution": sol},
        {"a": a_sol, "b": b_sol, "energy": energy},
        notes="lambda_v(tf) = 0 gives u(tf) = 0; lambda_p = a is the constant position costate.",
    )


@cache
def free_position_fixed_velocity() -> Derivation:
    """Unconstrained arc to a fixed terminal velocity with a free terminal position (one axis).

    Transversality for a free ``p(t0 + T)`` is ``lambda_p = 0`` (it is constant), so ``a = 0``
    and the control is the constant ``b = dv/T`` with ``dv = v1 - v0``.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.free_position_fixed_velocity()
    >>> d.name
    'free terminal position, fixed terminal velocity'
    >>> sorted(d.result)
    ['a', 'b', 'energy']
    >>> d["a"], d["b"]
    (0, dv/T)
    """
    arc = unconstrained_arc()
    s = arc.symbols
    tau, T, a, b, v0 = s["tau"], s["T"], s["a"], s["b"], s["v0"]
    v1, dv = sp.symbols("v_1 dv", real=True)
    conds = [sp.Eq(a, 0), sp.Eq(arc["velocity"].subs(tau, T), v1)]
    sol = sp.solve(conds, [a, b], dict=True)[0]
    a_sol = sp.factor(sol[a])
    b_sol = sp.factor(sol[b].subs(v1, dv + v0))
    energy = sp.factor(arc["energy"].subs({a: a_sol, b: b_sol}))
    return _derivation(
        "free terminal position, fixed terminal velocity",
        {**s, "v1": v1, "dv": dv},
        {"transversality": sp.Eq(s["lambda_p"], 0), "boundary_conditions": conds,
         "solution": sol},
        {"a": a_sol, "b": b_sol, "energy": energy},
        notes="lambda_p(tf) = 0 and lambda_p is constant, so a = 0: constant control.",
    )


@cache
def tracking_entry() -> Derivation:
    """Cubic entry into a tracking arc of the reference ``r`` at ``t1 = t0 + T`` (one axis).

    The entry conditions are those of Theorem 1: ``v(t1) = r'(t1)``, ``u(t1) = r''(t1)``
    (control continuity) and ``p(t1) = r(t1) + s`` with ``|s| = D``. The first two fix the
    cubic's ``(a, b)``; the position then gives the offset ``s = q(T)``,

        q(T) = p0 + v0*T - r(t1) + (2*T/3)*(r'(t1) - v0) - (T**2/6)*r''(t1),

    so the junction time solves the one scalar equation ``|q(T)|**2 = D**2`` (summed over
    axes). ``r`` is the neighbourhood centre for task tracking and a neighbour's predicted
    position for safety tracking (then ``D = 2R``). The symbols ``r, r', r''`` stand for the
    values at ``t1``; when ``r`` is polynomial, ``q`` is a polynomial in ``T``.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.tracking_entry()
    >>> d.name
    'cubic entry into a tracking arc'
    >>> sorted(d.result)
    ['a', 'b', 'energy', 'offset']
    """
    arc = unconstrained_arc()
    s = arc.symbols
    tau, T, a, b, p0, v0 = s["tau"], s["T"], s["a"], s["b"], s["p0"], s["v0"]
    r0, r1, r2 = sp.symbols("r rdot rddot", real=True)
    conds = [sp.Eq(arc["velocity"].subs(tau, T), r1), sp.Eq(arc["control"].subs(tau, T), r2)]
    sol = sp.solve(conds, [a, b], dict=True)[0]
    offset = sp.expand(arc["position"].subs(tau, T).subs(sol) - r0)
    design = p0 + v0 * T - r0 + sp.Rational(2, 3) * T * (r1 - v0) - T**2 / 6 * r2
    energy = sp.factor(arc["energy"].subs(sol))
    return _derivation(
        "cubic entry into a tracking arc",
        {**s, "r": r0, "dr": r1, "ddr": r2},
        {"entry_conditions": conds, "solution": sol,
         "design_offset": design, "offset_minus_design": sp.expand(offset - design)},
        {"a": sp.factor(sol[a]), "b": sp.factor(sol[b]), "offset": offset, "energy": energy},
        notes="Junction equation: sum over axes of offset**2 equals D**2. The tangency "
              "condition s.s' = 0 holds automatically since s' = v - r' = 0 at entry.",
    )


@cache
def terminal_touch() -> Derivation:
    """Free-terminal-state arc that ends on the sphere ``|p(tf) - c_f| = D`` (one axis).

    Transversality with the multiplier ``nu`` of the terminal constraint
    ``psi = |p(tf) - c_f|**2 - D**2 <= 0``: ``lambda_v(tf) = 0`` (so ``u(tf) = 0``) and
    ``lambda_p(tf) = nu * dpsi/dp = 2*nu*s`` with ``s = p(tf) - c_f``. Since ``lambda_p = a``,
    per axis ``s = W - a*T**3/3 = W - (2*nu*T**3/3)*s``, so ``s = W/(1 + 2*nu*T**3/3)`` is
    parallel to the coasting offset ``W = p0 + v0*T - c_f``; ``|s| = D`` then fixes
    ``nu = 3*(|W| - D)/(2*D*T**3)`` and ``a = 3*(|W| - D)*W/(|W|*T**3)``. ``nu >= 0`` (the
    sign a minimum needs for an upper bound ``psi <= 0``) exactly when ``|W| >= D``: the
    coast would end outside. For a lower bound (safety, ``|s| >= 2R``) the multiplier of
    ``-psi <= 0`` is ``-nu``, which is ``>= 0`` exactly when ``|W| <= 2R``; the same closed
    form serves both. ``Wn`` stands for ``|W|``, which makes the result hold in any dimension.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.terminal_touch()
    >>> d.name
    'terminal touch of a sphere at the end of the horizon'
    >>> sorted(d.result)
    ['a', 'b', 'energy', 'multiplier', 'offset']
    >>> d["multiplier"]
    -3*(D - W_n)/(2*D*T**3)
    """
    arc = unconstrained_arc()
    s = arc.symbols
    tau, T, a, b, p0, v0 = s["tau"], s["T"], s["a"], s["b"], s["p0"], s["v0"]
    nu = sp.Symbol("nu", real=True)
    cf, sk, W = sp.symbols("c_f s W", real=True)
    Wn, D = sp.symbols("W_n D", positive=True)
    transversality = [sp.Eq(arc["control"].subs(tau, T), 0), sp.Eq(a, 2 * nu * sk)]
    b_sol = sp.solve(transversality[0], b)[0]
    end = sp.expand(arc["position"].subs(tau, T).subs(b, b_sol) - cf)  # = s
    coast = p0 + v0 * T - cf
    s_eq = sp.Eq(sk, end.subs(a, 2 * nu * sk))
    s_sol = sp.solve(s_eq, sk)[0]
    s_of_W = sp.factor(s_sol.subs(p0, W - v0 * T + cf))
    # |s| = D with s = W / k (k independent of the axis) gives |W| / k = D.
    k = sp.factor(W / s_of_W)
    nu_sol = sp.solve(sp.Eq(Wn / k, D), nu)[0]
    a_sol = sp.factor((2 * nu * s_of_W).subs(nu, nu_sol))
    b_fin = sp.factor(b_sol.subs(a, a_sol))
    energy = sp.factor(arc["energy"].subs({a: a_sol, b: b_fin}))
    return _derivation(
        "terminal touch of a sphere at the end of the horizon",
        {**s, "nu": nu, "c_f": cf, "s": sk, "W": W, "Wn": Wn, "D": D},
        {"transversality": transversality, "coasting_offset": coast,
         "end_offset": end, "offset_equation": s_eq, "offset_of_W": s_of_W,
         "norm_condition": sp.Eq(Wn / k, D)},
        {"multiplier": sp.factor(nu_sol), "a": a_sol, "b": b_fin,
         "offset": sp.factor(s_of_W.subs(nu, nu_sol)), "energy": energy},
        notes="Per axis with W the axis component of the coasting offset and Wn = |W|; "
              "energy sums over axes to 3*(|W| - D)**2/(2*T**3).",
    )


@cache
def coast() -> Derivation:
    """The coast ``u = 0``: the unconstrained arc with a free terminal state (one axis).

    Problem 1 has no terminal cost, so ``lambda(tf) = 0``: ``lambda_p = a = 0`` and
    ``lambda_v(tf) = -(b + a*T) = 0``, hence ``a = b = 0`` and ``u = 0`` on the whole arc.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.coast()
    >>> d.name
    'coast (free terminal state)'
    >>> sorted(d.result)
    ['control', 'energy', 'position', 'velocity']
    >>> d["position"]
    p_0 + tau*v_0
    """
    arc = unconstrained_arc()
    s = arc.symbols
    tau, T, a, b = s["tau"], s["T"], s["a"], s["b"]
    conds = [sp.Eq(a, 0), sp.Eq(-arc["control"].subs(tau, T), 0)]
    sol = sp.solve(conds, [a, b], dict=True)[0]
    return _derivation(
        "coast (free terminal state)",
        s,
        {"transversality": conds, "solution": sol},
        {"control": arc["control"].subs(sol), "velocity": arc["velocity"].subs(sol),
         "position": arc["position"].subs(sol), "energy": arc["energy"].subs(sol)},
        notes="A final unconstrained arc of Problem 1 is a coast.",
    )


@cache
def quintic_hermite() -> Derivation:
    """The quintic matching position, velocity and control at both ends of a piece (one axis).

    Not an arc of Problem 1: the interpolant with which a motion that is not polynomial (the
    exponential penalty arc) is recorded as polynomial pieces, so that exact distance and
    energy checks along the recorded motion stay root-finding problems. With
    ``x(tau) = p0 + v0 tau + u0 tau**2 / 2 + c3 tau**3 + c4 tau**4 + c5 tau**5`` the three
    end conditions at ``tau = h`` are linear in ``(c3, c4, c5)``.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.quintic_hermite()
    >>> d.name
    'quintic Hermite interpolant'
    >>> sorted(d.result)
    ['c3', 'c4', 'c5', 'position']
    """
    tau, h = sp.symbols("tau h", real=True, positive=True)
    p0, v0, u0, p1, v1, u1 = sp.symbols("p_0 v_0 u_0 p_1 v_1 u_1", real=True)
    c3, c4, c5 = sp.symbols("c_3 c_4 c_5", real=True)
    x = p0 + v0 * tau + u0 * tau**2 / 2 + c3 * tau**3 + c4 * tau**4 + c5 * tau**5
    conds = [sp.Eq(x.subs(tau, h), p1), sp.Eq(sp.diff(x, tau).subs(tau, h), v1),
             sp.Eq(sp.diff(x, tau, 2).subs(tau, h), u1)]
    sol = sp.solve(conds, [c3, c4, c5], dict=True)[0]
    return _derivation(
        "quintic Hermite interpolant",
        {"tau": tau, "h": h, "p0": p0, "v0": v0, "u0": u0, "p1": p1, "v1": v1, "u1": u1,
         "c3": c3, "c4": c4, "c5": c5},
        {"position": x, "end_conditions": conds},
        {"c3": sp.factor(sol[c3]), "c4": sp.factor(sol[c4]), "c5": sp.factor(sol[c5]),
         "position": x.subs(sol)},
        notes="Local coefficients of one piece; the first three are p0, v0 and u0 / 2.",
    )


def _vec(name: str, d: int = 2) -> sp.Matrix:
    return sp.Matrix(sp.symbols(f"{name}_1:{d + 1}", real=True))


@cache
def tracking_arc() -> Derivation:
    """Boundary arcs of ``|s| = D`` with ``s = p_i - r`` (2-D vector symbols).

    Differentiating ``s.s = D**2`` twice gives ``s.s' = 0`` and ``s''.s + s'.s' = 0``.
    The general boundary arc has ``s'' = -(|s'|**2/D**2) s + w`` with ``w.s = 0`` (the
    tangential part, fixed by the optimality conditions on the arc), so
    ``u_i = r'' - (|s'|**2/D**2) s + w``. The tracking arcs hold ``s`` fixed (entered with
    zero relative velocity, ``s' = 0``, and ``w = 0``): then ``s'' = 0`` and ``u_i = r''``
    -- ``c_i''`` on the task arc, ``u_j`` on the safety arc (``r = p_j``, ``D = 2R``).
    The identities use 2-D symbols but only dot products, so they hold in any dimension.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.tracking_arc()
    >>> d.name
    'tracking arcs of |s| = D'
    >>> sorted(d.result)
    ['control_general', 'control_held']
    """
    t = sp.Symbol("t", real=True)
    D = sp.Symbol("D", positive=True)
    s = sp.Matrix([sp.Function(f"s_{k}", real=True)(t) for k in (1, 2)])
    r2 = _vec("rddot")
    first = sp.expand((s.dot(s)).diff(t) / 2)
    second = sp.expand((s.dot(s)).diff(t, 2) / 2)
    sd = s.diff(t)
    w = _vec("w")
    s_dd_general = -(sd.dot(sd) / D**2) * s + w
    # At one instant: values of s, s' as symbols. s''.s + s'.s' with the general s'' and
    # w.s = 0 factors as |s'|**2 (D**2 - |s|**2)/D**2, zero on the circle.
    sv, sdv = _vec("s"), _vec("sdot")
    inst = {s[k]: sv[k] for k in range(2)}
    inst_d = {sd[k]: sdv[k] for k in range(2)}
    normal_residual = sp.factor(
        (s_dd_general.dot(s) + sd.dot(sd) - w.dot(s)).subs(inst_d).subs(inst))
    u_general = r2 + s_dd_general
    u_held = r2 + sv.diff(t, 2)  # s held at the constant value sv: s'' = 0
    return _derivation(
        "tracking arcs of |s| = D",
        {"t": t, "D": D, "s": s, "rddot": r2, "w": w, "s_value": sv, "sdot_value": sdv},
        {"constraint": sp.Eq(s.dot(s), D**2), "first_derivative": sp.Eq(first, 0),
         "second_derivative": sp.Eq(second, 0), "normal_part_residual": normal_residual},
        {"control_general": u_general, "control_held": u_held},
    )


def _exp_trig_antiderivative():
    """``int exp(k x) cos(m x) dx`` and ``... sin(m x)`` by the ansatz ``exp(k x)(P cos + Q sin)``.

    Much cheaper than ``sympy.integrate`` and checked by differentiation in the tests.
    """
    x, k = sp.symbols("x k", real=True)
    m = sp.Symbol("m", positive=True)
    P, Q = sp.symbols("P Q")
    F = sp.exp(k * x) * (P * sp.cos(m * x) + Q * sp.sin(m * x))
    out = {}
    for kind, f in (("cos", sp.cos(m * x)), ("sin", sp.sin(m * x))):
        eq = sp.expand(sp.diff(F, x) * sp.exp(-k * x) - f)
        sol = sp.solve([eq.coeff(sp.cos(m * x)), eq.coeff(sp.sin(m * x))], [P, Q], dict=True)[0]
        out[kind] = F.subs(sol)
    return x, k, m, out


def _integral_exp_trig(kr, kind: str, mr, lo, hi):
    """``int_lo^hi exp(kr x) * trig(mr x) dx`` for ``kind`` in ``{"one", "cos", "sin"}``."""
    x, k, m, F = _exp_trig_antiderivative()
    if kind == "one":
        return hi - lo if kr == 0 else (sp.exp(kr * hi) - sp.exp(kr * lo)) / kr
    G = F[kind].subs({k: kr, m: mr})
    return G.subs(x, hi) - G.subs(x, lo)


@cache
def slack_arc() -> Derivation:
    """The penalty (slack) arc of the soft task constraint (per axis of ``s = p - c``).

    Problem 1's cost is ``1/2 int (|u|**2 + alpha*eta**2)`` with ``g <= eta**2``; where
    ``g > 0`` the least slack is ``eta**2 = g``, so the running cost is
    ``|u|**2/2 + (alpha/2)*(|s|**2 - D**2)``. Then ``lambda_p' = -alpha*s``,
    ``lambda_v' = -lambda_p``, ``u = -lambda_v``, hence ``u'' = -alpha*s`` and
    ``s'''' = -alpha*s - c''''``, whose characteristic roots ``r**4 = -alpha`` are
    ``beta*(+-1 +- i)`` with ``beta = (alpha/4)**(1/4)`` (:func:`primitives.slack.slack_beta`):
    the scaling of the penalty follows from the paper's cost.

    The homogeneous solution is written in the bounded basis (``sigma`` in ``[0, h]``)
    ``phi = [e^{-beta sigma} cos, e^{-beta sigma} sin, e^{beta(sigma-h)} cos,
    e^{beta(sigma-h)} sin](beta sigma)``, whose values stay in ``[-1, 1]``. For a polynomial
    centre the particular solution of ``p'''' + alpha p = alpha c`` is
    ``p_p = c - c''''/alpha + ...`` (checked for degree 7); for a centre of degree <= 3 it is
    ``c`` itself, the case the numeric arc supports. The exact energy uses the Gram matrices
    ``G[j,k] = int_0^h phi_j phi_k`` and ``G2`` of the second derivatives.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.slack_arc()
    >>> d.name
    'slack (penalty) arc of the soft task constraint'
    >>> sorted(d.result)
    ['M0', 'Mh', 'basis', 'beta', 'derivatives', 'gram', 'gram2', 'particular']
    >>> d["beta"]
    sqrt(2)*alpha**(1/4)/2
    """
    sig = sp.Symbol("sigma", nonnegative=True)
    h = sp.Symbol("h", positive=True)
    alpha = sp.Symbol("alpha", positive=True)
    beta = sp.Symbol("beta", positive=True)
    D = sp.Symbol("D", positive=True)
    s, p, u, v, lp, lv, c = sp.symbols("s p u v lambda_p lambda_v c", real=True)
    H = u**2 / 2 + alpha / 2 * ((p - c) ** 2 - D**2) + lp * v + lv * u
    costate_p = sp.Eq(sp.Symbol("lambdadot_p"), sp.factor(-sp.diff(H, p)).subs(p - c, s))
    r = sp.Symbol("r")
    char_roots = sp.solve(sp.Eq(r**4, -alpha), r)
    beta_of_alpha = (alpha / 4) ** sp.Rational(1, 4)
    x = beta * sig
    basis = [sp.exp(-x) * sp.cos(x), sp.exp(-x) * sp.sin(x),
             sp.exp(beta * (sig - h)) * sp.cos(x), sp.exp(beta * (sig - h)) * sp.sin(x)]
    ode_residual = [sp.expand(sp.diff(f, sig, 4) + 4 * beta**4 * f) for f in basis]
    ders = [[sp.diff(f, sig, n) for f in basis] for n in range(4)]
    M0 = sp.Matrix([[d.subs(sig, 0) for d in row] for row in ders])
    Mh = sp.Matrix([[d.subs(sig, h) for d in row] for row in ders])
    rates = [-beta, -beta, beta, beta]
    shifts = [0, 0, -beta * h, -beta * h]
    trig = ["cos", "sin", "cos", "sin"]

    def pair_integral(j, k):
        pre = sp.exp(shifts[j] + shifts[k])
        kr = rates[j] + rates[k]
        if trig[j] == trig[k]:
            sign = 1 if trig[j] == "cos" else -1
            val = (_integral_exp_trig(kr, "one", 0, 0, h)
                   + sign * _integral_exp_trig(kr, "cos", 2 * beta, 0, h)) / 2
        else:
            val = _integral_exp_trig(kr, "sin", 2 * beta, 0, h) / 2
        return pre * val

    G = sp.Matrix(4, 4, lambda j, k: pair_integral(j, k))
    Pm = sp.Matrix([[0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, -1], [0, 0, 1, 0]])
    second = sp.Matrix(ders[2]) - 2 * beta**2 * Pm * sp.Matrix(basis)
    G2 = 4 * beta**4 * Pm * G * Pm.T
    cs = sp.symbols("c_0:8", real=True)
    cpoly = sum(ck * sig**k for k, ck in enumerate(cs))
    p_part = cpoly - sp.diff(cpoly, sig, 4) / alpha
    particular_residual = sp.expand(sp.diff(p_part, sig, 4) + alpha * p_part - alpha * cpoly)
    return _derivation(
        "slack (penalty) arc of the soft task constraint",
        {"sigma": sig, "h": h, "alpha": alpha, "beta": beta, "D": D, "s": s, "u": u,
         "lambda_p": lp, "lambda_v": lv, "c": c, "c_coeffs": cs},
        {"hamiltonian": H, "costate_p": costate_p,
         "costate_v": sp.Eq(sp.Symbol("lambdadot_v"), -sp.diff(H, v)),
         "stationarity": sp.Eq(u, sp.solve(sp.diff(H, u), u)[0]),
         "state_equation": sp.Eq(sp.Symbol("s''''"), -alpha * s - sp.Symbol("c''''")),
         "characteristic_roots": char_roots, "beta_of_alpha": sp.Eq(beta, beta_of_alpha),
         "ode_residual": ode_residual, "second_derivative_residual": second,
         "particular_residual": particular_residual},
        {"basis": sp.Matrix(basis), "derivatives": sp.Matrix(ders), "M0": M0, "Mh": Mh,
         "gram": G, "gram2": G2,
         "beta": beta_of_alpha, "particular": p_part},
        notes="Per axis p = sum_j K_j phi_j(sigma) + c(sigma) on a centre piece of degree "
              "<= 3, with M0 K = x(0) - (c, c', c'', c''')(0). Energy per axis: "
              "(K.G2.K + 2 K.[phi' c'' - phi c''']_0^h + int c''**2)/2 (by parts, c'''' = 0).",
    )


@cache
def saturated_arc() -> Derivation:
    """The control-saturated arc ``u = u_max w/|w|``, ``w = b + a*tau`` (vector, any d).

    Minimising ``|u|**2/2 + lambda_v.u`` over the ball ``|u| <= u_max`` gives
    ``u = -lambda_v`` inside and ``u = -u_max lambda_v/|lambda_v|`` when
    ``|lambda_v| > u_max``; on a state-unconstrained arc ``-lambda_v = b + a*tau``.
    Split ``b`` along and across ``a``: with ``x = tau + a.b/|a|**2``, ``h = |b_perp|/|a|``,
    ``w = a*x + b_perp`` and ``|w| = |a| sqrt(x**2 + h**2)``, so
    ``int w/|w| dtau = a_hat sqrt(x**2 + h**2) + e_perp h asinh(x/h)`` and once more
    ``a_hat (x sqrt(x**2+h**2) + h**2 asinh(x/h))/2 + e_perp h (x asinh(x/h) - sqrt(x**2+h**2))``.
    ``asinh(z) = log(z + sqrt(z**2 + 1))`` is the log form. The energy is ``u_max**2 T/2``.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.saturated_arc()
    >>> d.name
    'control-saturated arc'
    >>> sorted(d.result)
    ['energy', 'position_across', 'position_along', 'velocity_across', 'velocity_along']
    >>> d["energy"]
    T*u_max**2/2
    """
    x = sp.Symbol("x", real=True)
    h = sp.Symbol("h", positive=True)
    umax = sp.Symbol("u_max", positive=True)
    T = sp.Symbol("T", positive=True)
    R = sp.sqrt(x**2 + h**2)
    along = R
    across = h * sp.asinh(x / h)
    along2 = (x * R + h**2 * sp.asinh(x / h)) / 2
    across2 = h * (x * sp.asinh(x / h) - R)
    checks = [sp.simplify(sp.diff(along, x) - x / R), sp.simplify(sp.diff(across, x) - h / R),
              sp.simplify(sp.diff(along2, x) - along), sp.simplify(sp.diff(across2, x) - across)]
    lv = _vec("lambda_v")
    u_ball = -umax * lv / sp.sqrt(lv.dot(lv))
    return _derivation(
        "control-saturated arc",
        {"x": x, "h": h, "u_max": umax, "T": T, "lambda_v": lv},
        {"minimiser_on_sphere": u_ball, "antiderivative_checks": checks,
         "log_form": sp.Eq(sp.asinh(x / h), sp.log(x / h + sp.sqrt(x**2 / h**2 + 1)))},
        {"velocity_along": along, "velocity_across": across,
         "position_along": along2, "position_across": across2, "energy": umax**2 * T / 2},
        notes="dtau = dx; h*asinh(x/h) -> 0 as h -> 0 (b parallel to a: the control flips "
              "direction where w passes through 0).",
    )


@cache
def speed_limit_arc() -> Derivation:
    """The speed-limit arc ``|v| = v_max`` (2-D vector symbols; the result holds in any d).

    ``S = |v|**2 - v_max**2 = 0`` is a first-order state constraint (``S' = 2 v.u``). With
    ``H = |u|**2/2 + lambda_p.v + lambda_v.u + mu v.u``, stationarity gives
    ``u = -lambda_v - mu v``; ``v.u = 0`` fixes ``mu = -lambda_v.v/|v|**2``, so ``u`` is
    minus the part of ``lambda_v`` perpendicular to ``v``: turning at constant speed.
    The costates obey ``lambda_p' = 0``, ``lambda_v' = -lambda_p - mu u``.

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.speed_limit_arc()
    >>> d.name
    'speed-limit arc'
    >>> sorted(d.result)
    ['control', 'multiplier']
    """
    v, lv, lp, u = _vec("v"), _vec("lambda_v"), _vec("lambda_p"), _vec("u")
    mu = sp.Symbol("mu", real=True)
    vmax = sp.Symbol("v_max", positive=True)
    H = u.dot(u) / 2 + lp.dot(v) + lv.dot(u) + mu * v.dot(u)
    stat = [sp.diff(H, uk) for uk in u]
    u_sol = sp.solve(stat, list(u), dict=True)[0]
    u_of_mu = sp.Matrix([u_sol[uk] for uk in u])
    mu_sol = sp.solve(sp.Eq(v.dot(u_of_mu), 0), mu)[0]
    u_arc = u_of_mu.subs(mu, mu_sol)
    perp = sp.simplify(v.dot(u_arc))
    costate_v = sp.Matrix([-sp.diff(H, vk) for vk in v])
    return _derivation(
        "speed-limit arc",
        {"v": v, "lambda_v": lv, "lambda_p": lp, "u": u, "mu": mu, "v_max": vmax},
        {"hamiltonian": H, "stationarity": stat, "multiplier": sp.Eq(mu, mu_sol),
         "costate_v": costate_v, "perpendicularity": perp},
        {"control": u_arc, "multiplier": mu_sol},
        notes="v.u = 0 on the arc: the speed stays at v_max; |u| = v_max * turn rate.",
    )


@cache
def tangency() -> Derivation:
    """Tangency vector ``N = [s.s - D**2, s'.s]`` of the task constraint and its partials.

    ``s = p - c(t)``, ``s' = v - c'(t)``, state ``x = (p, v)`` (2-D symbols; only dot
    products appear). The paper's ``dN/dt`` and ``dN/dx`` are reproduced by differentiation
    (``*_minus_paper`` are zero).

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.tangency()
    >>> d.name
    'tangency conditions at entry to a task-tracking arc'
    >>> sorted(d.result)
    ['N', 'dNdt', 'dNdx', 'second_order']
    """
    t = sp.Symbol("t", real=True)
    D = sp.Symbol("D", positive=True)
    p, v = _vec("p"), _vec("v")
    c = sp.Matrix([sp.Function(f"c_{k}", real=True)(t) for k in (1, 2)])
    s, sd = p - c, v - c.diff(t)
    N = sp.Matrix([s.dot(s) - D**2, sd.dot(s)])
    dNdx = N.jacobian(list(p) + list(v))
    dNdt = N.diff(t)
    paper_dNdt = sp.Matrix([-2 * c.diff(t).dot(s),
                            -c.diff(t).dot(sd) - c.diff(t, 2).dot(s)])
    paper_dNdx = sp.Matrix.vstack(sp.Matrix.hstack(2 * s.T, sp.zeros(1, 2)),
                                  sp.Matrix.hstack(sd.T, s.T))
    return _derivation(
        "tangency conditions at entry to a task-tracking arc",
        {"t": t, "D": D, "p": p, "v": v, "c": c, "s": s, "sdot": sd},
        {"dNdt_minus_paper": sp.expand(dNdt - paper_dNdt),
         "dNdx_minus_paper": sp.expand(dNdx - paper_dNdx)},
        {"N": N, "dNdx": dNdx, "dNdt": dNdt,
         "second_order": sp.expand((s.dot(s)).diff(t, 2) / 2)},
        notes="second_order = s''.s + s'.s' (s'' = u - c'') must vanish on the arc.",
    )


@cache
def theorem_1() -> Derivation:
    """Theorem 1 (control continuity at entry), with the corrected jump conditions.

    At the entry time ``t1`` with multiplier ``pi = (pi_1, pi_2)``:
    ``lambda(t1-) = lambda(t1+) + (dN/dx)^T pi`` and ``H(t1-) = H(t1+) - pi.dN/dt``;
    position and velocity are continuous and ``u(t1-) = -lambda_v(t1-)`` on the
    unconstrained side. ``residual`` is
    ``[H(t1-) - H(t1+) + pi.dN/dt] + |u+ - u-|**2/2 - 2 pi_1 (s.s') - pi_2 (s''.s + s'.s')``
    with ``s'' = u+ - c''`` (arc side), expanded: it is identically zero. So, given
    ``s.s' = 0`` (``N = 0``) and ``s''.s + s'.s' = 0`` on the arc, the Hamiltonian jump
    condition is exactly ``|u(t1+) - u(t1-)|**2 = 0``. Neither ``pi`` nor the arc-side
    relation between ``u+`` and ``lambda_v+`` is needed. (The paper's printed
    ``lambda(t1-) = lambda(t1+) = pi dN/dx`` does not lead here.)

    Examples
    --------
    >>> from primitives import symbolic
    >>> d = symbolic.theorem_1()
    >>> d.name
    'Theorem 1: control continuity at entry to a constrained arc'
    >>> sorted(d.result)
    ['reduced', 'residual']
    >>> d["residual"]
    0
    """
    tg = tangency()
    p, v, t, c = tg.symbols["p"], tg.symbols["v"], tg.symbols["t"], tg.symbols["c"]
    pi1, pi2 = sp.symbols("pi_1 pi_2", real=True)
    pi = sp.Matrix([pi1, pi2])
    um, up = _vec("u^-"), _vec("u^+")
    lpp, lvp = _vec("lambda_p^+"), _vec("lambda_v^+")
    cv, cd, cdd = _vec("c"), _vec("cdot"), _vec("cddot")
    vals = {}
    for k in range(2):
        vals[c[k].diff(t, 2)] = cdd[k]
    for k in range(2):
        vals[c[k].diff(t)] = cd[k]
    for k in range(2):
        vals[c[k]] = cv[k]

    def at_t1(e):
        for key in list(vals)[:2]:
            e = e.subs(key, vals[key])
        for key in list(vals)[2:4]:
            e = e.subs(key, vals[key])
        for key in list(vals)[4:]:
            e = e.subs(key, vals[key])
        return e

    dNdx, dNdt = at_t1(tg["dNdx"]), at_t1(tg["dNdt"])
    lam_minus = sp.Matrix.vstack(lpp, lvp) + dNdx.T * pi
    lpm, lvm = lam_minus[:2, 0], lam_minus[2:, 0]
    lvp_sol = sp.solve(list(lvm + um), list(lvp), dict=True)[0]  # u- = -lambda_v-
    H_minus = um.dot(um) / 2 + lpm.dot(v) + lvm.dot(um)
    H_plus = up.dot(up) / 2 + lpp.dot(v) + lvp.dot(up)
    jump = (H_minus - H_plus + pi.dot(dNdt)).subs(lvp_sol)
    s, sd, sdd = p - cv, v - cd, up - cdd
    du = up - um
    residual = sp.expand(jump + du.dot(du) / 2 - 2 * pi1 * s.dot(sd)
                         - pi2 * (sdd.dot(s) + sd.dot(sd)))
    return _derivation(
        "Theorem 1: control continuity at entry to a constrained arc",
        {"pi": pi, "u_minus": um, "u_plus": up, "lambda_p_plus": lpp, "lambda_v_plus": lvp,
         "p": p, "v": v, "c": cv, "cdot": cd, "cddot": cdd},
        {"costate_jump": sp.Eq(sp.Matrix.vstack(_vec("lambda_p^-"), _vec("lambda_v^-")),
                               lam_minus),
         "unconstrained_side": lvp_sol, "hamiltonian_jump": sp.Eq(sp.expand(jump), 0)},
        {"residual": residual, "reduced": sp.Eq(sp.expand(du.dot(du)), 0)},
        notes="The safety case is the same with c -> p_j, D -> 2R (N depends on s only "
              "through s.s and s'.s, so the sign convention of s does not matter).",
    )


def polynomial_weights(derivation: Derivation, output: str, variable: str,
                       linear_in: tuple[str, ...]) -> tuple[tuple[float, ...], ...]:
    """Split a result that is linear in some symbols into polynomial weights.

    For ``result[output] = sum_X w_X(variable) * X`` over the symbols ``X`` named in
    ``linear_in``, return the ascending float coefficients of each ``w_X`` in ``variable``.
    This is how polynomial arithmetic on coefficient arrays (e.g. the junction polynomial
    ``q(T)`` for a polynomial reference) is generated from a derivation.

    Examples
    --------
    >>> from primitives import symbolic
    >>> w_p0, w_v0, *rest = symbolic.polynomial_weights(symbolic.tracking_entry(), "offset", "T",
    ...                                                 ("p0", "v0", "r", "dr", "ddr"))
    >>> w_p0, w_v0
    ((1.0,), (0.0, 0.3333333333333333))
    """
    expr = sp.expand(derivation.result[output])
    var = derivation.symbols[variable]
    xs = [derivation.symbols[n] for n in linear_in]
    rest = sp.expand(expr - sum(sp.diff(expr, x) * x for x in xs))
    if rest != 0:
        raise ValueError(f"{output} is not linear and homogeneous in {linear_in}: rest {rest}")
    out = []
    for x in xs:
        w = sp.Poly(sp.diff(expr, x), var)
        out.append(tuple(float(c) for c in reversed(w.all_coeffs())))
    return tuple(out)


def _multiply_out_powers(printer_cls):
    """A code printer that writes small integer powers as products (``x*x*x``, ``1/(x*x)``).

    NumPy evaluates ``x**3`` through ``pow``, several times slower than two multiplications;
    on the batch path this dominates the cost of the closed forms.
    """

    class Printer(printer_cls):
        def _print_Pow(self, expr, rational=False):
            n = expr.exp
            if n.is_Integer and 2 <= abs(int(n)) <= 4:
                prod = "*".join([f"({self._print(expr.base)})"] * abs(int(n)))
                return f"({prod})" if n > 0 else f"(1/({prod}))"
            return super()._print_Pow(expr, rational=rational)

    return Printer


def generate(derivation: Derivation, args: tuple[str, ...], outputs: str | tuple[str, ...], *,
             backend: str = "numpy") -> Callable[..., Any]:
    """Compile results of ``derivation`` into a numeric function with ``lambdify(cse=True)``.

    Parameters
    ----------
    derivation : Derivation
    args : tuple of str
        Names in ``derivation.symbols`` that become the function's positional arguments.
    outputs : str or tuple of str
        Names in ``derivation.result``; a tuple gives a function returning a tuple.
    backend : {"numpy", "math"}
        ``numpy`` broadcasts over arrays; ``math`` is for plain floats on the scalar path.
        Small integer powers are printed as products (see ``_multiply_out_powers``).

    Examples
    --------
    >>> from primitives import symbolic
    >>> f = symbolic.generate(symbolic.cubic_bvp(), ("T", "dp", "dv"), ("a", "b"), backend="math")
    >>> a, b = f(2.0, 1.0, 0.0)
    >>> round(a, 6), round(b, 6)
    (-1.5, 1.5)
    """
    from sympy.printing.numpy import NumPyPrinter
    from sympy.printing.pycode import PythonCodePrinter

    syms = tuple(derivation.symbols[a] for a in args)
    if isinstance(outputs, str):
        expr = derivation.result[outputs]
    else:
        expr = tuple(derivation.result[o] for o in outputs)
    base = NumPyPrinter if backend == "numpy" else PythonCodePrinter
    printer = _multiply_out_powers(base)({"fully_qualified_modules": False, "inline": True,
                                          "allow_unknown_functions": True,
                                          "user_functions": {}})
    return sp.lambdify(syms, expr, modules=backend, cse=True, printer=printer)
