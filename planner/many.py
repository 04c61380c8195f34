"""Many boids per call: :func:`plan_many`.

A flock replans many boids at the same instant, each against its own predicted centre and
neighbours. :func:`plan_many` returns the same plans as calling :func:`planner.plan` once per
boid, but batches the work that is the same for all of them:

1. every boid's data is validated and cut to the horizon (one
   :class:`~planner.feasibility.Problem` each; the arguments shared by all boids are checked
   once);
2. the coasting candidates of all boids are checked in one batched call (one Bernstein
   transform, one subdivision and one batch of companion-matrix roots for the whole flock,
   :func:`planner.feasibility.check_many`), in bound mode as :func:`planner.plan` does: the
   feasibility is exact, the plan's exact ``max_constraint`` is computed on first access;
3. for the boids whose coast is infeasible, the terminal-touch closed form
   (:func:`primitives.kernels.terminal_touch`, NumPy back end) is evaluated for all of them
   at once and checked in one more batched call;
4. only the boids left after that go through the full candidate search one by one.

In a flock most replans end at step 2 or 3, which is where the batching pays.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from planner import candidates as cd
from planner.feasibility import check_many
from planner.hybrid import _finish, _initial_state, _problem, prepare, solve_problem
from planner.params import Params
from planner.plans import Plan
from primitives import kernels
from primitives import pieces as pc
from primitives.arcs import Cubic
from primitives.trajectory import Trajectory
from primitives.validation import finite_array

__all__ = ["plan_many"]


def plan_many(p0: ArrayLike, v0: ArrayLike, *, t0: float, centres: Sequence[Trajectory],
              params: Params, neighbours: Sequence[Sequence[Trajectory]] | None = None,
              horizon: float | None = None,
              terminals: tuple[ArrayLike, ArrayLike] | None = None,
              local_search: bool = True) -> list[Plan]:
    """Plan N boids at ``t0`` (the batched form of :func:`planner.plan`).

    Parameters
    ----------
    p0, v0 : array, shape (N, d)
        States at ``t0``.
    t0 : float
    centres : sequence of N Trajectory
        Predicted centre of every boid.
    params : Params
    neighbours : sequence of N sequences of Trajectory, optional
        Predicted neighbours of every boid (safety).
    horizon : float, optional
    terminals : (p_f (N, d), v_f (N, d)), optional
        Fixed terminal states; rows of NaN leave that boid's terminal state free.
    local_search : bool
        The drop search on touch-set plans with safety points, as in :func:`planner.plan`.

    Returns
    -------
    list of Plan
        ``plans[i]`` is what ``plan(p0[i], v0[i], ...)`` returns.

    Examples
    --------
    >>> from planner import Params, plan, plan_many
    >>> from primitives import Trajectory
    >>> params = Params(R=0.25, D=1.0, k=6, alpha=10.0, horizon=3.0)
    >>> centre = Trajectory.coast(0.0, 3.0, p0=[0.0, 0.0], v0=[1.0, 0.0])
    >>> p0 = np.array([[0.5, 0.0], [-0.5, 0.0]]); v0 = np.array([[0.0, 0.5], [1.0, 0.0]])
    >>> plans = plan_many(p0, v0, t0=0.0, centres=[centre, centre], params=params)
    >>> [(p.status, round(p.energy, 4)) for p in plans]
    [('optimal', 0.2038), ('optimal', 0.0)]
    >>> one = plan(p0[0], v0[0], t0=0.0, centre=centre, params=params)
    >>> round(one.energy, 4) == round(plans[0].energy, 4)
    True
    """
    P0 = finite_array("p0", p0, ndim=2)
    N, d = P0.shape
    V0 = finite_array("v0", v0, shape=(N, d))
    if len(centres) != N:
        raise ValueError(f"centres must hold one Trajectory per boid ({N}), got {len(centres)}")
    nbs = [()] * N if neighbours is None else list(neighbours)
    if len(nbs) != N:
        raise ValueError(f"neighbours must hold one sequence per boid ({N}), got {len(nbs)}")
    terms = [None] * N
    if terminals is not None:
        pf = np.asarray(terminals[0], dtype=float)
        vf = np.asarray(terminals[1], dtype=float)
        if pf.shape != (N, d) or vf.shape != (N, d):
            raise ValueError(f"terminals must be two arrays of shape {(N, d)}, got "
                             f"{pf.shape} and {vf.shape}")
        terms = [None if np.any(np.isnan(pf[i])) or np.any(np.isnan(vf[i]))
                 else (pf[i], vf[i]) for i in range(N)]
    if N == 0:
        return []
    # What prepare checks once per call of plan is checked once for the whole batch.
    first = prepare(P0[0], V0[0], t0=t0, centre=centres[0], params=params, neighbours=nbs[0],
                    horizon=horizon, terminal=terms[0])
    problems = [first] + [_problem(P0[i], V0[i], first.t0, first.tf, centres[i], nbs[i],
                                   params, terms[i]) for i in range(1, N)]
    plans: list[Plan | None] = [None] * N
    easy = []
    for i, pr in enumerate(problems):
        g0, m0, task_lost, safety_lost = _initial_state(pr)
        if pr.terminal is None and g0 <= 0.0 and not task_lost and m0 >= 0.0 \
                and not safety_lost:
            easy.append(i)
    # Step 2: every coast at once.
    coasts = {i: cd.coast(problems[i]) for i in easy}
    checks = check_many([(problems[i], coasts[i].pieces) for i in easy], exact=False)
    left = []
    for i, chk in zip(easy, checks, strict=True):
        if chk.feasible:
            plans[i] = _finish(problems[i], coasts[i], chk, "optimal",
                               "coast: cheapest feasible of 1 candidates (certified optimal)",
                               True)
        else:
            left.append(i)
    # Step 3: the terminal touch of the rest, closed form vectorised over boids.
    touches = _terminal_touches([problems[i] for i in left])
    have = [(i, c) for i, c in zip(left, touches, strict=True) if c is not None]
    checks = check_many([(problems[i], c.pieces) for i, c in have], exact=False)
    for (i, cand), chk in zip(have, checks, strict=True):
        if chk.feasible:
            plans[i] = _finish(problems[i], cand, chk, "optimal",
                               "terminal-touch: cheapest feasible of 2 candidates (certified "
                               "optimal)", True)
    # Step 4: the full search for whoever is left.
    for i in range(N):
        if plans[i] is None:
            plans[i] = solve_problem(problems[i], local_search=local_search)
    return plans  # type: ignore[return-value]


def _terminal_touches(problems) -> list[cd.Candidate | None]:
    """Terminal-touch candidates of several boids (``None`` where the coast ends inside)."""
    if not problems:
        return []
    T = np.array([pr.horizon for pr in problems])
    P0 = np.stack([pr.p0 for pr in problems])
    V0 = np.stack([pr.v0 for pr in problems])
    last = np.stack([pr.centre.coeffs[-1] for pr in problems])  # (n, m + 1, d)
    h = np.array([pr.centre.breaks[-1] - pr.centre.breaks[-2] for pr in problems])
    cf = last[:, -1].copy()
    for k in range(last.shape[1] - 2, -1, -1):
        cf = cf * h[:, None] + last[:, k]
    W = P0 + V0 * T[:, None] - cf
    Wn = np.sqrt(np.sum(W * W, axis=1))
    D = np.array([pr.params.D for pr in problems])
    ok = Wn > D
    out: list[cd.Candidate | None] = [None] * len(problems)
    if not np.any(ok):
        return out
    a, b, _, _ = kernels.terminal_touch()(T[ok, None], W[ok], Wn[ok, None], D[ok, None])
    a = np.broadcast_to(np.asarray(a, dtype=float), W[ok].shape)
    b = np.broadcast_to(np.asarray(b, dtype=float), W[ok].shape)
    for n, i in enumerate(np.nonzero(ok)[0]):
        pr = problems[i]
        arc = Cubic._from_state(pr.t0, pr.tf, pr.p0, pr.v0, b[n], a[n])
        out[i] = cd.Candidate("terminal-touch", (arc,),
                              pc.Pieces(np.array([arc.t0, arc.t1]), arc.coeffs[None]),
                              arc.energy(), True)
    return out
