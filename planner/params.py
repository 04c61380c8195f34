"""Parameters of the single-boid planning problem (the paper's Problem 1).

One frozen, validated record holds everything that is the same for every replan of a boid:
the boid radius ``R`` (safety: ``|p_j - p_i| >= 2R``), the flocking radius ``D`` (task:
``|p_i - c_i| <= D``), the neighbourhood size ``k``, the slack weight ``alpha`` of the soft
task constraint, the optional speed and control limits, and the default planning horizon.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

from primitives.validation import (
    integer_at_least,
    nonnegative_scalar,
    optional_positive,
    positive_scalar,
)

__all__ = ["Params"]


@dataclass(frozen=True, slots=True)
class Params:
    """Validated parameters of Problem 1.

    Parameters
    ----------
    R : float
        Boid radius, ``R > 0``; two boids must stay at least ``2R`` apart.
    D : float
        Flocking radius, ``D > 0``; a boid must stay within ``D`` of its neighbourhood
        centre. ``D < 2R`` is an error with ``k == 1`` and a warning with ``k >= 2`` (see
        the notes).
    k : int
        Neighbourhood size (k nearest other boids), ``k >= 1``.
    alpha : float
        Weight of the slack term ``(alpha / 2) * integral of max(g, 0)`` of the soft task
        constraint, ``alpha >= 0`` (``0`` makes the task constraint free when it is relaxed).
    v_max, u_max : float or None
        Speed and control limits, ``> 0`` when given; ``None`` means unlimited.
    horizon : float
        Default planning horizon ``tf - t0`` in seconds, ``> 0``.

    Raises
    ------
    TypeError, ValueError
        Naming the field and the offending value.

    Warns
    -----
    UserWarning
        ``D < 2R`` with ``k >= 2`` (see the notes).

    Notes
    -----
    How small ``D`` may be follows from safety. Every neighbour ``p_j`` of a boid at ``p``
    is at least ``2R`` away from it (``|p_j - p| >= 2R``, and the neighbours are at least
    ``2R`` apart from each other), and the centre is their mean
    ``c = (1/k) sum_j p_j``:

    * ``k == 1``: the centre *is* the neighbour, so ``|p - c| >= 2R`` whenever the boid is
      safe. The task ``|p - c| <= D`` and safety cannot both hold with ``D < 2R``: a
      ``ValueError``.
    * ``k >= 2``: the mean of ``k`` points outside the ball of radius ``2R`` around ``p``
      can be ``p`` itself (two neighbours on opposite sides, ``4R`` apart), so any
      ``D > 0`` can hold, and is kept. But only for a boid whose neighbours surround it
      nearly symmetrically: where they all lie on one side of it, as at the edge of a
      flock, the centre is pulled towards them (by about ``1.15 R`` for a boid on the
      straight edge of a hexagonal lattice of spacing ``2R`` with ``k = 6``, more at a
      corner), and a small ``D`` cannot hold there. ``D < 2R`` is therefore accepted with a
      ``UserWarning`` that says so: expect ``"slack"`` plans for the boids at a flock's
      edge.

    Examples
    --------
    >>> Params(R=0.5, D=2.0).k
    6
    >>> Params(R=1.0, D=0.5, k=1)
    Traceback (most recent call last):
    ...
    ValueError: D must be >= 2R when k == 1 (the centre is the neighbour), got D=0.5, R=1.0
    """

    R: float
    D: float
    k: int = 6
    alpha: float = 10.0
    v_max: float | None = None
    u_max: float | None = None
    horizon: float = 1.0

    def __post_init__(self):
        set_ = object.__setattr__
        set_(self, "R", positive_scalar("R", self.R))
        set_(self, "D", positive_scalar("D", self.D))
        set_(self, "k", integer_at_least("k", self.k, 1))
        set_(self, "alpha", nonnegative_scalar("alpha", self.alpha))
        for name in ("v_max", "u_max"):
            set_(self, name, optional_positive(name, getattr(self, name)))
        set_(self, "horizon", positive_scalar("horizon", self.horizon))
        if self.D < 2.0 * self.R:
            if self.k == 1:
                raise ValueError(f"D must be >= 2R when k == 1 (the centre is the neighbour), "
                                 f"got D={self.D!r}, R={self.R!r}")
            warnings.warn(f"D={self.D!r} < 2R={2.0 * self.R!r}: with k={self.k} the task "
                          "|p - c| <= D holds only where a boid's neighbours surround it "
                          "nearly symmetrically; where they lie on one side of it (at the edge "
                          "of a flock) the centre is pulled about R or more towards them: "
                          "expect slack plans there", UserWarning, stacklevel=3)
