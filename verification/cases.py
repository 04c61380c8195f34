"""The examples the strategies generate and the checks consume.

Each record holds exactly what one claim's hypotheses are about -- a flock, its motion, a
neighbourhood switch, a centre trajectory, a planning problem -- as immutable data that the
report can print. Motions are :class:`~primitives.trajectory.Trajectory` objects (exact
polynomial pieces), so every check can be done in continuous time.

Regression cases (planning problems captured from flock runs, shrunk counterexamples) are
data, not code: JSON files in ``verification/data`` (package data), read by
:func:`load_data` and turned into trajectories by :func:`pieces_trajectory` and
:func:`arcs_trajectory`. The claims' pins and the tests read them from there.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

import numpy as np

from primitives.arcs import Coast, Cubic, PolynomialArc
from primitives.trajectory import Trajectory

__all__ = [
    "Flock",
    "SwitchScene",
    "CoastScene",
    "SpeedField",
    "TaskFlock",
    "ConsensusFlock",
    "PlanningCase",
    "FlockRun",
    "load_data",
    "pieces_trajectory",
    "arcs_trajectory",
]


@dataclass(frozen=True)
class Flock:
    """A flock state: positions ``(N, d)`` with every pair at least ``2R`` apart, velocities."""

    positions: np.ndarray
    velocities: np.ndarray
    R: float
    layout: str = ""


@dataclass(frozen=True)
class SwitchScene:
    """Motions of a flock over a window in which boid ``boid``'s k-NN set may switch.

    Attributes
    ----------
    motions : tuple of Trajectory
        One per boid, all on the same window.
    boid, k : int
    kind : str
        How the scene was built (``"symmetric"``, ``"half-symmetric"``, ``"single"``,
        ``"random"``, ``"chord"``, ``"generic"``).
    t_switch : float or None
        The instant at which the construction placed a switch (``None``: whatever happens).
    leaving, entering : tuple of int
        The constructed O and P (empty for ``"random"``).
    R : float
        Boid radius (the construction is safe at ``t_switch``).
    D : float or None
        Flocking radius, for scenes where boid ``boid`` rides its task boundary.
    """

    motions: tuple[Trajectory, ...]
    boid: int
    k: int
    kind: str
    t_switch: float | None
    leaving: tuple[int, ...]
    entering: tuple[int, ...]
    R: float
    D: float | None = None


@dataclass(frozen=True)
class CoastScene:
    """A boid coasting from ``t0`` against neighbours whose motions end in coasts.

    ``boid`` is a single coast on ``[t0, t_end]``; each neighbour is a trajectory on the same
    window whose last arc is a coast, so the whole motion is known for all ``t >= t0``
    (after ``t_end`` everyone keeps coasting). ``kind`` is ``"free"`` or ``"matched"`` (the
    neighbours' final velocities average to the boid's).
    """

    boid: Trajectory
    neighbours: tuple[Trajectory, ...]
    D: float
    kind: str


@dataclass(frozen=True)
class SpeedField:
    """Velocities of a flock ``(N, d)`` and a fixed neighbourhood table ``(N, k)``."""

    velocities: np.ndarray
    neighbours: np.ndarray
    kind: str


@dataclass(frozen=True)
class TaskFlock:
    """A flock state and k; the check takes ``D`` as the smallest radius that every task
    constraint satisfies (so all constraints hold, one of them with equality)."""

    positions: np.ndarray
    k: int
    layout: str


@dataclass(frozen=True)
class ConsensusFlock:
    """A flock in velocity consensus at ``t1 = 0``, every constraint satisfied.

    ``D`` exceeds every ``|p_i - c_i|`` of the k-NN neighbourhoods at ``t1``; pairs are at
    least ``2R`` apart; ``horizon`` is the planning horizon.
    """

    positions: np.ndarray
    velocity: np.ndarray
    k: int
    R: float
    D: float
    horizon: float


@dataclass(frozen=True)
class PlanningCase:
    """One boid's planning problem against neighbours' predicted trajectories.

    Attributes
    ----------
    p0, v0 : array, shape (d,)
        The boid's state at ``t0``.
    t0 : float
    neighbours : tuple of Trajectory
        The k neighbours' predictions (their mean is the centre).
    others : tuple of Trajectory
        Every other boid the safety constraint is checked against (neighbours included).
    params : dict
        Keyword arguments of ``planner.Params``.
    kind : str
        How the case was built.
    """

    p0: np.ndarray
    v0: np.ndarray
    t0: float
    neighbours: tuple[Trajectory, ...]
    others: tuple[Trajectory, ...]
    params: dict = field(default_factory=dict)
    kind: str = ""


@dataclass(frozen=True)
class FlockRun:
    """Configuration of a flock simulation: keyword arguments of ``planner.FlockConfig``."""

    config: dict
    kind: str = ""


def load_data(name: str) -> dict[str, Any]:
    """The regression case ``verification/data/<name>.json`` as a dict.

    Parameters
    ----------
    name : str
        File name without ``.json``, e.g. ``"packed_boid"``.

    Returns
    -------
    dict
        The decoded JSON: a captured planner call has ``p0``, ``v0`` (lists of d floats),
        ``t0``, ``horizon``, ``centre`` (pieces, see :func:`pieces_trajectory`) and
        ``neighbours`` (a list of pieces).
    """
    if not isinstance(name, str):
        raise TypeError(f"name must be a str, got {name!r}")
    if not name or "/" in name or "\\" in name:
        raise ValueError(f"name must be a file name in verification/data, got {name!r}")
    path = resources.files("verification").joinpath("data", f"{name}.json")
    if not path.is_file():
        raise ValueError(f"name must be a file name in verification/data, got {name!r}")
    return json.loads(path.read_text())


def pieces_trajectory(pieces: Sequence[Sequence[Any]]) -> Trajectory:
    """A trajectory from ``(t0, t1, coefficients)`` pieces.

    Parameters
    ----------
    pieces : sequence of (float, float, array_like of shape (degree + 1, d))
        Consecutive pieces; coefficients in the local power basis, ascending.

    Returns
    -------
    Trajectory
        One :class:`~primitives.arcs.PolynomialArc` per piece.
    """
    return Trajectory([PolynomialArc(t0, t1, np.array(c)) for t0, t1, c in pieces])


def arcs_trajectory(arcs: Sequence[dict[str, Any]]) -> Trajectory:
    """A trajectory from arc records: ``{"kind": "cubic", "t0", "t1", "p", "v", "u", "j"}``
    or ``{"kind": "coast", "t0", "t1", "p", "v"}``; a coast given only ``t1`` continues
    the previous arc from its end state.

    Parameters
    ----------
    arcs : sequence of dict
        Positions, velocities, controls and jerks are lists of d floats.

    Returns
    -------
    Trajectory
    """
    built: list = []
    for spec in arcs:
        kind = spec.get("kind")
        if kind == "cubic":
            built.append(Cubic(spec["t0"], spec["t1"], np.array(spec["p"]),
                               np.array(spec["v"]), np.array(spec["u"]), np.array(spec["j"])))
        elif kind == "coast" and "p" in spec:
            built.append(Coast(spec["t0"], spec["t1"], np.array(spec["p"]),
                               np.array(spec["v"])))
        elif kind == "coast" and built:
            prev = built[-1]
            built.append(Coast(prev.t1, spec["t1"], prev.position(prev.t1),
                               prev.velocity(prev.t1)))
        else:
            raise ValueError(f"arcs must be cubic or coast records, got {spec!r}")
    return Trajectory(built)
