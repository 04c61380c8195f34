"""Reynolds boids over k-nearest-neighbour neighbourhoods.

Reference
---------
C. W. Reynolds, "Flocks, herds and schools: A distributed behavioral model," *Computer
Graphics* (SIGGRAPH '87), vol. 21, no. 4, pp. 25-34, 1987.

Reynolds' three rules, in his order of decreasing precedence: *collision avoidance* (avoid
collisions with nearby flockmates), *velocity matching* (match velocity with nearby
flockmates) and *flock centering* (stay close to nearby flockmates). The paper gives the
rules in words; the formulas below are this library's concrete, documented choice. With
``s_ij = p_j - p_i``, ``d_ij = |s_ij|`` and ``N_i`` the ``k`` nearest neighbours of boid ``i``
(a topological neighbourhood, as in Ballerini et al. 2008 and the cluster-flocking paper,
instead of Reynolds' metric one)::

    a_sep = w_sep * sum_{j in N_i, d_ij < r_sep} (r_sep / d_ij - 1) * (-s_ij / d_ij)
    a_ali = w_ali * (mean_{j in N_i} v_j - v_i)
    a_coh = w_coh * (mean_{j in N_i} p_j - p_i)

The separation magnitude ``r_sep / d - 1`` falls continuously to zero at ``r_sep`` and grows
like ``1/d`` near contact (``d`` is floored at ``SEPARATION_FLOOR * R`` so coincident boids
get a bounded push along a fixed axis). The three accelerations are combined by Reynolds'
*prioritized acceleration allocation* (his section on arbitrating independent behaviours):
their magnitudes are granted in precedence order from the budget ``u_max`` until it is
spent, the last one being trimmed. Without ``u_max`` the combination is the plain sum.

Reynolds' rules promise no safety: ``|s_ij| >= 2R`` is not guaranteed. With
``safety="sensed"`` (the default of ``from_config`` under a fixed topology, see
:mod:`planner.baselines._base`) the separation sum also runs over every other boid within
``r_sep``, the rule's own range; alignment and cohesion keep the given neighbours.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.baselines._base import BaselineController
from primitives.validation import nonnegative_scalar, positive_scalar

__all__ = ["SEPARATION_FLOOR", "Reynolds", "reynolds_terms", "separation_term"]

#: Distances below ``SEPARATION_FLOOR * R`` are raised to it in the separation term.
SEPARATION_FLOOR: float = 1e-3


def reynolds_terms(p: np.ndarray, v: np.ndarray, nb: np.ndarray, separation_radius: float,
                   floor: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Unweighted separation, alignment and cohesion terms (validated inputs).

    Parameters
    ----------
    p, v : ndarray, shape (N, d)
        Positions and velocities.
    nb : ndarray of int, shape (N, k)
        Neighbour indices.
    separation_radius : float
        ``r_sep``.
    floor : float
        Smallest distance used in the separation term.

    Returns
    -------
    sep, ali, coh : ndarray, shape (N, d)
        ``sum (r_sep/d - 1)_+ (-s/d)``, ``mean v_j - v_i`` and ``mean p_j - p_i``.
    """
    sep = separation_term(p, nb, separation_radius, floor)
    ali = v[nb].mean(axis=1) - v
    coh = p[nb].mean(axis=1) - p
    return sep, ali, coh


def separation_term(p: np.ndarray, idx: np.ndarray, separation_radius: float, floor: float,
                    *, valid: np.ndarray | None = None) -> np.ndarray:
    """Unweighted separation ``sum_j (r_sep / d_ij - 1)_+ (-s_ij / d_ij)`` over ``idx``.

    Parameters
    ----------
    p : ndarray, shape (N, d)
        Positions.
    idx : ndarray of int, shape (N, m)
        The boids each boid separates from.
    separation_radius, floor : float
        ``r_sep`` and the smallest distance used.
    valid : ndarray of bool, shape (N, m), optional
        Entries of ``idx`` that count (padding is ignored); default all.

    Returns
    -------
    ndarray, shape (N, d)
    """
    s = p[idx] - p[:, None, :]
    dist = np.linalg.norm(s, axis=-1)
    eff = np.maximum(dist, floor)
    unit = np.zeros_like(s)
    np.divide(s, dist[..., None], out=unit, where=dist[..., None] > 0)
    coincident = dist == 0
    if valid is not None:
        coincident &= valid
    if coincident.any():
        # a fixed axis, opposite for the two members of a pair (by index order)
        sign = np.where(idx > np.arange(p.shape[0])[:, None], 1.0, -1.0)
        unit[coincident] = 0.0
        unit[..., 0] = np.where(coincident, sign, unit[..., 0])
    weight = np.clip(separation_radius / eff - 1.0, 0.0, None)
    if valid is not None:
        weight = np.where(valid, weight, 0.0)
    return -np.einsum("nk,nkd->nd", weight, unit)


