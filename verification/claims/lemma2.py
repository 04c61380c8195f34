"""Lemma 2 (the "if and only if"), the step its proof rests on, and the corrected step."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from ..cases import SwitchScene
from ..claim import COUNTEREXAMPLE, HOLDS, Claim, Outcome, Pinned, failed, passed
from ..strategies import SWITCH_WINDOW, random_motion_scenes, switch_scenes
from ..switching import is_symmetric
from ._common import constructed_switch, jump_tol, scene_switches, vec

__all__ = ["CLAIM", "PROOF_STEP", "CORRECTED", "check", "check_proof_step",
           "check_corrected", "half_symmetric_example"]

PAPER = ("For each boid i, the functions c_i(t) or c_i'(t) are discontinuous at some time t1 "
         "if and only if N_i(t) switches at t = t1 and the switch is non-symmetric "
         "(Definition 2).")

STATEMENT = (
    "For every flock on C1 piecewise-polynomial motion, boid i, k, and every instant t1: "
    "(|c_i(t1+) - c_i(t1-)| > tol or |c_i'(t1+) - c_i'(t1-)| > tol) <=> (N_i(t1-) != "
    "N_i(t1+) and not [sum_P p_j(t1) = sum_O p_j(t1) and sum_P v_j(t1) = sum_O v_j(t1)]), "
    "with tol = JUMP_ATOL + JUMP_RTOL * scale, discontinuity meaning different one-sided "
    "limits, and the switches those of the exact k-NN schedule. Searched on constructed "
    "switches (exactly symmetric, symmetric in positions only, one-for-one) and on random "
    "cubic/coast motions.")

PROOF_PAPER = ("Proof of Lemma 2: 'Let c_i(t) be continuous and assume N_i(t) switches "
               "non-symmetrically at some time t1 ... this contradicts the hypothesis that "
               "the switching is non-symmetric.'")

PROOF_STATEMENT = (
    "The step the proof uses on its own: at every k-NN switch t1 at which c_i is "
    "continuous (|c_i(t1+) - c_i(t1-)| <= tol), the switch is symmetric in the sense of "
    "Definition 2 (both sums agree).")

CORRECTED_STATEMENT = (
    "Each half of Definition 2 governs one function: at every k-NN switch, "
    "c_i(t1+) - c_i(t1-) = (sum_P p - sum_O p)/k and c_i'(t1+) - c_i'(t1-) = "
    "(sum_P v - sum_O v)/k (agreement within tol); so c_i is continuous iff the position sums "
    "agree and c_i' is continuous iff the velocity sums agree. Lemma 2 as stated (with "
    "'or') follows; its proof must treat c' on its own.")


def _scene_check(scene: SwitchScene):
    found = scene_switches(scene)
    if scene.t_switch is not None:
        constructed_switch(scene, found)
    return found


def check(scene: SwitchScene) -> Outcome:
    found = _scene_check(scene)
    for sw in found:
        tol = jump_tol(sw.scale)
        disc = bool(np.linalg.norm(sw.dc) > tol or np.linalg.norm(sw.dcv) > tol)
        nonsym = not is_symmetric(sw.sum_p, sw.sum_v, sw.scale)
        if disc != nonsym:
            return failed(f"switch at t={sw.time:.6g}: discontinuous={disc} but "
                          f"non-symmetric={nonsym}", time=sw.time, dc=vec(sw.dc),
                          dcv=vec(sw.dcv))
    return passed(f"{len(found)} switches agree", switches=len(found))


def check_proof_step(scene: SwitchScene) -> Outcome:
    found = _scene_check(scene)
    for sw in found:
        tol = jump_tol(sw.scale)
        if np.linalg.norm(sw.dc) <= tol and not is_symmetric(sw.sum_p, sw.sum_v, sw.scale):
            return failed(
                f"c is continuous at the switch at t={sw.time:.3g} (|dc|="
                f"{np.linalg.norm(sw.dc):.2g}) but the switch is not symmetric: "
                f"|dc'|={np.linalg.norm(sw.dcv):.3g}", time=sw.time, leaving=sw.leaving,
                entering=sw.entering, dc=vec(sw.dc), dcv=vec(sw.dcv))
    return passed(f"{len(found)} switches", switches=len(found))


def check_corrected(scene: SwitchScene) -> Outcome:
    found = _scene_check(scene)
    k = scene.k
    for sw in found:
        tol = jump_tol(sw.scale)
        ep = float(np.linalg.norm(sw.dc - sw.sum_p / k))
        ev = float(np.linalg.norm(sw.dcv - sw.sum_v / k))
        if ep > tol or ev > tol:
            return failed(f"switch at t={sw.time:.6g}: measured jumps differ from the sums/k "
                          f"by {ep:.3g} (c) and {ev:.3g} (c')", time=sw.time)
        if ((np.linalg.norm(sw.dc) <= tol) != (np.max(np.abs(sw.sum_p)) <= tol)
                or (np.linalg.norm(sw.dcv) <= tol) != (np.max(np.abs(sw.sum_v)) <= tol)):
            return failed(f"switch at t={sw.time:.6g}: continuity and sums disagree",
                          time=sw.time)
    return passed(f"{len(found)} switches", switches=len(found))


def _strategy(profile):
    return st.one_of(switch_scenes(), random_motion_scenes(profile))


def half_symmetric_example() -> SwitchScene:
    """Boid 0 at the origin; O = {(2, 0), (-2, 0)} leaves, P = {(0, 2), (0, -2)} enters.

    Position sums agree (0 = 0) but the velocity sums do not: c is continuous, c' jumps.
    """
    from primitives.arcs import Coast
    from primitives.trajectory import Trajectory

    h = SWITCH_WINDOW
    pts = np.array([[0, 0], [2, 0], [-2, 0], [0, 2], [0, -2]], dtype=float)
    vel = np.array([[0, 0], [0.25, 0], [-0.25, 0], [0.0625, -0.25], [0.0625, 0.25]])
    motions = tuple(Trajectory([Coast(-h, h, p - v * h, v)]) for p, v in zip(pts, vel,
                                                                           strict=True))
    return SwitchScene(motions, 0, 2, "half-symmetric", 0.0, (1, 2), (3, 4), 1 / 16)


CLAIM = Claim(name="Lemma 2", paper=PAPER, statement=STATEMENT, check=check,
              strategy=_strategy, verdict=HOLDS, budget={"thorough": 200},
              note="Holds as stated because 'non-symmetric' negates a conjunction: a switch "
                   "that keeps c continuous but not c' is non-symmetric and c' jumps.")

PROOF_STEP = Claim(
    name="Lemma 2 (proof step)", paper=PROOF_PAPER, statement=PROOF_STATEMENT,
    check=check_proof_step, strategy=_strategy, verdict=COUNTEREXAMPLE,
    pinned=(Pinned("two out, two in, equal position sums", half_symmetric_example),),
    note="The proof only argues from the continuity of c; a switch with equal position "
         "sums but different velocity sums keeps c continuous and is non-symmetric. The "
         "lemma survives (c' jumps); the library computes both jumps separately.")

CORRECTED = Claim(name="Lemma 2 (corrected step)", paper=PROOF_PAPER,
                  statement=CORRECTED_STATEMENT, check=check_corrected, strategy=_strategy,
                  verdict=HOLDS)
