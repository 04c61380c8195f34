"""Property 2: once in velocity consensus with every constraint met, coasting is optimal."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from planner.flock.neighbourhoods import knn
from primitives import exact as pex
from primitives.trajectory import mean_trajectory

from ..cases import ConsensusFlock
from ..claim import HOLDS, Claim, Outcome, failed, passed
from ..strategies import coasting, consensus_flocks
from ..switching import knn_schedule
from ..tolerances import ACTIVE_ATOL, ORACLE_ATOL
from ._common import vec

if TYPE_CHECKING:  # the planner is looked up on use
    from planner.plans import Plan

__all__ = ["CLAIM", "check", "planner_plan"]

PAPER = ("If velocity consensus is achieved at a time t1, and eta_i^2(t1) = 0 for all i, "
         "then the globally optimal solution to Problem 1 is to maintain velocity consensus "
         "for all i and for all t >= t1.")

STATEMENT = (
    "For every safe flock (pairs >= 2R apart) in which all boids have one velocity v_c at "
    "t1 and every k-NN task constraint holds (g_i(t1) <= 0, so no slack is needed), over "
    "any horizon H: (a) if every boid coasts, every pairwise distance and every "
    "p_i - c_i stay constant on [t1, t1 + H] (exact polynomial extrema, within "
    "ACTIVE_ATOL), so no constraint is ever violated, the k-NN schedule never switches "
    "(the topology stays fixed) and the cost is 0, the global minimum of a non-negative "
    "cost; (b) where planner.plan is available, each boid's plan against its coasting "
    "neighbours has energy <= ORACLE_ATOL.")


def planner_plan() -> Callable[..., Plan] | None:
    """``planner.plan`` if the planner is installed, else ``None``."""
    import planner

    return getattr(planner, "plan", None)


def check(flock: ConsensusFlock) -> Outcome:
    p = flock.positions
    n = p.shape[0]
    vel = np.repeat(flock.velocity[None], n, axis=0)
    H = flock.horizon
    motions = coasting(p, vel, 0.0, H)
    nb = knn(p, flock.k)
    for i in range(n):
        for j in range(i + 1, n):
            lo, hi = pex.distance_squared_extrema(motions[i], motions[j])
            d0 = float(np.sum((p[i] - p[j]) ** 2))
            if max(abs(lo.value - d0), abs(hi.value - d0)) > ACTIVE_ATOL or lo.value < (
                    4 * flock.R ** 2):
                return failed(f"distance of boids {i}, {j} changes while coasting",
                              pair=[i, j])
        centre = mean_trajectory([motions[j] for j in nb[i]])
        lo, hi = pex.distance_squared_extrema(motions[i], centre)
        if hi.value - flock.D ** 2 > 0 or hi.value - lo.value > ACTIVE_ATOL:
            return failed(f"task offset of boid {i} changes or violates", boid=i)
        sched = knn_schedule(motions, i, flock.k)
        if sched.switch_times.size:
            return failed(f"boid {i}'s neighbourhood switches at {sched.switch_times}",
                          boid=i)
    plan = planner_plan()
    if plan is None:
        return passed("coasting keeps consensus (planner not available)")
    import planner

    params = planner.Params(R=flock.R, D=flock.D, k=flock.k, horizon=H)
    for i in range(n):
        centre = mean_trajectory([motions[j] for j in nb[i]])
        others = tuple(motions[j] for j in range(n) if j != i)
        res = plan(p[i], vel[i], t0=0.0, centre=centre, params=params, neighbours=others)
        e = float(res.trajectory.energy())
        if e > ORACLE_ATOL:
            return failed(f"the planner spends {e:.3g} J/kg at consensus (boid {i})",
                          boid=i, energy=e, kinds=list(res.kinds), state=vec(p[i]))
    return passed("coasting keeps consensus; the planner coasts")


CLAIM = Claim(name="Property 2", paper=PAPER, statement=STATEMENT, check=check,
              strategy=consensus_flocks, verdict=HOLDS, budget={"ci": 12, "thorough": 60})
