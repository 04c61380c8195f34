"""Parameters of the single-boid planning problem (the paper's Problem 1).

One frozen, validated record holds everything that is the same for every replan of a boid:
the boid radius ``R`` (safety: ``|p_j - p_i| >= 2R``), the flocking radius ``D`` (task:
``|p_i - c_i| <= D``), the neighbourhood size ``k``, the slack weight ``alpha`` of the soft
task constraint, the optional speed and control limits, and the default planning horizon.
"""

from __future__ import annotations

from dataclasses import dataclass

from primitives._validate import (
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
        centre. With ``k == 1`` the centre is the one neighbour, so ``D >= 2R`` is required.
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
        if self.k == 1 and self.D < 2.0 * self.R:
            raise ValueError(f"D must be >= 2R when k == 1 (the centre is the neighbour), got "
                             f"D={self.D!r}, R={self.R!r}")
