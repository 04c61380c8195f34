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
from verification.claims._captured import PACKED_BOID


def _trajectory(arcs) -> Trajectory:
    return Trajectory([PolynomialArc(t0, t1, np.array(c)) for t0, t1, c in arcs])


def _call(case):
    centre = _trajectory(case["centre"])
    nbs = tuple(_trajectory(a) for a in case["neighbours"])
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
HUGE_PLAN = {'t0': 0.0,
 'horizon': 2.0,
 'p0': [-0.8888743959171644, 1.142359714287628],
 'v0': [0.10269454520933234, 0.5818597420681318],
 'centre': [(0.0,
             1.507533164729874,
             [[-0.3731442298007084, 0.09832443479953396],
              [-0.5698949484215352, 0.5797267712103114],
              [0.05505440632656167, -0.063118368915615],
              [-0.01217317748282553, 0.013956214561259173]]),
            (1.507533164729874,
             2.0,
             [[-1.1488666048051313, 0.8766508654481785],
              [-0.4868986050196472, 0.48457373676627247],
              [5.443403359424947e-14, -6.242189276974138e-14],
              [-3.6844466602095493e-14, 4.225116515409744e-14]])],
 'neighbours': [[(0.0,
                  1.507533164729874,
                  [[-0.9578701665712751, -0.9276378986807801],
                   [-0.5448447745689167, 0.9384683147222527],
                   [0.22021762530624667, -0.25247347566246],
                   [-0.04869270993130212, 0.05582485824503669]]),
                 (1.507533164729874,
                  2.0,
                  [[-1.445589093251439, 0.1046105960804975],
                   [-0.2128594009613648, 0.5578561769460971],
                   [2.1773613437699788e-13, -2.496875710789655e-13],
                   [-1.4737786640838197e-13, 1.6900466061638977e-13]])],
                [(0.0,
                  2.0,
                  [[-0.8791897403718332, 0.0569477829274157],
                   [0.3910669367715178, 0.35823670778922645]])],
                [(0.0,
                  2.0,
                  [[0.17191543028184292, 0.04773440398428068],
                   [-1.127759861973818, 0.430026087408407]])],
                [(0.0,
                  2.0,
                  [[0.17256755745843205, 1.2162534509672196],
                   [-0.9980420939149238, 0.5921759749213595]])]]}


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
PACKED_PLAN = {'t0': 5.375,
 'horizon': 2.0,
 'p0': [7.559555148879361, 0.5135051619290937],
 'v0': [1.0857575335165937, 0.1319233370840097],
 'centre': [(5.375,
             6.069917278125457,
             [[6.1508054806199555, 0.8395293076292097],
              [0.8687565450328297, 0.054204811131093156],
              [-0.012872013282204938, 0.0032149721544951874],
              [0.0027556134758501714, -0.002194846250019718]]),
            (6.069917278125457,
             6.281200062676087,
             [[6.7492281257238504, 0.8780131576866657],
              [0.8548587162693214, 0.05549335076668018],
              [-0.007127243033594045, -0.0013607375914075188],
              [0.0021351254082391975, 3.6875035291587214e-05]]),
            (6.281200062676087,
             6.295469824590859,
             [[6.929547030579067, 0.8896775512660016],
              [0.8521329274139143, 0.0549232882626105],
              [-0.005773897308741314, -0.0013373644109970898],
              [0.002552883819811753, 0.0004635214827623669]]),
            (6.295469824590859,
             7.0,
             [[6.941705596274684, 0.890461022537632],
              [0.8519697026354492, 0.05488540367435657],
              [-0.0056646101758269455, -0.0013175213873928865],
              [0.002552883831782071, 0.0004635214905255513]]),
            (7.0,
             7.125,
             [[7.5400250087096925, 0.9286375716992131],
              [0.8477893944897021, 0.053719160956306675],
              [-0.0002688590944132017, -0.00033782675631526676],
              [0.0007169575851018711, 0.0009008713501740442]]),
            (7.125,
             7.25,
             [[7.645995882405339, 0.9353489477900396],
              [0.8477557871029006, 0.05367693261176726],
              [0.0, 0.0],
              [0.0, 0.0]]),
            (7.25,
             7.375,
             [[7.7519653557932005, 0.9420585643665107],
              [0.8477557871029006, 0.05367693261176726],
              [0.0, 0.0],
              [0.0, 0.0]])],
 'neighbours': [[(5.375,
                  7.375,
                  [[5.490651996870501, -0.18746083323964946],
                   [0.6297485868039269, 0.25358442937668646]])],
                [(5.375,
                  7.25,
                  [[4.123989871928428, 0.8326705102960863],
                   [0.5680572171692301, 0.003754114598162772]]),
                 (7.25,
                  7.375,
                  [[5.189097154120734, 0.8397094751676415],
                   [0.5680572171692301, 0.003754114598162772]])],
                [(5.375,
                  7.0,
                  [[5.743572563257162, 0.9438234095912967],
                   [0.7005063956491329, 0.07530787899033255]]),
                 (7.0,
                  7.375,
                  [[6.881895456187003, 1.0661987129505872],
                   [0.7005063956491329, 0.07530787899033255]])],
                [(5.375,
                  7.0,
                  [[6.960644509395596, 1.5437187538046915],
                   [1.2302190991699515, 0.040673153847276336],
                   [-0.05370084271539584, 0.012792483394718415],
                   [0.0110155574800812, -0.002624099157890957]]),
                 (7.0,
                  7.375,
                  [[8.86521468701654, 1.6323327297826344],
                   [1.1429552297574335, 0.06146093936369376],
                   [0.0, 0.0],
                   [0.0, 0.0]])],
                [(5.375,
                  7.25,
                  [[7.023709745687548, 0.8754739329509986],
                   [1.1383184012107614, -0.1383759757877612]]),
                 (7.25,
                  7.375,
                  [[9.158056747957726, 0.6160189783489465],
                   [1.1383184012107614, -0.1383759757877612]])],
                [(5.375,
                  6.069917278125457,
                  [[7.562264196580501, 1.0289500723718354],
                   [0.945689570193976, 0.09028526576186204],
                   [-0.023531236977833787, 0.006497349532252712],
                   [0.005518123375019828, -0.010544978342227349]]),
                 (6.069917278125457,
                  6.281200062676087,
                  [[8.209928534193567, 1.0912897883292159],
                   [0.9209793151559353, 0.08403867945065525],
                   [-0.01202731914944607, -0.015486313410164862],
                   [0.0017951949693539877, 0.0028453493696404806]]),
                 (6.281200062676087,
                  6.295469824590859,
                  [[8.403995635726803, 1.1083812357026395],
                   [0.9161373989403565, 0.07787574934165589],
                   [-0.01088943777363689, -0.013682793396653802],
                   [0.004301745438789317, 0.005405228054465159]]),
                 (6.295469824590859,
                  7.125,
                  [[8.417066493416664, 1.109489733636703],
                   [0.915829247414532, 0.07748855087006515],
                   [-0.010705283123948443, -0.013451399444356998],
                   [0.004301745510611227, 0.005405228101044266]]),
                 (7.125,
                  7.375,
                  [[9.171863474494339, 1.1675980373779247],
                   [0.9069488920269185, 0.06633020912948927],
                   [0.0, 0.0],
                   [0.0, 0.0]])]]}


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
CROWDED_PLAN = PACKED_BOID  # the same captured call pins the claim (verification)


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


