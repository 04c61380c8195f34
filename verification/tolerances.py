"""Named tolerances of the verification package.

Every comparison a claim makes between floating-point quantities uses one of these
constants (or one from :mod:`primitives.tolerances`, or the planner's own safety and limit
tolerances in :mod:`planner.plan_tolerances`), so the report can say exactly what
"equal", "continuous", "active" and "consensus" mean numerically.
"""

from __future__ import annotations

__all__ = [
    "JUMP_ATOL",
    "JUMP_RTOL",
    "ACTIVE_ATOL",
    "CONTROL_JUMP_ATOL",
    "CONTROL_JUMP_RTOL",
    "SHAPELY_ATOL",
    "ORACLE_RTOL",
    "ORACLE_ATOL",
    "CONSENSUS_RTOL",
    "CONSENSUS_ATOL",
    "STALL_RATIO",
    "UNDECIDED_LIMIT",
    "VELOCITY_MATCH_ATOL",
    "THEOREM1_RTOL",
]

#: A centre (or centre velocity) jump below ``JUMP_ATOL + JUMP_RTOL * scale`` is no jump.
#: Scale is the largest coordinate involved; strategies build exact cases on a dyadic grid,
#: so exactly symmetric switches give exactly zero.
JUMP_ATOL: float = 1e-12
JUMP_RTOL: float = 1e-12

#: ``|g| <= ACTIVE_ATOL`` (in m^2) means "on the constraint boundary" (the constraint is active).
ACTIVE_ATOL: float = 1e-9

#: A control jump ``|u(t+) - u(t-)|`` above ``CONTROL_JUMP_ATOL + CONTROL_JUMP_RTOL * max|u|``
#: (m/s^2) at a junction is a discontinuity.
CONTROL_JUMP_ATOL: float = 1e-6
CONTROL_JUMP_RTOL: float = 1e-6

#: Allowed gap between an exact extremum and the shapely (sampled polyline) estimate, as a
#: fraction of the sampling step's worst-case chord error; see :mod:`verification.exact`.
SHAPELY_ATOL: float = 1e-9

#: The planner's energy may exceed the direct-transcription optimum by this fraction (plus
#: ``ORACLE_ATOL``, J/kg) where the theory says the plan is optimal.
ORACLE_RTOL: float = 2e-2
ORACLE_ATOL: float = 1e-6

#: Velocity consensus: ``max_ij |v_i - v_j| <= CONSENSUS_ATOL + CONSENSUS_RTOL * initial spread``.
CONSENSUS_RTOL: float = 1e-2
CONSENSUS_ATOL: float = 1e-6

#: A simulation whose velocity spread over the last half of the run shrank by less than this
#: factor has stalled: a persistent non-consensus rather than slow convergence.
STALL_RATIO: float = 0.9

#: A search in which more than this fraction of the examples were undecided (the claim's
#: hypotheses could not be established, e.g. no plan was found) is ``inconclusive``.
UNDECIDED_LIMIT: float = 0.5

#: Two velocities closer than this (m/s) are equal for "eventually": a boid whose velocity
#: differs from its centre's final velocity by less would need more than ~1e12 s to drift
#: across its circle.
VELOCITY_MATCH_ATOL: float = 1e-12

#: Theorem 1's family test: at an interior optimum of the junction (t1, theta), the control
#: jump may be this fraction of the largest control along the entry cubic (optimiser precision).
THEOREM1_RTOL: float = 1e-3
