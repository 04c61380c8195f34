"""Flock simulation wall time per simulated second as the flock grows.

For N = 10, 100, 1000 (and 10000 with ``--big``) this runs :func:`planner.simulate` on the
default scenario with ``n = N`` (k, R, D, horizon, replanning and initial spreads of
``FlockConfig.default()``) for a short simulated time and reports, per simulated second,

* ``wall`` and ``cpu``: the whole :func:`planner.simulate` call;
* ``planner``: CPU time inside the planning controller (:func:`planner.plan`);
* ``metrics``: CPU time of :func:`planner.metrics.compute_metrics` on the result (exact
  collisions along the motion, energies; measured by running it once more on the result);
* ``loop``: the rest (sensing, predictions, centres, event checks, bookkeeping).

Four set-ups are measured: the hybrid planner (the real thing, its replans
warm-started from the boid's previous plan), the same planner without the warm start
(``planner-cold``, at N = 10 and 100, for the ratio), the planner with the batches'
first plans made in 2 worker processes (``planner-parallel``, ``FlockConfig.workers``;
wall and CPU with the workers' only, the plans are timed in the workers, and its "plans"
column counts replans, not controller calls), and ``align``, a
stand-in that costs almost nothing (one cubic to the predicted centre's velocity), so that
the loop's own growth is visible at sizes the planner cannot reach. The growth exponent is
the least-squares slope of log(time per simulated second) against log N, and the table
ends with the projection of N = 1000 over 30 simulated seconds against the 60 s target.
Usage::

    python -m benchmarks.bench_flock            # N = 10, 100, 1000
    python -m benchmarks.bench_flock --quick    # shorter runs, N = 1000 only for align
    python -m benchmarks.bench_flock --big      # also N = 10000 (align always, planner too)
"""

from __future__ import annotations

import dataclasses
import resource
import time
from dataclasses import dataclass

import numpy as np

from benchmarks._common import TimedPlanner, machine_line, markdown_table, parser
from planner.flock import FlockConfig, HybridPlanner, simulate
from planner.metrics import compute_metrics
from primitives import Cubic, Trajectory

__all__ = ["TARGET_N", "TARGET_SECONDS", "TARGET_WALL", "WORKERS", "Align", "measure", "slope",
           "report", "main"]

TARGET_N = 1000
TARGET_SECONDS = 30.0
TARGET_WALL = 60.0
#: Worker processes of the parallel rows (the machine's cores).
WORKERS = 2


@dataclass
class _Plan:
    trajectory: Trajectory
    status: str = "optimal"
    slack_cost: float = 0.0
    message: str = ""


class Align:
    """A near-free planning controller: a cubic that ends at the predicted centre's velocity
    (no constraints checked), so the loop around it is what gets measured."""

    def plan(self, p0, v0, *, t0, centre, neighbours, horizon):
        t1 = t0 + horizon
        vc = centre.velocity(t1)
        arc = Cubic.between(t0, p0, v0, t1, p0 + 0.5 * horizon * (v0 + vc), vc)
        return _Plan(Trajectory([arc]))


def _children_cpu() -> float:
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def measure(n: int, duration: float, kind: str) -> dict:
    """One timed run of the default scenario with ``n`` boids."""
    workers = WORKERS if kind == "planner-parallel" else 1
    cfg = dataclasses.replace(FlockConfig.default(), n=n, duration=duration, workers=workers)
    if kind == "align":
        inner = Align()
    else:
        inner = HybridPlanner(cfg.params(), warm_start=kind != "planner-cold")
    ctl = TimedPlanner(inner)
    wall0, cpu0, kids0 = time.perf_counter(), time.process_time(), _children_cpu()
    res = simulate(cfg, controller=ctl)
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0 + _children_cpu() - kids0
    start = time.process_time()
    compute_metrics(res.times, res.positions, res.velocities, res.neighbours, R=cfg.R,
                    D=cfg.D, motions=res.motions())
    metrics = time.process_time() - start
    per = 1.0 / duration
    loop = max(cpu - ctl.cpu - metrics, 0.0)
    calls = ctl.calls
    if workers > 1:
        # the plans were made (and timed) in the worker processes: only wall and CPU (with
        # the workers') are known here, and the replans stand for the calls
        loop, calls, ctl.cpu = np.nan, len(res.events_of("replan")), np.nan
    return {"kind": kind, "n": n, "duration": duration, "calls": calls,
            "wall": wall * per, "cpu": cpu * per, "planner": ctl.cpu * per,
            "metrics": metrics * per, "loop": loop * per,
            "loop_per_call_ms": 1e3 * loop / max(calls, 1),
            "collisions": res.metrics["collisions"],
            "energy": float(np.mean(res.metrics["energy_per_boid"]))}


def slope(rows: list[dict], key: str) -> float:
    """Least-squares slope of log(rows[key]) against log(n)."""
    x = np.log([r["n"] for r in rows])
    y = np.log([max(r[key], 1e-12) for r in rows])
    return float(np.polyfit(x, y, 1)[0]) if len(rows) > 1 else float("nan")


