"""Lemma 1: the centre and its velocity can only jump when the neighbourhood switches."""

from __future__ import annotations

from hypothesis import strategies as st

from ..cases import SwitchScene
from ..claim import HOLDS, Claim, Outcome, failed, passed
from ..strategies import random_motion_scenes, switch_scenes
from ..switching import centre_jumps, centre_segments, knn_schedule
from ._common import jump_tol, scene_scale

__all__ = ["CLAIM", "check"]

PAPER = ("For each boid i, if the functions c_i(t) or c_i'(t) are discontinuous at a time "
         "t1, then the neighborhood N_i(t) must switch at t = t1.")

STATEMENT = (
    "For every flock whose boids move on C1 piecewise-polynomial trajectories (coasts and "
    "cubic arcs, as the planner produces), every boid i and every k in [1, N-1]: if "
    "|c_i(t1+) - c_i(t1-)| or |c_i'(t1+) - c_i'(t1-)| exceeds JUMP_ATOL + JUMP_RTOL * scale "
    "(one-sided limits; c_i the mean of the k nearest other boids), then t1 is a switch of "
    "the exact k-NN schedule (N_i(t1-) != N_i(t1+)). Every breakpoint is inspected: the "
    "schedule's switches and the breaks inside each neighbour's trajectory.")


def check(scene: SwitchScene) -> Outcome:
    sched = knn_schedule(scene.motions, scene.boid, scene.k)
    segs = centre_segments(scene.motions, sched)
    jumps = centre_jumps(segs, jump_tol(scene_scale(scene)))
    for j in jumps:
        if not j.at_switch:
            return failed(f"c or c' jumps at t={j.time:.6g} (|dc|={j.dc:.3g}, "
                          f"|dc'|={j.dcv:.3g}) where N_i does not switch",
                          time=j.time, dc=j.dc, dcv=j.dcv)
    return passed(f"{len(jumps)} jumps, all at switches", jumps=len(jumps),
                  switches=len(sched.switch_times))


def _strategy(profile):
    return st.one_of(switch_scenes(), random_motion_scenes(profile))


CLAIM = Claim(name="Lemma 1", paper=PAPER, statement=STATEMENT, check=check,
              strategy=_strategy, verdict=HOLDS, budget={"thorough": 200})
