"""Every claim of the paper and the library's own guarantees as checked statements.

One module per claim or small group of claims. :data:`ALL_CLAIMS` lists them in the paper's
order, each corrected statement right after the claim it corrects.
"""

from __future__ import annotations

from ..claim import Claim
from . import (
    ball,
    corollary1,
    definition2,
    lemma1,
    lemma2,
    lemma3,
    planner_guarantees,
    property1,
    property2,
    theorem1,
    theorem2,
    theorem2_step,
)

__all__ = ["ALL_CLAIMS", "by_name"]

ALL_CLAIMS = (
    lemma1.CLAIM,
    definition2.CLAIM,
    lemma2.CLAIM,
    lemma2.PROOF_STEP,
    lemma2.CORRECTED,
    property1.CLAIM,
    property1.CORRECTED,
    property2.CLAIM,
    theorem1.SYMBOLIC,
    theorem1.CLAIM,
    corollary1.CLAIM,
    lemma3.CLAIM,
    lemma3.CORRECTED,
    theorem2.CLAIM,
    theorem2_step.PROOF_STEP,
    ball.CLAIM,
    ball.CONNECTED,
    ball.CORRECTED,
    planner_guarantees.FEASIBLE,
    planner_guarantees.SUMMARY,
    planner_guarantees.SAFE,
    planner_guarantees.CERTIFIED,
    planner_guarantees.UNCERTIFIED,
)


def by_name(name: str) -> Claim:
    """The claim called ``name``."""
    for c in ALL_CLAIMS:
        if c.name == name:
            return c
    raise KeyError(f"no claim named {name!r}; known: {[c.name for c in ALL_CLAIMS]}")
