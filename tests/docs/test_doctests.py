"""The Examples sections of the docstrings run: doctest over every module of the packages."""

from __future__ import annotations

import doctest
import importlib
import pkgutil

import numpy as np
import pytest

import planner
import primitives
import verification

#: Modules that run a program when imported.
SKIP = {"verification.__main__"}


def _modules() -> list[str]:
    names = []
    for package in (primitives, planner, verification):
        names.append(package.__name__)
        for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
            if info.name not in SKIP:
                names.append(info.name)
    return sorted(names)


MODULES = _modules()


def test_every_package_is_searched():
    assert {"primitives.arcs", "planner.hybrid", "verification.strategies",
            "planner.baselines.reynolds", "verification.claims.theorem1"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    module = importlib.import_module(name)
    with np.printoptions(legacy=False):
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS |
                                 doctest.NORMALIZE_WHITESPACE, report=True, verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


#: Modules whose every public function and class carries an Examples section.
DOCUMENTED = ["primitives.arcs", "primitives.trajectory", "primitives.junctions",
              "primitives.tracking", "primitives.saturated", "primitives.slack",
              "primitives.batch", "primitives.symbolic", "primitives.kernels",
              "verification.strategies"]
#: Single objects elsewhere that carry one.
DOCUMENTED_OBJECTS = ["planner.hybrid.plan", "planner.many.plan_many",
                      "planner.flock.config.FlockConfig", "planner.flock.loop.simulate"]


def _public(name: str) -> list[str]:
    module = importlib.import_module(name)
    out = []
    for attr in module.__all__:
        obj = getattr(module, attr)
        if callable(obj) and getattr(obj, "__module__", None) == name:
            out.append(f"{name}.{attr}")
    return out


@pytest.mark.parametrize("path", [p for m in DOCUMENTED for p in _public(m)] + DOCUMENTED_OBJECTS)
def test_public_object_has_examples(path):
    module, _, attr = path.rpartition(".")
    obj = getattr(importlib.import_module(module), attr)
    doc = obj.__doc__ or ""
    assert "\nExamples\n" in doc.replace("    ", ""), f"{path} has no Examples section"
    finder = doctest.DocTestFinder(recurse=False)
    assert any(t.examples for t in finder.find(obj, path)), f"{path}: no doctest examples"
