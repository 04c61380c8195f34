"""The sweep's report: each metric against each swept parameter, mean and spread over seeds.

:func:`report_table` is the pure-data twin of :func:`write_report`: for every swept field
(``seed`` aside; it is what the spread is taken over), every controller, every value of the
field and every metric of :data:`REPORT_METRICS`, the mean, the standard deviation and the
number of finished runs with that value (over seeds and the other swept fields).
:func:`write_report` draws one PNG per field (one panel per metric, one line per controller
with the spread as error bars) and writes ``report.md`` linking them.
"""

from __future__ import annotations

import logging
import math
import os
import pathlib
from collections.abc import Mapping, Sequence
from typing import Any

from .store import METRIC_COLUMNS, WALL_COLUMNS, read_table

__all__ = ["REPORT_METRICS", "SPREAD_FIELDS", "report_table", "swept_fields", "write_report"]

log = logging.getLogger(__name__)

#: Metrics the report shows by default.
REPORT_METRICS: tuple[str, ...] = ("energy_per_boid_mean", "max_g", "violated_fraction",
                                   "final_polarization", "mean_velocity_dispersion",
                                   "min_distance", "collisions", "wall_time")

#: Fields the spread is taken over rather than plotted against.
SPREAD_FIELDS: tuple[str, ...] = ("seed",)

_NOT_FIELDS = {"key", "status", "error", *METRIC_COLUMNS, *WALL_COLUMNS}


def _number(text: str) -> float | None:
    if text in ("", None):
        return None
    if text in ("True", "False"):
        return float(text == "True")
    try:
        return float(text)
    except ValueError:
        return None


def swept_fields(rows: Sequence[Mapping[str, str]]) -> list[str]:
    """The grid fields of a table with more than one value, ``seed`` and ``controller``
    aside, in column order."""
    if not rows:
        return []
    names = [c for c in rows[0] if c not in _NOT_FIELDS and c != "controller"
             and c not in SPREAD_FIELDS]
    return [c for c in names if len({r[c] for r in rows}) > 1]


def _sort_key(value: str) -> tuple:
    number = _number(value)
    return (0, number, "") if number is not None else (1, 0.0, value)


def report_table(source: str | os.PathLike[str] | Sequence[Mapping[str, str]],
                 metrics: Sequence[str] = REPORT_METRICS) -> list[dict[str, Any]]:
    """Mean and spread of each metric against each swept field, per controller.

    Parameters
    ----------
    source : path-like or sequence of dict
        A sweep directory or the rows of its table (:func:`~planner.sweep.store.read_table`).
    metrics : sequence of str
        Columns of the table to summarise.

    Returns
    -------
    list of dict
        One entry per (field, controller, value, metric), fields in column order and values
        in increasing order: ``field``, ``controller``, ``value`` (the cell text),
        ``metric``, ``mean``, ``std`` (sample standard deviation, 0 for one run), ``count``
        (finished runs with a number in that column) and ``errors`` (failed runs with that
        value). Without a swept field, one entry per controller and metric with ``field``
        and ``value`` ``None``.

    Raises
    ------
    ValueError
        When a metric is not a column of the table.
    """
    rows = list(read_table(source) if isinstance(source, str | os.PathLike) else source)
    if rows:
        unknown = [m for m in metrics if m not in rows[0]]
        if unknown:
            raise ValueError(f"metrics must be columns of the table, got {unknown[0]!r}")
    fields: list[str | None] = list(swept_fields(rows)) or [None]
    controllers = sorted({r.get("controller", "") for r in rows})
    out = []
    for field in fields:
        values = [None] if field is None else sorted({r[field] for r in rows}, key=_sort_key)
        for controller in controllers:
            for value in values:
                group = [r for r in rows if r.get("controller", "") == controller
                         and (field is None or r[field] == value)]
                if not group:
                    continue
                good = [r for r in group if r["status"] == "ok"]
                for metric in metrics:
                    xs = [x for x in (_number(r[metric]) for r in good) if x is not None]
                    mean = sum(xs) / len(xs) if xs else math.nan
                    std = (math.sqrt(sum((x - mean) ** 2 for x in xs) / (len(xs) - 1))
                           if len(xs) > 1 else 0.0 if xs else math.nan)
                    out.append({"field": field, "controller": controller, "value": value,
                                "metric": metric, "mean": mean, "std": std, "count": len(xs),
                                "errors": len(group) - len(good)})
    return out