def report(rows: list[dict]) -> str:
    def g(x: float) -> str:
        return "n/a" if np.isnan(x) else f"{x:.3g}"

    lines = markdown_table(
        ("controller", "N", "simulated s", "plans", "wall/sim-s", "cpu/sim-s", "planner",
         "loop", "metrics", "loop per plan (ms)", "collisions"),
        ([r["kind"], r["n"], f"{r['duration']:g}", r["calls"], g(r["wall"]), g(r["cpu"]),
          g(r["planner"]), g(r["loop"]), g(r["metrics"]), g(r["loop_per_call_ms"]),
          r["collisions"]] for r in rows))
    lines.append("")
    def partner(r: dict, kind: str) -> dict | None:
        """The row of ``kind`` measured on the same size and simulated time as ``r``."""
        same = [c for c in rows if c["kind"] == kind and c["n"] == r["n"]
                and c["duration"] == r["duration"]]
        return same[0] if same else None

    for r in (r for r in rows if r["kind"] == "planner"):
        c = partner(r, "planner-cold")
        if c is not None:
            lines.append(f"warm start at N = {r['n']}: planner CPU per simulated s "
                         f"{c['planner']:.3g} s cold / {r['planner']:.3g} s warm = "
                         f"{c['planner'] / max(r['planner'], 1e-12):.2f}x; energy per boid "
                         f"{c['energy']:.3g} cold, {r['energy']:.3g} warm")
        c = partner(r, "planner-parallel")
        if c is not None:
            lines.append(f"{WORKERS} workers at N = {r['n']}: wall per simulated s "
                         f"{r['wall']:.3g} s in one process / {c['wall']:.3g} s = "
                         f"{r['wall'] / max(c['wall'], 1e-12):.2f}x (the same run: "
                         f"{r['collisions']} / {c['collisions']} collisions, energy per boid "
                         f"{r['energy']:.4g} / {c['energy']:.4g})")
    for kind in ("planner", "align"):
        sub = [r for r in rows if r["kind"] == kind]
        if len(sub) > 1:
            parts = ", ".join(f"{k} {slope(sub, k):.2f}" for k in
                              ("wall", "cpu", "planner", "loop", "metrics"))
            lines.append(f"growth exponent (log-log slope over N = "
                         f"{', '.join(str(r['n']) for r in sub)}), {kind}: {parts}")
    for kind in ("planner", "planner-parallel"):
        sub = [r for r in rows if r["kind"] == kind]
        if not sub:
            continue
        big = [r for r in sub if r["n"] == TARGET_N]
        if big:
            proj, how = big[0]["wall"] * TARGET_SECONDS, "measured at N = 1000"
        elif len(sub) > 1:
            r = max(sub, key=lambda r: r["n"])
            proj = r["wall"] * (TARGET_N / r["n"]) ** slope(sub, "wall") * TARGET_SECONDS
            how = f"extrapolated from N = {r['n']} with the wall-time exponent"
        else:
            continue
        verdict = "meets" if proj < TARGET_WALL else "misses"
        lines.append(f"projection ({kind}): N = {TARGET_N} over {TARGET_SECONDS:g} simulated "
                     f"s takes about {proj:.3g} s of wall time ({how}); {verdict} the "
                     f"{TARGET_WALL:g} s target")
    lines.append(f"machine: {machine_line()} at the end")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = parser(__doc__)
    ap.add_argument("--quick", action="store_true", help="shorter runs; the planner "
                    "only up to N = 100")
    ap.add_argument("--big", action="store_true", help="also N = 10000")
    args = ap.parse_args(argv)
    # simulated seconds per size: long enough for several replanning rounds
    # (the first round of plans has no previous plans to warm-start from, so the warm start
    # shows best over several rounds; "planner-cold" is the same planner without it)
    if args.quick:
        plan_sizes = {10: 2.0, 100: 1.0}
        cold_sizes = {10: 2.0, 100: 1.0}
        parallel_sizes = {100: 1.0}
        align_sizes = {10: 2.0, 100: 1.0, 1000: 0.5}
    else:
        plan_sizes = {10: 4.0, 100: 2.0, 1000: 2.0}
        cold_sizes = {10: 4.0, 100: 2.0}
        parallel_sizes = {100: 2.0, 1000: 2.0}
        align_sizes = {10: 4.0, 100: 2.0, 1000: 2.0}
    if args.big:
        plan_sizes[10000] = 0.5
        align_sizes[10000] = 1.0
    measure(10, 0.5, "planner")  # warm up: one-off kernel generation and imports
    rows = []
    for kind, sizes in (("planner", plan_sizes), ("planner-cold", cold_sizes),
                        ("planner-parallel", parallel_sizes), ("align", align_sizes)):
        for n, duration in sizes.items():
            rows.append(measure(n, duration, kind))
            r = rows[-1]
            print(f"{kind} N={n}: {r['wall']:.3g} s wall per simulated s "
                  f"({r['calls']} plans)", flush=True)
    print()
    print(report(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
