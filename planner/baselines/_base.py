"""The calling convention shared by the reactive baseline controllers.

Every baseline is a frozen dataclass holding its (validated) parameters, with the common
limits ``R``, ``v_max`` and ``u_max``, and one method

    control(positions, velocities, neighbours) -> u

that validates the flock arrays, computes the method's control in a private hook and clips it
by norm to ``u_max``. Nothing here assumes the space is two-dimensional.

:meth:`BaselineController.from_config` builds a controller for a flock scenario
(:class:`planner.FlockConfig` or anything with the same attributes), taking the limits from
it, so that the controller and the simulation loop's zero-order-hold step agree on them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from planner.baselines._limits import clip_controls
from primitives.validation import (
    flock_state,
    neighbour_indices,
    optional_positive,
    positive_scalar,
)

__all__ = ["BaselineController"]


@dataclass(frozen=True, slots=True, kw_only=True)
class BaselineController:
    """Common parameters and calling convention of the baseline controllers.

    Parameters
    ----------
    R : float
        Boid radius, ``> 0``; two boids are safe when their centres are at least ``2R`` apart.
    v_max : float or None
        Speed limit, ``> 0`` (``None`` = unlimited). The controllers do not clip speeds; the
        caller's step does (see :func:`planner.baselines.stepping.zoh_step`). Controllers that
        can anticipate the limit (the CBF-QP) use it.
    u_max : float or None
        Control limit, ``> 0`` (``None`` = unlimited); every returned control has
        ``|u_i| <= u_max``.
    """

    R: float
    v_max: float | None = None
    u_max: float | None = None

    #: Parameters :meth:`from_config` reads from the scenario.
    SCENARIO_FIELDS: ClassVar[tuple[str, ...]] = ("R", "v_max", "u_max")

    @classmethod
    def from_config(cls, config: Any, **params):
        """The controller for a flock scenario, with the scenario's radius and limits.

        Parameters
        ----------
        config : planner.FlockConfig
            Any object with the attributes named in ``SCENARIO_FIELDS`` (``R``, ``v_max``,
            ``u_max``; the CBF-QP also reads ``D``).
        **params
            The method's own parameters (weights, gains), passed to the constructor.

        Returns
        -------
        BaselineController
            ``cls(R=config.R, v_max=config.v_max, u_max=config.u_max, ..., **params)``.

        Raises
        ------
        TypeError
            If ``params`` repeats a scenario field (it would disagree with the loop's limits)
            or ``config`` lacks one.
        """
        clash = sorted(set(cls.SCENARIO_FIELDS) & set(params))
        if clash:
            raise TypeError(f"{', '.join(clash)} must come from the scenario, not from "
                            f"params={params!r}")
        missing = [name for name in cls.SCENARIO_FIELDS if not hasattr(config, name)]
        if missing:
            raise TypeError(f"config must have {', '.join(cls.SCENARIO_FIELDS)}, got "
                            f"{type(config).__name__} without {', '.join(missing)}")
        shared = {name: getattr(config, name) for name in cls.SCENARIO_FIELDS}
        return cls(**shared, **params)

    def __post_init__(self) -> None:
        object.__setattr__(self, "R", positive_scalar("R", self.R))
        object.__setattr__(self, "v_max", optional_positive("v_max", self.v_max))
        object.__setattr__(self, "u_max", optional_positive("u_max", self.u_max))

    def _set(self, name: str, value) -> None:
        object.__setattr__(self, name, value)

    def _validated(self, positions, velocities, neighbours):
        p, v = flock_state(positions, velocities)
        nb = neighbour_indices("neighbours", neighbours, p.shape[0], k_min=1, distinct=True)
        return p, v, nb

    def control(self, positions, velocities, neighbours) -> np.ndarray:
        """The control of every boid for the current flock state.

        Parameters
        ----------
        positions, velocities : array_like, shape (N, d)
            Flock state, finite floats, ``N >= 2``.
        neighbours : array_like of int, shape (N, k)
            Row ``i`` holds the indices of boid ``i``'s ``k`` neighbours (``1 <= k < N``),
            never ``i`` itself and no index twice.

        Returns
        -------
        ndarray, shape (N, d)
            Controls (accelerations) with ``|u_i| <= u_max``.
        """
        p, v, nb = self._validated(positions, velocities, neighbours)
        return clip_controls(self._control(p, v, nb), self.u_max)

    def _control(self, p: np.ndarray, v: np.ndarray, nb: np.ndarray) -> np.ndarray:
        raise NotImplementedError
