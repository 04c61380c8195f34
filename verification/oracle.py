"""An independent numeric optimum of Problem 1: direct transcription with SciPy.

This module shares no code with :mod:`primitives` or :mod:`planner`; it takes the centre and
the neighbours as arrays of samples on its own time grid and imports only NumPy and SciPy.

Transcription
-------------
The horizon ``[0, T]`` is cut into ``n`` equal intervals of length ``h = T / n``. The
control is continuous and piecewise linear: its node values ``U_0 ... U_n`` (shape
``(n + 1, d)``) are the unknowns. The double integrator is integrated exactly over each
interval, so the node states are linear in ``U``::

    v_{k+1} = v_k + h (U_k + U_{k+1}) / 2,
    p_{k+1} = p_k + h v_k + h^2 (U_k / 3 + U_{k+1} / 6),

and the energy ``1/2 integral |u|^2`` is the exact quadratic
``(h / 6) sum_k (|U_k|^2 + U_k . U_{k+1} + |U_{k+1}|^2)``. The constraints are imposed at
the nodes ``k = 1 ... n``: the task ``|p_k - c_k|^2 <= D^2``, safety
``|p_k - q_{j,k}|^2 >= 4 R^2`` for every neighbour, ``|v_k| <= v_max``, and
``|U_k| <= u_max`` (exact: ``|u|`` is convex on each linear piece, so its maximum is at a
node). A fixed terminal state is two equality constraints (a terminal velocity alone, one);
the soft task constraint adds
``e_k >= max(g_k, 0)`` with the trapezoidal cost ``(alpha / 2) sum w_k e_k``. The problem is
solved with SLSQP and exact gradients.

Discretisation error
--------------------
Two effects with opposite signs: a piecewise-linear control is a restriction (energy too
high, error ``O(h^2)`` away from kinks of the optimal control, ``O(h^2)`` overall since the
optimal control is continuous), and constraints only at the nodes are a relaxation (the
motion may bulge past the circle between nodes by ``O(h^2)``, energy too low). Neither is
bounded a priori here; :func:`solve_with_error` estimates the error by solving on ``n`` and
``2 n`` intervals and reporting ``|E_n - E_2n|`` (for a second-order error the finer value
is then accurate to about a third of that). Without neighbours the task-constrained
problem is convex (``c(t)`` is known), so SLSQP's KKT point is the global optimum of the
transcription; with neighbours it is a local optimum, which is why an initial guess can be
passed (e.g. another method's plan sampled on the grid).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize

__all__ = ["OracleResult", "OracleError", "solve", "solve_with_error", "contact_kind",
           "CONTACT_KINDS", "safety_contact_kind"]


@dataclass(frozen=True)
class OracleResult:
    """Direct-transcription optimum on one grid.

    Attributes
    ----------
    energy : float
        ``1/2 integral |u|^2`` of the transcribed optimum.
    slack_cost : float
        ``(alpha / 2) * integral of max(g, 0)`` (trapezoidal at the nodes), 0 for a hard
        task constraint.
    times : array, shape (n + 1,)
        Node times (absolute).
    positions, velocities, controls : arrays, shape (n + 1, d)
    centre : array, shape (n + 1, d)
        The centre samples the problem was solved for.
    task : array, shape (n + 1,)
        ``g_k = |p_k - c_k|^2 - D^2`` at the nodes.
    success : bool
        SLSQP reported success and the node constraints hold to ``1e-6`` relative.
    message : str
    """

    energy: float
    slack_cost: float
    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    controls: np.ndarray
    centre: np.ndarray
    task: np.ndarray
    success: bool
    message: str

    @property
    def cost(self) -> float:
        return self.energy + self.slack_cost

    @property
    def offsets(self) -> np.ndarray:
        """``s_k = p_k - c_k``, shape (n + 1, d)."""
        return self.positions - self.centre


@dataclass(frozen=True)
class OracleError:
    """Two-grid result: the finer solution and the estimated discretisation error."""

    fine: OracleResult
    coarse: OracleResult
    error: float

    @property
    def energy(self) -> float:
        return self.fine.energy

    @property
    def cost(self) -> float:
        return self.fine.cost


def _propagation(n: int, h: float):
    """Matrices with ``p = Ap @ U`` and ``v = Av @ U`` (from rest), shape (n + 1, n + 1)."""
    Av = np.zeros((n + 1, n + 1))
    Ap = np.zeros((n + 1, n + 1))
    for k in range(n):
        Av[k + 1] = Av[k]
        Av[k + 1, k] += h / 2
        Av[k + 1, k + 1] += h / 2
        Ap[k + 1] = Ap[k] + h * Av[k]
        Ap[k + 1, k] += h * h / 3
        Ap[k + 1, k + 1] += h * h / 6
    return Ap, Av


def _mass(n: int, h: float) -> np.ndarray:
    """``1/2 integral u^2 = 1/2 U^T M U`` for the piecewise-linear ``u``."""
    M = np.zeros((n + 1, n + 1))
    for k in range(n):
        M[k, k] += h / 3
        M[k + 1, k + 1] += h / 3
        M[k, k + 1] += h / 6
        M[k + 1, k] += h / 6
    return M


def solve(p0: ArrayLike, v0: ArrayLike, horizon: float, centre: ArrayLike, *, D: float,
          R: float = 1.0, neighbours: ArrayLike | None = None, v_max: float | None = None,
          u_max: float | None = None,
          terminal: tuple[ArrayLike | None, ArrayLike] | None = None,
          alpha: float | None = None, t0: float = 0.0, initial: ArrayLike | None = None,
          maxiter: int = 400,
          ftol: float = 1e-13) -> OracleResult:
    """Direct-transcription optimum on the grid given by the samples of ``centre``.

    Parameters
    ----------
    p0, v0 : array, shape (d,)
    horizon : float
        ``T``.
    centre : array, shape (n + 1, d)
        ``c(t0 + k T / n)``, ``k = 0 ... n``.
    D, R : float
        Flocking radius and boid radius.
    neighbours : array, shape (J, n + 1, d), optional
        Neighbour positions at the nodes.
    v_max, u_max : float, optional
    terminal : (p_f, v_f), optional
        Fixed terminal state; ``p_f = None`` fixes the terminal velocity alone.
    alpha : float, optional
        Soft task constraint with this slack weight (``None``: hard).
    t0 : float
        Start time (only shifts ``times``).
    initial : array, shape (n + 1, d), optional
        Initial guess of the node controls (default: zero, the coast).
    """
    p0 = np.asarray(p0, dtype=float)
    v0 = np.asarray(v0, dtype=float)
    c = np.asarray(centre, dtype=float)
    n = c.shape[0] - 1
    d = p0.shape[0]
    h = horizon / n
    t = np.arange(n + 1) * h
    Ap, Av = _propagation(n, h)
    M = _mass(n, h)
    P0 = p0 + np.outer(t, v0)
    nb = np.zeros((0, n + 1, d)) if neighbours is None else np.asarray(neighbours, float)
    soft = alpha is not None
    nu = (n + 1) * d
    nv = nu + (n if soft else 0)
    w = np.full(n, h)
    w[-1] = h / 2  # trapezoid weights of nodes 1..n (node 0 is fixed)

    def unpack(x):
        return x[:nu].reshape(n + 1, d)

    def objective(x):
        U = unpack(x)
        e = 0.5 * float(np.sum(U * (M @ U)))
        grad = np.zeros(nv)
        grad[:nu] = (M @ U).ravel()
        if soft:
            e += 0.5 * alpha * float(w @ x[nu:])
            grad[nu:] = 0.5 * alpha * w
        return e, grad

    def positions(U):
        return P0 + Ap @ U

    def jac_pos(diff, rows):
        """d(|diff_k|^2)/dU for node rows ``rows``, diff shape (len(rows), d)."""
        Jm = np.zeros((rows.shape[0], n + 1, d))
        Jm += 2.0 * diff[:, None, :] * Ap[rows][:, :, None]
        return Jm.reshape(rows.shape[0], nu)

    idx = np.arange(1, n + 1)
    cons = []

    def task_fun(x):
        P = positions(unpack(x))
        g = np.sum((P[idx] - c[idx]) ** 2, axis=1) - D * D
        return (x[nu:] - g) if soft else -g

    def task_jac(x):
        P = positions(unpack(x))
        J = np.zeros((n, nv))
        J[:, :nu] = -jac_pos(P[idx] - c[idx], idx)
        if soft:
            J[:, nu:] = np.eye(n)
        return J

    cons.append({"type": "ineq", "fun": task_fun, "jac": task_jac})
    if soft:
        cons.append({"type": "ineq", "fun": lambda x: x[nu:],
                     "jac": lambda x: np.hstack([np.zeros((n, nu)), np.eye(n)])})
    if nb.shape[0]:
        def safe_fun(x):
            P = positions(unpack(x))
            return (np.sum((P[None, idx] - nb[:, idx]) ** 2, axis=2) - 4 * R * R).ravel()

        def safe_jac(x):
            P = positions(unpack(x))
            J = np.zeros((nb.shape[0] * n, nv))
            for j in range(nb.shape[0]):
                J[j * n:(j + 1) * n, :nu] = jac_pos(P[idx] - nb[j, idx], idx)
            return J

        cons.append({"type": "ineq", "fun": safe_fun, "jac": safe_jac})
    if v_max is not None:
        def speed_fun(x):
            V = v0 + Av @ unpack(x)
            return v_max**2 - np.sum(V[idx] ** 2, axis=1)

        def speed_jac(x):
            V = v0 + Av @ unpack(x)
            Jm = -2.0 * V[idx][:, None, :] * Av[idx][:, :, None]
            J = np.zeros((n, nv))
            J[:, :nu] = Jm.reshape(n, nu)
            return J

        cons.append({"type": "ineq", "fun": speed_fun, "jac": speed_jac})
    if u_max is not None:
        def ctrl_fun(x):
            return u_max**2 - np.sum(unpack(x) ** 2, axis=1)

        def ctrl_jac(x):
            U = unpack(x)
            J = np.zeros((n + 1, nv))
            for k in range(n + 1):
                J[k, k * d:(k + 1) * d] = -2.0 * U[k]
            return J

        cons.append({"type": "ineq", "fun": ctrl_fun, "jac": ctrl_jac})
    if terminal is not None:
        # (p_f, v_f), or (None, v_f): the terminal velocity alone, the position free.
        pf = None if terminal[0] is None else np.asarray(terminal[0], float)
        vf = np.asarray(terminal[1], float)
        Jt = np.zeros((2 * d, nv))
        for a in range(d):
            Jt[a, a:nu:d] = Ap[n]
            Jt[d + a, a:nu:d] = Av[n]
        if pf is None:
            Jt = Jt[d:]

        def term_fun(x):
            U = unpack(x)
            v_end = v0 + Av[n] @ U - vf
            if pf is None:
                return v_end
            return np.concatenate([P0[n] + Ap[n] @ U - pf, v_end])

        cons.append({"type": "eq", "fun": term_fun, "jac": lambda x: Jt})

    x0 = np.zeros(nv)
    if initial is not None:
        x0[:nu] = np.asarray(initial, float).ravel()
    if soft:
        g0 = np.sum((positions(unpack(x0))[idx] - c[idx]) ** 2, axis=1) - D * D
        x0[nu:] = np.maximum(g0, 0.0)
    res = minimize(objective, x0, jac=True, method="SLSQP", constraints=cons,
                   options={"maxiter": maxiter, "ftol": ftol})
    U = unpack(res.x)
    P = positions(U)
    V = v0 + Av @ U
    g = np.sum((P - c) ** 2, axis=1) - D * D
    ok = bool(res.success)
    viol = 0.0
    for con in cons:
        val = np.atleast_1d(con["fun"](res.x))
        viol = max(viol, float(np.max(-val)) if con["type"] == "ineq" else
                   float(np.max(np.abs(val))))
    scale = max(D * D, 4 * R * R, 1.0)
    ok = ok and viol <= 1e-6 * scale
    energy = 0.5 * float(np.sum(U * (M @ U)))
    slack = 0.0
    if soft:
        gp = np.maximum(g, 0.0)
        slack = 0.5 * alpha * float(h * (0.5 * gp[0] + np.sum(gp[1:-1]) + 0.5 * gp[-1]))
    return OracleResult(energy, slack, t0 + t, P, V, U, c, g, ok,
                        f"{res.message} (max node violation {viol:.2e})")


def solve_with_error(p0: ArrayLike, v0: ArrayLike, horizon: float,
                     centre_fn: Callable[[np.ndarray], ArrayLike], n: int = 48, *,
                     neighbours_fn: Callable[[np.ndarray], ArrayLike] | None = None,
                     **kw: Any) -> OracleError:
    """Solve on ``n`` and ``2 n`` intervals; the error estimate is ``|E_n - E_2n|``.

    Parameters
    ----------
    centre_fn : callable
        ``centre_fn(times (m,)) -> (m, d)``: the centre at absolute times.
    neighbours_fn : callable, optional
        ``neighbours_fn(times (m,)) -> (J, m, d)``.
    kw
        Passed to :func:`solve` (``D``, ``R``, limits, ``terminal``, ``alpha``, ``t0``,
        ``initial`` as a callable ``times -> (m, d)``).
    """
    t0 = kw.get("t0", 0.0)
    init = kw.pop("initial", None)
    out = []
    for m in (n, 2 * n):
        times = t0 + np.linspace(0.0, horizon, m + 1)
        nbs = None if neighbours_fn is None else neighbours_fn(times)
        guess = None if init is None else init(times)
        out.append(solve(p0, v0, horizon, centre_fn(times), neighbours=nbs, initial=guess,
                         **kw))
    coarse, fine = out
    return OracleError(fine, coarse, abs(fine.cost - coarse.cost))


def contact_kind(result: OracleResult, D: float, *, active_rtol: float = 1e-5,
                 angle_atol: float = 0.02) -> str:
    """How the transcribed optimum meets the task circle.

    Returns
    -------
    str
        ``"none"`` (never on the circle), ``"touch"`` (only isolated contacts: runs of at
        most two consecutive active nodes), ``"fixed"`` (a run of three or more active nodes
        along which the direction of ``s = p - c`` turns by less than ``angle_atol``
        radians) or ``"slide"`` (a run along which it turns by more).
    """
    active = result.task >= -active_rtol * D * D
    return _run_kind(active, result.offsets, angle_atol)


#: Contact kinds from the weakest to the strongest (what :func:`safety_contact_kind` ranks).
CONTACT_KINDS: tuple[str, ...] = ("none", "touch", "fixed", "slide")


def safety_contact_kind(result: OracleResult, neighbours: ArrayLike, R: float, *,
                        active_rtol: float = 1e-5, angle_atol: float = 0.02) -> str:
    """How the transcribed optimum meets the neighbours' ``2R`` discs: the strongest of the
    kinds of :func:`contact_kind` over the neighbours, each read off the offsets
    ``p - p_j`` at the nodes where ``|p - p_j|^2 - 4R^2 <= active_rtol * 4R^2``.

    Parameters
    ----------
    result : OracleResult
    neighbours : array, shape (J, n + 1, d)
        The neighbour positions at the nodes the problem was solved for.
    R : float
    """
    best = "none"
    for nb in np.asarray(neighbours, dtype=float):
        off = result.positions - nb
        active = np.sum(off * off, axis=1) - 4.0 * R * R <= active_rtol * 4.0 * R * R
        kind = _run_kind(active, off, angle_atol)
        if CONTACT_KINDS.index(kind) > CONTACT_KINDS.index(best):
            best = kind
    return best


def _run_kind(active: np.ndarray, offsets: np.ndarray, angle_atol: float) -> str:
    """The contact kind of the runs of ``active`` nodes (node 0, the given state, excluded),
    with the turn of ``offsets`` along each run of three or more."""
    active = np.array(active, dtype=bool)
    active[0] = False
    if not np.any(active):
        return "none"
    kind = "touch"
    k = 0
    n = active.shape[0]
    while k < n:
        if not active[k]:
            k += 1
            continue
        j = k
        while j + 1 < n and active[j + 1]:
            j += 1
        if j - k + 1 >= 3:
            kind = "fixed" if kind == "touch" else kind
            if _turn(offsets, k, j) > angle_atol:
                return "slide"
        k = j + 1
    return kind


def _turn(offsets: np.ndarray, a: int, b: int) -> float:
    """Largest angle between the offsets at the nodes ``a..b``."""
    s = offsets[a: b + 1]
    u = s / np.linalg.norm(s, axis=1, keepdims=True)
    cosang = np.clip(u @ u.T, -1.0, 1.0)
    return float(np.max(np.arccos(cosang)))
