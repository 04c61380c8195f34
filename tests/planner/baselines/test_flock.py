"""The reactive baselines in the one flock loop, and the fast subset of the benchmark suite.

Every run goes through :func:`planner.simulate` with the scenarios of
:mod:`benchmarks.scenarios`. Oracles: the controller's own output at the first step (the loop
must apply it), an independent exact in-step distance (the quartic ``|p_i - p_j|^2`` of each
zero-order-hold step minimised through its derivative's roots) against the loop's exact
metrics, alignment and safety thresholds on the default scenario, and a budget that must
stop a run that cannot fit it. Timings are not tested (they live in ``benchmarks/``).
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from scipy.spatial import cKDTree

from benchmarks import compare, render, scenarios
from benchmarks._common import TimedPlanner
from planner import FlockConfig, ReactiveController
from planner.baselines import CBFQP, OlfatiSaber, Reynolds
from planner.neighbourhoods import knn


def in_step_min_distance(coeffs: np.ndarray, dt: float, pairs: np.ndarray) -> float:
    """Exact minimum distance over tau in [0, dt] of the given pairs, for one step's
    coefficients ``(N, m + 1, d)``: |Delta(tau)|^2 is a polynomial whose minimum is at an end
    point or at a real root of its derivative in (0, dt)."""
    delta = coeffs[pairs[:, 1]] - coeffs[pairs[:, 0]]              # (M, m + 1, d)
    w = delta.shape[1]
    q = np.zeros((len(pairs), 2 * w - 1))
    for a in range(w):
        for b in range(w):
            q[:, a + b] += np.einsum("md,md->m", delta[:, a], delta[:, b])
    best = np.minimum(q[:, 0], np.polynomial.polynomial.polyval(dt, q.T))
    dq = q[:, 1:] * np.arange(1, 2 * w - 1)
    for m in range(len(pairs)):
        if not np.any(dq[m, 1:]):
            continue
        roots = np.polynomial.polynomial.polyroots(np.trim_zeros(dq[m], "b"))
        roots = roots[np.abs(roots.imag) <= 1e-9].real
        roots = roots[(roots > 0.0) & (roots < dt)]
        if roots.size:
            best[m] = min(best[m], np.polynomial.polynomial.polyval(roots, q[m]).min())
    return float(np.sqrt(max(best.min(), 0.0)))


# ----------------------------------------------------------------------------- wiring
def test_from_config_takes_the_scenario_radius_and_limits():
    cfg = FlockConfig(n=8, k=3, R=0.3, D=1.2, v_max=2.5, u_max=4.0)
    for cls in (Reynolds, OlfatiSaber, CBFQP):
        ctl = cls.from_config(cfg)
        assert isinstance(ctl, ReactiveController)
        assert (ctl.R, ctl.v_max, ctl.u_max) == (0.3, 2.5, 4.0)
    assert CBFQP.from_config(cfg).D == 1.2
    assert OlfatiSaber.from_config(cfg, c2=3.0).c2 == 3.0
    with pytest.raises(TypeError, match="u_max must come from the scenario"):
        Reynolds.from_config(cfg, u_max=1.0)
    with pytest.raises(TypeError, match="without D"):
        CBFQP.from_config(type("Limits", (), {"R": 0.3, "v_max": 2.0, "u_max": 4.0})())


@pytest.mark.parametrize("method", ["reynolds", "olfati_saber", "cbf_qp"])
def test_the_loop_applies_the_baseline_from_the_scenario_state(method):
    summary, res = compare.run_one("default", method, 0, duration=0.5, return_result=True)
    cfg = scenarios.scenario_config("default", 0, duration=0.5)
    p0, v0 = cfg.initial
    np.testing.assert_array_equal(res.positions[0], p0)
    assert np.array_equal(res.neighbours[0], knn(p0, scenarios.K))
    u0 = scenarios.make_controller(method, cfg).control(p0, v0, knn(p0, scenarios.K))
    for i in range(cfg.n):
        _, c = res.motion(i)
        np.testing.assert_allclose(2.0 * c[0, 2], u0[i], rtol=1e-12, atol=1e-12)
    assert np.linalg.norm(res.velocities, axis=2).max() <= scenarios.V_MAX * (1 + 1e-12)
    assert summary["collisions"] == res.metrics["collisions"]
    assert summary["energy"] == pytest.approx(np.mean(res.metrics["energy_per_boid"]))


def test_the_planner_methods_run_the_hybrid_planner_with_their_terminal_condition():
    cfg = scenarios.scenario_config("default", 0, duration=0.5)
    assert scenarios.make_controller("hybrid", cfg).terminal == "free"
    assert scenarios.make_controller("hybrid_cv", cfg).terminal == "centre-velocity"
    summary = compare.run_one("default", "hybrid_cv", 0, duration=0.5)
    assert summary["collisions"] == 0
    assert sum(summary["plan_statuses"].values()) > 0


def test_merge_fills_unfinished_seeds_from_a_later_run():
    def cell(seeds, runs, spent):
        return {"scenario": "squeeze", "method": "hybrid", "budget": 10.0, "seeds": seeds,
                "spent": spent, "runs": runs}

    def suite(c):
        return {"settings": {"quick": True}, "environment": {}, "cells": [c]}

    ok = {"seed": 0, "status": "ok", "summary": {"energy": 1.0}}
    miss1 = {"seed": 1, "status": "not run", "reason": "exceeded budget"}
    late1 = {"seed": 1, "status": "ok", "summary": {"energy": 2.0}}
    first = cell([0, 1], [ok, miss1], 5.0)
    merged = compare.merge_suites([suite(first), suite(cell([1], [late1], 3.0))])
    (c,) = merged["cells"]
    assert [r["status"] for r in c["runs"]] == ["ok", "ok"] and c["spent"] == 8.0
    assert len(merged["runs"]) == 2
    # A later cell that re-runs a finished seed replaces the earlier cell, as before.
    again = cell([0], [{**ok, "summary": {"energy": 3.0}}], 1.0)
    (c,) = compare.merge_suites([suite(first), suite(again)])["cells"]
    assert c is again
    # ... and a later cell of new seeds only is added to it: [0] then [1, 2] is [0, 1, 2].
    two = cell([1, 2], [late1, {**late1, "seed": 2}], 4.0)
    (c,) = compare.merge_suites([suite(again), suite(two)])["cells"]
    assert c["seeds"] == [0, 1, 2] and [r["seed"] for r in c["runs"]] == [0, 1, 2]
    assert [r["summary"]["energy"] for r in c["runs"]] == [3.0, 2.0, 2.0]
    assert c["spent"] == 5.0


# ----------------------------------------------------------------------------- the baselines
@pytest.mark.parametrize("seed", [0, 1])
@pytest.mark.parametrize("method", ["reynolds", "olfati_saber"])
def test_rule_based_baselines_align_on_the_default_scenario(method, seed):
    s = compare.run_one("default", method, seed, quick=True)
    assert s["initial_polarization"] < 0.8
    assert s["t_polarized"] is not None, f"final polarization {s['final_polarization']}"
    assert s["final_polarization"] >= scenarios.POLARIZED
    assert s["min_component"] == s["n"]                    # the k-NN graph stays connected


@pytest.mark.parametrize("seed", [0, 1])
def test_cbf_qp_never_violates_safety_on_the_default_scenario(seed):
    s, res = compare.run_one("default", "cbf_qp", seed, quick=True, return_result=True)
    R = scenarios.R
    assert res.metrics["min_distance_exact"]
    assert res.metrics["collisions"] == 0
    assert res.metrics["min_distance"] >= 2 * R
    assert s["min_distance_ratio"] == res.metrics["min_distance"] / (2 * R)
    # independent exact check of every step's motion for the pairs that can come close
    dt = res.times[1] - res.times[0]
    coeffs = np.stack([res.motion(i)[1] for i in range(res.n)], axis=1)   # (steps, N, 4, d)
    reach = 2 * R + 2 * scenarios.V_MAX * dt + scenarios.U_MAX * dt**2 + 1.0
    inside = np.inf
    for step in range(coeffs.shape[0]):
        pairs = cKDTree(res.positions[step]).query_pairs(reach, output_type="ndarray")
        if len(pairs):
            inside = min(inside, in_step_min_distance(coeffs[step], dt, pairs))
    assert inside >= 2 * R
    assert inside == pytest.approx(res.metrics["min_distance"], rel=1e-9)


# ----------------------------------------------------------------------------- the suite
@pytest.fixture(scope="module")
def cells():
    start = time.perf_counter()
    stopped = compare.run_cell("default", "hybrid", [0, 1], quick=True, budget=2.0)
    elapsed = time.perf_counter() - start
    fitted = compare.run_cell("default", "reynolds", [0], budget=120.0, duration=1.0)
    return stopped, elapsed, fitted


def test_budget_stops_a_run_that_does_not_fit(cells):
    stopped, elapsed, _ = cells
    assert [r["status"] for r in stopped["runs"]] == ["not run", "not run"]
    assert all(r["reason"].startswith("exceeded budget 2 s") for r in stopped["runs"])
    assert elapsed < 2.0 + 15.0                              # stopped, not waited for
    row = render.cell_row(stopped)
    assert row[1] == "0/2 (not run: exceeded budget 2 s)"
    assert set(row[2:]) == {"—"}


def test_a_run_in_its_own_process_reports_what_an_inline_run_reports(cells):
    _, _, fitted = cells
    (run,) = fitted["runs"]
    assert run["status"] == "ok"
    inline = compare.run_one("default", "reynolds", 0, duration=1.0)
    for key in ("energy", "t_polarized", "final_polarization", "min_distance_ratio",
                "collisions", "max_g", "min_component"):
        assert run["summary"][key] == inline[key], key


def test_report_shows_measured_rows_and_budget_misses(cells):
    stopped, _, fitted = cells
    results = {"settings": {"quick": True, "budget": 2.0, "large_budget": 2.0, "wall_s": 1.0,
                            "command": "test"},
               "environment": {"commit": "abc", "modified": [], "python": "3", "numpy": "2",
                               "scipy": "1", "cpus": 2, "load": None, "load_after": None,
                               "date": "today"},
               "cells": [fitted, stopped]}
    text = render.render_markdown(results)
    row = render.cell_row(fitted)
    summary = fitted["runs"][0]["summary"]
    assert row[2] == format(summary["energy"], ".3g")
    assert "| " + " | ".join(row) + " |" in text
    assert "| hybrid planner | 0/2 (not run: exceeded budget 2 s) |" in text
    assert "Not run within the budget (no numbers for them above): hybrid planner on " \
           "Default flock." in text


def test_the_benchmark_runs_the_planner_warm_started():
    """The timing wrapper of the benchmarks passes the loop's hints on (a wrapper without
    ``warm_start`` would silently run every replan from scratch)."""
    from planner import HybridPlanner

    calls = []

    class Spy:
        warm_start = True

        def plan(self, p0, v0, *, t0, centre, neighbours, horizon, hint=None):
            calls.append(hint)
            return HybridPlanner(FlockConfig.default().params()).plan(
                p0, v0, t0=t0, centre=centre, neighbours=neighbours, horizon=horizon,
                hint=hint)

    timed = TimedPlanner(Spy())
    assert timed.warm_start
    timed_cold = TimedPlanner(HybridPlanner(FlockConfig.default().params(),
                                                     warm_start=False))
    assert not timed_cold.warm_start
    from planner.flock import simulate
    simulate(FlockConfig(n=4, k=2, R=0.25, D=1.5, duration=1.0), controller=timed)
    assert calls[0] is None and any(h is not None for h in calls)
