"""Immutable arcs of the optimal motion: the shared base and the polynomial family.

An arc is a piece of motion over ``[t0, t1]`` with exact ``position``, ``velocity``,
``control`` (vectorised over time: scalar ``t`` gives ``(d,)``, ``t`` of shape ``(n,)`` gives
``(n, d)``) and an exact ``energy() = 1/2 * integral of |u|^2``. Arcs whose position is a
polynomial in time share one evaluator (:class:`PolynomialArc`); they expose their exact
pieces through ``polynomial_pieces()`` so constraint checks can use real polynomial roots.

The constrained and saturated arcs live in their own modules and derive from :class:`Arc`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike

from . import kernels
from . import polynomial as poly
from .tolerances import break_tol
from .validation import finite_array, interval

__all__ = ["Arc", "PolynomialArc", "Coast", "Cubic", "readonly"]


def readonly(a: np.ndarray) -> np.ndarray:
    """Return ``a`` as a float array that cannot be written to.

    Examples
    --------
    >>> from primitives.arcs import readonly
    >>> a = readonly([1, 2, 3])
    >>> a.dtype, a.flags.writeable
    (dtype('float64'), False)
    """
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _times(t, t0: float, t1: float) -> np.ndarray:
    """Validate evaluation times and return them as a float array (scalar stays 0-d)."""
    tt = np.asarray(t, dtype=float)
    if tt.ndim > 1:
        raise ValueError(f"t must be a scalar or a 1-D array, got shape {tt.shape}")
    if tt.size and not np.all(np.isfinite(tt)):
        raise ValueError(f"t must be finite, got {t!r}")
    tol = break_tol(t0, t1)
    if tt.size and (np.min(tt) < t0 - tol or np.max(tt) > t1 + tol):
        raise ValueError(
            f"t must lie in [t0, t1] = [{t0!r}, {t1!r}], got values in "
            f"[{float(np.min(tt))!r}, {float(np.max(tt))!r}]")
    return np.clip(tt, t0, t1)


@dataclass(frozen=True, slots=True)
class Arc:
    """Base of every arc: an interval ``[t0, t1]`` and a vectorised evaluator.

    Subclasses implement ``_eval(tau, order)`` (``order`` 0, 1, 2 for position, velocity,
    control; ``tau = t - t0`` already validated), ``energy()`` and ``restrict``.

    Examples
    --------
    >>> from primitives import Arc, Coast
    >>> arc = Coast(0.0, 2.0, p0=[0.0, 0.0], v0=[1.0, 0.5])
    >>> isinstance(arc, Arc), arc.kind, arc.duration, arc.dim
    (True, 'coast', 2.0, 2)
    >>> print(arc.position([0.0, 1.0, 2.0]))
    [[0.  0. ]
     [1.  0.5]
     [2.  1. ]]
    >>> print(arc.restrict(1.0, 2.0).position(1.0))
    [1.  0.5]
    """

    t0: float
    t1: float
    kind: ClassVar[str] = "arc"

    # -- public, validating ------------------------------------------------------------
    def position(self, t: ArrayLike) -> np.ndarray:
        """Position at ``t``: ``(d,)`` for scalar ``t``, ``(n, d)`` for ``t`` of shape ``(n,)``."""
        return self._eval(_times(t, self.t0, self.t1) - self.t0, 0)

    def velocity(self, t: ArrayLike) -> np.ndarray:
        """Velocity at ``t`` (shapes as :meth:`position`)."""
        return self._eval(_times(t, self.t0, self.t1) - self.t0, 1)

    def control(self, t: ArrayLike) -> np.ndarray:
        """Control (acceleration) at ``t`` (shapes as :meth:`position`)."""
        return self._eval(_times(t, self.t0, self.t1) - self.t0, 2)

    @property
    def duration(self) -> float:
        return self.t1 - self.t0

    @property
    def dim(self) -> int:
        return int(self._eval(np.asarray(0.0), 0).shape[-1])

    def restrict(self, ta: float, tb: float) -> Arc:
        """The same motion on the sub-interval ``[ta, tb]`` of ``[t0, t1]``."""
        ta, tb = interval(ta, tb, names=("ta", "tb"))
        tol = break_tol(self.t0, self.t1)
        if ta < self.t0 - tol or tb > self.t1 + tol:
            raise ValueError(f"[ta, tb] = [{ta!r}, {tb!r}] is not inside "
                             f"[t0, t1] = [{self.t0!r}, {self.t1!r}]")
        return self._restrict(max(ta, self.t0), min(tb, self.t1))

    # -- hooks -------------------------------------------------------------------------
    def _eval(self, tau: np.ndarray, order: int) -> np.ndarray:  # pragma: no cover
        raise NotImplementedError

    def _restrict(self, ta: float, tb: float) -> Arc:  # pragma: no cover
        raise NotImplementedError

    def energy(self) -> float:  # pragma: no cover
        raise NotImplementedError

    def polynomial_pieces(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact position pieces ``(breaks (M+1,), coeffs (M, m+1, d))``.

        Raises ``NotImplementedError`` for arcs whose motion is not polynomial in time.
        """
        raise NotImplementedError(f"a {self.kind} arc is not polynomial in time")

    @property
    def is_polynomial(self) -> bool:
        return False


