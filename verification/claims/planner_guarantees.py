"""The library's own guarantees: plans are feasible, safe, and optimal where certified."""

from __future__ import annotations

import numpy as np

from planner.tolerances import LIMIT_RTOL, SAFETY_ATOL
from primitives import exact as pex
from primitives.tolerances import FEASIBILITY_ATOL

from ..cases import PlanningCase
from ..claim import HOLDS, Claim, Outcome, Pinned, failed, passed, undecided
from ..continuous import CentreSegment, largest_g, safety_margin
from ..planning import case_centre, oracle_for, plan_case
from ..strategies import planning_cases
from ..tolerances import ORACLE_ATOL, ORACLE_RTOL
from ._captured import case_example, packed_boid_example

__all__ = [
    "summary_example",
    "safety_touch_example",
    "FEASIBLE",
    "SUMMARY",
    "SAFE",
    "CERTIFIED",
    "UNCERTIFIED",
    "check_feasible",
    "check_summary",
    "check_safe",
    "check_certified",
    "check_uncertified",
]

FEASIBLE_STATEMENT = (
    "For every planning problem whose constraints hold at t0 (pairs >= 2R apart, "
    "g(t0) < 0, |v0| < v_max when a limit is set), the returned plan starts at (p0, v0) at "
    "t0 and, unless its status is 'infeasible': never comes closer than 2R to any other "
    "boid over [safe_from, safe_until] (the whole horizon unless the status is 'partial') "
    "(exact minimum of |p - p_j|^2 - 4R^2 >= -SAFETY_ATOL), keeps |v| <= v_max and "
    "|u| <= u_max (exact extrema, relative 1e-9), and with status 'optimal' keeps "
    "g <= FEASIBILITY_ATOL over the whole horizon.")

SUMMARY_STATEMENT = (
    "The ConstraintSummary a plan reports ('exact extreme constraint values along the "
    "plan') agrees with independent exact values: the largest g within 1e-6 D^2 and the "
    "smallest |p - p_j|^2 - 4R^2 over the neighbours within 1e-6 (1 + |margin|), computed by "
    "verification.continuous on the same trajectories and horizon.")

SAFE_STATEMENT = (
    "For planning problems in which the boid heads for a neighbour's path, every plan with "
    "status other than 'infeasible' keeps |p - p_j| >= 2R for all t in [safe_from, "
    "safe_until] ([t0, tf] unless the status is 'partial'), checked "
    "exactly by polynomial roots (verification.continuous.safety_margin, >= -SAFETY_ATOL); the "
    "tests cross-check the same minimum with shapely.")

CERTIFIED_STATEMENT = (
    "Where the planner certifies a plan as the global optimum (coast, terminal touch, "
    "touch set without safety points), its energy matches the independent direct-"
    "transcription optimum (verification.oracle, SLSQP on 24 and 48 intervals): "
    "|E_plan - E_oracle| <= ORACLE_RTOL * max(E_plan, E_oracle) + ORACLE_ATOL + "
    "3 * (two-grid error estimate).")

UNCERTIFIED_STATEMENT = (
    "Where the planner returns an 'optimal' plan without a certificate (tracking arcs, "
    "touch sets with safety points), its energy is no higher than the independent optimum: "
    "E_plan <= E_oracle (1 + ORACLE_RTOL) + ORACLE_ATOL + 3 * error estimate. The primitives "
    "hold s = p - c fixed on a tracking arc; in 2-D the true optimum may slide along the "
    "circle, which this measures.")


def _others_margin(plan, case):
    """Exact smallest safety margin over the stretch the plan says is safe,
    ``[safe_from, safe_until]`` (the whole horizon unless the status is 'partial' or
    'separating')."""
    t_from = plan.t0 if plan.safe_from is None else plan.safe_from
    t_until = plan.tf if plan.safe_until is None else plan.safe_until
    return safety_margin(plan.trajectory, case.others, case.params["R"], t_from, t_until)


