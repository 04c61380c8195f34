"""Benchmarks of cdflock, run from the repository root as ``python -m benchmarks.NAME``.

Each module is a script with a ``main(argv)``; :mod:`benchmarks._common` holds what they
share. Benchmarks are not tests: they measure, on whatever the machine is doing, and write
their reports to ``docs/``.
"""

__all__: list[str] = []
