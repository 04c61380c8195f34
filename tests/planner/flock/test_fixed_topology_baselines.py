"""Baselines under a fixed topology see every boid within their sensing radius for safety.

Two groups of six fly head-on; with ``topology="fixed"`` each boid's neighbourhood is its
own group for the whole run. The classical rules over those frozen neighbourhoods do not
see the other group and collide; with ``safety="sensed"`` (what ``from_config`` picks for a
fixed topology) their safety terms also see every boid within their sensing radius, as the
planner keeps ``2R`` from every nearby boid.
"""

import numpy as np
import pytest

from planner import FlockConfig, simulate
from planner.baselines import CBFQP, OlfatiSaber, Reynolds
from planner.baselines._base import sensed_boids
from planner.neighbourhoods import knn

METHODS = (Reynolds, OlfatiSaber, CBFQP)


def head_on(topology: str) -> FlockConfig:
    block = np.array([[0, 0], [0, 1], [0, 2], [1, 0], [1, 1], [1, 2]], float) - [0.5, 1.0]
    p = np.vstack([block + [-3.0, 0.0], block + [3.0, 0.2]])
    v = np.vstack([np.tile([0.5, 0.0], (6, 1)), np.tile([-0.5, 0.0], (6, 1))])
    return FlockConfig(n=12, k=3, R=0.25, D=1.5, v_max=2.0, u_max=5.0, dt=0.05,
                       duration=7.0, topology=topology, initial=(p, v))


def test_the_fixed_neighbourhoods_are_the_groups():
    cfg = head_on("fixed")
    nb = knn(cfg.initial[0], cfg.k)
    assert np.all((nb < 6) == (np.arange(12) < 6)[:, None])


@pytest.mark.parametrize("cls", METHODS, ids=lambda c: c.__name__)
def test_head_on_groups_under_a_fixed_topology_do_not_collide(cls):
    cfg = head_on("fixed")
    ctrl = cls.from_config(cfg)
    assert ctrl.safety == "sensed"
    res = simulate(cfg, controller=ctrl)
    assert res.metrics["collisions"] == 0
    assert res.metrics["min_distance"] >= 2 * cfg.R
    blind = simulate(cfg, controller=cls.from_config(cfg, safety="neighbours"))
    assert blind.metrics["collisions"] > 0  # the frozen groups alone do not see each other


@pytest.mark.parametrize("cls", METHODS, ids=lambda c: c.__name__)
def test_dynamic_topology_keeps_the_classical_methods(cls):
    cfg = head_on("knn")
    ctrl = cls.from_config(cfg)
    assert ctrl.safety == "neighbours"
    p, v = cfg.initial
    rng = np.random.default_rng(0)
    p = p + rng.normal(0, 0.3, p.shape)
    nb = knn(p, cfg.k)
    plain = cls(**{f: getattr(ctrl, f) for f in ctrl.SCENARIO_FIELDS})
    np.testing.assert_array_equal(ctrl.control(p, v, nb), plain.control(p, v, nb))


def test_sensed_boids_are_the_others_within_the_radius():
    rng = np.random.default_rng(3)
    p = rng.uniform(-2, 2, (30, 2))
    nb = knn(p, 4)
    idx, valid = sensed_boids(p, nb, 1.0)
    dist = np.linalg.norm(p[:, None] - p[None], axis=-1)
    for i in range(30):
        want = {j for j in range(30) if j != i and dist[i, j] <= 1.0} - set(nb[i].tolist())
        assert set(idx[i][valid[i]].tolist()) == want
        assert np.all(idx[i][~valid[i]] == i)


def test_safety_must_be_a_known_set():
    with pytest.raises(ValueError, match="safety must be one of 'neighbours', 'sensed', "
                                         "got 'all'"):
        Reynolds(R=0.25, safety="all")
