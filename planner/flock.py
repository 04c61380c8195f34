"""The decentralised flock simulation.

:func:`simulate` runs N boids for ``duration`` seconds and returns a
:class:`~planner.result.FlockResult`. The same loop, the same k-NN neighbourhoods
(:mod:`planner.neighbourhoods`) and the same metrics (:mod:`planner.metrics`) serve every
method, through one of two small protocols:

* a **planning controller** (:class:`PlanningController`): ``plan(p0, v0, *, t0, centre,
  neighbours, horizon)`` returns a plan with a ``trajectory`` (a
  :class:`primitives.Trajectory` from ``t0``), a ``status``, a ``slack_cost`` and a
  ``message``. The default, :class:`HybridPlanner`, calls :func:`planner.plan`. The loop
  runs decentralised MPC: every boid predicts its neighbours with their latest plans
  (extended by coasting past their end), takes the mean of its k neighbours' predictions as
  its centre (:func:`primitives.mean_trajectory`), and replans

  - periodically, at most ``replan_period`` after its previous plan, and
  - with ``policy="event"`` also when its neighbourhood switches, or when its current plan
    is about to violate a constraint (within the next ``replan_period``, checked exactly
    with polynomial roots) against its neighbours' current plans and one of those plans
    changed since it last planned (new information).

  Simultaneous action is resolved by ``order="sequential"`` (the boids due at one instant
  plan colour class by colour class of a greedy colouring of the symmetrised k-NN graph;
  within a class all see the same predictions, and no two boids of a class are
  neighbours) or ``order="asynchronous"`` (every boid on its own clock, shifted by a
  seeded phase in ``[0, replan_period)``; boids due at the same instant plan one after the
  other in a seeded priority order). States advance exactly along the piecewise-polynomial
  plans, and the executed motion of every boid is kept as polynomial pieces.

* a **reactive controller** (:class:`ReactiveController`): ``control(positions,
  velocities, neighbours) -> u`` for the whole flock, held constant over each step of
  length ``dt`` and stepped exactly (zero-order hold, :func:`planner.baselines.stepping.zoh_step`,
  which enforces ``v_max`` and ``u_max``), so its executed motion is polynomial too.

Neighbourhoods are sensed on the sample grid ``0, dt, 2 dt, ...`` (one KD-tree per
round, O(N log N)); with ``topology="fixed"`` they are frozen at t = 0. Energies are the
planner's ``1/2 * integral |u|^2``, integrated exactly from the executed motion for every
method alike.
"""

from __future__ import annotations

import dataclasses
import sys
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
from scipy.spatial import cKDTree

from primitives._validate import (
    finite_array,
    integer_at_least,
    nonnegative_scalar,
    optional_positive,
    positive_scalar,
)
from primitives.arcs import PolynomialArc
from primitives.tolerances import FEASIBILITY_ATOL, TIME_ATOL
from primitives.trajectory import Trajectory

from .metrics import CONTACT_ATOL, compute_metrics, energy_per_boid
from .neighbourhoods import colour_classes, greedy_colouring, knn, neighbourhood_switches
from .result import Event, FlockResult, pack_motions

__all__ = [
    "POLICIES",
    "ORDERS",
    "TOPOLOGIES",
    "SAMPLES_PER_REPLAN",
    "GRID_SPACING",
    "GRID_JITTER",
    "INITIAL_SPEED",
    "HEADING_SPREAD",
    "SPEED_SPREAD",
    "HERMITE_PIECES",
    "FlockConfig",
    "initial_flock",
    "PlanLike",
    "PlanningController",
    "ReactiveController",
    "HybridPlanner",
    "simulate",
]

POLICIES: tuple[str, ...] = ("event", "periodic")
ORDERS: tuple[str, ...] = ("sequential", "asynchronous")
TOPOLOGIES: tuple[str, ...] = ("knn", "fixed")

#: Default sample (and sensing, and zero-order-hold) step: ``replan_period / SAMPLES_PER_REPLAN``.
SAMPLES_PER_REPLAN: int = 4

#: Default initial grid spacing in units of R (at least what keeps jittered neighbours from
#: overlapping, at most D / 1.5).
GRID_SPACING: float = 3.0
#: Jitter of the initial grid, as a fraction of the spacing (uniform in each coordinate).
GRID_JITTER: float = 0.1
#: Mean initial speed (m/s), reduced to half of v_max when that is smaller.
INITIAL_SPEED: float = 1.0
#: Spread of the initial headings around the common one (radians, uniform +-).
HEADING_SPREAD: float = 0.5
#: Spread of the initial speeds around ``INITIAL_SPEED`` (m/s, uniform +-).
SPEED_SPREAD: float = 0.0

#: An arc that is not polynomial (e.g. an exponential slack arc) is recorded as this many
#: quintic Hermite pieces (position, velocity and control matched at their ends).
HERMITE_PIECES: int = 8


# ---------------------------------------------------------------------------------------
# configuration
# ---------------------------------------------------------------------------------------
def _spread(name: str, value, high: float) -> float:
    out = nonnegative_scalar(name, value)
    if out > high:
        raise ValueError(f"{name} must be <= {high!r}, got {value!r}")
    return out


def _choice(name: str, value, options: tuple[str, ...]) -> str:
    if value not in options:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, options))}, got {value!r}")
    return value


