"""What a flock's touch-set replan costs at least, against the flock's speed target.

The default flock (``FlockConfig.default()``, ``--n`` boids for ``--duration`` simulated
seconds, seed ``--seed``) is run once with every controller call recorded. Each call whose
plan is a touch-set plan (the replans that bend round the task circle or a neighbour) is
then planned again three ways, CPU time, in this one run:

* **as flown** -- :class:`planner.HybridPlanner` as the flock runs it (warm-started with the
  call's hint, no drop search): the search for the touch points and their checks;
* **from its own points** -- the exchange iteration started from the final plan's own touch
  points and pass sides (:func:`planner.touchset.plan_touch_set` with ``sides=False``): the
  search if the warm start guessed the active set exactly;
* **one solve + check** -- :func:`planner.hybrid.prepare` and
  :func:`planner.touchset.solve_points` on those points: the problem built, one finite
  problem solved and its plan checked exactly once. No planner built on this solver and
  this exact check can do less for a plan.

The Gram-matrix cache is cleared before every timed call (replans of a real flock never
repeat one another's point times exactly). The other calls (coast, terminal touch, tracking
arcs) are timed as flown. From the recorded calls per boid and simulated second, the
script projects ``N = 1000`` over 30 simulated seconds at each level, in one process and
on two cores at best (half), against the 60 s target; it also times the direct transcription
(:mod:`verification.oracle`, as :mod:`benchmarks.bench_planner` does) on a sample of the touch-set
calls, against the planner as flown and against the floor. It writes ``docs/plan_floor.md``.

Usage::

    python -m benchmarks.plan_floor [--n 100] [--duration 2] [--seed 0] [--oracle-cases 20]
        [--grid 40]
"""

from __future__ import annotations

import dataclasses
import pathlib

import numpy as np

from benchmarks._common import DOCS, cpu_time, machine_line, parser, record_flock
from benchmarks.replan_gap import keep_call, transcription  # the same recording and oracle
from planner import touch
from planner.controllers import HybridPlanner
from planner.drop_search import seed_normals
from planner.flock import FlockConfig
from planner.hybrid import prepare
from planner.touchset import plan_touch_set, solve_points

__all__ = ["TARGET_N", "TARGET_SECONDS", "TARGET_WALL", "CORES", "measure", "oracle_ratios",
           "report", "main"]

TARGET_N, TARGET_SECONDS, TARGET_WALL, CORES = 1000, 30.0, 60.0, 2


def _cpu(f):
    touch._gram.cache_clear()
    return cpu_time(f)


def measure(params, call) -> dict:
    """The three timings of one recorded touch-set call (or the one of another call)."""
    p0, v0, kw, structure, _ = call
    ctl = HybridPlanner(params)
    flown, t_flown = _cpu(lambda: ctl.plan(p0, v0, **kw))
    row = {"touch": structure.startswith("touch-set"), "flown": t_flown,
           "energy": flown.energy, "first": not kw.get("hint") and kw["t0"] == 0.0}
    if not row["touch"]:
        return row
    cold = {k: v for k, v in kw.items() if k != "hint"}
    pts = tuple(flown.touch_points)

    def own():
        problem = prepare(p0, v0, params=params, **cold)
        return plan_touch_set(problem, pts, normals=seed_normals(pts), sides=False)

    def once():
        return solve_points(prepare(p0, v0, params=params, **cold), pts)

    ts_own, row["own"] = _cpu(own)
    ts_once, row["once"] = _cpu(once)
    row.update(points=len(pts), safety=sum(p.kind == "safety" for p in pts),
               own_ok=ts_own.feasible, once_ok=ts_once.feasible,
               own_gap=ts_own.energy / flown.energy - 1.0 if flown.energy > 0 else 0.0)
    return row


def oracle_ratios(params, calls, rows, args) -> list:
    """``(oracle, flown, once)`` CPU seconds on a seeded sample of the touch-set calls: the
    direct transcription (:mod:`verification.oracle`, ``--grid`` intervals, the task and every
    neighbour's safety at the nodes, from the coast) of the same problem."""
    idx = [i for i, r in enumerate(rows) if r["touch"]]
    rng = np.random.default_rng(args.seed)
    pick = sorted(rng.choice(len(idx), size=min(args.oracle_cases, len(idx)), replace=False))
    out = []
    for k in pick:
        i = idx[k]
        p0, v0, kw, _, _ = calls[i]
        _, t = _cpu(lambda p0=p0, v0=v0, kw=kw: transcription(params, p0, v0, kw, args.grid))
        out.append((t, rows[i]["flown"], rows[i]["once"]))
    return out


