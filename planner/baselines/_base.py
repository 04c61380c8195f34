"""The calling convention shared by the reactive baseline controllers.

Every baseline is a frozen dataclass holding its (validated) parameters, with the common
limits ``R``, ``v_max`` and ``u_max``, and one method

    control(positions, velocities, neighbours) -> u

that validates the flock arrays, computes the method's control in a private hook and clips it
by norm to ``u_max``. Nothing here assumes the space is two-dimensional.

Safety set. The classical methods act on the neighbourhoods they are given: their safety
terms (Reynolds' separation, Olfati-Saber's repulsion, the CBF-QP's safety rows) see only
those ``k`` boids. Under a k-NN topology re-sensed every step the nearest boids are among
them, but under a *fixed* topology (neighbourhoods frozen at t = 0) a boid would not see a
stranger that flies into it. With ``safety="sensed"`` the safety terms also see every
other boid within the method's sensing radius (:meth:`BaselineController.sensing_radius`,
found with a KD-tree at every call), as the planner keeps ``2R`` from every nearby boid;
alignment, cohesion and aggregation still use the given neighbours only.
:meth:`BaselineController.from_config` picks ``"sensed"`` for ``topology="fixed"`` and
``"neighbours"`` (the classical methods unchanged) otherwise.

:meth:`BaselineController.from_config` builds a controller for a flock scenario
(:class:`planner.FlockConfig` or anything with the same attributes), taking the limits from
it, so that the controller and the simulation loop's zero-order-hold step agree on them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Self

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from planner.baselines._limits import clip_controls
from primitives.validation import (
    flock_state,
    neighbour_indices,
    optional_positive,
    positive_scalar,
)

__all__ = ["SAFETY_SETS", "BaselineController", "sensed_boids"]

#: What the safety terms see: the given neighbours only, or also every boid sensed nearby.
SAFETY_SETS: tuple[str, ...] = ("neighbours", "sensed")


def sensed_boids(p: np.ndarray, nb: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The boids within ``radius`` of each boid that are neither itself nor a neighbour.

    Parameters
    ----------
    p : ndarray, shape (N, d)
        Positions.
    nb : ndarray of int, shape (N, k)
        The given neighbours.
    radius : float
        Sensing radius (``|p_j - p_i| <= radius``).

    Returns
    -------
    idx : ndarray of int, shape (N, m)
        Row ``i`` lists the extra boids of ``i`` in increasing index order, padded with
        ``i`` itself (``m`` the largest count, 0 when there are none).
    valid : ndarray of bool, shape (N, m)
        Which entries of ``idx`` are real.
    """
    N = p.shape[0]
    pairs = cKDTree(p).query_pairs(float(radius), output_type="ndarray")
    if pairs.shape[0]:
        pairs = np.concatenate([pairs, pairs[:, ::-1]])
        pairs = pairs[~np.any(nb[pairs[:, 0]] == pairs[:, 1:2], axis=1)]
    if pairs.shape[0] == 0:
        return np.zeros((N, 0), dtype=np.int64), np.zeros((N, 0), dtype=bool)
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    counts = np.bincount(pairs[:, 0], minlength=N)
    rank = np.arange(pairs.shape[0]) - np.repeat(np.cumsum(counts) - counts, counts)
    idx = np.repeat(np.arange(N)[:, None], counts.max(), axis=1)
    valid = np.zeros(idx.shape, dtype=bool)
    idx[pairs[:, 0], rank] = pairs[:, 1]
    valid[pairs[:, 0], rank] = True
    return idx, valid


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
    safety : {"neighbours", "sensed"}
        What the method's safety terms see: the given neighbours only (the classical
        method, the default), or also every other boid within :meth:`sensing_radius`
        (see the module notes; :meth:`from_config` picks ``"sensed"`` for a fixed
        topology).
    """

    R: float
    v_max: float | None = None
    u_max: float | None = None
    safety: str = "neighbours"

    #: Parameters :meth:`from_config` reads from the scenario.
    SCENARIO_FIELDS: ClassVar[tuple[str, ...]] = ("R", "v_max", "u_max")

    @classmethod
    def from_config(cls, config: Any, **params: Any) -> Self:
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
            ``cls(R=config.R, v_max=config.v_max, u_max=config.u_max, ..., **params)``,
            with ``safety="sensed"`` when ``config.topology == "fixed"`` (the frozen
            neighbourhoods would hide the other boids from the safety terms) unless
            ``params`` gives ``safety``.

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
        if "safety" not in params and getattr(config, "topology", None) == "fixed":
            params = {**params, "safety": "sensed"}
        return cls(**shared, **params)

    def __post_init__(self) -> None:
        object.__setattr__(self, "R", positive_scalar("R", self.R))
        object.__setattr__(self, "v_max", optional_positive("v_max", self.v_max))
        object.__setattr__(self, "u_max", optional_positive("u_max", self.u_max))
        if self.safety not in SAFETY_SETS:
            raise ValueError(f"safety must be one of {', '.join(map(repr, SAFETY_SETS))}, "
                             f"got {self.safety!r}")

    def sensing_radius(self, positions: np.ndarray, velocities: np.ndarray) -> float:
        """Distance within which ``safety="sensed"`` adds boids to the safety terms.

        Each method sets it to where its safety term can act (see the subclasses); the
        state is passed for methods whose reach grows with the speeds.
        """
        raise NotImplementedError

    def _extra(self, p: np.ndarray, v: np.ndarray, nb: np.ndarray):
        """``(idx, valid)`` of :func:`sensed_boids` for ``safety="sensed"``, else ``None``."""
        if self.safety != "sensed":
            return None
        idx, valid = sensed_boids(p, nb, self.sensing_radius(p, v))
        return (idx, valid) if idx.shape[1] else None

    def _set(self, name: str, value) -> None:
        object.__setattr__(self, name, value)

    def _validated(self, positions, velocities, neighbours):
        p, v = flock_state(positions, velocities)
        nb = neighbour_indices("neighbours", neighbours, p.shape[0], k_min=1, distinct=True)
        return p, v, nb

    def control(self, positions: ArrayLike, velocities: ArrayLike, neighbours: ArrayLike
                ) -> np.ndarray:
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
