"""The loop's progress: a callable gets every step, the cost estimate goes to the log."""

import logging

import numpy as np
import pytest

from planner import FlockConfig, simulate


class _Still:
    def control(self, positions, velocities, neighbours):
        return np.zeros_like(positions)


def test_a_progress_callable_sees_every_step():
    seen = []
    simulate(FlockConfig(n=4, k=2, duration=0.5), controller=_Still(),
             progress=lambda s, total: seen.append((s, total)))
    assert seen == [(s, 4) for s in range(1, 5)]


def test_the_cost_estimate_is_logged_not_printed(caplog, capsys):
    with caplog.at_level(logging.INFO, logger="planner.flock"):
        simulate(FlockConfig(n=4, k=2, duration=0.5), controller=_Still())
    messages = [r.getMessage() for r in caplog.records if r.name.startswith("planner.flock")]
    assert messages[0] == "simulating 4 boids over 0.5 s: 4 steps of 0.125 s"
    assert any(m.startswith("first step took") and "expected wall time" in m
               for m in messages)
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""


def test_progress_must_be_a_bool_or_a_callable():
    with pytest.raises(TypeError, match="progress must be True, False or a callable, got 'yes'"):
        simulate(FlockConfig(n=4, k=2, duration=0.5), controller=_Still(), progress="yes")
