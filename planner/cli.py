"""The ``cdflock`` command line.

``cdflock simulate`` runs a flock simulation -- the built-in default scenario when given no
arguments; every field of :class:`planner.FlockConfig` can be overridden by an option of the
same name (``--n 50 --policy periodic``), with the help text of the field's description in
the class docstring. Booleans take ``true/false/1/0/yes/no/on/off`` (any case), fields with a
fixed set of values list them as choices, ``--initial FILE`` reads the initial state
(:func:`read_initial`) and ``--controller`` picks the planner or one of the reactive
baselines, all run through the same loop (:func:`planner.simulate`). With ``--out DIR`` it
writes ``metrics.json``, the result file (``result.npz`` + ``result.json``), PNG figures, an
animated GIF and a short ``report.md``, and prints a summary table. The size of the run and,
after its first step, the expected wall time come from the library's log (``INFO``), which
the command shows on stderr unless ``--quiet``; ``--verbose`` shows ``DEBUG`` too.

Other subcommands are contributed by the packages above ``planner`` through the entry-point
group ``cdflock.commands`` (``cdflock verify`` comes from :mod:`verification`); each entry
point is a ``main(argv) -> int`` callable. ``planner`` itself never imports them.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import functools
import inspect
import json
import logging
import os
import pathlib
import re
import sys
import time
import typing
from collections.abc import Sequence
from importlib.metadata import PackageNotFoundError, entry_points, version
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # imported on use: the command line starts without the planner
    from planner.baselines import CBFQP, OlfatiSaber, Reynolds
    from planner.flock.config import FlockConfig

__all__ = [
    "BOOLEAN_WORDS",
    "CONTROLLERS",
    "main",
    "simulate_main",
    "build_simulate_parser",
    "config_from_args",
    "summary_rows",
    "parse_bool",
    "field_docs",
    "read_initial",
    "make_controller",
    "configure_logging",
    "package_version",
]

COMMAND_GROUP = "cdflock.commands"

#: Words a boolean option accepts (any case), and the value each stands for.
BOOLEAN_WORDS: dict[str, bool] = {"true": True, "false": False, "1": True, "0": False,
                                  "yes": True, "no": False, "on": True, "off": False}

#: ``--controller`` values: the planner (the default) and the reactive baselines.
CONTROLLERS: tuple[str, ...] = ("planner", "reynolds", "olfati-saber", "cbf-qp")

# Metrics shown in the printed summary (key in metrics.json, label).
SUMMARY = (
    ("final_polarization", "final polarization"),
    ("mean_velocity_correlation", "mean velocity correlation"),
    ("min_distance", "min distance (exact along the motion)"),
    ("collisions", "collisions (exact)"),
    ("max_g", "largest g_i = |p_i - c_i|^2 - D^2"),
    ("violated_fraction", "fraction of boid-time with g_i > 0"),
    ("slack_cost", "slack cost"),
    ("min_largest_component", "smallest largest k-NN component"),
    ("energy_total", "energy, whole flock"),
)


def package_version() -> str:
    """The installed ``cdflock`` distribution's version (``"unknown"`` when not installed)."""
    try:
        return version("cdflock")
    except PackageNotFoundError:
        return "unknown"


def parse_bool(text: str) -> bool:
    """A boolean option's value: one of :data:`BOOLEAN_WORDS`, in any case.

    Raises
    ------
    argparse.ArgumentTypeError
        For any other word; argparse reports it with the option's name.
    """
    try:
        return BOOLEAN_WORDS[str(text).strip().lower()]
    except KeyError:
        raise argparse.ArgumentTypeError(
            f"expected one of {'/'.join(BOOLEAN_WORDS)} (any case), got {text!r}") from None


def _parse_optional_float(text: str) -> float | None:
    return None if text.lower() in {"none", "inf", "off"} else float(text)


def _parse_optional_int(text: str) -> int | None:
    return None if text.lower() == "none" else int(text)


_ENTRY = re.compile(r"^(?P<names>[A-Za-z_][\w, ]*?)\s*:\s*(?P<type>.*)$")


@functools.cache
def field_docs() -> dict[str, tuple[str, str]]:
    """``{field: (type, description)}`` from the ``Parameters`` section of FlockConfig's
    docstring (numpydoc; ``"a, b : float"`` documents both), parsed once."""
    from planner.flock.config import FlockConfig

    lines = inspect.cleandoc(FlockConfig.__doc__ or "").splitlines()
    out: dict[str, tuple[str, str]] = {}
    inside = False
    current: list[str] = []
    for q, line in enumerate(lines):
        nxt = lines[q + 1] if q + 1 < len(lines) else ""
        if not line.startswith(" ") and set(nxt.strip()) == {"-"} and line.strip():
            inside = line.strip() in {"Parameters", "Attributes"}
            continue
        if not inside or set(line.strip()) == {"-"}:
            continue
        match = _ENTRY.match(line) if line and not line.startswith(" ") else None
        if match:
            names = [n.strip() for n in match["names"].split(",")]
            current = [match["type"].strip(), ""]
            for name in names:
                out[name] = current  # shared list: later description lines fill all
        elif line.startswith(" ") and current:
            current[1] = (current[1] + " " + line.strip()).strip()
    return {name: (t, d) for name, (t, d) in out.items()}


