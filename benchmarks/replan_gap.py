"""Optimality of the flock's hardest replans: the planner against the direct transcription.

``python -m benchmarks.optimality_gap`` measures the gap on single-boid problems without
neighbours, where Problem 1 is convex. With neighbours the safety constraint makes it
non-convex and the planner's touch-set search a local one. This script measures the gap
where that matters: it runs the default flock (``FlockConfig.default()``, ``--n`` boids for
``--duration`` simulated seconds, seed ``--seed``), records every controller call, keeps
the calls whose plan is a touch-set plan with a safety point (the replans that pass close
to a neighbour), and takes a seeded random sample of ``--cases`` of them (not filtered
further). Each is planned again

* as the flock plans it (warm-started with the call's hint, no local search),
* the same with the drop search (:mod:`planner.drop_search`, ``local_search=True``),

and solved by :mod:`verification.oracle` (piecewise-linear control on ``--grid`` intervals,
the task and every neighbour's safety constraint at the nodes, SLSQP) from two starts, the
coast and the better plan's control, keeping the cheaper successful one: a local optimum
too, so a negative gap means the planner found the better one, and the node constraints
let the transcription cut a little into a disc between nodes, which biases it low. The
script writes ``docs/replan_optimality.md``: the distribution of ``E_plan / E_oracle - 1``
for both planners, overall and by how the transcription's optimum meets the discs
(:func:`verification.oracle.safety_contact_kind`: a touch, a fixed contact arc, or an arc
that slides round a disc), the cases above 1 % with the drop search solved again on 2x and
4x the grid (the transcription's node constraints bias it low), the planner CPU time of
both, and the worst cases.

Usage::

    python -m benchmarks.replan_gap [--n 100] [--duration 2] [--cases 60] [--grid 60]
"""

from __future__ import annotations

import dataclasses
import pathlib

import numpy as np

from benchmarks._common import DOCS, cpu_time, parser, record_flock
from planner.controllers import HybridPlanner
from planner.flock import FlockConfig
from verification import oracle

__all__ = ["keep_call", "transcription", "run_case", "report", "main"]


def keep_call(p0, v0, kw, out) -> tuple:
    """What is kept of a recorded call: ``(p0, v0, kw, structure, has a safety point)``."""
    safety = any(p.kind == "safety" for p in out.touch_points)
    return (np.array(p0), np.array(v0), kw, out.structure, safety)


def transcription(params, p0, v0, kw, grid: int, start=None):
    """The oracle on ``grid`` intervals of the call ``kw`` (from the control of the plan
    ``start``, or the coast), and the neighbour positions at its nodes."""
    t0, H = kw["t0"], kw["horizon"]
    times = t0 + np.linspace(0.0, H, grid + 1)
    nbs = np.stack([n.position(times) for n in kw["neighbours"]])
    o = oracle.solve(p0, v0, H, kw["centre"].position(times), D=params.D, R=params.R,
                     neighbours=nbs, t0=t0,
                     initial=None if start is None else start.trajectory.control(times))
    return o, nbs


def run_case(params, p0, v0, kw, grid: int) -> dict:
    flock = HybridPlanner(params)
    local = HybridPlanner(params, local_search=True)
    a, ta = cpu_time(lambda: flock.plan(p0, v0, **kw))
    b, tb = cpu_time(lambda: local.plan(p0, v0, **kw))
    t0 = kw["t0"]
    cheaper = min((a, b), key=lambda x: x.energy)
    best = None
    for start in (None, cheaper):
        o, nbs = transcription(params, p0, v0, kw, grid, start)
        if o.success and (best is None or o.energy < best.energy):
            best = o
    contact = None if best is None else oracle.safety_contact_kind(best, nbs, params.R)
    finer = {}
    if best is not None and b.energy > 1.01 * best.energy:
        # Above 1 % with the drop search: solve on finer grids too (from the plan), to
        # tell the planner's gap from the transcription's node constraints.
        for m in (2 * grid, 4 * grid):
            o, _ = transcription(params, p0, v0, kw, m, cheaper)
            finer[m] = o.energy if o.success else None
    return {"flock": a.energy, "local": b.energy, "t_flock": ta, "t_local": tb,
            "status": (a.status, b.status), "oracle": None if best is None else best.energy,
            "contact": contact, "finer": finer,
            "t0": t0, "neighbours": len(kw["neighbours"]), "hint": bool(kw.get("hint"))}


