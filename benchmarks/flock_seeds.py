"""The default flock scenario over many seeds: cohesion, alignment and safety per seed.

Runs :func:`planner.simulate` on ``FlockConfig.default()`` (optionally changed by
``--set field=value``) for seeds ``0 .. S - 1`` and prints a markdown table with, per seed,
the initial and final polarization, the final flock radius (smallest enclosing circle),
the largest ``g_i`` at the end and over the run, the share of boid-time with ``g_i > 0``,
the exact smallest distance over ``2R``, the exact collision count, the smallest largest
k-NN component, the number of slack and infeasible plans and the run time. Usage::

    python -m benchmarks.flock_seeds                 # 20 seeds of the default scenario
    python -m benchmarks.flock_seeds --seeds 5 --set duration=5 --set n=12
    python -m benchmarks.flock_seeds --seeds 0 --figures docs/figures   # the docs' figures

``--figures DIR`` writes the figures of docs/flock.md: the default scenario's paths and
time series (seed 0) and the velocity dispersion of the fixed-topology flock of the
acceptance tests over 60 s (seeds 0-4, log scale).
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
import typing

import numpy as np

from benchmarks._common import markdown_table, parser, table_row
from planner.flock import FlockConfig, simulate

__all__ = ["COLUMNS", "FIXED", "config", "row", "figures", "table", "main"]

COLUMNS = ("seed", "pol(0)", "pol(end)", "radius(end)", "max g(end)", "max g", "g>0 share",
           "min dist/2R", "collisions", "min component", "slack", "infeasible", "cpu s")


def _value(field: dataclasses.Field, text: str):
    hint = typing.get_type_hints(FlockConfig)[field.name]
    if text.lower() == "none":
        return None
    if hint is int:
        return int(text)
    if hint is str:
        return text
    return float(text)


def config(seed: int, changes: dict) -> FlockConfig:
    """``FlockConfig.default()`` with ``changes`` and ``seed``."""
    return dataclasses.replace(FlockConfig.default(), seed=seed, **changes)


def row(cfg: FlockConfig) -> dict:
    """Simulate one seed and summarise it."""
    start = time.process_time()
    res = simulate(cfg)
    cpu = time.process_time() - start
    m = res.metrics
    return {
        "seed": cfg.seed,
        "pol(0)": m["polarization"][0],
        "pol(end)": m["final_polarization"],
        "radius(end)": m["flock_radius"][-1],
        "max g(end)": m["largest_g"][-1],
        "max g": m["max_g"],
        "g>0 share": m["violated_fraction"],
        "min dist/2R": m["min_distance"] / (2.0 * cfg.R),
        "collisions": m["collisions"],
        "min component": m["min_largest_component"],
        "slack": len(res.events_of("slack")),
        "infeasible": len(res.events_of("infeasible")),
        "cpu s": cpu,
    }


FIXED = dict(n=8, k=4, R=0.25, D=1.5, topology="fixed", duration=60.0,
             heading_spread=np.pi / 3, speed_spread=0.5, grid_spacing=4.0)


def figures(out: str) -> list[str]:
    """Write the docs' figures into ``out``; returns their paths."""
    import pathlib

    from planner import plotting

    folder = pathlib.Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    res = simulate(FlockConfig.default())
    paths = [folder / "flock_trajectories.png", folder / "flock_timeseries.png"]
    plotting.plot_trajectories(res, paths[0], dpi=80)
    plotting.plot_timeseries(res, paths[1], dpi=80)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.0, 3.6))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    start = []
    for seed in range(5):
        run = simulate(FlockConfig(**FIXED, seed=seed))
        d = np.asarray(run.metrics["velocity_dispersion"])
        ax.semilogy(run.times, d, lw=1.0, label=f"seed {seed}")
        start.append(d[0])
        at = {x: float(d[0] / d[np.searchsorted(run.times, x)]) for x in (5.0, 20.0, 60.0)}
        print(f"fixed topology seed {seed}: dispersion fell "
              + ", ".join(f"{v:.3g}x by {x:g} s" for x, v in at.items())
              + f"; final polarization {run.metrics['final_polarization']:.4f}, largest g "
              f"{run.metrics['max_g']:.3g}, collisions {run.metrics['collisions']}")
    ax.axhline(float(np.mean(start)) / 100.0, color="r", lw=0.8, ls="--",
               label="initial / 100 (mean)")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("velocity dispersion (m$^2$/s$^2$)")
    ax.set_title("fixed topology, 8 boids, k = 4: velocity dispersion", fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    paths.append(folder / "flock_fixed_dispersion.png")
    fig.savefig(paths[-1], dpi=100)
    return [str(p) for p in paths]


def _fmt(x) -> str:
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def table(rows: list[dict]) -> str:
    """Markdown table of the rows plus a line of means (min for distance, sum for counts)."""
    lines = markdown_table(COLUMNS, ([_fmt(r[c]) for c in COLUMNS] for r in rows))
    summary = []
    for c in COLUMNS:
        vals = [r[c] for r in rows]
        if c == "seed":
            summary.append(f"**{len(rows)} seeds**")
        elif c in ("collisions", "slack", "infeasible", "cpu s"):
            summary.append(f"sum {_fmt(sum(vals))}")
        elif c in ("min dist/2R", "min component"):
            summary.append(f"min {_fmt(min(vals))}")
        elif c == "pol(end)":
            summary.append(f"mean {_fmt(float(np.mean(vals)))}, min {_fmt(min(vals))}")
        else:
            summary.append(f"mean {_fmt(float(np.mean(vals)))}")
    lines.append(table_row(summary))
    return "\n".join(lines)


def main(argv: typing.Sequence[str] | None = None) -> int:
    ap = parser(__doc__)
    ap.add_argument("--seeds", type=int, default=20, help="number of seeds (from 0)")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                    help="change a field of FlockConfig.default() (repeatable)")
    ap.add_argument("--json", default=None, help="also write the rows to this file")
    ap.add_argument("--figures", default=None, metavar="DIR",
                    help="write the figures of docs/flock.md into DIR")
    args = ap.parse_args(argv)
    if args.figures:
        for path in figures(args.figures):
            print(f"wrote {path}")
    fields = {f.name: f for f in dataclasses.fields(FlockConfig)}
    changes = {}
    for item in args.set:
        name, _, text = item.partition("=")
        if name not in fields or name in ("seed", "initial"):
            ap.error(f"--set: unknown or fixed field {name!r}")
        changes[name] = _value(fields[name], text)
    if args.seeds < 1:
        return 0
    base = config(0, changes)
    print(f"# {args.seeds} seeds of {json.dumps(base.to_dict())}", flush=True)
    rows = []
    for seed in range(args.seeds):
        rows.append(row(config(seed, changes)))
        print(" ".join(f"{c}={_fmt(rows[-1][c])}" for c in COLUMNS), file=sys.stderr, flush=True)
    print(table(rows))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"config": base.to_dict(), "rows": rows}, fh, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
