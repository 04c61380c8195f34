"""Sweeps on Dask distributed: rows as runs finish, restarts, failed runs, dead workers,
the same table on a local and on a separately started cluster, and the report."""

import os
import pathlib
import signal
import socket
import statistics
import subprocess
import sys
import time

import pytest

distributed = pytest.importorskip(
    "distributed", reason="the sweep tests need Dask distributed (pip install cdflock[sweep])")

from planner.flock.result import FlockResult  # noqa: E402
from planner.sweep import load_spec, open_client, read_table, run_sweep  # noqa: E402
from planner.sweep.cli import main  # noqa: E402
from planner.sweep.report import report_table, write_report  # noqa: E402
from planner.sweep.run import THREAD_VARIABLES  # noqa: E402
from planner.sweep.store import WALL_COLUMNS  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[3]
BASE = {"n": 4, "k": 2, "R": 0.25, "D": 1.5, "v_max": 2.0, "u_max": 5.0, "duration": 0.5}
#: 2 controllers x 2 alphas x 2 seeds.
SPEC = {"name": "cube", "controller": ["planner", "reynolds"], "base": BASE,
        "grid": {"alpha": [1.0, 10.0], "seed": [0, 1]}}


@pytest.fixture(scope="module")
def client():
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv("DASK_SCHEDULER_ADDRESS", raising=False)  # a local cluster, whatever is set
        with open_client(workers=2, retries=1) as c:
            c.wait_for_workers(2, timeout=60)
            yield c


@pytest.fixture(scope="module")
def cube(client, tmp_path_factory):
    """The 2 x 2 x 2 sweep, run once for the module."""
    out = tmp_path_factory.mktemp("cube")
    return out, run_sweep(SPEC, out, client=client)


def _by_key(rows):
    return {r["key"]: {c: v for c, v in r.items() if c not in WALL_COLUMNS} for r in rows}


def test_a_2x2x2_sweep_writes_8_rows_and_the_results(cube):
    out, summary = cube
    rows = read_table(out)
    keys = [r.key for r in load_spec(SPEC).runs()]
    assert (summary.total, summary.submitted, summary.ok, summary.errors) == (8, 8, 8, 0)
    assert len(rows) == 8 and sorted(r["key"] for r in rows) == sorted(keys)
    assert {(r["controller"], r["alpha"], r["seed"]) for r in rows} == {
        (c, a, s) for c in ("planner", "reynolds") for a in ("1.0", "10.0") for s in "01"}
    for row in rows:
        assert row["status"] == "ok" and row["error"] == "" and float(row["wall_time"]) > 0
        result = FlockResult.load(out / "runs" / row["key"] / "result")
        assert result.config["seed"] == int(row["seed"])
        assert float(row["max_g"]) == result.metrics["max_g"]
        assert float(row["energy_total"]) == result.metrics["energy_total"]


def test_the_local_workers_run_one_thread_each(client):
    info = client.scheduler_info(n_workers=-1)["workers"]
    assert len(info) == 2 and all(w["nthreads"] == 1 for w in info.values())
    variables = client.run(lambda: {v: os.environ.get(v) for v in THREAD_VARIABLES})
    assert all(found == THREAD_VARIABLES for found in variables.values())
    assert len(set(client.run(os.getpid).values()) | {os.getpid()}) == 3  # processes


def test_rerunning_computes_nothing_new(cube, client):
    out, _ = cube
    before = (out / "runs.csv").read_text()
    summary = run_sweep(SPEC, out, client=client)
    assert (summary.submitted, summary.skipped, summary.ok) == (0, 8, 0)
    assert (out / "runs.csv").read_text() == before  # wall times unchanged: nothing ran


def test_a_restart_runs_only_what_is_missing(cube, client, tmp_path):
    out, _ = cube
    lines = (out / "runs.csv").read_text().splitlines(keepends=True)
    (tmp_path / "runs.csv").write_text("".join(lines[:4]))  # header and 3 rows survived
    summary = run_sweep(SPEC, tmp_path, client=client)
    assert (summary.submitted, summary.skipped, summary.ok) == (5, 3, 5)
    assert _by_key(read_table(tmp_path)) == _by_key(read_table(out))


def test_a_run_that_raises_leaves_its_traceback_and_the_others_complete(client, tmp_path):
    base = {name: value for name, value in BASE.items() if name != "k"}
    spec = {"base": {**base, "n": 3}, "grid": {"k": [1, 2, 3], "seed": [0]}}  # k = 3 >= n
    summary = run_sweep(spec, tmp_path, client=client)
    rows = {r["k"]: r for r in read_table(tmp_path)}
    assert (summary.ok, summary.errors, len(rows)) == (2, 1, 3)
    assert rows["3"]["status"] == "error" and rows["3"]["max_g"] == ""
    assert "Traceback" in rows["3"]["error"] and "ValueError" in rows["3"]["error"]
    assert [rows[k]["status"] for k in "12"] == ["ok", "ok"]
    assert not (tmp_path / "runs" / rows["3"]["key"]).exists()
    assert (tmp_path / "runs" / rows["1"]["key"] / "result.json").is_file()


