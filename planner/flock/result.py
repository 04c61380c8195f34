"""The record of one flock simulation and its files.

A :class:`FlockResult` holds the sampled states, the neighbourhoods in force at each
sample, the energy of every boid, the executed motion of every boid as exact polynomial
pieces, an event log, the metrics and the configuration. :meth:`FlockResult.save` writes a
pair of files, ``<path>.npz`` (arrays) and ``<path>.json`` (configuration, metrics,
events), and :meth:`FlockResult.load` reads them back exactly.

Ragged motions
--------------
Boid i executed ``M_i`` pieces. They are stored concatenated:

* ``motion_coeffs`` of shape (sum_i M_i, m + 1, d), the pieces of boid i at rows
  ``piece_offsets[i]:piece_offsets[i + 1]`` (zero-padded to the largest degree m);
* ``motion_breaks`` of shape (sum_i (M_i + 1),), the breakpoints of boid i at
  ``piece_offsets[i] + i : piece_offsets[i + 1] + i + 1``;
* ``piece_offsets`` of shape (N + 1,), starting at 0.

:func:`pack_motions` and :meth:`FlockResult.motion` convert from and to per-boid
``(breaks, coeffs)`` pairs.
"""

from __future__ import annotations

import copy
import json
import math
import os
import pathlib
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from primitives.validation import finite_array, finite_scalar

__all__ = ["Event", "EVENT_KINDS", "FlockResult", "pack_motions"]

#: Event kinds the simulation writes; other strings are accepted for user controllers.
EVENT_KINDS: tuple[str, ...] = ("replan", "switch", "slack", "infeasible", "violation")

_FORMAT = "cdflock.FlockResult/1"


@dataclass(frozen=True, slots=True)
class Event:
    """One entry of the event log.

    Attributes
    ----------
    time : float
        When it happened.
    boid : int
        Which boid (``-1`` for the whole flock).
    kind : str
        For example ``"replan"``, ``"switch"``, ``"slack"``, ``"infeasible"``.
    detail : str
        A short human-readable note (the reason of a replan, the entering and leaving
        boids of a switch, the slack cost, ...).
    status : str
        The status of the plan the event is about (``"optimal"``, ``"slack"``,
        ``"partial"``, ``"infeasible"``, ... for ``"replan"``, ``"slack"`` and
        ``"infeasible"`` events), or ``""`` when the event is not about a plan (a
        ``"switch"``). Machine-readable: ``[e for e in result.events if e.status ==
        "partial"]``.
    """

    time: float
    boid: int
    kind: str
    detail: str = ""
    status: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "time", finite_scalar("time", self.time))
        if isinstance(self.boid, bool) or not isinstance(self.boid, int | np.integer):
            raise TypeError(f"boid must be an integer, got {self.boid!r}")
        object.__setattr__(self, "boid", int(self.boid))
        if not isinstance(self.kind, str) or not self.kind:
            raise TypeError(f"kind must be a non-empty string, got {self.kind!r}")
        if not isinstance(self.detail, str):
            raise TypeError(f"detail must be a string, got {self.detail!r}")
        if not isinstance(self.status, str):
            raise TypeError(f"status must be a string, got {self.status!r}")

    def to_dict(self) -> dict:
        """The event as a JSON-friendly dict (the keys are the field names)."""
        return {"time": self.time, "boid": self.boid, "kind": self.kind, "detail": self.detail,
                "status": self.status}

    @classmethod
    def from_dict(cls, data: dict) -> Event:
        """The event of :meth:`to_dict`; ``detail`` and ``status`` may be missing (older
        files have no ``status``) and are then ``""``."""
        return cls(float(data["time"]), int(data["boid"]), str(data["kind"]),
                   str(data.get("detail", "")), str(data.get("status", "")))


def _readonly(arr, dtype=float) -> np.ndarray:
    out = np.array(arr, dtype=dtype)
    out.flags.writeable = False
    return out


