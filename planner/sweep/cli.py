"""``cdflock sweep``: run a sweep spec on Dask, or turn a sweep directory into a report.

``cdflock sweep SPEC --out DIR [--scheduler ADDR] [--workers N] [--retries R]`` runs every
run of the spec not yet in ``DIR/runs.csv`` (a local cluster by default; ``--scheduler`` or
``DASK_SCHEDULER_ADDRESS`` for an existing one), with a progress bar over runs and the
cluster's dashboard address printed; ``--report`` writes the report when it is done.
``cdflock sweep --report DIR`` writes the report of a sweep directory alone.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
from collections.abc import Sequence

__all__ = ["build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``cdflock sweep``."""
    parser = argparse.ArgumentParser(
        prog="cdflock sweep",
        description="Run a parameter sweep (a TOML spec) on Dask distributed, storing one "
        "row per run in OUT/runs.csv; a restarted sweep runs only what is missing. "
        "With --report DIR alone, write the report of a finished sweep.")
    parser.add_argument("spec", nargs="?", type=pathlib.Path, help="the sweep's TOML file")
    parser.add_argument("--out", type=pathlib.Path, default=None,
                        help="the sweep directory (runs.csv, runs/KEY/result.*)")
    parser.add_argument("--scheduler", default=None, metavar="ADDR",
                        help="address of a running Dask scheduler (default: "
                        "DASK_SCHEDULER_ADDRESS, else a local cluster)")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="worker processes of the local cluster (default: one per core)")
    parser.add_argument("--retries", type=int, default=1, metavar="R",
                        help="times a run is retried when its worker dies (default: 1)")
    parser.add_argument("--report", nargs="?", const=True, default=None, metavar="DIR",
                        help="write report.md and figures (of DIR, or of --out after the "
                        "sweep)")
    noise = parser.add_mutually_exclusive_group()
    noise.add_argument("--quiet", action="store_true", help="no progress bar, warnings only")
    noise.add_argument("--verbose", action="store_true", help="debug log on stderr")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``cdflock sweep`` (see the module notes); returns the exit status:
    0, or 1 when a run failed."""
    from planner.cli import configure_logging

    parser = build_parser()
    args = parser.parse_args(argv)
    configure_logging(quiet=args.quiet, verbose=args.verbose)
    if args.spec is None:
        if not isinstance(args.report, str):
            parser.error("give a SPEC with --out DIR, or --report DIR")
        from .report import write_report

        try:
            page = write_report(args.report)
        except ValueError as exc:
            parser.error(str(exc))
        print(f"wrote {page}")
        return 0
    if args.out is None:
        parser.error("--out DIR is required with a SPEC")
    if isinstance(args.report, str):
        parser.error("--report takes no DIR with a SPEC (the report is of --out)")
    from tqdm import tqdm

    from .run import open_client, run_sweep
    from .spec import load_spec
    from .store import RunStore

    try:
        spec = load_spec(args.spec)
        stored = RunStore(args.out, spec.fields).done
        todo = sum(run.key not in stored for run in spec.runs())
        with open_client(args.scheduler, workers=args.workers, retries=args.retries) as client:
            print(f"cdflock: sweep {spec.name!r} of {len(spec)} runs, {todo} to run; Dask "
                  f"dashboard at {client.dashboard_link}", flush=True)
            with tqdm(total=todo, unit="run", disable=args.quiet, file=sys.stderr) as bar:

                def progress(done: int, total: int, row: dict) -> None:
                    bar.update(1)

                summary = run_sweep(spec, args.out, client=client, retries=args.retries,
                                    progress=progress)
    except ValueError as exc:
        parser.error(str(exc))
    print(f"cdflock: {summary.total} runs: {summary.skipped} already stored, "
          f"{summary.ok} ok, {summary.errors} failed; table {args.out / 'runs.csv'}")
    if args.report is True:
        from .report import write_report

        print(f"wrote {write_report(args.out, title=spec.name)}")
    return 1 if summary.errors else 0


if __name__ == "__main__":  # python -m planner.sweep.cli SPEC --out DIR
    sys.exit(main())
