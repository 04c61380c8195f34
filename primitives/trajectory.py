"""Continuous piecewise trajectories built from arcs, and the neighbourhood centre.

A :class:`Trajectory` is a sequence of arcs that meet in position and velocity; the control
may jump at a junction (the size of each jump is reported, which is how Theorem 1 is checked
on planner output). Evaluation is vectorised over time and uses the arc that starts at the
junction (right-continuous), the last arc at the final time.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from . import pieces as pc
from .arcs import Arc, Coast, PolynomialArc, readonly
from .tolerances import CONTINUITY_ATOL, CONTINUITY_RTOL, break_tol, instant_tol
from .validation import finite_scalar, interval

__all__ = ["Trajectory", "mean_trajectory"]


@dataclass(frozen=True, slots=True)
class Trajectory:
    """A continuous piecewise trajectory.

    Parameters
    ----------
    arcs : sequence of Arc
        Consecutive arcs: ``arcs[k].t1 == arcs[k + 1].t0`` and position and velocity agree
        there (within ``atol + rtol * scale``).
    atol, rtol : float
        Continuity tolerances.

    Examples
    --------
    >>> from primitives import Coast, Cubic, Trajectory
    >>> first = Cubic.between(0.0, [0.0, 0.0], [0.0, 0.0], 1.0, [1.0, 0.0], [1.0, 0.0])
    >>> traj = Trajectory([first, Coast(1.0, 3.0, p0=[1.0, 0.0], v0=[1.0, 0.0])])
    >>> traj.kinds, traj.junctions.tolist(), round(traj.energy(), 6)
    (('cubic', 'coast'), [1.0], 2.0)
    >>> print(traj.position([0.5, 1.0, 3.0]))
    [[0.375 0.   ]
     [1.    0.   ]
     [3.    0.   ]]
    >>> print(np.round(traj.control_jumps(), 6))
    [2.]
    >>> traj.restrict(0.5, 2.0).breaks.tolist()
    [0.5, 1.0, 2.0]
    >>> traj.extended(4.0).kinds
    ('cubic', 'coast', 'coast')
    """

    arcs: tuple[Arc, ...]
    breaks: np.ndarray

    def __init__(self, arcs: Sequence[Arc], *, atol: float = CONTINUITY_ATOL,
                 rtol: float = CONTINUITY_RTOL, _check: bool = True):
        arcs = tuple(arcs)
        if not arcs:
            raise ValueError("arcs must hold at least one arc, got an empty sequence")
        if _check:
            for k, arc in enumerate(arcs):
                if not isinstance(arc, Arc):
                    raise TypeError(f"arcs[{k}] must be an Arc, got {type(arc).__name__}")
            for k in range(len(arcs) - 1):
                a, b = arcs[k], arcs[k + 1]
                tol_t = break_tol(a.t1)
                if abs(a.t1 - b.t0) > tol_t:
                    raise ValueError(f"arcs[{k}] ends at t1={a.t1!r} but arcs[{k + 1}] starts "
                                     f"at t0={b.t0!r}")
                for name, fa, fb in (("position", a.position, b.position),
                                     ("velocity", a.velocity, b.velocity)):
                    xa, xb = fa(a.t1), fb(b.t0)
                    gap = float(np.max(np.abs(xa - xb)))
                    if gap > atol + rtol * float(np.max(np.abs(xa))):
                        raise ValueError(f"arcs[{k}] and arcs[{k + 1}] do not meet in {name} "
                                         f"at t={a.t1!r}: {xa.tolist()} vs {xb.tolist()}")
        object.__setattr__(self, "arcs", arcs)
        object.__setattr__(self, "breaks",
                           readonly([arcs[0].t0] + [a.t1 for a in arcs]))

    # -- basic facts -------------------------------------------------------------------
    @property
    def t0(self) -> float:
        return float(self.breaks[0])

    @property
    def t1(self) -> float:
        return float(self.breaks[-1])

    @property
    def junctions(self) -> np.ndarray:
        """Times where one arc hands over to the next, shape (len(arcs) - 1,)."""
        return self.breaks[1:-1]

    @property
    def kinds(self) -> tuple[str, ...]:
        return tuple(a.kind for a in self.arcs)

    @property
    def dim(self) -> int:
        return self.arcs[0].dim

    def energy(self) -> float:
        """Exact ``1/2 * integral of |u|^2`` over the trajectory."""
        return float(sum(a.energy() for a in self.arcs))

    def control_jumps(self) -> np.ndarray:
        """``|u(t+) - u(t-)|`` at every junction, shape (len(arcs) - 1,)."""
        return np.array([float(np.linalg.norm(b.control(b.t0) - a.control(a.t1)))
                         for a, b in zip(self.arcs[:-1], self.arcs[1:], strict=True)])

    # -- evaluation --------------------------------------------------------------------
    def _eval(self, t, order: int) -> np.ndarray:
        tt = np.asarray(t, dtype=float)
        if tt.ndim > 1:
            raise ValueError(f"t must be a scalar or a 1-D array, got shape {tt.shape}")
        if len(self.arcs) == 1:
            return self.arcs[0]._eval(_check_times(tt, self) - self.t0, order)
        tt = _check_times(tt, self)
        idx = np.clip(np.searchsorted(self.breaks, tt, side="right") - 1, 0, len(self.arcs) - 1)
        if tt.ndim == 0:
            arc = self.arcs[int(idx)]
            return arc._eval(tt - arc.t0, order)
        out = np.empty((tt.shape[0], self.dim))
        for k in np.unique(idx):
            m = idx == k
            arc = self.arcs[int(k)]
            out[m] = arc._eval(tt[m] - arc.t0, order)
        return out

    def position(self, t: ArrayLike) -> np.ndarray:
        """Position at ``t``: ``(d,)`` for scalar ``t``, ``(n, d)`` for ``(n,)``."""
        return self._eval(t, 0)

    def velocity(self, t: ArrayLike) -> np.ndarray:
        return self._eval(t, 1)

    def control(self, t: ArrayLike) -> np.ndarray:
        return self._eval(t, 2)

    # -- pieces and editing ------------------------------------------------------------
    @property
    def is_polynomial(self) -> bool:
        return all(a.is_polynomial for a in self.arcs)

    def polynomial_pieces(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact position pieces: ``breaks (M+1,)`` and ``coeffs (M, m+1, d)``.

        Coefficients are ascending in the local time of each piece; lower-degree pieces
        are zero-padded to the highest degree present.
        """
        breaks, coeffs = [self.t0], []
        for a in self.arcs:
            b, c = a.polynomial_pieces()
            breaks.extend(b[1:].tolist())
            coeffs.extend(list(c))
        m = max(c.shape[0] for c in coeffs)
        out = np.zeros((len(coeffs), m, self.dim))
        for k, c in enumerate(coeffs):
            out[k, : c.shape[0]] = c
        return np.array(breaks), out

    def restrict(self, ta: float, tb: float) -> Trajectory:
        """The same motion on ``[ta, tb]``, a sub-interval of ``[t0, t1]``."""
        ta, tb = interval(ta, tb, names=("ta", "tb"))
        tol = break_tol(self.t0, self.t1)
        if ta < self.t0 - tol or tb > self.t1 + tol:
            raise ValueError(f"[ta, tb] = [{ta!r}, {tb!r}] is not inside "
                             f"[t0, t1] = [{self.t0!r}, {self.t1!r}]")
        ta, tb = max(ta, self.t0), min(tb, self.t1)
        out = []
        for a in self.arcs:
            lo, hi = max(a.t0, ta), min(a.t1, tb)
            if hi - lo > instant_tol(lo):
                out.append(a._restrict(lo, hi))
        if not out:  # [ta, tb] is narrower than the time tolerance inside one arc
            k = int(np.clip(np.searchsorted(self.breaks, ta, side="right") - 1, 0,
                            len(self.arcs) - 1))
            out.append(self.arcs[k]._restrict(ta, tb))
        return Trajectory(out, _check=False)

    def extended(self, t_end: float) -> Trajectory:
        """This trajectory followed by a coast up to ``t_end`` (unchanged if ``t_end <= t1``)."""
        t_end = finite_scalar("t_end", t_end)
        if t_end <= self.t1 + instant_tol(self.t1):
            return self
        tail = Coast._fast(self.t1, t_end, self.position(self.t1), self.velocity(self.t1))
        return Trajectory(self.arcs + (tail,), _check=False)

    def then(self, other: Trajectory) -> Trajectory:
        """Concatenation: ``other`` must start where and when this trajectory ends."""
        return Trajectory(self.arcs + other.arcs)

    @classmethod
    def coast(cls, t0: float, t1: float, p0: ArrayLike, v0: ArrayLike) -> Trajectory:
        """A single coasting arc.

        Examples
        --------
        >>> from primitives import Trajectory
        >>> centre = Trajectory.coast(0.0, 3.0, p0=[0.0, 0.0], v0=[1.0, 0.0])
        >>> centre.kinds, centre.t1, centre.position(3.0).tolist()
        (('coast',), 3.0, [3.0, 0.0])
        """
        return cls([Coast(t0, t1, p0, v0)])