def test_killing_a_worker_mid_sweep_still_writes_every_row_once(client, tmp_path):
    spec = {"controller": "planner", "base": {**BASE, "n": 6, "duration": 1.0},
            "grid": {"seed": list(range(8))}}
    pids = client.run(os.getpid)
    killed, lost = [], []

    def progress(done, total, row):
        if not killed:  # after the first row, with runs in flight on both workers
            busy = {a: keys for a, keys in client.processing().items() if keys}
            victim = sorted(busy)[0]
            lost.extend(k.removeprefix("cdflock-run-") for k in busy[victim])
            os.kill(pids[victim], signal.SIGKILL)
            killed.append(pids[victim])

    summary = run_sweep(spec, tmp_path, client=client, retries=1, progress=progress)
    rows = read_table(tmp_path)
    assert killed
    assert sorted(r["key"] for r in rows) == sorted(r.key for r in load_spec(spec).runs())
    assert len(rows) == 8 and summary.ok == 8
    assert lost and {r["key"] for r in rows if r["status"] == "ok"} >= set(lost)
    client.wait_for_workers(2, timeout=60)  # the nanny started a new worker
    assert killed[0] not in client.run(os.getpid).values()


def test_a_run_that_exhausts_its_retries_is_an_error_row(tmp_path, monkeypatch):
    spec = {"controller": "planner", "base": {**BASE, "n": 6, "duration": 1.0},
            "grid": {"seed": [0, 1, 2]}}
    killed = []
    monkeypatch.delenv("DASK_SCHEDULER_ADDRESS", raising=False)
    with open_client(workers=1, retries=0) as client:
        client.wait_for_workers(1, timeout=60)

        def progress(done, total, row):
            if not killed:
                busy = [a for a, keys in client.processing().items() if keys]
                pid = client.run(os.getpid)[busy[0]]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)

        summary = run_sweep(spec, tmp_path, client=client, retries=0, progress=progress)
    rows = read_table(tmp_path)
    assert killed and len(rows) == 3 == summary.ok + summary.errors
    assert len({r["key"] for r in rows}) == 3
    lost = [r for r in rows if r["status"] == "error"]
    assert lost and all("did not come back" in r["error"] for r in lost)
    assert all(r["max_g"] == "" and r["wall_time"] == "" for r in lost)


def test_parquet_copy_of_the_table(cube):
    pq = pytest.importorskip("pyarrow.parquet", reason="runs.parquet needs pyarrow")
    out, _ = cube
    table = pq.read_table(out / "runs.parquet").to_pylist()
    rows = read_table(out)
    assert [r["key"] for r in table] == [r["key"] for r in rows]
    assert [r["max_g"] for r in table] == [float(r["max_g"]) for r in rows]
    assert [r["controller"] for r in table] == [r["controller"] for r in rows]


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_separately_started_cluster_gives_the_same_table(cube, tmp_path, monkeypatch):
    out, _ = cube
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1",
           "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    dask = [sys.executable, "-m", "dask"]
    procs = [subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--dashboard-address", "127.0.0.1:0"], env=env, cwd=tmp_path,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        procs.append(subprocess.Popen(
            [*dask, "worker", address, "--nthreads", "1", "--nworkers", "1", "--host",
             "127.0.0.1", "--no-dashboard"], env=env, cwd=tmp_path,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        deadline = time.monotonic() + 60
        with distributed.Client(address, timeout=60) as probe:
            probe.wait_for_workers(1, timeout=max(1.0, deadline - time.monotonic()))
        monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", address)  # no other change
        summary = run_sweep(SPEC, tmp_path / "remote")
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in procs:
            proc.wait(timeout=30)
    assert summary.ok == 8
    assert _by_key(read_table(tmp_path / "remote")) == _by_key(read_table(out))


def test_the_report_writes_the_page_and_figures(cube):
    out, _ = cube
    rows = read_table(out)
    table = report_table(out)
    entry = next(e for e in table if e["field"] == "alpha" and e["controller"] == "reynolds"
                 and e["value"] == "10.0" and e["metric"] == "max_g")
    values = [float(r["max_g"]) for r in rows
              if r["controller"] == "reynolds" and r["alpha"] == "10.0"]
    assert entry["count"] == 2 and entry["errors"] == 0
    assert entry["mean"] == pytest.approx(statistics.mean(values))
    assert entry["std"] == pytest.approx(statistics.stdev(values))
    assert {e["field"] for e in table} == {"alpha"}  # seeds are the spread, not an axis
    page = write_report(out, title="cube")
    text = page.read_text()
    figure = out / "report_alpha.png"
    assert figure.is_file() and figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "report_alpha.png" in text and "| reynolds | 10.0 |" in text
    with pytest.raises(ValueError, match="'nope'"):
        report_table(rows, ["nope"])


def test_the_command_line(cube, client, tmp_path, capsys):
    out, _ = cube
    spec = tmp_path / "cube.toml"
    spec.write_text('controller = ["planner", "reynolds"]\n[base]\n'
                    + "".join(f"{k} = {v!r}\n" for k, v in BASE.items())
                    + "[grid]\nalpha = [1.0, 10.0]\nseed = [0, 1]\n")
    address = client.scheduler.address
    assert main([str(spec), "--out", str(out), "--scheduler", address, "--quiet",
                 "--report"]) == 0
    printed = capsys.readouterr().out
    assert "0 to run; Dask dashboard at" in printed and "8 already stored" in printed
    assert (out / "report.md").is_file()
    assert main(["--report", str(out)]) == 0
    with pytest.raises(SystemExit):
        main([str(spec)])  # no --out
    with pytest.raises(SystemExit):
        main(["--report", str(tmp_path / "nothing")])