@dataclass(frozen=True, slots=True)
class FlockConfig:
    """A validated flock scenario.

    Parameters
    ----------
    n : int
        Number of boids, ``n >= 2``.
    k : int
        Neighbourhood size, ``1 <= k < n``.
    R, D : float
        Boid radius and flocking radius, ``> 0``.
    alpha : float
        Slack weight of the soft task constraint, ``>= 0``.
    v_max, u_max : float or None
        Speed and control limits (``None`` = unlimited).
    horizon : float
        Planning horizon (s).
    replan_period : float
        Longest time between two plans of a boid, ``0 < replan_period <= horizon``.
    policy : {"event", "periodic"}
    order : {"sequential", "asynchronous"}
    topology : {"knn", "fixed"}
    duration : float
        Simulated time (s).
    dt : float or None
        Sample, sensing and zero-order-hold step, ``<= replan_period`` (default
        ``replan_period / SAMPLES_PER_REPLAN``).
    seed : int
        Seed of the random initial flock and of the asynchronous phases.
    heading_spread : float
        Initial headings are a common random direction plus a uniform spread of
        +-``heading_spread`` radians, ``0 <= heading_spread <= pi``.
    speed_spread : float
        Initial speeds are uniform in ``INITIAL_SPEED +- speed_spread`` (m/s),
        ``0 <= speed_spread <= INITIAL_SPEED`` (scaled down with ``v_max``, see
        :func:`initial_flock`).
    grid_spacing : float
        Initial grid spacing in units of R (see :func:`initial_flock`), ``> 0``.
    initial : (positions, velocities) or None
        Initial state, two arrays of shape (n, d); default :func:`initial_flock`, and then
        ``heading_spread`` and ``speed_spread`` are ignored.
    """

    n: int
    k: int
    R: float
    D: float
    alpha: float = 10.0
    v_max: float | None = None
    u_max: float | None = None
    horizon: float = 2.0
    replan_period: float = 0.5
    policy: str = "event"
    order: str = "sequential"
    topology: str = "knn"
    duration: float = 10.0
    dt: float | None = None
    seed: int = 0
    heading_spread: float = HEADING_SPREAD
    speed_spread: float = SPEED_SPREAD
    grid_spacing: float = GRID_SPACING
    initial: tuple[np.ndarray, np.ndarray] | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "n", integer_at_least("n", self.n, 2))
        k = integer_at_least("k", self.k, 1)
        if k >= self.n:
            raise ValueError(f"k must be < n = {self.n}, got {self.k!r}")
        set_(self, "k", k)
        for name in ("R", "D", "horizon", "replan_period", "duration"):
            set_(self, name, positive_scalar(name, getattr(self, name)))
        set_(self, "alpha", nonnegative_scalar("alpha", self.alpha))
        for name in ("v_max", "u_max", "dt"):
            set_(self, name, optional_positive(name, getattr(self, name)))
        if self.replan_period > self.horizon:
            raise ValueError(f"replan_period must be <= horizon = {self.horizon!r}, got "
                             f"{self.replan_period!r}")
        if self.dt is not None and self.dt > self.replan_period:
            raise ValueError(f"dt must be <= replan_period = {self.replan_period!r}, got "
                             f"{self.dt!r}")
        set_(self, "policy", _choice("policy", self.policy, POLICIES))
        set_(self, "order", _choice("order", self.order, ORDERS))
        set_(self, "topology", _choice("topology", self.topology, TOPOLOGIES))
        set_(self, "seed", integer_at_least("seed", self.seed, 0))
        set_(self, "heading_spread", _spread("heading_spread", self.heading_spread, np.pi))
        set_(self, "speed_spread", _spread("speed_spread", self.speed_spread, INITIAL_SPEED))
        set_(self, "grid_spacing", positive_scalar("grid_spacing", self.grid_spacing))
        if self.initial is not None:
            try:
                pos, vel = self.initial
            except (TypeError, ValueError) as exc:
                raise TypeError(f"initial must be a (positions, velocities) pair, got "
                                f"{type(self.initial).__name__}") from exc
            p = finite_array("initial positions", pos, ndim=2)
            if p.shape[0] != self.n:
                raise ValueError(f"initial positions must have shape ({self.n}, d), got "
                                 f"shape {p.shape}")
            v = finite_array("initial velocities", vel, shape=p.shape)
            if self.v_max is not None:
                speed = np.linalg.norm(v, axis=1)
                if np.any(speed > self.v_max * (1 + 1e-12)):
                    i = int(np.argmax(speed))
                    raise ValueError(f"initial velocities must satisfy |v_i| <= v_max = "
                                     f"{self.v_max!r}, got |v_{i}| = {speed[i]!r}")
            p.flags.writeable = False
            v.flags.writeable = False
            set_(self, "initial", (p, v))

    @classmethod
    def default(cls) -> FlockConfig:
        """The default scenario: a flock that starts in velocity disagreement.

        20 boids, k = 6, R = 0.25, D = 1.5, 10 s, on a grid of spacing 4R (2R between
        neighbouring discs), headings spread over +-60 degrees and speeds over 0.5 .. 1.5
        m/s (initial polarization about 0.84); slack weight alpha = 10, event replanning
        every 0.5 s at most over a 2 s horizon, sequential colour batches, k-NN topology.
        Over seeds 0-19 it ends at polarization 0.95 on average without a collision
        (docs/flock.md).
        """
        return cls(n=20, k=6, R=0.25, D=1.5, heading_spread=np.pi / 3, speed_spread=0.5,
                   grid_spacing=4.0, duration=10.0)

    @property
    def step(self) -> float:
        """The sample step actually used (``dt`` or its default)."""
        return self.dt if self.dt is not None else self.replan_period / SAMPLES_PER_REPLAN

    def params(self):
        """The planner's :class:`planner.params.Params` for this scenario."""
        from .params import Params

        return Params(R=self.R, D=self.D, k=self.k, alpha=self.alpha, v_max=self.v_max,
                      u_max=self.u_max, horizon=self.horizon)

    def to_dict(self) -> dict:
        """JSON-serialisable fields (``initial`` as nested lists or ``None``)."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        if self.initial is not None:
            out["initial"] = [self.initial[0].tolist(), self.initial[1].tolist()]
        return out


def initial_flock(n: int, R: float, D: float, *, seed: int = 0, v_max: float | None = None,
                  heading_spread: float = HEADING_SPREAD, speed_spread: float = SPEED_SPREAD,
                  grid_spacing: float = GRID_SPACING) -> tuple[np.ndarray, np.ndarray]:
    """A seeded random flock without overlaps, tight enough that g_i <= 0 for most boids.

    The boids sit on a square grid, filled row by row and centred at the origin, of spacing
    ``s = max(s_min, min(grid_spacing * R, D / 1.5))`` with ``s_min`` just above
    ``2R / (1 - 2 * GRID_JITTER)``, so that a uniform jitter of ``GRID_JITTER * s`` per
    coordinate keeps every pair more than ``2R`` apart. With ``D`` well above the spacing
    (about ``D >= 4R``) most boids start with g_i <= 0; with ``D`` close to ``2R`` the
    boids on the rim of the grid do not. Headings are a random common direction plus a
    uniform spread of +-``heading_spread``; speeds are uniform in
    ``INITIAL_SPEED +- speed_spread``, all scaled down so that the fastest is at most
    ``v_max / 2``.

    Parameters
    ----------
    n : int
    R, D : float
    seed : int
    v_max : float or None
    heading_spread : float
        Radians, ``0 <= heading_spread <= pi``.
    speed_spread : float
        m/s, ``0 <= speed_spread <= INITIAL_SPEED``.
    grid_spacing : float
        Preferred spacing in units of R, ``> 0`` (default :data:`GRID_SPACING`).

    Returns
    -------
    positions, velocities : arrays, shape (n, 2)
    """
    n = integer_at_least("n", n, 1)
    R = positive_scalar("R", R)
    D = positive_scalar("D", D)
    heading_spread = _spread("heading_spread", heading_spread, np.pi)
    speed_spread = _spread("speed_spread", speed_spread, INITIAL_SPEED)
    rng = np.random.default_rng(integer_at_least("seed", seed, 0))
    grid_spacing = positive_scalar("grid_spacing", grid_spacing)
    spacing = max(2.0 * R / (1.0 - 2.0 * GRID_JITTER) * 1.0001, min(grid_spacing * R, D / 1.5))
    cols = int(np.ceil(np.sqrt(n)))
    idx = np.arange(n)
    grid = np.stack([idx % cols, idx // cols], axis=1).astype(float) * spacing
    grid -= grid.mean(axis=0)
    pos = grid + rng.uniform(-GRID_JITTER, GRID_JITTER, size=(n, 2)) * spacing
    heading = rng.uniform(0.0, 2.0 * np.pi) + rng.uniform(-heading_spread, heading_spread, n)
    speed = INITIAL_SPEED + rng.uniform(-speed_spread, speed_spread, n)
    if v_max is not None:
        speed = speed * min(1.0, 0.5 * v_max / (INITIAL_SPEED + speed_spread))
    vel = speed[:, None] * np.stack([np.cos(heading), np.sin(heading)], axis=1)
    return pos, vel


# ---------------------------------------------------------------------------------------
# controller protocols
# ---------------------------------------------------------------------------------------
@runtime_checkable
class PlanLike(Protocol):
    """What the loop reads from a plan (``planner.Plan`` has all of it)."""

    trajectory: Trajectory | None
    status: str
    slack_cost: float
    message: str


@runtime_checkable
class PlanningController(Protocol):
    """A planner the loop calls for one boid at a time."""

    def plan(self, p0: np.ndarray, v0: np.ndarray, *, t0: float, centre: Trajectory,
             neighbours: Sequence[Trajectory], horizon: float) -> PlanLike:
        """Plan boid motion from ``(p0, v0)`` at ``t0`` over ``horizon`` seconds.

        ``centre`` is the predicted neighbourhood centre and ``neighbours`` the predicted
        motions of the boids it must keep ``2R`` away from, all over ``[t0, t0 + horizon]``.
        """


@runtime_checkable
class ReactiveController(Protocol):
    """A whole-flock feedback law, held constant over each step (zero-order hold)."""

    def control(self, positions: np.ndarray, velocities: np.ndarray,
                neighbours: np.ndarray) -> np.ndarray:
        """Controls ``(N, d)`` for the state ``(N, d)``, ``(N, d)`` and neighbours ``(N, k)``."""


@dataclass(frozen=True, slots=True)
class HybridPlanner:
    """The default planning controller: :func:`planner.plan` with fixed parameters.

    Parameters
    ----------
    params : planner.params.Params
    """

    params: Any

    def plan(self, p0, v0, *, t0, centre, neighbours, horizon):
        plan = _planner_plan()
        if plan is None:
            raise RuntimeError("planner.plan is not available: the hybrid planner is not "
                               "installed in this tree; pass a controller to simulate()")
        return plan(p0, v0, t0=t0, centre=centre, params=self.params,
                    neighbours=tuple(neighbours), horizon=horizon)


def _planner_plan():
    """``planner.plan``, or the hybrid planner's module function before it is re-exported."""
    import importlib

    import planner

    plan = getattr(planner, "plan", None)
    if plan is None:
        try:
            plan = getattr(importlib.import_module("planner.hybrid"), "plan", None)
        except ImportError:
            plan = None
    return plan


