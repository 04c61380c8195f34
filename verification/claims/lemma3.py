"""Lemma 3: a boid faster than its centre on an unconstrained arc eventually meets its circle."""

from __future__ import annotations

import numpy as np

from primitives import exact as pex
from primitives.trajectory import mean_trajectory

from ..cases import CoastScene
from ..claim import COUNTEREXAMPLE, HOLDS, Claim, Outcome, Pinned, failed, passed, undecided
from ..strategies import coast_scenes
from ..tolerances import VELOCITY_MATCH_ATOL
from ._common import vec

__all__ = ["CLAIM", "CORRECTED", "check", "check_corrected", "activation", "matched_example"]

PAPER = ("If a boid i satisfies ||v_i(t)|| > ||c_i'(t)|| while traveling along an "
         "unconstrained arc, then there exists some t1 such that the task constraint becomes "
         "active at t1.")

STATEMENT = (
    "Fixed topology. Boid i coasts (the unconstrained arc u = 0) from t0 with "
    "|p_i(t0) - c_i(t0)| < D and |v_i(t0)| > |c_i'(t0)|, and keeps coasting; its k "
    "neighbours follow piecewise-polynomial motion primitives (a constant-control arc to a "
    "new velocity, then a coast), so c_i is known for all t >= t0. Claim: some finite "
    "t1 >= t0 has |p_i(t1) - c_i(t1)| = D. Decided exactly over the infinite horizon: by "
    "polynomial roots up to the last break t_e, and after it s = p_i - c_i is affine, "
    "s_e + w (t - t_e), which reaches D iff w != 0 (|w| > VELOCITY_MATCH_ATOL).")

CORRECTED_STATEMENT = (
    "Same setting, the conclusion as the library uses it: the constraint becomes active at a "
    "finite t1 iff the exact first crossing of |s|^2 = D^2 on [t0, t_e] exists or the "
    "boid's velocity differs from its centre's final velocity c_i'(t_e) (w != 0). In the "
    "second case t1 <= t_e + (D + |s_e|)/|w|. The speed comparison at t0 decides nothing: "
    "a centre that later moves exactly with the boid keeps the constraint inactive forever.")


def activation(scene: CoastScene) -> tuple[float | None, float, np.ndarray]:
    """First time the task constraint becomes active (``None``: never), ``t_e``, and ``w``."""
    c = mean_trajectory(list(scene.neighbours))
    t_e = max(float(n.breaks[-2]) if len(n.arcs) > 1 else n.t0 for n in scene.neighbours)
    t_e = max(t_e, scene.boid.t0)
    D = scene.D
    t1 = pex.first_distance_crossing(scene.boid, c, D * D, above=True, ta=scene.boid.t0,
                                     tb=c.t1, atol=0.0)
    if t1 is None:
        # crossing exactly D (not beyond) counts: look for the maximum reaching D^2
        _, hi = pex.distance_squared_extrema(scene.boid, c)
        if hi.value >= D * D:
            t1 = hi.time
    w = scene.boid.velocity(c.t1) - c.velocity(c.t1)
    if t1 is None and np.linalg.norm(w) > VELOCITY_MATCH_ATOL:
        s_e = scene.boid.position(c.t1) - c.position(c.t1)
        # |s_e + w tau|^2 = D^2, the positive root
        a, b, cc = w @ w, 2 * s_e @ w, s_e @ s_e - D * D
        tau = (-b + np.sqrt(max(b * b - 4 * a * cc, 0.0))) / (2 * a)
        t1 = float(c.t1 + tau)
    return t1, t_e, w


def check(scene: CoastScene) -> Outcome:
    c = mean_trajectory(list(scene.neighbours))
    t0 = scene.boid.t0
    s0 = scene.boid.position(t0) - c.position(t0)
    if not (np.linalg.norm(scene.boid.velocity(t0)) > np.linalg.norm(c.velocity(t0))
            and s0 @ s0 < scene.D ** 2):
        return undecided("hypotheses not met")
    t1, t_e, w = activation(scene)
    if t1 is None:
        _, hi = pex.distance_squared_extrema(scene.boid, c)
        return failed(f"|v_i| = {np.linalg.norm(scene.boid.velocity(t0)):.3g} > |c'| = "
                      f"{np.linalg.norm(c.velocity(t0)):.3g} at t0, but the centre ends with "
                      f"the boid's velocity and max |p - c| = {np.sqrt(hi.value):.3g} < D = "
                      f"{scene.D:.3g}: never active", w=vec(w), max_offset=float(
                          np.sqrt(hi.value)), D=scene.D)
    return passed(f"active at t1 = {t1:.4g}", t1=t1)


def check_corrected(scene: CoastScene) -> Outcome:
    c = mean_trajectory(list(scene.neighbours))
    t1, t_e, w = activation(scene)
    D = scene.D
    _, hi = pex.distance_squared_extrema(scene.boid, c)
    reached_before = hi.value >= D * D
    predicted = reached_before or np.linalg.norm(w) > VELOCITY_MATCH_ATOL
    if predicted != (t1 is not None):
        return failed("activation and prediction disagree")
    if t1 is not None and not reached_before:
        s_e = scene.boid.position(c.t1) - c.position(c.t1)
        bound = c.t1 + (D + np.linalg.norm(s_e)) / np.linalg.norm(w)
        if t1 > bound * (1 + 1e-12):
            return failed(f"t1 = {t1:.6g} beyond the bound {bound:.6g}")
        s_t1 = s_e + w * (t1 - c.t1)
        if abs(np.linalg.norm(s_t1) - D) > 1e-6 * (1 + D):
            return failed("the tail crossing is not on the circle")
    return passed("prediction matches")


def matched_example() -> CoastScene:
    """One neighbour at rest at the origin that accelerates to the boid's velocity (1, 0)
    over [0, 1]; the boid starts at the centre with velocity (1, 0), D = 1."""
    from primitives.arcs import Coast
    from primitives.junctions import cubic_to_velocity
    from primitives.trajectory import Trajectory

    cub = cubic_to_velocity(0.0, np.zeros(2), np.zeros(2), 1.0, np.array([1.0, 0.0]))
    nb = Trajectory([cub, Coast(1.0, 2.0, cub.position(1.0), cub.velocity(1.0))])
    boid = Trajectory([Coast(0.0, 2.0, np.zeros(2), np.array([1.0, 0.0]))])
    return CoastScene(boid, (nb,), 1.0, "matched")


CLAIM = Claim(
    name="Lemma 3", paper=PAPER, statement=STATEMENT, check=check,
    strategy=lambda prof: coast_scenes(),
    verdict=COUNTEREXAMPLE,
    pinned=(Pinned("neighbour accelerates to the boid's velocity", matched_example),),
    note="The proof compares speeds at one instant; a centre that later reaches the boid's "
         "velocity (here: its speed grows past the boid's initial lead) leaves the "
         "constraint inactive forever. The planner never relies on Lemma 3: it decides "
         "activation by the exact first crossing over the horizon.")

CORRECTED = Claim(name="Lemma 3 (corrected)", paper=PAPER, statement=CORRECTED_STATEMENT,
                  check=check_corrected, strategy=lambda prof: coast_scenes(), verdict=HOLDS)
