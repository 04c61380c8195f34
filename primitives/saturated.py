"""The control-saturated arc ``u = u_max (b + a tau)/|b + a tau|``.

Where the unconstrained control ``b + a tau`` (minus the affine velocity costate) would
exceed ``u_max``, the optimal control has the costate's direction and the bound's length
(:func:`primitives.symbolic.saturated_arc`). Velocity and position are closed forms in
``sqrt`` and ``asinh`` after splitting ``b`` along and across ``a``; nothing here assumes a
spatial dimension. Far from the costate's turning point (``|b|/|a|`` much larger than the
arc's duration) the closed-form position cancels catastrophically; there it is integrated
from the exact velocity by Gauss-Legendre quadrature, accurate to rounding. The energy is
exactly ``u_max**2 (t1 - t0) / 2``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from . import kernels
from .arcs import Arc, readonly
from .validation import finite_array, interval, positive_scalar

__all__ = ["Saturated"]

#: Above this ratio ``(x0**2 + x1**2 + h**2)/T**2`` the closed-form position loses more than
#: ~1e-10 to cancellation and the position is integrated from the exact velocity instead.
_CLOSED_FORM_KAPPA = 1e6
_GAUSS = np.polynomial.legendre.leggauss(24)


@dataclass(frozen=True, slots=True)
class Saturated(Arc):
    """Control-saturated arc on ``[t0, t1]``.

    Parameters
    ----------
    t0, t1 : float
    p0, v0 : array, shape (d,)
        State at ``t0``.
    a, b : array, shape (d,)
        The affine direction ``w(tau) = b + a*tau`` (``tau = t - t0``); ``w`` may pass
        through zero only when ``b`` is parallel to ``a`` (the control then flips).
    u_max : float, > 0

    Examples
    --------
    >>> from primitives import Saturated
    >>> arc = Saturated(0.0, 2.0, p0=[0.0, 0.0], v0=[1.0, 0.0], a=[0.0, -1.0], b=[0.0, 1.0],
    ...                 u_max=0.5)
    >>> print(np.round(arc.control([0.0, 2.0]), 4))
    [[ 0.   0.5]
     [ 0.  -0.5]]
    >>> print(np.round(arc.velocity(1.0), 4), np.round(np.linalg.norm(arc.control(1.5)), 12))
    [1.  0.5] 0.5
    >>> round(arc.energy(), 6)
    0.25
    """

    p0: np.ndarray = None  # type: ignore[assignment]
    v0: np.ndarray = None  # type: ignore[assignment]
    a: np.ndarray = None  # type: ignore[assignment]
    b: np.ndarray = None  # type: ignore[assignment]
    u_max: float = None  # type: ignore[assignment]
    kind: ClassVar[str] = "saturated"

    def __init__(self, t0, t1, p0, v0, a, b, u_max):
        t0, t1 = interval(t0, t1)
        p0 = finite_array("p0", p0, ndim=1)
        d = p0.shape
        v0 = finite_array("v0", v0, shape=d)
        a = finite_array("a", a, shape=d)
        b = finite_array("b", b, shape=d)
        u_max = positive_scalar("u_max", u_max)
        if not np.any(a) and not np.any(b):
            raise ValueError("a and b must not both be zero: the control direction is "
                             f"undefined (a = {a.tolist()}, b = {b.tolist()})")
        for name, value in (("t0", t0), ("t1", t1), ("u_max", u_max)):
            object.__setattr__(self, name, value)
        for name, value in (("p0", p0), ("v0", v0), ("a", a), ("b", b)):
            object.__setattr__(self, name, readonly(value))

    @property
    def dim(self) -> int:
        return int(self.p0.shape[0])

    def _scaled(self):
        """``(a, b)`` divided by their largest entry: ``w/|w|`` is unchanged, and no
        product under- or overflows."""
        m = max(float(np.max(np.abs(self.a))), float(np.max(np.abs(self.b))))
        return self.a / m, self.b / m

    def _frame(self):
        """``(a_hat, e_perp, x0, h)`` of the along/across split; ``None`` when ``a = 0``."""
        a, b = self._scaled()
        na = float(np.sqrt(a @ a))
        if na == 0.0:
            return None
        ah = a / na
        x0 = float(a @ b) / na**2
        bp = b - x0 * a
        nbp = float(np.sqrt(bp @ bp))
        h = nbp / na
        if h <= 1e-14 * (1.0 + float(np.sqrt(b @ b)) / na):
            return ah, np.zeros_like(ah), x0, 0.0
        return ah, bp / nbp, x0, h

    @staticmethod
    def _integrals(x, h):
        if h == 0.0:
            ax = np.abs(x)
            z = np.zeros_like(x)
            return ax, z, 0.5 * x * ax, z
        return tuple(np.asarray(v, dtype=float)
                     for v in kernels.saturated_integrals()(x, h))

    @staticmethod
    def _velocity_difference(tau, x0, h):
        """``V(x0 + tau) - V(x0)`` along and across, rearranged to avoid cancellation.

        ``R(x) - R(x0) = tau (x + x0)/(R(x) + R(x0))`` and, for ``x, x0`` of one sign,
        ``asinh A - asinh B = sign(A) asinh((|A| - |B|)(|A| + |B|)/(|A| sqrt(1+B**2) +
        |B| sqrt(1+A**2)))`` with ``|A| - |B| = sign(A) tau/h``: the same closed forms as
        :func:`primitives.symbolic.saturated_arc`, checked against the generated kernel.
        """
        tau = np.asarray(tau, dtype=float)
        x = x0 + tau
        R, R0 = np.sqrt(x * x + h * h), np.sqrt(x0 * x0 + h * h)
        den = R + R0
        ok = den > 0.0
        along = np.where(ok, tau * (x + x0) / np.where(ok, den, 1.0), np.abs(x) - abs(x0))
        if h == 0.0:
            return along, np.zeros_like(x)
        A, B = x / h, x0 / h
        same = A * B > 0.0
        sA, sB, sg = np.abs(A), abs(B), np.sign(A)
        q = (sg * tau / h) * (sA + sB) / (sA * np.sqrt(1 + sB * sB) + sB * np.sqrt(1 + sA * sA)
                                         + (~same))
        across = h * np.where(same, sg * np.arcsinh(q), np.arcsinh(A) - np.arcsinh(B))
        return along, across

    def _eval(self, tau, order):
        tau = np.asarray(tau, dtype=float)
        t = tau[..., None]
        frame = self._frame()
        if frame is None:  # a = 0: constant control along b
            _, b = self._scaled()
            u = self.u_max * b / float(np.sqrt(b @ b))
            if order == 2:
                return np.zeros(tau.shape + u.shape) + u
            if order == 1:
                return self.v0 + u * t
            return self.p0 + self.v0 * t + 0.5 * u * t * t
        ah, ep, x0, h = frame
        if order == 2:
            a, b = self._scaled()
            w = b + a * t
            n = np.sqrt(np.sum(w * w, axis=-1, keepdims=True))
            sign = np.where(tau[..., None] + x0 >= 0.0, 1.0, -1.0)
            return self.u_max * np.where(n > 0.0, w / np.where(n > 0.0, n, 1.0), sign * ah)
        if order == 1:
            dVa, dVc = self._velocity_difference(tau, x0, h)
            return self.v0 + self.u_max * (dVa[..., None] * ah + dVc[..., None] * ep)
        T = self.t1 - self.t0
        kappa = (x0 * x0 + (x0 + T) ** 2 + h * h) / (T * T)
        if kappa < _CLOSED_FORM_KAPPA:
            x = tau + x0
            Va0, Vc0, Pa0, Pc0 = self._integrals(np.asarray(x0), h)
            _, _, Pa, Pc = self._integrals(x, h)
            Pa = Pa - Pa0 - Va0 * tau
            Pc = Pc - Pc0 - Vc0 * tau
        else:
            # Far from the turning point the closed form cancels; the velocity (exact, stable)
            # is analytic on a disc much wider than the arc, so Gauss-Legendre is exact to
            # rounding.
            nodes, weights = _GAUSS
            s = 0.5 * tau[..., None] * (1.0 + nodes)
            dVa, dVc = self._velocity_difference(s, x0, h)
            Pa = 0.5 * tau * np.sum(weights * dVa, axis=-1)
            Pc = 0.5 * tau * np.sum(weights * dVc, axis=-1)
        return self.p0 + self.v0 * t + self.u_max * (Pa[..., None] * ah + Pc[..., None] * ep)

    def _restrict(self, ta, tb):
        h = ta - self.t0
        return Saturated(ta, tb, self._eval(np.asarray(h), 0), self._eval(np.asarray(h), 1),
                         self.a, self.b + self.a * h, self.u_max)

    def energy(self) -> float:
        """Exactly ``u_max**2 * (t1 - t0) / 2``."""
        return 0.5 * self.u_max**2 * (self.t1 - self.t0)
