"""A fingerprint of what the planner and the flock compute, to show a refactor changes nothing.

Two workloads, both deterministic:

* the single-boid cases of :mod:`benchmarks.bench_planner` (``--cases`` of them, seed
  ``--seed``): one :func:`planner.plan` call each, against six neighbours with cubic plans
  and their mean as the centre;
* a default flock (``FlockConfig.default()`` with ``--n`` boids for ``--duration`` simulated
  seconds, seed ``--seed``), every controller call recorded, and its event log.

Each plan is reduced to its status, its arc kinds and its energy rounded to ``1e-12``
(relative to one joule: ``round(energy, 12)``); the flock adds each event's time, boid and
kind. The script prints one SHA-256 per workload and, with ``--check FILE``, compares them
with a recorded JSON file (exit status 1 on a difference, with the first differing row);
``--record FILE`` writes that file.

Usage::

    python -m benchmarks.behaviour_hash [--cases 200] [--n 30] [--duration 2] [--seed 0]
        [--record FILE | --check FILE]
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import pathlib

import numpy as np

from benchmarks._common import parser, record_flock
from benchmarks.bench_planner import D, R, T, make_case
from planner import FlockConfig, HybridPlanner, Params, plan

__all__ = ["planner_rows", "flock_rows", "digest", "main"]


def _row(result) -> list:
    kinds = list(getattr(result, "kinds", ()) or ())
    energy = float(getattr(result, "energy", np.nan))
    return [str(result.status), kinds, round(energy, 12)]


def planner_rows(cases: int, seed: int) -> list:
    """One row per ``bench_planner.py`` case."""
    rng = np.random.default_rng(seed)
    params = Params(R=R, D=D, horizon=T)
    rows = []
    for _ in range(cases):
        p0, v0, centre, nbs = make_case(rng)
        rows.append(_row(plan(p0, v0, t0=0.0, centre=centre, params=params, neighbours=nbs)))
    return rows


def flock_rows(n: int, duration: float, seed: int) -> list:
    """One row per controller call of a default flock, then one per event."""
    config = dataclasses.replace(FlockConfig.default(), n=n, duration=duration, seed=seed)
    ctl = HybridPlanner(config.params(), terminal=config.terminal,
                        warm_start=config.warm_start, local_search=config.local_search)
    rec, result, _ = record_flock(
        config, lambda p0, v0, kw, out: [round(float(kw["t0"]), 12)] + _row(out), ctl)
    events = [[round(float(e.time), 12), int(e.boid), str(e.kind)] for e in result.events]
    return rec.calls + [["event"] + e for e in events]


def digest(rows: list) -> str:
    return hashlib.sha256(json.dumps(rows, sort_keys=True).encode()).hexdigest()


def compare(old: list, new: list, rtol: float = 1e-9) -> str:
    """How two row lists differ: rows equal, equal but for energies within ``rtol``
    (relative), and the others by kind, up to the first row where the call sequences part
    (a flock whose plans differ makes other calls after that)."""
    same = close = lower = higher = other = 0
    first = None
    for i, (a, b) in enumerate(zip(old, new, strict=False)):
        if a == b:
            same += 1
            continue
        if first is None:
            first = i
        if a[:-1] != b[:-1] or not isinstance(a[-1], float):
            other += 1
            if a[:1] != b[:1] or a[0] == "event":  # the sequences part here
                break
            continue
        if abs(a[-1] - b[-1]) <= rtol * max(1.0, abs(a[-1])):
            close += 1
        elif b[-1] < a[-1]:
            lower += 1
        else:
            higher += 1
    text = (f"{len(old)} rows recorded, {len(new)} now; compared up to row {i}: {same} equal, "
            f"{close} with energies within {rtol:g}, {lower} lower, {higher} higher, {other} "
            f"with another status or structure")
    if first is not None:
        text += f"; first difference at row {first}: {old[first]} -> {new[first]}"
    return text


def main(argv=None) -> int:
    ap = parser(__doc__, cases=200, n=30, duration=2.0, seed=0)
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--record", type=pathlib.Path)
    group.add_argument("--check", type=pathlib.Path)
    args = ap.parse_args(argv)

    found = {"planner": planner_rows(args.cases, args.seed),
             "flock": flock_rows(args.n, args.duration, args.seed)}
    for name, rows in found.items():
        print(f"{name}: {len(rows)} rows, sha256 {digest(rows)}")
    if args.record is not None:
        data = {"args": {"cases": args.cases, "n": args.n, "duration": args.duration,
                         "seed": args.seed},
                "digests": {k: digest(v) for k, v in found.items()}, "rows": found}
        args.record.write_text(json.dumps(data, indent=0) + "\n")
        print(f"recorded {args.record}")
    if args.check is not None:
        ref = json.loads(args.check.read_text())
        status = 0
        for name, rows in found.items():
            if digest(rows) == ref["digests"][name]:
                print(f"{name}: same as recorded")
                continue
            status = 1
            print(f"{name}: DIFFERS from the record; {compare(ref['rows'][name], rows)}")
        return status
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
