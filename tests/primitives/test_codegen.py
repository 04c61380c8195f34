"""primitives.codegen: the checked-in kernels are what the derivations generate, and they
compute what lambdify's functions compute."""

from __future__ import annotations

import numpy as np
import pytest

from primitives import _generated, codegen, symbolic


def test_the_generated_module_is_fresh():
    assert codegen.source() == codegen.TARGET.read_text(), (
        "primitives/_generated.py is stale: run python -m primitives.codegen")
    assert codegen.main(["--check"]) == 0


def _arguments(kernel: codegen.Kernel, rng: np.random.Generator) -> list:
    out = []
    for name in kernel.args:
        if name in ("T", "h", "beta", "Wn", "D"):  # positive quantities
            x = rng.uniform(0.5, 2.0, size=5)
        else:
            x = rng.normal(size=5)
        out.append(float(x[0]) if kernel.backend == "math" or name in ("beta", "h") else x)
    return out


@pytest.mark.parametrize("kernel", codegen.KERNELS, ids=lambda k: k.name)
def test_generated_kernels_equal_lambdify(kernel):
    rng = np.random.default_rng(len(kernel.name))
    derivation = getattr(symbolic, kernel.derivation)()
    outputs = tuple(derivation.result) if kernel.outputs is None else kernel.outputs
    ref = symbolic.generate(derivation, kernel.args, outputs, backend=kernel.backend)
    args = _arguments(kernel, rng)
    got, want = getattr(_generated, kernel.name)(*args), ref(*args)
    if not isinstance(want, tuple):
        got, want = (got,), (want,)
    assert len(got) == len(want)
    for g, w in zip(got, want, strict=True):
        np.testing.assert_array_equal(np.asarray(g, dtype=float), np.asarray(w, dtype=float))


def test_weights_are_the_derivations_weights():
    for name, (derivation, output, variable, linear_in) in codegen.WEIGHTS.items():
        assert getattr(_generated, name) == symbolic.polynomial_weights(
            getattr(symbolic, derivation)(), output, variable, linear_in)


def test_a_changed_table_changes_the_source():
    extra = codegen.Kernel("cubic_bvp_twice", "cubic_bvp", ("T", "dp", "dv"), ("a", "b"))
    assert "def cubic_bvp_twice(T: Any, dp: Any, dv: Any) -> Any:" in codegen.source(
        codegen.KERNELS + (extra,))
    assert codegen.source(codegen.KERNELS + (extra,)) != codegen.TARGET.read_text()
