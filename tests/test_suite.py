"""The test suite's own layout: test packages mirror the library's, one configuration at the
top (the Hypothesis profiles of ``tests/conftest.py`` apply to every test module)."""

import ast
import os
import pathlib

from hypothesis import settings

TESTS = pathlib.Path(__file__).resolve().parent
ROOT = TESTS.parent


def _test_dirs():
    return [p for p in [TESTS, *sorted(TESTS.rglob("*"))]
            if p.is_dir() and p.name not in ("data", "__pycache__")
            and "__pycache__" not in p.parts and any(p.glob("*.py"))]


def test_every_test_directory_is_a_package():
    missing = [str(p.relative_to(ROOT)) for p in _test_dirs() if not (p / "__init__.py").is_file()]
    assert not missing, missing


def test_test_packages_mirror_library_packages():
    for d in _test_dirs():
        rel = d.relative_to(TESTS)
        if rel.parts and rel.parts[0] in ("primitives", "planner", "verification"):
            assert (ROOT / rel).is_dir() or (ROOT / rel).with_suffix(".py").is_file(), rel


def test_one_conftest_and_no_module_loads_its_own_profile():
    assert [p.relative_to(TESTS) for p in TESTS.rglob("conftest.py")] == [
        pathlib.Path("conftest.py")]
    for path in TESTS.rglob("test_*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
                assert node.func.attr not in ("load_profile", "register_profile"), path


def test_the_profile_in_force_is_the_conftest_one():
    name = os.environ.get("HYPOTHESIS_PROFILE", "ci")
    assert settings.default == settings.get_profile(name)
