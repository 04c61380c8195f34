"""The strategies build the claims' hypotheses by construction: check that they do."""

import numpy as np
from hypothesis import given, settings

from planner.flock.neighbourhoods import knn, neighbourhood_centres
from verification.profiles import PROFILES
from verification.strategies import (
    boundary_scenes,
    coast_scenes,
    consensus_flocks,
    flocks,
    planning_cases,
    speed_fields,
    switch_scenes,
)
from verification.switching import is_symmetric, knn_schedule, switches

CI = PROFILES["ci"]


def _pairwise(p):
    d = np.linalg.norm(p[:, None] - p[None], axis=2)
    return d[np.triu_indices(len(p), 1)]


@settings(max_examples=40)
@given(flocks(CI))
def test_flocks_never_overlap(fl):
    assert np.all(_pairwise(fl.positions) >= 2 * fl.R)


@settings(max_examples=25)
@given(switch_scenes())
def test_switch_scenes_switch_where_built(scene):
    pts = np.stack([m.position(0.0) for m in scene.motions])
    assert np.all(_pairwise(pts) >= 2 * scene.R)
    found = switches(scene.motions, knn_schedule(scene.motions, scene.boid, scene.k))
    mine = [s for s in found if abs(s.time) < 1e-9]
    assert len(mine) == 1
    sw = mine[0]
    assert (sw.leaving, sw.entering) == (scene.leaving, scene.entering)
    assert is_symmetric(sw.sum_p, sw.sum_v, sw.scale) == (scene.kind == "symmetric")
    if scene.kind == "symmetric":  # exact by construction on the dyadic grid
        assert np.all(sw.sum_p == 0.0) and np.all(sw.sum_v == 0.0)


@settings(max_examples=25)
@given(boundary_scenes())
def test_boundary_scenes_ride_the_circle(scene):
    p = scene.motions[0]
    nb = [scene.motions[j] for j in range(1, scene.k)] + [scene.motions[scene.k]]
    ts = np.linspace(-0.03, 0.0, 7)
    c = np.mean([m.position(ts) for m in nb], axis=0)
    assert np.allclose(np.linalg.norm(p.position(ts) - c, axis=1), scene.D, atol=1e-12)


@settings(max_examples=25)
@given(coast_scenes())
def test_coast_scenes_meet_lemma3_hypotheses(scene):
    c0 = np.mean([n.position(0.0) for n in scene.neighbours], axis=0)
    cv = np.mean([n.velocity(0.0) for n in scene.neighbours], axis=0)
    assert np.linalg.norm(scene.boid.velocity(0.0)) > np.linalg.norm(cv)
    assert np.linalg.norm(scene.boid.position(0.0) - c0) < scene.D
    if scene.kind == "matched":
        t = scene.boid.t1
        cv_end = np.mean([n.velocity(t) for n in scene.neighbours], axis=0)
        assert np.allclose(cv_end, scene.boid.velocity(t), atol=1e-12)


@settings(max_examples=25)
@given(speed_fields(CI))
def test_speed_fields_have_equal_centre_speeds(field):
    v, nb = field.velocities, field.neighbours
    cv = v[nb].mean(axis=1)
    assert np.allclose(np.linalg.norm(v, axis=1), np.linalg.norm(cv, axis=1), atol=1e-12)


@settings(max_examples=25)
@given(consensus_flocks(CI))
def test_consensus_flocks_meet_every_constraint(fl):
    nb = knn(fl.positions, fl.k)
    dev = np.linalg.norm(fl.positions - neighbourhood_centres(fl.positions, nb), axis=1)
    assert np.all(dev < fl.D)
    assert np.all(_pairwise(fl.positions) >= 2 * fl.R)


@settings(max_examples=25)
@given(planning_cases())
def test_planning_cases_start_feasible(case):
    c0 = np.mean([n.position(0.0) for n in case.neighbours], axis=0)
    assert np.linalg.norm(case.p0 - c0) < case.params["D"]
    for o in case.others:
        assert np.linalg.norm(o.position(0.0) - case.p0) >= 2 * case.params["R"]
    if case.params.get("v_max") is not None:
        assert np.linalg.norm(case.v0) < case.params["v_max"]
