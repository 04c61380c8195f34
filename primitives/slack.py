"""The slack (penalty) arc of the soft task constraint.

Where the relaxed task constraint is active (``g = |p - c|^2 - D^2 > 0`` is paid for with
the penalty ``alpha/2 * g``) the optimal motion obeys ``p'''' + alpha p = alpha c``
(:func:`primitives.symbolic.slack_arc`). On each polynomial piece of the centre (degree
<= 3) the solution is ``p = c + sum_j K_j phi_j`` with the bounded exp-trig basis
``phi_j``, ``beta = (alpha/4)**(1/4)``. Position, velocity, control and the control's
derivative are continuous along the arc (the costates have no jumps), so at a break of the
centre the constants change while ``(p, v, u, u')`` does not.

The constants of all pieces come from one linear solve of 4 conditions per axis (start
and/or end values of ``p, v, u, u'``) plus continuity at the centre's breaks, written in the
bounded basis so that long arcs stay well conditioned for the two-point forms.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from . import kernels
from . import polynomial as poly
from .arcs import Arc, readonly
from .trajectory import Trajectory
from .validation import finite_array, interval, positive_scalar

__all__ = ["SlackArc", "slack_beta"]

_MAX_CENTRE_DEGREE = 3


def slack_beta(alpha: float) -> float:
    """``beta = (alpha/4)**(1/4)``, the rate of the slack arc's exp-trig modes.

    Examples
    --------
    >>> from primitives import slack_beta
    >>> round(slack_beta(4.0), 6), round(slack_beta(64.0), 6)
    (1.0, 2.0)
    """
    alpha = positive_scalar("alpha", alpha)
    return float((alpha / 4.0) ** 0.25)


def _centre_pieces(centre, t0: float, t1: float) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(centre, Arc):
        centre = Trajectory([centre])
    if not isinstance(centre, Trajectory):
        raise TypeError(f"centre must be a Trajectory or an Arc, got {type(centre).__name__}")
    c = centre.restrict(t0, t1)
    if not c.is_polynomial:
        raise ValueError(f"centre must be polynomial in time, got arc kinds {c.kinds}")
    breaks, coeffs = c.polynomial_pieces()
    if coeffs.shape[1] > _MAX_CENTRE_DEGREE + 1:
        extra = coeffs[:, _MAX_CENTRE_DEGREE + 1:]
        scale = 1.0 + float(np.max(np.abs(coeffs)))
        if np.any(np.abs(extra) > 1e-12 * scale):
            raise ValueError(f"centre must have pieces of degree <= {_MAX_CENTRE_DEGREE}, got "
                             f"degree {coeffs.shape[1] - 1}")
        coeffs = coeffs[:, : _MAX_CENTRE_DEGREE + 1]
    out = np.zeros((coeffs.shape[0], _MAX_CENTRE_DEGREE + 1, coeffs.shape[2]))
    out[:, : coeffs.shape[1]] = coeffs
    return np.asarray(breaks, dtype=float), out


def _jet(c: np.ndarray, sigma: float) -> np.ndarray:
    """``(c, c', c'', c''')(sigma)`` of a cubic piece ``c (4, d)``: shape (4, d)."""
    return np.stack([poly.polyval(poly.polyder(c, n), sigma) for n in range(4)])


def _solve(breaks, coeffs, beta, start: dict[int, np.ndarray], end: dict[int, np.ndarray]):
    """Constants ``K (M, 4, d)`` from 4 boundary values and continuity at inner breaks."""
    M, _, d = coeffs.shape
    n = 4 * M
    A = np.zeros((n, n))
    rhs = np.zeros((n, d))
    mats = [kernels.slack_boundary()(beta, breaks[k + 1] - breaks[k]) for k in range(M)]
    row = 0
    jet0 = _jet(coeffs[0], 0.0)
    for order, val in sorted(start.items()):
        A[row, 0:4] = mats[0][0][order]
        rhs[row] = val - jet0[order]
        row += 1
    for k in range(M - 1):
        h = breaks[k + 1] - breaks[k]
        left, right = _jet(coeffs[k], h), _jet(coeffs[k + 1], 0.0)
        for order in range(4):
            A[row, 4 * k: 4 * k + 4] = mats[k][1][order]
            A[row, 4 * k + 4: 4 * k + 8] = -mats[k + 1][0][order]
            rhs[row] = right[order] - left[order]
            row += 1
    jet1 = _jet(coeffs[-1], breaks[-1] - breaks[-2])
    for order, val in sorted(end.items()):
        A[row, n - 4: n] = mats[-1][1][order]
        rhs[row] = val - jet1[order]
        row += 1
    K = np.linalg.solve(A, rhs)
    return K.reshape(M, 4, d), mats


@dataclass(frozen=True, slots=True)
class SlackArc(Arc):
    """Penalty arc ``p'''' + alpha p = alpha c`` on ``[t0, t1]`` (initial-value form).

    Parameters
    ----------
    t0, t1 : float
    centre : Trajectory or Arc
        The neighbourhood centre, polynomial with pieces of degree <= 3, covering
        ``[t0, t1]``.
    alpha : float, > 0
        Penalty weight (Problem 1's cost ``1/2 int |u|^2 + alpha eta^2``).
    p0, v0, u0, du0 : array, shape (d,)
        Position, velocity, control and control rate at ``t0``. The growing modes make the
        initial-value form sensitive for long arcs (``beta * (t1 - t0)`` large); prefer
        :meth:`between` or :meth:`free_end` there.

    Attributes
    ----------
    breaks : array, shape (M + 1,)
        The centre's breaks inside the arc.
    constants : array, shape (M, 4, d)
        ``K_j`` per piece and axis.
    centre_coeffs : array, shape (M, 4, d)
        The centre's cubic pieces (ascending, local time).

    Examples
    --------
    >>> from primitives import SlackArc, Trajectory
    >>> centre = Trajectory.coast(0.0, 2.0, p0=[0.0, 0.0], v0=[1.0, 0.0])
    >>> arc = SlackArc(0.0, 2.0, centre, 10.0, p0=[0.0, 2.0], v0=[1.0, 0.0], u0=[0.0, 0.0],
    ...                du0=[0.0, 0.0])
    >>> round(arc.beta, 6), arc.constants.shape
    (1.257433, (1, 4, 2))
    >>> print(np.round(arc.offset(0.0), 6), np.round(arc.control_rate(0.0), 6))
    [0. 2.] [0. 0.]
    """

    alpha: float = None  # type: ignore[assignment]
    breaks: np.ndarray = None  # type: ignore[assignment]
    constants: np.ndarray = None  # type: ignore[assignment]
    centre_coeffs: np.ndarray = None  # type: ignore[assignment]
    kind: ClassVar[str] = "slack"

    def __init__(self, t0, t1, centre, alpha, p0, v0, u0, du0):
        t0, t1, alpha, breaks, coeffs = self._common(t0, t1, centre, alpha)
        d = coeffs.shape[2]
        start = {0: finite_array("p0", p0, shape=(d,)), 1: finite_array("v0", v0, shape=(d,)),
                 2: finite_array("u0", u0, shape=(d,)), 3: finite_array("du0", du0, shape=(d,))}
        self._fill(t0, t1, alpha, breaks, coeffs, start, {})

    @staticmethod
    def _common(t0, t1, centre, alpha):
        t0, t1 = interval(t0, t1)
        alpha = positive_scalar("alpha", alpha)
        breaks, coeffs = _centre_pieces(centre, t0, t1)
        return t0, t1, alpha, breaks, coeffs

    def _fill(self, t0, t1, alpha, breaks, coeffs, start, end):
        K, _ = _solve(breaks, coeffs, slack_beta(alpha), start, end)
        object.__setattr__(self, "t0", t0)
        object.__setattr__(self, "t1", t1)
        object.__setattr__(self, "alpha", alpha)
        object.__setattr__(self, "breaks", readonly(breaks))
        object.__setattr__(self, "constants", readonly(K))
        object.__setattr__(self, "centre_coeffs", readonly(coeffs))

    @classmethod
    def between(cls, t0: float, t1: float, centre: Trajectory | Arc, alpha: float,
                p0: ArrayLike, v0: ArrayLike, p1: ArrayLike, v1: ArrayLike) -> SlackArc:
        """The penalty arc from ``(p0, v0)`` at ``t0`` to ``(p1, v1)`` at ``t1``.

        Examples
        --------
        >>> from primitives import SlackArc, Trajectory
        >>> centre = Trajectory.coast(0.0, 2.0, p0=[0.0, 0.0], v0=[1.0, 0.0])
        >>> arc = SlackArc.between(0.0, 2.0, centre, 10.0, [0.0, 1.5], [1.0, 0.0],
        ...                        [2.0, 1.0], [1.0, 0.0])
        >>> print(np.round(arc.position(2.0), 9), np.round(arc.velocity(2.0), 9))
        [2. 1.] [1. 0.]
        >>> round(arc.energy(), 4), round(arc.penalty(1.0), 4), round(arc.cost(1.0), 4)
        (2.1978, 1.2746, 3.4724)
        """
        self = object.__new__(cls)
        t0, t1, alpha, breaks, coeffs = cls._common(t0, t1, centre, alpha)
        d = coeffs.shape[2]
        self._fill(t0, t1, alpha, breaks, coeffs,
                   {0: finite_array("p0", p0, shape=(d,)), 1: finite_array("v0", v0, shape=(d,))},
                   {0: finite_array("p1", p1, shape=(d,)), 1: finite_array("v1", v1, shape=(d,))})
        return self

    @classmethod
    def free_end(cls, t0: float, t1: float, centre: Trajectory | Arc, alpha: float,
                 p0: ArrayLike, v0: ArrayLike) -> SlackArc:
        """The penalty arc from ``(p0, v0)`` with a free terminal state: ``u = u' = 0`` at ``t1``
        (``lambda(t1) = 0``; the last arc of a horizon that ends outside the circle).

        Examples
        --------
        >>> from primitives import SlackArc, Trajectory
        >>> centre = Trajectory.coast(0.0, 2.0, p0=[0.0, 0.0], v0=[1.0, 0.0])
        >>> arc = SlackArc.free_end(0.0, 2.0, centre, 10.0, [0.0, 1.5], [1.0, 0.0])
        >>> print(np.round(arc.control(2.0), 9) + 0.0, np.round(arc.control_rate(2.0), 9) + 0.0)
        [0. 0.] [0. 0.]
        >>> print(np.round(arc.position(0.0), 9), round(arc.energy(), 4))
        [0.  1.5] 1.7753
        """
        self = object.__new__(cls)
        t0, t1, alpha, breaks, coeffs = cls._common(t0, t1, centre, alpha)
        d = coeffs.shape[2]
        z = np.zeros(d)
        self._fill(t0, t1, alpha, breaks, coeffs,
                   {0: finite_array("p0", p0, shape=(d,)), 1: finite_array("v0", v0, shape=(d,))},
                   {2: z, 3: z})
        return self

    # -- evaluation --------------------------------------------------------------------
    @property
    def beta(self) -> float:
        return slack_beta(self.alpha)

    @property
    def dim(self) -> int:
        return int(self.constants.shape[2])

    def _eval(self, tau, order):
        return self._derivative(tau, order)

    def _derivative(self, tau, order: int) -> np.ndarray:
        t = np.asarray(tau, dtype=float) + self.t0
        scalar = t.ndim == 0
        t = np.atleast_1d(t)
        M = self.constants.shape[0]
        idx = np.clip(np.searchsorted(self.breaks, t, side="right") - 1, 0, M - 1)
        out = np.empty((t.shape[0], self.dim))
        beta = self.beta
        for k in np.unique(idx):
            m = idx == k
            h = self.breaks[k + 1] - self.breaks[k]
            sig = t[m] - self.breaks[k]
            phi = kernels.slack_basis()(beta, h, sig)[order]  # (4, n)
            c = poly.polyval(poly.polyder(self.centre_coeffs[k], order), sig)
            out[m] = phi.T @ self.constants[k] + c
        return out[0] if scalar else out

    def control_rate(self, t: ArrayLike) -> np.ndarray:
        """``u'`` (jerk) at ``t``: continuous along the arc; shapes as :meth:`position`."""
        from .arcs import _times

        return self._derivative(_times(t, self.t0, self.t1) - self.t0, 3)

    def offset(self, t: ArrayLike) -> np.ndarray:
        """``s = p - c`` at ``t`` (shapes as :meth:`position`)."""
        from .arcs import _times

        tau = _times(t, self.t0, self.t1) - self.t0
        return self._derivative(tau, 0) - self._centre(tau)

    def _centre(self, tau):
        t = np.atleast_1d(np.asarray(tau, dtype=float) + self.t0)
        M = self.constants.shape[0]
        idx = np.clip(np.searchsorted(self.breaks, t, side="right") - 1, 0, M - 1)
        out = np.stack([poly.polyval(self.centre_coeffs[k], tt - self.breaks[k])
                        for k, tt in zip(idx, t, strict=True)])
        return out[0] if np.ndim(tau) == 0 else out

    def _restrict(self, ta, tb):
        # The two-point form is the well-conditioned way to rebuild the same solution.
        pa, va = self._derivative(ta - self.t0, 0), self._derivative(ta - self.t0, 1)
        pb, vb = self._derivative(tb - self.t0, 0), self._derivative(tb - self.t0, 1)
        centre = Trajectory([_CentrePiece(self, k) for k in range(self.constants.shape[0])])
        return SlackArc.between(ta, tb, centre, self.alpha, pa, va, pb, vb)

    # -- exact integrals ---------------------------------------------------------------
    def _pieces(self):
        beta = self.beta
        for k in range(self.constants.shape[0]):
            h = float(self.breaks[k + 1] - self.breaks[k])
            yield h, self.constants[k], self.centre_coeffs[k], kernels.slack_boundary()(beta, h)

    def energy(self) -> float:
        """Exact ``1/2 * integral |u|^2`` (Gram matrices of the basis; by parts for the
        cross term since ``c'''' = 0`` on each piece)."""
        total = 0.0
        for h, K, c, (M0, Mh, _, G2) in self._pieces():
            c2 = poly.polyder(c, 2)
            j0, jh = _jet(c, 0.0), _jet(c, h)
            B = (Mh[1][:, None] * jh[2] - Mh[0][:, None] * jh[3]
                 - M0[1][:, None] * j0[2] + M0[0][:, None] * j0[3])  # (4, d)
            cc = poly.dot(c2, c2)
            kk = np.arange(cc.shape[0])
            total += (float(np.einsum("jd,jk,kd->", K, G2, K)) + 2.0 * float(np.sum(K * B))
                      + float(np.sum(cc * h ** (kk + 1) / (kk + 1))))
        return 0.5 * total

    def penalty(self, radius: float) -> float:
        """Exact ``alpha/2 * integral (|s|^2 - D^2)`` with ``D = radius``."""
        radius = positive_scalar("radius", radius)
        total = 0.0
        for h, K, _, (_, _, G, _) in self._pieces():
            total += float(np.einsum("jd,jk,kd->", K, G, K)) - radius**2 * h
        return 0.5 * self.alpha * total

    def cost(self, radius: float) -> float:
        """``energy() + penalty(radius)``: the arc's share of Problem 1's cost."""
        return self.energy() + self.penalty(radius)


@dataclass(frozen=True, slots=True)
class _CentrePiece(Arc):
    """One cubic piece of a slack arc's centre, as an arc (used by ``restrict``)."""

    owner: SlackArc = None  # type: ignore[assignment]
    k: int = 0
    kind: ClassVar[str] = "polynomial"

    def __init__(self, owner: SlackArc, k: int):
        object.__setattr__(self, "t0", float(owner.breaks[k]))
        object.__setattr__(self, "t1", float(owner.breaks[k + 1]))
        object.__setattr__(self, "owner", owner)
        object.__setattr__(self, "k", k)

    @property
    def is_polynomial(self) -> bool:
        return True

    def polynomial_pieces(self):
        return np.array([self.t0, self.t1]), self.owner.centre_coeffs[self.k][None].copy()

    def _eval(self, tau, order):
        return poly.polyval(poly.polyder(self.owner.centre_coeffs[self.k], order), tau)

    def _restrict(self, ta, tb):
        from .arcs import PolynomialArc

        return PolynomialArc._make(ta, tb, poly.taylor_shift(self.owner.centre_coeffs[self.k],
                                                             ta - self.t0))
