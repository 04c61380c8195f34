"""Junction solves: where an unconstrained cubic meets a constrained arc or the horizon's end.

Three families, each a closed form (or a polynomial root) from :mod:`primitives.symbolic`:

* :func:`tracking_entries` -- a cubic from ``(p0, v0)`` at ``t0`` that enters a tracking arc
  of a reference trajectory ``r`` at ``t1 = t0 + T`` with ``p(t1) = r(t1) + s``,
  ``|s| = D``, ``v(t1) = r'(t1)`` and ``u(t1) = r''(t1)`` (Theorem 1). For a polynomial
  reference ``|q(T)|**2 - D**2`` is a polynomial in ``T`` on each piece of ``r``, so every
  candidate junction time is a real root.
* :func:`terminal_touch` -- the horizon ends first: free terminal state, the boundary
  ``|p(tf) - c_f| = D`` touched at ``tf``, ``u(tf) = 0``.
* :func:`cubic_to_position` / :func:`cubic_to_velocity` -- the free-terminal-velocity and
  free-terminal-position variants (the fixed terminal state is :meth:`Cubic.between`).

Offset convention, used by every junction solve and both tracking arcs: the offset is
``s = p_i - r`` (own position minus reference). For task tracking ``r = c_i`` and this is
the paper's ``s_i = p_i - c_i``; for safety tracking ``r = p_j`` and the paper's
``s_ij = p_j - p_i`` is ``-s``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import ArrayLike

from . import kernels
from . import pieces as pc
from . import polynomial as poly
from .arcs import Arc, Cubic, _cubic_coeffs, readonly
from .tolerances import JUNCTION_FLAT_RTOL, JUNCTION_MERGE_RTOL, break_tol
from .trajectory import Trajectory
from .validation import finite_array, finite_scalar, interval, positive_scalar

__all__ = [
    "TrackingEntry",
    "TerminalTouch",
    "junction_polynomial",
    "tracking_entries",
    "terminal_touch",
    "cubic_to_position",
    "cubic_to_velocity",
]


@dataclass(frozen=True, slots=True)
class TrackingEntry:
    """One candidate entry into a tracking arc.

    Attributes
    ----------
    time : float
        Junction time ``t1``.
    cubic : Cubic
        The unconstrained arc on ``[t0, t1]``.
    offset : array, shape (d,)
        ``s = p(t1) - r(t1)``, ``|s| = radius`` (read-only); it is held fixed on the
        tracking arc that follows.
    degenerate : bool
        True when ``|q(T)| = radius`` holds identically on the piece of the reference that
        holds ``t1``: the reference is itself a cubic there and the boid's coast-and-match
        motion coincides with ``r + s``, so every time of the piece is a junction of equal
        cost; ``t1`` is the midpoint of the piece (inside the search window).

    Examples
    --------
    >>> from primitives import Trajectory, tracking_entries
    >>> centre = Trajectory.coast(0.0, 4.0, p0=[0.0, 0.0], v0=[0.0, 0.0])
    >>> entry = tracking_entries(0.0, [0.0, 0.0], [1.0, 0.0], centre, radius=1.0, t_max=4.0)[0]
    >>> round(entry.time, 4), np.round(entry.offset, 4).tolist(), entry.degenerate
    (3.0, [1.0, 0.0], False)
    >>> print(np.round(entry.u0, 4) + 0.0, np.round(entry.jerk, 4) + 0.0, round(entry.energy(), 4))
    [-0.6667  0.    ] [0.2222 0.    ] 0.2222
    """

    time: float
    cubic: Cubic
    offset: np.ndarray
    degenerate: bool = False

    @property
    def u0(self) -> np.ndarray:
        """Control at ``t0``, shape (d,)."""
        return self.cubic.u0

    @property
    def jerk(self) -> np.ndarray:
        """Constant jerk of the entry cubic, shape (d,)."""
        return self.cubic.jerk

    def energy(self) -> float:
        """Energy of the entry cubic."""
        return self.cubic.energy()


@dataclass(frozen=True, slots=True)
class TerminalTouch:
    """The free-terminal-state cubic that ends on the sphere ``|p(tf) - c_f| = D``.

    Attributes
    ----------
    cubic : Cubic
        The arc on ``[t0, tf]``; ``u(tf) = 0``.
    offset : array, shape (d,)
        ``s = p(tf) - c_f = D * W / |W|`` with ``W = p0 + v0*T - c_f`` (read-only).
    multiplier : float
        ``nu = 3 (|W| - D) / (2 D T**3)``, the multiplier of ``|s|**2 - D**2 <= 0``. It is
        ``>= 0`` (an upper-bound touch, the task constraint) iff the coast ends outside the
        sphere; for a lower bound (safety, ``|s| >= 2R``) the multiplier is ``-nu``.

    Examples
    --------
    >>> from primitives import terminal_touch
    >>> touch = terminal_touch(0.0, [0.0, 0.0], [2.0, 0.0], 1.0, centre=[0.0, 0.0], radius=1.0)
    >>> np.round(touch.offset, 6).tolist(), round(touch.multiplier, 4), round(touch.energy(), 4)
    ([1.0, 0.0], 1.5, 1.5)
    """

    cubic: Cubic
    offset: np.ndarray
    multiplier: float

    def energy(self) -> float:
        return self.cubic.energy()


def _state(t0, p0, v0):
    t0 = finite_scalar("t0", t0)
    p0 = finite_array("p0", p0, ndim=1)
    v0 = finite_array("v0", v0, shape=p0.shape)
    return t0, p0, v0


def _times_mul(w: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Product of a scalar polynomial ``w`` (n,) and a vector polynomial ``c`` (m + 1, d)."""
    out = np.zeros((w.shape[0] + c.shape[0] - 1, c.shape[1]))
    for i, wi in enumerate(w):
        if wi != 0.0:
            out[i: i + c.shape[0]] += wi * c
    return out


