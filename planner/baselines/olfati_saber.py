"""Olfati-Saber's flocking Algorithm 1 (alpha-agents only) over k-NN neighbourhoods.

Reference
---------
R. Olfati-Saber, "Flocking for multi-agent dynamic systems: Algorithms and theory," *IEEE
Transactions on Automatic Control*, vol. 51, no. 3, pp. 401-420, 2006. Equation numbers
below are those of that journal article.

Equations used (``q`` positions, ``p`` velocities in the paper's notation)::

    sigma-norm (8):        ||z||_sigma = (sqrt(1 + eps |z|^2) - 1) / eps,   0 < eps < 1
    its gradient (9):      sigma_eps(z) = z / sqrt(1 + eps |z|^2)
    bump function (10):    rho_h(z) = 1                                  0 <= z < h
                                      (1 + cos(pi (z - h) / (1 - h))) / 2  h <= z <= 1
                                      0                                  otherwise
    adjacency (11):        a_ij(q) = rho_h(||q_j - q_i||_sigma / r_alpha),  r_alpha = ||r||_sigma
    action function (15):  phi_alpha(z) = rho_h(z / r_alpha) phi(z - d_alpha),
                           d_alpha = ||d||_sigma
    (16):                  phi(z) = ((a + b) sigma_1(z + c) + (a - b)) / 2,
                           sigma_1(z) = z / sqrt(1 + z^2),  0 < a <= b,  c = |a - b| / sqrt(4 a b)
    Algorithm 1 (23):      u_i = sum_{j in N_i} phi_alpha(||q_j - q_i||_sigma) n_ij
                                 + sum_{j in N_i} a_ij(q) (p_j - p_i),
                           n_ij = sigma_eps(q_j - q_i)

The first sum is the gradient-based term (``-grad`` of the pairwise potential), the second the
velocity-consensus term. This class multiplies them by gains ``c1`` and ``c2`` (both 1 by
default, which is Algorithm 1 exactly; the paper's multi-species algorithm uses such gains
``c_1^alpha, c_2^alpha``). No beta-agents (obstacles) and no gamma-agent (navigational
feedback) are included, so the flock can fragment, as the paper shows for Algorithm 1.

Departures from the paper, on purpose
-------------------------------------
* Neighbourhood. The paper's neighbours are the proximity net ``N_i = {j : |q_j - q_i| < r}``.
  Here the sums run over the ``k`` nearest neighbours supplied by the caller, and the bump
  function still switches interactions off beyond ``r`` (where ``a_ij = 0`` and
  ``phi_alpha = 0``): the interaction set is ``kNN_i`` intersected with the ``r``-ball, a
  restriction of the proximity net. It is not symmetric, so the collective potential of the
  paper is not a Lyapunov function of the closed loop here.
* Safety set. With ``safety="sensed"`` (the default of ``from_config`` under a fixed
  topology, see :mod:`planner.baselines._base`) every other boid closer than ``d`` adds the
  repulsive part ``min(phi_alpha, 0) n_ij`` of its gradient term (not its attraction, and
  no consensus term): a boid outside the frozen neighbourhood is pushed off, not joined.
* Scales. The desired distance is tied to the safety distance: ``d = 2R * spacing_factor``
  and ``r = kappa * d`` (the paper's simulations use ``kappa = 1.2``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.baselines._base import BaselineController
from primitives.validation import nonnegative_scalar, positive_scalar

__all__ = [
    "OlfatiSaber",
    "sigma_norm",
    "sigma_grad",
    "bump",
    "phi",
    "phi_alpha",
]


def sigma_norm(z: np.ndarray, eps: float) -> np.ndarray:
    """Sigma-norm (8) of the vectors along the last axis, shape ``z.shape[:-1]``."""
    z = np.asarray(z, dtype=float)
    return (np.sqrt(1.0 + eps * np.einsum("...d,...d->...", z, z)) - 1.0) / eps


def sigma_grad(z: np.ndarray, eps: float) -> np.ndarray:
    """Gradient (9) of the sigma-norm, ``z / sqrt(1 + eps |z|^2)``, same shape as ``z``."""
    z = np.asarray(z, dtype=float)
    return z / np.sqrt(1.0 + eps * np.einsum("...d,...d->...", z, z))[..., None]


def bump(z: np.ndarray, h: float) -> np.ndarray:
    """Bump function ``rho_h`` (10), elementwise; 0 for ``z < 0`` and ``z > 1``."""
    z = np.asarray(z, dtype=float)
    out = np.where((z >= h) & (z <= 1.0), 0.5 * (1.0 + np.cos(np.pi * (z - h) / (1.0 - h))), 0.0)
    return np.where((z >= 0.0) & (z < h), 1.0, out)


def phi(z: np.ndarray, a: float, b: float) -> np.ndarray:
    """Uneven sigmoid ``phi`` (16), elementwise; ``phi(0) = 0`` for ``0 < a <= b``."""
    c = abs(a - b) / np.sqrt(4.0 * a * b)
    y = np.asarray(z, dtype=float) + c
    return 0.5 * ((a + b) * y / np.sqrt(1.0 + y * y) + (a - b))


def phi_alpha(z: np.ndarray, r_alpha: float, d_alpha: float, h: float, a: float,
              b: float) -> np.ndarray:
    """Action function (15): ``rho_h(z / r_alpha) * phi(z - d_alpha)``, elementwise."""
    z = np.asarray(z, dtype=float)
    return bump(z / r_alpha, h) * phi(z - d_alpha, a, b)


@dataclass(frozen=True, slots=True, kw_only=True)
class OlfatiSaber(BaselineController):
    """Olfati-Saber (2006) Algorithm 1, eq. (23), over the caller's k-NN neighbourhoods.

    Parameters
    ----------
    R : float
        Boid radius (``> 0``); safety distance ``2R``. Sets the desired distance ``d``.
    v_max, u_max : float or None
        Speed and control limits (``None`` = unlimited); the control is clipped by norm.
    spacing_factor : float
        ``d = 2R * spacing_factor``, ``> 1`` (the lattice spacing must exceed the safety
        distance); default 2.0, i.e. ``d = 4R``.
    kappa : float
        ``r = kappa * d``, ``> 1``; default 1.2 (the paper's simulations).
    eps : float
        Sigma-norm parameter, ``0 < eps < 1``; default 0.1 (the paper's simulations).
    h : float
        Bump-function parameter for ``phi_alpha`` and ``a_ij``, ``0 < h < 1``; default 0.2
        (the paper's value for ``phi_alpha``).
    a, b : float
        Action-function parameters, ``0 < a <= b``; default 5, 5 (the paper's simulations; then
        ``c = 0``).
    c1, c2 : float
        Gains (``>= 0``) of the gradient-based and the consensus terms; default 1, 1.

    Notes
    -----
    Derived quantities: ``d``, ``r``, ``d_alpha = ||d||_sigma``, ``r_alpha = ||r||_sigma`` and
    ``c = |a - b| / sqrt(4ab)`` are available as properties.
    """

    spacing_factor: float = 2.0
    kappa: float = 1.2
    eps: float = 0.1
    h: float = 0.2
    a: float = 5.0
    b: float = 5.0
    c1: float = 1.0
    c2: float = 1.0

    def __post_init__(self) -> None:
        BaselineController.__post_init__(self)
        for name in ("spacing_factor", "kappa", "eps", "h", "a", "b"):
            self._set(name, positive_scalar(name, getattr(self, name)))
        for name in ("c1", "c2"):
            self._set(name, nonnegative_scalar(name, getattr(self, name)))
        if self.spacing_factor <= 1.0:
            raise ValueError("spacing_factor must be > 1 (desired distance beyond 2R), "
                             f"got spacing_factor={self.spacing_factor!r}")
        if self.kappa <= 1.0:
            raise ValueError(f"kappa must be > 1 (r > d), got kappa={self.kappa!r}")
        if not self.eps < 1.0:
            raise ValueError(f"eps must be in (0, 1), got eps={self.eps!r}")
        if not self.h < 1.0:
            raise ValueError(f"h must be in (0, 1), got h={self.h!r}")
        if self.a > self.b:
            raise ValueError(f"a must be <= b (so that phi(0) = 0), got a={self.a!r}, "
                             f"b={self.b!r}")

    @property
    def d(self) -> float:
        """Desired inter-boid distance ``2R * spacing_factor``."""
        return 2.0 * self.R * self.spacing_factor

    @property
    def r(self) -> float:
        """Interaction range ``kappa * d``."""
        return self.kappa * self.d

    @property
    def d_alpha(self) -> float:
        """``||d||_sigma``."""
        return float((np.sqrt(1.0 + self.eps * self.d**2) - 1.0) / self.eps)

    @property
    def r_alpha(self) -> float:
        """``||r||_sigma``."""
        return float((np.sqrt(1.0 + self.eps * self.r**2) - 1.0) / self.eps)

    @property
    def c(self) -> float:
        """``|a - b| / sqrt(4ab)``."""
        return float(abs(self.a - self.b) / np.sqrt(4.0 * self.a * self.b))

    def _control(self, p: np.ndarray, v: np.ndarray, nb: np.ndarray) -> np.ndarray:
        z = p[nb] - p[:, None, :]                      # q_j - q_i, (N, k, d)
        zs = sigma_norm(z, self.eps)                    # (N, k)
        n_ij = sigma_grad(z, self.eps)                  # (N, k, d)
        r_alpha = self.r_alpha
        grad = phi_alpha(zs, r_alpha, self.d_alpha, self.h, self.a, self.b)
        adj = bump(zs / r_alpha, self.h)
        u_grad = np.einsum("nk,nkd->nd", grad, n_ij)
        u_cons = np.einsum("nk,nkd->nd", adj, v[nb] - v[:, None, :])
        extra = self._extra(p, v, nb)
        if extra is not None:  # sensed boids: only the repulsive part of the gradient term
            idx, valid = extra
            ze = p[idx] - p[:, None, :]
            rep = np.minimum(phi_alpha(sigma_norm(ze, self.eps), r_alpha, self.d_alpha,
                                       self.h, self.a, self.b), 0.0)
            rep = np.where(valid, rep, 0.0)
            u_grad = u_grad + np.einsum("nk,nkd->nd", rep, sigma_grad(ze, self.eps))
        return self.c1 * u_grad + self.c2 * u_cons

    def sensing_radius(self, positions: np.ndarray, velocities: np.ndarray) -> float:
        """``d``: the gradient term repels only below the desired distance."""
        return float(self.d)