def _choices(type_text: str) -> tuple[str, ...] | None:
    """The values of a numpydoc set type ``{"a", "b"}``, else ``None``."""
    if type_text.startswith("{") and type_text.endswith("}"):
        return tuple(re.findall(r"[\"']([^\"']+)[\"']", type_text))
    return None


def _help(description: str, default) -> str:
    text = re.sub(r"``([^`]*)``", r"\1", description)
    text = re.sub(r":\w+:`~?([^`]*)`", r"\1", text).replace("%", "%%")
    return f"{text} (default: {default!r})"


def _field_type(hint):
    args = set(typing.get_args(hint))
    if hint is bool:
        return parse_bool, "{true,false}"
    if hint is int:
        return int, None
    if hint is float:
        return float, None
    if args and float in args and type(None) in args:
        return _parse_optional_float, "FLOAT|none"
    if args and int in args and type(None) in args:
        return _parse_optional_int, "INT|none"
    return str, None


def build_simulate_parser(prog: str = "cdflock simulate") -> argparse.ArgumentParser:
    """Parser whose options are exactly the fields of :class:`planner.FlockConfig`.

    Every field's help is its description in the FlockConfig docstring (:func:`field_docs`)
    and its default; set-valued fields (``{"knn", "fixed"}``) get those ``choices``;
    booleans are parsed by :func:`parse_bool`; ``initial`` is ``--initial FILE``
    (:func:`read_initial`).
    """
    from planner import FlockConfig

    parser = argparse.ArgumentParser(
        prog=prog, description="Simulate a constraint-driven flock (default scenario when "
        "no option is given) and write its report and pictures.")
    parser.add_argument("--version", action="version", version=f"cdflock {package_version()}")
    parser.add_argument("--out", type=pathlib.Path, default=None,
                        help="directory for metrics.json, result files, PNG figures and a GIF")
    parser.add_argument("--no-gif", action="store_true", help="skip the animated GIF")
    parser.add_argument("--controller", choices=CONTROLLERS, default="planner",
                        help="the planner (constraint-driven MPC, the default) or a reactive "
                        "baseline of planner.baselines built from the scenario, all through "
                        "the same simulation loop")
    noise = parser.add_mutually_exclusive_group()
    noise.add_argument("--quiet", action="store_true",
                       help="no progress bar and no log but warnings")
    noise.add_argument("--verbose", action="store_true", help="debug log on stderr")
    hints = typing.get_type_hints(FlockConfig)
    docs = field_docs()
    defaults = FlockConfig()
    for field in dataclasses.fields(FlockConfig):
        type_text, description = docs.get(field.name, ("", ""))
        flag = f"--{field.name.replace('_', '-')}"
        if field.name == "initial":
            parser.add_argument(flag, dest="initial", type=pathlib.Path, default=None,
                                metavar="FILE", help=_help(
                                    description + " On the command line: an .npz file with "
                                    "arrays positions and velocities, or a CSV file with a "
                                    "header and columns px,py[,pz],vx,vy[,vz]; n is then "
                                    "the number of rows.", None))
            continue
        choices = _choices(type_text)
        parse, metavar = _field_type(hints.get(field.name, field.type))
        extra = {"choices": choices} if choices else {"type": parse, "metavar": metavar}
        parser.add_argument(flag, dest=field.name, default=None,
                            help=_help(description, getattr(defaults, field.name)), **extra)
    return parser