def check_feasible(case: PlanningCase) -> Outcome:
    plan = plan_case(case)
    tr = plan.trajectory
    if (np.max(np.abs(tr.position(case.t0) - case.p0)) > 1e-9 * (1 + np.max(np.abs(case.p0)))
            or np.max(np.abs(tr.velocity(case.t0) - case.v0)) > 1e-9 * (
                1 + np.max(np.abs(case.v0)))):
        return failed("the plan does not start at the boid's state")
    if plan.status == "infeasible":
        return undecided(f"infeasible: {plan.message}")
    if not tr.is_polynomial:
        return undecided("non-polynomial plan")
    prm = case.params
    margin, t_m, j = _others_margin(plan, case)
    if margin < -SAFETY_ATOL:
        return failed(f"safety violated: |p - p_j|^2 - 4R^2 = {margin:.3g} at t={t_m:.4g} "
                      f"(neighbour {j}, {plan.description})", margin=margin, time=t_m)
    vmax = prm.get("v_max")
    smax = pex.speed_extrema(tr)[1]
    if vmax is not None and smax.value > vmax * (1 + LIMIT_RTOL) + 1e-12:
        return failed(f"speed {smax.value:.6g} > v_max {vmax:.6g} at t={smax.time:.4g}")
    umax = prm.get("u_max")
    cmax = pex.control_extrema(tr)[1]
    if umax is not None and cmax.value > umax * (1 + LIMIT_RTOL) + 1e-12:
        return failed(f"control {cmax.value:.6g} > u_max {umax:.6g} at t={cmax.time:.4g}")
    centre = case_centre(case)
    g = largest_g(tr, [CentreSegment(plan.t0, plan.tf, centre)], prm["D"])
    if plan.status == "optimal" and g.value > FEASIBILITY_ATOL:
        return failed(f"task violated by an 'optimal' plan: g = {g.value:.3g} at "
                      f"t={g.time:.4g} ({plan.description})", g=g.value, time=g.time)
    return passed(f"{plan.status} {plan.description}")


def check_summary(case: PlanningCase) -> Outcome:
    plan = plan_case(case)
    tr = plan.trajectory
    if not tr.is_polynomial:
        return undecided("non-polynomial plan")
    prm = case.params
    margin, t_m, _ = _others_margin(plan, case)
    g = largest_g(tr, [CentreSegment(plan.t0, plan.tf, case_centre(case))], prm["D"])
    mc = plan.max_constraint
    if abs(mc.task - g.value) > 1e-6 * prm["D"] ** 2:
        return failed(f"reported largest g {mc.task:.6g} differs from the exact {g.value:.6g}",
                      reported=mc.task, exact=g.value)
    if case.others and abs(mc.safety - margin) > 1e-6 * (1 + abs(margin)):
        return failed(f"reported safety margin {mc.safety:.6g} (at t={mc.safety_time}) "
                      f"differs from the exact {margin:.6g} (at t={t_m:.4g}; "
                      f"{plan.status} {plan.description})", reported=mc.safety, exact=margin,
                      exact_time=t_m)
    return passed()


def check_safe(case: PlanningCase) -> Outcome:
    plan = plan_case(case)
    if plan.status == "infeasible":
        return undecided(f"infeasible: {plan.message}")
    margin, t_m, j = _others_margin(plan, case)
    if margin < -SAFETY_ATOL:
        return failed(f"|p - p_j|^2 - 4R^2 = {margin:.3g} at t={t_m:.4g} (neighbour {j}, "
                      f"{plan.status} {plan.description})", margin=margin, time=t_m)
    return passed(f"margin {margin:.3g}")


def _compare(case: PlanningCase, plan):
    orc = oracle_for(case)
    if not orc.fine.success:
        return None
    return orc


def check_certified(case: PlanningCase) -> Outcome:
    plan = plan_case(case)
    if plan.status != "optimal" or not plan.certified:
        return undecided(f"not certified ({plan.status} {plan.description})")
    if plan.energy == 0.0:
        return passed("coast")  # zero energy: nothing can be cheaper
    orc = _compare(case, plan)
    if orc is None:
        return undecided("the oracle did not converge")
    e_o, e_p = orc.energy, plan.energy
    tol = ORACLE_RTOL * max(e_p, e_o) + ORACLE_ATOL + 3 * orc.error
    if abs(e_p - e_o) > tol:
        return failed(f"certified {plan.description} energy {e_p:.6g} vs oracle {e_o:.6g} "
                      f"(+- {tol:.2g})", energy=e_p, oracle=e_o, error=orc.error,
                      structure=plan.description)
    return passed(f"{plan.description}: {e_p:.5g} vs {e_o:.5g}")


