"""The hybrid planner against three reactive flocking baselines, in one simulation loop.

Every method runs through :func:`planner.simulate` (the hybrid planner as a planning
controller, the baselines of :mod:`planner.baselines` as reactive controllers under a
zero-order hold), from the same initial states, with the same k-NN neighbourhoods, limits and
step, and is scored by the same :func:`planner.metrics.compute_metrics` (exact distances,
collisions and energies from the executed polynomial motion).

Scenarios (:data:`SCENARIOS`): a default flock of 30 boids, a large flock of 1000, a flock
that starts with high velocity disagreement and a flock that must squeeze into a small
flocking radius. Methods (:data:`METHODS`): ``hybrid`` (:class:`planner.HybridPlanner`),
``reynolds``, ``olfati_saber`` and ``cbf_qp`` (parameters in :data:`BASELINE_PARAMS`).

Every scenario x method cell has a wall-clock budget: its seeds run one after the other, each
in a child process that is stopped when the cell's budget is spent; seeds that did not finish
are reported as "not run: exceeded budget X s", never estimated.

Usage::

    python benchmarks/compare.py --quick --write-docs     # what docs/benchmarks.md shows
    python benchmarks/compare.py --write-docs             # longer runs, more seeds
    python benchmarks/compare.py --from-json results.json --write-docs   # re-render only
    python benchmarks/compare.py --quick --methods hybrid --json h.json       # one method ...
    python benchmarks/compare.py --from-json base.json h.json --write-docs    # ... merged

``--write-docs`` writes ``docs/benchmarks.md`` and ``docs/figures/benchmarks_*.png``; the
planner-speed section comes from ``benchmarks/bench_baselines_planner.py`` in the same run.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing
import os
import pathlib
import platform
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
for _path in (str(ROOT), str(HERE)):
    if _path not in sys.path:
        sys.path.insert(0, _path)

from planner import FlockConfig, HybridPlanner, simulate  # noqa: E402
from planner.baselines import CBFQP, OlfatiSaber, Reynolds  # noqa: E402
from planner.flock_config import GRID_JITTER, INITIAL_SPEED, grid_flock  # noqa: E402

__all__ = [
    "R",
    "K",
    "V_MAX",
    "U_MAX",
    "DT",
    "SPACING",
    "INITIAL_SPEED",
    "POLARIZED",
    "Scenario",
    "SCENARIOS",
    "METHODS",
    "PLANNERS",
    "METHOD_TITLES",
    "BASELINE_PARAMS",
    "DEFAULT_BUDGET",
    "DEFAULT_LARGE_BUDGET",
    "initial_state",
    "scenario_config",
    "make_controller",
    "run_one",
    "run_cell",
    "run_suite",
    "cell_row",
    "render_markdown",
    "merge_suites",
    "write_figures",
    "main",
]

# ---------------------------------------------------------------------------------------
# the common setting
# ---------------------------------------------------------------------------------------
#: Boid radius (m): two boids collide when their centres are closer than 2R.
R: float = 0.25
#: Neighbourhood size of every method (k nearest neighbours).
K: int = 6
#: Speed limit (m/s) and control limit (m/s^2), the same for every method.
V_MAX: float = 2.0
U_MAX: float = 5.0
#: Sample, sensing and zero-order-hold step (s), the same for every method.
DT: float = 0.05
#: Initial grid spacing (m), 4.5 R; jitter +-10% of it per coordinate, so every initial pair is
#: at least 0.8 * SPACING = 3.6 R apart.
SPACING: float = 4.5 * R
#: Relative jitter of the initial grid (the library's default flock's).
JITTER: float = GRID_JITTER
#: Polarization threshold of the "time to polarization" metric.
POLARIZED: float = 0.95

#: Wall-clock budget (s) of one scenario x method cell (all its seeds).
DEFAULT_BUDGET: float = 240.0
#: The same for the large-flock scenario.
DEFAULT_LARGE_BUDGET: float = 150.0


@dataclass(frozen=True, slots=True)
class Scenario:
    """One benchmark scenario (the fields not listed use the common setting above).

    Attributes
    ----------
    name, title : str
        Key and heading.
    n : int
        Number of boids.
    D : float
        Flocking radius (m).
    heading_spread : float
        Initial headings: a random common direction plus a uniform ``+-heading_spread``
        (rad); ``pi`` makes them uniform on the circle.
    speed_spread : float
        Initial speeds uniform in ``INITIAL_SPEED +- speed_spread`` (m/s).
    duration, quick_duration : float
        Simulated time (s) of a full and of a ``--quick`` run.
    seeds, quick_seeds : tuple of int
        Seeds of a full and of a ``--quick`` run.
    large : bool
        Uses the large-flock budget.
    description : str
        One sentence for the docs.
    """

    name: str
    title: str
    n: int
    D: float
    heading_spread: float
    speed_spread: float
    duration: float
    quick_duration: float
    seeds: tuple[int, ...]
    quick_seeds: tuple[int, ...]
    large: bool = False
    description: str = ""

    def time(self, quick: bool) -> float:
        """Simulated time of a run (s)."""
        return self.quick_duration if quick else self.duration

    def seed_list(self, quick: bool) -> tuple[int, ...]:
        """Seeds of a run."""
        return self.quick_seeds if quick else self.seeds


SCENARIOS: dict[str, Scenario] = {
    s.name: s for s in (
        Scenario("default", "Default flock", n=30, D=1.5, heading_spread=np.pi / 2,
                 speed_spread=0.0, duration=20.0, quick_duration=10.0, seeds=(0, 1, 2, 3, 4),
                 quick_seeds=(0, 1, 2),
                 description="30 boids, headings within +-90 degrees of a common one "
                             "(initial polarization about 0.64), speed 1 m/s, D = 1.5 m."),
        Scenario("large", "Large flock", n=1000, D=1.5, heading_spread=np.pi / 2,
                 speed_spread=0.0, duration=10.0, quick_duration=5.0, seeds=(0, 1),
                 quick_seeds=(0,), large=True,
                 description="The default scenario with 1000 boids."),
        Scenario("disagreement", "High velocity disagreement", n=30, D=1.5,
                 heading_spread=np.pi, speed_spread=0.4, duration=20.0, quick_duration=10.0,
                 seeds=(0, 1, 2, 3, 4), quick_seeds=(0, 1, 2),
                 description="30 boids, headings uniform on the circle (initial polarization "
                             "near 0) and speeds uniform in [0.6, 1.4] m/s, D = 1.5 m."),
        Scenario("squeeze", "Squeeze", n=30, D=0.6, heading_spread=np.pi / 2,
                 speed_spread=0.0, duration=20.0, quick_duration=10.0, seeds=(0, 1, 2, 3, 4),
                 quick_seeds=(0, 1, 2),
                 description="The default start with D = 0.6 m = 2.4 R (D / (N R) = 0.08): "
                             "the boids start up to 1.125 m apart and must pack to near "
                             "contact (many start with g_i > 0)."),
    )
}

METHODS: tuple[str, ...] = ("hybrid", "hybrid_cv", "cbf_qp", "reynolds", "olfati_saber")

#: The methods that run the hybrid planner (planning controllers).
PLANNERS: tuple[str, ...] = ("hybrid", "hybrid_cv")

METHOD_TITLES: dict[str, str] = {
    "hybrid": "hybrid planner",
    "hybrid_cv": "hybrid planner, centre velocity at tf",
    "cbf_qp": "CBF-QP",
    "reynolds": "Reynolds",
    "olfati_saber": "Olfati-Saber",
}

#: Parameters of the baselines beyond the shared ``R``, ``v_max``, ``u_max`` (and ``D``);
#: anything not listed is the class default (see their docstrings). Olfati-Saber's ``kappa``
#: and ``c2`` differ from the paper's values (1.2 and 1): with ``kappa = 1.2`` (``r = 1.2 m``)
#: most k-NN neighbours of the 1.125 m start grid lie outside the interaction range and
#: Algorithm 1 fragments (largest g ~ 100 m^2 in trial runs, seeds 100-101); ``kappa = 1.6``
#: and ``c2 = 3`` were chosen on those trial seeds, never on the benchmark seeds.
BASELINE_PARAMS: dict[str, dict[str, Any]] = {
    "reynolds": {},
    "olfati_saber": {"kappa": 1.6, "c2": 3.0},
    "cbf_qp": {},
}

_BASELINES = {"reynolds": Reynolds, "olfati_saber": OlfatiSaber, "cbf_qp": CBFQP}


# ---------------------------------------------------------------------------------------
# scenarios and controllers
# ---------------------------------------------------------------------------------------
def initial_state(n: int, seed: int, *, heading_spread: float,
                  speed_spread: float) -> tuple[np.ndarray, np.ndarray]:
    """The seeded initial flock of a scenario (the same for every method).

    The boids fill a square grid of spacing :data:`SPACING` row by row, centred at the
    origin, each moved by a uniform jitter of ``+-JITTER * SPACING`` per coordinate; headings
    are a uniform common direction plus a uniform ``+-heading_spread``; speeds are uniform
    in ``INITIAL_SPEED +- speed_spread``.

    Parameters
    ----------
    n : int
    seed : int
    heading_spread : float
        Radians, in ``[0, pi]``.
    speed_spread : float
        m/s, in ``[0, INITIAL_SPEED)``.

    Returns
    -------
    positions, velocities : ndarray, shape (n, 2)
    """
    if not 0.0 <= heading_spread <= np.pi:
        raise ValueError(f"heading_spread must be in [0, pi], got {heading_spread!r}")
    if not 0.0 <= speed_spread < INITIAL_SPEED:
        raise ValueError(f"speed_spread must be in [0, {INITIAL_SPEED}), got {speed_spread!r}")
    return grid_flock(n, SPACING, np.random.default_rng(seed), heading_spread=heading_spread,
                      speed_spread=speed_spread, jitter=JITTER)


def scenario_config(scenario: Scenario | str, seed: int, *, quick: bool = True,
                    duration: float | None = None) -> FlockConfig:
    """The :class:`planner.FlockConfig` of one scenario and seed.

    Parameters
    ----------
    scenario : Scenario or str
        A scenario or its name in :data:`SCENARIOS`.
    seed : int
    quick : bool
        Use the ``--quick`` duration.
    duration : float, optional
        Override the simulated time (s).

    Returns
    -------
    FlockConfig
        ``k = K``, ``R``, ``D``, ``v_max = V_MAX``, ``u_max = U_MAX``, ``dt = DT``, the
        planner's defaults for the horizon (2 s), replanning period (0.5 s), event policy,
        sequential order, k-NN topology and slack weight, and :func:`initial_state`.
    """
    sc = SCENARIOS[scenario] if isinstance(scenario, str) else scenario
    p, v = initial_state(sc.n, seed, heading_spread=sc.heading_spread,
                         speed_spread=sc.speed_spread)
    return FlockConfig(n=sc.n, k=K, R=R, D=sc.D, v_max=V_MAX, u_max=U_MAX,
                       duration=sc.time(quick) if duration is None else duration, dt=DT,
                       seed=seed, initial=(p, v))


def make_controller(method: str, config: FlockConfig):
    """The controller of ``method`` for ``config`` (limits and radius from the scenario).

    Parameters
    ----------
    method : str
        One of :data:`METHODS`.
    config : FlockConfig

    Returns
    -------
    planner.HybridPlanner or planner.baselines.BaselineController
    """
    if method in PLANNERS:
        return HybridPlanner(config.params(),
                             terminal="centre-velocity" if method == "hybrid_cv" else "free")
    if method not in _BASELINES:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    return _BASELINES[method].from_config(config, **BASELINE_PARAMS[method])


class _TimedReactive:
    """A reactive controller that accumulates the time spent in it (and CBF relaxations)."""

    def __init__(self, inner):
        self.inner = inner
        self.wall = 0.0
        self.cpu = 0.0
        self.calls = 0
        self.relaxed = 0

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


class _TimedPlanner:
    """A planning controller that accumulates the time spent planning and the statuses."""

    def __init__(self, inner):
        self.inner = inner
        self.wall = 0.0
        self.cpu = 0.0
        self.calls = 0
        self.relaxed = 0
        self.statuses: Counter[str] = Counter()
        # the loop passes hints to a warm-starting controller (see planner.controllers)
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
    timed = _TimedPlanner(inner) if method in PLANNERS else _TimedReactive(inner)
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


def _environment() -> dict:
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
    env = _environment()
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
                "command": "python benchmarks/compare.py " + " ".join(sys.argv[1:])}
    return {"settings": settings, "environment": env, "cells": cells}


# ---------------------------------------------------------------------------------------
# tables
# ---------------------------------------------------------------------------------------
def _mean_sd(x: Sequence[float], fmt: str) -> str:
    a = np.asarray(x, dtype=float)
    if a.size == 1:
        return format(a[0], fmt)
    return f"{format(a.mean(), fmt)} ± {format(a.std(ddof=1), fmt)}"


COLUMNS: tuple[str, ...] = (
    "method", "seeds run", "energy / boid", "t(P >= 0.95) [s]", "final P", "final C",
    "min d / 2R", "collisions", "max g [m^2]", "min LCC", "controller [CPU ms]",
    "run [wall ms]")


def cell_row(cell: dict) -> list[str]:
    """One table row (strings, in the order of :data:`COLUMNS`) for a :func:`run_cell` result.

    Means ± sample standard deviations over the seeds that ran, except ``min d / 2R`` and
    ``min LCC`` (smallest over seeds and time), ``max g`` (largest) and ``collisions``
    (total, per seed in brackets).
    """
    runs = cell["runs"]
    ok = [r["summary"] for r in runs if r["status"] == "ok"]
    title = METHOD_TITLES.get(cell["method"], cell["method"])
    count = f"{len(ok)}/{len(runs)}"
    reasons = sorted({r["reason"].split(" (")[0] for r in runs if r["status"] != "ok"})
    if reasons:
        count += " (" + "; ".join(f"{'not run' if r.startswith('exceeded') else 'error'}: {r}"
                                  for r in reasons) + ")"
    if not ok:
        return [title, count] + ["—"] * (len(COLUMNS) - 2)
    n = ok[0]["n"]
    reached = [s["t_polarized"] for s in ok if s["t_polarized"] is not None]
    if not reached:
        t95 = f"not reached (> {ok[0]['duration']:g})"
    else:
        t95 = _mean_sd(reached, ".2f")
        if len(reached) < len(ok):
            t95 += f" ({len(reached)}/{len(ok)} reached)"
    cols = [s["collisions"] for s in ok]
    coll = str(sum(cols)) + (f" ({', '.join(map(str, cols))})" if len(cols) > 1 else "")
    return [
        title, count,
        _mean_sd([s["energy"] for s in ok], ".3g"),
        t95,
        _mean_sd([s["final_polarization"] for s in ok], ".3f"),
        _mean_sd([s["final_correlation"] for s in ok], ".3f"),
        f"{min(s['min_distance_ratio'] for s in ok):.3f}",
        coll,
        f"{max(s['max_g'] for s in ok):.3g}",
        f"{min(s['min_component'] for s in ok)}/{n}",
        _mean_sd([s["controller_ms"] for s in ok], ".3g"),
        _mean_sd([s["run_ms"] for s in ok], ".3g"),
    ]


def _table(rows: list[list[str]]) -> list[str]:
    out = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def _cells_of(results: dict, scenario: str) -> list[dict]:
    return [c for c in results["cells"] if c["scenario"] == scenario]


def _ok(cell: dict) -> list[dict]:
    return [r["summary"] for r in cell["runs"] if r["status"] == "ok"]


# ---------------------------------------------------------------------------------------
# findings, from the numbers
# ---------------------------------------------------------------------------------------
#: Constraint-driven methods and the rule-based ones they are compared with.
CONSTRAINT_DRIVEN: tuple[str, ...] = ("hybrid", "hybrid_cv", "cbf_qp")
RULE_BASED: tuple[str, ...] = ("reynolds", "olfati_saber")


def _t95(runs: list[dict]) -> float:
    vals = [x["t_polarized"] for x in runs]
    return np.inf if any(v is None for v in vals) else float(np.mean(vals))


#: (label, value of a cell's runs, "low" or "high" is better, format).
CRITERIA: tuple = (
    ("collisions", lambda r: sum(x["collisions"] for x in r), "low", "d"),
    ("smallest distance / 2R (capped at 1: any safe value ties)",
     lambda r: min(1.0, min(x["min_distance_ratio"] for x in r)), "high", ".3f"),
    ("largest task-constraint value g", lambda r: max(x["max_g"] for x in r), "low", ".3g"),
    ("energy per boid", lambda r: float(np.mean([x["energy"] for x in r])), "low", ".3g"),
    (f"time to P >= {POLARIZED}", _t95, "low", ".2f"),
    ("final polarization", lambda r: float(np.mean([x["final_polarization"] for x in r])),
     "high", ".3f"),
    ("controller cost", lambda r: float(np.mean([x["controller_ms"] for x in r])), "low",
     ".3g"),
)


def _best(by: dict, scenario: str, methods: Sequence[str], value, better: str):
    vals = {m: value(by[(scenario, m)]) for m in methods if by.get((scenario, m))}
    if not vals:
        return None
    pick = min if better == "low" else max
    m = pick(vals, key=vals.get)
    return m, vals[m]


def _fmt(x: float, fmt: str) -> str:
    if not np.isfinite(x):
        return "not reached in every seed"
    return format(int(x), "d") if fmt == "d" else format(x, fmt)


def _compare(by: dict, scenario: str, side_a: Sequence[str], side_b: Sequence[str]):
    """Per criterion: ``(label, outcome for side a, text)`` with outcome win/loss/tie."""
    out = []
    for label, value, better, fmt in CRITERIA:
        a = _best(by, scenario, side_a, value, better)
        b = _best(by, scenario, side_b, value, better)
        if a is None or b is None:
            continue
        fa, fb = _fmt(a[1], fmt), _fmt(b[1], fmt)
        if fa == fb:
            outcome = "tie"
        elif (a[1] < b[1]) == (better == "low"):
            outcome = "win"
        else:
            outcome = "loss"
        title_a = METHOD_TITLES.get(a[0], a[0])
        title_b = METHOD_TITLES.get(b[0], b[0])
        out.append((label, outcome, f"{label} ({title_a} {fa} vs {title_b} {fb})"))
    return out


def _findings(results: dict) -> list[str]:
    """Plain statements derived from the measured results (nothing here is typed in)."""
    lines: list[str] = []
    by = {(c["scenario"], c["method"]): _ok(c) for c in results["cells"]}
    scen = list(dict.fromkeys(c["scenario"] for c in results["cells"]))

    def title(m: str) -> str:
        return METHOD_TITLES.get(m, m)

    def scen_title(s: str) -> str:
        return SCENARIOS[s].title if s in SCENARIOS else s

    lines += ["Constraint-driven (the better of the hybrid planner and the CBF-QP, of those "
              "that ran: where the hybrid planner did not run, the CBF-QP alone) against "
              "rule-based (the better of Reynolds and Olfati-Saber), per scenario and "
              "criterion; the better method can differ from criterion to criterion. Times to "
              f"P >= {POLARIZED} are compared only when every seed reaches it.", ""]
    wins: dict[str, list[str]] = {}
    losses: dict[str, list[str]] = {}
    for s in scen:
        res = _compare(by, s, CONSTRAINT_DRIVEN, RULE_BASED)
        if not res:
            continue
        parts = []
        for outcome, word in (("win", "wins"), ("loss", "loses"), ("tie", "ties")):
            items = [text for _, o, text in res if o == outcome]
            if items:
                parts.append(f"{word} on " + "; ".join(items))
        for label, o, _ in res:
            if o == "win":
                wins.setdefault(label, []).append(scen_title(s))
            elif o == "loss":
                losses.setdefault(label, []).append(scen_title(s))
        lines.append(f"* {scen_title(s)}: " + "; ".join(parts) + ".")
    if wins or losses:
        lines += ["", "In short: constraint-driven flocking "
                  + ("wins on " + "; ".join(f"{k} ({', '.join(v)})" for k, v in wins.items())
                     if wins else "wins on nothing measured here")
                  + ", and "
                  + ("loses on " + "; ".join(f"{k} ({', '.join(v)})"
                                           for k, v in losses.items())
                     if losses else "loses on nothing measured here") + "."]
    for pm in PLANNERS:
        both = [s for s in scen if by.get((s, pm)) and by.get((s, "cbf_qp"))]
        if not both:
            continue
        lines += ["", f"The {METHOD_TITLES[pm]} against the reactive CBF-QP, where both "
                  "ran:", ""]
        for s in both:
            res = _compare(by, s, (pm,), ("cbf_qp",))
            parts = []
            for outcome, word in (("win", "better"), ("loss", "worse"), ("tie", "equal")):
                items = [text for _, o, text in res if o == outcome]
                if items:
                    parts.append(f"{word}: " + "; ".join(items))
            lines.append(f"* {scen_title(s)}: " + "; ".join(parts) + ".")
    lines += ["", "Safety in every run, per method:", ""]
    for m in dict.fromkeys(c["method"] for c in results["cells"]):
        ran = [s for s in scen if by.get((s, m))]
        if not ran:
            continue
        hits = {s: sum(x["collisions"] for x in by[(s, m)]) for s in ran}
        dmin = min(x["min_distance_ratio"] for s in ran for x in by[(s, m)])
        if sum(hits.values()) == 0:
            lines.append(f"* {title(m)}: no collision ({', '.join(map(scen_title, ran))}); "
                         f"smallest distance {dmin:.3f} x 2R.")
        else:
            worst = ", ".join(f"{scen_title(s)} {h}" for s, h in hits.items() if h)
            lines.append(f"* {title(m)}: collisions ({worst}); smallest distance "
                         f"{dmin:.3f} x 2R.")
    missing = [(c["scenario"], c["method"]) for c in results["cells"] if not _ok(c)]
    if missing:
        lines += ["", "Not run within the budget (no numbers for them above): " + ", ".join(
            f"{title(m)} on {scen_title(s)}" for s, m in missing) + "."]
    return lines


# ---------------------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------------------
_COLOURS = {"hybrid": "#d62728", "hybrid_cv": "#ff7f0e", "cbf_qp": "#1f77b4",
            "reynolds": "#2ca02c", "olfati_saber": "#9467bd"}


def write_figures(results: dict, folder: pathlib.Path) -> list[pathlib.Path]:
    """Write the benchmark figures into ``folder`` and return their paths.

    * ``benchmarks_energy_polarization.png`` -- energy per boid against the time to
      polarization >= 0.95, one marker per seed (open markers at the right edge: not
      reached within the run);
    * ``benchmarks_min_distance.png`` -- exact smallest pairwise distance / 2R in every
      sample interval, worst over the seeds;
    * ``benchmarks_polarization.png`` -- polarization over time, mean over the seeds;
    * ``benchmarks_task_constraint.png`` -- largest ``g_i`` over the boids at each sample,
      worst over the seeds (symmetric-log axis; ``<= 0``: the task constraint holds).
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    folder.mkdir(parents=True, exist_ok=True)
    scen = list(dict.fromkeys(c["scenario"] for c in results["cells"]))
    paths = []

    def grid(title: str):
        fig = Figure(figsize=(10, 7), layout="constrained")
        FigureCanvasAgg(fig)
        cols = 2 if len(scen) > 1 else 1
        rows = int(np.ceil(len(scen) / cols))
        axes = fig.subplots(rows, cols, squeeze=False).ravel()
        fig.suptitle(title)
        for ax in axes[len(scen):]:
            ax.set_visible(False)
        return fig, axes

    # energy vs time to polarization
    fig, axes = grid(f"Energy per boid vs time to polarization >= {POLARIZED}")
    for ax, s in zip(axes, scen, strict=False):
        span = None
        for cell in _cells_of(results, s):
            ok = _ok(cell)
            if not ok:
                continue
            span = ok[0]["duration"]
            colour = _COLOURS.get(cell["method"], "k")
            hit = [(x["t_polarized"], x["energy"]) for x in ok if x["t_polarized"] is not None]
            miss = [x["energy"] for x in ok if x["t_polarized"] is None]
            label = METHOD_TITLES.get(cell["method"], cell["method"])
            if hit:
                ax.scatter(*zip(*hit, strict=True), color=colour, label=label, s=30)
            if miss:
                ax.scatter([1.04 * span] * len(miss), miss, facecolors="none",
                           edgecolors=colour, s=40, label=None if hit else label)
        if span is not None:
            ax.axvline(span, color="0.6", ls="--", lw=0.8)
            ax.text(span, ax.get_ylim()[1], " not reached", va="top", ha="left",
                    fontsize=7, color="0.4")
            ax.set_xlim(0.0, 1.12 * span)
        ax.set_ylim(bottom=0.0)
        ax.set_title(SCENARIOS[s].title if s in SCENARIOS else s)
        ax.set_xlabel(f"time to polarization >= {POLARIZED} [s]")
        ax.set_ylabel("energy per boid, 1/2 ∫|u|² dt [m²/s³]")
        ax.legend(fontsize=8)
    path = folder / "benchmarks_energy_polarization.png"
    fig.savefig(path, dpi=90)
    paths.append(path)

    def series(title, key, reduce, level, ylabel, name, *, skip_first=False, ylim=None,
               symlog=False):
        """One panel per scenario: ``reduce`` over the seeds of series ``key`` against time."""
        fig, axes = grid(title)
        for ax, s in zip(axes, scen, strict=False):
            for cell in _cells_of(results, s):
                ok = [x for x in _ok(cell) if key in x["series"]]
                if not ok:
                    continue
                t = np.asarray(ok[0]["series"]["times"])
                y = reduce([x["series"][key] for x in ok], axis=0)
                ax.plot(t[1:] if skip_first else t, y, color=_COLOURS.get(cell["method"], "k"),
                        lw=1.0, label=METHOD_TITLES.get(cell["method"], cell["method"]))
            ax.axhline(level, color="k", lw=0.8, ls=":")
            if symlog:
                ax.set_yscale("symlog", linthresh=0.1)
            else:
                ax.set_ylim(*ylim)
            ax.set_title(SCENARIOS[s].title if s in SCENARIOS else s)
            ax.set_xlabel("time [s]")
            ax.set_ylabel(ylabel)
            ax.legend(fontsize=8)
        path = folder / name
        fig.savefig(path, dpi=90)
        paths.append(path)

    series("Exact smallest distance / 2R in each sample interval (worst seed)",
           "window_min_ratio", np.min, 1.0, "min distance / 2R", "benchmarks_min_distance.png",
           skip_first=True, ylim=(0.0, None))
    series("Polarization over time (mean over seeds)", "polarization", np.mean, POLARIZED,
           "polarization", "benchmarks_polarization.png", ylim=(0.0, 1.02))
    series("Largest task-constraint value max_i g_i(t) (worst seed)", "largest_g", np.max,
           0.0, "max g [m²] (symlog)", "benchmarks_task_constraint.png", symlog=True)
    return paths


