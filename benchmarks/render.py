"""The benchmark results as text and figures: table rows, the findings derived from the
numbers, the figures and ``docs/benchmarks.md`` (what :mod:`benchmarks.compare` writes with
``--write-docs``). Everything here works on the JSON-serialisable results of
:func:`benchmarks.compare.run_suite` and runs nothing.
"""

from __future__ import annotations

import dataclasses
import pathlib
from collections import Counter
from collections.abc import Sequence

import numpy as np

from benchmarks._common import markdown_table
from benchmarks.bench_baselines_planner import render_speed
from benchmarks.scenarios import (
    BASELINE_PARAMS,
    BASELINES,
    DT,
    JITTER,
    METHOD_TITLES,
    PLANNERS,
    POLARIZED,
    SCENARIOS,
    SPACING,
    U_MAX,
    V_MAX,
    K,
    R,
    scenario_config,
)

__all__ = [
    "COLUMNS",
    "CONSTRAINT_DRIVEN",
    "RULE_BASED",
    "CRITERIA",
    "cell_row",
    "table",
    "write_figures",
    "render_markdown",
]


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
    """One table row (strings, in the order of :data:`COLUMNS`) for a
    :func:`benchmarks.compare.run_cell` result.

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


def table(rows: list[list[str]]) -> list[str]:
    """The markdown table of :data:`COLUMNS` with ``rows`` (from :func:`cell_row`), as lines."""
    return markdown_table(COLUMNS, rows)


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
    cls = BASELINES[method]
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
    """The runs behind ``results``: one, or several merged by
    :func:`benchmarks.compare.merge_suites`."""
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



def render_markdown(results: dict, speed: dict | None = None,
                    figures: Sequence[str] = ()) -> str:
    """``docs/benchmarks.md`` from the results of
    :func:`benchmarks.compare.run_suite` (and the speed run)."""
    quick = results["settings"]["quick"]
    lines = [
        "# Baselines and benchmarks", "",
        "Generated by `python -m benchmarks.compare`; do not edit by hand. Every number below was "
        "measured in the run(s) described under *This run* / *These runs*.", "",
        "## How to reproduce", "",
        "```",
        "python -m benchmarks.compare --quick --write-docs      # this page",
        "python -m benchmarks.compare --write-docs              # longer runs, 5 seeds",
        "python -m benchmarks.bench_baselines_planner --quick   # the planner-speed section "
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
        lines += table([cell_row(c) for c in _cells_of(results, name)])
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

