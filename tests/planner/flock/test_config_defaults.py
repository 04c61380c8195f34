"""One set of defaults: ``FlockConfig()`` is the default scenario, and the seeded initial
flock defaults to the same spreads and grid."""

import dataclasses
import inspect

import numpy as np
import pytest

from planner.flock.config import FlockConfig, initial_flock


def test_dataclass_defaults_are_the_default_scenario_field_by_field():
    plain, named = FlockConfig(), FlockConfig.default()
    for field in dataclasses.fields(FlockConfig):
        assert getattr(plain, field.name) == getattr(named, field.name), field.name
    assert plain == named


def test_the_default_scenario_is_the_documented_one():
    cfg = FlockConfig()
    assert (cfg.n, cfg.k, cfg.R, cfg.D, cfg.duration) == (20, 6, 0.25, 1.5, 10.0)
    assert cfg.grid_spacing == 4.0  # 4R: the 3R grid's first plans collided (docs/flock.md)
    assert cfg.heading_spread == np.pi / 3 and cfg.speed_spread == 0.5


def test_initial_flock_defaults_agree_with_the_config():
    sig = inspect.signature(initial_flock).parameters
    cfg = FlockConfig()
    for name in ("heading_spread", "speed_spread", "grid_spacing", "seed"):
        assert sig[name].default == getattr(cfg, name), name
    # so the default scenario's start is initial_flock with only n, R, D
    from planner import simulate

    res = simulate(dataclasses.replace(cfg, n=4, k=2, duration=0.25),
                   controller=_Still())
    p, v = initial_flock(4, cfg.R, cfg.D)
    np.testing.assert_array_equal(res.positions[0], p)
    np.testing.assert_array_equal(res.velocities[0], v)


class _Still:
    def control(self, positions, velocities, neighbours):
        return np.zeros_like(positions)


def test_initial_speed_over_the_limit_is_named_with_a_plain_number():
    p = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]])
    v = np.array([[3.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    with pytest.raises(ValueError, match=r"got \|v_0\| = 3\.0$"):
        FlockConfig(n=3, k=2, v_max=1.0, initial=(p, v))