def report(rows: list, args, wall: float, ratios: list) -> str:
    touch_rows = [r for r in rows if r["touch"]]
    other = np.array([r["flown"] for r in rows if not r["touch"]])
    first = [r for r in rows if r["first"]]
    later = [r for r in rows if not r["first"]]
    share = len(touch_rows) / len(rows)
    rate = len(later) / (args.n * args.duration)
    calls = TARGET_N + rate * TARGET_N * TARGET_SECONDS
    levels = [("as flown", "flown"), ("from its own points", "own"),
              ("one solve + check", "once")]
    lines = [
        "# What a touch-set replan costs at least",
        "",
        "Generated by `python -m benchmarks.plan_floor"
        f" --n {args.n} --duration {args.duration:g} --seed {args.seed}`"
        f" ({machine_line()} at the end;"
        f" the recording run took {wall:.0f} s wall). CPU times.",
        "",
        f"The default flock, N = {args.n} over {args.duration:g} s, made {len(rows)} controller"
        f" calls: {len(first)} first plans at t = 0 (no warm start) and {len(later)} replans"
        f" ({rate:.2f} per boid and simulated second). {len(touch_rows)} of the calls"
        f" ({100 * share:.0f} %) are touch-set plans. Each of those is planned again: as"
        " flown (warm start from the call's hint, no drop search), by the exchange started"
        " from the plan's own final touch points and sides (a perfect warm start), and by"
        " one solve of those points and one exact check (`planner.touchset.solve_points`,"
        " with the problem built by `planner.hybrid.prepare`): the least any planner on"
        " this solver and this check does per plan.",
        "",
        "| touch-set plan | plans | median [ms] | mean [ms] | 90 % [ms] | max [ms] |",
        "|---|---|---|---|---|---|",
    ]

    def line(name, x):
        x = 1e3 * np.asarray(x)
        return (f"| {name} | {x.size} | {np.median(x):.2f} | {x.mean():.2f} |"
                f" {np.quantile(x, 0.9):.2f} | {x.max():.1f} |")

    for name, key in levels:
        lines.append(line(name, [r[key] for r in touch_rows]))
    lines += [line("as flown, replans only (t > 0)",
                   [r["flown"] for r in touch_rows if not r["first"]]),
              line("(other calls as flown: coast, terminal touch, tracking arcs, slack)",
                   other), ""]
    own_ok = np.mean([r["own_ok"] for r in touch_rows])
    once_ok = np.mean([r["once_ok"] for r in touch_rows])
    gaps = np.array([r["own_gap"] for r in touch_rows])
    lines += [
        f"From its own points the exchange ends feasible in {100 * own_ok:.0f} % of the"
        f" plans, within 1e-6 of the flown energy in {100 * np.mean(np.abs(gaps) <= 1e-6):.0f} %"
        " (it relinearises the half-spaces and refines the points again); the points"
        f" alone give a feasible plan in {100 * once_ok:.0f} %"
        + ("" if once_ok == 1.0 else " (a control-limited plan's knots are not among its"
           " touch points, and some plans need the exchange's last moves)")
        + f". Median {np.median([r['points'] for r in touch_rows]):.0f} touch points per"
        " plan.",
        "",
        f"## Against the direct transcription ({len(ratios)} of the touch-set plans)",
        "",
        f"`verification.oracle` on {args.grid} intervals (the task and every neighbour's"
        " safety at the nodes, SLSQP, from the coast), on a seeded sample of the touch-set"
        f" calls: median {1e3 * np.median([o for o, _, _ in ratios]):.1f} ms. Per plan, the"
        " ratio oracle / planner has a median of"
        f" {np.median([o / f for o, f, _ in ratios]):.2f} as flown and"
        f" {np.median([o / c for o, _, c in ratios]):.2f} for one solve + check (largest"
        f" {max(o / c for o, _, c in ratios):.1f}).",
        "",
        f"## N = {TARGET_N} over {TARGET_SECONDS:g} s at each level",
        "",
        f"N = {TARGET_N} over {TARGET_SECONDS:g} s makes about {calls:,.0f} calls: {TARGET_N}"
        f" first plans and {rate:.2f} replans per boid and second. With each kind of call"
        " costing what it cost here (touch-set plans at the level of the row, the other"
        " calls as flown), the planner alone (nothing else of the loop) takes:",
        "",
        "| touch-set plans at | touch-set plans [s] | other calls, as flown [s] |"
        f" planner, one process [s] | on {CORES} cores, perfectly parallel [s] | target [s] |",
        "|---|---|---|---|---|---|",
    ]

    def projected(cost) -> float:
        """Seconds of N = TARGET_N over TARGET_SECONDS with ``cost(row)`` per call."""
        return (TARGET_N * np.mean([cost(r) for r in first]) +
                (calls - TARGET_N) * np.mean([cost(r) for r in later]))

    def touch_part(key):
        return projected(lambda r: r[key] if r["touch"] else 0.0)

    ot = projected(lambda r: 0.0 if r["touch"] else r["flown"])
    for name, key in levels:
        ts = touch_part(key)
        lines.append(f"| {name} | {ts:,.0f} | {ot:,.0f} | {ts + ot:,.0f} |"
                     f" {(ts + ot) / CORES:,.0f} | {TARGET_WALL:g} |")
    lines += [
        "",
        "A projection: the replans per boid and second, the share of touch-set plans and"
        " the cost of each kind of call are those of this run. The touch-set column of the"
        " last row is a floor, not a plan: it solves each touch-set plan's final point set"
        " once, with no search, so any planner built on this finite-problem solver and this"
        f" exact check spends at least that long on them ({touch_part('once'):,.0f} s in one"
        f" process, {touch_part('once') / CORES:,.0f} s on {CORES} cores) before its other"
        " calls and the rest of the loop.",
        "",
    ]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = parser(__doc__, n=100, duration=2.0, seed=0, oracle_cases=20, grid=40,
                out=str(DOCS / "plan_floor.md"))
    args = ap.parse_args(argv)
    cfg = dataclasses.replace(FlockConfig.default(), n=args.n, duration=args.duration,
                              seed=args.seed)
    rec, _, wall = record_flock(cfg, keep_call)
    params = cfg.params()
    rows = [measure(params, c) for c in rec.calls]
    ratios = oracle_ratios(params, rec.calls, rows, args)
    text = report(rows, args, wall, ratios)
    pathlib.Path(args.out).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