# ---------------------------------------------------------------------------------------
# the document
# ---------------------------------------------------------------------------------------
def _params_text(method: str) -> str:
    if method == "hybrid_cv":
        return ("`planner.HybridPlanner(config.params(), terminal=\"centre-velocity\")`: as "
                "the hybrid planner, and every plan ends at the predicted centre's velocity "
                "(Problem 1 when that has no hard-feasible plan).")
    if method == "hybrid":
        return ("`planner.HybridPlanner(config.params())`: Problem 1 with the hard task "
                "constraint softened only when infeasible (slack weight alpha = 10), horizon "
                "2 s, replanning at most every 0.5 s and on events (neighbourhood switch, "
                "predicted violation against new plans), sequential colour-class order.")
    cls = _BASELINES[method]
    ctl = cls.from_config(scenario_config("default", 0, quick=True), **BASELINE_PARAMS[method])
    fields = [f.name for f in dataclasses.fields(ctl) if f.name not in cls.SCENARIO_FIELDS]
    vals = ", ".join(f"{name} = {getattr(ctl, name)!r}" for name in fields)
    return f"`{cls.__name__}.from_config(config, **{BASELINE_PARAMS[method]!r})`: {vals}."


_CITATIONS = {
    "hybrid": "the paper (`paper/beyond_reynolds.tex`), Problem 1; `planner.hybrid.plan`.",
    "hybrid_cv": "Problem 1 with the terminal velocity fixed to the predicted centre's, "
                 "the terminal position free (an extension of the paper, docs/flock.md); "
                 "`planner.HybridPlanner(..., terminal=\"centre-velocity\")`.",
    "reynolds": "C. W. Reynolds, \"Flocks, herds and schools: A distributed behavioral "
                "model\", SIGGRAPH '87 (separation, alignment, cohesion with prioritized "
                "acceleration allocation; k-NN neighbourhoods).",
    "olfati_saber": "R. Olfati-Saber, \"Flocking for multi-agent dynamic systems: "
                    "Algorithms and theory\", IEEE TAC 51(3), 2006, Algorithm 1 (alpha-lattice, "
                    "sigma-norm, bump functions), over k-NN neighbourhoods.",
    "cbf_qp": "G. Notomista and M. Egerstedt, ACC 2019; T. Ibuki et al., IEEE RA-L 5(2), "
              "2020; exponential CBFs (Nguyen and Sreenath, ACC 2016): per boid min |u|^2 "
              "subject to hard safety and speed barriers and a slack-relaxed aggregation "
              "barrier, solved exactly.",
}


