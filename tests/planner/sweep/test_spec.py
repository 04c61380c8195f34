"""Sweep specs: the TOML and dict forms, the grid's runs, the keys and the validation."""

import pytest

from planner import FlockConfig
from planner.sweep import SweepSpec, load_spec, run_key

SPEC = """
controller = "planner"
[base]
n = 8
duration = 1.0
[grid]
alpha = [1.0, 10.0]
seed = [0, 1]
"""


def test_toml_file_gives_the_product_of_the_grid(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text(SPEC)
    spec = load_spec(path)
    assert spec.name == "study"
    assert spec.fields == ("controller", "alpha", "seed")
    runs = spec.runs()
    assert len(spec) == len(runs) == 4
    assert [(r.point["alpha"], r.point["seed"]) for r in runs] == [
        (1.0, 0), (1.0, 1), (10.0, 0), (10.0, 1)]
    assert runs[1].config == {"n": 8, "duration": 1.0, "alpha": 1.0, "seed": 1}
    assert all(r.controller == "planner" for r in runs)
    FlockConfig(**runs[0].config)  # the fields are FlockConfig's


def test_controller_list_is_the_outermost_axis():
    spec = load_spec({"controller": ["planner", "reynolds", "cbf-qp"],
                      "grid": {"seed": [0, 1]}})
    assert [r.controller for r in spec.runs()] == ["planner"] * 2 + ["reynolds"] * 2 \
        + ["cbf-qp"] * 2
    in_grid = load_spec({"grid": {"controller": ["planner", "reynolds"], "seed": [0, 1]}})
    assert [r.key for r in in_grid.runs()] == [r.key for r in spec.runs()[:4]]


def test_keys_are_stable_distinct_and_depend_on_the_version():
    runs = load_spec({"controller": ["planner", "reynolds"], "grid": {"seed": [0, 1]}}).runs()
    keys = [r.key for r in runs]
    assert len(set(keys)) == 4 and all(len(k) == 64 for k in keys)
    assert keys == [r.key for r in load_spec({"controller": ["planner", "reynolds"],
                                              "grid": {"seed": [0, 1]}}).runs()]
    config = runs[0].config
    assert run_key(config, "planner", "1.0") == run_key(dict(reversed(config.items())),
                                                        "planner", "1.0")
    assert run_key(config, "planner", "1.0") != run_key(config, "planner", "1.1")
    assert run_key(config, "planner", "1.0") != run_key(config, "reynolds", "1.0")
    # the whole configuration is keyed: a default given or omitted is the same run
    explicit = load_spec({"base": {"alpha": 10}, "grid": {"seed": [0]}}).runs()[0]
    omitted = load_spec({"grid": {"seed": [0]}}).runs()[0]
    assert explicit.key == omitted.key
    assert explicit.key == run_key(FlockConfig(seed=0).to_dict(), "planner")
    assert load_spec({"grid": {"seed": [1]}}).runs()[0].key != omitted.key


@pytest.mark.parametrize(("spec", "words"), [
    ({"base": {"alpah": 1.0}}, ["'alpah'", "alpha", "duration"]),
    ({"grid": {"sed": [0, 1]}}, ["'sed'", "seed"]),
    ({"grid": {"initial": [None]}}, ["initial"]),
    ({"controlers": "planner"}, ["'controlers'", "controller", "grid"]),
    ({"controller": "boids"}, ["'boids'", "reynolds", "olfati-saber", "cbf-qp"]),
    ({"controller": ["planner", "bogus"]}, ["'bogus'"]),
    ({"grid": {"alpha": 10.0}}, ["grid.alpha", "list"]),
    ({"grid": {"alpha": []}}, ["grid.alpha", "non-empty"]),
    ({"grid": {"alpha": [1.0, 1.0]}}, ["grid.alpha", "repeats"]),
    ({"base": {"seed": 1}, "grid": {"seed": [0, 1]}}, ["'seed'", "base", "grid"]),
    ({"base": {"alpha": [1.0]}}, ["base.alpha"]),
    ({"controller": "planner", "grid": {"controller": ["reynolds"]}}, ["controller"]),
    ({"base": 3}, ["base"]),
])
def test_invalid_specs_name_what_is_wrong(spec, words):
    with pytest.raises(ValueError) as info:
        SweepSpec.from_dict(spec)
    for word in words:
        assert word in str(info.value)


def test_bad_files_and_types(tmp_path):
    with pytest.raises(ValueError, match="does not exist"):
        load_spec(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[grid\nalpha = 1")
    with pytest.raises(ValueError, match="not valid TOML"):
        load_spec(bad)
    with pytest.raises(TypeError, match="mapping"):
        SweepSpec.from_dict([("grid", {})])


def test_scenarios_are_named_bundles_laid_over_base():
    spec = load_spec({"base": {"n": 8, "D": 1.5}, "grid": {"seed": [0, 1]},
                      "scenario": {"default": {}, "squeeze": {"D": 0.6, "k": 3}}})
    assert spec.fields == ("controller", "scenario", "seed")
    runs = spec.runs()
    assert len(spec) == len(runs) == 4
    assert [(r.point["scenario"], r.config["D"]) for r in runs] == [
        ("default", 1.5), ("default", 1.5), ("squeeze", 0.6), ("squeeze", 0.6)]
    assert runs[2].config == {"n": 8, "D": 0.6, "k": 3, "seed": 0}
    with pytest.raises(ValueError, match="'Dee'"):
        load_spec({"scenario": {"squeeze": {"Dee": 0.6}}})
    with pytest.raises(ValueError, match="'seed' is both in scenario.a and in grid"):
        load_spec({"scenario": {"a": {"seed": 1}}, "grid": {"seed": [0]}})
    with pytest.raises(ValueError, match="scenario.a must be a table"):
        load_spec({"scenario": {"a": 1}})


def test_the_command_and_the_extra_are_registered():
    import pathlib
    import tomllib

    from planner.sweep.cli import main

    data = tomllib.loads((pathlib.Path(__file__).resolve().parents[3]
                          / "pyproject.toml").read_text())["project"]
    target = data["entry-points"]["cdflock.commands"]["sweep"]
    module, _, name = target.partition(":")
    assert getattr(__import__(module, fromlist=[name]), name) is main
    extras = data["optional-dependencies"]
    assert any(d.startswith("dask[distributed]") for d in extras["sweep"])
    assert "cdflock[sweep]" in extras["dev"]


def test_the_scheduler_comes_from_the_argument_then_the_environment(monkeypatch):
    from planner.sweep.run import scheduler_address

    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
    assert scheduler_address() is None
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://10.0.0.1:8786")
    assert scheduler_address() == "tcp://10.0.0.1:8786"
    assert scheduler_address("tcp://127.0.0.1:1") == "tcp://127.0.0.1:1"


STUDIES = {"demo": 8, "alpha": 20, "consensus": 72, "methods": 36}


@pytest.mark.parametrize(("name", "runs"), sorted(STUDIES.items()))
def test_the_shipped_study_specs_are_valid(name, runs):
    import pathlib

    spec = load_spec(pathlib.Path(__file__).resolve().parents[3] / "docs" / "studies"
                     / f"{name}.toml")
    assert spec.name == name and len(spec.runs()) == runs
    for run in spec.runs():
        FlockConfig(**run.config)  # every combination is a valid scenario
