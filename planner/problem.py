"""The problem of one replan: :class:`~planner.problem.Problem`.

The validated data of one call of :func:`planner.plan` -- the state at ``t0``, the horizon,
the predicted centre and neighbours as polynomial pieces stacked on one time grid
(:func:`primitives.pieces.stack_on_grid`), the parameters and an optional terminal state.
It is built once per call by :func:`planner.hybrid.prepare`; every candidate plan is then
checked against it (:func:`planner.feasibility.check`) and the touch-set method solves on
it (:mod:`planner.touchset`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from planner.params import Params
from primitives import pieces as pc

__all__ = ["Problem"]


@dataclass(frozen=True, slots=True)
class Problem:
    """One replan's data (already validated; internal to the planner).

    Attributes
    ----------
    t0, tf : float
        The horizon.
    p0, v0 : array, shape (d,)
    centre : Pieces
        Predicted centre on ``[t0, tf]``.
    neighbours : tuple of Pieces
        Predicted neighbours on ``[t0, tf]`` (a property: views of ``neighbour_grid``, made
        on first use, since most replans never need them one by one).
    params : Params
    terminal : tuple of two arrays (d,), or None
        Fixed terminal state ``(p_f, v_f)`` at ``tf``; ``(None, v_f)`` fixes the terminal
        velocity alone.
    grid : array, shape (G + 1,)
        Union of the breakpoints of the centre and the neighbours.
    centre_grid : array, shape (G, m + 1, d)
        Centre re-expanded on ``grid``.
    neighbour_grid : array, shape (J, G, m + 1, d)
        Neighbours re-expanded on ``grid``.
    refs : array, shape (1 + J, G, m + 1, d)
        The centre and the neighbours stacked (``centre_grid`` and ``neighbour_grid`` are
        views of it): every constraint of a candidate is computed against all of them at
        once.
    memo : dict
        What is derived from the problem alone and reused, filled on first use (the
        ``neighbours`` pieces, the references' squared distances from ``p0`` at ``t0``).
    """

    t0: float
    tf: float
    p0: np.ndarray
    v0: np.ndarray
    centre: pc.Pieces
    params: Params
    terminal: tuple[np.ndarray, np.ndarray] | None
    grid: np.ndarray
    centre_grid: np.ndarray
    neighbour_grid: np.ndarray
    refs: np.ndarray
    memo: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @classmethod
    def build(cls, t0: float, tf: float, p0: np.ndarray, v0: np.ndarray,
              parts: Sequence[tuple[np.ndarray, np.ndarray]], params: Params,
              terminal: tuple[np.ndarray | None, np.ndarray] | None = None,
              names: Sequence[str] | None = None) -> Problem:
        """Build from raw pieces ``parts = [centre, neighbour_0, ...]``, each
        ``(breaks, coeffs)`` (cut to the horizon and coasted past their ends here)."""
        grid, allc = pc.stack_on_grid(parts, t0, tf, names)
        if allc.shape[2] < 4:
            allc = pc.pad_degree(allc.reshape((-1,) + allc.shape[2:]), 4).reshape(
                allc.shape[:2] + (4, allc.shape[3]))
        cg, ng = allc[0], allc[1:]
        return cls(t0, tf, p0, v0, pc.Pieces(grid, cg), params, terminal, grid, cg, ng, allc)

    def restricted(self, t0: float, tf: float, p0: np.ndarray, v0: np.ndarray, *,
                   keep: list[int] | None = None,
                   terminal: tuple[np.ndarray | None, np.ndarray] | None = None) -> Problem:
        """The same predictions on ``[t0, tf]`` (inside this horizon) from the state
        ``(p0, v0)``; with ``keep`` only those neighbours (indices into ``neighbours``)."""
        rows = range(self.refs.shape[0]) if keep is None else [0] + [1 + j for j in keep]
        parts = [(self.grid, self.refs[r]) for r in rows]
        return Problem.build(t0, tf, p0, v0, parts, self.params, terminal)

    @property
    def neighbours(self) -> tuple[pc.Pieces, ...]:
        out = self.memo.get("neighbours")
        if out is None:
            out = self.memo["neighbours"] = tuple(
                [pc.Pieces(self.grid, x) for x in self.neighbour_grid])
        return out

    @property
    def dim(self) -> int:
        return int(self.p0.shape[0])

    @property
    def horizon(self) -> float:
        return self.tf - self.t0

    def centre_at(self, t: float, order: int = 0) -> np.ndarray:
        return pc.evaluate(self.centre, t, order)