def _runs(results: dict) -> list[dict]:
    """The runs behind ``results``: one, or several merged by :func:`merge_suites`."""
    return results.get("runs") or [{"settings": results["settings"],
                                     "environment": results["environment"],
                                     "cells": [(c["scenario"], c["method"])
                                               for c in results["cells"]]}]


def _run_lines(run: dict) -> list[str]:
    st, env = run["settings"], run["environment"]
    methods = sorted({m for _, m in run["cells"]})
    lines = [
        f"* Command: `{st['command'].strip()}` ({'quick' if st['quick'] else 'full'} mode), "
        f"{st['wall_s'] / 60:.1f} min wall; methods: "
        + ", ".join(METHOD_TITLES.get(m, m) for m in methods) + ".",
        f"  * Budgets: {st['budget']:g} s per scenario x method cell, "
        f"{st['large_budget']:g} s for the large flock.",
        f"  * Code: commit `{env['commit']}`"
        + (f", with uncommitted changes in {', '.join(f'`{m}`' for m in env['modified'])}"
           if env["modified"] else "")
        + ".",
    ]
    if env.get("load") and env.get("load_after"):
        lines.append(
            f"  * Machine: {env['cpus']} CPUs, load average {env['load'][0]:.1f} before and "
            f"{env['load_after'][0]:.1f} after the runs (shared with other work, so wall "
            "times are inflated and noisy; the controller column is CPU time); Python "
            f"{env['python']}, NumPy {env['numpy']}, SciPy {env['scipy']}; {env['date']}.")
    else:
        lines.append(f"  * Machine: {env['cpus']} CPUs; Python {env['python']}, NumPy "
                     f"{env['numpy']}, SciPy {env['scipy']}; {env['date']}.")
    return lines + [""]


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


