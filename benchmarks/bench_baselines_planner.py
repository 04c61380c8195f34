"""Planner speed, in one run: one replan against the oracle and a CBF-QP step; batched plans.

Three ratios, all measured in the same process one after the other:

1. **One boid's replan against the direct-transcription oracle.** Replanning problems are
   recorded from a short hybrid-planner run of the default benchmark scenario (the boid's
   state, its predicted centre and the predicted motions of its safety neighbours, exactly
   what :func:`planner.hybrid.plan` was given). Each is planned again with
   :func:`planner.hybrid.plan` (best of ``repeat`` calls) and solved by
   :func:`verification.oracle.solve` (piecewise-linear control on ``intervals`` intervals,
   constraints at the nodes, SLSQP from the coast; one call) on the same centre, neighbours,
   limits and horizon (the soft task constraint with the same slack weight when the plan
   needed slack). Energies (``1/2 int |u|^2`` plus slack cost) are compared too.
2. **One replan against one CBF-QP step**, at the same instants: ``CBFQP.solve`` on the whole
   flock state (per boid: the time divided by N) and on the boid with its k neighbours only
   (the smallest call, k + 1 QPs).
3. **Batched planning**: :func:`planner.batched.plan_many` against N separate
   :func:`planner.hybrid.plan` calls on the problems of one planning instant (every boid at
   t = 0 against its neighbours' coasting predictions, recorded from the loop), checking
   that both return the same plans.

Times are ``time.perf_counter`` wall times (best of ``repeat`` where stated) on whatever else
the machine is doing; only the ratios within the run are meant to be compared.

Usage::

    python -m benchmarks.bench_baselines_planner [--quick]
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np

from benchmarks._common import best_time, parser
from benchmarks.scenarios import scenario_config
from planner import FlockConfig, simulate
from planner.baselines import CBFQP
from planner.batched import plan_many
from planner.hybrid import plan
from planner.neighbourhoods import knn
from primitives.arcs import Coast
from primitives.trajectory import Trajectory
from verification import oracle

__all__ = ["Problem", "record_problems", "time_replans", "time_batched", "run_speed",
           "render_speed", "main"]


@dataclass(frozen=True)
class Problem:
    """One recorded replanning problem: the arguments :func:`planner.hybrid.plan` got.

    Attributes
    ----------
    p0, v0 : ndarray, shape (d,)
    t0, horizon : float
    centre : Trajectory
    neighbours : tuple of Trajectory
    """

    p0: np.ndarray
    v0: np.ndarray
    t0: float
    horizon: float
    centre: Trajectory
    neighbours: tuple[Trajectory, ...]


class _Recording:
    """A planning controller that records every problem, then plans it or coasts."""

    def __init__(self, config: FlockConfig, *, coast: bool):
        self.params = config.params()
        self.coast = coast
        self.problems: list[Problem] = []

    def plan(self, p0, v0, *, t0, centre, neighbours, horizon):
        p0, v0 = np.array(p0, dtype=float), np.array(v0, dtype=float)
        self.problems.append(Problem(p0, v0, float(t0), float(horizon), centre,
                                     tuple(neighbours)))
        if self.coast:
            traj = Trajectory([Coast(t0, t0 + horizon, p0, v0)])
            return SimpleNamespace(trajectory=traj, status="optimal", slack_cost=0.0,
                                   message="coast (recording only)")
        return plan(p0, v0, t0=t0, centre=centre, params=self.params,
                    neighbours=tuple(neighbours), horizon=horizon)


def record_problems(config: FlockConfig, *, coast: bool = False):
    """Run ``config`` with a recording planner.

    Parameters
    ----------
    config : FlockConfig
    coast : bool
        Reply to every plan request with a coast instead of planning (cheap; the recorded
        problems of t = 0 are then exactly those of the real loop's first colour class, and
        of the later classes up to the predictions they see).

    Returns
    -------
    problems : list of Problem
    result : FlockResult
    """
    rec = _Recording(config, coast=coast)
    res = simulate(config, controller=rec)
    return rec.problems, res


def _oracle(pr: Problem, params, intervals: int, soft: bool):
    ts = pr.t0 + np.linspace(0.0, pr.horizon, intervals + 1)
    clip = np.clip(ts, pr.centre.t0, pr.centre.t1)
    centre = pr.centre.position(clip)
    nbs = (np.stack([n.position(np.clip(ts, n.t0, n.t1)) for n in pr.neighbours])
           if pr.neighbours else None)
    return oracle.solve(pr.p0, pr.v0, pr.horizon, centre, D=params.D, R=params.R,
                        neighbours=nbs, v_max=params.v_max, u_max=params.u_max,
                        alpha=params.alpha if soft else None, t0=pr.t0)


def time_replans(problems: Sequence[Problem], result, config: FlockConfig, *,
                 intervals: int, repeat: int, log=None) -> list[dict]:
    """Time every problem's replan, its oracle solve and the CBF-QP steps at its instant.

    Parameters
    ----------
    problems : sequence of Problem
    result : FlockResult
        The run the problems were recorded from (its samples give the flock state).
    config : FlockConfig
    intervals : int
        Oracle grid.
    repeat : int
        Best-of count for the planner and the CBF-QP.

    Returns
    -------
    list of dict
        Per problem: ``t0``, ``neighbours``, ``status``, ``structure``, ``plan_s``,
        ``oracle_s``, ``oracle_success``, ``plan_cost``, ``oracle_cost``, ``cbf_flock_s``
        (whole flock), ``cbf_boid_s`` (boid and its k neighbours).
    """
    params = config.params()
    cbf = CBFQP.from_config(config)
    rows = []
    for q, pr in enumerate(problems):
        t_plan, pl = best_time(lambda pr=pr: plan(pr.p0, pr.v0, t0=pr.t0, centre=pr.centre,
                                                  params=params, neighbours=pr.neighbours,
                                                  horizon=pr.horizon), repeat)
        soft = pl.status == "slack" or pl.slack_cost > 0.0
        t = time.perf_counter()
        orc = _oracle(pr, params, intervals, soft)
        t_orc = time.perf_counter() - t
        s = int(np.argmin(np.abs(result.times - pr.t0)))
        p, v, nb = result.positions[s], result.velocities[s], result.neighbours[s]
        i = int(np.argmin(np.linalg.norm(p - pr.p0, axis=1)))
        t_flock, _ = best_time(lambda p=p, v=v, nb=nb: cbf.solve(p, v, nb), repeat)
        sub = np.concatenate(([i], nb[i]))
        ps, vs = p[sub], v[sub]
        nbs = knn(ps, config.k)
        t_boid, _ = best_time(lambda ps=ps, vs=vs, nbs=nbs: cbf.solve(ps, vs, nbs), repeat)
        rows.append({
            "t0": pr.t0, "neighbours": len(pr.neighbours), "status": pl.status,
            "structure": pl.structure, "plan_s": t_plan, "oracle_s": t_orc,
            "oracle_success": bool(orc.success), "plan_cost": float(pl.cost),
            "oracle_cost": float(orc.energy + orc.slack_cost), "soft": soft,
            "cbf_flock_s": t_flock / config.n, "cbf_flock_n": config.n,
            "cbf_boid_s": t_boid,
        })
        if log is not None:
            log(f"replan {q}: plan {1e3 * t_plan:.1f} ms ({pl.status}, {pl.structure}), "
                f"oracle {t_orc:.2f} s, CBF-QP {1e3 * t_boid:.2f} ms")
    return rows


def time_batched(problems: Sequence[Problem], params, *, repeat: int) -> dict:
    """:func:`planner.batched.plan_many` against one :func:`planner.hybrid.plan` per boid.

    All problems must share ``t0`` and ``horizon``.

    The two are timed alternately, ``repeat`` times each, and the best of each is kept.

    Returns
    -------
    dict
        ``n``, ``many_s``, ``separate_s``, ``same`` (same status, structure and energy to
        1e-9 relative for every boid), ``max_energy_diff``, ``structures``.
    """
    t0, horizon = problems[0].t0, problems[0].horizon
    P0 = np.stack([pr.p0 for pr in problems])
    V0 = np.stack([pr.v0 for pr in problems])
    centres = [pr.centre for pr in problems]
    nbs = [pr.neighbours for pr in problems]

    def many():
        return plan_many(P0, V0, t0=t0, centres=centres, params=params, neighbours=nbs,
                         horizon=horizon)

    def separate():
        return [plan(pr.p0, pr.v0, t0=t0, centre=pr.centre, params=params,
                     neighbours=pr.neighbours, horizon=horizon) for pr in problems]

    t_many, t_sep = np.inf, np.inf
    for r in range(repeat):  # alternate the order (ABBA...) so drifting load hits both
        for which in ((many, separate) if r % 2 == 0 else (separate, many)):
            t, out = best_time(which, 1)
            if which is many:
                t_many, a = min(t_many, t), out
            else:
                t_sep, b = min(t_sep, t), out
    diff = [abs(x.energy - y.energy) / max(1.0, abs(y.energy)) for x, y in zip(a, b,
                                                                               strict=True)]
    same = all(x.status == y.status and x.structure == y.structure for x, y in
               zip(a, b, strict=True)) and max(diff) <= 1e-9
    structures: dict[str, int] = {}
    for y in b:
        structures[y.structure] = structures.get(y.structure, 0) + 1
    return {"n": len(problems), "many_s": t_many, "separate_s": t_sep, "same": bool(same),
            "max_energy_diff": float(max(diff)), "structures": structures}


def _spread(picked: Sequence, count: int) -> list:
    if len(picked) <= count:
        return list(picked)
    idx = np.linspace(0, len(picked) - 1, count).round().astype(int)
    return [picked[i] for i in idx]


def run_speed(*, quick: bool = True, log=None) -> dict:
    """The three measurements of the module docstring.

    Parameters
    ----------
    quick : bool
        Fewer problems, a coarser oracle grid and a smaller batch.

    Returns
    -------
    dict
        ``settings``, ``replans`` (see :func:`time_replans`) and ``batched`` (list of
        :func:`time_batched` results), JSON-serialisable.
    """
    count, intervals, repeat = (8, 40, 3) if quick else (16, 60, 5)
    capture = 1.0
    batch = 100 if quick else 1000
    start = time.perf_counter()
    config = scenario_config("default", 0, duration=capture)
    problems, res = record_problems(config)
    later = [pr for pr in problems if pr.t0 > 0.0]
    chosen = _spread(later if len(later) >= count else problems, count)
    if log is not None:
        log(f"recorded {len(problems)} replans in {capture:g} s of the default scenario")
    replans = time_replans(chosen, res, config, intervals=intervals, repeat=repeat, log=log)
    params = config.params()
    batched = []
    first = [pr for pr in problems if pr.t0 == 0.0]
    batched.append(dict(time_batched(first, params, repeat=repeat),
                        source="default scenario, t = 0 (as planned in the loop)"))
    large = scenario_config("large", 0, duration=config.step)
    big, _ = record_problems(large, coast=True)
    big = [pr for pr in big if pr.t0 == 0.0][:batch]
    batched.append(dict(time_batched(big, params, repeat=2),
                        source=f"large scenario, t = 0, first {len(big)} boids, against "
                               "coasting neighbours"))
    if log is not None:
        for b in batched:
            log(f"plan_many N={b['n']}: {b['many_s']:.3f} s vs {b['separate_s']:.3f} s "
                f"separately (same plans: {b['same']})")
    return {"settings": {"quick": quick, "problems": len(chosen), "recorded": len(problems),
                         "capture_s": capture, "intervals": intervals, "repeat": repeat,
                         "wall_s": time.perf_counter() - start},
            "replans": replans, "batched": batched}


def _q(x: Sequence[float]) -> str:
    a = np.asarray(x, dtype=float)
    return f"{np.median(a):.3g} (range {a.min():.3g}–{a.max():.3g})"


def render_speed(speed: dict) -> list[str]:
    """The planner-speed section of ``docs/benchmarks.md`` (markdown lines)."""
    st, rows = speed["settings"], speed["replans"]
    plan_s = np.array([r["plan_s"] for r in rows])
    orc_s = np.array([r["oracle_s"] for r in rows])
    flock_s = np.array([r["cbf_flock_s"] for r in rows])
    boid_s = np.array([r["cbf_boid_s"] for r in rows])
    ok = [r for r in rows if r["oracle_success"]]
    gap = [(r["plan_cost"] - r["oracle_cost"]) / max(r["oracle_cost"], 1e-9) for r in ok]
    lines = [
        "## Planner speed", "",
        "From `python -m benchmarks.bench_baselines_planner`, in the same run "
        f"({'quick' if st['quick'] else 'full'} mode, {st['wall_s']:.0f} s wall). "
        f"{st['problems']} replanning problems were picked evenly from the "
        f"{st['recorded']} replans of the first {st['capture_s']:g} s of the default "
        "scenario (seed 0, hybrid planner): the boid's state, its predicted centre and its "
        "neighbours' predicted motions. Wall times, best of "
        f"{st['repeat']} for the planner and the CBF-QP, one call for the oracle; medians "
        "over the problems.", "",
        "| quantity | median (range) |", "|---|---|",
        f"| `planner.hybrid.plan`, one boid [ms] | {_q(1e3 * plan_s)} |",
        f"| oracle (`verification.oracle.solve`, {st['intervals']} intervals, SLSQP) [ms] | "
        f"{_q(1e3 * orc_s)} |",
        f"| ratio oracle / plan | {_q(orc_s / plan_s)} |",
        f"| CBF-QP step, boid + its k neighbours (one `solve` call, k + 1 QPs) [ms] | "
        f"{_q(1e3 * boid_s)} |",
        f"| CBF-QP step per boid, whole flock of {rows[0]['cbf_flock_n']} in one call [ms] | "
        f"{_q(1e3 * flock_s)} |",
        f"| ratio plan / CBF-QP (boid + neighbours) | {_q(plan_s / boid_s)} |",
        f"| ratio plan / CBF-QP (per boid, batched flock) | {_q(plan_s / flock_s)} |",
    ]
    if gap:
        lines.append(f"| relative cost gap (plan - oracle) / oracle, {len(ok)} of {len(rows)} "
                     f"oracle solves successful | {_q(gap)} |")
    else:
        lines.append(f"| relative cost gap | no oracle solve succeeded ({len(rows)} tried) |")
    statuses: dict[str, int] = {}
    for r in rows:
        key = f"{r['status']} / {r['structure']}"
        statuses[key] = statuses.get(key, 0) + 1
    lines += ["", "Per problem:", "",
              "| t0 [s] | neighbours | plan status / structure | plan [ms] | oracle [ms] | "
              "oracle / plan | CBF-QP boid + neighbours [ms] | plan cost | oracle cost |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        orc = f"{r['oracle_cost']:.4g}" if r["oracle_success"] else \
            f"{r['oracle_cost']:.4g} (not converged)"
        lines.append(f"| {r['t0']:.2f} | {r['neighbours']} | {r['status']} / "
                     f"{r['structure']} | {1e3 * r['plan_s']:.3g} | {1e3 * r['oracle_s']:.3g} | "
                     f"{r['oracle_s'] / r['plan_s']:.3g} | {1e3 * r['cbf_boid_s']:.3g} | "
                     f"{r['plan_cost']:.4g} | {orc} |")
    lines += ["", "Plans of these problems (status / structure): " + ", ".join(
        f"{k}: {v}" for k, v in sorted(statuses.items())) + ". The oracle enforces the "
        "constraints at its nodes only (a relaxation between nodes) and, with neighbours, "
        "returns a local optimum, so a negative gap does not by itself mean the planner is "
        "suboptimal.", "",
        "Batched planning (`planner.batched.plan_many`) against one `planner.hybrid.plan` "
        "call per boid, on the problems of one planning instant:", "",
        "| problems | N | plan_many [s] | N separate calls [s] | speed-up | same plans | "
        "winning structures |", "|---|---|---|---|---|---|---|"]
    for b in speed["batched"]:
        lines.append(f"| {b['source']} | {b['n']} | {b['many_s']:.3g} | {b['separate_s']:.3g} "
                     f"| {b['separate_s'] / b['many_s']:.2f}x | "
                     f"{'yes' if b['same'] else 'no (max energy difference ' + format(b['max_energy_diff'], '.2g') + ')'} | "  # noqa: E501
                     + ", ".join(f"{k} {v}" for k, v in sorted(b["structures"].items()))
                     + " |")
    lines.append("")
    return lines


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point: run and print the planner-speed section."""
    ap = parser(__doc__)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args(argv)
    speed = run_speed(quick=args.quick, log=lambda s: print(s, flush=True))
    print("\n".join(render_speed(speed)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
