"""Plans captured from flock simulations that once came out far from the optimum.

Each case is one ``planner.plan`` call recorded in a flock run (the state, the predicted
centre and neighbours as polynomial pieces), compared with the independent direct-
transcription optimum of :mod:`verification.oracle` on the same inputs.
"""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from planner import Params, plan
from planner.plan_tolerances import SAFETY_ATOL
from primitives.arcs import PolynomialArc
from primitives.tolerances import FEASIBILITY_ATOL
from primitives.trajectory import Trajectory
from verification import exact, oracle
from verification.cases import load_data, pieces_trajectory

DATA = Path(__file__).resolve().parents[1] / "data"


def _data(name: str) -> dict:
    """A captured call kept for the tests alone (``tests/data/<name>.json``); those the
    verification pins share are read by :func:`verification.cases.load_data`."""
    return json.loads((DATA / f"{name}.json").read_text())


def _call(case):
    centre = pieces_trajectory(case["centre"])
    nbs = tuple(pieces_trajectory(a) for a in case["neighbours"])
    return np.array(case["p0"]), np.array(case["v0"]), case["t0"], case["horizon"], centre, nbs


def _oracle(case, params, n=48, alpha=None, initial=None):
    p0, v0, t0, H, centre, nbs = _call(case)
    times = t0 + np.linspace(0.0, H, n + 1)
    return oracle.solve(p0, v0, H, centre.position(times), D=params.D, R=params.R,
                        neighbours=np.stack([nb.position(times) for nb in nbs]), t0=t0,
                        v_max=params.v_max, u_max=params.u_max, alpha=alpha, initial=initial)


# FlockConfig(n=8, k=4, R=0.25, D=1.5, topology="fixed", heading_spread=pi/3,
# speed_spread=0.5, grid_spacing=4.0, seed=3): boid 6's first plan (t = 0, colour batch 1).
# It starts inside its circle (g = -0.89); neighbour 3 closes in head-on and the coast passes
# it 0.09 m apart. The touch-set iteration moved the safety point of neighbour 3 in time with
# the half-space normal of its first time frozen, which asked the boid to be beside the
# neighbour 0.05 s into the plan: 3788 J, |u| 675 m/s^2, "optimal".
HUGE_PARAMS = Params(R=0.25, D=1.5, k=4, alpha=10.0, horizon=2.0)
HUGE_PLAN = _data("head_on_neighbour")


def test_safety_touch_moved_in_time_is_relinearised():
    p0, v0, t0, H, centre, nbs = _call(HUGE_PLAN)
    out = plan(p0, v0, t0=t0, centre=centre, params=HUGE_PARAMS, neighbours=nbs, horizon=H)
    assert out.status == "optimal"
    orc = _oracle(HUGE_PLAN, HUGE_PARAMS)
    assert orc.success
    # the oracle's nodes-only constraints make it a slight relaxation: the plan may cost a
    # little more, never much more (before the fix: 3788 J against 0.314 J)
    assert out.energy <= 1.02 * orc.energy
    assert out.energy >= 0.98 * orc.energy
    mc = out.max_constraint
    assert mc.safety >= -FEASIBILITY_ATOL and mc.task <= FEASIBILITY_ATOL
    assert mc.control < 5.0


# dataclasses.replace(FlockConfig.default(), seed=19): boid 9 at t = 5.375 s, at the front
# of the flock, its centre behind it (g = -0.16) and neighbours 4 and 5 touching it from
# behind and from the side. The touch-set plans (hard and recovery) failed on the safety
# half-spaces, so the planner fell to the slack plan that keeps only safety (a coast,
# slack cost 6.3) although a hard-feasible plan of 0.31 J exists; the next thirty plans of
# boid 9 were such coasts and g_9 grew to 5 m^2.
PACKED_PARAMS = Params(R=0.25, D=1.5, k=6, alpha=10.0, horizon=2.0)
PACKED_PLAN = _data("front_boid")


