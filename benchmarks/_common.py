"""What the benchmark scripts share: the command-line header, timing, the machine line,
markdown tables and the controller wrappers that time or record a flock's plans.

Every script runs from the repository root as ``python -m benchmarks.NAME``.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import platform
import subprocess
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

__all__ = [
    "ROOT",
    "DOCS",
    "OPTIONS",
    "parser",
    "best_time",
    "cpu_time",
    "load_average",
    "machine_line",
    "environment",
    "table_head",
    "table_row",
    "markdown_table",
    "TimedPlanner",
    "TimedReactive",
    "Recorder",
    "record_flock",
]

#: The repository root and its ``docs`` folder.
ROOT: pathlib.Path = pathlib.Path(__file__).resolve().parents[1]
DOCS: pathlib.Path = ROOT / "docs"


#: The options several scripts take: name -> (type, help). :func:`parser` adds those it is
#: given a default for.
OPTIONS: dict[str, tuple[type, str]] = {
    "cases": (int, "number of random cases"),
    "n": (int, "number of boids"),
    "duration": (float, "simulated seconds"),
    "seed": (int, "random seed"),
    "oracle_cases": (int, "cases also solved by the direct transcription"),
    "grid": (int, "intervals of the direct transcription's grid"),
    "out": (str, "the markdown file to write"),
}


def parser(doc: str | None, **defaults: object) -> argparse.ArgumentParser:
    """An argument parser described by the first line of a script's docstring.

    Parameters
    ----------
    doc : str or None
        The script's ``__doc__``.
    **defaults
        Default values of options in :data:`OPTIONS` (``oracle_cases=20`` adds
        ``--oracle-cases``), added in the order given.

    Returns
    -------
    argparse.ArgumentParser
    """
    ap = argparse.ArgumentParser(description=doc.strip().splitlines()[0] if doc else None)
    for name, default in defaults.items():
        if name not in OPTIONS:
            raise ValueError(f"option must be one of {', '.join(OPTIONS)}, got {name!r}")
        kind, text = OPTIONS[name]
        ap.add_argument("--" + name.replace("_", "-"), type=kind, default=default, help=text)
    return ap


def best_time(fn: Callable[[], object], repeat: int,
              clock: Callable[[], float] = time.perf_counter) -> tuple[float, object]:
    """Smallest time of ``repeat`` calls of ``fn`` on ``clock`` and the last return value.

    Parameters
    ----------
    fn : callable
        Called with no arguments.
    repeat : int
        Number of calls, at least 1.
    clock : callable, optional
        ``time.perf_counter`` (wall time, the default) or ``time.process_time`` (CPU).

    Returns
    -------
    best : float
        Seconds.
    out : object
        What the last call returned.
    """
    if repeat < 1:
        raise ValueError(f"repeat must be at least 1, got {repeat!r}")
    best, out = np.inf, None
    for _ in range(repeat):
        t = clock()
        out = fn()
        best = min(best, clock() - t)
    return best, out


def cpu_time(fn: Callable[[], object]) -> tuple[object, float]:
    """``(fn(), CPU seconds it took)`` for one call."""
    t = time.process_time()
    out = fn()
    return out, time.process_time() - t


def load_average() -> tuple[float, float, float]:
    """The 1, 5 and 15 minute load averages (NaN where the platform has none)."""
    if hasattr(os, "getloadavg"):
        return tuple(float(x) for x in os.getloadavg())  # type: ignore[return-value]
    return (float("nan"),) * 3


def machine_line() -> str:
    """``"N CPUs, load average a, b, c"``: what a timing on a shared machine needs beside it."""
    return (f"{os.cpu_count()} CPUs, load average "
            f"{', '.join(f'{x:.2f}' for x in load_average())}")


def environment() -> dict[str, Any]:
    """Commit, modified library files, versions, CPUs, load and date, JSON-serialisable."""
    def git(*args: str) -> str:
        try:
            return subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True,
                                  check=False, timeout=30).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return ""

    dirty = [line[3:] for line in git("status", "--porcelain").splitlines()
             if line[:2].strip() and line[3:].startswith(("planner/", "primitives/", "benchmarks/"))
             and not line.startswith("??")]
    import scipy

    return {
        "commit": git("rev-parse", "--short", "HEAD"),
        "modified": dirty,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "cpus": os.cpu_count(),
        "load": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "date": time.strftime("%Y-%m-%d %H:%M %Z"),
    }


def table_head(columns: Sequence[str]) -> list[str]:
    """The header and separator lines of a markdown table."""
    return [table_row(columns), "|" + "---|" * len(columns)]


def table_row(cells: Iterable[object]) -> str:
    """One markdown table row: ``| a | b |``."""
    return "| " + " | ".join(str(c) for c in cells) + " |"


def markdown_table(columns: Sequence[str], rows: Iterable[Iterable[object]]) -> list[str]:
    """A markdown table as lines: header, separator and one line per row."""
    return table_head(columns) + [table_row(r) for r in rows]


class _Timed:
    """The wrapped controller and what the wrappers add up: wall and CPU seconds, calls and
    CBF relaxations."""

    def __init__(self, inner):
        self.inner = inner
        self.wall = 0.0
        self.cpu = 0.0
        self.calls = 0
        self.relaxed = 0


class TimedPlanner(_Timed):
    """A planning controller that adds up the wall and CPU time spent in it and the statuses.

    The flock loop passes touch-point hints on to a warm-starting controller
    (``warm_start`` is the wrapped one's).
    """

    def __init__(self, inner):
        super().__init__(inner)
        self.statuses: Counter[str] = Counter()
        self.warm_start = bool(getattr(inner, "warm_start", False))

    def plan(self, p0, v0, *, t0, centre, neighbours, horizon, **hint):
        w, c = time.perf_counter(), time.process_time()
        out = self.inner.plan(p0, v0, t0=t0, centre=centre, neighbours=neighbours,
                              horizon=horizon, **hint)
        self.wall += time.perf_counter() - w
        self.cpu += time.process_time() - c
        self.calls += 1
        self.statuses[str(getattr(out, "status", "?"))] += 1
        return out


class TimedReactive(_Timed):
    """A reactive controller that adds up the time spent in it (and CBF relaxations)."""

    def control(self, positions, velocities, neighbours) -> np.ndarray:
        w, c = time.perf_counter(), time.process_time()
        solve = getattr(self.inner, "solve", None)
        if solve is not None:  # the CBF-QP: same controls, and the relaxation count
            sol = solve(positions, velocities, neighbours)
            self.relaxed += sol.n_relaxed
            u = sol.controls
        else:
            u = self.inner.control(positions, velocities, neighbours)
        self.wall += time.perf_counter() - w
        self.cpu += time.process_time() - c
        self.calls += 1
        return u


class Recorder:
    """A planning controller that records what ``keep`` makes of every call it passes on.

    Parameters
    ----------
    inner
        The planning controller (its ``warm_start`` is passed on to the loop).
    keep : callable, optional
        ``keep(p0, v0, kw, out)`` -> the entry stored in :attr:`calls`; by default the tuple
        ``(p0, v0, kw, out)`` with copies of the state.
    """

    def __init__(self, inner, keep: Callable[..., object] | None = None):
        self.inner = inner
        self.warm_start = bool(getattr(inner, "warm_start", False))
        self.keep = keep if keep is not None else (
            lambda p0, v0, kw, out: (np.array(p0), np.array(v0), kw, out))
        self.calls: list = []

    def plan(self, p0, v0, **kw):
        out = self.inner.plan(p0, v0, **kw)
        self.calls.append(self.keep(p0, v0, kw, out))
        return out


def record_flock(config, keep: Callable[..., object] | None = None, controller=None):
    """Run the flock ``config`` with every controller call recorded.

    Parameters
    ----------
    config : planner.FlockConfig
    keep : callable, optional
        What to store of each call (see :class:`Recorder`).
    controller : optional
        The planning controller; by default ``planner.HybridPlanner(config.params())``.

    Returns
    -------
    recorder : Recorder
        Its ``calls`` hold the recorded calls in order.
    result : planner.FlockResult
    wall : float
        Wall seconds of the ``simulate`` call.
    """
    from planner import HybridPlanner, simulate

    rec = Recorder(HybridPlanner(config.params()) if controller is None else controller, keep)
    t = time.perf_counter()
    result = simulate(config, controller=rec)
    return rec, result, time.perf_counter() - t
