"""Tracking arcs: the boid rides a reference trajectory at a fixed offset.

On a task-tracking arc the boid keeps ``s = p_i - c_i`` fixed on the circle ``|s| = D``
(``u_i = c_i''``); on a safety-tracking arc it keeps ``p_i - p_j`` fixed at distance ``2R``
from a neighbour ``j`` (``u_i = u_j``). Both are ``p(t) = r(t) + offset`` for a reference
trajectory ``r``, so they share one evaluator; they are polynomial whenever the reference is.

Offset convention (the same as :mod:`primitives.junctions`): ``offset = p_i - r``. For the
safety arc the paper's ``s_ij = p_j - p_i`` is ``-offset`` (:attr:`SafetyTracking.separation`).

These arcs are exact optima only when the relative velocity is zero on entry (the entry
cubic of :func:`primitives.junctions.tracking_entries` ensures it); a general boundary arc
of ``|s| = D`` slides along the circle and is not represented here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .arcs import Arc, readonly
from .trajectory import Trajectory
from .validation import finite_array, interval

__all__ = ["TaskTracking", "SafetyTracking"]


def _reference(name: str, ref, t0: float, t1: float) -> Trajectory:
    if isinstance(ref, Arc):
        ref = Trajectory([ref])
    if not isinstance(ref, Trajectory):
        raise TypeError(f"{name} must be a Trajectory or an Arc, got {type(ref).__name__}")
    return ref.restrict(t0, t1)


@dataclass(frozen=True, slots=True)
class _Tracking(Arc):
    """Shared evaluator of ``p(t) = reference(t) + offset`` on ``[t0, t1]``."""

    reference: Trajectory = None  # type: ignore[assignment]
    offset: np.ndarray = None  # type: ignore[assignment]
    kind: ClassVar[str] = "tracking"

    def _setup(self, t0, t1, ref_name, ref, offset):
        t0, t1 = interval(t0, t1)
        ref = _reference(ref_name, ref, t0, t1)
        offset = finite_array("offset", offset, ndim=1)
        if offset.shape[0] != ref.dim:
            raise ValueError(f"offset must have shape ({ref.dim},), got shape {offset.shape}")
        object.__setattr__(self, "t0", t0)
        object.__setattr__(self, "t1", t1)
        object.__setattr__(self, "reference", ref)
        object.__setattr__(self, "offset", readonly(offset))

    @classmethod
    def _make(cls, t0, t1, ref: Trajectory, offset: np.ndarray):
        self = object.__new__(cls)
        object.__setattr__(self, "t0", float(t0))
        object.__setattr__(self, "t1", float(t1))
        object.__setattr__(self, "reference", ref)
        object.__setattr__(self, "offset", offset)
        return self

    @property
    def dim(self) -> int:
        return int(self.offset.shape[0])

    @property
    def is_polynomial(self) -> bool:
        return self.reference.is_polynomial

    def _eval(self, tau, order):
        out = self.reference._eval(self.t0 + tau, order)
        return out + self.offset if order == 0 else out

    def polynomial_pieces(self):
        """Pieces of the reference with the offset added (``NotImplementedError`` if the
        reference is not polynomial)."""
        if not self.is_polynomial:
            raise NotImplementedError(f"a {self.kind} arc of a non-polynomial reference is not "
                                      "polynomial in time")
        breaks, coeffs = self.reference.polynomial_pieces()
        coeffs = coeffs.copy()
        coeffs[:, 0] += self.offset
        return breaks, coeffs

    def _restrict(self, ta, tb):
        return type(self)._make(ta, tb, self.reference.restrict(ta, tb), self.offset)

    def energy(self) -> float:
        """``1/2 * integral |u|^2`` with ``u = r''``: the reference's own exact energy."""
        return self.reference.energy()


@dataclass(frozen=True, slots=True)
class TaskTracking(_Tracking):
    """Task-tracking arc ``p(t) = c(t) + offset``, ``u = c''``, ``|offset| = D``.

    Parameters
    ----------
    t0, t1 : float
    centre : Trajectory or Arc
        The neighbourhood centre ``c``; it must cover ``[t0, t1]`` and is stored restricted.
    offset : array, shape (d,)
        ``s = p - c``, held fixed.

    Examples
    --------
    >>> from primitives import TaskTracking, Trajectory
    >>> centre = Trajectory.coast(0.0, 2.0, p0=[0.0, 0.0], v0=[1.0, 0.0])
    >>> arc = TaskTracking(0.5, 2.0, centre, offset=[0.0, 1.0])
    >>> arc.kind, arc.centre.t0
    ('task-tracking', 0.5)
    >>> print(arc.position(1.0), arc.velocity(1.0), arc.control(1.0), arc.energy())
    [1. 1.] [1. 0.] [0. 0.] 0.0
    """

    kind: ClassVar[str] = "task-tracking"

    def __init__(self, t0, t1, centre, offset):
        self._setup(t0, t1, "centre", centre, offset)

    @property
    def centre(self) -> Trajectory:
        return self.reference


@dataclass(frozen=True, slots=True)
class SafetyTracking(_Tracking):
    """Safety-tracking arc ``p_i(t) = p_j(t) + offset``, ``u_i = u_j``, ``|offset| = 2R``.

    Parameters
    ----------
    t0, t1 : float
    other : Trajectory or Arc
        The neighbour's (predicted) trajectory ``p_j``; it must cover ``[t0, t1]``.
    offset : array, shape (d,)
        ``p_i - p_j``, held fixed; the paper's ``s_ij`` is ``-offset``.

    Examples
    --------
    >>> from primitives import Cubic, SafetyTracking, Trajectory
    >>> neighbour = Trajectory([Cubic(0.0, 2.0, [1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 0.0])])
    >>> arc = SafetyTracking(0.0, 2.0, neighbour, offset=[-0.5, 0.0])
    >>> print(arc.position(2.0), arc.control(2.0), arc.separation + 0.0)
    [2.5 0. ] [1. 0.] [0.5 0. ]
    >>> round(arc.energy(), 6)
    1.0
    """

    kind: ClassVar[str] = "safety-tracking"

    def __init__(self, t0, t1, other, offset):
        self._setup(t0, t1, "other", other, offset)

    @property
    def other(self) -> Trajectory:
        return self.reference

    @property
    def separation(self) -> np.ndarray:
        """The paper's ``s_ij = p_j - p_i = -offset``, shape (d,)."""
        return -self.offset