def _fmt(x: float) -> str:
    return "" if math.isnan(x) else f"{x:.4g}"


def write_report(directory: str | os.PathLike[str], metrics: Sequence[str] = REPORT_METRICS,
                 *, title: str | None = None) -> pathlib.Path:
    """Write ``DIR/report.md`` and one ``DIR/report_FIELD.png`` per swept field.

    Parameters
    ----------
    directory : path-like
        A sweep directory holding ``runs.csv``.
    metrics : sequence of str
        See :func:`report_table`.
    title : str, optional
        The page's title; default the directory's name.

    Returns
    -------
    pathlib.Path
        The markdown page.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    directory = pathlib.Path(directory)
    rows = read_table(directory)
    table = report_table(rows, metrics)
    ok = sum(r["status"] == "ok" for r in rows)
    lines = [f"# {title or directory.name}", "",
             f"{len(rows)} runs: {ok} ok, {len(rows) - ok} failed. Each value is the mean "
             "and the standard deviation over the runs with that parameter value (seeds and "
             "the other swept fields); `n` counts them.", ""]
    fields = list(dict.fromkeys(e["field"] for e in table))
    for field in fields:
        entries = [e for e in table if e["field"] == field]
        controllers = list(dict.fromkeys(e["controller"] for e in entries))
        heading = "All runs" if field is None else f"Against `{field}`"
        lines += [f"## {heading}", ""]
        if field is not None:
            figure = directory / f"report_{field}.png"
            cols = min(3, len(metrics))
            nrows = math.ceil(len(metrics) / cols)
            fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 3.2 * nrows),
                                     squeeze=False)
            values = list(dict.fromkeys(e["value"] for e in entries))
            numeric = all(_number(v) is not None for v in values)
            for ax, metric in zip(axes.flat, metrics, strict=False):
                for controller in controllers:
                    pts = [e for e in entries if e["controller"] == controller
                           and e["metric"] == metric]
                    xs = [_number(e["value"]) if numeric else values.index(e["value"])
                          for e in pts]
                    ax.errorbar(xs, [e["mean"] for e in pts], yerr=[e["std"] for e in pts],
                                marker="o", capsize=3, label=controller)
                ax.set_xlabel(field)
                ax.set_ylabel(metric)
                if numeric and all(x > 0 for x in map(_number, values)) and len(values) > 2 \
                        and max(map(_number, values)) / min(map(_number, values)) >= 100:
                    ax.set_xscale("log")
                if not numeric:
                    ax.set_xticks(range(len(values)), values)
            for ax in list(axes.flat)[len(metrics):]:
                ax.set_visible(False)
            axes.flat[0].legend(fontsize="small")
            fig.tight_layout()
            fig.savefig(figure, dpi=100)
            plt.close(fig)
            lines += [f"![{field}]({figure.name})", ""]
        header = ["controller", *([field] if field else []), *metrics, "n", "failed"]
        lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        keys = list(dict.fromkeys((e["controller"], e["value"]) for e in entries))
        for controller, value in keys:
            cells = {e["metric"]: e for e in entries
                     if e["controller"] == controller and e["value"] == value}
            first = cells[metrics[0]]
            row = [controller, *([value] if field else []),
                   *(f"{_fmt(cells[m]['mean'])} ± {_fmt(cells[m]['std'])}" for m in metrics),
                   str(first["count"]), str(first["errors"])]
            lines.append("| " + " | ".join(row) + " |")
        lines.append("")
    page = directory / "report.md"
    page.write_text("\n".join(lines))
    log.info("wrote %s", page)
    return page
