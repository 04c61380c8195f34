"""Exact continuous-time checks of a candidate plan against every constraint of Problem 1.

A :class:`~planner.problem.Problem` holds the validated data of one replan;
:func:`check` answers, for a candidate
given as polynomial pieces, the largest task value ``g = |p - c|^2 - D^2``, the smallest
safety margin ``|p_j - p|^2 - 4R^2`` (and with whom), the largest speed and control, each
with the time it happens. Values come from real polynomial roots on the merged breakpoints
(:mod:`primitives.bounds`), never from sampling; when only feasibility is asked, Bernstein
bounds settle most pieces without any root.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from planner.params import Params
from planner.plans import ConstraintSummary
from planner.problem import Problem
from planner.tolerances import LIMIT_RTOL, SAFETY_ATOL, TASK_ATOL
from primitives import pieces as pc
from primitives import polynomial as poly
from primitives.bounds import grouped_max_lists, powers, upper_bounds

__all__ = ["check", "check_many", "summary_of", "slack_integral"]

#: Row layouts of checks kept for reuse (one per grid shape, constraint set and parameters;
#: every one-piece replan with the same horizon and neighbour count shares one).
LAYOUT_CACHE: int = 256


def _plan_on_grid(problem: Problem, plan: pc.Pieces, extra=None):
    """The plan and the stacked references (centre, then neighbours) on one grid.

    Returns ``grid (G + 1,)``, ``P (G, m1, d)`` and ``refs (1 + J, G, m1, d)`` (``P`` may be
    ``plan.coeffs`` itself: do not write into it)."""
    pgrid = problem.grid
    if extra is None and plan.breaks.shape[0] == 2:  # one piece: the problem's grid
        grid = pgrid
    else:
        grid = pc.union_breaks(pgrid, plan.breaks, *(() if extra is None else (extra,)))
        if grid.shape[0] == pgrid.shape[0] and np.array_equal(grid, pgrid):
            grid = pgrid
    refs = problem.refs
    m1 = max(plan.coeffs.shape[1], refs.shape[2])
    P = pc.on_grid(plan, grid, m1, copy=False)
    if grid is not pgrid:
        idx = pc.locate(pgrid, 0.5 * (grid[:-1] + grid[1:]))
        h = np.tile(grid[:-1] - pgrid[idx], refs.shape[0])
        refs = pc.shift(refs[:, idx].reshape((-1,) + refs.shape[2:]), h).reshape(
            (refs.shape[0], idx.shape[0]) + refs.shape[2:])
    if refs.shape[2] < m1:
        refs = pc.pad_degree(refs.reshape((-1,) + refs.shape[2:]), m1).reshape(
            refs.shape[:2] + (m1, refs.shape[3]))
    return grid, P, refs


@dataclass(frozen=True, slots=True)
class _Layout:
    """Which rows of the stacked constraint polynomials belong to which constraint.

    The groups are, in order, the task (its rows on the grid, or those from ``task_from``),
    safety (neighbour ``j``'s rows on the grid are ``j*G .. j*G + G - 1``), speed and
    control, the last three only when asked. ``sign`` and ``offsets(q)`` (``offset`` in the
    constant coefficient) turn the squared distances ``|p - c|^2, |p - p_j|^2`` (shape
    ``(1 + J, G, q)``) into the task and safety rows in place: ``g = |p - c|^2 - D^2`` and
    ``4R^2 - |p - p_j|^2``. Shared between checks (:func:`_layout` is cached): its arrays
    are read-only.
    """

    names: tuple
    sizes: list
    bounds: list
    floors: list
    decide: list
    strides: list
    h: np.ndarray
    hl: list
    sign: np.ndarray
    offset: np.ndarray
    scales: dict = field(default_factory=dict)  # scale(q) at q, offsets(q) at -q

    def scale(self, q: int) -> np.ndarray:
        """``h[:, None] ** arange(q)`` for :func:`primitives.bounds.bernstein` (kept per ``q``)."""
        out = self.scales.get(q)
        if out is None:
            out = powers(self.h, q)
            out.setflags(write=False)
            self.scales[q] = out
        return out

    def offsets(self, q: int) -> np.ndarray:
        """``offset`` as the constant coefficient of ``q``, shape ``(1 + J, 1, q)``."""
        out = self.scales.get(-q)
        if out is None:
            out = np.zeros(self.offset.shape + (q,))
            out[..., 0] = self.offset
            out.setflags(write=False)
            self.scales[-q] = out
        return out


@lru_cache(maxsize=LAYOUT_CACHE)
def _layout(R: float, D: float, v_max: float | None, u_max: float | None, hl: tuple, J: int,
            exact: bool, use_nb: bool, task_rows: tuple | None) -> _Layout:
    """The :class:`_Layout` of a check with the parameters ``R, D, v_max, u_max`` on a grid
    with interval lengths ``hl`` (a replan's one-piece grid is the same for every replan
    with the same horizon: cached)."""
    G = len(hl)
    h = np.array(hl)
    names, sizes, floors, hs = ["task"], [G], [-np.inf if exact else TASK_ATOL], [h]
    if task_rows is not None:
        sizes[0], hs[0] = len(task_rows), h[list(task_rows)]
    if use_nb:
        names.append("safety")
        sizes.append(J * G)
        floors.append(-np.inf if exact else SAFETY_ATOL)
        hs += [h] * J
    if exact or v_max is not None:
        names.append("speed")
        sizes.append(G)
        floors.append(-np.inf if exact else v_max**2 * (1.0 + LIMIT_RTOL) ** 2)
        hs.append(h)
    if exact or u_max is not None:
        names.append("control")
        sizes.append(G)
        floors.append(-np.inf if exact else u_max**2 * (1.0 + LIMIT_RTOL) ** 2)
        hs.append(h)
    # In bound mode a violated constraint is settled by any value over its limit (for
    # safety, once no other neighbour can be closer: its neighbour names the binding one).
    decide = [not exact] * len(names)
    # A safety row's owner is its neighbour; every other group has one owner.
    strides = [G if n == "safety" else sz for n, sz in zip(names, sizes, strict=True)]
    h_all = hs[0] if len(hs) == 1 else np.concatenate(hs)
    n_ref = 1 + (J if use_nb else 0)
    sign = np.full((n_ref, 1, 1), -1.0)
    sign[0] = 1.0
    offset = np.full((n_ref, 1), 4.0 * R * R)
    offset[0] = -(D * D)
    for a in (h_all, sign, offset):
        a.setflags(write=False)
    bounds = [0]
    for sz in sizes:
        bounds.append(bounds[-1] + sz)
    return _Layout(tuple(names), sizes, bounds, floors, decide, strides, h_all,
                   h_all.tolist(), sign, offset)


@dataclass(slots=True)
class _Rows:
    """The constraint polynomials of one candidate, ready for :func:`primitives.bounds.grouped_max`.

    ``blocks`` hold the rows of the groups of ``layout`` in order (the task and safety rows
    may share one block)."""

    blocks: list
    layout: _Layout
    grid: np.ndarray
    gl: list
    g: np.ndarray
    task_rows: np.ndarray | None
    end_only: bool
    G: int
    params: Params
    exact: bool


def _rows(problem: Problem, plan: pc.Pieces, exact: bool, neighbours: bool,
          task_from: float | None) -> _Rows:
    prm = problem.params
    extra = None if task_from is None else np.array([task_from])
    grid, P, refs = _plan_on_grid(problem, plan, extra)
    G = P.shape[0]
    J = refs.shape[0] - 1
    use_nb = neighbours and J > 0
    speed = exact or prm.v_max is not None
    control = exact or prm.u_max is not None
    task_rows, end_only = None, False
    if task_from is not None:
        task_rows = np.nonzero(grid[:-1] >= task_from - 1e-12 * (1.0 + abs(task_from)))[0]
        if task_rows.size == 0:  # only the final instant is asked
            task_rows, end_only = np.array([G - 1]), True
    gl = grid.tolist()
    hl = tuple([b - a for a, b in zip(gl[:-1], gl[1:], strict=True)])
    lay = _layout(prm.R, prm.D, prm.v_max, prm.u_max, hl, J, exact, use_nb,
                  None if task_rows is None else tuple(task_rows.tolist()))
    # |p - c|^2 and every |p - p_j|^2 in one go, then g and 4R^2 - |p - p_j|^2 in place.
    sq = pc.sqnorm(P[None] - (refs if use_nb else refs[:1]))
    sq *= lay.sign
    sq += lay.offsets(sq.shape[2])
    g = sq[0]
    if task_rows is None:
        blocks = [sq.reshape(-1, sq.shape[2])]
    else:
        blocks = [g[task_rows]] + ([sq[1:].reshape(J * G, -1)] if use_nb else [])
    if speed:
        blocks.append(pc.sqnorm(pc.derivative(P, 1)))
    if control:
        blocks.append(pc.sqnorm(pc.derivative(P, 2)))
    return _Rows(blocks, lay, grid, gl, g, task_rows, end_only, G, prm,
                 exact and task_from is None and neighbours)


def _assemble(r: _Rows, vals, taus, rows, bounds) -> ConstraintSummary:
    task, task_t = -np.inf, np.nan
    safety, safety_t, who = np.inf, np.nan, -1
    out = {"speed": (np.nan, np.nan), "control": (np.nan, np.nan)}
    for k, name in enumerate(r.layout.names):
        local = rows[k] - bounds[k]
        if name == "task":
            piece = local if r.task_rows is None else int(r.task_rows[local])
            if r.end_only:
                h = r.grid[-1:] - r.grid[-2:-1]
                task = float(poly.rowval(r.g[piece:piece + 1], h)[0])
                task_t = float(r.grid[-1])
            else:
                task, task_t = vals[k], r.gl[piece] + taus[k]
        elif name == "safety":
            who, piece = divmod(local, r.G)
            safety, safety_t = -vals[k], r.gl[piece] + taus[k]
        else:
            out[name] = (math.sqrt(max(vals[k], 0.0)), r.gl[local] + taus[k])
    return ConstraintSummary(task, task_t, safety, safety_t, who, out["speed"][0],
                             out["speed"][1], out["control"][0], out["control"][1],
                             r.params.v_max, r.params.u_max, r.exact)


def _stack(blocks: list) -> np.ndarray:
    """The rows of ``blocks`` (arrays ``(n_b, q_b)``) in one array, zero-padded to the
    largest ``q``."""
    if len(blocks) == 1:
        return blocks[0]
    q = max(x.shape[1] for x in blocks)
    if all(x.shape[1] == q for x in blocks):
        return np.concatenate(blocks)
    f_all = np.zeros((sum(x.shape[0] for x in blocks), q))
    k = 0
    for x in blocks:
        f_all[k:k + x.shape[0], : x.shape[1]] = x
        k += x.shape[0]
    return f_all


def _evaluate(all_rows: list[_Rows]) -> list[ConstraintSummary]:
    if len(all_rows) == 1:
        f_all = _stack(all_rows[0].blocks)
        lay = all_rows[0].layout
        h_all, hl, scale = lay.h, lay.hl, lay.scale(f_all.shape[1])
        bounds, floors, decide, strides = lay.bounds, lay.floors, lay.decide, lay.strides
    else:
        f_all = _stack([x for r in all_rows for x in r.blocks])
        lays = [r.layout for r in all_rows]
        h_all = np.concatenate([x.h for x in lays])
        hl, scale = None, None
        bounds = [0]
        for s in (s for x in lays for s in x.sizes):
            bounds.append(bounds[-1] + s)
        floors = [s for x in lays for s in x.floors]
        decide = [s for x in lays for s in x.decide]
        strides = [s for x in lays for s in x.strides]
    vals, taus, rows = grouped_max_lists(f_all, h_all, bounds, floors, decide,
                                                 strides, scale=scale, hl=hl)
    out, k = [], 0
    for r in all_rows:
        n = len(r.layout.names)
        out.append(_assemble(r, vals[k:k + n], taus[k:k + n], rows[k:k + n],
                             bounds[k:k + n + 1]))
        k += n
    return out


def check(problem: Problem, plan: pc.Pieces, *, exact: bool = True,
          neighbours: bool = True, task_from: float | None = None) -> ConstraintSummary:
    """Constraint values of the candidate ``plan`` over the horizon.

    Parameters
    ----------
    problem : Problem
    plan : Pieces
        The candidate's pieces on ``[t0, tf]``.
    exact : bool
        ``True``: every value is the exact extremum. ``False``: values on the safe side of
        their limit may be bounds only, values over it any value over it (cheaper; enough to
        decide feasibility and to name the closest neighbour).
    neighbours : bool
        Check the safety constraint (``False`` skips it and reports ``+inf``).
    task_from : float, optional
        Only ask the task constraint from this time on (a slack plan's recovery time).

    Notes
    -----
    All constraints go through one :func:`primitives.bounds.grouped_max` call: the task
    ``g``, ``4R^2 - |p - p_j|^2`` for every neighbour (its maximum is minus the smallest
    margin), ``|v|^2`` and ``|u|^2``, each scalar polynomial on each merged piece.
    """
    return _evaluate([_rows(problem, plan, exact, neighbours, task_from)])[0]


def check_many(items: Iterable[tuple[Problem, pc.Pieces]], *, exact: bool = True
               ) -> list[ConstraintSummary]:
    """:func:`check` for many ``(problem, plan)`` pairs with one batched extrema call."""
    items = list(items)
    if not items:
        return []
    return _evaluate([_rows(p, c, exact, True, None) for p, c in items])


def summary_of(problem: Problem, plan: pc.Pieces, chk: ConstraintSummary | None = None
               ) -> ConstraintSummary | Callable[[], ConstraintSummary]:
    """``chk`` if it is exact over the whole horizon, else a function computing that check
    (for :class:`planner.plans.Plan`, which evaluates it on first access)."""
    if chk is not None and chk.exact:
        return chk
    return lambda: check(problem, plan, exact=True)


def slack_integral(problem: Problem, plan: pc.Pieces) -> float:
    """Exact ``integral of max(g, 0) dt`` over the horizon (m^2 s)."""
    grid, P, refs = _plan_on_grid(problem, plan)
    h = np.diff(grid)
    g = pc.sqnorm(P - refs[0])
    g[:, 0] -= problem.params.D ** 2
    ub = upper_bounds(g, h)
    rows = np.nonzero(ub > 0.0)[0]
    if rows.size == 0:
        return 0.0
    total = 0.0
    roots = poly.real_roots_batch(g[rows], 0.0, h[rows])
    q = g.shape[1]
    integ = np.concatenate([np.zeros((g.shape[0], 1)), g / np.arange(1, q + 1)], axis=1)
    for n, r in enumerate(rows):
        pts = np.concatenate(([0.0], np.sort(roots[n][~np.isnan(roots[n])]), [h[r]]))
        pts = np.unique(pts)
        mid = 0.5 * (pts[:-1] + pts[1:])
        vals = poly.rowval(np.repeat(g[r:r + 1], mid.shape[0], 0), mid)
        F = poly.rowval(np.repeat(integ[r:r + 1], pts.shape[0], 0), pts)
        total += float(np.sum(np.where(vals > 0.0, np.diff(F), 0.0)))
    return total
