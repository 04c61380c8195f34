"""Replan time of the hybrid planner, against the direct-transcription oracle, in one run.

Cases: one boid with a task constraint and 6 neighbours, as in a flock -- the centre is the
mean of the six neighbours' predicted cubic plans, the boid starts inside its circle, the
neighbours are at least ``2R`` away. Reported, all measured in this one run:

* median and worst wall time of one :func:`planner.hybrid.plan` call (and CPU time), overall
  and by the structure of the winning plan, and the touch-set cases again without the drop
  search (``local_search=False``, the flock's default) with the energy it saves, and the
  floor of a touch-set plan (the problem built, one solve of its final touch points and one
  exact check, :func:`planner.touchset.solve_points`) against the oracle;
* the oracle (:mod:`verification.oracle`, one grid, neighbours included, same constraints) on
  a subset of the same cases, and the per-case ratio oracle time / planner time;
* :func:`planner.batched.plan_many` on all cases at once against one ``plan`` call per boid,
  and on the coast and terminal-touch cases alone;
* the replan a quarter of the horizon later, from the state the first plan reaches then,
  against the same predictions: warm-started with the first plan's touch points
  (``hint=``, as the flock loop replans) and from scratch, interleaved, with the energies of
  the two;
* a reference timing of a tiny NumPy operation and the load average, because absolute times
  on a shared machine say little on their own.

Usage::

    python -m benchmarks.bench_planner [--cases 200] [--oracle-cases 20] [--grid 40]
"""

from __future__ import annotations

import time
import timeit
from collections import defaultdict

import numpy as np

from benchmarks._common import machine_line, parser
from planner import touch
from planner.batched import plan_many
from planner.hybrid import plan, prepare
from planner.params import Params
from planner.touchset import solve_points
from primitives import Cubic, Trajectory, mean_trajectory
from verification import oracle

__all__ = ["R", "D", "T", "make_case", "numpy_reference", "batched_against_single", "main"]

R, D, T = 0.1, 1.0, 1.0


def make_case(rng: np.random.Generator):
    """Six neighbours with cubic plans around the boid, their mean as the centre."""
    flock_v = rng.normal(size=2)
    p0 = np.zeros(2)
    nbs = []
    while len(nbs) < 6:
        ang = rng.uniform(0, 2 * np.pi)
        r = rng.uniform(3 * R, 0.9 * D)
        q = p0 + r * np.array([np.cos(ang), np.sin(ang)])
        if any(np.linalg.norm(q - n.position(0.0)) < 2.5 * R for n in nbs):
            continue
        v = flock_v + 0.3 * rng.normal(size=2)
        nbs.append(Trajectory([Cubic(0.0, T, q, v, 0.3 * rng.normal(size=2),
                                     0.2 * rng.normal(size=2))]))
    centre = mean_trajectory(nbs)
    v0 = flock_v + 0.6 * rng.normal(size=2)
    return p0, v0, centre, nbs


def numpy_reference() -> float:
    """Seconds for one tiny NumPy operation (``a + b`` on 8 floats)."""
    a = np.ones(8)
    n = 20000
    return min(timeit.repeat(lambda: a + a, number=n, repeat=5)) / n


def batched_against_single(cases, params):
    """``(plans of plan_many, its seconds, seconds of one plan call per case)``."""
    if not cases:
        return [], 0.0, 0.0
    # Each timing starts from an empty Gram-matrix cache: the second run would otherwise
    # find the first one's finite problems there.
    touch._gram.cache_clear()
    t = time.perf_counter()
    many = plan_many(np.array([x[0] for x in cases]), np.array([x[1] for x in cases]),
                     t0=0.0, centres=[x[2] for x in cases], params=params,
                     neighbours=[x[3] for x in cases])
    t_many = time.perf_counter() - t
    touch._gram.cache_clear()
    t = time.perf_counter()
    for p0, v0, c, nb in cases:
        plan(p0, v0, t0=0.0, centre=c, params=params, neighbours=nb)
    return many, t_many, time.perf_counter() - t


