"""The flock simulation's configuration: :class:`FlockConfig` and the seeded initial flock.

Every field is validated when the record is made (messages name the field and the value);
:meth:`FlockConfig.params` gives the single-boid :class:`planner.params.Params` the planner
uses, and :func:`initial_flock` the seeded starting state when ``initial`` is not given.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from planner.tolerances import COINCIDENT_ATOL
from primitives.validation import (
    distinct_points,
    finite_array,
    integer_at_least,
    nonnegative_scalar,
    optional_positive,
    positive_scalar,
)

if TYPE_CHECKING:  # imported where it is used, in FlockConfig.params
    from planner.params import Params

__all__ = [
    "POLICIES",
    "ORDERS",
    "TOPOLOGIES",
    "TERMINALS",
    "SAMPLES_PER_REPLAN",
    "GRID_SPACING",
    "GRID_JITTER",
    "INITIAL_SPEED",
    "HEADING_SPREAD",
    "SPEED_SPREAD",
    "FlockConfig",
    "initial_flock",
    "grid_flock",
]

POLICIES: tuple[str, ...] = ("event", "periodic")
ORDERS: tuple[str, ...] = ("sequential", "asynchronous")
TOPOLOGIES: tuple[str, ...] = ("knn", "fixed")
#: Terminal conditions of the boids' plans: the paper's free terminal state, or the
#: predicted centre's velocity at the horizon's end with the position free.
TERMINALS: tuple[str, ...] = ("free", "centre-velocity")

#: Default sample (and sensing, and zero-order-hold) step: ``replan_period / SAMPLES_PER_REPLAN``.
SAMPLES_PER_REPLAN: int = 4

#: Default initial grid spacing in units of R (at least what keeps jittered neighbours from
#: overlapping, at most D / 1.5): 4R leaves about 2R between neighbouring discs (a 3R grid
#: left too little room and its first plans collided, see ``docs/flock.md``).
GRID_SPACING: float = 4.0
#: Jitter of the initial grid, as a fraction of the spacing (uniform in each coordinate).
GRID_JITTER: float = 0.1
#: Mean initial speed (m/s), reduced to half of v_max when that is smaller.
INITIAL_SPEED: float = 1.0
#: Spread of the initial headings around the common one (radians, uniform +-): 60 degrees.
HEADING_SPREAD: float = float(np.pi / 3)
#: Spread of the initial speeds around ``INITIAL_SPEED`` (m/s, uniform +-).
SPEED_SPREAD: float = 0.5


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

    ``FlockConfig()`` is the default scenario (the same as :meth:`default`); every field can
    be replaced by a keyword (``FlockConfig(n=50, policy="periodic")``).

    Parameters
    ----------
    n : int
        Number of boids, ``n >= 2``.
    k : int
        Neighbourhood size, ``1 <= k < n``.
    R : float
        Boid radius (m), ``> 0``; two boids collide when their centres come closer than 2R.
    D : float
        Flocking radius (m), ``> 0``: a boid keeps within D of its neighbourhood centre
        (soft, weighted by ``alpha``).
    alpha : float
        Slack weight of the soft task constraint, ``>= 0``.
    v_max : float or None
        Speed limit (m/s, ``None`` = unlimited).
    u_max : float or None
        Control (acceleration) limit (m/s^2, ``None`` = unlimited).
    horizon : float
        Planning horizon (s).
    replan_period : float
        Longest time between two plans of a boid, ``0 < replan_period <= horizon``.
    policy : {"event", "periodic"}
        When boids replan: ``"event"`` periodically and also on a neighbourhood switch or an
        imminent constraint violation; ``"periodic"`` only every ``replan_period``.
    order : {"sequential", "asynchronous"}
        How simultaneous plans are resolved: colour batch by colour batch of the
        neighbourhood graph, or every boid on its own seeded clock.
    topology : {"knn", "fixed"}
        Neighbourhoods: the k nearest neighbours sensed at every sample, or those of t = 0
        kept for the whole run. Safety is kept against every nearby boid in both (the
        baselines of :mod:`planner.baselines` do so too when built by ``from_config``).
    terminal : {"free", "centre-velocity"}
        ``"free"``: Problem 1 as in the paper (free terminal state). ``"centre-velocity"``:
        every plan ends with the velocity the boid predicts for its neighbourhood centre,
        ``v_i(t0 + T) = c_i'(t0 + T)``, the terminal position free; when that problem has no
        hard-feasible plan the boid plans Problem 1 instead (see
        :class:`planner.flock.controllers.HybridPlanner`).
    warm_start : bool
        Start every replan's touch-set search from the touch points of the boid's previous
        plan, passing each neighbour on the same side as before (see
        :func:`planner.hybrid.solve_problem`); ``False`` plans every call from scratch.
    local_search : bool
        Improve every touch-set plan with safety points by the drop search
        (:mod:`planner.drop_search`): cheaper plans at more planner time (off by default:
        in a flock it costs planner time without making the flight cheaper; the
        measurements are in ``docs/flock.md``, "Drop search").
    workers : int
        Processes that plan the boids of one colour batch in parallel (``order =
        "sequential"``; the batch's boids all plan against the plans from before the batch,
        so the result is the same as with one); ``1`` plans in this process.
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

    Examples
    --------
    >>> from planner import FlockConfig
    >>> config = FlockConfig(n=10, k=3, R=0.25, D=1.5, alpha=10.0, v_max=2.0, u_max=5.0,
    ...                      horizon=2.0, replan_period=0.5, duration=2.0)
    >>> config.dt, config.topology, config.terminal
    (None, 'knn', 'free')
    >>> params = config.params()
    >>> params.R, params.D, params.k, params.horizon
    (0.25, 1.5, 3, 2.0)
    >>> FlockConfig(n=10, k=10, R=0.25, D=1.5, alpha=10.0, v_max=None, u_max=None, horizon=2.0,
    ...             replan_period=0.5, duration=2.0)
    Traceback (most recent call last):
        ...
    ValueError: k must be ...
    """

    n: int = 20
    k: int = 6
    R: float = 0.25
    D: float = 1.5
    alpha: float = 10.0
    v_max: float | None = None
    u_max: float | None = None
    horizon: float = 2.0
    replan_period: float = 0.5
    policy: str = "event"
    order: str = "sequential"
    topology: str = "knn"
    terminal: str = "free"
    warm_start: bool = True
    local_search: bool = False
    workers: int = 1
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
        set_(self, "terminal", _choice("terminal", self.terminal, TERMINALS))
        for name in ("warm_start", "local_search"):
            value = getattr(self, name)
            if not isinstance(value, bool | np.bool_):
                raise TypeError(f"{name} must be True or False, got {value!r}")
            set_(self, name, bool(value))
        set_(self, "workers", integer_at_least("workers", self.workers, 1))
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
                                     f"{self.v_max!r}, got |v_{i}| = {float(speed[i])!r}")
            distinct_points("initial positions", p, atol=COINCIDENT_ATOL * (1.0 + self.R))
            p.flags.writeable = False
            v.flags.writeable = False
            set_(self, "initial", (p, v))

    @classmethod
    def default(cls) -> FlockConfig:
        """The default scenario: a flock that starts in velocity disagreement.

        The same as ``FlockConfig()``: 20 boids, k = 6, R = 0.25, D = 1.5, 10 s, on a grid
        of spacing 4R (2R between neighbouring discs), headings spread over +-60 degrees and
        speeds over 0.5 .. 1.5 m/s (initial polarization about 0.84); slack weight alpha =
        10, event replanning every 0.5 s at most over a 2 s horizon, sequential colour
        batches, k-NN topology. Its outcomes over many seeds (polarization, collisions) are
        measured in ``docs/flock.md``.
        """
        return cls()

    @property
    def step(self) -> float:
        """The sample step actually used (``dt`` or its default)."""
        return self.dt if self.dt is not None else self.replan_period / SAMPLES_PER_REPLAN

    def params(self) -> Params:
        """The planner's :class:`planner.params.Params` for this scenario."""
        from planner.params import Params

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
    scale = 1.0 if v_max is None else min(1.0, 0.5 * v_max / (INITIAL_SPEED + speed_spread))
    return grid_flock(n, spacing, rng, heading_spread=heading_spread,
                      speed_spread=speed_spread, speed_scale=scale)


