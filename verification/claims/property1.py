"""Property 1: a boid on its task-constrained arc must leave it at a non-symmetric switch."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from primitives import exact as pex
from primitives.trajectory import Trajectory

from ..cases import SwitchScene
from ..claim import COUNTEREXAMPLE, HOLDS, Claim, Outcome, Pinned, failed, passed, undecided
from ..continuous import g_and_rate
from ..strategies import SWITCH_WINDOW, boundary_scenes
from ..switching import centre_segments, is_symmetric, knn_schedule, switches
from ..tolerances import ACTIVE_ATOL
from ._common import constructed_switch, vec

__all__ = ["CLAIM", "CORRECTED", "check", "check_corrected", "chord_example"]

PAPER = ("For each boid i traveling along the task-constrained arc, i.e., following a "
         "trajectory that exactly satisfies (8), if N_i(t) switches at some time t1, and the "
         "switch is non-symmetric (Definition 2), then boid i must exit the constrained arc.")

STATEMENT = (
    "Let boid i move C1 (position and velocity continuous) with g_i = |p_i - c_i|^2 - D^2 "
    "= 0 on [t1 - h, t1) (|g_i| <= ACTIVE_ATOL exactly, by polynomial extrema), and let its "
    "exact k-NN schedule switch non-symmetrically at t1. Then no C1 continuation stays on "
    "the boundary: g_i(t1+) != 0 or g_i'(t1+) != 0 (beyond ACTIVE_ATOL). Where a continuation "
    "exists and the relative velocity is zero after the switch, the witness is the "
    "task-tracking arc p = c(t1+) + s, checked exactly to keep |g| <= ACTIVE_ATOL on "
    "[t1, t1 + h]. Searched on boids riding the boundary into a one-out, one-in switch.")

CORRECTED_STATEMENT = (
    "At a k-NN switch at t1 of a boid with C1 motion and s = p_i - c_i(t1-): "
    "g_i(t1+) = |s - dc|^2 - D^2 and g_i'(t1+) = 2 (s - dc) . (v_i - c_i'(t1-) - dc'), "
    "with dc = (sum_P p - sum_O p)/k and dc' = (sum_P v - sum_O v)/k (agreement with the "
    "values measured on the new centre within ACTIVE_ATOL). The boid can stay on the "
    "boundary iff both vanish; from the boundary (|s| = D) that requires dc . (2 s - dc) = 0 "
    "-- dc a chord of the circle -- which non-symmetric switches can satisfy. Otherwise g "
    "jumps to g_i(t1+), and the planner restarts from that value (slack when positive).")


def _analyse(scene: SwitchScene):
    sched = knn_schedule(scene.motions, scene.boid, scene.k)
    segs = centre_segments(scene.motions, sched)
    found = switches(scene.motions, sched)
    sw = constructed_switch(scene, found)
    q = next(i for i, s in enumerate(segs) if abs(s.tb - sw.time) <= 1e-9)
    return segs[q], segs[q + 1], sw


def check(scene: SwitchScene) -> Outcome:
    p: Trajectory = scene.motions[scene.boid]
    D = scene.D
    left, right, sw = _analyse(scene)
    lo, hi = pex.distance_squared_extrema(p, left.centre, left.ta, left.tb)
    if max(abs(lo.value - D * D), abs(hi.value - D * D)) > ACTIVE_ATOL:
        return undecided("the boid is not on its task boundary before the switch")
    if is_symmetric(sw.sum_p, sw.sum_v, sw.scale):
        return undecided("the switch is symmetric")
    g, dg = g_and_rate(p, right.centre, D, sw.time)
    if abs(g) > ACTIVE_ATOL or abs(dg) > ACTIVE_ATOL:
        return passed(f"the boid leaves the boundary: g(t1+)={g:.3g}, g'(t1+)={dg:.3g}")
    data = dict(time=sw.time, g_after=g, rate_after=dg, dc=vec(sw.dc), dcv=vec(sw.dcv), D=D)
    if np.linalg.norm(p.velocity(sw.time) - right.centre.velocity(sw.time)) <= ACTIVE_ATOL:
        lo, hi = pex.distance_squared_extrema(p, right.centre, right.ta, right.tb)
        drift = max(abs(lo.value - D * D), abs(hi.value - D * D))
        data["g_after_max"] = drift
        if drift <= ACTIVE_ATOL:
            return failed(f"non-symmetric switch (|dc|={np.linalg.norm(sw.dc):.3g}) yet the "
                          f"boid stays on its task boundary: max|g| = {drift:.2g} on "
                          f"[t1, t1 + {right.tb - right.ta:.3g}] along u = c''", **data)
    return failed(f"non-symmetric switch yet g(t1+) = {g:.2g}, g'(t1+) = {dg:.2g}: a C1 "
                  "continuation on the boundary exists", **data)


def check_corrected(scene: SwitchScene) -> Outcome:
    p = scene.motions[scene.boid]
    D = scene.D
    left, right, sw = _analyse(scene)
    t = sw.time
    s = p.position(t) - left.centre.position(t)
    rel = p.velocity(t) - left.centre.velocity(t)
    dc, dcv = sw.sum_p / scene.k, sw.sum_v / scene.k
    g_pred = float((s - dc) @ (s - dc) - D * D)
    dg_pred = float(2 * (s - dc) @ (rel - dcv))
    g, dg = g_and_rate(p, right.centre, D, t)
    if abs(g - g_pred) > ACTIVE_ATOL or abs(dg - dg_pred) > ACTIVE_ATOL:
        return failed(f"predicted g(t1+)={g_pred:.6g}, g'={dg_pred:.6g}; measured {g:.6g}, "
                      f"{dg:.6g}", time=t)
    chord = float(dc @ (2 * s - dc))
    if abs(s @ s - D * D) <= ACTIVE_ATOL and abs(g) <= ACTIVE_ATOL and abs(chord) > 1e-6:
        return failed(f"g stays 0 although dc . (2 s - dc) = {chord:.3g}", time=t)
    return passed(f"g(t1+) = {g:.3g}")


def chord_example() -> SwitchScene:
    """Boid 0 at the origin, stable neighbour (1, 0), leaving (0, 2), entering (0, -2), k = 2.

    ``c`` jumps from (1/2, 1) to (1/2, -1): both at distance D = sqrt(5)/2 from the boid;
    the leaving and entering boids have the same velocity, so ``c'`` is continuous and the
    boid, which moves with ``c'``, stays exactly on its circle.
    """
    from primitives.arcs import Coast

    h = SWITCH_WINDOW
    w = np.array([0.0, 0.25])
    vs = np.array([0.0, 0.0])
    v0 = vs + w  # (k - 1) v_i = v_S + w
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0], [0.0, -2.0]])
    vel = np.array([v0, vs, v0 + w, v0 + w])
    motions = tuple(Trajectory([Coast(-h, h, p - v * h, v)]) for p, v in zip(pts, vel,
                                                                           strict=True))
    return SwitchScene(motions, 0, 2, "chord", 0.0, (2,), (3,), 1 / 16,
                       float(np.sqrt(5.0) / 2))


def _strategy(profile):
    return boundary_scenes()


CLAIM = Claim(
    name="Property 1", paper=PAPER, statement=STATEMENT, check=check, strategy=_strategy,
    verdict=COUNTEREXAMPLE,
    pinned=(Pinned("stable (1,0); (0,2) out, (0,-2) in; k = 2", chord_example),),
    note="The proof's step 'p continuous implies c continuous' is false: the task constraint "
         "fixes |p - c|, not p - c, so c may jump along a chord of the circle. The library "
         "never assumes the boid leaves: at every switch it recomputes g(t1+) and g'(t1+) "
         "from the jumps and replans from there.")

CORRECTED = Claim(name="Property 1 (corrected)", paper=PAPER, statement=CORRECTED_STATEMENT,
                  check=check_corrected,
                  strategy=lambda prof: st.one_of(boundary_scenes()),
                  verdict=HOLDS)
