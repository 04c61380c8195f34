"""The decentralised flock simulation.

:func:`simulate` runs N boids for ``duration`` seconds and returns a
:class:`~planner.flock.result.FlockResult`. The same loop, the same k-NN neighbourhoods
(:mod:`planner.flock.neighbourhoods`) and the same metrics (:mod:`planner.metrics`) serve every
method, through one of two small protocols:

* a **planning controller** (:class:`PlanningController`): ``plan(p0, v0, *, t0, centre,
  neighbours, horizon)`` returns a plan with a ``trajectory`` (a
  :class:`primitives.Trajectory` from ``t0``), a ``status``, a ``slack_cost`` and a
  ``message``. The default, :class:`HybridPlanner`, calls :func:`planner.plan`. The loop
  runs decentralised MPC: every boid predicts its neighbours with their latest plans
  (extended by coasting past their end), takes the mean of its k neighbours' predictions as
  its centre (as :func:`primitives.mean_trajectory` would, exact pieces on the union of
  the breakpoints), keeps ``2R`` from its safety neighbours (its k nearest and every boid j
  with ``|p_i - p_j| <= 2R + (s_i + s_j) replan_period``, ``s`` the exact largest speed of
  a plan over the next period), and replans

  - periodically, at most ``replan_period`` after its previous plan, and
  - with ``policy="event"`` also when its neighbourhood switches, or when its current plan
    is about to violate a constraint (within the next ``replan_period``, checked exactly
    with polynomial roots) against its neighbours' current plans and one of those plans
    changed since it last planned (new information).

  Simultaneous action is resolved by ``order="sequential"`` (the boids due at one instant
  plan colour class by colour class of a greedy colouring of the symmetrised k-NN graph
  joined with the safety-neighbour graph; within a class all see the same predictions,
  and no two boids of a class are neighbours or safety neighbours) or
  ``order="asynchronous"`` (every boid on its own clock, shifted by a seeded phase in
  ``[0, replan_period)``; boids due at the same instant plan one after the other in a
  seeded priority order). States advance exactly along the piecewise-polynomial
  plans, and the executed motion of every boid is kept as polynomial pieces. A plan whose
  status is ``"infeasible"`` is not adopted: the boid keeps its previous plan. A
  ``"partial"`` plan (safe only up to its ``safe_until``, :mod:`planner.plans`) is
  adopted, and the boid plans again at the last sample not after ``safe_until`` at the
  latest (reason ``"expiring"``); so does a boid whose plan's horizon is about to end
  while its later plans failed. A ``"separating"`` plan (a boid already in contact pushed
  apart, :mod:`planner.separation`) is adopted too.

  The safety set covers one replanning period, but a plan lasts a whole horizon and is
  kept while later plans fail. So before a plan is adopted it is checked exactly (the
  *horizon check*) against the current plans of every boid that can come within ``2R`` of
  it before the horizon ends (``|p_i - p_j| <= 2R + (s_i + s_j) H``, ``s`` the exact
  largest speeds over the horizon; a partial plan is checked up to its ``safe_until``);
  the boids it would meet are added to the safety set and the boid plans again (at most
  :data:`~planner.flock.planning.HORIZON_ROUNDS` times). Every adopted plan is therefore
  safe, over its horizon (its checked stretch), against every plan adopted before it, as
  far as the controller keeps safety against the neighbours it is given.

  Plans are stored as padded piece arrays with a version per boid, and what is derived from
  them is cached on the versions (see :class:`~planner.flock.planning.Planning`), so the
  loop's own cost per plan is small against the planner's (measured by
  ``python -m benchmarks.bench_flock``, see ``docs/flock.md``).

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

import logging
from collections.abc import Callable

import numpy as np

from planner.flock.config import (
    FlockConfig,
    initial_flock,
)
from planner.flock.controllers import (
    HybridPlanner,
    PlanningController,
    ReactiveController,
)
from planner.flock.planning import Planning
from planner.flock.recording import Recorder, progress_callback
from planner.flock.result import FlockResult, pack_motions
from planner.flock.workers import Workers
from planner.metrics import compute_metrics, energy_per_boid
from primitives.pieces import concat
from primitives.tolerances import BREAK_RTOL

_log = logging.getLogger(__name__)

__all__ = ["simulate"]


def _initial_state(config: FlockConfig) -> tuple[np.ndarray, np.ndarray]:
    if config.initial is not None:
        return np.array(config.initial[0]), np.array(config.initial[1])
    return initial_flock(config.n, config.R, config.D, seed=config.seed, v_max=config.v_max,
                         heading_spread=config.heading_spread,
                         speed_spread=config.speed_spread, grid_spacing=config.grid_spacing)

def _run_reactive(config, controller, rec: Recorder, p, v, tick):
    from planner.baselines.stepping import zoh_step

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

def _run_planning(config, controller, rec: Recorder, p, v, tick):
    if config.workers > 1 and config.order == "sequential":
        workers = Workers(controller, config.workers)
        try:
            return _run_planning_with(config, controller, rec, p, v, tick, workers)
        finally:
            workers.close()
    return _run_planning_with(config, controller, rec, p, v, tick, None)

def _run_planning_with(config, controller, rec: Recorder, p, v, tick, workers):
    eng = Planning(config, controller, rec, p, v)
    eng.workers = workers
    times = rec.times
    n = p.shape[0]
    P = config.replan_period
    asynchronous = config.order == "asynchronous"
    phase = eng.rng.uniform(0.0, P, n) if asynchronous else np.zeros(n)
    steps = times.shape[0] - 1
    eps = BREAK_RTOL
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
            # the checked stretch of the plan ends before the next sample: plan now
            for i in np.nonzero(eng.safe_until < float(times[s + 1]) - eps)[0]:
                reasons.setdefault(int(i), "expiring")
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
    motions = [concat(eng.segments[i] + [last[i]]) for i in range(n)]
    return motions, eng.slack_total

def simulate(config: FlockConfig, *, progress: bool | Callable[[int, int], object] = False,
             controller: PlanningController | ReactiveController | None = None
             ) -> FlockResult:
    """Simulate a flock.

    Parameters
    ----------
    config : FlockConfig
    progress : bool or callable
        ``True`` shows a tqdm progress bar on stderr; a callable is called as
        ``progress(step, total)`` after every simulated step. Whatever it is, the size of
        the run and, after the first step, the expected wall time are logged at ``INFO``
        on the ``planner.flock.loop`` logger (the library never prints).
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

    Examples
    --------
    >>> from planner import FlockConfig, simulate
    >>> config = FlockConfig(n=6, k=2, R=0.25, D=1.5, alpha=10.0, v_max=2.0, u_max=5.0,
    ...                      horizon=2.0, replan_period=0.5, duration=1.0)
    >>> result = simulate(config)
    >>> result.positions.shape, float(result.times[-1])
    ((9, 6, 2), 1.0)
    >>> result.metrics["collisions"], bool(result.metrics["min_distance"] >= 2 * config.R)
    (0, True)
    >>> result.events[0].kind
    'replan'
    """
    if not isinstance(config, FlockConfig):
        raise TypeError(f"config must be a FlockConfig, got {type(config).__name__}")
    if controller is None:
        controller = HybridPlanner(config.params(), terminal=config.terminal,
                                   warm_start=config.warm_start,
                                   local_search=config.local_search)
    if isinstance(controller, PlanningController):
        runner = _run_planning
    elif isinstance(controller, ReactiveController):
        runner = _run_reactive
    else:
        raise TypeError(f"controller must have a plan(...) or a control(...) method, got "
                        f"{type(controller).__name__}")
    p, v = _initial_state(config)
    rec = Recorder(config, p)
    tick = progress_callback(rec.times.shape[0] - 1, progress, config)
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
