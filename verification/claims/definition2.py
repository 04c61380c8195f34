"""Definition 2 (symmetric switch) and the remark after it: symmetry needs several swaps."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from ..cases import SwitchScene
from ..claim import HOLDS, Claim, Outcome, failed, passed
from ..strategies import random_motion_scenes, switch_scenes
from ..switching import is_symmetric
from ._common import constructed_switch, scene_switches

__all__ = ["CLAIM", "check"]

PAPER = ("Definition 2: a switch is symmetric if sum_{j in O} p_j(t1) = sum_{j in P} p_j(t1) "
         "and sum_{j in O} v_j(t1) = sum_{j in P} v_j(t1). 'Note that, due to the safety "
         "constraint, it is only possible to satisfy Definition 2 if multiple boids are "
         "added to and removed from the neighborhood simultaneously.'")

STATEMENT = (
    "(a) In a flock where all pairs are at least 2R > 0 apart at the switch time t1, no "
    "k-NN switch with |O| = |P| = 1 is symmetric (the position sums differ by "
    "|p_P - p_O| >= 2R). (b) Symmetric k-NN switches exist in safe flocks: the two-out, "
    "two-in construction (O = {c + e, c - e}, P = {c + f, c - f}, f the quarter turn of e, "
    "equal velocity sums) yields, on the exact k-NN schedule, a switch with exactly those O "
    "and P that satisfies Definition 2 within JUMP_ATOL + JUMP_RTOL * scale, while every "
    "pair is at least 2R apart. Checked at every switch the exact schedule finds.")


def _min_pair_distance(scene: SwitchScene, t: float) -> float:
    pts = np.stack([m.position(t) for m in scene.motions])
    d = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    return float(np.min(d[np.triu_indices(len(pts), 1)]))


def check(scene: SwitchScene) -> Outcome:
    found = scene_switches(scene)
    for sw in found:
        sym = is_symmetric(sw.sum_p, sw.sum_v, sw.scale)
        safe = _min_pair_distance(scene, sw.time) >= 2 * scene.R
        if sym and safe and (len(sw.leaving) < 2 or len(sw.entering) < 2):
            return failed(f"symmetric switch with |O|={len(sw.leaving)}, "
                          f"|P|={len(sw.entering)} at t={sw.time:.6g} in a safe flock",
                          time=sw.time)
    if scene.kind == "symmetric":
        sw = constructed_switch(scene, found)
        if not is_symmetric(sw.sum_p, sw.sum_v, sw.scale):
            raise AssertionError("the symmetric construction is not symmetric: "
                                 f"{sw.sum_p}, {sw.sum_v}")
        if _min_pair_distance(scene, sw.time) < 2 * scene.R:
            raise AssertionError("the symmetric construction is not safe")
        return passed("constructed symmetric switch with |O| = |P| = 2", symmetric=True)
    return passed(f"{len(found)} switches", switches=len(found))


def _strategy(profile):
    return st.one_of(switch_scenes(), random_motion_scenes(profile))


CLAIM = Claim(name="Definition 2", paper=PAPER, statement=STATEMENT, check=check,
              strategy=_strategy, verdict=HOLDS, budget={"thorough": 200})