def check_uncertified(case: PlanningCase) -> Outcome:
    plan = plan_case(case)
    if plan.status != "optimal" or plan.certified:
        return undecided(f"certified or not optimal ({plan.status} {plan.description})")
    orc = _compare(case, plan)
    if orc is None:
        return undecided("the oracle did not converge")
    e_o, e_p = orc.energy, plan.energy
    tol = ORACLE_RTOL * e_o + ORACLE_ATOL + 3 * orc.error
    if e_p > e_o + tol:
        return failed(f"{plan.description} energy {e_p:.6g} exceeds the oracle's {e_o:.6g} by "
                      f"{(e_p - e_o) / max(e_o, 1e-300):.1%}", energy=e_p, oracle=e_o,
                      error=orc.error, structure=plan.description, kinds=list(plan.kinds))
    return passed(f"{plan.description}: {e_p:.5g} vs {e_o:.5g}")


FEASIBLE = Claim(name="Planner: plans are feasible", paper="Library guarantee "
                 "(planner.plans): every hard constraint holds along an 'optimal' plan; "
                 "safety and the limits along a 'slack' plan.", statement=FEASIBLE_STATEMENT,
                 check=check_feasible, strategy=lambda prof: planning_cases(), verdict=HOLDS,
                 budget={"ci": 6, "thorough": 40})

def summary_example() -> PlanningCase:
    """Three coasting neighbours, limits set; the plan is a terminal touch
    (``verification/data/three_coasting_neighbours.json``)."""
    return case_example("three_coasting_neighbours")


SUMMARY = Claim(name="Planner: reported constraint summary", paper="planner.plans."
                "ConstraintSummary: exact extreme constraint values along a plan, and when "
                "they occur.", statement=SUMMARY_STATEMENT, check=check_summary,
                strategy=lambda prof: planning_cases(), verdict=HOLDS,
                pinned=(Pinned("three coasting neighbours, limits (regression)", summary_example),),
                budget={"ci": 6, "thorough": 40, "ci-shrink": 60},
                note="Pinned: a case where an earlier planner reported a pruning bound "
                     "(0.1705, no time) instead of the exact margin 0.2165.")

SAFE = Claim(name="Planner: safety along plans", paper="Library guarantee: safety is never "
             "relaxed.", statement=SAFE_STATEMENT, check=check_safe,
             strategy=lambda prof: planning_cases(kinds=("safety",)), verdict=HOLDS,
             budget={"ci": 6, "thorough": 40})

CERTIFIED = Claim(name="Planner: certified optimality", paper="Library guarantee: a "
                  "certified plan is the global optimum of Problem 1.",
                  statement=CERTIFIED_STATEMENT, check=check_certified,
                  strategy=lambda prof: planning_cases(kinds=("task", "entry")),
                  verdict=HOLDS, budget={"ci": 8, "thorough": 30, "ci-shrink": 4,
                                         "thorough-shrink": 8})

def safety_touch_example() -> PlanningCase:
    """One neighbour (k = 1) accelerating across the boid's path; the plan touches its
    safety circle, a touch set with a safety point
    (``verification/data/crossing_neighbour.json``)."""
    return case_example("crossing_neighbour")


UNCERTIFIED = Claim(name="Planner: uncertified plans vs optimum", paper="docs/design.md: the "
                    "four primitives hold s fixed, so they can be suboptimal where the "
                    "optimum slides along the circle; measure how much.",
                    statement=UNCERTIFIED_STATEMENT, check=check_uncertified,
                    strategy=lambda prof: planning_cases(kinds=("task", "safety")),
                    verdict=HOLDS,
                    pinned=(Pinned("packed boid from a flock run (default scenario, seed 19, "
                                   "t = 5.25 s)", packed_boid_example),
                            Pinned("neighbour crossing the path, safety touch",
                                   safety_touch_example)),
                    budget={"ci": 3, "thorough": 20, "ci-shrink": 4, "thorough-shrink": 8},
                    note="Regression pins: a boid packed against touching neighbours, 33.7 J "
                         "against the optimum's 0.215 J while the touch-set search took the "
                         "first side it met of each neighbour (now both sides of the first "
                         "three touched are tried); a neighbour crossing the path, 5.5 % above "
                         "the optimum while moved safety points kept their first half-space. "
                         "The claim is measured on generated cases; the flock's own slack "
                         "plans are not covered by it.")
