"""Tests for planner.plans: the constraint summary record and the statuses."""

from __future__ import annotations

from planner.plans import STATUSES, ConstraintSummary


def test_constraint_summary_unpacks():
    s = ConstraintSummary(-0.1, 1.0, 0.2, 0.5, 3, 1.0, 0.0, 2.0, 0.0)
    g, m = s
    assert (g, m) == (-0.1, 0.2)
    assert set(STATUSES) == {"optimal", "slack", "partial", "separating", "infeasible"}
