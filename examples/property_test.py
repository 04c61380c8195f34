"""A property test of one's own, written with the library's Hypothesis strategies.

:func:`verification.strategies.planning_cases` builds one boid's planning problem with every
constraint met at ``t0``: the boid and its neighbours on a jittered lattice, the neighbours
coasting or turning, ``D`` above the boid's initial offset from the centre. The property
below: whenever the planner calls a plan hard-feasible (status ``optimal``), it
starts at the boid's state and, sampled densely (an independent check of the planner's exact
one), keeps at least ``2R`` from every neighbour over the whole horizon.

Run it as a script (``python examples/property_test.py [--small]``) or collect it with pytest
(``python -m pytest examples/property_test.py``).
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings

from planner import Params, plan
from verification import strategies as vs
from verification.planning import case_centre

SAMPLES = 400
SAFETY_ATOL = 1e-6


#: One boid's planning problems: a neighbour sent across the boid's path, or the task alone.
CASES = vs.planning_cases(kinds=("safety", "task"))


def hard_feasible_plans_keep_their_distance(case) -> None:
    """The property, for one generated case."""
    params = Params(**case.params)
    result = plan(case.p0, case.v0, t0=case.t0, centre=case_centre(case), params=params,
                  neighbours=case.others)
    traj = result.trajectory
    np.testing.assert_allclose(traj.position(case.t0), case.p0, atol=1e-9)
    np.testing.assert_allclose(traj.velocity(case.t0), case.v0, atol=1e-9)
    if result.status != "optimal":
        return
    t = np.linspace(case.t0, case.t0 + params.horizon, SAMPLES)
    p = traj.position(t)
    for other in case.others:
        gap = np.linalg.norm(p - other.position(t), axis=1)
        assert gap.min() >= 2 * params.R - SAFETY_ATOL, (result.status, gap.min())


#: The property as a pytest test.
test_hard_feasible_plans_keep_their_distance = settings(max_examples=20, deadline=None)(
    given(CASES)(hard_feasible_plans_keep_their_distance))


def main() -> None:
    import argparse

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--small", action="store_true", help="5 examples instead of 20")
    parser.add_argument("--out", help="ignored (the other examples write figures there)")
    args = parser.parse_args()
    examples = 5 if args.small else 20
    run = settings(max_examples=examples, deadline=None, derandomize=True, database=None)(
        given(CASES)(hard_feasible_plans_keep_their_distance))
    run()
    print(f"property held on {examples} generated planning cases")


if __name__ == "__main__":
    main()
