"""Running a sweep on Dask distributed, one task per run, nothing lost.

By default :func:`open_client` makes a ``LocalCluster`` with one worker process per core
and one thread per worker, the workers started with ``OMP_NUM_THREADS``,
``OPENBLAS_NUM_THREADS`` and ``MKL_NUM_THREADS`` set to 1 (no BLAS oversubscription), and
closes it at the end. Given a scheduler address (or ``DASK_SCHEDULER_ADDRESS`` in the
environment) it connects to that cluster instead and leaves it running; start its workers
with ``--nthreads 1`` and the same variables set.

:func:`run_sweep` submits every run whose key is not yet in the table, gathers them with
``as_completed`` and appends each row as soon as its run finishes, so an interrupted sweep
loses at most the runs in flight and a restart computes only what is missing. A run that
raises is a row with ``status = "error"`` and its traceback. A run whose worker dies is
run again elsewhere (``retries``: how many worker deaths a run survives); a run that
exhausts them is an error row too. Every run has exactly one row.

The results travel back to the client, which writes the table and the result files: the
workers need no shared file system.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import os
import time
import traceback
from collections.abc import Callable, Iterator, Mapping
from typing import TYPE_CHECKING, Any

from .spec import Run, SweepSpec, load_spec
from .store import RunStore, flatten_metrics, read_table, write_parquet

if TYPE_CHECKING:  # imported on use: the sweep modules load without Dask
    from distributed import Client

__all__ = ["THREAD_VARIABLES", "SweepSummary", "execute_run", "open_client", "run_sweep",
           "scheduler_address"]

log = logging.getLogger(__name__)

#: Environment of the worker processes the library starts: one thread per numeric library.
THREAD_VARIABLES: dict[str, str] = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                                    "MKL_NUM_THREADS": "1"}


def scheduler_address(scheduler: str | None = None) -> str | None:
    """``scheduler`` if given, else ``DASK_SCHEDULER_ADDRESS`` from the environment, else
    ``None`` (a local cluster)."""
    if scheduler:
        return scheduler
    return os.environ.get("DASK_SCHEDULER_ADDRESS") or None


@contextlib.contextmanager
def open_client(scheduler: str | None = None, *, workers: int | None = None,
                retries: int = 1, dashboard_address: str = ":0") -> Iterator[Client]:
    """A Dask client on an existing cluster or on a local cluster made and closed here.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:port``); default
        ``DASK_SCHEDULER_ADDRESS``, and without it a ``LocalCluster``.
    workers : int, optional
        Worker processes of the local cluster; default one per core.
    retries : int
        Worker deaths a run survives on the local cluster (the scheduler's
        ``allowed-failures``; an existing cluster keeps its own setting).
    dashboard_address : str
        Where the local cluster serves its dashboard (``":0"``: a free port).

    Yields
    ------
    distributed.Client
    """
    import dask
    from distributed import Client, LocalCluster

    retries = _count("retries", retries)
    address = scheduler_address(scheduler)
    if address is not None:
        log.info("connecting to the scheduler at %s", address)
        with Client(address) as client:
            log.info("dashboard at %s", client.dashboard_link)
            yield client
        return
    n = (os.cpu_count() or 1) if workers is None else _count("workers", workers, low=1)
    with dask.config.set({"distributed.scheduler.allowed-failures": retries}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               env=dict(THREAD_VARIABLES), dashboard_address=dashboard_address)
    log.info("local cluster of %d worker processes, dashboard at %s", n,
             cluster.dashboard_link)
    try:
        with Client(cluster) as client:
            yield client
    finally:
        cluster.close()


def _count(name: str, value: Any, low: int = 0) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")
    return value


def execute_run(run: Run) -> tuple[dict, Any]:
    """Run one sweep run (in a worker) and return its row and FlockResult.

    Every exception is caught: the row then has ``status = "error"`` and the traceback, and
    the result is ``None``. The row holds the key, the grid point, the status, the wall
    time and :func:`~planner.sweep.store.flatten_metrics` of the result.
    """
    from planner.cli import make_controller
    from planner.flock.config import FlockConfig
    from planner.flock.loop import simulate

    row: dict[str, Any] = {"key": run.key, **run.point}
    start = time.perf_counter()
    try:
        config = FlockConfig(**run.config)
        result = simulate(config, controller=make_controller(run.controller, config))
    except Exception:
        row.update(status="error", wall_time=time.perf_counter() - start,
                   error=traceback.format_exc())
        return row, None
    row.update(status="ok", wall_time=time.perf_counter() - start, error="",
               **flatten_metrics(result.metrics))
    return row, result


@dataclasses.dataclass(frozen=True, slots=True)
class SweepSummary:
    """What one call of :func:`run_sweep` did.

    Attributes
    ----------
    total : int
        Runs in the spec.
    skipped : int
        Runs already in the table (not submitted).
    submitted : int
        Runs sent to the cluster.
    ok, errors : int
        Of the submitted runs, those that finished and those that failed.
    rows : list of dict
        The whole table after the sweep (strings, in the order the rows were written).
    """

    total: int
    skipped: int
    submitted: int
    ok: int
    errors: int
    rows: list


def _lost_row(run: Run, exc: BaseException) -> dict:
    text = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    return {"key": run.key, **run.point, "status": "error", "wall_time": None,
            "error": f"the run did not come back from the cluster:\n{text}"}


def run_sweep(spec: str | os.PathLike[str] | Mapping[str, Any] | SweepSpec,
              out: str | os.PathLike[str], *, client: Client | None = None,
              scheduler: str | None = None, workers: int | None = None, retries: int = 1,
              progress: Callable[[int, int, dict], object] | None = None) -> SweepSummary:
    """Run every run of ``spec`` not yet stored in ``out`` and store each as it finishes.

    Parameters
    ----------
    spec : path, dict or SweepSpec
        See :mod:`planner.sweep.spec`.
    out : path-like
        The sweep directory (``runs.csv``, ``runs/KEY/``, ``runs.parquet``).
    client : distributed.Client, optional
        Use this client (the caller owns it); otherwise :func:`open_client` with
        ``scheduler``, ``workers`` and ``retries`` makes one for the sweep and closes it.
    scheduler, workers : optional
        See :func:`open_client`.
    retries : int
        Times a run is resubmitted after its task failed on the cluster (a worker death
        on a local cluster is also counted against it, see :func:`open_client`).
    progress : callable, optional
        Called as ``progress(done, submitted, row)`` after each stored row.

    Returns
    -------
    SweepSummary
    """
    sweep = load_spec(spec)
    retries = _count("retries", retries)
    store = RunStore(out, sweep.fields)
    runs = sweep.runs()
    todo = [r for r in runs if r.key not in store.done]
    skipped = len(runs) - len(todo)
    log.info("sweep %r: %d runs, %d already stored, %d to run", sweep.name, len(runs),
             skipped, len(todo))
    ok = errors = 0
    if todo:
        with contextlib.ExitStack() as stack:
            if client is None:
                client = stack.enter_context(
                    open_client(scheduler, workers=workers, retries=retries))
            ok, errors = _gather(client, todo, store, retries, progress)
    rows = read_table(store.directory)
    if write_parquet(store.directory, rows) is not None:
        log.info("wrote %s", store.directory / "runs.parquet")
    log.info("sweep %r: %d ok, %d errors, %d skipped", sweep.name, ok, errors, skipped)
    return SweepSummary(total=len(runs), skipped=skipped, submitted=len(todo), ok=ok,
                        errors=errors, rows=rows)


def _gather(client: Client, todo: list[Run], store: RunStore, retries: int,
            progress: Callable[[int, int, dict], object] | None) -> tuple[int, int]:
    from distributed import as_completed

    futures = {}
    for run in todo:
        future = client.submit(execute_run, run, key=f"cdflock-run-{run.key}", pure=False,
                               retries=retries)
        futures[future.key] = (future, run)
    ok = errors = done = 0
    for future in as_completed([f for f, _ in futures.values()]):
        run = futures[future.key][1]
        try:
            row, result = future.result()
        except Exception as exc:  # the task could not be computed (worker deaths, ...)
            log.warning("run %s was lost: %r", run.key, exc)
            row, result = _lost_row(run, exc), None
        future.release()
        if store.append(row, result):
            done += 1
            if row["status"] == "ok":
                ok += 1
            else:
                errors += 1
                log.warning("run %s (%s) failed: %s", run.key[:12], run.point,
                            (row.get("error") or "").strip().splitlines()[-1:])
            if progress is not None:
                progress(done, len(todo), row)
    return ok, errors
