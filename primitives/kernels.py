"""Numeric kernels generated from :mod:`primitives.symbolic`.

Each kernel is the source ``sympy.lambdify(..., cse=True)`` writes for the derivation that
names it, generated ahead of time by ``python -m primitives.codegen`` into the checked-in
module ``primitives/_generated.py`` (the table is :data:`primitives.codegen.KERNELS`; a test
fails when the module is stale), so no SymPy runs on import or on a kernel's first call.
Two back ends are generated for the hot closed forms: ``numpy`` (vectorised over any leading
axes, used for whole flocks) and ``math`` (plain floats, used on the scalar path where
NumPy's per-call overhead would dominate). Results that are polynomial arithmetic on
coefficient arrays (the junction polynomial) are generated as weight constants with
:func:`primitives.symbolic.polynomial_weights`.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache
from typing import Any

import numpy as np

from . import _generated

__all__ = [
    "cubic_bvp",
    "cubic_bvp_scalar",
    "cubic_bvp_with_energy",
    "cubic_bvp_weights",
    "cubic_energy",
    "cubic_energy_scalar",
    "fixed_position_free_velocity",
    "free_position_fixed_velocity",
    "tracking_entry",
    "tracking_entry_weights",
    "terminal_touch",
    "terminal_touch_scalar",
    "quintic_hermite",
    "slack_basis",
    "slack_boundary",
    "saturated_integrals",
]


def cubic_bvp() -> Callable[..., Any]:
    """``(T, dp, dv) -> (a, b)`` per axis, NumPy back end (broadcasts).

    Examples
    --------
    >>> from primitives import kernels
    >>> a, b = kernels.cubic_bvp()(2.0, np.array([1.0, 0.5]), np.array([0.0, -1.0]))
    >>> print(np.round(a, 4), np.round(b, 4))
    [-1.5  -2.25] [1.5  1.75]
    """
    return _generated.cubic_bvp


def cubic_bvp_scalar() -> Callable[..., Any]:
    """``(T, dp, dv) -> (a, b)`` per axis on Python floats (``math`` back end).

    Examples
    --------
    >>> from primitives import kernels
    >>> a, b = kernels.cubic_bvp_scalar()(2.0, 1.0, 0.0)
    >>> round(a, 6), round(b, 6)
    (-1.5, 1.5)
    """
    return _generated.cubic_bvp_scalar


def cubic_bvp_with_energy() -> Callable[..., Any]:
    """``(T, dp, dv) -> (a, b, energy)`` per axis, NumPy back end (one pass, shared terms).

    The batch path uses :func:`cubic_bvp_weights` instead; this per-axis form is its check.

    Examples
    --------
    >>> from primitives import kernels
    >>> a, b, energy = kernels.cubic_bvp_with_energy()(2.0, 1.0, 0.0)
    >>> round(float(a), 6), round(float(b), 6), round(float(energy), 6)
    (-1.5, 1.5, 0.75)
    """
    return _generated.cubic_bvp_with_energy


def cubic_bvp_weights() -> Callable[..., Any]:
    """``T -> (a_dp, a_dv, b_dp, b_dv, energy_dp_dp, energy_dp_dv, energy_dv_dv)``, NumPy.

    The per-boid weights of :func:`primitives.symbolic.cubic_bvp_weights`: ``a`` and ``b`` are
    ``a_dp*dp + a_dv*dv`` and ``b_dp*dp + b_dv*dv`` on every axis, and the energy summed over
    axes is ``energy_dp_dp |dp|**2 + energy_dp_dv dp.dv + energy_dv_dv |dv|**2``. Outputs may
    be the same array (equal weights share one common subexpression): do not write into them.

    Examples
    --------
    >>> from primitives import kernels
    >>> w = kernels.cubic_bvp_weights()(2.0)
    >>> len(w)
    7
    >>> a_dp, a_dv, b_dp, b_dv = (float(x) for x in w[:4])
    >>> round(a_dp * 1.0 + a_dv * 0.0, 6), round(b_dp * 1.0 + b_dv * 0.0, 6)
    (-1.5, 1.5)
    """
    return _generated.cubic_bvp_weights


def cubic_energy() -> Callable[..., Any]:
    """``(T, a, b) -> 1/2 integral u**2`` per axis for ``u = b + a tau``, NumPy back end.

    Examples
    --------
    >>> from primitives import kernels
    >>> print(np.round(kernels.cubic_energy()(2.0, np.array([-1.5, 0.0]), np.array([1.5, 1.0])), 6))
    [0.75 1.  ]
    """
    return _generated.cubic_energy


def cubic_energy_scalar() -> Callable[..., Any]:
    """:func:`cubic_energy` on Python floats, one axis per call (``math`` back end).

    Examples
    --------
    >>> from primitives import kernels
    >>> round(kernels.cubic_energy_scalar()(2.0, -1.5, 1.5), 6)
    0.75
    """
    return _generated.cubic_energy_scalar


def fixed_position_free_velocity() -> Callable[..., Any]:
    """``(T, dp) -> (a, b)`` per axis: fixed end position, free end velocity (``u(tf) = 0``).

    Examples
    --------
    >>> from primitives import kernels
    >>> a, b = kernels.fixed_position_free_velocity()(2.0, 1.0)
    >>> round(float(a), 6), round(float(b), 6), round(float(b + a * 2.0), 12)
    (-0.375, 0.75, 0.0)
    """
    return _generated.fixed_position_free_velocity


def free_position_fixed_velocity() -> Callable[..., Any]:
    """``(T, dv) -> (a, b)`` per axis: free end position, fixed end velocity (``a = 0``).

    Examples
    --------
    >>> from primitives import kernels
    >>> a, b = kernels.free_position_fixed_velocity()(2.0, 1.0)
    >>> round(float(a), 6), round(float(b), 6)
    (0.0, 0.5)
    """
    return _generated.free_position_fixed_velocity


def tracking_entry() -> Callable[..., Any]:
    """``(T, p0, v0, r, rdot, rddot) -> (a, b, offset)`` per axis for a tracking-arc entry.

    Examples
    --------
    >>> from primitives import kernels
    >>> a, b, offset = kernels.tracking_entry()(3.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    >>> round(float(a), 4), round(float(b), 4), round(float(offset), 4)
    (0.2222, -0.6667, 1.0)
    """
    return _generated.tracking_entry


@cache
def tracking_entry_weights() -> tuple[np.ndarray, ...]:
    """Ascending polynomial weights in ``T`` of ``(p0, v0, r, r', r'')`` in the offset ``q(T)``.

    ``q(T) = w_p0(T) p0 + w_v0(T) v0 + w_r(T) r(t0 + T) + w_r'(T) r'(t0 + T) +
    w_r''(T) r''(t0 + T)``; each weight is returned as a read-only 1-D array.

    Examples
    --------
    >>> from primitives import kernels
    >>> w_p0, w_v0, w_r, w_dr, w_ddr = kernels.tracking_entry_weights()
    >>> w_p0.tolist(), w_v0.tolist(), w_r.tolist()
    ([1.0], [0.0, 0.3333333333333333], [-1.0])
    """
    out = []
    for w in _generated.TRACKING_ENTRY_WEIGHTS:
        a = np.array(w, dtype=float)
        a.setflags(write=False)
        out.append(a)
    return tuple(out)


def terminal_touch() -> Callable[..., Any]:
    """``(T, W, Wn, D) -> (a, b, offset, multiplier)`` per axis, ``Wn = |W|``.

    Examples
    --------
    >>> from primitives import kernels
    >>> a, b, offset, multiplier = kernels.terminal_touch()(1.0, np.array([2.0, 0.0]), 2.0, 1.0)
    >>> print(np.round(offset, 6), round(float(multiplier), 6))
    [1. 0.] 1.5
    """
    return _generated.terminal_touch


def terminal_touch_scalar() -> Callable[..., Any]:
    """:func:`terminal_touch` on Python floats, one axis per call (``math`` back end).

    Examples
    --------
    >>> from primitives import kernels
    >>> a, b, offset, multiplier = kernels.terminal_touch_scalar()(1.0, 2.0, 2.0, 1.0)
    >>> round(a, 6), round(b, 6), round(offset, 6), round(multiplier, 6)
    (3.0, -3.0, 1.0, 1.5)
    """
    return _generated.terminal_touch_scalar


def quintic_hermite() -> Callable[..., Any]:
    """``(h, p0, v0, u0, p1, v1, u1) -> (c3, c4, c5)`` per axis, NumPy back end (broadcasts).

    Examples
    --------
    >>> from primitives import kernels
    >>> c3, c4, c5 = kernels.quintic_hermite()(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0)
    >>> round(float(c3), 6), round(float(c4), 6), round(float(c5), 6)
    (10.0, -15.0, 6.0)
    """
    return _generated.quintic_hermite


def _matrix_kernel(f):
    def call(*a):
        return np.array(f(*a), dtype=float)

    return call


@cache
def slack_basis() -> Callable[..., Any]:
    """``(beta, h, sigma) -> (4, 4[, n])``: derivative ``n`` (row) of basis function ``j``.

    Examples
    --------
    >>> from primitives import kernels
    >>> rows = kernels.slack_basis()(1.0, 2.0, np.array([0.0, 1.0, 2.0]))
    >>> rows.shape
    (4, 4, 3)
    """
    f = _generated.slack_derivatives

    def call(beta, h, sigma):
        sigma = np.asarray(sigma, dtype=float)
        rows = f(beta, h, sigma)
        return np.array([[np.broadcast_to(e, sigma.shape) for e in row] for row in rows],
                        dtype=float)

    return call


@cache
def slack_boundary() -> Callable[..., Any]:
    """``(beta, h) -> (M0, Mh, G, G2)``: basis derivatives 0..3 at both ends and Gram matrices.

    Examples
    --------
    >>> from primitives import kernels
    >>> M0, Mh, G, G2 = kernels.slack_boundary()(1.0, 2.0)
    >>> M0.shape, Mh.shape, G.shape, G2.shape
    ((4, 4), (4, 4), (4, 4), (4, 4))
    >>> bool(np.allclose(G, G.T))
    True
    """
    fs = [_matrix_kernel(f) for f in (_generated.slack_M0, _generated.slack_Mh,
                                      _generated.slack_gram, _generated.slack_gram2)]

    def call(beta, h):
        return tuple(f(beta, h) for f in fs)

    return call


def saturated_integrals() -> Callable[..., Any]:
    """``(x, h) -> (V_along, V_across, P_along, P_across)`` for ``h > 0`` (NumPy).

    Examples
    --------
    >>> from primitives import kernels
    >>> parts = kernels.saturated_integrals()(0.0, 1.0)
    >>> len(parts)
    4
    """
    return _generated.saturated_integrals
