"""Plans captured from flock simulations that once came out far from the optimum.

Each case is one ``planner.plan`` call recorded in a flock run (the state, the predicted
centre and neighbours as polynomial pieces), compared with the independent direct-
transcription optimum of :mod:`verification.oracle` on the same inputs.
"""

import numpy as np

from planner import Params, plan
from primitives.arcs import PolynomialArc
from primitives.trajectory import Trajectory
from verification import oracle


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
                        alpha=alpha, initial=initial)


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
    assert mc.safety >= -1e-9 and mc.task <= 1e-9
    assert mc.control < 5.0
