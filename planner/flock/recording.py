"""The sample grid, sensing and the event log of a run, and its progress callback.

:class:`Recorder` is shared by both engines of :func:`planner.flock.loop.simulate`: it holds
the recorded samples, the neighbourhoods sensed at each sample and the events;
:func:`progress_callback` logs the cost estimate and drives the progress bar.
"""

from __future__ import annotations

import logging
import time as _time
from collections.abc import Callable

import numpy as np

from planner.flock.config import (
    FlockConfig,
)
from planner.flock.neighbourhoods import knn, neighbourhood_switches
from planner.flock.result import Event

_log = logging.getLogger(__name__)

__all__ = ["Recorder", "progress_callback"]


def progress_callback(total: int, progress: bool | Callable[[int, int], object],
                      config: FlockConfig) -> Callable[[int], None]:
    """The loop's per-step callback: the cost estimate in the log, and the progress bar.

    Before the run the size of the job is logged (``INFO``); after the first simulated step
    the wall time that step took and the expected wall time of the whole run. ``progress``
    is ``False`` (no bar), ``True`` (a tqdm bar on stderr) or a callable
    ``progress(step, total)`` called after every step.
    """
    if not (isinstance(progress, bool | np.bool_) or callable(progress)):
        raise TypeError(f"progress must be True, False or a callable, got {progress!r}")
    _log.info("simulating %d boids over %s s: %d steps of %s s", config.n,
              float(config.duration), total, float(config.step))
    start = _time.perf_counter()
    bar = None
    if not callable(progress) and bool(progress):
        from tqdm import tqdm

        bar = tqdm(total=total, desc="cdflock", unit="step", leave=False)
    user = progress if callable(progress) else None

    def update(s: int) -> None:
        if s == 1:
            first = _time.perf_counter() - start
            _log.info("first step took %.3g s; expected wall time about %.3g s for %d steps",
                      first, first * total, total)
        if bar is not None:
            bar.update(s - bar.n)
            if s == total:
                bar.close()
        if user is not None:
            user(s, total)
        if s == total:
            _log.info("simulated %d steps in %.3g s", total, _time.perf_counter() - start)

    return update

class Recorder:
    """Sample grid, sensing and the event log shared by both engines."""

    def __init__(self, config: FlockConfig, p: np.ndarray):
        self.config = config
        step = config.step
        count = max(1, int(np.ceil(config.duration / step - 1e-9)))
        self.times = np.minimum(np.arange(count + 1) * step, config.duration)
        self.times[-1] = config.duration
        n, d = p.shape
        self.positions = np.empty((count + 1, n, d))
        self.velocities = np.empty((count + 1, n, d))
        self.neighbours = np.empty((count + 1, n, config.k), dtype=np.int64)
        self.events: list[Event] = []
        self.nb = knn(p, config.k)
        self.fixed = config.topology == "fixed"

    def sense(self, s: int, p: np.ndarray) -> np.ndarray:
        """Neighbourhoods at sample s; logs switches; returns the switching mask.

        ``self.nb`` is replaced only when some neighbourhood switched, so code that caches
        on it (the colouring) sees the same array while the topology holds.
        """
        changed = np.zeros(p.shape[0], dtype=bool)
        if s > 0 and not self.fixed:
            new = knn(p, self.config.k)
            sw = neighbourhood_switches(self.nb, new)
            if len(sw):
                t = float(self.times[s])
                for b, ent, lea in sw:
                    self.events.append(Event(t, b, "switch",
                                             f"entering {ent.tolist()} leaving {lea.tolist()}"))
                changed = np.array(sw.changed)
                self.nb = new
        return changed

    def record(self, s: int, p: np.ndarray, v: np.ndarray) -> None:
        self.positions[s] = p
        self.velocities[s] = v
        self.neighbours[s] = self.nb
