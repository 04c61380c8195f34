"""The paper's claims as executable statements, an independent optimum, exact checks.

Modules: :mod:`~verification.claim` (the claim record and check outcomes),
:mod:`~verification.claims` (one module per claim or small group), :mod:`~verification.cases`
and :mod:`~verification.strategies` (the examples and the Hypothesis strategies that build
them), :mod:`~verification.continuous` (continuous-time constraint checks with a shapely
cross-check), :mod:`~verification.switching` (exact k-NN schedules and centre jumps),
:mod:`~verification.planning` (how the claims call the planner and the simulation),
:mod:`~verification.oracle` (direct-transcription optimum), :mod:`~verification.profiles`,
:mod:`~verification.tolerances` and :mod:`~verification.runner`
(``python -m verification --profile ci|thorough --out DIR``).
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the claims and write the report (see :func:`verification.runner.main`)."""
    from .runner import main as _main

    return _main(argv)
