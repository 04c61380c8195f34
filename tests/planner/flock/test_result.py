"""Tests for planner.result: FlockResult invariants and the exact file round trip."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from planner import result as R
from planner.result import Event, FlockResult, pack_motions


def make_result(seed: int = 0, n: int = 4, T: int = 6, k: int = 2, degrees=(3, 5)):
    rng = np.random.default_rng(seed)
    motions = []
    for i in range(n):
        M = int(rng.integers(1, 4))
        breaks = np.concatenate(([0.0], np.sort(rng.uniform(0.1, 0.9, M - 1)), [1.0]))
        m1 = degrees[i % len(degrees)] + 1
        motions.append((breaks, rng.normal(size=(M, m1, 2))))
    b, c, off = pack_motions(motions)
    events = (Event(0.0, -1, "replan", "initial plan"), Event(0.25, 2, "switch", "+3 -1"),
              Event(0.5, 1, "slack", f"{np.pi!r}"))
    res = FlockResult(
        times=np.linspace(0, 1, T), positions=rng.normal(size=(T, n, 2)),
        velocities=rng.normal(size=(T, n, 2)), energy=rng.uniform(size=n),
        neighbours=rng.integers(0, n, size=(T, n, k)), motion_breaks=b, motion_coeffs=c,
        piece_offsets=off, events=events,
        metrics={"polarization": [0.1, 1 / 3], "min_distance": 0.1 + 0.2, "nan": float("nan"),
                 "nested": {"pair": [0, 1]}},
        config={"n": n, "k": k, "R": 0.5, "policy": "event", "initial": None},
    )
    return res, motions


def test_all_is_exported():
    for name in R.__all__:
        assert hasattr(R, name)


def test_pack_and_unpack_motions():
    res, motions = make_result()
    assert res.n == 4 and res.k == 2
    for i, (b, c) in enumerate(motions):
        b2, c2 = res.motion(i)
        np.testing.assert_array_equal(b2, b)
        np.testing.assert_array_equal(c2[:, : c.shape[1]], c)
        assert np.all(c2[:, c.shape[1]:] == 0.0)  # zero-padded to the largest degree
    assert len(res.motions()) == 4
    with pytest.raises(ValueError, match="i must be"):
        res.motion(4)


def test_arrays_are_read_only_and_dicts_private():
    res, _ = make_result()
    with pytest.raises(ValueError):
        res.positions[0, 0, 0] = 1.0
    with pytest.raises(AttributeError):
        res.times = np.zeros(3)
    cfg = {"a": [1, 2]}
    res2 = FlockResult(res.times, res.positions, res.velocities, res.energy, res.neighbours,
                       res.motion_breaks, res.motion_coeffs, res.piece_offsets, config=cfg)
    cfg["a"].append(3)
    assert res2.config == {"a": [1, 2]}


@given(st.integers(0, 10_000), st.integers(2, 7), st.integers(1, 9))
def test_save_load_round_trip_is_exact(tmp_path_factory, seed, n, T):
    res, _ = make_result(seed, n=n, T=T, k=1)
    base = tmp_path_factory.mktemp("res") / "run"
    npz, js = res.save(base)
    assert npz.name == "run.npz" and js.name == "run.json"
    back = FlockResult.load(base)
    assert back.same_as(res)
    assert back.events == res.events
    assert back.metrics["min_distance"] == 0.1 + 0.2  # floats survive the JSON exactly
    assert back.neighbours.dtype == np.int64
    # the .npz or .json name loads the same pair
    assert FlockResult.load(npz).same_as(res)
    assert FlockResult.load(js).same_as(res)


def test_events_validation_and_filter():
    res, _ = make_result()
    assert [e.boid for e in res.events_of("switch")] == [2]
    with pytest.raises(TypeError, match="kind"):
        Event(0.0, 1, "")
    with pytest.raises(TypeError, match="boid"):
        Event(0.0, 1.5, "replan")
    with pytest.raises(ValueError, match="time"):
        Event(float("nan"), 1, "replan")
    assert Event.from_dict(Event(1.0, 2, "x", "y").to_dict()) == Event(1.0, 2, "x", "y")


def test_rejects_inconsistent_shapes():
    res, _ = make_result()
    kw = dict(times=res.times, positions=res.positions, velocities=res.velocities,
              energy=res.energy, neighbours=res.neighbours, motion_breaks=res.motion_breaks,
              motion_coeffs=res.motion_coeffs, piece_offsets=res.piece_offsets)
    with pytest.raises(ValueError, match="velocities"):
        FlockResult(**{**kw, "velocities": res.velocities[:, :2]})
    with pytest.raises(ValueError, match="energy"):
        FlockResult(**{**kw, "energy": np.zeros(2)})
    with pytest.raises(ValueError, match="neighbours"):
        FlockResult(**{**kw, "neighbours": res.neighbours[:, :2]})
    with pytest.raises(ValueError, match="piece_offsets"):
        FlockResult(**{**kw, "piece_offsets": res.piece_offsets[::-1]})
    with pytest.raises(ValueError, match="motion_coeffs"):
        FlockResult(**{**kw, "motion_coeffs": res.motion_coeffs[1:]})
    with pytest.raises(ValueError, match="times"):
        FlockResult(**{**kw, "times": res.times[::-1]})
    with pytest.raises(TypeError, match="metrics"):
        FlockResult(**kw, metrics={"x": object()})


def test_load_rejects_foreign_json(tmp_path):
    (tmp_path / "x.json").write_text('{"format": "other"}')
    with pytest.raises(ValueError, match="format"):
        FlockResult.load(tmp_path / "x")
