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
CLI_MODULES = {"planner/cli.py", "planner/sweep/cli.py", "verification/runner.py",
               "verification/__main__.py"}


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


def _top_level_names(tree: ast.Module) -> set[str]:
    names = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.Assign | ast.AnnAssign):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for target in targets:
                names.update(e.id for e in ast.walk(target) if isinstance(e, ast.Name))
    return names


@pytest.mark.parametrize(("pkg", "path"),
                         [m for m in _modules() if m[1].name not in ("__init__.py", "__main__.py")],
                         ids=lambda x: str(x))
def test_modules_export_only_what_they_define(pkg, path):
    """One import path per public name: a module's ``__all__`` names only what it defines;
    re-exports live in the package ``__init__`` files alone."""
    tree = ast.parse(path.read_text())
    public = getattr(importlib.import_module(_dotted(path)), "__all__", [])
    missing = [n for n in public if n not in _top_level_names(tree)]
    assert not missing, f"{path.relative_to(ROOT)} re-exports {missing} sideways"


def _dotted(path: pathlib.Path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts)


def _library_modules() -> dict[str, set[str]]:
    out = {}
    for _, path in _modules():
        if path.name != "__init__.py":
            out[_dotted(path)] = _top_level_names(ast.parse(path.read_text()))
    return out


@pytest.mark.parametrize("folder", ["primitives", "planner", "verification", "cdflock",
                                    "tests", "benchmarks", "examples"])
def test_names_are_imported_from_where_they_are_defined(folder):
    """Nobody imports a name from a module that only imported it itself: a name comes from
    the module that defines it, or from a package ``__init__`` that re-exports it."""
    modules = _library_modules()
    bad = []
    for path in sorted((ROOT / folder).rglob("*.py")) if (ROOT / folder).exists() else []:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module in modules:
                mod = importlib.import_module(node.module)
                for alias in node.names:
                    obj = getattr(mod, alias.name, None)
                    if alias.name in modules[node.module] or isinstance(obj, type(ast)):
                        continue
                    bad.append(f"{path.relative_to(ROOT)}: {alias.name} from {node.module}")
    assert not bad, "\n".join(bad)
