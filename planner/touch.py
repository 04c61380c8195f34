"""Minimum-energy motion through a finite set of touch constraints (the representer form).

Problem 1 keeps its constraints at every instant. Imposed only at finitely many *touch
points* ``t_1 < ... < t_K`` it becomes a small convex problem whose optimum is explicit in
form: by the costate equations of the unconstrained arc (:func:`primitives.symbolic.
unconstrained_arc`, ``u = -lambda_v``) the optimal control is a sum of representers,

    u(t) = sum_i lambda_i rho_i(t),   rho_i(t) = (t_i - t)_+  (a position at t_i is
    constrained)   or   rho_i(t) = [t < t_i]  (a velocity at t_i is constrained),

piecewise affine with a kink (or, for a velocity point, a jump) at each point: between two
points the motion is an unconstrained cubic, at a position touch the control is continuous
and its derivative jumps -- the paper's "unconstrained to an interior point" primitive,
chained. Every constrained quantity is affine in the weights ``lambda (n, d)``: the position
or velocity at a point is ``x_i = xbar_i + (Gamma lambda)_i`` with ``xbar`` the coast and
``Gamma`` the Gram matrix of the representers, the control at a time is
``rho(t) . lambda``, and the energy is ``1/2 trace(lambda^T Gamma lambda)``. The entries of
``Gamma`` are positions and velocities of unconstrained arcs driven by a representer, so they
come from the generated kernels of :func:`primitives.symbolic.unconstrained_arc`.

Constraints (all on rows ``C`` of that affine map, ``z = C lambda - w``):

* ball, ``|z| <= r``: the task constraint at a point (``w = c(t) - xbar``, ``r = D``), the
  speed limit (velocity functional, ``w = -v0``) and the control limit (``C = rho(t)``);
* half-space, ``n . z >= b``: the safety constraint linearised at the current iterate
  (``w = p_j(t) - xbar``, ``b = 2R``) -- the half-space lies outside the neighbour's disc,
  so it is a conservative (inner) approximation;
* equality, ``z = 0``: a fixed terminal state.

:func:`solve` maximises the concave dual over the multipliers of the inequalities by a
projected Newton method; the primal solution follows from one saddle-point solve. Since the
problem with finitely many points is a relaxation of Problem 1 (for ball constraints), a
solution that turns out feasible for all ``t`` is the global optimum.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, lru_cache

import numpy as np

from primitives import pieces as pc
from primitives import symbolic
from primitives.arcs import Coast, Cubic

from .plan_tolerances import (
    DUAL_GRAD_RTOL,
    DUAL_MAX_EVALS,
    DUAL_MAX_ITER,
    DUAL_STALL,
    DUAL_STEP_GROWTH,
    ENERGY_CAP,
    GRAM_CACHE,
    GRAM_RIDGE,
)

__all__ = ["POS", "VEL", "Functionals", "Rows", "Solution", "gram", "solve", "build_pieces",
           "control_rows", "responses"]

#: Functional kinds: the position or the velocity at a time.
POS, VEL = 0, 1


@cache
def _kernels():
    arc = symbolic.unconstrained_arc()
    position = symbolic.generate(arc, ("tau", "p0", "v0", "a", "b"), "position")
    velocity = symbolic.generate(arc, ("tau", "v0", "a", "b"), "velocity")
    control = symbolic.generate(arc, ("tau", "a", "b"), "control")
    return position, velocity, control


@dataclass(frozen=True, slots=True)
class Functionals:
    """Constrained functionals: ``kind[i]`` (POS/VEL) at ``tau[i]`` (time since ``t0``)."""

    kind: np.ndarray
    tau: np.ndarray

    @property
    def n(self) -> int:
        return int(self.tau.shape[0])


def responses(obs_kind: np.ndarray, obs_tau: np.ndarray, f: Functionals) -> np.ndarray:
    """Response of observation ``(obs_kind, obs_tau)`` to a unit weight on each representer.

    Returns
    -------
    array, shape (len(obs_tau), f.n)
        ``K[o, i]``: position (or velocity) at ``obs_tau[o]`` of the motion from rest driven
        by ``rho_i``. With the functionals themselves as observations this is ``Gamma``.
    """
    position, velocity, _ = _kernels()
    ot = obs_tau[:, None]
    ft = f.tau[None, :]
    lo = np.minimum(ot, ft)
    zero = 0.0 * lo
    obs_pos = obs_kind == POS
    fun_pos = f.kind == POS
    all_obs_pos, all_fun_pos = bool(np.all(obs_pos)), bool(np.all(fun_pos))
    # position / position: the ramp ending at the later time observed at the earlier one.
    pp = position(lo, zero, zero, zero - 1.0, np.maximum(ot, ft))
    if all_obs_pos and all_fun_pos:
        return pp
    one = zero + 1.0
    # velocity / velocity: a unit step observed at the earlier time.
    vv = velocity(lo, zero, zero, one)
    # position at a / velocity at b.
    pv_before = position(ot + zero, zero, zero, zero, one)   # a <= b: step seen at a
    pv_after = velocity(ft + zero, zero, -one, ot + zero)    # a > b: ramp(a) velocity at b
    pv = np.where(ot <= ft, pv_before, pv_after)
    vp_before = velocity(ot + zero, zero, -one, ft + zero)   # velocity at a of ramp(b), a <= b
    vp_after = position(ft + zero, zero, zero, zero, one)    # a > b: step(a) position at b
    vp = np.where(ot <= ft, vp_before, vp_after)
    ok = obs_pos[:, None]
    fk = fun_pos[None, :]
    return np.where(ok, np.where(fk, pp, pv), np.where(fk, vp, vv))


def gram(f: Functionals) -> np.ndarray:
    """Gram matrix ``Gamma (n, n)`` of the representers (symmetric positive definite).

    Read-only and cached by the functionals: the exchange iteration solves the same point
    set again and again (a moved point returning, the radius shrunk, the sides flipped).
    """
    kind = np.ascontiguousarray(f.kind, dtype=np.int64)
    tau = np.ascontiguousarray(f.tau, dtype=float)
    return _gram(kind.tobytes(), tau.tobytes())


@lru_cache(maxsize=GRAM_CACHE)
def _gram(kind: bytes, tau: bytes) -> np.ndarray:
    f = Functionals(np.frombuffer(kind, dtype=np.int64), np.frombuffer(tau, dtype=float))
    G = responses(f.kind, f.tau, f)
    G = 0.5 * (G + G.T)
    G.setflags(write=False)
    return G


def control_rows(taus: np.ndarray, left: np.ndarray, f: Functionals) -> np.ndarray:
    """``rho_i(tau)`` for every evaluation time (one-sided: ``left`` takes ``tau-``).

    Returns
    -------
    array, shape (len(taus), f.n)
    """
    _, _, control = _kernels()
    t = taus[:, None]
    ft = f.tau[None, :]
    active = np.where(left[:, None], t <= ft, t < ft)
    ramp = control(t, -np.ones_like(ft), ft)
    step = np.ones_like(ramp)
    return np.where(active, np.where(f.kind[None, :] == POS, ramp, step), 0.0)


@dataclass(frozen=True, slots=True)
class Rows:
    """Constraint rows of one solve.

    Attributes
    ----------
    C_ball, w_ball, r_ball : arrays (mb, n), (mb, d), (mb,)
    C_half, w_half, n_half, b_half : arrays (mh, n), (mh, d), (mh, d), (mh,)
    C_eq, w_eq : arrays (me, n), (me, d)
    """

    C_ball: np.ndarray
    w_ball: np.ndarray
    r_ball: np.ndarray
    C_half: np.ndarray
    w_half: np.ndarray
    n_half: np.ndarray
    b_half: np.ndarray
    C_eq: np.ndarray
    w_eq: np.ndarray


@dataclass(frozen=True, slots=True)
class Solution:
    """Weights and multipliers of one solve.

    Attributes
    ----------
    lam : array, shape (n, d)
        Representer weights.
    mu : array, shape (mb,)
        Ball multipliers (of ``(|z|^2 - r^2) / 2 <= 0``).
    nu : array, shape (mh,)
        Half-space multipliers.
    energy : float
        ``1/2 trace(lam^T Gamma lam)``.
    converged : bool
    infeasible : bool
        The dual grew past :data:`~planner.plan_tolerances.ENERGY_CAP` times the energy
        scale: the points cannot all be met (within that energy).
    """

    lam: np.ndarray
    mu: np.ndarray
    nu: np.ndarray
    energy: float
    converged: bool
    infeasible: bool


def _inv(A: np.ndarray) -> np.ndarray:
    try:
        return np.linalg.inv(A)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(A)


class _Dual:
    """The dual function of one solve, with what does not depend on the multipliers
    computed once: the stacked inequality rows ``C (m, n)`` and offsets ``w (m, d)``, the
    squared radii, the diagonal of ``Gamma``.

    :meth:`__call__` minimises the Lagrangian for given multipliers: the weights solve
    ``A lam = C_b^T M w_b + C_h^T (nu n_h)``, ``A = Gamma + C_b^T M C_b`` (with a fixed
    terminal state, the saddle-point system with its equality rows). :meth:`curvature`
    gives ``C S C^T`` for the Newton step, ``S`` the (projected) inverse of ``A`` that
    :meth:`primal` returns.
    """

    __slots__ = ("G", "rows", "mb", "n", "CI", "W", "rb2", "dG", "Cb2")

    def __init__(self, G: np.ndarray, rows: Rows):
        self.G = G
        self.rows = rows
        self.mb = rows.C_ball.shape[0]
        self.n = G.shape[0]
        self.CI = np.concatenate([rows.C_ball, rows.C_half])
        self.W = np.concatenate([rows.w_ball, rows.w_half])
        self.rb2 = rows.r_ball ** 2
        self.dG = np.diag(G).copy()
        self.Cb2 = rows.C_ball * rows.C_ball

    def _system(self, mu: np.ndarray, nu: np.ndarray):
        rows = self.rows
        CbTm = rows.C_ball.T * mu
        A = self.G + CbTm @ rows.C_ball
        A.flat[:: self.n + 1] += GRAM_RIDGE * float((self.dG + self.Cb2.T @ mu).max())
        rhs = CbTm @ rows.w_ball
        if nu.shape[0]:
            rhs = rhs + rows.C_half.T @ (nu[:, None] * rows.n_half)
        return A, rhs

    def primal(self, mu: np.ndarray, nu: np.ndarray):
        """``(lam, S)``: the weights and the (projected) inverse of the system."""
        A, rhs = self._system(mu, nu)
        n = self.n
        Ce = self.rows.C_eq
        me = Ce.shape[0]
        if me:
            K = np.zeros((n + me, n + me))
            K[:n, :n] = A
            K[:n, n:] = Ce.T
            K[n:, :n] = Ce
            Kinv = _inv(K)
            sol = Kinv @ np.concatenate([rhs, self.rows.w_eq])
            return sol[:n], Kinv[:n, :n]
        S = _inv(A)
        return S @ rhs, S

    def curvature(self, S: np.ndarray) -> np.ndarray:
        """``C S C^T`` (m, m) for the inverse ``S`` that :meth:`primal` returns."""
        return self.CI @ S @ self.CI.T

    def __call__(self, mu: np.ndarray, nu: np.ndarray):
        """``(q, lam, S, zb, gb, gh, energy)`` at the multipliers."""
        lam, S = self.primal(mu, nu)
        Z = self.CI @ lam - self.W
        mb = self.mb
        zb, zh = Z[:mb], Z[mb:]
        gb = 0.5 * (np.einsum("ij,ij->i", zb, zb) - self.rb2)
        gh = self.rows.b_half - np.einsum("ij,ij->i", self.rows.n_half, zh)
        energy = 0.5 * float(np.einsum("ij,ij->", lam, self.G @ lam))
        q = energy + float(mu @ gb) + float(nu @ gh)
        return q, lam, S, zb, gb, gh, energy


def solve(G: np.ndarray, rows: Rows, mu0: np.ndarray | None = None,
          nu0: np.ndarray | None = None, energy_scale: float = 1.0) -> Solution:
    """Minimum energy subject to the rows: projected Newton ascent on the dual.

    Parameters
    ----------
    G : array, shape (n, n)
        Gram matrix.
    rows : Rows
    mu0, nu0 : arrays, optional
        Warm start for the multipliers (clipped at 0).
    energy_scale : float
        The dual growing past ``ENERGY_CAP * energy_scale`` means infeasible.

    Notes
    -----
    The dual ``q(mu, nu)`` is concave and smooth; its gradient is the constraint values at
    the Lagrangian minimiser (``(|z|^2 - r^2) / 2`` for a ball, ``b - n . z`` for a
    half-space) and its Hessian is ``-(C S C^T) o (zeta zeta^T)`` with ``S`` the (projected)
    inverse of ``Gamma + C^T M C`` and ``zeta = z`` (ball) or ``-n`` (half-space). Variables at
    their bound with a gradient pointing out of the feasible orthant are held; Newton steps
    on the others are projected and backtracked. It stops when the projected gradient is
    below :data:`~planner.plan_tolerances.DUAL_GRAD_RTOL` times each row's scale, or when
    the Newton decrement is at rounding level.
    """
    mb, mh = rows.C_ball.shape[0], rows.C_half.shape[0]
    if mb == 1 and mh == 0 and rows.C_eq.shape[0] == 0 and G.shape[0] == 1:
        return _single_ball(G, rows, energy_scale)
    mu = np.zeros(mb) if mu0 is None else np.maximum(np.asarray(mu0, float), 0.0)
    nu = np.zeros(mh) if nu0 is None else np.maximum(np.asarray(nu0, float), 0.0)
    dual = _Dual(G, rows)
    q, lam, S, zb, gb, gh, energy = dual(mu, nu)
    m = mb + mh
    if m == 0:
        return Solution(lam, mu, nu, energy, True, False)
    tol = DUAL_GRAD_RTOL * np.concatenate([rows.r_ball**2, np.abs(rows.b_half)]) + 1e-300
    cap = ENERGY_CAP * energy_scale
    nhalf = -rows.n_half
    converged = False
    x = np.concatenate([mu, nu])
    grad = np.concatenate([gb, gh])
    evals = 1
    history: list[float] = []
    for _ in range(DUAL_MAX_ITER):
        at_bound = (x <= 0.0) & (grad <= 0.0)
        proj = np.where(at_bound, 0.0, grad)
        if np.all(np.abs(proj) <= tol):
            converged = True
            break
        pg = float((np.abs(proj) / tol).max())
        history.append(pg)
        if evals >= DUAL_MAX_EVALS or (len(history) > DUAL_STALL and
                                       pg > 0.5 * history[-1 - DUAL_STALL]):
            break  # stalled (typically points that cannot all be met): not converged
        free = ~at_bound
        zeta = np.concatenate([zb, nhalf])
        H = -(dual.curvature(S) * (zeta @ zeta.T))
        step, decrement = _newton_step(H, proj, free)
        if decrement <= 1e-15 * (1.0 + abs(q)):
            converged = bool(np.all(np.abs(proj) <= 1e6 * tol))
            break
        res = None
        for attempt in range(3):
            # 0: the Newton step on the free multipliers; 1: the same with the multipliers
            # it would push below zero held at zero (a clipped Newton step need not ascend);
            # 2: the projected gradient scaled by the Hessian's diagonal (far from the
            # optimum the dual is not quadratic and the Newton step can overshoot by orders
            # of magnitude).
            if attempt == 1:
                keep = free & ~((x <= 0.0) & (step < 0.0))
                if not np.any(keep) or np.array_equal(keep, free):
                    continue
                step, decrement = _newton_step(H, proj, keep)
            elif attempt == 2:
                dg = np.abs(np.diag(H)) + 1e-300
                step = np.where(at_bound, 0.0, proj / dg)
            if not decrement > 0.0 and attempt < 2:
                continue
            # A nearly singular Hessian (two constraints almost dependent) can ask for a
            # step many orders of magnitude beyond the multipliers; start the line search
            # where no multiplier grows by more than DUAL_STEP_GROWTH times the larger of
            # its value and the mean of the positive ones.
            t = _step_cap(x, step)
            if not t > 0.0:
                continue
            for _ in range(10 if attempt < 2 else 40):
                xn = np.maximum(x + t * step, 0.0)
                if np.array_equal(xn, x):
                    # The step has vanished in rounding. The trial would be this very
                    # point, accepted, and every later iteration would repeat this one
                    # until the stall test stops it: stop here with the same result.
                    return Solution(lam, x[:mb], x[mb:], energy, False, q > cap)
                trial = dual(xn[:mb], xn[mb:])
                evals += 1
                if trial[0] >= q + 1e-4 * float(proj @ (xn - x)) - 1e-14 * (1.0 + abs(q)):
                    res = trial
                    break
                t *= 0.5
            if res is not None:
                break
        if res is None:
            converged = bool(np.all(np.abs(proj) <= 1e6 * tol))
            break
        x = xn
        q, lam, S, zb, gb, gh, energy = res
        grad = np.concatenate([gb, gh])
        if q > cap:
            return Solution(lam, x[:mb], x[mb:], energy, False, True)
    return Solution(lam, x[:mb], x[mb:], energy, converged, q > cap)


def _step_cap(x: np.ndarray, step: np.ndarray) -> float:
    """The largest ``t <= 1`` with ``|t step_i| <= DUAL_STEP_GROWTH max(x_i, xbar)`` (``0``
    for a step that is not finite)."""
    pos = x[x > 0.0]
    if pos.shape[0] == 0:
        return 1.0
    room = DUAL_STEP_GROWTH * np.maximum(x, float(pos.mean()))
    with np.errstate(over="ignore", invalid="ignore"):
        worst = float((np.abs(step) / room).max())
    if not np.isfinite(worst):
        return 0.0  # a step that is not finite (singular Newton system): no step
    return 1.0 if worst <= 1.0 else 1.0 / worst


def _newton_step(H: np.ndarray, proj: np.ndarray, free: np.ndarray):
    """Newton ascent step of the dual on the ``free`` multipliers and its decrement."""
    every = bool(free.all())
    Hf = H.copy() if every else H[np.ix_(free, free)]
    diag = Hf.flat[:: Hf.shape[0] + 1]
    Hf.flat[:: Hf.shape[0] + 1] = diag - (1e-13 * np.abs(diag) + 1e-300)
    pf = proj if every else proj[free]
    try:
        sf = -np.linalg.solve(Hf, pf)
    except np.linalg.LinAlgError:
        sf = pf
    if every:
        return sf, float(pf @ sf)
    step = np.zeros(proj.shape[0])
    step[free] = sf
    return step, float(pf @ sf)


def _single_ball(G: np.ndarray, rows: Rows, energy_scale: float) -> Solution:
    """One functional, one ball, in closed form (``c`` the row's weight, ``g = Gamma``): for
    a position point it is the terminal touch of :func:`primitives.symbolic.terminal_touch`
    at the point's time (the multiplier there is ``mu / 2``)."""
    g = float(G[0, 0])
    c = float(rows.C_ball[0, 0])
    w = rows.w_ball[0]
    wn = float(np.sqrt(w @ w))
    r = float(rows.r_ball[0])
    # z = c lam - w and (g + mu c^2) lam = mu c w, so z = -w g / (g + mu c^2); |z| = r
    # gives mu = g (|w| / r - 1) / c^2 (zero when the coast already meets the ball).
    mu = 0.0 if wn <= r or c == 0.0 else g * (wn / r - 1.0) / (c * c)
    lam = (mu * c / (g + mu * c * c)) * w[None, :]
    energy = 0.5 * g * float(np.sum(lam * lam))
    cap = ENERGY_CAP * energy_scale
    return Solution(lam, np.array([mu]), np.zeros(0), energy, True, energy > cap)


def build_pieces(t0: float, tf: float, p0: np.ndarray, v0: np.ndarray, f: Functionals,
                 lam: np.ndarray) -> tuple[pc.Pieces, tuple[Cubic, ...]]:
    """The motion driven by ``u = sum_i lam_i rho_i`` from ``(p0, v0)`` over ``[t0, tf]``.

    Returns
    -------
    pieces : Pieces
        One cubic piece between consecutive points (and the last point and ``tf``).
    arcs : tuple of Cubic
        The same pieces as arcs; a piece on which the control vanishes (after the last
        position point, free terminal state) is a ``Coast``.
    """
    T = tf - t0
    inner = np.unique(f.tau[(f.tau > 0.0) & (f.tau < T)])
    br = np.concatenate(([0.0], inner, [T]))
    starts = br[:-1]
    kinds = np.zeros(starts.shape[0], dtype=int)
    P = responses(kinds, starts, f) @ lam + p0 + np.outer(starts, v0)
    V = responses(kinds + VEL, starts, f) @ lam + v0
    U0 = control_rows(starts, np.zeros(starts.shape[0], bool), f) @ lam
    active = (f.tau[None, :] >= br[1:, None])
    J = -((active & (f.kind[None, :] == POS)).astype(float) @ lam)
    arcs = []
    coeffs = np.empty((starts.shape[0], 4, p0.shape[0]))
    scale = 1e-14 * (1.0 + float(np.max(np.abs(lam))) * (1.0 + T))
    for k in range(starts.shape[0]):
        if float(np.max(np.abs(U0[k]))) <= scale and float(np.max(np.abs(J[k]))) <= scale:
            a = Coast._fast(t0 + br[k], t0 + br[k + 1], P[k], V[k])  # after the last point
        else:
            a = Cubic._from_state(t0 + br[k], t0 + br[k + 1], P[k], V[k], U0[k], J[k])
        arcs.append(a)
        coeffs[k] = a.coeffs
    return pc.Pieces(t0 + br, coeffs), tuple(arcs)