def _prioritised(terms: list[np.ndarray], budget: float | None) -> np.ndarray:
    """Reynolds' prioritized acceleration allocation of ``terms`` (in precedence order)."""
    total = np.zeros_like(terms[0])
    if budget is None:
        for a in terms:
            total += a
        return total
    left = np.full(terms[0].shape[0], budget)
    for a in terms:
        mag = np.linalg.norm(a, axis=1)
        take = np.minimum(mag, left)
        scale = np.zeros_like(mag)
        np.divide(take, mag, out=scale, where=mag > 0)
        total += a * scale[:, None]
        left = left - take
    return total


@dataclass(frozen=True, slots=True, kw_only=True)
class Reynolds(BaselineController):
    """Reynolds (1987) boids: separation, alignment, cohesion over the ``k`` nearest neighbours.

    Parameters
    ----------
    R : float
        Boid radius (``> 0``); safety distance ``2R``.
    v_max, u_max : float or None
        Speed and control limits (``None`` = unlimited). ``u_max`` is the budget of the
        prioritized allocation, so ``|u_i| <= u_max``.
    w_separation : float
        ``w_sep >= 0`` [acceleration], default 2.0.
    w_alignment : float
        ``w_ali >= 0`` [1/time], default 2.0.
    w_cohesion : float
        ``w_coh >= 0`` [1/time^2], default 0.2.
    separation_radius : float or None
        ``r_sep > 2R`` [length], the range of the separation rule; default ``None`` means
        ``4R`` (one boid diameter of clearance).

    Notes
    -----
    ``control(positions, velocities, neighbours)`` returns, per boid, the prioritized
    combination of ``(a_sep, a_ali, a_coh)`` defined in :mod:`planner.baselines.reynolds`.
    The default weights are this library's choice, not Reynolds' (his paper gives none): with
    ``R = 0.5``, ``k = 6``, ``dt = 0.05``, ``u_max = 5`` they align random 30-boid flocks
    (uniform headings) to polarization 0.95 within 20 s of simulated time in the tests.
    """

    w_separation: float = 2.0
    w_alignment: float = 2.0
    w_cohesion: float = 0.2
    separation_radius: float | None = None

    def __post_init__(self) -> None:
        BaselineController.__post_init__(self)
        for name in ("w_separation", "w_alignment", "w_cohesion"):
            self._set(name, nonnegative_scalar(name, getattr(self, name)))
        r_sep = 4.0 * self.R if self.separation_radius is None else positive_scalar(
            "separation_radius", self.separation_radius)
        if r_sep <= 2.0 * self.R:
            raise ValueError(f"separation_radius must be > 2R = {2.0 * self.R!r}, "
                             f"got separation_radius={r_sep!r}")
        self._set("separation_radius", r_sep)

    def sensing_radius(self, positions: np.ndarray, velocities: np.ndarray) -> float:
        """``r_sep``: beyond it the separation rule does not act."""
        return float(self.separation_radius)

    def _control(self, p: np.ndarray, v: np.ndarray, nb: np.ndarray) -> np.ndarray:
        sep, ali, coh = reynolds_terms(p, v, nb, self.separation_radius,
                                       SEPARATION_FLOOR * self.R)
        extra = self._extra(p, v, nb)
        if extra is not None:
            idx, valid = extra
            more = separation_term(p, idx, self.separation_radius, SEPARATION_FLOOR * self.R,
                                   valid=valid)
            sep = sep + more
        terms = [self.w_separation * sep, self.w_alignment * ali, self.w_cohesion * coh]
        return _prioritised(terms, self.u_max)
