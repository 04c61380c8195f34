"""The benchmark scenarios and methods: the common setting, the seeded initial flocks, the
:class:`planner.FlockConfig` of each scenario and seed, and the controller of each method.

Scenarios (:data:`SCENARIOS`): a default flock of 30 boids, a large flock of 1000, a flock
that starts with high velocity disagreement and a flock that must squeeze into a small
flocking radius. Methods (:data:`METHODS`): ``hybrid`` (:class:`planner.HybridPlanner`),
``hybrid_cv`` (the same, ending at the centre's velocity), ``reynolds``, ``olfati_saber`` and
``cbf_qp`` (parameters in :data:`BASELINE_PARAMS`). Running them is
:mod:`benchmarks.compare`, the document :mod:`benchmarks.render`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from planner import FlockConfig, HybridPlanner
from planner.baselines import CBFQP, OlfatiSaber, Reynolds
from planner.flock_config import GRID_JITTER, INITIAL_SPEED, grid_flock

__all__ = [
    "R",
    "K",
    "V_MAX",
    "U_MAX",
    "DT",
    "SPACING",
    "JITTER",
    "INITIAL_SPEED",
    "POLARIZED",
    "Scenario",
    "SCENARIOS",
    "METHODS",
    "PLANNERS",
    "METHOD_TITLES",
    "BASELINE_PARAMS",
    "BASELINES",
    "initial_state",
    "scenario_config",
    "make_controller",
]

# ---------------------------------------------------------------------------------------
# the common setting
# ---------------------------------------------------------------------------------------
#: Boid radius (m): two boids collide when their centres are closer than 2R.
R: float = 0.25
#: Neighbourhood size of every method (k nearest neighbours).
K: int = 6
#: Speed limit (m/s) and control limit (m/s^2), the same for every method.
V_MAX: float = 2.0
U_MAX: float = 5.0
#: Sample, sensing and zero-order-hold step (s), the same for every method.
DT: float = 0.05
#: Initial grid spacing (m), 4.5 R; jitter +-10% of it per coordinate, so every initial pair is
#: at least 0.8 * SPACING = 3.6 R apart.
SPACING: float = 4.5 * R
#: Relative jitter of the initial grid (the library's default flock's).
JITTER: float = GRID_JITTER
#: Polarization threshold of the "time to polarization" metric.
POLARIZED: float = 0.95

@dataclass(frozen=True, slots=True)
class Scenario:
    """One benchmark scenario (the fields not listed use the common setting above).

    Attributes
    ----------
    name, title : str
        Key and heading.
    n : int
        Number of boids.
    D : float
        Flocking radius (m).
    heading_spread : float
        Initial headings: a random common direction plus a uniform ``+-heading_spread``
        (rad); ``pi`` makes them uniform on the circle.
    speed_spread : float
        Initial speeds uniform in ``INITIAL_SPEED +- speed_spread`` (m/s).
    duration, quick_duration : float
        Simulated time (s) of a full and of a ``--quick`` run.
    seeds, quick_seeds : tuple of int
        Seeds of a full and of a ``--quick`` run.
    large : bool
        Uses the large-flock budget.
    description : str
        One sentence for the docs.
    """

    name: str
    title: str
    n: int
    D: float
    heading_spread: float
    speed_spread: float
    duration: float
    quick_duration: float
    seeds: tuple[int, ...]
    quick_seeds: tuple[int, ...]
    large: bool = False
    description: str = ""

    def time(self, quick: bool) -> float:
        """Simulated time of a run (s)."""
        return self.quick_duration if quick else self.duration

    def seed_list(self, quick: bool) -> tuple[int, ...]:
        """Seeds of a run."""
        return self.quick_seeds if quick else self.seeds


SCENARIOS: dict[str, Scenario] = {
    s.name: s for s in (
        Scenario("default", "Default flock", n=30, D=1.5, heading_spread=np.pi / 2,
                 speed_spread=0.0, duration=20.0, quick_duration=10.0, seeds=(0, 1, 2, 3, 4),
                 quick_seeds=(0, 1, 2),
                 description="30 boids, headings within +-90 degrees of a common one "
                             "(initial polarization about 0.64), speed 1 m/s, D = 1.5 m."),
        Scenario("large", "Large flock", n=1000, D=1.5, heading_spread=np.pi / 2,
                 speed_spread=0.0, duration=10.0, quick_duration=5.0, seeds=(0, 1),
                 quick_seeds=(0,), large=True,
                 description="The default scenario with 1000 boids."),
        Scenario("disagreement", "High velocity disagreement", n=30, D=1.5,
                 heading_spread=np.pi, speed_spread=0.4, duration=20.0, quick_duration=10.0,
                 seeds=(0, 1, 2, 3, 4), quick_seeds=(0, 1, 2),
                 description="30 boids, headings uniform on the circle (initial polarization "
                             "near 0) and speeds uniform in [0.6, 1.4] m/s, D = 1.5 m."),
        Scenario("squeeze", "Squeeze", n=30, D=0.6, heading_spread=np.pi / 2,
                 speed_spread=0.0, duration=20.0, quick_duration=10.0, seeds=(0, 1, 2, 3, 4),
                 quick_seeds=(0, 1, 2),
                 description="The default start with D = 0.6 m = 2.4 R (D / (N R) = 0.08): "
                             "the boids start up to 1.125 m apart and must pack to near "
                             "contact (many start with g_i > 0)."),
    )
}

METHODS: tuple[str, ...] = ("hybrid", "hybrid_cv", "cbf_qp", "reynolds", "olfati_saber")

#: The methods that run the hybrid planner (planning controllers).
PLANNERS: tuple[str, ...] = ("hybrid", "hybrid_cv")

METHOD_TITLES: dict[str, str] = {
    "hybrid": "hybrid planner",
    "hybrid_cv": "hybrid planner, centre velocity at tf",
    "cbf_qp": "CBF-QP",
    "reynolds": "Reynolds",
    "olfati_saber": "Olfati-Saber",
}

#: Parameters of the baselines beyond the shared ``R``, ``v_max``, ``u_max`` (and ``D``);
#: anything not listed is the class default (see their docstrings). Olfati-Saber's ``kappa``
#: and ``c2`` differ from the paper's values (1.2 and 1): with ``kappa = 1.2`` (``r = 1.2 m``)
#: most k-NN neighbours of the 1.125 m start grid lie outside the interaction range and
#: Algorithm 1 fragments (largest g ~ 100 m^2 in trial runs, seeds 100-101); ``kappa = 1.6``
#: and ``c2 = 3`` were chosen on those trial seeds, never on the benchmark seeds.
BASELINE_PARAMS: dict[str, dict[str, Any]] = {
    "reynolds": {},
    "olfati_saber": {"kappa": 1.6, "c2": 3.0},
    "cbf_qp": {},
}

#: The baseline controller class of each reactive method.
BASELINES = {"reynolds": Reynolds, "olfati_saber": OlfatiSaber, "cbf_qp": CBFQP}


# ---------------------------------------------------------------------------------------
# scenarios and controllers
# ---------------------------------------------------------------------------------------
def initial_state(n: int, seed: int, *, heading_spread: float,
                  speed_spread: float) -> tuple[np.ndarray, np.ndarray]:
    """The seeded initial flock of a scenario (the same for every method).

    The boids fill a square grid of spacing :data:`SPACING` row by row, centred at the
    origin, each moved by a uniform jitter of ``+-JITTER * SPACING`` per coordinate; headings
    are a uniform common direction plus a uniform ``+-heading_spread``; speeds are uniform
    in ``INITIAL_SPEED +- speed_spread``.

    Parameters
    ----------
    n : int
    seed : int
    heading_spread : float
        Radians, in ``[0, pi]``.
    speed_spread : float
        m/s, in ``[0, INITIAL_SPEED)``.

    Returns
    -------
    positions, velocities : ndarray, shape (n, 2)
    """
    if not 0.0 <= heading_spread <= np.pi:
        raise ValueError(f"heading_spread must be in [0, pi], got {heading_spread!r}")
    if not 0.0 <= speed_spread < INITIAL_SPEED:
        raise ValueError(f"speed_spread must be in [0, {INITIAL_SPEED}), got {speed_spread!r}")
    return grid_flock(n, SPACING, np.random.default_rng(seed), heading_spread=heading_spread,
                      speed_spread=speed_spread, jitter=JITTER)


def scenario_config(scenario: Scenario | str, seed: int, *, quick: bool = True,
                    duration: float | None = None) -> FlockConfig:
    """The :class:`planner.FlockConfig` of one scenario and seed.

    Parameters
    ----------
    scenario : Scenario or str
        A scenario or its name in :data:`SCENARIOS`.
    seed : int
    quick : bool
        Use the ``--quick`` duration.
    duration : float, optional
        Override the simulated time (s).

    Returns
    -------
    FlockConfig
        ``k = K``, ``R``, ``D``, ``v_max = V_MAX``, ``u_max = U_MAX``, ``dt = DT``, the
        planner's defaults for the horizon (2 s), replanning period (0.5 s), event policy,
        sequential order, k-NN topology and slack weight, and :func:`initial_state`.
    """
    sc = SCENARIOS[scenario] if isinstance(scenario, str) else scenario
    p, v = initial_state(sc.n, seed, heading_spread=sc.heading_spread,
                         speed_spread=sc.speed_spread)
    return FlockConfig(n=sc.n, k=K, R=R, D=sc.D, v_max=V_MAX, u_max=U_MAX,
                       duration=sc.time(quick) if duration is None else duration, dt=DT,
                       seed=seed, initial=(p, v))


def make_controller(method: str, config: FlockConfig):
    """The controller of ``method`` for ``config`` (limits and radius from the scenario).

    Parameters
    ----------
    method : str
        One of :data:`METHODS`.
    config : FlockConfig

    Returns
    -------
    planner.HybridPlanner or planner.baselines.BaselineController
    """
    if method in PLANNERS:
        return HybridPlanner(config.params(),
                             terminal="centre-velocity" if method == "hybrid_cv" else "free")
    if method not in BASELINES:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    return BASELINES[method].from_config(config, **BASELINE_PARAMS[method])