@dataclass(frozen=True, slots=True)
class PolynomialArc(Arc):
    """An arc whose position is one polynomial in ``tau = t - t0``.

    Parameters
    ----------
    t0, t1 : float
    coeffs : array, shape (m + 1, d)
        Ascending position coefficients in ``tau``.

    Examples
    --------
    >>> from primitives import PolynomialArc
    >>> arc = PolynomialArc(0.0, 1.0, coeffs=[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])  # p = (t, t^2)
    >>> print(arc.position(0.5), arc.velocity(0.5), arc.control(0.5))
    [0.5  0.25] [1. 1.] [0. 2.]
    >>> round(arc.energy(), 6)
    2.0
    >>> breaks, coeffs = arc.polynomial_pieces()
    >>> breaks.tolist(), coeffs.shape
    ([0.0, 1.0], (1, 3, 2))
    """

    coeffs: np.ndarray = None  # type: ignore[assignment]
    kind: ClassVar[str] = "polynomial"

    def __post_init__(self):
        t0, t1 = interval(self.t0, self.t1)
        c = finite_array("coeffs", self.coeffs, ndim=2)
        if c.shape[0] < 1 or c.shape[1] < 1:
            raise ValueError(f"coeffs must have shape (m + 1, d), got {c.shape}")
        object.__setattr__(self, "t0", t0)
        object.__setattr__(self, "t1", t1)
        object.__setattr__(self, "coeffs", readonly(c))

    @classmethod
    def _make(cls, t0: float, t1: float, coeffs: np.ndarray, **fields):
        """Construct without validation (inputs already known good)."""
        self = object.__new__(cls)
        object.__setattr__(self, "t0", float(t0))
        object.__setattr__(self, "t1", float(t1))
        c = np.array(coeffs, dtype=float)
        c.setflags(write=False)
        object.__setattr__(self, "coeffs", c)
        for k, v in fields.items():
            object.__setattr__(self, k, v)
        return self

    @property
    def is_polynomial(self) -> bool:
        return True

    @property
    def dim(self) -> int:
        return int(self.coeffs.shape[1])

    def _eval(self, tau, order):
        return poly.polyval(poly.polyder(self.coeffs, order), tau)

    def polynomial_pieces(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array([self.t0, self.t1]), self.coeffs[None].copy()

    def _restrict(self, ta, tb):
        return PolynomialArc._make(ta, tb, poly.taylor_shift(self.coeffs, ta - self.t0))

    def energy(self) -> float:
        u = poly.polyder(self.coeffs, 2)
        uu = poly.dot(u, u)
        T = self.t1 - self.t0
        k = np.arange(uu.shape[0])
        return 0.5 * float(np.sum(uu * T ** (k + 1) / (k + 1)))


def _cubic_coeffs(p0, v0, u0, jerk) -> np.ndarray:
    """Ascending coefficients ``(p0, v0, u0 / 2, jerk / 6)`` of a cubic, shape (4, d)."""
    p0 = np.asarray(p0, dtype=float)
    c = np.empty((4,) + p0.shape)
    c[0] = p0
    c[1] = v0
    np.multiply(u0, 0.5, out=c[2])
    np.divide(jerk, 6.0, out=c[3])
    return c


def _axis_sum(values: list) -> float:
    """Sum over axes in the order ``np.sum`` adds them (one after the other below 8)."""
    if len(values) >= 8:
        return float(np.sum(values))
    total = 0.0
    for v in values:
        total += v
    return total


@dataclass(frozen=True, slots=True)
class Cubic(PolynomialArc):
    """Unconstrained optimal arc: ``u(t) = u0 + jerk * (t - t0)``, cubic position.

    Parameters
    ----------
    t0, t1 : float
    p0, v0, u0, jerk : array, shape (d,)
        Position, velocity and control at ``t0`` and the constant jerk. In the notation of
        :func:`primitives.symbolic.unconstrained_arc`, ``u0 = b`` and ``jerk = a``.

    Examples
    --------
    >>> from primitives import Cubic
    >>> arc = Cubic(0.0, 2.0, p0=[0.0, 0.0], v0=[1.0, 0.0], u0=[0.0, 1.0], jerk=[0.0, -1.0])
    >>> print(arc.control([0.0, 1.0, 2.0]))
    [[ 0.  1.]
     [ 0.  0.]
     [ 0. -1.]]
    >>> round(arc.energy(), 6)
    0.333333
    """

    kind: ClassVar[str] = "cubic"

    def __init__(self, t0, t1, p0, v0, u0, jerk):
        t0, t1 = interval(t0, t1)
        p0 = finite_array("p0", p0, ndim=1)
        d = p0.shape[0]
        v0 = finite_array("v0", v0, shape=(d,))
        u0 = finite_array("u0", u0, shape=(d,))
        jerk = finite_array("jerk", jerk, shape=(d,))
        object.__setattr__(self, "t0", t0)
        object.__setattr__(self, "t1", t1)
        object.__setattr__(self, "coeffs", readonly(_cubic_coeffs(p0, v0, u0, jerk)))

    def __post_init__(self):  # validation happens in __init__
        pass

    @classmethod
    def between(cls, t0: float, p0: ArrayLike, v0: ArrayLike, t1: float, p1: ArrayLike,
                v1: ArrayLike) -> Cubic:
        """The energy-optimal cubic from ``(p0, v0)`` at ``t0`` to ``(p1, v1)`` at ``t1``.

        Closed form from :func:`primitives.symbolic.cubic_bvp`.

        Examples
        --------
        >>> from primitives import Cubic
        >>> arc = Cubic.between(0.0, [0.0, 0.0], [1.0, 0.0], 2.0, [3.0, 1.0], [0.0, 0.0])
        >>> print(np.round(arc.position(2.0), 12), np.round(arc.velocity(2.0), 12))
        [3. 1.] [0. 0.]
        >>> print(np.round(arc.u0, 4), np.round(arc.jerk, 4), round(arc.energy(), 4))
        [2.5 1.5] [-3.  -1.5] 4.0
        """
        t0, t1 = interval(t0, t1)
        p0 = finite_array("p0", p0, ndim=1)
        d = p0.shape[0]
        v0 = finite_array("v0", v0, shape=(d,))
        p1 = finite_array("p1", p1, shape=(d,))
        v1 = finite_array("v1", v1, shape=(d,))
        T = t1 - t0
        a, b = kernels.cubic_bvp()(T, p1 - p0 - v0 * T, v1 - v0)
        return cls._make(t0, t1, _cubic_coeffs(p0, v0, np.asarray(b), np.asarray(a)))

    @classmethod
    def _from_state(cls, t0, t1, p0, v0, u0, jerk) -> Cubic:
        return cls._make(t0, t1, _cubic_coeffs(p0, v0, u0, jerk))

    @property
    def p0(self) -> np.ndarray:
        return self.coeffs[0]

    @property
    def v0(self) -> np.ndarray:
        return self.coeffs[1]

    @property
    def u0(self) -> np.ndarray:
        return 2.0 * self.coeffs[2]

    @property
    def jerk(self) -> np.ndarray:
        return 6.0 * self.coeffs[3]

    def _restrict(self, ta, tb):
        return type(self)._make(ta, tb, poly.taylor_shift(self.coeffs, ta - self.t0))

    def energy(self) -> float:
        T = self.t1 - self.t0
        f = kernels.cubic_energy_scalar()
        c2, c3 = self.coeffs[2:4].tolist()
        # Per axis on floats: the same operations as kernels.cubic_energy on (jerk, u0).
        return _axis_sum([f(T, 6.0 * j, 2.0 * u) for j, u in zip(c3, c2, strict=True)])


@dataclass(frozen=True, slots=True)
class Coast(Cubic):
    """Unforced arc ``u = 0``: the optimum whenever coasting is feasible (free end state).

    Examples
    --------
    >>> from primitives import Coast
    >>> arc = Coast(1.0, 3.0, p0=[0.0, 0.0, 1.0], v0=[1.0, 0.0, 0.0])
    >>> print(arc.position(3.0), arc.control(2.0), arc.energy())
    [2. 0. 1.] [0. 0. 0.] 0.0
    """

    kind: ClassVar[str] = "coast"

    def __init__(self, t0, t1, p0, v0):
        t0, t1 = interval(t0, t1)
        p0 = finite_array("p0", p0, ndim=1)
        v0 = finite_array("v0", v0, shape=p0.shape)
        z = np.zeros_like(p0)
        object.__setattr__(self, "t0", t0)
        object.__setattr__(self, "t1", t1)
        object.__setattr__(self, "coeffs", readonly(_cubic_coeffs(p0, v0, z, z)))

    @classmethod
    def _fast(cls, t0, t1, p0, v0) -> Coast:
        p0 = np.asarray(p0, dtype=float)
        c = np.zeros((4,) + p0.shape)
        c[0] = p0
        c[1] = v0
        return cls._make(t0, t1, c)

    def energy(self) -> float:
        return 0.0