def test_packed_boid_keeps_its_task_constraint_hard():
    p0, v0, t0, H, centre, nbs = _call(PACKED_PLAN)
    out = plan(p0, v0, t0=t0, centre=centre, params=PACKED_PARAMS, neighbours=nbs, horizon=H)
    assert out.status == "optimal", out.message
    mc = out.max_constraint
    assert mc.task <= FEASIBILITY_ATOL and mc.safety >= -FEASIBILITY_ATOL
    # the oracle from the plan's own control (a zero start does not converge here): a local
    # optimum at least as good as the plan, and the plan must be as good as it
    times = t0 + np.linspace(0.0, H, 49)
    orc = _oracle(PACKED_PLAN, PACKED_PARAMS, initial=out.trajectory.control(times))
    assert orc.success
    assert out.energy <= 1.02 * orc.energy


# FlockConfig.default() (n=20, k=6, R=0.25, D=1.5, alpha=10, horizon 2): a boid at t = 5.25 s
# on its circle with three neighbours close at once. The coast slides round neighbour 4's
# disc from the side the boid starts on to the other; the first half-space was taken on
# the far side, where the iterate was, then neighbours 5 and 3 on the far side of theirs:
# 33.7 J, "optimal", against the direct-transcription optimum 0.2146 J, which keeps the boid
# on its starting side of neighbour 4 (the side search tries the mirrored pass).
CROWDED_PARAMS = Params(R=0.25, D=1.5, k=6, alpha=10.0, horizon=2.0)
CROWDED_PLAN = load_data("packed_boid")  # the same captured call pins a claim


def test_crowded_boid_passes_neighbours_on_the_cheap_side():
    p0, v0, t0, H, centre, nbs = _call(CROWDED_PLAN)
    out = plan(p0, v0, t0=t0, centre=centre, params=CROWDED_PARAMS, neighbours=nbs,
               horizon=H)
    assert out.status == "optimal", out.message
    mc = out.max_constraint
    assert mc.task <= FEASIBILITY_ATOL and mc.safety >= -FEASIBILITY_ATOL
    orc = _oracle(CROWDED_PLAN, CROWDED_PARAMS)
    assert orc.success
    # before the side search: 33.7 J against 0.2146 J
    assert out.energy <= 1.02 * orc.energy
    assert out.energy >= 0.98 * orc.energy


# FlockConfig(n=8, k=4, R=0.25, D=1.5, topology="fixed", heading_spread=0.5,
# speed_spread=0.0, grid_spacing=3.0, seed=1): boid 5 at t = 6 s, just
# inside its circle (g = -0.004) with neighbours 0 and 3 closing in from both sides; they
# wedge it outside the circle by the end of the horizon, so no recovery time is feasible.
# The slack planner fell back to the plan that keeps only safety (a coast, g growing to
# 0.051 m^2, slack cost 0.201) while the soft optimum stays inside until about 1.85 s:
# 0.0061. The coasts repeated to the end of the run and the fixed-topology flock of seed 1
# aligned by only 4x.
WEDGED_PARAMS = Params(R=0.25, D=1.5, k=4, alpha=10.0, horizon=2.0)
WEDGED_PLAN = _data("wedged_boid")


def test_wedged_boid_slack_plan_widens_the_circle_instead_of_coasting():
    p0, v0, t0, H, centre, nbs = _call(WEDGED_PLAN)
    out = plan(p0, v0, t0=t0, centre=centre, params=WEDGED_PARAMS, neighbours=nbs, horizon=H)
    assert out.status == "slack", out.message
    mc = out.max_constraint
    assert mc.safety >= -FEASIBILITY_ATOL
    orc = _oracle(WEDGED_PLAN, WEDGED_PARAMS, alpha=WEDGED_PARAMS.alpha)
    assert orc.success
    total = out.energy + out.slack_cost
    # before: the coast at 0.201 (33x the oracle's 0.0061); the widened circle: 0.073. The
    # rest of the gap is the optimum's shape (inside until it is wedged), which a circle
    # widened over the whole horizon cannot follow.
    assert total <= 0.5 * 0.201
    assert total <= 15.0 * orc.cost


