"""The hybrid planner against three reactive flocking baselines, in one simulation loop: running.

Every method runs through :func:`planner.simulate` (the hybrid planner as a planning
controller, the baselines of :mod:`planner.baselines` as reactive controllers under a
zero-order hold), from the same initial states, with the same k-NN neighbourhoods, limits and
step, and is scored by the same :func:`planner.metrics.compute_metrics` (exact distances,
collisions and energies from the executed polynomial motion).

Scenarios and methods are defined in :mod:`benchmarks.scenarios` (a default flock of 30
boids, a large flock of 1000, a flock that starts with high velocity disagreement and a flock
that must squeeze into a small flocking radius; the hybrid planner, its centre-velocity
variant, Reynolds, Olfati-Saber and the CBF-QP); the tables, findings, figures and
``docs/benchmarks.md`` are rendered by :mod:`benchmarks.render`.

Every scenario x method cell has a wall-clock budget: its seeds run one after the other, each
in a child process that is stopped when the cell's budget is spent; seeds that did not finish
are reported as "not run: exceeded budget X s", never estimated.

Usage::

    python -m benchmarks.compare --quick --write-docs     # what docs/benchmarks.md shows
    python -m benchmarks.compare --write-docs             # longer runs, more seeds
    python -m benchmarks.compare --from-json results.json --write-docs   # re-render only
    python -m benchmarks.compare --quick --methods hybrid --json h.json       # one method ...
    python -m benchmarks.compare --from-json base.json h.json --write-docs    # ... merged

``--write-docs`` writes ``docs/benchmarks.md`` and ``docs/figures/benchmarks_*.png``; the
planner-speed section comes from :mod:`benchmarks.bench_baselines_planner` in the same run.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import pathlib
import sys
import time
from collections import Counter
from collections.abc import Sequence
from typing import Any

import numpy as np

from benchmarks._common import DOCS, TimedPlanner, TimedReactive, environment
from benchmarks._common import parser as make_parser
from benchmarks.bench_baselines_planner import run_speed
from benchmarks.render import cell_row, render_markdown, table, write_figures
from benchmarks.scenarios import (
    METHODS,
    PLANNERS,
    POLARIZED,
    SCENARIOS,
    make_controller,
    scenario_config,
)
from planner import simulate

__all__ = [
    "DEFAULT_BUDGET",
    "DEFAULT_LARGE_BUDGET",
    "run_one",
    "run_cell",
    "run_suite",
    "merge_suites",
    "main",
]


#: Wall-clock budget (s) of one scenario x method cell (all its seeds).
DEFAULT_BUDGET: float = 240.0
#: The same for the large-flock scenario.
DEFAULT_LARGE_BUDGET: float = 150.0


def _first_time(times: np.ndarray, values: np.ndarray, level: float) -> float | None:
    hit = np.flatnonzero(values >= level)
    return float(times[hit[0]]) if hit.size else None


def run_one(scenario: str, method: str, seed: int, *, quick: bool = True,
            duration: float | None = None, return_result: bool = False):
    """Simulate one scenario, method and seed, and summarise it.

    Parameters
    ----------
    scenario : str
        Name in :data:`SCENARIOS`.
    method : str
        One of :data:`METHODS`.
    seed : int
    quick : bool
        Use the ``--quick`` duration.
    duration : float, optional
        Override the simulated time (s).
    return_result : bool
        Also return the :class:`planner.FlockResult`.

    Returns
    -------
    dict
        JSON-serialisable summary: ``energy`` (mean over boids of ``1/2 int |u|^2``,
        m^2/s^3), ``t_polarized`` (first sample with polarization >= :data:`POLARIZED`, s, or
        ``None``), ``final_polarization``, ``final_correlation`` (velocity correlation at
        the end), ``min_distance_ratio`` (exact smallest distance / 2R), ``collisions``
        (exact collision intervals), ``max_g`` (largest ``g_i = |p_i - c_i|^2 - D^2`` at
        the samples, m^2), ``min_component`` (smallest largest connected component of the
        k-NN graph over time), ``controller_ms`` (CPU ms spent in the controller per boid
        per simulated second), ``run_ms`` (wall ms of the whole ``simulate`` call -- loop,
        controller and exact metrics -- per boid per simulated second), the raw times, event
        counts, and ``series`` (time series for the figures). With ``return_result`` a pair
        ``(summary, result)``.
    """
    config = scenario_config(scenario, seed, quick=quick, duration=duration)
    inner = make_controller(method, config)
    timed = TimedPlanner(inner) if method in PLANNERS else TimedReactive(inner)
    w, c = time.perf_counter(), time.process_time()
    res = simulate(config, controller=timed)
    wall, cpu = time.perf_counter() - w, time.process_time() - c
    m = res.metrics
    times = np.asarray(m["times"])
    pol = np.asarray(m["polarization"])
    corr = np.asarray(m["velocity_correlation"])
    n, span = config.n, config.duration
    per = 1e3 / (n * span)
    summary = {
        "scenario": scenario, "method": method, "seed": int(seed), "n": n,
        "duration": span, "dt": config.step,
        "energy": float(np.mean(m["energy_per_boid"])),
        "t_polarized": _first_time(times, pol, POLARIZED),
        "initial_polarization": float(pol[0]),
        "final_polarization": float(pol[-1]),
        "final_correlation": float(corr[-1]),
        "min_distance_ratio": float(m["min_distance"]) / (2.0 * config.R),
        "min_distance_exact": bool(m["min_distance_exact"]),
        "collisions": int(m["collisions"]),
        "colliding_pairs": m["colliding_pairs"],
        "max_g": float(m["max_g"]),
        "violated_fraction": float(m["violated_fraction"]),
        "min_component": int(m["min_largest_component"]),
        "controller_ms": timed.cpu * per,
        "controller_wall_ms": timed.wall * per,
        "run_ms": wall * per,
        "run_cpu_ms": cpu * per,
        "wall_s": wall, "cpu_s": cpu,
        "controller_calls": timed.calls,
        "relaxed": timed.relaxed,
        "plan_statuses": dict(getattr(timed, "statuses", {})),
        "events": dict(Counter(e.kind for e in res.events)),
        "series": {
            "times": [float(x) for x in times],
            "polarization": [float(x) for x in pol],
            "window_min_ratio": [float(x) / (2.0 * config.R) for x in m["window_min_distance"]],
            "largest_g": [float(x) for x in m["largest_g"]],
            "energy": [float(x) / n for x in m["cumulative_energy"]],
        },
    }
    return (summary, res) if return_result else summary


# ---------------------------------------------------------------------------------------
# budgets
# ---------------------------------------------------------------------------------------
def _child(conn, scenario: str, method: str, seed: int, quick: bool,
           duration: float | None) -> None:
    try:
        conn.send(("ok", run_one(scenario, method, seed, quick=quick, duration=duration)))
    except BaseException as exc:  # report, never hang the parent
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
    finally:
        conn.close()


def _run_limited(scenario: str, method: str, seed: int, quick: bool, duration: float | None,
                 timeout: float) -> tuple[str, Any]:
    """Run :func:`run_one` in a child process; stop it after ``timeout`` seconds."""
    ctx = multiprocessing.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(send, scenario, method, seed, quick, duration),
                       daemon=True)
    proc.start()
    send.close()
    try:
        if recv.poll(max(timeout, 0.0)):
            try:
                status, payload = recv.recv()
            except EOFError:
                status, payload = "error", f"child exited with code {proc.exitcode}"
        else:
            status, payload = "timeout", None
    finally:
        recv.close()
        if status == "timeout" and proc.is_alive():
            proc.terminate()
        proc.join(10.0)
        if proc.is_alive():
            proc.kill()
            proc.join()
    return status, payload


def run_cell(scenario: str, method: str, seeds: Sequence[int], *, quick: bool = True,
             budget: float = DEFAULT_BUDGET, duration: float | None = None,
             log=None) -> dict:
    """Run the seeds of one scenario x method cell within a wall-clock budget.

    Seeds run one after the other, each in a child process. A seed still running when the
    cell's ``budget`` is spent is stopped, and it and the seeds after it are recorded as not
    run; a seed is not started when the previous one took longer than what is left.

    Parameters
    ----------
    scenario, method : str
    seeds : sequence of int
    quick : bool
    budget : float
        Seconds of wall time for all seeds of the cell.
    duration : float, optional
        Override the simulated time (s).
    log : callable, optional
        Called with one line of progress text per seed.

    Returns
    -------
    dict
        ``scenario``, ``method``, ``budget``, ``seeds`` and ``runs``: one entry per seed with
        ``status`` (``"ok"``, ``"not run"`` or ``"error"``), ``reason`` and, when ok, the
        :func:`run_one` summary.
    """
    runs: list[dict] = []
    spent = 0.0
    stop: str | None = None
    last = 0.0
    for seed in seeds:
        left = budget - spent
        if stop is None and runs and last > left:
            stop = (f"exceeded budget {budget:g} s (seed {runs[-1]['seed']} took {last:.0f} s, "
                    f"{max(left, 0):.0f} s left)")
        if stop is not None:
            runs.append({"seed": int(seed), "status": "not run", "reason": stop})
            continue
        start = time.perf_counter()
        status, payload = _run_limited(scenario, method, int(seed), quick, duration, left)
        last = time.perf_counter() - start
        spent += last
        if status == "ok":
            runs.append({"seed": int(seed), "status": "ok", "reason": "", "summary": payload})
        elif status == "timeout":
            stop = f"exceeded budget {budget:g} s"
            runs.append({"seed": int(seed), "status": "not run",
                         "reason": f"{stop} (stopped after {last:.0f} s)"})
        else:
            runs.append({"seed": int(seed), "status": "error", "reason": str(payload)})
        if log is not None:
            log(f"{scenario:>12} {method:>12} seed {seed}: {status} ({last:.1f} s wall)")
    return {"scenario": scenario, "method": method, "budget": float(budget),
            "seeds": [int(s) for s in seeds], "spent": spent, "runs": runs}


def run_suite(*, quick: bool = True, scenarios: Sequence[str] | None = None,
              methods: Sequence[str] | None = None, seeds: Sequence[int] | None = None,
              budget: float = DEFAULT_BUDGET, large_budget: float = DEFAULT_LARGE_BUDGET,
              log=None) -> dict:
    """Run every scenario x method cell (see :func:`run_cell`).

    Returns
    -------
    dict
        ``settings``, ``environment`` (before the runs) and ``cells`` (list of
        :func:`run_cell` results), JSON-serialisable.
    """
    names = list(SCENARIOS) if scenarios is None else list(scenarios)
    meths = list(METHODS) if methods is None else list(methods)
    env = environment()
    start = time.perf_counter()
    cells = []
    for name in names:
        sc = SCENARIOS[name]
        cell_seeds = sc.seed_list(quick) if seeds is None else tuple(seeds)
        for method in meths:
            cells.append(run_cell(name, method, cell_seeds, quick=quick,
                                  budget=large_budget if sc.large else budget, log=log))
    env["load_after"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    settings = {"quick": quick, "budget": budget, "large_budget": large_budget,
                "wall_s": time.perf_counter() - start,
                "command": "python -m benchmarks.compare " + " ".join(sys.argv[1:])}
    return {"settings": settings, "environment": env, "cells": cells}




def merge_suites(suites: Sequence[dict]) -> dict:
    """Merge results of several :func:`run_suite` calls (e.g. baselines and the planner run
    separately); a later cell of the same scenario and method replaces an earlier one,
    unless it ran only seeds the earlier cell did not finish: then its runs fill those
    seeds in, or are added to the cell (a slow cell run a seed at a time,
    :func:`_fill_seeds`).

    Every run keeps its own settings and environment (commit, load, date) under ``runs``.
    """
    if not suites:
        raise ValueError("merge_suites needs at least one suite")
    if len({s["settings"]["quick"] for s in suites}) != 1:
        raise ValueError("cannot merge quick and full runs")
    cells: dict[tuple[str, str], dict] = {}
    runs = []
    for suite in suites:
        keys = []
        for cell in suite["cells"]:
            key = (cell["scenario"], cell["method"])
            cells[key] = _fill_seeds(cells[key], cell) if key in cells else cell
            keys.append(key)
        runs.extend(suite.get("runs") or [{"settings": suite["settings"],
                                           "environment": suite["environment"],
                                           "cells": keys}])
    order = {name: i for i, name in enumerate(SCENARIOS)}
    morder = {m: i for i, m in enumerate(METHODS)}
    merged = sorted(cells.values(), key=lambda c: (order.get(c["scenario"], 99),
                                                   morder.get(c["method"], 99)))
    return {"settings": suites[0]["settings"], "environment": suites[0]["environment"],
            "cells": merged, "runs": runs}


def _fill_seeds(earlier: dict, later: dict) -> dict:
    """``later``, or ``earlier`` joined with ``later``'s runs when ``later`` ran nothing but
    seeds ``earlier`` did not finish (a slow cell run one seed, or a few, per process): the
    seeds are then the union and the wall time spent is the sum."""
    done = {r["seed"] for r in earlier["runs"] if r["status"] == "ok"}
    ran = {r["seed"] for r in later["runs"]}
    if not ran or ran & done:
        return later
    new = {r["seed"]: r for r in later["runs"]}
    runs = [new.pop(r["seed"], r) for r in earlier["runs"]] + list(new.values())
    return {**earlier, "seeds": sorted(set(earlier["seeds"]) | ran),
            "runs": sorted(runs, key=lambda r: r["seed"]),
            "spent": earlier["spent"] + later["spent"]}


# ---------------------------------------------------------------------------------------
# command line
# ---------------------------------------------------------------------------------------
def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point (see the module docstring)."""
    ap = make_parser(__doc__)
    ap.add_argument("--quick", action="store_true", help="short runs, fewer seeds")
    ap.add_argument("--scenarios", nargs="+", choices=list(SCENARIOS), default=None)
    ap.add_argument("--methods", nargs="+", choices=list(METHODS), default=None)
    ap.add_argument("--seeds", nargs="+", type=int, default=None,
                    help="override every scenario's seeds")
    ap.add_argument("--budget", type=float, default=DEFAULT_BUDGET,
                    help="wall seconds per scenario x method cell")
    ap.add_argument("--budget-large", type=float, default=DEFAULT_LARGE_BUDGET,
                    help="wall seconds per cell of the large flock")
    ap.add_argument("--skip-speed", action="store_true", help="skip the planner-speed part")
    ap.add_argument("--json", type=pathlib.Path, default=None, help="save the raw results")
    ap.add_argument("--from-json", type=pathlib.Path, nargs="+", default=None,
                    help="render saved results instead of running (several files are merged; "
                         "a later cell of the same scenario and method wins)")
    ap.add_argument("--write-docs", action="store_true",
                    help="write docs/benchmarks.md and docs/figures/benchmarks_*.png")
    args = ap.parse_args(argv)

    def log(text: str) -> None:
        print(text, flush=True)

    if args.from_json is not None:
        saved = [json.loads(path.read_text()) for path in args.from_json]
        results = merge_suites([x["suite"] for x in saved])
        speeds = [x["speed"] for x in saved if x.get("speed")]
        speed = speeds[-1] if speeds else None
    else:
        results = run_suite(quick=args.quick, scenarios=args.scenarios, methods=args.methods,
                            seeds=args.seeds, budget=args.budget,
                            large_budget=args.budget_large, log=log)
        speed = None
        if not args.skip_speed:
            speed = run_speed(quick=args.quick, log=log)
        if args.json is not None:
            args.json.write_text(json.dumps({"suite": results, "speed": speed}))
    for name in dict.fromkeys(c["scenario"] for c in results["cells"]):
        print(f"\n{SCENARIOS[name].title}")
        for line in table([cell_row(c) for c in results["cells"] if c["scenario"] == name]):
            print(line)
    if args.write_docs:
        docs = DOCS
        paths = write_figures(results, docs / "figures")
        text = render_markdown(results, speed, [str(p.relative_to(docs)) for p in paths])
        (docs / "benchmarks.md").write_text(text)
        print(f"\nwrote {docs / 'benchmarks.md'} and {len(paths)} figures")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
