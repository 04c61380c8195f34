"""The benchmarks are a package of scripts run as ``python -m benchmarks.NAME``: no script
patches ``sys.path``, their imports of one another have no cycle, every module declares
``__all__``, and the README and docs give the commands in that form."""

import ast
import importlib
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks"
MODULES = sorted(p.stem for p in BENCH.glob("*.py") if p.stem != "__init__")


def _local_imports(name: str) -> set[str]:
    """The benchmark modules that ``benchmarks/<name>.py`` imports, at any depth of its code."""
    tree = ast.parse((BENCH / f"{name}.py").read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "benchmarks" and len(parts) > 1:
                    found.add(parts[1])
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            parts = node.module.split(".")
            if parts[0] != "benchmarks":
                continue
            if len(parts) > 1:
                found.add(parts[1])
            else:
                found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level > 0:
            raise AssertionError(f"benchmarks/{name}.py uses a relative import")
    return found & set(MODULES)


def test_the_benchmarks_are_found():
    assert {"_common", "compare", "scenarios", "render", "bench_planner"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_no_script_patches_sys_path(name):
    text = (BENCH / f"{name}.py").read_text()
    assert "sys.path" not in text, f"benchmarks/{name}.py patches sys.path"


def test_benchmark_imports_have_no_cycle():
    graph = {name: _local_imports(name) for name in MODULES}
    assert graph["compare"] and "compare" not in set().union(*graph.values())
    state: dict[str, int] = {}

    def visit(name: str, path: tuple[str, ...]) -> None:
        if state.get(name) == 2:
            return
        assert state.get(name) != 1, "import cycle: " + " -> ".join(path + (name,))
        state[name] = 1
        for other in sorted(graph[name]):
            visit(other, path + (name,))
        state[name] = 2

    for name in MODULES:
        visit(name, ())


@pytest.mark.parametrize("name", MODULES)
def test_benchmark_modules_declare_all(name):
    mod = importlib.import_module(f"benchmarks.{name}")
    assert hasattr(mod, "__all__"), f"{mod.__name__} has no __all__"
    for item in mod.__all__:
        assert hasattr(mod, item), f"{mod.__name__}.__all__ names missing {item}"


def test_docs_give_the_module_form_of_every_benchmark_command():
    pages = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
    pages += [BENCH / f"{name}.py" for name in MODULES]
    old = re.compile(r"python3? benchmarks/\w+\.py")
    stale = [f"{p.relative_to(ROOT)}: {m.group(0)}" for p in pages
             for m in old.finditer(p.read_text())]
    assert not stale, stale
    named = {m.group(1) for p in pages
             for m in re.finditer(r"python -m benchmarks\.([a-z_]+)", p.read_text())}
    assert named and named <= set(MODULES), named - set(MODULES)