def grid_flock(n: int, spacing: float, rng: np.random.Generator, *, heading_spread: float,
               speed_spread: float, speed_scale: float = 1.0,
               jitter: float = GRID_JITTER) -> tuple[np.ndarray, np.ndarray]:
    """Boids on a jittered square grid with headings and speeds spread about common ones.

    The grid of ``spacing`` is filled row by row and centred at the origin; each boid moves
    by a uniform ``+-jitter * spacing`` per coordinate. Headings are a uniform common
    direction plus a uniform ``+-heading_spread``; speeds are uniform in
    ``INITIAL_SPEED +- speed_spread``, times ``speed_scale``. The draws from ``rng`` come in
    that order. Inputs are not validated here (callers do).

    Returns
    -------
    positions, velocities : arrays, shape (n, 2)
    """
    cols = int(np.ceil(np.sqrt(n)))
    idx = np.arange(n)
    grid = np.stack([idx % cols, idx // cols], axis=1).astype(float) * spacing
    grid -= grid.mean(axis=0)
    pos = grid + rng.uniform(-jitter, jitter, size=(n, 2)) * spacing
    heading = rng.uniform(0.0, 2.0 * np.pi) + rng.uniform(-heading_spread, heading_spread, n)
    speed = INITIAL_SPEED + rng.uniform(-speed_spread, speed_spread, n)
    if speed_scale != 1.0:
        speed = speed * speed_scale
    vel = speed[:, None] * np.stack([np.cos(heading), np.sin(heading)], axis=1)
    return pos, vel
