"""Theorem 1: the control is continuous where a boid enters a task- or safety-constrained arc."""

from __future__ import annotations

from hypothesis import strategies as st

from ..cases import PlanningCase
from ..claim import HOLDS, Claim, Outcome, failed, passed, undecided
from ..planning import case_centre, plan_case
from ..strategies import planning_cases
from ._planned import TRACKING, jump_tolerance, junction_report

__all__ = ["CLAIM", "SYMBOLIC", "check", "check_symbolic"]

PAPER = ("Let a boid i transition to a task, or safety-constrained arc at some time t1 for the "
         "fixed-topology case. Then the control input u_i(t1) is continuous.")

STATEMENT = (
    "Fixed topology (the centre is the mean of fixed neighbours' polynomial predictions), "
    "hard task constraint, no speed or control limits. At every junction of an 'optimal' "
    "plan of the library's planner that enters a task- or safety-tracking arc, and at every "
    "interior touch of the task circle (|g(t1)| <= 1e-6 D^2) or of a neighbour's safety "
    "circle (| |p - p_j|^2 - 4R^2 | <= 1e-6 4R^2), the measured control jump "
    "|u(t1+) - u(t1-)| from Trajectory.control_jumps() is at most CONTROL_JUMP_ATOL + "
    "CONTROL_JUMP_RTOL * max|u|. Whether these continuous entries are optimal at all is "
    "checked against the independent optimum in 'Planner: certified optimality'.")


def check(case: PlanningCase) -> Outcome:
    plan = plan_case(case)
    if plan.status != "optimal":
        return undecided(f"plan status {plan.status}")
    centre = case_centre(case)
    tol = jump_tolerance(plan.trajectory)
    entries = 0
    for t, jump, kind, on in junction_report(plan.trajectory, centre, case.params["D"],
                                             case.others, case.params["R"]):
        if kind in TRACKING or on:
            entries += 1
            if jump > tol:
                return failed(f"the plan ({plan.description}) enters a constrained arc at "
                              f"t1={t:.4g} with a control jump {jump:.3g} > {tol:.2g}",
                              time=t, jump=jump, kind=kind, structure=plan.description)
    if not entries:
        return undecided(f"no constrained junction in the plan ({plan.description})")
    return passed(f"{entries} constrained junctions, continuous ({plan.description})")


SYMBOLIC_STATEMENT = (
    "The proof's algebra, redone in SymPy by primitives.symbolic.theorem_1 with the corrected "
    "jump conditions lambda(t1-) = lambda(t1+) + (dN/dx)^T pi and H(t1-) = H(t1+) - pi . dN/dt "
    "(the paper prints lambda(t1-) = lambda(t1+) = pi dN/dx): the residual "
    "[H(t1-) - H(t1+) + pi . dN/dt] + |u+ - u-|^2 / 2 - 2 pi_1 (s . s') - pi_2 (s'' . s + "
    "s' . s') expands to exactly 0, so N = 0 and the second-order tangency leave "
    "|u(t1+) - u(t1-)|^2 = 0; and the paper's dN/dt and dN/dx are what differentiation gives.")


def check_symbolic(_: object) -> Outcome:
    from primitives import symbolic

    thm, tg = symbolic.theorem_1(), symbolic.tangency()
    residual = thm.result["residual"]
    if residual != 0:
        return failed(f"the residual does not vanish: {residual}")
    for name in ("dNdt_minus_paper", "dNdx_minus_paper"):
        if any(e != 0 for e in tg.steps[name]):
            return failed(f"the paper's {name.split('_')[0]} differs: {tg.steps[name]}")
    return passed("residual identically zero")


SYMBOLIC = Claim(name="Theorem 1 (symbolic reduction)", paper=PAPER,
                 statement=SYMBOLIC_STATEMENT, check=check_symbolic,
                 strategy=lambda prof: st.just(None), verdict=HOLDS,
                 budget={"ci": 1, "thorough": 1})

CLAIM = Claim(name="Theorem 1", paper=PAPER, statement=STATEMENT, check=check,
              strategy=lambda prof: planning_cases(kinds=("entry", "safety")),
              verdict=HOLDS, budget={"ci": 8, "thorough": 40})