def _check_times(tt: np.ndarray, traj: Trajectory) -> np.ndarray:
    if tt.size and not np.all(np.isfinite(tt)):
        raise ValueError(f"t must be finite, got {tt!r}")
    tol = break_tol(traj.t0, traj.t1)
    if tt.size and (np.min(tt) < traj.t0 - tol or np.max(tt) > traj.t1 + tol):
        raise ValueError(f"t must lie in [t0, t1] = [{traj.t0!r}, {traj.t1!r}], got values "
                         f"in [{float(np.min(tt))!r}, {float(np.max(tt))!r}]")
    return np.clip(tt, traj.t0, traj.t1)


def mean_trajectory(trajectories: Sequence[Trajectory]) -> Trajectory:
    """The pointwise mean of several polynomial trajectories (the neighbourhood centre).

    ``c(t) = (1/k) * sum_j p_j(t)`` on the common interval ``[max t0, min t1]``, as exact
    polynomial pieces on the union of all breakpoints.

    Parameters
    ----------
    trajectories : sequence of Trajectory, length k >= 1, all of the same dimension.

    Examples
    --------
    >>> from primitives import Trajectory, mean_trajectory
    >>> a = Trajectory.coast(0.0, 2.0, p0=[0.0, 0.0], v0=[1.0, 0.0])
    >>> b = Trajectory.coast(0.5, 3.0, p0=[0.0, 2.0], v0=[0.0, -1.0])
    >>> c = mean_trajectory([a, b])
    >>> c.t0, c.t1
    (0.5, 2.0)
    >>> print(c.position(1.0), a.position(1.0) / 2 + b.position(1.0) / 2)
    [0.5  0.75] [0.5  0.75]
    """
    trajs = list(trajectories)
    if not trajs:
        raise ValueError("trajectories must hold at least one Trajectory, got none")
    for k, tr in enumerate(trajs):
        if not isinstance(tr, Trajectory):
            raise TypeError(f"trajectories[{k}] must be a Trajectory, got {type(tr).__name__}")
    d = trajs[0].dim
    if any(tr.dim != d for tr in trajs):
        raise ValueError(f"trajectories must share one dimension, got {[t.dim for t in trajs]}")
    lo = max(tr.t0 for tr in trajs)
    hi = min(tr.t1 for tr in trajs)
    if not hi > lo:
        raise ValueError(f"trajectories share no time interval: latest start {lo!r}, "
                         f"earliest end {hi!r}")
    pieces = [pc.Pieces(*tr.polynomial_pieces()) for tr in trajs]
    grid = pc.union_breaks(*(p.breaks for p in pieces), lo=lo, hi=hi)
    m = max(p.coeffs.shape[1] for p in pieces)
    total = sum(pc.on_grid(p, grid, m) for p in pieces) / len(trajs)
    arcs = [PolynomialArc._make(a, b, c)
            for a, b, c in zip(grid[:-1].tolist(), grid[1:].tolist(), total, strict=True)]
    return Trajectory(arcs, _check=False)