def pack_motions(motions: Sequence[tuple[np.ndarray, np.ndarray]]
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Concatenate per-boid polynomial pieces into the ragged layout.

    Parameters
    ----------
    motions : sequence of N (breaks (M_i + 1,), coeffs (M_i, m_i + 1, d))

    Returns
    -------
    breaks : array, shape (sum_i (M_i + 1),)
    coeffs : array, shape (sum_i M_i, m + 1, d), m = max m_i (zero-padded)
    piece_offsets : array of int, shape (N + 1,)
    """
    mots = list(motions)
    if not mots:
        raise ValueError("motions must hold at least one (breaks, coeffs) pair, got none")
    bs, cs = [], []
    for i, (b, c) in enumerate(mots):
        b = finite_array(f"motions[{i}] breaks", b, ndim=1)
        c = finite_array(f"motions[{i}] coeffs", c, ndim=3)
        if b.shape[0] != c.shape[0] + 1 or c.shape[0] < 1:
            raise ValueError(f"motions[{i}] must have breaks (M+1,) and coeffs (M, m+1, d), "
                             f"got shapes {b.shape} and {c.shape}")
        bs.append(b)
        cs.append(c)
    dims = {c.shape[2] for c in cs}
    if len(dims) != 1:
        raise ValueError(f"motions must share one dimension, got {sorted(dims)}")
    m1 = max(c.shape[1] for c in cs)
    coeffs = np.zeros((sum(c.shape[0] for c in cs), m1, dims.pop()))
    offsets = np.zeros(len(cs) + 1, dtype=np.int64)
    for i, c in enumerate(cs):
        offsets[i + 1] = offsets[i] + c.shape[0]
        coeffs[offsets[i]:offsets[i + 1], : c.shape[1]] = c
    return np.concatenate(bs), coeffs, offsets


def _jsonable(value, name: str):
    try:
        text = json.dumps(value, allow_nan=True)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{name} must be JSON-serialisable, got {value!r:.80}") from exc
    return json.loads(text)


@dataclass(frozen=True, slots=True)
class FlockResult:
    """The record of one flock simulation.

    Attributes
    ----------
    times : array, shape (T,)
        Sample times, increasing.
    positions, velocities : array, shape (T, N, d)
        Sampled states.
    energy : array, shape (N,)
        Energy ``1/2 * integral |u|^2`` spent by every boid over the run.
    neighbours : array of int, shape (T, N, k)
        Neighbourhoods in force at each sample.
    motion_breaks, motion_coeffs, piece_offsets : arrays
        The executed motions in the ragged layout described in :mod:`planner.flock.result`.
    events : tuple of Event
        Replans, neighbourhood switches, slack use, ..., in time order.
    metrics : dict
        JSON-serialisable metrics (:func:`planner.metrics.compute_metrics`).
    config : dict
        JSON-serialisable configuration of the run.

    All arrays are read-only; ``metrics`` and ``config`` are private deep copies.
    """

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    energy: np.ndarray
    neighbours: np.ndarray
    motion_breaks: np.ndarray
    motion_coeffs: np.ndarray
    piece_offsets: np.ndarray
    events: tuple[Event, ...] = ()
    metrics: dict = field(default_factory=dict)
    config: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = finite_array("times", self.times, ndim=1)
        p = finite_array("positions", self.positions, ndim=3)
        v = finite_array("velocities", self.velocities, ndim=3)
        if p.shape[0] != t.shape[0] or v.shape != p.shape:
            raise ValueError(f"times, positions and velocities must have shapes (T,), "
                             f"(T, N, d), (T, N, d), got {t.shape}, {p.shape}, {v.shape}")
        if t.shape[0] > 1 and np.any(np.diff(t) <= 0.0):
            raise ValueError(f"times must be strictly increasing, got {t!r:.80}")
        n = p.shape[1]
        e = finite_array("energy", self.energy, shape=(n,))
        nb = np.asarray(self.neighbours)
        if nb.ndim != 3 or nb.shape[:2] != p.shape[:2]:
            raise ValueError(f"neighbours must have shape (T, N, k) = ({p.shape[0]}, {n}, k), "
                             f"got shape {nb.shape}")
        if nb.size and not np.issubdtype(nb.dtype, np.integer):
            raise TypeError(f"neighbours must be an integer array, got dtype {nb.dtype}")
        off = np.asarray(self.piece_offsets)
        if off.shape != (n + 1,) or not np.issubdtype(off.dtype, np.integer) or off[0] != 0 \
                or np.any(np.diff(off) < 1):
            raise ValueError(f"piece_offsets must be an increasing int array of shape ({n + 1},)"
                             f" starting at 0 with at least one piece per boid, got {off!r:.80}")
        c = finite_array("motion_coeffs", self.motion_coeffs, ndim=3)
        b = finite_array("motion_breaks", self.motion_breaks, ndim=1)
        if c.shape[0] != off[-1] or b.shape[0] != off[-1] + n or c.shape[2] != p.shape[2]:
            raise ValueError(f"motion_coeffs must have shape ({off[-1]}, m+1, {p.shape[2]}) and "
                             f"motion_breaks ({off[-1] + n},), got {c.shape} and {b.shape}")
        events = tuple(self.events)
        for q, ev in enumerate(events):
            if not isinstance(ev, Event):
                raise TypeError(f"events[{q}] must be an Event, got {type(ev).__name__}")
        if not isinstance(self.metrics, dict) or not isinstance(self.config, dict):
            raise TypeError(f"metrics and config must be dicts, got "
                            f"{type(self.metrics).__name__} and {type(self.config).__name__}")
        set_ = object.__setattr__
        set_(self, "times", _readonly(t))
        set_(self, "positions", _readonly(p))
        set_(self, "velocities", _readonly(v))
        set_(self, "energy", _readonly(e))
        set_(self, "neighbours", _readonly(nb, np.int64))
        set_(self, "piece_offsets", _readonly(off, np.int64))
        set_(self, "motion_coeffs", _readonly(c))
        set_(self, "motion_breaks", _readonly(b))
        set_(self, "events", events)
        set_(self, "metrics", _jsonable(copy.deepcopy(self.metrics), "metrics"))
        set_(self, "config", _jsonable(copy.deepcopy(self.config), "config"))

    # -- shape facts -----------------------------------------------------------------------
    @property
    def n(self) -> int:
        """Number of boids N."""
        return int(self.positions.shape[1])

    @property
    def k(self) -> int:
        """Neighbourhood size k."""
        return int(self.neighbours.shape[2])

    # -- motions ---------------------------------------------------------------------------
    def motion(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Executed motion of boid ``i``: breaks (M_i + 1,), coeffs (M_i, m + 1, d)."""
        if isinstance(i, bool) or not isinstance(i, int | np.integer) or not 0 <= i < self.n:
            raise ValueError(f"i must be a boid index in [0, {self.n}), got {i!r}")
        a, b = int(self.piece_offsets[i]), int(self.piece_offsets[i + 1])
        return self.motion_breaks[a + i:b + i + 1], self.motion_coeffs[a:b]

    def motions(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Executed motions of all boids, as for :func:`planner.metrics.exact_contacts`."""
        return [self.motion(i) for i in range(self.n)]

    def events_of(self, kind: str) -> tuple[Event, ...]:
        """The events of one kind."""
        return tuple(e for e in self.events if e.kind == kind)

    # -- files -----------------------------------------------------------------------------
    @staticmethod
    def _paths(path) -> tuple[pathlib.Path, pathlib.Path]:
        p = pathlib.Path(path)
        if p.suffix in (".npz", ".json"):
            p = p.with_suffix("")
        return p.with_name(p.name + ".npz"), p.with_name(p.name + ".json")

    def save(self, path: str | os.PathLike[str]) -> tuple[pathlib.Path, pathlib.Path]:
        """Write ``<path>.npz`` (arrays) and ``<path>.json`` (config, metrics, events).

        A ``.npz`` or ``.json`` suffix on ``path`` is dropped first. Returns both paths.
        """
        npz, js = self._paths(path)
        npz.parent.mkdir(parents=True, exist_ok=True)
        with open(npz, "wb") as fh:
            np.savez_compressed(
                fh, times=self.times, positions=self.positions, velocities=self.velocities,
                energy=self.energy, neighbours=self.neighbours,
                motion_breaks=self.motion_breaks, motion_coeffs=self.motion_coeffs,
                piece_offsets=self.piece_offsets,
            )
        doc = {"format": _FORMAT, "config": self.config, "metrics": self.metrics,
               "events": [e.to_dict() for e in self.events]}
        js.write_text(json.dumps(doc, indent=1, allow_nan=True))
        return npz, js

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> FlockResult:
        """Read a result written by :meth:`save` (same ``path`` convention)."""
        npz, js = cls._paths(path)
        doc = json.loads(js.read_text())
        if doc.get("format") != _FORMAT:
            raise ValueError(f"path must name a {_FORMAT} file pair, got format "
                             f"{doc.get('format')!r} in {str(js)!r}")
        with np.load(npz, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
        events = tuple(Event.from_dict(e) for e in doc["events"])
        return cls(events=events, metrics=doc["metrics"], config=doc["config"], **arrays)

    # -- equality helper -------------------------------------------------------------------
    def same_as(self, other: FlockResult) -> bool:
        """Exact equality of every array, event, metric and configuration entry."""
        if not isinstance(other, FlockResult):
            return False
        names = ("times", "positions", "velocities", "energy", "neighbours", "motion_breaks",
                 "motion_coeffs", "piece_offsets")
        return (all(np.array_equal(getattr(self, a), getattr(other, a)) for a in names)
                and self.events == other.events
                and _nan_equal(self.metrics, other.metrics)
                and _nan_equal(self.config, other.config))


def _nan_equal(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_nan_equal(a[x], b[x]) for x in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_nan_equal(x, y) for x, y in zip(a, b, strict=True))
    return a == b
