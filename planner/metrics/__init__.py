"""Flock metrics computed from recorded states and executed motions.

Every function here is pure. Sampled quantities (:mod:`~planner.metrics.alignment`) take
arrays whose last axis is space and whose second-to-last axis runs over the N boids, so a
single state ``(N, d)`` gives a scalar and a recording ``(T, N, d)`` gives a time series
``(T,)``. Quantities that must not be sampled -- the smallest distance between two boids
and the collisions -- are computed exactly along the executed motions, given as polynomial
pieces (:mod:`~planner.metrics.contacts`). The task constraint, energies, size and every
metric at once are in :mod:`~planner.metrics.summary`.

Only :func:`flock_radius` (shapely) assumes the plane.
"""

from .alignment import (
    SPEED_ATOL,
    nearest_distance,
    polarization,
    speed_spread,
    velocity_correlation,
    velocity_dispersion,
)
from .contacts import (
    CONTACT_ATOL,
    DEFAULT_WINDOWS,
    Contact,
    ContactReport,
    displacement_bound,
    exact_contacts,
)
from .summary import (
    compute_metrics,
    connectivity,
    cumulative_energy,
    energy_per_boid,
    flock_radius,
    task_constraint,
    task_violation,
)

__all__ = [
    "SPEED_ATOL",
    "CONTACT_ATOL",
    "DEFAULT_WINDOWS",
    "polarization",
    "velocity_correlation",
    "velocity_dispersion",
    "speed_spread",
    "nearest_distance",
    "Contact",
    "ContactReport",
    "exact_contacts",
    "displacement_bound",
    "task_constraint",
    "task_violation",
    "connectivity",
    "energy_per_boid",
    "cumulative_energy",
    "flock_radius",
    "compute_metrics",
]