def _q(x: np.ndarray) -> str:
    qs = np.quantile(x, [0.5, 0.9, 1.0]) if x.size else [np.nan] * 3
    return " | ".join(f"{100 * v:+.2f}%" for v in qs)


def report(rows: list, args, n_calls: int, n_safety: int, wall: float) -> str:
    ok = [r for r in rows if r["oracle"] is not None and r["oracle"] > 1e-9]
    o = np.array([r["oracle"] for r in ok])
    gaps = {k: np.array([r[k] for r in ok]) / o - 1.0 for k in ("flock", "local")}
    t = {k: np.array([r["t_" + k] for r in rows]) for k in ("flock", "local")}
    out = [
        "# Optimality of the flock's hardest replans",
        "",
        f"Generated by `python -m benchmarks.replan_gap` (`--n {args.n} --duration {args.duration} "
        f"--cases {args.cases} --grid {args.grid} --seed {args.seed}`); do not edit by hand.",
        "",
        f"The default flock with n = {args.n} ran {args.duration} simulated seconds "
        f"({wall:.0f} s): {n_calls} controller calls, {n_safety} of them ending in a "
        f"touch-set plan with a safety point. A seeded random sample of {len(rows)} of "
        "those is planned again as the flock plans it (warm-started with the call's hint, "
        "no local search) and with the drop search (`local_search=True`, "
        "`planner/drop_search.py`), and solved by the direct transcription of "
        f"`verification/oracle.py` on {args.grid} intervals from two starts (the coast and "
        "the better plan), keeping the cheaper successful one. With neighbours both are "
        "local searches: a negative gap means the planner found the better optimum; the "
        "transcription's node constraints bias it a little low.",
        "",
        f"The transcription succeeded on {len(ok)} of {len(rows)} cases.",
        "",
        "## Relative gap `E_plan / E_oracle - 1`",
        "",
        "| planner | median | 90% | max | within 1% | above +10% | above 2x | below -1% |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for k, name in (("flock", "as in the flock"), ("local", "with the drop search")):
        g = gaps[k]
        out.append(f"| {name} | {_q(g)} | {np.mean(np.abs(g) <= 0.01):.0%} | "
                   f"{int(np.sum(g > 0.1))} | {int(np.sum(g > 1.0))} | "
                   f"{int(np.sum(g < -0.01))} |")
    out += [
        "",
        "## By contact of the transcription's optimum with the discs",
        "",
        "Read off the transcription as for the task circle in `docs/optimality.md`: `touch` "
        "(isolated contacts with a neighbour's 2R disc), `fixed` (a contact arc along which "
        "the direction of `p - p_j` stays within 0.02 rad), `slide` (an arc along which it "
        "turns: the optimum slides round the disc, which no finite touch set follows), "
        "`none` (no contact, the plan's touches notwithstanding); the strongest over the "
        "neighbours.",
        "",
        "| contact | cases | median gap, flock | max | within 1% | median gap, drop search | "
        "max | within 1% |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for kind in oracle.CONTACT_KINDS:
        sel = [i for i, r in enumerate(ok) if r["contact"] == kind]
        if not sel:
            continue
        gf, gl = gaps["flock"][sel], gaps["local"][sel]
        out.append(f"| {kind} | {len(sel)} | {100 * np.median(gf):+.2f}% | "
                   f"{100 * gf.max():+.2f}% | {np.mean(np.abs(gf) <= 0.01):.0%} | "
                   f"{100 * np.median(gl):+.2f}% | {100 * gl.max():+.2f}% | "
                   f"{np.mean(np.abs(gl) <= 0.01):.0%} |")
    above = [r for r in ok if r["finer"]]
    if above:
        m1, m2 = 2 * args.grid, 4 * args.grid
        out += [
            "",
            "## Cases above 1 % with the drop search, on finer grids",
            "",
            "The transcription constrains the discs at its nodes only, so between nodes it may "
            "cut into a disc a little, which a plan that costs almost nothing feels most. "
            f"These cases are solved again on {m1} and {m2} intervals (started from the plan); "
            "a gap that shrinks there is the transcription's, not the planner's.",
            "",
            f"| t0 | E drop search | gap on {args.grid} | on {m1} | on {m2} |",
            "|---|---|---|---|---|",
        ]

        def cell(r, m):
            e = r["finer"].get(m)
            return "failed" if e is None else f"{r['local'] / e - 1:+.1%}"

        for r in sorted(above, key=lambda r: r["t0"]):
            out.append(f"| {r['t0']:.2f} | {r['local']:.3g} | "
                       f"{r['local'] / r['oracle'] - 1:+.1%} | {cell(r, m1)} | {cell(r, m2)} |")
    out += [
        "",
        "## Planner CPU time per call",
        "",
        "| planner | median | 90% | max | total |",
        "|---|---|---|---|---|",
    ]
    for k, name in (("flock", "as in the flock"), ("local", "with the drop search")):
        q = np.quantile(t[k], [0.5, 0.9, 1.0])
        out.append(f"| {name} | {1e3 * q[0]:.1f} ms | {1e3 * q[1]:.1f} ms | "
                   f"{1e3 * q[2]:.1f} ms | {t[k].sum():.2f} s |")
    ratio = t["local"].sum() / max(t["flock"].sum(), 1e-12)
    better = sum(r["local"] < r["flock"] * (1 - 1e-6) for r in rows)
    out += [
        "",
        f"The drop search took {ratio:.2f}x the planner time on these calls and made "
        f"{better} of {len(rows)} plans cheaper (none dearer: it only replaces a plan by a "
        "cheaper exactly-feasible one).",
        "",
        "## Worst cases (as in the flock, by the energy above the transcription's)",
        "",
        "Relative gaps of plans that cost almost nothing say little (the transcription's "
        "node constraints are worth a few 1e-5 J there), so the cases are ranked by "
        "`E_plan - E_oracle`.",
        "",
        "| t0 | neighbours | hint | contact | E flock (gap) | E drop search (gap) | E oracle |",
        "|---|---|---|---|---|---|---|",
    ]
    worst = sorted(ok, key=lambda r: -(r["flock"] - r["oracle"]))[:8]
    for r in worst:
        out.append(f"| {r['t0']:.2f} | {r['neighbours']} | {'yes' if r['hint'] else 'no'} | "
                   f"{r['contact']} | {r['flock']:.5f} ({r['flock'] / r['oracle'] - 1:+.1%}) | "
                   f"{r['local']:.5f} ({r['local'] / r['oracle'] - 1:+.1%}) | "
                   f"{r['oracle']:.5f} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = parser(__doc__, n=100, duration=2.0, cases=60, grid=60, seed=0,
                out=str(DOCS / "replan_optimality.md"))
    args = ap.parse_args(argv)
    cfg = dataclasses.replace(FlockConfig.default(), n=args.n, duration=args.duration)
    rec, _, wall = record_flock(cfg, keep_call)
    hard = [c for c in rec.calls if c[3].startswith("touch-set") and c[4]]
    rng = np.random.default_rng(args.seed)
    pick = sorted(rng.choice(len(hard), size=min(args.cases, len(hard)), replace=False))
    params = cfg.params()
    rows = []
    for i, k in enumerate(pick):
        p0, v0, kw, _, _ = hard[k]
        rows.append(run_case(params, p0, v0, kw, args.grid))
        r = rows[-1]
        print(f"{i + 1}/{len(pick)} flock {r['flock']:.5f} local {r['local']:.5f} oracle "
              f"{r['oracle']}", flush=True)
    text = report(rows, args, len(rec.calls), len(hard), wall)
    pathlib.Path(args.out).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
