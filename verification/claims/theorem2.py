"""Theorem 2: with a fixed, connected topology the flock reaches velocity consensus."""

from __future__ import annotations

import numpy as np

from planner.flock.neighbourhoods import neighbourhood_centres

from ..cases import FlockRun
from ..claim import INCONCLUSIVE, Claim, Outcome, failed, passed, undecided
from ..planning import simulate_run
from ..strategies import fixed_flock_runs
from ..tolerances import CONSENSUS_ATOL, CONSENSUS_RTOL, STALL_RATIO

__all__ = ["CLAIM", "check", "spread"]

PAPER = ("For each boid i, if the parameter D is large enough that the boids do not always "
         "follow safety-constrained trajectories, then there exists some time t1 such that "
         "all boids j in N_i achieve velocity consensus.")

STATEMENT = (
    "Simulated with the library's flock loop (decentralised MPC, sequential colour "
    "batches, event replanning) and hybrid planner: n boids, topology='fixed' (k-NN frozen "
    "at t = 0) with k >= n/2 so the graph is connected, boids on a jittered lattice with "
    "velocities spread by up to 0.5 m/s per axis, D from 1.05 to 2 times the largest "
    "initial |p_i - c_i| and at least 2.5R (a small D packs the boids so that safety becomes "
    "active): every task constraint met at t = 0 (checked; else undecided). 'Velocity "
    "consensus' means the spread "
    "max_ij |v_i - v_j| <= CONSENSUS_ATOL + CONSENSUS_RTOL * spread(0); 'eventually' is "
    "decided on the finite run of profile.sim_duration seconds: consensus at the end "
    "holds; a spread that shrank by less than STALL_RATIO over the second half, although "
    "that half lasts longer than 2 D / spread (the time relative motion at that spread "
    "takes to cross the circle, so constraints must have acted), is a persistent "
    "non-consensus and a counterexample; anything else (still converging) is undecided.")


def spread(velocities: np.ndarray) -> np.ndarray:
    """``max_ij |v_i - v_j|`` per sample, ``(T, N, d) -> (T,)``."""
    v = np.asarray(velocities)
    return np.max(np.linalg.norm(v[:, :, None] - v[:, None], axis=3), axis=(1, 2))


def check(run: FlockRun) -> Outcome:
    res = simulate_run(run)
    cfg = run.config
    p0, nb0 = res.positions[0], res.neighbours[0]
    dev = np.linalg.norm(p0 - neighbourhood_centres(p0, nb0), axis=1)
    if np.max(dev) > cfg["D"]:
        return undecided("a task constraint is violated at t = 0")
    sp = spread(res.velocities)
    times = res.times
    data = dict(initial_spread=float(sp[0]), final_spread=float(sp[-1]),
                duration=float(times[-1]), slack=float(res.metrics["slack_cost"]),
                min_distance_over_2R=float(res.metrics["min_distance"]) / (2 * cfg["R"]))
    if sp[-1] <= CONSENSUS_ATOL + CONSENSUS_RTOL * sp[0]:
        return passed("consensus", **data)
    half = int(np.searchsorted(times, times[-1] / 2))
    crossing = 2 * cfg["D"] / max(sp[-1], 1e-300)
    if sp[-1] > STALL_RATIO * sp[half] and times[-1] - times[half] > crossing:
        return failed(f"velocity spread stalls at {sp[-1]:.3g} (from {sp[0]:.3g}) over the "
                      f"last {times[-1] - times[half]:.3g} s, longer than 2D/spread = "
                      f"{crossing:.3g} s", **data)
    return undecided(f"spread {sp[0]:.3g} -> {sp[-1]:.3g}: still converging", **data)


CLAIM = Claim(name="Theorem 2", paper=PAPER, statement=STATEMENT, check=check,
              strategy=fixed_flock_runs, verdict=INCONCLUSIVE,
              budget={"ci": 3, "thorough": 8, "ci-shrink": 1, "thorough-shrink": 2})
