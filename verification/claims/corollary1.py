"""Corollary 1: the optimal control is continuous everywhere (fixed topology)."""

from __future__ import annotations

from ..cases import PlanningCase
from ..claim import HOLDS, Claim, Outcome, failed, passed, undecided
from ..planning import case_centre, plan_case
from ..strategies import planning_cases
from ._planned import jump_tolerance, junction_report

__all__ = ["CLAIM", "check"]

PAPER = ("The optimal control input of each boid i is continuous everywhere for the fixed "
         "topology case.")

STATEMENT = (
    "Fixed topology, hard task constraint, no speed or control limits: every 'optimal' plan "
    "of the library's planner has |u(t+) - u(t-)| <= CONTROL_JUMP_ATOL + CONTROL_JUMP_RTOL "
    "* max|u| at every junction (Trajectory.control_jumps(), measured on the returned "
    "trajectory, whatever the arc kinds). Plans with status 'slack' or 'infeasible' are "
    "outside the claim (undecided).")


def check(case: PlanningCase) -> Outcome:
    plan = plan_case(case)
    if plan.status != "optimal":
        return undecided(f"plan status {plan.status}")
    tol = jump_tolerance(plan.trajectory)
    centre = case_centre(case)
    for t, jump, kind, _on in junction_report(plan.trajectory, centre, case.params["D"]):
        if jump > tol:
            return failed(f"control jumps by {jump:.3g} at t={t:.4g} into a {kind} arc "
                          f"(plan {plan.description}, kinds {plan.kinds})", time=t, jump=jump,
                          kinds=list(plan.kinds), structure=plan.description,
                          energy=plan.energy, certified=plan.certified)
    return passed(f"{len(plan.junctions)} junctions continuous ({plan.description})")


CLAIM = Claim(name="Corollary 1", paper=PAPER, statement=STATEMENT, check=check,
              strategy=lambda prof: planning_cases(kinds=("task", "entry", "safety")),
              verdict=HOLDS, budget={"ci": 6, "thorough": 40})