# ---------------------------------------------------------------------------------------
# polynomial pieces, batched
# ---------------------------------------------------------------------------------------
Pieces = tuple[np.ndarray, np.ndarray]


def _hermite_pieces(arc, pieces: int) -> tuple[np.ndarray, np.ndarray]:
    """Quintic Hermite interpolant of a non-polynomial arc (p, v, u matched at the ends)."""
    breaks = np.linspace(arc.t0, arc.t1, pieces + 1)
    p, v, u = arc.position(breaks), arc.velocity(breaks), arc.control(breaks)
    coeffs = []
    for q in range(pieces):
        h = breaks[q + 1] - breaks[q]
        p0, v0, a0 = p[q], v[q], u[q]
        p1, v1, a1 = p[q + 1], v[q + 1], u[q + 1]
        c3 = (20 * (p1 - p0) - (8 * v1 + 12 * v0) * h - (3 * a0 - a1) * h * h) / (2 * h**3)
        c4 = (30 * (p0 - p1) + (14 * v1 + 16 * v0) * h + (3 * a0 - 2 * a1) * h * h) / (2 * h**4)
        c5 = (12 * (p1 - p0) - 6 * (v1 + v0) * h - (a0 - a1) * h * h) / (2 * h**5)
        coeffs.append(np.stack([p0, v0, 0.5 * a0, c3, c4, c5]))
    return breaks, np.array(coeffs)


def _pieces(traj: Trajectory) -> Pieces:
    """Polynomial pieces of a trajectory (exact for polynomial arcs)."""
    arcs = traj.arcs
    single = PolynomialArc.polynomial_pieces
    if all(isinstance(a, PolynomialArc) and type(a).polynomial_pieces is single for a in arcs):
        # one piece per arc: its coefficients as they are
        w = max(a.coeffs.shape[0] for a in arcs)
        coeffs = np.zeros((len(arcs), w, traj.dim))
        for q, a in enumerate(arcs):
            coeffs[q, : a.coeffs.shape[0]] = a.coeffs
        return np.array(traj.breaks, dtype=float), coeffs
    if traj.is_polynomial:
        return traj.polynomial_pieces()
    parts = []
    for arc in traj.arcs:
        try:
            b, c = arc.polynomial_pieces()
        except NotImplementedError:
            b, c = _hermite_pieces(arc, HERMITE_PIECES)
        parts.append((b, c))
    return _concat(parts)


def _concat(parts: Sequence[Pieces]) -> Pieces:
    m1 = max(c.shape[1] for _, c in parts)
    d = parts[0][1].shape[2]
    breaks = [parts[0][0][:1]]
    coeffs = []
    for b, c in parts:
        breaks.append(b[1:])
        pad = np.zeros((c.shape[0], m1, d))
        pad[:, : c.shape[1]] = c
        coeffs.append(pad)
    return np.concatenate(breaks), np.concatenate(coeffs)


