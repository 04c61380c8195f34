"""The architecture as tests: imports go one way and every public module declares __all__.

``primitives`` < ``planner`` < ``verification`` < ``cdflock``: a package imports only those
before it (``cdflock`` re-exports the main API of the three and none of them imports it).
"""

import ast
import importlib
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
ORDER = {"primitives": 0, "planner": 1, "verification": 2, "cdflock": 3}


def _modules():
    for pkg in ORDER:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            yield pkg, path


@pytest.mark.parametrize(("pkg", "path"), list(_modules()), ids=lambda x: str(x))
def test_imports_go_one_way(pkg, path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        for name in names:
            top = name.split(".")[0]
            if top in ORDER:
                assert ORDER[top] <= ORDER[pkg], f"{path} imports {name}: imports go one way"


def test_sympy_only_in_symbolic():
    for pkg, path in _modules():
        if pkg == "primitives" and path.name != "symbolic.py":
            assert "import sympy" not in path.read_text(), path


@pytest.mark.parametrize(("pkg", "path"), list(_modules()), ids=lambda x: str(x))
def test_public_modules_declare_all(pkg, path):
    rel = path.relative_to(ROOT).with_suffix("")
    if rel.name.startswith("_") and rel.name != "__init__":
        return
    if rel.name == "__main__":
        return
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    mod = importlib.import_module(".".join(parts))
    assert hasattr(mod, "__all__"), f"{mod.__name__} has no __all__"
    for name in mod.__all__:
        assert hasattr(mod, name), f"{mod.__name__}.__all__ names missing {name}"


def test_cdflock_sits_on_top_of_the_three_packages():
    text = (ROOT / "cdflock" / "__init__.py").read_text()
    for pkg in ("primitives", "planner", "verification"):
        assert f"import {pkg}" in text
        assert ORDER[pkg] < ORDER["cdflock"]


@pytest.mark.parametrize("pkg", sorted(ORDER))
def test_every_package_ships_py_typed(pkg):
    assert (ROOT / pkg / "py.typed").is_file()
    import tomllib

    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    assert "py.typed" in data["package-data"][pkg]
    assert f"{pkg}*" in data["packages"]["find"]["include"]


#: The command-line entry points: the only library modules that write to the terminal.
CLI_MODULES = {"planner/cli.py", "verification/runner.py", "verification/__main__.py"}


@pytest.mark.parametrize(("pkg", "path"), list(_modules()), ids=lambda x: str(x))
def test_the_library_logs_instead_of_printing(pkg, path):
    rel = path.relative_to(ROOT).as_posix()
    if rel in CLI_MODULES:
        return
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
            assert node.func.id != "print", f"{rel}:{node.lineno} prints; use logging"
        if isinstance(node, ast.Attribute) and node.attr in {"stdout", "stderr"}:
            base = node.value
            assert not (isinstance(base, ast.Name) and base.id == "sys"), (
                f"{rel}:{node.lineno} writes to sys.{node.attr}; use logging")