# FlockConfig(n=8, k=4, R=0.25, D=1.5, topology="fixed", seed=1): boid 5 at t = 6 s, just
# inside its circle (g = -0.004) with neighbours 0 and 3 closing in from both sides; they
# wedge it outside the circle by the end of the horizon, so no recovery time is feasible.
# The slack planner fell back to the plan that keeps only safety (a coast, g growing to
# 0.051 m^2, slack cost 0.201) while the soft optimum stays inside until about 1.85 s:
# 0.0061. The coasts repeated to the end of the run and the fixed-topology flock of seed 1
# aligned by only 4x.
WEDGED_PARAMS = Params(R=0.25, D=1.5, k=4, alpha=10.0, horizon=2.0)
WEDGED_PLAN = {'t0': 6.0,
               'horizon': 2.0,
               'p0': [5.204879010372763, 4.020253510119398],
               'v0': [0.6952550213421018, 0.5045807270855232],
               'centre': [(6.0,
                           7.625,
                           [[4.565330434488822, 2.6650281535801925],
                            [0.6819612750046065, 0.5059381008283806],
                            [0.003182205312224613, -0.003017172960092058],
                            [-0.0006296570829283941, 0.0005294118920986827]]),
                          (7.625,
                           8.0,
                           [[5.679218648892663, 3.481482059779625],
                            [0.687315377565513, 0.5003262235408007],
                            [0.00011262703294869208, -0.00043628998611097973],
                            [-0.00010011291817661522, 0.0003878133209875377]])],
               'neighbours': [[(6.0,
                                8.0,
                                [[4.825320905939192, 3.522521171373512],
                                 [0.7762020752097847, 0.6183546676638422],
                                 [-0.04355333169871662, -0.035258045849064085],
                                 [0.00725888861645277, 0.005876340974844014]])],
                              [(6.0,
                                8.0,
                                [[4.878846509507759, 1.4758899313307139],
                                 [0.69334287618507, 0.5558993039845316]])],
                              [(6.0,
                                8.0,
                                [[5.347070665145185, 1.6515241140169628],
                                 [0.6866706310710794, 0.5746776555792847]])],
                              [(6.0,
                                8.0,
                                [[5.393166132624454, 3.434822063660581],
                                 [0.676946718383639, 0.5553764118303921],
                                 [0.002402710036238765, -0.009307519703700905],
                                 [-0.00040045167270646087, 0.0015512532839501508]])],
                              [(6.0,
                                7.625,
                                [[2.6422384306778883, 4.097876505312514],
                                 [0.6708848743786375, 0.3377990319193144],
                                 [0.010326111212659687, -0.002761172136667327],
                                 [-0.0021181766590071156, 0.00056639428444458]]),
                               (7.625,
                                8.0,
                                [[3.750604609823794, 4.641939118732475],
                                 [0.6876648050992096, 0.33331212719723],
                                 [0.0, 0.0],
                                 [0.0, 0.0]])]]}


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
SQUEEZED_PLAN = json.loads((Path(__file__).parent / "data" / "squeezed_boid.json").read_text())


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
STATIONARY = json.loads((Path(__file__).parent / "data" / "stationary_neighbour.json")
                        .read_text())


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
