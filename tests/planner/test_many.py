"""planner.many: plan_many plans a batch of boids as one call per boid would."""

from __future__ import annotations

import numpy as np
import pytest

from planner.hybrid import plan
from planner.many import plan_many
from planner.params import Params
from primitives import Coast, Cubic, Trajectory, mean_trajectory


def _flock_case(seed):
    rng = np.random.default_rng(seed)
    nbs = [Trajectory([Cubic(0.0, 1.0, q, np.array([1.0, 0.0]) + 0.5 * rng.normal(size=2),
                             0.3 * rng.normal(size=2), 0.2 * rng.normal(size=2))])
           for q in (0.7 * np.array([np.cos(a), np.sin(a)])
                     for a in np.linspace(0, 2 * np.pi, 6, endpoint=False))]
    return (0.1 * rng.normal(size=2), np.array([1.0, 0.0]) + 0.7 * rng.normal(size=2),
            mean_trajectory(nbs), nbs)


def test_plan_many_equals_one_call_per_boid():
    cases = [_flock_case(s) for s in range(8)]
    params = Params(R=0.1, D=1.0)
    P0 = np.array([c[0] for c in cases])
    V0 = np.array([c[1] for c in cases])
    many = plan_many(P0, V0, t0=0.0, centres=[c[2] for c in cases], params=params,
                     neighbours=[c[3] for c in cases])
    for (p0, v0, c, nb), pm in zip(cases, many, strict=True):
        ps = plan(p0, v0, t0=0.0, centre=c, params=params, neighbours=nb)
        assert pm.structure == ps.structure and pm.status == ps.status
        assert abs(pm.energy - ps.energy) <= 1e-12 * (1 + ps.energy)
        assert tuple(pm.max_constraint) == pytest.approx(tuple(ps.max_constraint), abs=1e-12)


def test_plan_many_validates():
    c = Trajectory([Coast(0.0, 1.0, np.zeros(2), np.zeros(2))])
    with pytest.raises(ValueError, match="centres"):
        plan_many(np.zeros((2, 2)), np.zeros((2, 2)), t0=0.0, centres=[c],
                  params=Params(R=0.1, D=1.0))
    with pytest.raises(ValueError, match="v0"):
        plan_many(np.zeros((2, 2)), np.zeros((3, 2)), t0=0.0, centres=[c, c],
                  params=Params(R=0.1, D=1.0))
