"""Events carry the plan status in a field of its own, saved and loaded with the result."""

import json

import pytest

from planner import Event, FlockConfig, FlockResult, simulate
from planner.plans import STATUSES


@pytest.fixture(scope="module")
def run():
    return simulate(FlockConfig(n=5, k=2, duration=1.0))


def test_plan_events_carry_the_plan_status(run):
    replans = run.events_of("replan")
    assert replans
    for e in replans:
        assert e.status in STATUSES
        assert f"status {e.status}" in e.detail  # the same status as the free text
    for e in run.events_of("switch"):
        assert e.status == ""
    for e in run.events_of("slack") + run.events_of("infeasible"):
        assert e.status in STATUSES


def test_status_is_saved_and_loaded(run, tmp_path):
    run.save(tmp_path / "r")
    back = FlockResult.load(tmp_path / "r")
    assert back.events == run.events
    assert [e.status for e in back.events] == [e.status for e in run.events]


def test_files_without_status_still_load(run, tmp_path):
    run.save(tmp_path / "r")
    path = tmp_path / "r.json"
    doc = json.loads(path.read_text())
    for e in doc["events"]:
        del e["status"]
    path.write_text(json.dumps(doc))
    back = FlockResult.load(tmp_path / "r")
    assert len(back.events) == len(run.events)
    assert all(e.status == "" for e in back.events)
    assert [e.detail for e in back.events] == [e.detail for e in run.events]


def test_status_must_be_a_string():
    assert Event(0.0, 1, "replan", "x", "optimal").status == "optimal"
    assert Event(0.0, 1, "switch").status == ""
    with pytest.raises(TypeError, match="status must be a string, got 3"):
        Event(0.0, 1, "replan", "x", 3)
