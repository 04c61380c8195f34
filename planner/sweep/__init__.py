"""Parameter sweeps: a declarative grid of flock runs, each a task on Dask distributed.

:mod:`~planner.sweep.spec` reads the grid and gives each run its key,
:mod:`~planner.sweep.store` keeps the table of finished runs, :mod:`~planner.sweep.run`
runs what is missing on a cluster, :mod:`~planner.sweep.report` turns the table into
figures and a page, and :mod:`~planner.sweep.cli` is ``cdflock sweep``. Dask is needed
only to run a sweep (the ``sweep`` extra); reading specs and tables works without it.
"""

from .report import report_table, write_report
from .run import SweepSummary, open_client, run_sweep
from .spec import Run, SweepSpec, load_spec, run_key
from .store import METRIC_COLUMNS, RunStore, read_table

__all__ = ["SweepSpec", "Run", "load_spec", "run_key", "RunStore", "read_table",
           "METRIC_COLUMNS", "SweepSummary", "open_client", "run_sweep", "report_table",
           "write_report"]