# The squeeze scenario of benchmarks/compare.py (30 boids, k = 6, R = 0.25, D = 0.6, v_max = 2,
# u_max = 5), seed 0: boid 17 at t = 0.65 s, 11 neighbours within reach. No plan keeps the
# task constraint (the hard oracle fails too), every recovery time and widened circle of the
# slack failed, and the single touch-set solve without the task ended 0.0015 m^2 inside a
# neighbour's disc, so the call was "infeasible": the boid kept a stale plan, and the first
# collisions of that run followed such plans. A safe plan exists (the safety-only search).
SQUEEZED_PARAMS = Params(R=0.25, D=0.6, k=6, alpha=10.0, v_max=2.0, u_max=5.0, horizon=2.0)
SQUEEZED_PLAN = _data("squeezed_boid")


def test_squeezed_boid_gets_a_safe_plan_when_the_slack_plans_fail():
    p0, v0, t0, H, centre, nbs = _call(SQUEEZED_PLAN)
    out = plan(p0, v0, t0=t0, centre=centre, params=SQUEEZED_PARAMS, neighbours=nbs,
               horizon=H)
    assert out.status == "slack", out.message
    assert out.structure.startswith("safety-only:")
    # safety and the limits, independently of the planner's own check: exact closest
    # approach to every neighbour (polynomial roots) and the limits on a fine grid
    margin, when, who = exact.safety_margin(out.trajectory, nbs, SQUEEZED_PARAMS.R)
    assert margin >= -SAFETY_ATOL, (margin, when, who)
    times = np.linspace(t0, t0 + H, 2001)
    assert np.linalg.norm(out.trajectory.velocity(times), axis=-1).max() <= 2.0 + 1e-9
    assert np.linalg.norm(out.trajectory.control(times), axis=-1).max() <= 5.0 + 1e-9
    # the task is lost (the hard transcription has no solution either) ...
    hard = _oracle(SQUEEZED_PLAN, SQUEEZED_PARAMS, n=40)
    assert not hard.success
    # ... and the plan is a feasible point of the safety-only problem, so it cannot be
    # cheaper than that problem's optimum (beyond the transcription's error)
    free = _oracle(SQUEEZED_PLAN, replace(SQUEEZED_PARAMS, D=100.0), n=40)
    assert free.success
    assert out.energy >= free.energy - 0.02 * free.energy


# The thorough search of the claim "Planner: uncertified plans vs optimum" (verification,
# seed 0) found this case: k = 2, the boid passes a neighbour that hardly moves (speed
# 1e-7 m/s) and touches its 2R disc once, at t = 1.77 s. The optimum slides round the disc
# for a while, which a finite touch set cannot follow, so the plan costs 2.4 % more than the
# transcription (4.101e-4 J against 4.003e-4 J; the two grids agree to 3e-13). The drop
# search cannot help with one point. This pins the size of that known gap.
STATIONARY = _data("stationary_neighbour")


def test_a_pass_round_a_standing_neighbour_costs_a_little_more_than_the_optimum():
    from verification.cases import PlanningCase
    from verification.planning import case_centre, oracle_for
    from verification.tolerances import ORACLE_ATOL, ORACLE_RTOL

    def traj(t):
        b = t["breaks"]
        return Trajectory([PolynomialArc(b[k], b[k + 1], np.array(t["pieces"][k]))
                           for k in range(len(b) - 1)])

    c = STATIONARY
    case = PlanningCase(np.array(c["p0"]), np.array(c["v0"]), c["t0"],
                        tuple(traj(t) for t in c["neighbours"]),
                        tuple(traj(t) for t in c["others"]), c["params"], c["kind"])
    prm = Params(**case.params)
    out = plan(case.p0, case.v0, t0=case.t0, centre=case_centre(case), params=prm,
               neighbours=case.others)
    assert out.status == "optimal" and not out.certified
    margin, _, _ = exact.safety_margin(out.trajectory, case.others, prm.R)
    assert margin >= -SAFETY_ATOL
    ref = oracle_for(case)
    assert ref.fine.success and ref.error < 1e-9
    gap = out.energy / ref.energy - 1.0
    # never below the transcription beyond the claim's tolerance, and not worse than the
    # 2.4 % measured when it was found
    assert -(ORACLE_RTOL + ORACLE_ATOL / ref.energy) <= gap <= 0.03, gap
