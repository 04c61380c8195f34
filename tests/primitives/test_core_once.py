"""The piecewise-polynomial operations exist once, in primitives.pieces, primitives.polynomial
and primitives.bounds: no other module of the library finds roots, builds binomial tables
for Taylor shifts or defines its own shift, Horner, root or squared-norm kernel."""

from __future__ import annotations

import ast
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CORE = {"primitives/pieces.py", "primitives/polynomial.py", "primitives/bounds.py"}
PACKAGES = ("primitives", "planner", "verification", "benchmarks")

#: Calls that only the core may make: eigenvalue root finding and binomial tables.
CALLS = re.compile(r"np\.roots\(|np\.linalg\.eigvals\(|(?<![\w.])comb\(")
#: Function names that only the core may define.
NAMES = re.compile(r"(shift|horner|roots|sqnorm|polyval|taylor)", re.IGNORECASE)


def _modules():
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT).as_posix()
            if rel not in CORE:
                yield rel, path


@pytest.mark.parametrize("rel,path", list(_modules()), ids=lambda x: str(x))
def test_no_polynomial_kernel_outside_the_core(rel, path):
    text = path.read_text()
    assert not CALLS.search(text), f"{rel} finds roots or builds binomials itself"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            assert not NAMES.search(node.name), \
                f"{rel} defines {node.name}: use primitives.pieces / primitives.polynomial"
