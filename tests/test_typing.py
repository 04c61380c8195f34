"""Every public signature is typed, and every annotation names something that exists.

Public: a function at module level or a method of a module-level class, neither named with a
leading underscore, in ``primitives``, ``planner``, ``verification`` and ``cdflock``. Every
parameter (``self`` and ``cls`` aside) and the return carry an annotation. The Hypothesis
strategies built with ``@st.composite`` in ``verification/strategies.py`` are left out (their
first argument ``draw`` is supplied by Hypothesis).
"""

import ast
import importlib
import inspect
import pathlib
import typing

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGES = ("primitives", "planner", "verification", "cdflock")
#: Files whose ``@st.composite`` strategies are not checked.
COMPOSITE_EXEMPT: set[pathlib.Path] = set()


def _modules():
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            yield path.relative_to(ROOT)


def _is_composite(node: ast.FunctionDef | ast.AsyncFunctionDef) -> bool:
    return any(ast.unparse(d).split(".")[-1] == "composite" for d in node.decorator_list)


def _public_functions(tree: ast.Module):
    """``(qualified name, node, is_method)`` of every public function and method."""
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            if not node.name.startswith("_"):
                yield node.name, node, False
        elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
            for item in node.body:
                if (isinstance(item, ast.FunctionDef | ast.AsyncFunctionDef)
                        and not item.name.startswith("_")):
                    yield f"{node.name}.{item.name}", item, True


def untyped(source: str, *, composite_exempt: bool = False) -> list[str]:
    """Public functions of ``source`` with an unannotated parameter or return, as
    ``"name(parameter)"`` or ``"name -> return"``."""
    missing = []
    for name, node, is_method in _public_functions(ast.parse(source)):
        composite = _is_composite(node)
        if composite and composite_exempt:
            continue
        a = node.args
        positional = a.posonlyargs + a.args
        static = any(ast.unparse(d) == "staticmethod" for d in node.decorator_list)
        if positional and ((is_method and not static and positional[0].arg in ("self", "cls"))
                           or (composite and positional[0].arg == "draw")):
            positional = positional[1:]
        params = positional + a.kwonlyargs + [x for x in (a.vararg, a.kwarg) if x is not None]
        missing += [f"{name}({p.arg})" for p in params if p.annotation is None]
        if node.returns is None:
            missing.append(f"{name} -> return")
    return missing


@pytest.mark.parametrize("path", list(_modules()), ids=str)
def test_public_signatures_are_annotated(path):
    missing = untyped((ROOT / path).read_text(), composite_exempt=path in COMPOSITE_EXEMPT)
    assert not missing, f"{path}: unannotated {', '.join(missing)}"


def test_the_check_finds_what_is_untyped():
    source = '''
import hypothesis.strategies as st

def untyped_parameter(x, y: int) -> int: ...
def untyped_return(x: int): ...
def typed(x: int, *args: int, flag: bool = False, **kw: str) -> None: ...
def untyped_rest(*args, **kw) -> None: ...
def _private(x): ...

@st.composite
def strategy(draw, n: int) -> int: ...

@st.composite
def loose_strategy(draw, n): ...

class Thing:
    def method(self, t) -> None: ...
    @classmethod
    def make(cls) -> "Thing": ...
    @staticmethod
    def helper(self): ...
    def _hidden(self, t): ...

class _Private:
    def method(self, t): ...
'''
    assert untyped(source) == [
        "untyped_parameter(x)", "untyped_return -> return", "untyped_rest(args)",
        "untyped_rest(kw)", "loose_strategy(n)", "loose_strategy -> return",
        "Thing.method(t)", "Thing.helper(self)", "Thing.helper -> return"]
    assert "loose_strategy(n)" not in untyped(source, composite_exempt=True)


def _type_checking_names(tree: ast.Module, package: str) -> dict:
    """The names a module imports under ``if TYPE_CHECKING:``, imported now."""
    names = {}
    for node in tree.body:
        if not (isinstance(node, ast.If) and ast.unparse(node.test).endswith("TYPE_CHECKING")):
            continue
        for imp in node.body:
            if isinstance(imp, ast.ImportFrom):
                mod = importlib.import_module("." * imp.level + (imp.module or ""), package)
                for alias in imp.names:
                    names[alias.asname or alias.name] = getattr(mod, alias.name)
            elif isinstance(imp, ast.Import):
                for alias in imp.names:
                    names[alias.asname or alias.name] = importlib.import_module(alias.name)
    return names


def _function(obj):
    if isinstance(obj, property):
        obj = obj.fget
    if isinstance(obj, classmethod | staticmethod):
        obj = obj.__func__
    return inspect.unwrap(obj)


@pytest.mark.parametrize("path", list(_modules()), ids=str)
def test_annotations_resolve(path):
    parts = list(path.with_suffix("").parts)
    if parts[-1] == "__main__":
        return
    if parts[-1] == "__init__":
        parts = parts[:-1]
    name = ".".join(parts)
    mod = importlib.import_module(name)
    tree = ast.parse((ROOT / path).read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    namespace = {**vars(mod), **_type_checking_names(tree, package)}
    for qualname, node, _ in _public_functions(tree):
        if path in COMPOSITE_EXEMPT and _is_composite(node):
            continue
        owner, _, attr = qualname.rpartition(".")
        obj = vars(getattr(mod, owner))[attr] if owner else getattr(mod, attr)
        try:
            typing.get_type_hints(_function(obj), globalns=namespace)
        except Exception as exc:
            pytest.fail(f"{path}: {qualname}: an annotation does not resolve: {exc!r}")
