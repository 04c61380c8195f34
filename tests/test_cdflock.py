"""``import cdflock``: the main API on top of the three packages, its version, py.typed."""

import importlib.metadata
import pathlib

import cdflock
import planner

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_cdflock_exposes_the_main_api():
    for name in ("plan", "plan_many", "Params", "FlockConfig", "simulate", "FlockResult"):
        assert getattr(cdflock, name) is getattr(planner, name), name
        assert name in cdflock.__all__
    for name in cdflock.__all__:
        assert hasattr(cdflock, name), name


def test_version_comes_from_the_package_metadata():
    assert cdflock.__version__ == importlib.metadata.version("cdflock")
    assert cdflock.__version__.count(".") >= 2


def test_a_flock_through_cdflock():
    res = cdflock.simulate(cdflock.FlockConfig(n=4, k=2, duration=0.5))
    assert isinstance(res, cdflock.FlockResult) and res.metrics["collisions"] == 0


def test_py_typed_marks_every_package():
    for pkg in ("cdflock", "primitives", "planner", "verification"):
        assert (ROOT / pkg / "py.typed").is_file(), pkg


def _pyproject() -> dict:
    import tomllib

    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def test_notebook_tools_are_in_the_docs_extra_that_dev_installs():
    project = _pyproject()
    docs = {r.split(">")[0].split("=")[0].split("[")[0] for r in
            project["optional-dependencies"]["docs"]}
    assert {"jupytext", "nbclient", "nbformat", "ipykernel", "nbconvert"} <= docs
    assert "cdflock[docs]" in project["optional-dependencies"]["dev"]
    assert "jupytext --to ipynb --execute docs/derivations.md" in (ROOT / "README.md").read_text()


def test_tqdm_is_a_base_dependency():
    assert any(r.startswith("tqdm") for r in _pyproject()["dependencies"])