def render_markdown(results: dict, speed: dict | None = None,
                    figures: Sequence[str] = ()) -> str:
    """``docs/benchmarks.md`` from the results of :func:`run_suite` (and the speed run)."""
    quick = results["settings"]["quick"]
    lines = [
        "# Baselines and benchmarks", "",
        "Generated by `benchmarks/compare.py`; do not edit by hand. Every number below was "
        "measured in the run(s) described under *This run* / *These runs*.", "",
        "## How to reproduce", "",
        "```",
        "python benchmarks/compare.py --quick --write-docs   # this page",
        "python benchmarks/compare.py --write-docs           # longer runs, 5 seeds",
        "python benchmarks/bench_baselines_planner.py --quick  # the planner-speed section "
        "alone",
        "```", "",
        "Each scenario x method cell has a wall-clock budget (`--budget`, `--budget-large` for "
        "the large flock); its seeds run in order, each in a child process that is stopped "
        "when the budget is spent. Seeds that did not finish are reported as *not run: "
        "exceeded budget*, never estimated.", "",
        "## This run" if len(_runs(results)) == 1 else "## These runs", "",
        *(line for run in _runs(results) for line in _run_lines(run)),
        "## Setting", "",
        "All methods run in the one loop `planner.simulate(config, controller=...)`: the "
        "hybrid planner as a planning controller (decentralised MPC, executed plans), the "
        "baselines as reactive controllers held constant over each step (exact zero-order "
        "hold, `planner.baselines.zoh_step`). Same initial states, same k-NN neighbourhoods "
        f"(k = {K}, sensed every step), same limits and the same metrics "
        "(`planner.metrics.compute_metrics`, exact along the executed polynomial motion).", "",
        f"* Boid radius R = {R} m; speed limit v_max = {V_MAX} m/s; control limit u_max = "
        f"{U_MAX} m/s²; step dt = {DT} s (sampling, sensing and zero-order hold).",
        f"* Initial state (`initial_state` in the script): square grid of spacing {SPACING} m "
        f"(4.5 R) with ±{JITTER:.0%} jitter per coordinate (every pair at least "
        f"{0.8 * SPACING:.2f} m apart), common heading uniform at random plus a uniform "
        "spread, seeded by the seed.",
        "",
        "| scenario | N | D [m] | simulated time [s] | seeds | description |",
        "|---|---|---|---|---|---|",
    ]
    for name in dict.fromkeys(c["scenario"] for c in results["cells"]):
        sc = SCENARIOS[name]
        cells = _cells_of(results, name)
        seeds = cells[0]["seeds"] if cells else list(sc.seed_list(quick))
        lines.append(f"| {sc.title} | {sc.n} | {sc.D:g} | {sc.time(quick):g} | "
                     f"{', '.join(map(str, seeds))} | {sc.description} |")
    lines += ["", "### Methods", ""]
    for m in dict.fromkeys(c["method"] for c in results["cells"]):
        lines.append(f"* **{METHOD_TITLES[m]}** — {_CITATIONS[m]} Parameters: "
                     f"{_params_text(m)}")
    lines += [
        "",
        "### Columns", "",
        "* *seeds run*: seeds that finished within the cell's budget, of those attempted.",
        "* *energy / boid*: mean over the boids of **1/2 ∫|u|² dt** (m²/s³), the convention of "
        "Problem 1 and of the flock metrics, integrated exactly from the executed motion. "
        "(The per-step energy of `zoh_step` is ∫|u|² dt, without the 1/2.)",
        f"* *t(P >= {POLARIZED})*: first sample at which the polarization "
        "|mean v_i/|v_i|| reaches 0.95 (mean over the seeds that reach it).",
        "* *final P*, *final C*: polarization and velocity correlation (Vásárhelyi et al. "
        "2018) at the end of the run.",
        "* *min d / 2R*: exact smallest pairwise distance over the whole run divided by 2R "
        "(smallest over the seeds); *collisions*: exact number of intervals on which a pair is "
        "closer than 2R (total over the seeds, per seed in brackets).",
        "* *max g*: largest task-constraint value g_i = |p_i - c_i|² - D² over boids and "
        "samples (m²; <= 0 means the task constraint held), largest over the seeds.",
        "* *min LCC*: smallest size of the largest connected component of the k-NN graph over "
        "time and seeds, of N.",
        "* *controller*: CPU milliseconds spent inside the controller (`plan` or `control` "
        "calls) per boid per simulated second; *run*: wall milliseconds of the whole "
        "`simulate` call (loop, controller and exact metrics) per boid per simulated second.",
        "* Means are ± the sample standard deviation over seeds.", "",
        "## Results", "",
    ]
    for name in dict.fromkeys(c["scenario"] for c in results["cells"]):
        sc = SCENARIOS[name]
        lines += [f"### {sc.title} (N = {sc.n}, D = {sc.D:g} m)", ""]
        lines += _table([cell_row(c) for c in _cells_of(results, name)])
        extra = []
        for c in _cells_of(results, name):
            ok = _ok(c)
            if c["method"] in PLANNERS and ok:
                st_counts: Counter[str] = Counter()
                for x in ok:
                    st_counts.update(x["plan_statuses"])
                extra.append(f"{c['method']} plan statuses: " + ", ".join(
                    f"{k} {v}" for k, v in sorted(st_counts.items())))
            if c["method"] == "cbf_qp" and ok:
                extra.append("CBF-QP boid-steps with relaxed (jointly infeasible) hard rows: "
                             + ", ".join(str(x["relaxed"]) for x in ok))
        if extra:
            lines += ["", "Notes: " + "; ".join(extra) + "."]
        lines.append("")
    if figures:
        lines += ["## Figures", ""]
        for f in figures:
            lines += [f"![{pathlib.Path(f).stem}]({f})", ""]
    if speed is not None:
        from bench_baselines_planner import render_speed

        lines += render_speed(speed)
    lines += ["## Where constraint-driven flocking wins and where it loses", "",
              "Derived from the tables above by the script.", ""]
    lines += _findings(results)
    lines += [
        "", "What the methods are built to do (independent of this run): the hybrid planner "
        "and the CBF-QP are the constraint-driven methods — they minimise control effort "
        "subject to safety (hard) and the task constraint g_i <= 0 (softened with a slack) "
        "and have no alignment or velocity-matching term, so polarization is not what they "
        "optimise (the centre-velocity variant of the hybrid planner adds one: every plan "
        "ends at the predicted centre's velocity); Reynolds and Olfati-Saber steer towards "
        "alignment and spacing directly and keep their distance only through separation / "
        "repulsion terms, with no guarantee. Safety of a planned method holds against the "
        "predictions it plans with: every plan is checked over its whole horizon before it "
        "is adopted; when no plan is safe over the whole horizon the planner returns a "
        "partial plan, safe over the longest first half, quarter or eighth of it that has "
        "one, and the boid plans again before that stretch ends; a boid already in contact "
        "is pushed apart (a separating plan); a plan reported infeasible (none of these) is "
        "not executed and the boid keeps its previous plan. "
        "Nothing guarantees that a later plan exists (Problem 1 has no terminal set; "
        "docs/flock.md, known problems). The CBF-QP solves one small QP per boid per "
        "step; the hybrid planner plans a whole horizon per replan with exact constraint "
        "checks, which is where its compute cost comes from.", ""]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------------------------------
# command line
# ---------------------------------------------------------------------------------------
def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point (see the module docstring)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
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
            from bench_baselines_planner import run_speed

            speed = run_speed(quick=args.quick, log=log)
        if args.json is not None:
            args.json.write_text(json.dumps({"suite": results, "speed": speed}))
    for name in dict.fromkeys(c["scenario"] for c in results["cells"]):
        print(f"\n{SCENARIOS[name].title}")
        for line in _table([cell_row(c) for c in _cells_of(results, name)]):
            print(line)
    if args.write_docs:
        docs = ROOT / "docs"
        paths = write_figures(results, docs / "figures")
        text = render_markdown(results, speed, [str(p.relative_to(docs)) for p in paths])
        (docs / "benchmarks.md").write_text(text)
        print(f"\nwrote {docs / 'benchmarks.md'} and {len(paths)} figures")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