def _add(*terms: np.ndarray) -> np.ndarray:
    n = max(t.shape[0] for t in terms)
    out = np.zeros((n, terms[0].shape[1]))
    for t in terms:
        out[: t.shape[0]] += t
    return out


def junction_polynomial(p0: np.ndarray, v0: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Vector polynomial ``q(T)`` for one polynomial piece of the reference.

    Parameters
    ----------
    p0, v0 : array, shape (d,)
    ref : array, shape (m + 1, d)
        The reference piece as ascending coefficients in ``T = t - t0`` (already shifted
        to the cubic's start time).

    Returns
    -------
    array, shape (max(m + 3, 2), d)
        Ascending coefficients of ``q(T)``; ``|q(T)|**2 - D**2 = 0`` is the junction equation.

    Examples
    --------
    >>> from primitives.junctions import junction_polynomial
    >>> q = junction_polynomial(np.zeros(2), np.array([1.0, 0.0]), ref=np.zeros((1, 2)))
    >>> q.shape
    (3, 2)
    >>> print(np.round(q, 4))
    [[0.     0.    ]
     [0.3333 0.    ]
     [0.     0.    ]]
    """
    w_p, w_v, w_r, w_dr, w_ddr = kernels.tracking_entry_weights()
    ref = np.asarray(ref, dtype=float)
    return _add(_times_mul(w_p, p0[None]), _times_mul(w_v, v0[None]),
                _times_mul(w_r, ref), _times_mul(w_dr, poly.polyder(ref, 1)),
                _times_mul(w_ddr, poly.polyder(ref, 2)))


@cache
def _junction_map(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The junction polynomial as linear maps, for references of ``n`` coefficients:
    ``q = Wp p0 + Wv v0 + M ref`` (``Wp, Wv (L,)``, ``M (L, n)``), each column made by
    :func:`junction_polynomial` itself on a unit input."""
    one, zero = np.ones(1), np.zeros(1)
    Wp = junction_polynomial(one, zero, np.zeros((n, 1)))[:, 0]
    Wv = junction_polynomial(zero, one, np.zeros((n, 1)))[:, 0]
    cols = [junction_polynomial(zero, zero, np.eye(n)[:, [i]])[:, 0] for i in range(n)]
    L = max(len(Wp), len(Wv), *(len(c) for c in cols))

    def pad(x):
        return np.concatenate([x, np.zeros(L - len(x))])

    M = np.stack([pad(c) for c in cols], axis=1)
    out = (pad(Wp), pad(Wv), M)
    for a in out:
        a.setflags(write=False)
    return out


def _junction_squares(p0: np.ndarray, v0: np.ndarray, local: np.ndarray) -> np.ndarray:
    """``|q(T)|^2`` for every reference piece ``local (K, n, d)`` (ascending in ``T``):
    :func:`junction_polynomial` and :func:`primitives.pieces.sqnorm` of all pieces at once."""
    Wp, Wv, M = _junction_map(local.shape[1])
    q = np.einsum("ln,knd->kld", M, local) + (np.outer(Wp, p0) + np.outer(Wv, v0))[None]
    return pc.sqnorm(q)


def _as_trajectory(name: str, ref) -> Trajectory:
    if isinstance(ref, Trajectory):
        return ref
    if isinstance(ref, Arc):
        return Trajectory([ref])
    raise TypeError(f"{name} must be a Trajectory or an Arc, got {type(ref).__name__}")


def tracking_entries(t0: float, p0: ArrayLike, v0: ArrayLike, reference: Trajectory | Arc,
                     radius: float, t_max: float) -> tuple[TrackingEntry, ...]:
    """Every cubic entry into a tracking arc of ``reference`` within ``(t0, t0 + t_max]``.

    Parameters
    ----------
    t0 : float
        Start of the cubic.
    p0, v0 : array, shape (d,)
        State at ``t0``.
    reference : Trajectory or Arc, polynomial
        ``r(t)``: the neighbourhood centre (task tracking, ``radius = D``) or a neighbour's
        predicted trajectory (safety tracking, ``radius = 2R``). Only the part inside
        ``[t0, t0 + t_max]`` is used.
    radius : float, > 0
    t_max : float, > 0
        Longest cubic considered.

    Returns
    -------
    tuple of TrackingEntry
        Sorted by junction time; one per real root ``T`` of ``|q(T)|**2 = radius**2`` in
        ``(0, t_max]`` (roots at a break of the reference are reported once). Where the
        junction polynomial vanishes identically on a piece, the piece's midpoint is
        reported with ``degenerate=True``.

    Examples
    --------
    >>> from primitives import Trajectory, tracking_entries
    >>> centre = Trajectory.coast(0.0, 4.0, p0=[0.0, 0.0], v0=[0.5, 0.0])
    >>> entries = tracking_entries(0.0, [0.0, 0.0], [1.5, 0.0], centre, radius=1.0, t_max=4.0)
    >>> [round(e.time, 4) for e in entries]
    [3.0]
    >>> e = entries[0]
    >>> print(np.round(e.cubic.position(e.time) - centre.position(e.time), 6))
    [1. 0.]
    >>> print(np.round(e.cubic.velocity(e.time) - centre.velocity(e.time), 6))
    [0. 0.]
    """
    t0, p0, v0 = _state(t0, p0, v0)
    ref = _as_trajectory("reference", reference)
    radius = positive_scalar("radius", radius)
    t_max = positive_scalar("t_max", t_max)
    if ref.dim != p0.shape[0]:
        raise ValueError(f"reference must have dimension {p0.shape[0]}, got {ref.dim}")
    if not ref.is_polynomial:
        raise ValueError("reference must be polynomial in time (every arc polynomial), got "
                         f"arc kinds {ref.kinds}")
    lo, hi = max(t0, ref.t0), min(t0 + t_max, ref.t1)
    if not hi > lo:
        return ()
    breaks, coeffs = ref.polynomial_pieces()
    tol = break_tol(t0)
    entries: list[TrackingEntry] = []
    last = -np.inf
    # the pieces in T = t - t0 and their junction polynomials |q(T)|^2, all at once
    locals_ = pc.shift(coeffs, t0 - np.asarray(breaks[:-1], dtype=float))
    squares = _junction_squares(p0, v0, locals_)
    for k in range(coeffs.shape[0]):
        a, b = max(breaks[k], lo), min(breaks[k + 1], hi)
        if b < a:
            continue
        local = locals_[k]
        qq = squares[k]
        f = qq.copy()
        f[0] -= radius * radius
        scale = radius**2 + float(np.max(np.abs(qq)))
        flat = bool(float(np.max(np.abs(f))) <= JUNCTION_FLAT_RTOL * scale)
        roots = np.array([0.5 * (a + b) - t0]) if flat else poly.real_roots(f, a - t0, b - t0)
        last_piece = breaks[k + 1] >= hi
        for T in roots:
            # A root at the right end of a piece belongs to the next piece: the tracking arc
            # that follows sees r'' from the right, and Theorem 1 needs that value.
            if T <= tol or T - last <= JUNCTION_MERGE_RTOL * (1.0 + T):
                continue
            if not last_piece and not flat and t0 + T >= b - tol:
                continue
            last = T
            r0 = poly.polyval(local, T)
            r1 = poly.polyval(poly.polyder(local, 1), T)
            r2 = poly.polyval(poly.polyder(local, 2), T)
            ja, jb, s = kernels.tracking_entry()(T, p0, v0, r0, r1, r2)
            cubic = Cubic._make(t0, t0 + T, _cubic_coeffs(p0, v0, np.asarray(jb, float),
                                                          np.asarray(ja, float)))
            entries.append(TrackingEntry(float(t0 + T), cubic, readonly(s), flat))
    return tuple(entries)


def terminal_touch(t0: float, p0: ArrayLike, v0: ArrayLike, tf: float,
                   centre: ArrayLike | Trajectory | Arc, radius: float) -> TerminalTouch:
    """The cubic over ``[t0, tf]`` with ``u(tf) = 0`` that ends on ``|p(tf) - c_f| = radius``.

    Parameters
    ----------
    t0, tf : float, ``tf > t0``
    p0, v0 : array, shape (d,)
    centre : array, shape (d,), or Trajectory / Arc
        ``c_f`` itself, or a trajectory evaluated at ``tf``.
    radius : float, > 0

    Returns
    -------
    TerminalTouch
        The touch point is the point of the sphere nearest the coasting end point (the
        minimum-energy touch); see :func:`primitives.symbolic.terminal_touch`.

    Raises
    ------
    ValueError
        If the coast ends exactly at ``c_f`` (every touch direction is equally good).

    Examples
    --------
    >>> from primitives import Trajectory, terminal_touch
    >>> centre = Trajectory.coast(0.0, 2.0, p0=[0.0, 0.0], v0=[1.0, 0.0])
    >>> touch = terminal_touch(0.0, [0.0, 0.5], [2.0, 0.0], 2.0, centre, radius=1.0)
    >>> arc = touch.cubic
    >>> print(np.round(arc.position(2.0) - centre.position(2.0), 4), np.round(arc.control(2.0), 12))
    [0.9701 0.2425] [0. 0.]
    >>> round(float(np.linalg.norm(touch.offset)), 12), round(touch.energy(), 4)
    (1.0, 0.2113)
    """
    t0, tf = interval(t0, tf, names=("t0", "tf"))
    t0, p0, v0 = _state(t0, p0, v0)
    radius = positive_scalar("radius", radius)
    if isinstance(centre, Trajectory | Arc):
        cf = np.asarray(centre.position(tf), dtype=float)
    else:
        cf = finite_array("centre", centre, shape=p0.shape)
    T = tf - t0
    W = p0 + v0 * T - cf
    Wn = float(np.sqrt(W @ W))
    if Wn == 0.0:
        raise ValueError("the coast ends exactly at the centre; the touch direction is "
                         f"undefined (W = {W.tolist()})")
    a, b, s, nu = kernels.terminal_touch()(T, W, Wn, radius)
    cubic = Cubic._make(t0, tf, _cubic_coeffs(p0, v0, np.asarray(b, float),
                                              np.asarray(a, float)))
    return TerminalTouch(cubic, readonly(s), float(nu))


def cubic_to_position(t0: float, p0: ArrayLike, v0: ArrayLike, tf: float, p1: ArrayLike) -> Cubic:
    """Minimum-energy cubic to the position ``p1`` at ``tf`` with a free velocity (``u(tf) = 0``).

    Parameters
    ----------
    t0, tf : float, ``tf > t0``
    p0, v0, p1 : array, shape (d,)

    Examples
    --------
    >>> from primitives import cubic_to_position
    >>> arc = cubic_to_position(0.0, [0.0, 0.0], [1.0, 0.0], 2.0, [1.0, 1.0])
    >>> print(np.round(arc.position(2.0), 12), np.round(arc.control(2.0), 12))
    [1. 1.] [0. 0.]
    >>> round(arc.energy(), 4)
    0.375
    """
    t0, tf = interval(t0, tf, names=("t0", "tf"))
    t0, p0, v0 = _state(t0, p0, v0)
    p1 = finite_array("p1", p1, shape=p0.shape)
    T = tf - t0
    a, b = kernels.fixed_position_free_velocity()(T, p1 - p0 - v0 * T)
    return Cubic._make(t0, tf, _cubic_coeffs(p0, v0, np.asarray(b, float), np.asarray(a, float)))


def cubic_to_velocity(t0: float, p0: ArrayLike, v0: ArrayLike, tf: float, v1: ArrayLike) -> Cubic:
    """Minimum-energy arc to the velocity ``v1`` at ``tf`` with a free position (constant ``u``).

    Parameters
    ----------
    t0, tf : float, ``tf > t0``
    p0, v0, v1 : array, shape (d,)

    Examples
    --------
    >>> from primitives import cubic_to_velocity
    >>> arc = cubic_to_velocity(0.0, [0.0, 0.0], [1.0, 0.0], 2.0, [0.0, 1.0])
    >>> print(np.round(arc.velocity(2.0), 12), np.round(arc.control([0.0, 2.0]), 12))
    [0. 1.] [[-0.5  0.5]
     [-0.5  0.5]]
    >>> round(arc.energy(), 4)
    0.5
    """
    t0, tf = interval(t0, tf, names=("t0", "tf"))
    t0, p0, v0 = _state(t0, p0, v0)
    v1 = finite_array("v1", v1, shape=p0.shape)
    T = tf - t0
    a, b = kernels.free_position_fixed_velocity()(T, v1 - v0)
    a = np.zeros_like(p0) + a
    b = np.zeros_like(p0) + b
    return Cubic._make(t0, tf, _cubic_coeffs(p0, v0, b, a))
