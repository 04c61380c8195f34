"""The planner and the flock simulation as the claims call them.

A thin layer over :func:`planner.plan`, :class:`planner.Params`, :func:`planner.simulate` and
the independent optimum :mod:`verification.oracle`: it builds their arguments from the
:mod:`verification.cases` records, so every claim calls the library in one way.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from primitives.trajectory import Trajectory, mean_trajectory

from .cases import FlockRun, PlanningCase

if TYPE_CHECKING:  # the planner and the oracle are imported on use
    from planner.flock.result import FlockResult
    from planner.params import Params
    from planner.plans import Plan

    from .oracle import OracleError

__all__ = ["plan_function", "params_class", "plan_case", "case_centre", "PlanController",
           "simulate_run", "oracle_for"]


def plan_function() -> Callable[..., Plan]:
    """``planner.plan`` (the single-boid hybrid planner)."""
    import planner

    fn = getattr(planner, "plan", None)
    if fn is None:
        from planner.hybrid import plan as fn
    return fn


def params_class() -> type[Params]:
    """``planner.Params``."""
    import planner

    cls = getattr(planner, "Params", None)
    if cls is None:
        from planner.params import Params as cls
    return cls


def case_centre(case: PlanningCase) -> Trajectory:
    """The centre of a case: the mean of its neighbours' predictions."""
    return mean_trajectory(list(case.neighbours))


def plan_case(case: PlanningCase) -> Plan:
    """Plan a :class:`PlanningCase` with the library's planner; returns its ``Plan``."""
    params = params_class()(**case.params)
    return plan_function()(case.p0, case.v0, t0=case.t0, centre=case_centre(case),
                           params=params, neighbours=tuple(case.others))


@dataclass(frozen=True)
class PlanController:
    """A planning controller for :func:`planner.simulate` that calls :func:`plan_function`."""

    params: Any

    def plan(self, p0: np.ndarray, v0: np.ndarray, *, t0: float, centre: Trajectory,
             neighbours: Sequence[Trajectory], horizon: float) -> Plan:
        return plan_function()(p0, v0, t0=t0, centre=centre, params=self.params,
                               neighbours=tuple(neighbours), horizon=horizon)


def simulate_run(run: FlockRun) -> FlockResult:
    """Simulate a :class:`FlockRun` with the library's flock loop and hybrid planner."""
    import planner

    cfg_cls = getattr(planner, "FlockConfig", None)
    sim = getattr(planner, "simulate", None)
    if cfg_cls is None or sim is None:
        from planner import FlockConfig as cfg_cls
        from planner.flock.loop import simulate as sim
    cfg = cfg_cls(**run.config)
    if getattr(planner, "plan", None) is None:
        return sim(cfg, controller=PlanController(cfg.params()))
    return sim(cfg)


def oracle_for(case: PlanningCase, *, n: int = 24) -> OracleError:
    """The direct-transcription optimum of a case on ``n`` and ``2 n`` intervals."""
    from .oracle import solve_with_error

    centre = case_centre(case)
    others = case.others
    prm = case.params
    H = prm["horizon"]

    def centre_fn(ts):
        return centre.position(np.clip(ts, centre.t0, centre.t1))

    def nb_fn(ts):
        return np.stack([o.position(np.clip(ts, o.t0, o.t1)) for o in others])

    return solve_with_error(case.p0, case.v0, H, centre_fn, n=n,
                            neighbours_fn=nb_fn if others else None, D=prm["D"], R=prm["R"],
                            v_max=prm.get("v_max"), u_max=prm.get("u_max"), t0=case.t0)
