"""The sweep's table: ``DIR/runs.csv``, one row per finished run, appended as runs finish.

Columns: ``key``, ``controller`` and every other grid field, ``status`` (``ok`` or
``error``), ``wall_time`` (seconds), the scalar metrics of
:func:`planner.metrics.compute_metrics` (:data:`METRIC_COLUMNS`, see :func:`flatten_metrics`)
and ``error`` (the traceback of a failed run, empty otherwise). Each finished run's
:class:`~planner.flock.result.FlockResult` is saved as ``DIR/runs/KEY/result.npz`` and
``result.json``. A copy of the table as ``runs.parquet`` is written by
:func:`write_parquet` when pyarrow is importable.
"""

from __future__ import annotations

import csv
import logging
import os
import pathlib
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

__all__ = ["METRIC_COLUMNS", "WALL_COLUMNS", "TABLE", "flatten_metrics", "RunStore",
           "read_table", "write_parquet"]

log = logging.getLogger(__name__)

#: The table's file name inside the sweep directory.
TABLE = "runs.csv"

#: Scalar metrics copied as they are from ``compute_metrics``.
_SCALARS = ("min_distance", "min_distance_time", "min_distance_exact", "collisions",
            "colliding_pairs", "max_g", "violated_fraction", "energy_total", "slack_cost",
            "min_largest_component", "final_polarization", "mean_polarization",
            "mean_velocity_correlation")
#: Time series whose last value becomes ``final_<name>``.
_SERIES = ("velocity_correlation", "velocity_dispersion", "speed_spread", "nearest_distance",
           "largest_g", "flock_radius")

#: The metric columns of the table, in order.
METRIC_COLUMNS: tuple[str, ...] = (
    *_SCALARS, "energy_per_boid_mean", "energy_per_boid_max",
    *(f"final_{name}" for name in _SERIES), "mean_velocity_dispersion", "contacts")

#: Columns that differ between two runs of the same configuration (wall-clock time).
WALL_COLUMNS: tuple[str, ...] = ("wall_time",)


def _float_or_none(values: Sequence[Any]) -> list[float]:
    return [float(v) for v in values if v is not None]


def flatten_metrics(metrics: Mapping[str, Any]) -> dict[str, Any]:
    """The scalar columns of one run's metrics dict.

    Parameters
    ----------
    metrics : mapping
        :attr:`FlockResult.metrics <planner.flock.result.FlockResult.metrics>`.

    Returns
    -------
    dict
        One value (or ``None`` when the metric is absent) per :data:`METRIC_COLUMNS` entry:
        the scalars as they are; ``energy_per_boid`` (list of N) as its mean and largest
        value; the time series (lists of T) as their last value (``final_<name>``),
        ``velocity_dispersion`` also as its mean; ``contacts`` as their number.
    """
    out: dict[str, Any] = {name: metrics.get(name) for name in _SCALARS}
    energies = _float_or_none(metrics.get("energy_per_boid") or [])
    out["energy_per_boid_mean"] = sum(energies) / len(energies) if energies else None
    out["energy_per_boid_max"] = max(energies) if energies else None
    for name in _SERIES:
        series = metrics.get(name) or []
        out[f"final_{name}"] = series[-1] if series else None
    dispersion = _float_or_none(metrics.get("velocity_dispersion") or [])
    out["mean_velocity_dispersion"] = (sum(dispersion) / len(dispersion)
                                       if dispersion else None)
    contacts = metrics.get("contacts")
    out["contacts"] = len(contacts) if contacts is not None else None
    return out


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


class RunStore:
    """The table and result files of one sweep directory.

    Parameters
    ----------
    directory : path-like
        Created when missing.
    fields : sequence of str
        The grid's columns (``controller`` first), written after ``key``.

    Raises
    ------
    ValueError
        When ``directory`` already holds a table whose header is not this sweep's.
    """

    def __init__(self, directory: str | os.PathLike[str], fields: Sequence[str]) -> None:
        self.directory = pathlib.Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.columns: tuple[str, ...] = ("key", *fields, "status", *WALL_COLUMNS,
                                         *METRIC_COLUMNS, "error")
        self.path = self.directory / TABLE
        self._done: set[str] = set()
        if self.path.is_file() and self.path.stat().st_size:
            with self.path.open(newline="") as fh:
                reader = csv.DictReader(fh)
                header = tuple(reader.fieldnames or ())
                if header != self.columns:
                    raise ValueError(
                        f"directory {str(self.directory)!r} holds a table of another sweep: "
                        f"columns {list(header)!r}, this sweep's are {list(self.columns)!r}")
                self._done = {row["key"] for row in reader}
        else:
            with self.path.open("w", newline="") as fh:
                csv.writer(fh).writerow(self.columns)

    @property
    def done(self) -> frozenset[str]:
        """Keys of the runs already in the table."""
        return frozenset(self._done)

    def result_path(self, key: str) -> pathlib.Path:
        """Where the run ``key`` saves its result (``.npz`` and ``.json`` are added)."""
        return self.directory / "runs" / key / "result"

    def append(self, row: Mapping[str, Any], result: Any = None) -> bool:
        """Save ``result`` (a FlockResult, if any) and append ``row`` to the table.

        Returns ``False``, writing nothing, when the key is already in the table: every
        run has exactly one row.
        """
        key = str(row["key"])
        if key in self._done:
            log.debug("run %s is already stored", key)
            return False
        if result is not None:
            result.save(self.result_path(key))
        with self.path.open("a", newline="") as fh:
            csv.writer(fh).writerow([_cell(row.get(c)) for c in self.columns])
            fh.flush()
            os.fsync(fh.fileno())
        self._done.add(key)
        return True

    def rows(self) -> list[dict[str, str]]:
        """The table as written (strings), in the order the runs finished."""
        return read_table(self.directory)


def read_table(directory: str | os.PathLike[str]) -> list[dict[str, str]]:
    """The rows of ``DIR/runs.csv`` as dicts of strings, in the order they were written.

    Raises
    ------
    ValueError
        When the directory holds no table.
    """
    path = pathlib.Path(directory) / TABLE
    if not path.is_file():
        raise ValueError(f"directory {str(directory)!r} holds no {TABLE}")
    with path.open(newline="") as fh:
        return list(csv.DictReader(fh))


def write_parquet(directory: str | os.PathLike[str],
                  rows: Iterable[Mapping[str, str]] | None = None) -> pathlib.Path | None:
    """Write ``DIR/runs.parquet`` from the table when pyarrow is importable.

    Columns whose every non-empty cell is a number are stored as float64, the others as
    text. Returns the path, or ``None`` when pyarrow is missing.
    """
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        log.debug("pyarrow is not installed: no runs.parquet")
        return None
    rows = list(read_table(directory) if rows is None else rows)
    names = list(rows[0]) if rows else []
    columns = {}
    for name in names:
        cells = [r.get(name, "") for r in rows]
        try:
            columns[name] = pa.array([float(c) if c != "" else None for c in cells],
                                     type=pa.float64())
        except ValueError:
            columns[name] = pa.array([c for c in cells], type=pa.string())
    path = pathlib.Path(directory) / "runs.parquet"
    pq.write_table(pa.table(columns), path)
    return path