def main(argv=None) -> int:
    ap = parser(__doc__, cases=200, oracle_cases=20, grid=40, seed=7)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    params = Params(R=R, D=D, horizon=T)
    cases = [make_case(rng) for _ in range(args.cases)]
    for p0, v0, c, nb in cases[:10]:  # compile the kernels every structure uses
        plan(p0, v0, t0=0.0, centre=c, params=params, neighbours=nb)
    ref = numpy_reference()

    wall, cpu, structs, plans = [], [], [], []
    for p0, v0, c, nb in cases:
        t, tc = time.perf_counter(), time.process_time()
        pl = plan(p0, v0, t0=0.0, centre=c, params=params, neighbours=nb)
        cpu.append(time.process_time() - tc)
        wall.append(time.perf_counter() - t)
        structs.append(pl.structure.split("[")[0] if pl.structure.startswith("touch-set")
                       else pl.structure)
        plans.append(pl)
    wall, cpu = np.array(wall), np.array(cpu)
    # The touch-set cases once more without the drop search (the flock's default).
    # And the least any plan over the final touch points costs: the problem built, one
    # finite problem solved and its plan checked exactly (planner.touchset.solve_points).
    plain_t, plain_rel, floor_t = [], [], {}
    for i, ((p0, v0, c, nb), s, pl) in enumerate(zip(cases, structs, plans, strict=True)):
        if s != "touch-set":
            continue
        t = time.perf_counter()
        q = plan(p0, v0, t0=0.0, centre=c, params=params, neighbours=nb, local_search=False)
        plain_t.append(time.perf_counter() - t)
        plain_rel.append((pl.energy - q.energy) / max(q.energy, 1e-12))
        touch._gram.cache_clear()  # the plans above solved these very points
        t = time.perf_counter()
        solve_points(prepare(p0, v0, t0=0.0, centre=c, params=params, neighbours=nb),
                     pl.touch_points)
        floor_t[i] = time.perf_counter() - t
    plain_t, plain_rel = np.array(plain_t), np.array(plain_rel)

    ratios, ratios_cpu, orc_times, floor_ratios = [], [], [], []
    for i in range(min(args.oracle_cases, len(cases))):
        p0, v0, c, nb = cases[i]
        times = np.linspace(0.0, T, args.grid + 1)
        nbs = np.stack([n.position(times) for n in nb])
        t, tc = time.perf_counter(), time.process_time()
        oracle.solve(p0, v0, T, c.position(times), D=D, R=R, neighbours=nbs)
        dc = time.process_time() - tc
        dt = time.perf_counter() - t
        orc_times.append(dt)
        if i in floor_t:
            floor_ratios.append(dt / floor_t[i])
        ratios.append(dt / wall[i])
        ratios_cpu.append(dc / max(cpu[i], 1e-9))

    many, t_many, t_single = batched_against_single(cases, params)
    same = all(abs(a.energy - b.energy) <= 1e-9 * (1 + b.energy)
               for a, b in zip(many, plans, strict=True))
    # The same on the boids whose plan is a coast or a terminal touch (the batched stage).
    easy = [c for c, s in zip(cases, structs, strict=True) if s in ("coast", "terminal-touch")]
    _, t_many_easy, t_single_easy = batched_against_single(easy, params)

    # Replans a quarter of the horizon on, warm and cold, interleaved case by case.
    t1 = 0.25 * T
    warm_t, cold_t, rel, warm_by = [], [], [], defaultdict(list)
    for (_, _, c, nb), pl in zip(cases, plans, strict=True):
        p1, v1 = pl.trajectory.position(t1), pl.trajectory.velocity(t1)
        t = time.perf_counter()
        cold = plan(p1, v1, t0=t1, centre=c, params=params, neighbours=nb)
        cold_t.append(time.perf_counter() - t)
        t = time.perf_counter()
        warm = plan(p1, v1, t0=t1, centre=c, params=params, neighbours=nb,
                    hint=pl.touch_points)
        warm_t.append(time.perf_counter() - t)
        warm_by[cold.structure.split("[")[0]].append((warm_t[-1], cold_t[-1]))
        if warm.status == cold.status == "optimal":
            rel.append((warm.energy - cold.energy) / max(cold.energy, 1e-12))
    warm_t, cold_t, rel = np.array(warm_t), np.array(cold_t), np.array(rel)

    print("# Hybrid planner timing\n")
    print(f"{machine_line()}; tiny NumPy op {ref * 1e9:.0f} ns\n")
    print(f"one boid, task constraint, 6 neighbours, {len(cases)} cases:\n")
    print("| | median | 90% | worst | median CPU |\n|---|---|---|---|---|")
    print(f"| all | {np.median(wall) * 1e6:.0f} us | {np.quantile(wall, 0.9) * 1e6:.0f} us | "
          f"{wall.max() * 1e6:.0f} us | {np.median(cpu) * 1e6:.0f} us |")
    by = defaultdict(list)
    for s, w, c in zip(structs, wall, cpu, strict=True):
        by[s].append((w, c))
    for s, wc in sorted(by.items(), key=lambda x: -len(x[1])):
        ws, cs = np.array(wc).T
        print(f"| {s} ({len(ws)}) | {np.median(ws) * 1e6:.0f} us | "
              f"{np.quantile(ws, 0.9) * 1e6:.0f} us | {ws.max() * 1e6:.0f} us | "
              f"{np.median(cs) * 1e6:.0f} us |")
    if plain_t.size:
        print(f"| touch-set without the drop search ({plain_t.size}) | "
              f"{np.median(plain_t) * 1e6:.0f} us | {np.quantile(plain_t, 0.9) * 1e6:.0f} us | "
              f"{plain_t.max() * 1e6:.0f} us | |")
        print(f"\nthe drop search (planner.plan's default) on the touch-set cases: energy "
              f"lower by more than 0.1 % in {int(np.sum(plain_rel < -1e-3))}, by more than 1 % "
              f"in {int(np.sum(plain_rel < -1e-2))}, largest saving {-plain_rel.min():.1%}; "
              f"time {np.sum(wall[[s == 'touch-set' for s in structs]]) / plain_t.sum():.2f}x")
    r = np.array(ratios) if ratios else np.full(1, np.nan)
    rc = np.array(ratios_cpu) if ratios_cpu else np.full(1, np.nan)
    orc = np.median(orc_times) if orc_times else np.nan
    print(f"\noracle (grid {args.grid}, SLSQP, same constraints) on {len(ratios)} of the cases: "
          f"median {orc:.3f} s; ratio oracle/planner per case (wall) median "
          f"{np.median(r):.0f}x, smallest {r.min():.0f}x; (CPU) median {np.median(rc):.0f}x, "
          f"smallest {rc.min():.0f}x")
    if floor_t:
        ft = np.array(list(floor_t.values()))
        fr = np.array(floor_ratios) if floor_ratios else np.full(1, np.nan)
        print(f"touch-set floor (problem built, one solve of the plan's final touch points, "
              f"one exact check; planner.touchset.solve_points) on {ft.size} cases: median "
              f"{np.median(ft) * 1e6:.0f} us, worst {ft.max() * 1e6:.0f} us; oracle/floor on "
              f"the {len(floor_ratios)} touch-set oracle cases: median {np.median(fr):.0f}x, "
              f"largest {fr.max():.0f}x")
    print(f"\nplan_many on {len(cases)} boids: {t_many * 1e3:.1f} ms; {len(cases)} plan calls: "
          f"{t_single * 1e3:.1f} ms; speed-up {t_single / t_many:.2f}x; same plans: {same}")
    if easy:
        print(f"plan_many on the {len(easy)} coast and terminal-touch boids: "
              f"{t_many_easy * 1e3:.1f} ms; {len(easy)} plan calls: {t_single_easy * 1e3:.1f} ms; "
              f"speed-up {t_single_easy / t_many_easy:.2f}x")
    print(f"\nreplan at t = {t1:g} s from the state on the first plan, same predictions, "
          f"{len(cases)} cases (by the cold replan's structure):\n")
    print("| | warm median | warm 90% | warm worst | cold median | cold 90% | cold worst | "
          "cold / warm total |\n|---|---|---|---|---|---|---|---|")
    rows = [("all", list(zip(warm_t, cold_t, strict=True)))] + sorted(
        warm_by.items(), key=lambda x: -len(x[1]))
    for s, wc in rows:
        w, c = np.array(wc).T
        print(f"| {s} ({len(w)}) | {np.median(w) * 1e6:.0f} us | {np.quantile(w, 0.9) * 1e6:.0f} "
              f"us | {w.max() * 1e6:.0f} us | {np.median(c) * 1e6:.0f} us | "
              f"{np.quantile(c, 0.9) * 1e6:.0f} us | {c.max() * 1e6:.0f} us | "
              f"{c.sum() / w.sum():.2f}x |")
    if rel.size:
        print(f"\nenergy of the warm replan relative to the cold one, {rel.size} cases both "
              f"optimal: median {np.median(rel):+.2e}, lowest {rel.min():+.2e}, highest "
              f"{rel.max():+.2e}; cheaper in {int(np.sum(rel < -1e-9))}, dearer in "
              f"{int(np.sum(rel > 1e-9))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