def read_initial(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray]:
    """The initial state stored in ``path`` (an ``.npz`` or a ``.csv`` file).

    Parameters
    ----------
    path : str or path-like
        ``.npz``: arrays ``positions`` and ``velocities``, each of shape (n, d).
        ``.csv``: a header naming the columns ``px, py[, pz], vx, vy[, vz]`` (any order,
        any case) and one row per boid.

    Returns
    -------
    positions, velocities : ndarray, shape (n, d)

    Raises
    ------
    ValueError
        When the file is missing, of another kind, or lacks a column or an array, or a
        value is not a number.
    """
    path = pathlib.Path(path)
    if not path.is_file():
        raise ValueError(f"initial file {str(path)!r} does not exist")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        try:
            with np.load(path, allow_pickle=False) as data:
                missing = [k for k in ("positions", "velocities") if k not in data.files]
                if missing:
                    raise ValueError(f"initial file {str(path)!r} must hold arrays positions "
                                     f"and velocities, got {sorted(data.files)!r}")
                p = np.array(data["positions"], dtype=float)
                v = np.array(data["velocities"], dtype=float)
        except (OSError, EOFError) as exc:
            raise ValueError(f"initial file {str(path)!r} is not a readable .npz file: "
                             f"{exc}") from exc
    elif suffix == ".csv":
        p, v = _read_csv(path)
    else:
        raise ValueError(f"initial file must be .npz or .csv, got {str(path)!r}")
    if p.ndim != 2 or p.shape[1] not in (2, 3) or v.shape != p.shape:
        raise ValueError(f"initial file {str(path)!r}: positions and velocities must both "
                         f"have shape (n, 2) or (n, 3), got {p.shape} and {v.shape}")
    return p, v


def _read_csv(path: pathlib.Path) -> tuple[np.ndarray, np.ndarray]:
    with path.open(newline="") as fh:
        rows = [r for r in csv.reader(fh) if r and any(c.strip() for c in r)]
    if not rows:
        raise ValueError(f"initial file {str(path)!r} is empty")
    header = [c.strip().lower() for c in rows[0]]
    wanted = ["px", "py", "pz", "vx", "vy", "vz"] if "pz" in header or "vz" in header \
        else ["px", "py", "vx", "vy"]
    missing = [c for c in wanted if c not in header]
    if missing:
        raise ValueError(f"initial file {str(path)!r} must have a header with columns "
                         f"{','.join(wanted)}; missing {','.join(missing)} in {rows[0]!r}")
    cols = [header.index(c) for c in wanted]
    values = []
    for line, row in enumerate(rows[1:], start=2):
        try:
            values.append([float(row[c]) for c in cols])
        except (ValueError, IndexError):
            raise ValueError(f"initial file {str(path)!r}, line {line}: expected numbers in "
                             f"columns {','.join(wanted)}, got {row!r}") from None
    if not values:
        raise ValueError(f"initial file {str(path)!r} has a header but no rows")
    arr = np.array(values, dtype=float)
    d = len(wanted) // 2
    return arr[:, :d], arr[:, d:]


def config_from_args(args: argparse.Namespace) -> FlockConfig:
    """The default scenario with every option the user gave replacing its field.

    ``--initial FILE`` sets ``initial`` and, unless ``--n`` is given, ``n`` to the file's
    number of boids.
    """
    from planner import FlockConfig

    changes = {f.name: getattr(args, f.name) for f in dataclasses.fields(FlockConfig)
               if f.name != "initial" and getattr(args, f.name, None) is not None}
    path = getattr(args, "initial", None)
    if path is not None:
        p, v = read_initial(path)
        changes.setdefault("n", p.shape[0])
        changes["initial"] = (p, v)
        k = changes.get("k", FlockConfig().k)
        if "k" not in changes and k >= changes["n"]:
            raise ValueError(f"initial file {str(path)!r} holds {p.shape[0]} boids, no more "
                             f"than the default k = {k}: give --k below {p.shape[0]}")
    return FlockConfig(**changes)


def make_controller(name: str, config: FlockConfig
                    ) -> Reynolds | OlfatiSaber | CBFQP | None:
    """The controller ``--controller name`` runs (``None`` for the planner, the default).

    ``"reynolds"``, ``"olfati-saber"`` and ``"cbf-qp"`` are the baselines of
    :mod:`planner.baselines` with their default parameters, built by ``from_config`` (the
    scenario's R, D, v_max, u_max and topology).
    """
    if name == "planner":
        return None
    from planner.baselines import CBFQP, OlfatiSaber, Reynolds

    table = {"reynolds": Reynolds, "olfati-saber": OlfatiSaber, "cbf-qp": CBFQP}
    if name not in table:
        raise ValueError(f"controller must be one of {', '.join(CONTROLLERS)}, got {name!r}")
    return table[name].from_config(config)


