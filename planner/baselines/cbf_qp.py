"""Reactive constraint-driven flocking: one small CBF quadratic program per boid per step.

References
----------
G. Notomista and M. Egerstedt, "Constraint-driven coordinated control of multi-robot
systems," *Proc. American Control Conference*, 2019 (minimum-energy control subject to
control-barrier-function constraints that encode the task).
T. Ibuki, S. Wilson, J. Yamauchi, M. Fujita and M. Egerstedt, "Optimization-based distributed
flocking control for multiple rigid bodies," *IEEE Robotics and Automation Letters*, vol. 5,
no. 2, pp. 1891-1898, 2020 (flocking as a CBF-QP with slack-relaxed aggregation).
Q. Nguyen and K. Sreenath, "Exponential control barrier functions for enforcing high
relative-degree safety-critical constraints," *Proc. American Control Conference*, 2016
(the second-order condition used below).
L. Wang, A. D. Ames and M. Egerstedt, "Safety barrier certificates for collisions-free
multirobot systems," *IEEE Transactions on Robotics*, vol. 33, no. 3, pp. 661-674, 2017
(the reciprocal split of a pairwise condition).

Model and constraints
---------------------
Double integrator ``p' = v, v' = u``. Every barrier below has relative degree two, so the
exponential CBF condition with a double pole at ``-lam``,

    h'' + 2 lam h' + lam^2 h >= 0,                                          (ECBF)

is imposed. Held along the motion it makes ``psi = h' + lam h`` obey ``psi' + lam psi >= 0``,
so ``psi >= 0`` and then ``h >= 0`` stay true in continuous time -- provided they hold
initially: a pair that starts inside ``2R + margin`` or closes in faster than
``h' >= -lam h`` allows is not covered (the condition then only pushes it back
exponentially). Boid ``i``
knows its neighbours' positions and velocities and assumes that they keep their current
velocity (zero acceleration) -- the standard reactive assumption. Writing
``s_j = p_j - p_i``, ``w_j = v_j - v_i`` (so ``s_j'' = -u_i``):

* safety, hard, for every neighbour ``j`` (and, with ``safety="sensed"``, every other boid
  within :meth:`CBFQP.sensing_radius`, see :mod:`planner.baselines._base`):
  ``h_ij = |s_j|^2 - rho^2`` with ``rho = 2R + margin``, ``h' = 2 s.w``,
  ``h'' = 2|w|^2 - 2 s.u_i``, so (ECBF) reads

      2 s_j . u_i <= 2|w_j|^2 + 4 lam s_j.w_j + lam^2 h_ij;

  with ``reciprocal=True`` and ``i`` in ``N_j`` as well, each of the two boids takes half of
  the right-hand side (Wang, Ames and Egerstedt 2017): when both apply it, their two
  conditions add up to the pair's (ECBF) with the true relative acceleration;
* aggregation, soft: ``h_i = D^2 - |e_i|^2`` with ``e_i = p_i - c_i``, ``c_i`` the mean
  position of the ``k`` neighbours and ``e_i' = v_i - vbar_i``, ``e_i'' = u_i``:

      2 e_i . u_i - delta <= -2|e_i'|^2 - 4 mu e_i.e_i' + mu^2 h_i,      delta = slack;

* speed (only with ``v_max``), hard, relative degree one:
  ``2 v_i . u_i <= gamma (v_max^2 - |v_i|^2)``;
* control (only with ``u_max``), hard: ``|u_i| <= u_max`` by an inner polygonal
  approximation -- in 2-D the regular ``polygon_sides``-gon inscribed in the circle
  (vertices on it), in other dimensions the inscribed cube ``|u_m| <= u_max / sqrt(d)``.

Per boid the QP is ``min |u|^2 + slack_weight * delta^2`` subject to these half-spaces,
solved exactly by :func:`planner.baselines.small_qp.min_norm_qp` with
``x = (u, sqrt(slack_weight) delta)`` (first without the polygon; if that optimum lies
outside it, again with it). If the hard rows admit no point (two neighbours closing in from
opposite sides, too little ``u_max`` to brake, coincident boids) the safety and speed rows
are relaxed by one more slack ``sigma`` penalised by ``relax_weight``
(``min |u|^2 + w delta^2 + relax_weight sigma^2``; the polygon stays hard), the boid's
status is :data:`RELAXED` and ``relaxation = sigma`` reports by how much (in the rows'
units, acceleration times length). The result is always finite.

Discretisation
--------------
(ECBF) guarantees safety only for a control that is re-evaluated continuously and for
neighbours that really do not accelerate. With a zero-order hold of length ``dt`` the control
is frozen while ``s(tau) = s + w tau + (u_j - u_i) tau^2 / 2`` evolves, so the condition holds
at the start of the step but can fail inside it; the neglected neighbour acceleration adds
``2 s.u_j`` to ``h''``. Both errors shrink with ``lam dt`` and ``u_max dt^2`` and are
absorbed by ``margin``, which inflates the safety distance the CBF defends. Without it, the
tests' runs with ``dt = 0.05`` ended inside ``2R`` (by 5e-4 in a run with two relaxed QPs,
by 0.017 in one with ~130 relaxed boid-steps); with
the default ``margin = 0.1 R``, ``lam = 4`` (``lam dt = 0.2``), ``u_max = 5`` and random
30-boid flocks, every pair stayed beyond ``2R`` at the step boundaries and, checked exactly on
the step polynomials, inside the steps too (see the tests). That is evidence for these
settings, not a certified discrete-time guarantee; boids whose hard rows were infeasible (see
above) have no guarantee at all.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from planner.baselines._base import BaselineController
from planner.baselines._limits import clip_controls
from planner.baselines.small_qp import _solve
from primitives.validation import integer_at_least, nonnegative_scalar, positive_scalar

__all__ = ["QPStatus", "OPTIMAL", "RELAXED", "CBFConstraints", "CBFQPSolution", "CBFQP"]


class QPStatus(IntEnum):
    """Per-boid outcome of the CBF-QP."""

    #: The QP with hard safety, speed and control rows was solved exactly.
    OPTIMAL = 0
    #: The hard rows were jointly infeasible; safety and speed were relaxed (see ``relaxation``).
    RELAXED = 1


OPTIMAL = QPStatus.OPTIMAL
RELAXED = QPStatus.RELAXED


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, slots=True)
class CBFConstraints:
    """The half-spaces of every boid's QP: ``A u + slack_coef * delta <= b``.

    Row order: ``k`` safety rows (neighbour order; with ``safety="sensed"`` followed by
    the sensed boids' rows, padded with ``0 <= 1``), the aggregation row, then the speed
    row (if ``v_max``), then the control rows (if ``u_max``).

    Attributes
    ----------
    A : ndarray, shape (N, m, d)
        Coefficients of the boid's control ``u_i``.
    slack_coef : ndarray, shape (N, m)
        Coefficient of the aggregation slack ``delta`` (``-1`` in the aggregation row, else 0).
    b : ndarray, shape (N, m)
        Right-hand sides.
    kinds : tuple of str, length m
        ``"safety"``, ``"aggregation"``, ``"speed"`` or ``"control"`` for every row.
    hard : ndarray of bool, shape (m,)
        Rows that must hold (all but the slack-relaxed aggregation row, which also holds
        given its slack).
    """

    A: np.ndarray
    slack_coef: np.ndarray
    b: np.ndarray
    kinds: tuple[str, ...]
    hard: np.ndarray

    def residuals(self, u: ArrayLike, delta: ArrayLike) -> np.ndarray:
        """``A u + slack_coef * delta - b``, shape (N, m); ``<= 0`` where satisfied.

        Parameters
        ----------
        u : array_like, shape (N, d)
        delta : array_like, shape (N,)
        """
        u = np.asarray(u, dtype=float)
        delta = np.asarray(delta, dtype=float)
        return np.einsum("nmd,nd->nm", self.A, u) + self.slack_coef * delta[:, None] - self.b


@dataclass(frozen=True, slots=True)
class CBFQPSolution:
    """Solutions of the per-boid CBF-QPs.

    Attributes
    ----------
    controls : ndarray, shape (N, d)
        ``u_i``, with ``|u_i| <= u_max``.
    slack : ndarray, shape (N,)
        Aggregation slack ``delta_i >= 0``.
    relaxation : ndarray, shape (N,)
        Relaxation ``sigma_i >= 0`` of the hard rows; 0 where the status is OPTIMAL.
    status : ndarray of int8, shape (N,)
        :class:`QPStatus` per boid.
    message : str
        Summary (how many boids needed the relaxation).
    """

    controls: np.ndarray
    slack: np.ndarray
    relaxation: np.ndarray
    status: np.ndarray
    message: str

    @property
    def n_relaxed(self) -> int:
        """Number of boids whose hard constraints had to be relaxed."""
        return int(np.count_nonzero(self.status == RELAXED))


@dataclass(frozen=True, slots=True, kw_only=True)
class CBFQP(BaselineController):
    """Reactive minimum-energy CBF-QP flocking (Notomista & Egerstedt 2019; Ibuki et al. 2020).

    Parameters
    ----------
    R : float
        Boid radius (``> 0``); safety distance ``2R``.
    D : float
        Flocking radius (``> 0``): the aggregation barrier keeps ``|p_i - c_i| <= D``.
    v_max, u_max : float or None
        Speed and control limits (``None`` = unlimited), enforced inside the QP as described
        in :mod:`planner.baselines.cbf_qp`.
    safety_gain : float
        ``lam > 0`` [1/time] of the safety ECBF (double pole at ``-lam``); default 4.0.
    aggregation_gain : float
        ``mu > 0`` [1/time] of the aggregation ECBF; default 1.0.
    speed_gain : float
        ``gamma > 0`` [1/time] of the speed CBF; default 5.0.
    slack_weight : float
        Weight ``> 0`` of ``delta^2`` against ``|u|^2``; default 10.0.
    relax_weight : float
        Weight ``> 0`` of the relaxation of infeasible hard rows; default 1e6.
    margin : float or None
        ``>= 0`` [length] added to ``2R`` in the safety barrier (ZOH discretisation margin);
        default ``None`` means ``0.1 R``.
    polygon_sides : int
        Sides (``>= 4``) of the inscribed polygon approximating ``|u| <= u_max`` in 2-D;
        default 16 (keeps at least ``cos(pi/16) = 98.1%`` of the disc radius).
    reciprocal : bool
        Share mutual safety conditions half and half (see the module notes); default False,
        each boid takes full responsibility assuming its neighbours do not accelerate.
    """

    D: float
    safety_gain: float = 4.0
    aggregation_gain: float = 1.0
    speed_gain: float = 5.0
    slack_weight: float = 10.0
    relax_weight: float = 1e6
    margin: float | None = None
    polygon_sides: int = 16
    reciprocal: bool = False

    SCENARIO_FIELDS: ClassVar[tuple[str, ...]] = ("R", "D", "v_max", "u_max")

    def __post_init__(self) -> None:
        BaselineController.__post_init__(self)
        for name in ("D", "safety_gain", "aggregation_gain", "speed_gain", "slack_weight",
                     "relax_weight"):
            self._set(name, positive_scalar(name, getattr(self, name)))
        self._set("margin", 0.1 * self.R if self.margin is None
                  else nonnegative_scalar("margin", self.margin))
        self._set("polygon_sides", integer_at_least("polygon_sides", self.polygon_sides, 4))
        if not isinstance(self.reciprocal, bool | np.bool_):
            raise TypeError(f"reciprocal must be a bool, got reciprocal={self.reciprocal!r}")
        self._set("reciprocal", bool(self.reciprocal))

    # ---------------------------------------------------------------- constraints
    def _control_rows(self, d: int) -> tuple[np.ndarray, np.ndarray]:
        """Rows ``(A, b)`` of the inner approximation of ``|u| <= u_max`` (cyclic in 2-D)."""
        if self.u_max is None:
            return np.zeros((0, d)), np.zeros(0)
        if d == 2:
            m = self.polygon_sides
            theta = 2.0 * np.pi * np.arange(m) / m
            A = np.stack([np.cos(theta), np.sin(theta)], axis=1)
            return A, np.full(m, self.u_max * np.cos(np.pi / m))
        A = np.concatenate([np.eye(d), -np.eye(d)])
        return A, np.full(2 * d, self.u_max / np.sqrt(d))

    def _rows(self, p: np.ndarray, v: np.ndarray, nb: np.ndarray):
        N, d = p.shape
        k = nb.shape[1]
        lam, mu = self.safety_gain, self.aggregation_gain
        rho = 2.0 * self.R + self.margin
        s = p[nb] - p[:, None, :]                                   # (N, k, d)
        w = v[nb] - v[:, None, :]
        hs = np.einsum("nkd,nkd->nk", s, s) - rho * rho
        bs = 2.0 * np.einsum("nkd,nkd->nk", w, w) + 4.0 * lam * np.einsum("nkd,nkd->nk", s, w) \
            + lam * lam * hs
        if self.reciprocal:
            mutual = np.any(nb[nb] == np.arange(N)[:, None, None], axis=-1)   # i in N_j
            bs = np.where(mutual, 0.5 * bs, bs)
        extra = self._extra(p, v, nb)
        if extra is not None:  # sensed boids: safety rows of their own (padding: 0 <= 1)
            idx, valid = extra
            se = p[idx] - p[:, None, :]
            we = v[idx] - v[:, None, :]
            he = np.einsum("nkd,nkd->nk", se, se) - rho * rho
            be = 2.0 * np.einsum("nkd,nkd->nk", we, we) \
                + 4.0 * lam * np.einsum("nkd,nkd->nk", se, we) + lam * lam * he
            s = np.concatenate([s, np.where(valid[..., None], se, 0.0)], axis=1)
            bs = np.concatenate([bs, np.where(valid, be, 1.0)], axis=1)
            k += idx.shape[1]
        e = p - p[nb].mean(axis=1)
        de = v - v[nb].mean(axis=1)
        ha = self.D * self.D - np.einsum("nd,nd->n", e, e)
        ba = -2.0 * np.einsum("nd,nd->n", de, de) - 4.0 * mu * np.einsum("nd,nd->n", e, de) \
            + mu * mu * ha
        A_parts = [2.0 * s, 2.0 * e[:, None, :]]
        b_parts = [bs, ba[:, None]]
        kinds = ["safety"] * k + ["aggregation"]
        if self.v_max is not None:
            A_parts.append(2.0 * v[:, None, :])
            b_parts.append((self.speed_gain * (self.v_max**2 - np.einsum("nd,nd->n", v, v)))
                           [:, None])
            kinds.append("speed")
        Ac, bc = self._control_rows(d)
        A_parts.append(np.broadcast_to(Ac, (N, *Ac.shape)))
        b_parts.append(np.broadcast_to(bc, (N, bc.shape[0])))
        kinds += ["control"] * bc.shape[0]
        A = np.concatenate(A_parts, axis=1)
        b = np.concatenate(b_parts, axis=1)
        slack = np.zeros(b.shape)
        slack[:, k] = -1.0
        return A, slack, b, tuple(kinds)

    def sensing_radius(self, positions: np.ndarray, velocities: np.ndarray) -> float:
        """Where a safety row can first demand braking at the current speeds.

        A boid ``j`` closing head-on at the relative speed ``w = 2 max_i |v_i|`` has a
        non-positive right-hand side ``2 w^2 - 4 lam |s| w + lam^2 (|s|^2 - rho^2)`` of its
        safety row only for ``|s| <= (2 w + sqrt(2 w^2 + lam^2 rho^2)) / lam``; every boid
        within that distance gets a row.
        """
        lam = self.safety_gain
        rho = 2.0 * self.R + self.margin
        w = 2.0 * float(np.max(np.linalg.norm(velocities, axis=-1), initial=0.0))
        return float((2.0 * w + np.sqrt(2.0 * w * w + lam * lam * rho * rho)) / lam)

    def constraints(self, positions: ArrayLike, velocities: ArrayLike, neighbours: ArrayLike
                    ) -> CBFConstraints:
        """The half-spaces every boid's QP is given (see :class:`CBFConstraints`).

        Parameters
        ----------
        positions, velocities : array_like, shape (N, d)
        neighbours : array_like of int, shape (N, k)

        Returns
        -------
        CBFConstraints
        """
        p, v, nb = self._validated(positions, velocities, neighbours)
        A, slack, b, kinds = self._rows(p, v, nb)
        hard = np.array([kind != "aggregation" for kind in kinds])
        return CBFConstraints(_readonly(A), _readonly(slack), _readonly(b), kinds,
                              _readonly(hard))

    # ---------------------------------------------------------------- solve
    def solve(self, positions: ArrayLike, velocities: ArrayLike, neighbours: ArrayLike
              ) -> CBFQPSolution:
        """Solve every boid's QP exactly.

        Parameters
        ----------
        positions, velocities : array_like, shape (N, d)
            Flock state.
        neighbours : array_like of int, shape (N, k)
            Neighbour indices (never the boid itself).

        Returns
        -------
        CBFQPSolution
            Controls, slacks, relaxations and per-boid status.
        """
        p, v, nb = self._validated(positions, velocities, neighbours)
        A, slack, b, kinds = self._rows(p, v, nb)
        N, d = p.shape
        n_ctrl = sum(kind == "control" for kind in kinds)
        n_base = len(kinds) - n_ctrl
        ring = n_ctrl if d == 2 else 0
        sw = np.sqrt(self.slack_weight)
        G = np.concatenate([A, (slack / sw)[..., None]], axis=2)    # x = (u, sqrt(w) delta)

        x = np.zeros((N, d + 1))
        ok = np.zeros(N, dtype=bool)
        # phase 1: without the control rows; keep the optimum where it satisfies them
        r1 = _solve(G[:, :n_base], b[:, :n_base], 0)
        inside = r1.feasible.copy()
        if n_ctrl:
            viol = np.einsum("nmd,nd->nm", A[:, n_base:], r1.x[:, :d]) - b[:, n_base:]
            inside &= np.all(viol <= 0.0, axis=1)
        x[inside] = r1.x[inside]
        ok[inside] = True
        # phase 2: with the control rows, for the feasible boids the polygon cut off
        todo = r1.feasible & ~inside
        if todo.any():
            r2 = _solve(G[todo], b[todo], ring)
            idx = np.flatnonzero(todo)
            x[idx[r2.feasible]] = r2.x[r2.feasible]
            ok[idx[r2.feasible]] = True
        # fallback: relax the hard safety and speed rows with one penalised slack
        relaxation = np.zeros(N)
        bad = ~ok
        if bad.any():
            soft = np.array([kind in ("safety", "speed") for kind in kinds], dtype=float)
            col = -soft / np.sqrt(self.relax_weight)
            Gf = np.concatenate([G[bad], np.broadcast_to(col, (int(bad.sum()), len(kinds)))
                                 [..., None]], axis=2)
            xf = self._two_phase(Gf, b[bad], n_base, ring)
            x[bad] = xf[:, :d + 1]
            relaxation[bad] = np.maximum(xf[:, d + 1] / np.sqrt(self.relax_weight), 0.0)
        u = clip_controls(x[:, :d], self.u_max)
        delta = np.maximum(x[:, d] / sw, 0.0)
        status = np.where(ok, OPTIMAL, RELAXED).astype(np.int8)
        n_bad = int(bad.sum())
        message = "all QPs solved" if n_bad == 0 else (
            f"{n_bad} of {N} boids had jointly infeasible hard constraints; "
            "safety/speed rows relaxed")
        return CBFQPSolution(_readonly(u), _readonly(delta), _readonly(relaxation),
                             _readonly(status), message)

    @staticmethod
    def _two_phase(G: np.ndarray, h: np.ndarray, n_base: int, ring: int) -> np.ndarray:
        """Exact solution of an always-feasible batch: without the control rows first, then
        with them where that optimum violates them."""
        r1 = _solve(G[:, :n_base], h[:, :n_base], 0)
        x = np.array(r1.x)
        if G.shape[1] > n_base:
            viol = np.einsum("bmn,bn->bm", G[:, n_base:], x) - h[:, n_base:]
            todo = ~np.all(viol <= 0.0, axis=1) | ~r1.feasible
            if todo.any():
                r2 = _solve(G[todo], h[todo], ring)
                x[todo] = r2.x
        return x

    def _control(self, p: np.ndarray, v: np.ndarray, nb: np.ndarray) -> np.ndarray:
        return np.asarray(self.solve(p, v, nb).controls)
