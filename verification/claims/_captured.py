"""Planning problems the claims pin, read from ``verification/data`` (package data).

Two kinds of record, both JSON:

* a captured call -- one :func:`planner.plan` call recorded in a run of
  :func:`planner.simulate`: the boid's state, the predicted centre and the predicted safety
  neighbours, every trajectory as ``(t0, t1, coefficients)`` pieces (local power basis,
  ascending; :func:`verification.cases.pieces_trajectory`);
* a case -- a shrunk planning case: the boid's state, the neighbours as cubic and coast arc
  records (:func:`verification.cases.arcs_trajectory`), the ``planner.Params`` keywords and
  the case's kind.

They pin outcomes of the claims in :mod:`verification.claims.planner_guarantees`.
"""

from __future__ import annotations

import numpy as np

from ..cases import PlanningCase, arcs_trajectory, load_data, pieces_trajectory

__all__ = ["packed_boid_example", "case_example"]


def packed_boid_example() -> PlanningCase:
    """The captured call ``packed_boid`` as a case: the centre given as the one "neighbour"
    whose mean it is (``k = 1``), the safety neighbours as ``others``; the default scenario's
    parameters.

    Default scenario (``FlockConfig.default()``), seed 19, t = 5.25 s: a boid at the front of
    the flock, two neighbours touching it from behind and beside, g(t0) = -0.23. The
    touch-set search once took the wrong side of two of them and returned an uncertified
    "optimal" plan of 33.7 J; the direct-transcription optimum is 0.215 J.
    """
    c = load_data("packed_boid")
    centre = pieces_trajectory(c["centre"])
    others = tuple(pieces_trajectory(p) for p in c["neighbours"])
    return PlanningCase(np.array(c["p0"]), np.array(c["v0"]), c["t0"], (centre,), others,
                        dict(R=0.25, D=1.5, k=1, alpha=10.0, horizon=c["horizon"]),
                        "captured")


def case_example(name: str) -> PlanningCase:
    """The case record ``verification/data/<name>.json``: its neighbours are also the
    boids the safety constraint is checked against."""
    c = load_data(name)
    nb = tuple(arcs_trajectory(a) for a in c["neighbours"])
    return PlanningCase(np.array(c["p0"]), np.array(c["v0"]), c["t0"], nb, nb,
                        dict(c["params"]), c["kind"])