class _TqdmHandler(logging.StreamHandler):
    """Log records on stderr, written so that they do not tear a tqdm progress bar."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            from tqdm import tqdm

            tqdm.write(self.format(record), file=sys.stderr)
        except Exception:  # pragma: no cover - logging must never raise
            self.handleError(record)


def configure_logging(*, quiet: bool = False, verbose: bool = False) -> logging.Handler:
    """Show the library's log on stderr: ``INFO`` and up, ``WARNING`` and up when ``quiet``,
    ``DEBUG`` and up when ``verbose``. Replaces the handler an earlier call installed."""
    level = logging.DEBUG if verbose else logging.WARNING if quiet else logging.INFO
    handler = _TqdmHandler()
    handler.setFormatter(logging.Formatter("cdflock: %(message)s"))
    handler.set_name("cdflock-cli")
    for name in ("primitives", "planner", "verification", "cdflock"):
        logger = logging.getLogger(name)
        for old in [h for h in logger.handlers if h.get_name() == "cdflock-cli"]:
            logger.removeHandler(old)
        logger.addHandler(handler)
        logger.setLevel(level)
    return handler


def summary_rows(metrics: dict) -> list[tuple[str, str]]:
    """``(label, value)`` rows of the printed summary, for the metrics that are present."""
    rows = []
    for key, label in SUMMARY:
        if key in metrics and metrics[key] is not None:
            value = metrics[key]
            rows.append((label, f"{value:.4g}" if isinstance(value, float) else str(value)))
    return rows


def _table(rows: list[tuple[str, str]]) -> str:
    width = max((len(a) for a, _ in rows), default=0)
    return "\n".join(f"  {a.ljust(width)}  {b}" for a, b in rows)


def _write_outputs(result, out: pathlib.Path, *, gif: bool) -> list[pathlib.Path]:
    out.mkdir(parents=True, exist_ok=True)
    written = []
    metrics_path = out / "metrics.json"
    metrics_path.write_text(json.dumps(result.metrics, indent=2, sort_keys=True))
    written.append(metrics_path)
    result.save(out / "result")
    written += [out / "result.npz", out / "result.json"]
    from planner import plotting

    for name, draw in (("trajectories.png", plotting.plot_trajectories),
                       ("timeseries.png", plotting.plot_timeseries)):
        draw(result, out / name)
        written.append(out / name)
    if gif:
        written.append(pathlib.Path(plotting.animate(result, out / "flock.gif")))
    return written


def _report_md(config, result, rows, seconds: float, files) -> str:
    cfg = json.dumps(result.config, indent=2, sort_keys=True, default=str)
    lines = [
        "# cdflock flock simulation", "",
        f"{config.n} boids, k = {config.k}, R = {config.R}, D = {config.D}, "
        f"{config.duration} s simulated in {seconds:.1f} s of wall time "
        f"(controller {result.config.get('controller', '?')}).", "",
        "| metric | value |", "|---|---|",
        *[f"| {a} | {b} |" for a, b in rows], "",
        "Figures: " + ", ".join(f"`{p.name}`" for p in files if p.suffix in {".png", ".gif"}),
        "", "## Configuration", "", "```json", cfg, "```", "",
    ]
    return "\n".join(lines)


def simulate_main(argv: Sequence[str] | None = None) -> int:
    """``cdflock simulate``: run, summarise, and write the report when ``--out`` is given."""
    from planner.flock.loop import simulate

    parser = build_simulate_parser()
    args = parser.parse_args(argv)
    configure_logging(quiet=args.quiet, verbose=args.verbose)
    try:
        config = config_from_args(args)
        controller = make_controller(args.controller, config)
    except (TypeError, ValueError) as exc:
        parser.error(str(exc))
    start = time.perf_counter()
    result = simulate(config, progress=not args.quiet, controller=controller)
    seconds = time.perf_counter() - start
    rows = summary_rows(result.metrics)
    print(f"cdflock: {config.n} boids, {config.duration} s simulated in {seconds:.1f} s "
          f"({args.controller})")
    print(_table(rows))
    if args.out is not None:
        files = _write_outputs(result, args.out, gif=not args.no_gif)
        report = args.out / "report.md"
        report.write_text(_report_md(config, result, rows, seconds, files))
        print(f"wrote {report} and {len(files)} more files to {args.out}/")
    return 0


def _plugins() -> dict:
    return {ep.name: ep for ep in entry_points(group=COMMAND_GROUP)}


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``cdflock`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    plugins = _plugins()
    commands = ["simulate", *sorted(n for n in plugins if n != "simulate")]
    if argv and argv[0] == "--version":
        print(f"cdflock {package_version()}")
        return 0
    if not argv or argv[0] in {"-h", "--help"}:
        print("usage: cdflock [--version] {" + ",".join(commands) + "} [options]\n\n"
              "  simulate   run a flock simulation and write its report and pictures\n"
              + "".join(f"  {n:<10} see 'cdflock {n} --help'\n" for n in commands[1:]))
        return 0 if argv else 2
    name, rest = argv[0], argv[1:]
    if name == "simulate":
        return simulate_main(rest)
    if name in plugins:
        return int(plugins[name].load()(rest) or 0)
    print(f"cdflock: unknown command {name!r}; choose from {', '.join(commands)}",
          file=sys.stderr)
    return 2


if __name__ == "__main__":  # python -m planner.cli simulate ...
    sys.exit(main())