def _shift_rows(c: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Taylor shift of many pieces at once: ``c (..., W, d)`` re-expanded at ``h (...)``.

    Repeated synthetic division (``W (W - 1) / 2`` vectorised multiply-adds).
    """
    out = np.moveaxis(c, -2, 0).astype(float, copy=True)  # (W, ..., d), contiguous slabs
    w = out.shape[0]
    hh = np.asarray(h, dtype=float)[..., None]
    for i in range(w - 1):
        for j in range(w - 2, i - 1, -1):
            out[j] += hh * out[j + 1]
    return np.moveaxis(out, 0, -2)


def _time_tol(lo: float, hi: float) -> float:
    return TIME_ATOL * (1.0 + abs(lo) + abs(hi))


def _horner(c: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity of pieces ``c (N, W, d)`` at local times ``tau (N,)``."""
    t = tau[:, None]
    w = c.shape[1]
    p = c[:, -1].copy()
    for k in range(w - 2, -1, -1):
        p = p * t + c[:, k]
    v = np.zeros_like(p) if w < 2 else (w - 1) * c[:, -1]
    for k in range(w - 2, 0, -1):
        v = v * t + k * c[:, k]
    return p, v


def _compact(b: np.ndarray, c: np.ndarray, tol: float) -> Pieces:
    """Drop pieces not longer than ``tol`` (a neighbour absorbs them; the polynomial is
    evaluated at most ``tol`` past its end) and trailing zero coefficients."""
    keep = np.diff(b) > tol
    if not keep.all():
        if not keep.any():
            keep[np.argmax(np.diff(b))] = True
        starts, coeffs = b[:-1][keep], c[keep]
        if starts[0] > b[0]:
            coeffs = coeffs.copy()
            coeffs[0] = _shift_rows(coeffs[:1], np.array([b[0] - starts[0]]))[0]
            starts = starts.copy()
            starts[0] = b[0]
        b, c = np.concatenate((starts, b[-1:])), coeffs
    used = np.nonzero(np.any(c != 0.0, axis=(0, 2)))[0]
    w = max(2, int(used[-1]) + 1 if used.size else 2)
    return b, c[:, :w]


def _trajectory(pieces: Pieces) -> Trajectory:
    b, c = pieces
    return Trajectory([PolynomialArc._make(b[q], b[q + 1], c[q]) for q in range(c.shape[0])],
                      _check=False)


def _ranges(c: np.ndarray, length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact smallest and largest ``|x(tau)|^2`` on ``[0, L]`` for many pieces at once.

    ``c (R, W, d)`` are vector pieces and ``length (R,)`` their lengths. The extremes are
    taken over the ends and the real parts of all roots of the derivative (companion
    eigenvalues, one batched eigenvalue call per degree), clipped to the piece; extra
    candidates cannot raise a maximum or lower a minimum, so none need filtering.
    """
    r, w, _ = c.shape
    n = 2 * w - 1
    outer = np.einsum("rid,rjd->rij", c, c)
    f = np.zeros((r, n))
    for i in range(w):
        f[:, i: i + w] += outer[:, i, :]
    if n == 1:  # constant pieces
        return f[:, 0], f[:, 0]
    f = f * length[:, None] ** np.arange(n)  # in sigma = tau / L, on [0, 1]
    df = f[:, 1:] * np.arange(1, n)
    big = np.abs(df).max(axis=1, initial=0.0)
    nz = np.abs(df) > 1e-13 * big[:, None]
    deg = np.where(nz.any(axis=1), n - 2 - np.argmax(nz[:, ::-1], axis=1), 0)
    cand = np.zeros((r, n))  # columns: 0 (sigma = 0), 1 (sigma = 1), roots
    cand[:, 1] = 1.0
    for m in np.unique(deg[deg >= 1]):
        rows = np.nonzero(deg == m)[0]
        a = df[rows, : m + 1]
        comp = np.zeros((rows.size, m, m))
        comp[:, np.arange(1, m), np.arange(m - 1)] = 1.0
        comp[:, :, -1] = -a[:, :m] / a[:, m:]
        cand[rows, 2: 2 + m] = np.clip(np.linalg.eigvals(comp).real, 0.0, 1.0)
    vals = np.broadcast_to(f[:, -1:], cand.shape).copy()
    for k in range(n - 2, -1, -1):
        vals = vals * cand + f[:, k: k + 1]
    return vals.min(axis=1), vals.max(axis=1)


def _segment_min(d0: np.ndarray, d1: np.ndarray, length: float) -> np.ndarray:
    """``min over tau in [0, L] of |d0 + d1 tau|`` for rows of ``(P, d)`` arrays."""
    dd = np.sum(d1 * d1, axis=1)
    tau = np.where(dd > 0.0, -np.sum(d0 * d1, axis=1) / np.where(dd > 0.0, dd, 1.0), 0.0)
    tau = np.clip(tau, 0.0, length)
    return np.linalg.norm(d0 + d1 * tau[:, None], axis=1)


class _Windows:
    """Several boids' plans cut to one interval ``[lo, hi]``, as padded arrays.

    ``breaks (G, Q + 1)`` are non-decreasing from ``lo`` to ``hi`` and ``coeffs (G, Q, W, d)``
    the local coefficients of each piece; rows with fewer pieces end in pieces of length
    zero at ``hi``. :meth:`combine` forms weighted sums of rows (a centre, a relative
    motion) on the union of their breaks, for many groups of rows at once.
    """

    __slots__ = ("breaks", "coeffs")

    def __init__(self, breaks: np.ndarray, coeffs: np.ndarray):
        self.breaks, self.coeffs = breaks, coeffs

    def all_pieces(self) -> list[Pieces]:
        """Every row as compact pieces: no piece shorter than the time tolerance (its
        neighbour absorbs it), no trailing zero coefficients."""
        b, c = self.breaks, self.coeffs
        length = np.diff(b, axis=1)
        tol = TIME_ATOL * (1.0 + np.abs(b[:, :1]) + np.abs(b[:, -1:]))
        keep = length > tol
        used = np.any(c != 0.0, axis=(1, 3))  # (G, W)
        width = np.maximum(2, c.shape[2] - np.argmax(used[:, ::-1], axis=1))
        whole = keep.all(axis=1)
        out = []
        for g in range(b.shape[0]):
            w = width[g]
            if whole[g]:
                out.append((b[g], c[g, :, :w]))
                continue
            kg = keep[g]
            starts = b[g, :-1][kg]
            if starts.size and starts[0] == b[g, 0]:  # only pieces of length zero dropped
                out.append((np.append(starts, b[g, -1]), c[g, kg, :w]))
            else:
                out.append(_compact(b[g], c[g, :, :w], float(tol[g, 0])))
        return out

    def combine(self, members: np.ndarray, weights: np.ndarray) -> _Windows:
        """Row q of the result is ``sum_s weights[s] * row members[q, s]``.

        Parameters
        ----------
        members : array of int, shape (G, S)
        weights : array, shape (S,)
        """
        bm = self.breaks[members]  # (G, S, Q + 1)
        g, s, q1 = bm.shape
        merged = np.sort(bm.reshape(g, s * q1), axis=1)
        start = merged[:, :-1]
        mid = 0.5 * (start + merged[:, 1:])  # (G, K)
        inner = bm[:, :, 1:-1]
        idx = np.sum(inner[:, :, None, :] <= mid[:, None, :, None], axis=3)  # (G, S, K)
        rows = self.coeffs[members[:, :, None], idx]  # (G, S, K, W, d)
        offset = start[:, None, :] - np.take_along_axis(bm, idx, axis=2)
        shifted = _shift_rows(rows, offset)
        return _Windows(merged, np.einsum("s,gskwd->gkwd", weights, shifted))

    def extremes(self) -> tuple[np.ndarray, np.ndarray]:
        """Exact smallest and largest ``|x|^2`` of every row on ``[lo, hi]``: (G,), (G,)."""
        g, q, w, d = self.coeffs.shape
        length = np.diff(self.breaks, axis=1)
        live = length > 0.0
        low = np.full((g, q), np.inf)
        high = np.full((g, q), -np.inf)
        if live.any():
            mn, mx = _ranges(self.coeffs[live], length[live])
            low[live], high[live] = mn, mx
        return low.min(axis=1), high.max(axis=1)


class _PlanStore:
    """Every boid's latest plan as polynomial pieces followed by a coast to ``inf``.

    Stored padded: ``breaks (N, M + 1)`` (``inf`` past the plan), ``coeffs (N, M, W, d)`` and
    ``acc (N, M)``, a bound on ``|u|`` over the rest of the plan from each piece on. All
    queries are vectorised over boids.
    """

    def __init__(self, p: np.ndarray, v: np.ndarray):
        n, d = p.shape
        self.breaks = np.full((n, 2), np.inf)
        self.breaks[:, 0] = 0.0
        self.coeffs = np.zeros((n, 1, 2, d))
        self.coeffs[:, 0, 0], self.coeffs[:, 0, 1] = p, v
        self.acc = np.zeros((n, 1))
        self.version = np.zeros(n, dtype=np.int64)

    def store(self, i: int, pieces: Pieces) -> None:
        """Make ``pieces`` (breaks (M + 1,), coeffs (M, m + 1, d)) boid i's plan."""
        b = np.asarray(pieces[0], dtype=float)
        c = np.asarray(pieces[1], dtype=float)
        length = b[1:] - b[:-1]
        tol = _time_tol(float(b[0]), float(b[-1]))
        if length.min() <= tol:
            b, c = _compact(b, c, tol)
            length = b[1:] - b[:-1]
        m, w = c.shape[0], c.shape[1]
        grow_m = m + 1 - self.coeffs.shape[1]
        grow_w = w - self.coeffs.shape[2]
        if grow_m > 0 or grow_w > 0:
            gm, gw = max(grow_m, 0), max(grow_w, 0)
            self.breaks = np.pad(self.breaks, ((0, 0), (0, gm)), constant_values=np.inf)
            self.coeffs = np.pad(self.coeffs, ((0, 0), (0, gm), (0, gw), (0, 0)))
            self.acc = np.pad(self.acc, ((0, 0), (0, gm)))
        row = self.breaks[i]
        row[: m + 1] = b
        row[m + 1:] = np.inf
        cf = self.coeffs[i]
        cf[:] = 0.0
        cf[:m, :w] = c
        powers = length[-1] ** np.arange(w)
        cf[m, 0] = powers @ c[-1]  # the coast after the plan starts at its end state
        if w > 1:
            cf[m, 1] = (np.arange(1, w) * powers[:-1]) @ c[-1, 1:]
        acc = self.acc[i]
        acc[:] = 0.0
        if w > 2:
            k = np.arange(2, w)
            mag = np.sqrt(np.sum(c[:, 2:] ** 2, axis=2)) * (k * (k - 1))  # (m, w - 2)
            bound = np.sum(mag * length[:, None] ** (k - 2), axis=1)
            acc[:m] = np.maximum.accumulate(bound[::-1])[::-1]
        self.version[i] += 1

    def states(self, t: float, rows: np.ndarray | None = None):
        """Positions, velocities and the ``|u|`` bound from ``t`` on, of boids ``rows``."""
        if rows is None:
            rows = np.arange(self.breaks.shape[0])
        b = self.breaks[rows]
        k = np.sum(b[:, 1:] <= t, axis=1)
        p, v = _horner(self.coeffs[rows, k], t - b[np.arange(rows.shape[0]), k])
        return p, v, self.acc[rows, k]

    def max_speed(self, lo: float, hi: float) -> np.ndarray:
        """Exact largest speed of every boid on ``[lo, hi]`` along its plan: shape (N,)."""
        win = self.windows(np.arange(self.breaks.shape[0]), lo, hi)
        c = win.coeffs
        w = c.shape[2]
        vel = c[:, :, 1:] * np.arange(1, w)[None, None, :, None] if w > 1 else c * 0.0
        _, high = _Windows(win.breaks, vel).extremes()
        return np.sqrt(np.maximum(high, 0.0))

    def windows(self, rows: np.ndarray, lo, hi) -> _Windows:
        """The plans of boids ``rows`` cut to ``[lo, hi]``, at or after their start.

        ``lo`` and ``hi`` are floats or arrays of shape (G,), one interval per row.
        """
        b = self.breaks[rows]
        lo = np.broadcast_to(np.asarray(lo, dtype=float), rows.shape)[:, None]
        hi = np.broadcast_to(np.asarray(hi, dtype=float), rows.shape)[:, None]
        first = np.sum(b[:, 1:] <= lo, axis=1)
        last = np.sum(b[:, 1:] < hi, axis=1)
        q = int(np.max(last - first)) + 1 if rows.size else 1
        qi = first[:, None] + np.arange(q)
        valid = qi <= last[:, None]
        qi = np.minimum(qi, last[:, None])
        bs = np.take_along_axis(b, qi, axis=1)
        cs = np.where(valid, np.maximum(bs, lo), hi)
        coeffs = _shift_rows(self.coeffs[rows[:, None], qi], np.where(valid, cs - bs, 0.0))
        return _Windows(np.concatenate((cs, hi), axis=1), coeffs)


# ---------------------------------------------------------------------------------------
# the loop
# ---------------------------------------------------------------------------------------
def _progress(total: int, enabled: bool) -> Callable[[int], None]:
    if not enabled:
        return lambda _s: None
    try:
        from tqdm import tqdm
    except ImportError:
        last = [-1.0]

        def plain(s: int) -> None:
            now = _time.monotonic()
            if s == total or now - last[0] > 0.5:
                last[0] = now
                sys.stderr.write(f"\rcdflock: simulating {s}/{total} steps")
                if s == total:
                    sys.stderr.write("\n")
                sys.stderr.flush()

        return plain
    bar = tqdm(total=total, desc="cdflock", unit="step", leave=False)

    def update(s: int) -> None:
        bar.update(s - bar.n)
        if s == total:
            bar.close()

    return update


class _Recorder:
    """Sample grid, sensing and the event log shared by both engines."""

    def __init__(self, config: FlockConfig, p: np.ndarray):
        self.config = config
        step = config.step
        count = max(1, int(np.ceil(config.duration / step - 1e-9)))
        self.times = np.minimum(np.arange(count + 1) * step, config.duration)
        self.times[-1] = config.duration
        n, d = p.shape
        self.positions = np.empty((count + 1, n, d))
        self.velocities = np.empty((count + 1, n, d))
        self.neighbours = np.empty((count + 1, n, config.k), dtype=np.int64)
        self.events: list[Event] = []
        self.nb = knn(p, config.k)
        self.fixed = config.topology == "fixed"

    def sense(self, s: int, p: np.ndarray) -> np.ndarray:
        """Neighbourhoods at sample s; logs switches; returns the switching mask.

        ``self.nb`` is replaced only when some neighbourhood switched, so code that caches
        on it (the colouring) sees the same array while the topology holds.
        """
        changed = np.zeros(p.shape[0], dtype=bool)
        if s > 0 and not self.fixed:
            new = knn(p, self.config.k)
            sw = neighbourhood_switches(self.nb, new)
            if len(sw):
                t = float(self.times[s])
                for b, ent, lea in sw:
                    self.events.append(Event(t, b, "switch",
                                             f"entering {ent.tolist()} leaving {lea.tolist()}"))
                changed = np.array(sw.changed)
                self.nb = new
        return changed

    def record(self, s: int, p: np.ndarray, v: np.ndarray) -> None:
        self.positions[s] = p
        self.velocities[s] = v
        self.neighbours[s] = self.nb


def _initial_state(config: FlockConfig) -> tuple[np.ndarray, np.ndarray]:
    if config.initial is not None:
        return np.array(config.initial[0]), np.array(config.initial[1])
    return initial_flock(config.n, config.R, config.D, seed=config.seed, v_max=config.v_max,
                         heading_spread=config.heading_spread,
                         speed_spread=config.speed_spread, grid_spacing=config.grid_spacing)


def _run_reactive(config, controller, rec: _Recorder, p, v, tick):
    from .baselines.stepping import zoh_step

    times = rec.times
    steps = times.shape[0] - 1
    n, d = p.shape
    coeffs = np.zeros((steps, n, 4, d))
    for s in range(steps):
        rec.sense(s, p)
        rec.record(s, p, v)
        u = np.asarray(controller.control(p, v, rec.nb), dtype=float)
        dt = float(times[s + 1] - times[s])
        step = zoh_step(p, v, u, dt, v_max=config.v_max, u_max=config.u_max)
        coeffs[s, :, 0], coeffs[s, :, 1] = p, v
        coeffs[s, :, 2] = 0.5 * step.controls
        p, v = np.array(step.positions), np.array(step.velocities)
        tick(s + 1)
    rec.sense(steps, p)
    rec.record(steps, p, v)
    motions = [(times.copy(), coeffs[:, i]) for i in range(n)]
    return motions, None


class _Planning:
    """State of the decentralised MPC loop with a planning controller.

    The latest plans live in one :class:`_PlanStore` with a version per boid, and every
    derived object is cached on those versions: a boid's prediction over ``[t, t + H]`` is
    cut and turned into a Trajectory once per planning instant and plan; a boid's centre is
    recomputed only when its neighbourhood or one of its neighbours' plans changed, and the
    centres of a whole batch are formed in one vectorised step.
    """

    def __init__(self, config: FlockConfig, controller, rec: _Recorder, p, v):
        self.config = config
        self.controller = controller
        self.rec = rec
        self.H = config.horizon
        self.P = config.replan_period
        n = p.shape[0]
        self.n = n
        self.store = _PlanStore(p, v)
        self.start = np.zeros(n)  # when the current plan began to be executed
        self.segments: list[list[Pieces]] = [[] for _ in range(n)]
        self.last_plan = np.full(n, -np.inf)  # time of the latest plan
        self.planned_seq = np.full(n, -1)  # batch number of the latest plan of each boid
        self.changed_seq = np.full(n, -1)  # batch number of the latest new trajectory
        self.seq = 0
        k = config.k
        self._pred: list[Trajectory | None] = [None] * n
        self._pred_key = np.full((n, 2), -1.0)  # (t, version) of the cached prediction
        self._centre: list[Trajectory | None] = [None] * n
        self._centre_t = np.full(n, np.nan)
        self._centre_nb = np.full((n, k), -1, dtype=np.int64)
        self._centre_ver = np.full((n, k), -1, dtype=np.int64)
        self._colouring: tuple[np.ndarray | None, np.ndarray | None] = (None, None)
        self.slack_total = 0.0
        self.rng = np.random.default_rng(config.seed + 1)
        self.priority = self.rng.permutation(n)

    # -- predictions and centres ----------------------------------------------------------
    def predictions(self, rows: np.ndarray, t: float) -> list[Trajectory]:
        """Boids ``rows``' latest plans over ``[t, t + H]`` (coasting past their end)."""
        ver = self.store.version[rows]
        stale = rows[(self._pred_key[rows, 0] != t) | (self._pred_key[rows, 1] != ver)]
        if stale.size:
            pieces = self.store.windows(stale, t, t + self.H).all_pieces()
            for j, pc in zip(stale.tolist(), pieces, strict=True):
                self._pred[j] = _trajectory(pc)
            self._pred_key[stale, 0] = t
            self._pred_key[stale, 1] = self.store.version[stale]
        return [self._pred[j] for j in rows.tolist()]

    def centres(self, batch: np.ndarray, t: float) -> list[Trajectory]:
        """Mean of the neighbours' predictions for every boid of ``batch``."""
        nb = self.rec.nb[batch]
        ver = self.store.version[nb]
        stale = (self._centre_t[batch] != t) | np.any(self._centre_nb[batch] != nb, axis=1) \
            | np.any(self._centre_ver[batch] != ver, axis=1)
        if stale.any():
            todo = batch[stale]
            need, inv = np.unique(self.rec.nb[todo], return_inverse=True)
            win = self.store.windows(need, t, t + self.H)
            k = nb.shape[1]
            mean = win.combine(inv.reshape(todo.shape[0], k), np.full(k, 1.0 / k))
            for i, pc in zip(todo.tolist(), mean.all_pieces(), strict=True):
                self._centre[i] = _trajectory(pc)
            self._centre_t[todo] = t
            self._centre_nb[todo] = nb[stale]
            self._centre_ver[todo] = ver[stale]
        return [self._centre[i] for i in batch.tolist()]

    # -- one planning instant ----------------------------------------------------------------
    def begin(self, t: float, p: np.ndarray, v: np.ndarray, acc: np.ndarray) -> None:
        """Spatial index of the instant: candidate pairs for safety within one period.

        ``s_i`` is boid i's largest speed over the next ``replan_period`` P along its
        current plan (exact, from the roots of the speed's derivative; ``v_max`` when there
        is a speed limit). Boids i and j are candidates when ``|p_i - p_j| <= 2R + (s_i +
        s_j) P``: found from the faster one's ball of radius ``2R + 2 s P`` in one KD-tree
        query. A boid's safety set is its candidates and its k nearest neighbours.
        """
        cfg = self.config
        n = self.n
        if cfg.v_max is not None:
            speed = np.full(n, cfg.v_max)
        else:
            speed = self.store.max_speed(t, t + self.P)
        safe = 2.0 * cfg.R
        balls = cKDTree(p).query_ball_point(p, safe + 2.0 * speed * self.P)
        rows = np.repeat(np.arange(n), [len(b) for b in balls])
        cols = np.fromiter((j for b in balls for j in b), dtype=np.int64, count=rows.size)
        gap = np.linalg.norm(p[rows] - p[cols], axis=1)
        keep = (rows != cols) & (gap <= safe + (speed[rows] + speed[cols]) * self.P)
        rows, cols = rows[keep], cols[keep]
        code = np.unique(np.concatenate((rows * n + cols, cols * n + rows)))  # symmetric
        rows, cols = code // n, code % n
        self.adj_cols = cols
        self.adj_ptr = np.concatenate(([0], np.cumsum(np.bincount(rows, minlength=n))))
        self._safety: dict[int, np.ndarray] = {}
        self._p, self._v, self._acc = p, v, acc

    def safety_set(self, i: int) -> np.ndarray:
        hit = self._safety.get(i)
        if hit is None:
            near = self.adj_cols[self.adj_ptr[i]: self.adj_ptr[i + 1]]
            hit = np.union1d(near, self.rec.nb[i])
            self._safety[i] = hit
        return hit

    def replan(self, batch: Sequence[int], t: float, reasons: dict[int, str],
               label: str = "", at_tick: bool = True) -> None:
        """One batch of simultaneous plans: all see the plans from before the batch."""
        rows = np.asarray(batch, dtype=np.int64)
        if at_tick:
            p0s, v0s = self._p[rows], self._v[rows]
        else:
            p0s, v0s, _ = self.store.states(t, rows)
        centres = self.centres(rows, t)
        self.predictions(np.unique(np.concatenate([self.safety_set(i) for i in batch])), t)
        new: dict[int, Pieces] = {}
        for q, i in enumerate(rows.tolist()):
            others = [self._pred[j] for j in self.safety_set(i).tolist()]  # fresh: see above
            result = self.controller.plan(p0s[q], v0s[q], t0=t, centre=centres[q],
                                          neighbours=others, horizon=self.H)
            status = str(getattr(result, "status", "optimal"))
            traj = getattr(result, "trajectory", None)
            cost = getattr(result, "slack_cost", 0.0) or 0.0
            self.rec.events.append(Event(t, i, "replan", f"{reasons.get(i, 'periodic')}; "
                                                         f"status {status}{label}"))
            if traj is None or status == "infeasible":
                msg = str(getattr(result, "message", ""))
                self.rec.events.append(Event(t, i, "infeasible", msg or status))
                traj = None
            elif cost > 0.0 or status == "slack":
                self.slack_total += float(cost)
                self.rec.events.append(Event(t, i, "slack", f"slack cost {float(cost)!r}"))
            if traj is not None:
                if abs(traj.t0 - t) > 1e3 * TIME_ATOL * (1.0 + abs(t)):
                    raise ValueError(f"controller returned a trajectory starting at "
                                     f"{traj.t0!r}, expected t0 = {t!r}")
                new[i] = _pieces(traj)
            self.last_plan[i] = t
            self.planned_seq[i] = self.seq
        if new:
            moved = np.array([i for i in new if t > self.start[i] + TIME_ATOL * (1.0 + t)],
                             dtype=np.int64)
            if moved.size:
                done = self.store.windows(moved, self.start[moved], t).all_pieces()
                for i, pc in zip(moved.tolist(), done, strict=True):
                    self.segments[i].append(pc)
        for i, pieces in new.items():
            self.store.store(i, pieces)
            self.start[i] = t
            self.changed_seq[i] = self.seq
        self.seq += 1


    # -- event trigger --------------------------------------------------------------------
    def violations(self, t: float, skip: np.ndarray) -> list[int]:
        """Boids whose plan breaks a constraint within ``[t, t + P]`` against new plans.

        Only a boid that sees new information (a watched boid -- a k-NN neighbour or a
        safety candidate -- changed its plan after the boid last planned) is checked. A
        bound from the current relative position and velocity and the largest ``|u|`` left
        in the plans prunes most checks; the rest are exact (:meth:`_Windows.extremes`),
        all at once. Call :meth:`begin` for this instant first.
        """
        n, nb = self.n, self.rec.nb
        k = nb.shape[1]
        degree = np.diff(self.adj_ptr)
        rows = np.concatenate((np.repeat(np.arange(n), k), np.repeat(np.arange(n), degree)))
        cols = np.concatenate((nb.ravel(), self.adj_cols))
        fresh = self.changed_seq[cols] > self.planned_seq[rows]
        seen = np.zeros(n, dtype=bool)
        seen[rows[fresh]] = True
        cand = np.nonzero(seen & ~skip)[0]
        if cand.size == 0:
            return []
        p, v, acc = self._p, self._v, self._acc
        P, D, safe = self.P, self.config.D, 2.0 * self.config.R
        curve = 0.5 * P * P
        # task: |s(t + tau)| <= max(|s0|, |s0 + w0 P|) + (P^2 / 2) (A_i + mean_j A_j)
        nbc = nb[cand]
        s0 = p[cand] - p[nbc].mean(axis=1)
        w0 = v[cand] - v[nbc].mean(axis=1)
        reach = np.maximum(np.linalg.norm(s0, axis=1), np.linalg.norm(s0 + w0 * P, axis=1))
        reach += curve * (acc[cand] + acc[nbc].mean(axis=1))
        pad = 1e-9 * (1.0 + D * D)
        task = cand[reach**2 > D * D + FEASIBILITY_ATOL - pad]
        # safety: |d(t + tau)| >= min_tau |d0 + w tau| - (P^2 / 2) (A_i + A_j)
        counts = degree[cand]
        pi = np.repeat(cand, counts)
        first = np.repeat(self.adj_ptr[cand] - (np.cumsum(counts) - counts), counts)
        pj = self.adj_cols[first + np.arange(pi.size)]
        if pi.size:
            near = _segment_min(p[pi] - p[pj], v[pi] - v[pj], P) - curve * (acc[pi] + acc[pj])
            keep = near < safe + 1e-9 * (1.0 + safe)
            pi, pj = pi[keep], pj[keep]
        if task.size == 0 and pi.size == 0:
            return []
        involved = np.unique(np.concatenate((task, nb[task].ravel(), pi, pj)))
        win = self.store.windows(involved, t, t + P)
        out: set[int] = set()
        if task.size:
            members = np.searchsorted(involved, np.concatenate((task[:, None], nb[task]), axis=1))
            rel = win.combine(members, np.concatenate(([1.0], np.full(k, -1.0 / k))))
            _, high = rel.extremes()
            out.update(task[high - D * D > FEASIBILITY_ATOL].tolist())
        if pi.size:
            members = np.searchsorted(involved, np.stack((pi, pj), axis=1))
            low, _ = win.combine(members, np.array([1.0, -1.0])).extremes()
            out.update(pi[low < (safe - CONTACT_ATOL) ** 2].tolist())
        return sorted(out)

    # -- the schedule ------------------------------------------------------------------------
    def batches(self, due: np.ndarray) -> list[list[int]]:
        """Order the boids due at one instant into batches of simultaneous planners."""
        if not due.size:
            return []
        if self.config.order == "asynchronous":
            rank = np.empty_like(self.priority)
            rank[self.priority] = np.arange(self.priority.size)
            return [[int(i)] for i in due[np.argsort(rank[due])]]
        if self._colouring[0] is not self.rec.nb:
            self._colouring = (self.rec.nb, greedy_colouring(self.rec.nb))
        chosen = np.zeros(self.n, dtype=bool)
        chosen[due] = True
        out = []
        for members in colour_classes(self._colouring[1]):
            batch = [int(i) for i in members if chosen[i]]
            if batch:
                out.append(batch)
        return out


def _run_planning(config, controller, rec: _Recorder, p, v, tick):
    eng = _Planning(config, controller, rec, p, v)
    times = rec.times
    n = p.shape[0]
    P = config.replan_period
    asynchronous = config.order == "asynchronous"
    phase = eng.rng.uniform(0.0, P, n) if asynchronous else np.zeros(n)
    steps = times.shape[0] - 1
    eps = 1e3 * TIME_ATOL
    acc = np.zeros(n)
    for s in range(steps + 1):
        t = float(times[s])
        if s > 0:
            p, v, acc = eng.store.states(t)
        switched = rec.sense(s, p)
        rec.record(s, p, v)
        if s == steps:
            break
        eng.begin(t, p, v, acc)
        reasons: dict[int, str] = {}
        if s == 0:
            reasons = dict.fromkeys(range(n), "initial")
        else:
            if not asynchronous:
                for i in np.nonzero(eng.last_plan + P <= t + eps)[0]:
                    reasons[int(i)] = "periodic"
            if config.policy == "event":
                for i in np.nonzero(switched)[0]:
                    reasons.setdefault(int(i), "switch")
                skip = np.zeros(n, dtype=bool)
                skip[list(reasons)] = True
                for i in eng.violations(t, skip):
                    reasons[i] = "violation"
        due = np.array(sorted(reasons), dtype=np.int64)
        for q, batch in enumerate(eng.batches(due)):
            eng.replan(batch, t, reasons, label=f"; batch {q}")
        if asynchronous:
            # own clocks: boid i plans at phase_i + m P for every integer m
            t_next = float(times[s + 1])
            clock = []
            for i in range(n):
                m = np.floor((t - phase[i]) / P) + 1.0
                tc = phase[i] + m * P
                while tc < t_next - eps:
                    if tc > t + eps:
                        clock.append((tc, int(i)))
                    tc += P
            clock.sort()
            for tc, i in clock:
                eng.replan([i], tc, {i: "periodic"}, at_tick=False)
        tick(s + 1)
    last = eng.store.windows(np.arange(n), eng.start, float(times[-1])).all_pieces()
    motions = [_concat(eng.segments[i] + [last[i]]) for i in range(n)]
    return motions, eng.slack_total


def simulate(config: FlockConfig, *, progress: bool = False, controller=None) -> FlockResult:
    """Simulate a flock.

    Parameters
    ----------
    config : FlockConfig
    progress : bool
        Show a progress bar (tqdm if installed, else a line on stderr).
    controller : PlanningController or ReactiveController, optional
        Default :class:`HybridPlanner` with ``config.params()``. An object with a ``plan``
        method runs the decentralised MPC loop, one with a ``control`` method is stepped
        with a zero-order hold (see the module notes).

    Returns
    -------
    FlockResult
        Samples on the grid ``0, dt, ..., duration``, the executed motions as polynomial
        pieces, the events (``replan`` with its reason and status, ``switch``, ``slack``,
        ``infeasible``), the metrics (:func:`planner.metrics.compute_metrics`, exact
        distances and energies) and ``config.to_dict()`` plus the controller's name.
    """
    if not isinstance(config, FlockConfig):
        raise TypeError(f"config must be a FlockConfig, got {type(config).__name__}")
    if controller is None:
        controller = HybridPlanner(config.params())
    if isinstance(controller, PlanningController):
        runner = _run_planning
    elif isinstance(controller, ReactiveController):
        runner = _run_reactive
    else:
        raise TypeError(f"controller must have a plan(...) or a control(...) method, got "
                        f"{type(controller).__name__}")
    p, v = _initial_state(config)
    rec = _Recorder(config, p)
    tick = _progress(rec.times.shape[0] - 1, progress)
    motions, slack = runner(config, controller, rec, p, v, tick)
    energy = energy_per_boid(motions)
    metrics = compute_metrics(rec.times, rec.positions, rec.velocities, rec.neighbours,
                              R=config.R, D=config.D, motions=motions, slack_cost=slack)
    events = sorted(rec.events, key=lambda e: e.time)
    cfg = config.to_dict()
    cfg["controller"] = type(controller).__name__
    breaks, coeffs, offsets = pack_motions(motions)
    return FlockResult(rec.times, rec.positions, rec.velocities, energy, rec.neighbours,
                       breaks, coeffs, offsets, events=tuple(events), metrics=metrics,
                       config=cfg)
