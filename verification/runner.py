"""Run every claim under a profile and write ``report.json`` and ``report.md``.

For each claim the runner first checks the pinned examples, then lets Hypothesis search the
claim's strategy for an example on which the check fails, and shrinks the first one it
finds. The verdict is

* ``counterexample`` -- some example (searched or pinned) failed; the shrunk one is reported;
* ``inconclusive`` -- none failed, but more than :data:`~verification.tolerances.UNDECIDED_LIMIT`
  of the examples could not establish the claim's hypotheses;
* ``holds`` -- none failed in the searched space (the report gives how many examples).

A check that raises is an ``error``: the run still completes and writes its report, and the
command exits non-zero.
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import json
import logging
import math
import os
import pathlib
import time
import traceback
import zlib
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from hypothesis import HealthCheck, Phase, given, seed, settings

from primitives.trajectory import Trajectory

from .claim import COUNTEREXAMPLE, FAIL, HOLDS, INCONCLUSIVE, UNDECIDED, Claim
from .profiles import Profile, get_profile
from .tolerances import UNDECIDED_LIMIT

__all__ = ["ERROR", "ClaimResult", "run_claim", "run", "select_claims", "to_jsonable",
           "write_report", "build_parser", "main"]

ERROR = "error"

_log = logging.getLogger(__name__)

#: How many reasons for undecided examples a result keeps (the first ones met).
_MAX_NOTES = 5


@dataclasses.dataclass(frozen=True, slots=True)
class ClaimResult:
    """The outcome of one claim's run (one row of the report)."""

    claim: str
    statement: str
    paper: str
    verdict: str
    recorded: str
    examples: int
    undecided: int
    counterexample: Any
    found_by: str | None
    seconds: float
    error: str | None = None
    undecided_details: tuple[str, ...] = ()

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


class _Violation(Exception):
    def __init__(self, example, outcome):
        super().__init__(outcome.detail)
        self.example = example
        self.outcome = outcome


def to_jsonable(x: Any) -> Any:
    """A JSON-friendly rendering of an example (dataclasses, arrays, trajectories)."""
    if isinstance(x, Trajectory):
        return {"kinds": list(x.kinds), "breaks": x.breaks.tolist(),
                "pieces": x.polynomial_pieces()[1].tolist() if x.is_polynomial else None}
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        out = {"type": type(x).__name__}
        for f in dataclasses.fields(x):
            out[f.name] = to_jsonable(getattr(x, f.name))
        return out
    if isinstance(x, np.ndarray):
        return to_jsonable(x.tolist())
    if isinstance(x, np.generic):
        return to_jsonable(x.item())
    if isinstance(x, dict):
        return {str(k): to_jsonable(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [to_jsonable(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return str(x)
    if isinstance(x, bool | int | float | str) or x is None:
        return x
    return repr(x)


def _report_example(example, outcome, label: str | None = None) -> dict:
    out = {"detail": outcome.detail, "measured": to_jsonable(outcome.data),
           "example": to_jsonable(example)}
    if label is not None:
        out["pinned"] = label
    return out


def run_claim(claim: Claim, profile: str | Profile = "ci", *, rng_seed: int | None = None,
              max_examples: int | None = None) -> ClaimResult:
    """Check the pinned examples of ``claim``, search its strategy, and return the verdict."""
    prof = get_profile(profile)
    n_examples = claim.examples_for(prof) if max_examples is None else int(max_examples)
    start = time.perf_counter()
    stats = {"examples": 0, "undecided": 0, "failing": False, "shrinks": 0}
    pinned_fail = None
    notes: list[str] = []

    def _note(out) -> None:
        if len(notes) < _MAX_NOTES:
            notes.append(out.detail)

    try:
        for pin in claim.pinned:
            ex = pin.build()
            out = claim.check(ex)
            stats["examples"] += 1
            if out.status == FAIL and pinned_fail is None:
                pinned_fail = _report_example(ex, out, pin.label)
            elif out.status == UNDECIDED:
                stats["undecided"] += 1
                _note(out)

        failing_keys: set[str] = set()
        shrink_budget = claim.shrink_calls(prof)

        def probe(ex):
            if stats["failing"]:
                key = repr(ex)
                if key not in failing_keys and stats["shrinks"] >= shrink_budget:
                    return  # shrink budget spent: only known failures still fail
                stats["shrinks"] += 1
            out = claim.check(ex)
            if not stats["failing"]:
                stats["examples"] += 1
                if out.status == UNDECIDED:
                    stats["undecided"] += 1
                    _note(out)
            if out.status == FAIL:
                stats["failing"] = True
                failing_keys.add(repr(ex))
                raise _Violation(ex, out)

        cfg = settings(max_examples=n_examples, database=None, deadline=None,
                       derandomize=prof.derandomize and rng_seed is None,
                       suppress_health_check=list(HealthCheck),
                       phases=(Phase.generate, Phase.shrink), report_multiple_bugs=False,
                       print_blob=False)
        search = cfg(given(claim.strategy(prof))(probe))
        if rng_seed is not None:
            search = seed(rng_seed + zlib.crc32(claim.name.encode()))(search)
        found = None
        try:
            search()
        except _Violation as v:
            found = _report_example(v.example, v.outcome)
    except Exception:  # the check itself crashed: report it, never a verdict
        return ClaimResult(claim.name, claim.statement, claim.paper, ERROR, claim.verdict,
                           stats["examples"], stats["undecided"], None, None,
                           time.perf_counter() - start, traceback.format_exc())
    if found is not None:
        verdict, cex, by = COUNTEREXAMPLE, found, "search"
    elif pinned_fail is not None:
        verdict, cex, by = COUNTEREXAMPLE, pinned_fail, "pinned"
    elif stats["examples"] and stats["undecided"] > UNDECIDED_LIMIT * stats["examples"]:
        verdict, cex, by = INCONCLUSIVE, None, None
    else:
        verdict, cex, by = HOLDS, None, None
    return ClaimResult(claim.name, claim.statement, claim.paper, verdict, claim.verdict,
                       stats["examples"], stats["undecided"], cex, by,
                       time.perf_counter() - start, None, tuple(notes))


def run(claims: Sequence[Claim], profile: str | Profile = "ci", *,
        rng_seed: int | None = None, log: Callable[[ClaimResult], object] | None = None,
        max_examples: int | None = None) -> list[ClaimResult]:
    """Run ``claims`` one after another; ``log(result)`` is called after each.

    ``max_examples``, when given, replaces the profile's number of searched examples for
    every claim (see :func:`run_claim`).
    """
    out = []
    for claim in claims:
        res = run_claim(claim, profile, rng_seed=rng_seed, max_examples=max_examples)
        _log.debug("%s: %s, %d examples, %.1f s", res.claim, res.verdict, res.examples,
                   res.seconds)
        out.append(res)
        if log is not None:
            log(res)
    return out


def select_claims(claims: Sequence[Claim], names: Sequence[str], *,
                  prefix: bool = False) -> list[Claim]:
    """The claims named in ``names``, in the order of ``claims``.

    Names match case-insensitively (surrounding blanks ignored): exactly, or as the start
    of a claim's name when ``prefix`` is true.

    Raises
    ------
    ValueError
        When a name matches no claim; the message lists the closest claim names.
    """
    def key(text: str) -> str:
        return " ".join(str(text).split()).casefold()

    picked: set[str] = set()
    for name in names:
        want = key(name)
        hits = [c.name for c in claims
                if (key(c.name).startswith(want) if prefix else key(c.name) == want)]
        if not hits:
            by_key = {key(c.name): c.name for c in claims}
            close = difflib.get_close_matches(want, list(by_key), n=5, cutoff=0.5)
            close += [k for k in by_key if k.startswith(want) and k not in close]
            hint = (f"; close names: {', '.join(repr(by_key[k]) for k in close[:5])}"
                    if close else "")
            how = "starts" if prefix else "is"
            raise ValueError(f"no claim {how} {name!r} (case-insensitive){hint}; "
                             f"--list shows them all")
        picked.update(hits)
    return [c for c in claims if c.name in picked]


def _md_cell(text: str) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def write_report(results: Sequence[ClaimResult], out_dir: str | os.PathLike[str], *, profile: str,
                 seconds: float) -> tuple[pathlib.Path, pathlib.Path]:
    """Write ``report.json`` (machine-readable) and ``report.md`` (a table) into ``out_dir``."""
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    doc = {"profile": profile, "seconds": seconds,
           "claims": [to_jsonable(r.as_dict()) for r in results]}
    js = out / "report.json"
    js.write_text(json.dumps(doc, indent=2))
    lines = [f"# Verification report (profile `{profile}`, {seconds:.1f} s)", "",
             "| claim | verdict | recorded | examples | undecided | seconds | counterexample |",
             "|---|---|---|---:|---:|---:|---|"]
    for r in results:
        cex = "" if r.counterexample is None else _md_cell(r.counterexample["detail"])
        if r.error:
            cex = "check crashed: " + _md_cell(r.error.strip().splitlines()[-1])
        lines.append(f"| {r.claim} | **{r.verdict}** | {r.recorded} | {r.examples} | "
                     f"{r.undecided} | {r.seconds:.1f} | {cex} |")
    lines += ["", "## Statements", ""]
    for r in results:
        lines += [f"### {r.claim}", "", f"*Paper:* {_md_cell(r.paper)}", "",
                  f"*Checked:* {_md_cell(r.statement)}", ""]
    md = out / "report.md"
    md.write_text("\n".join(lines) + "\n")
    return js, md


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def build_parser(prog: str = "python -m verification") -> argparse.ArgumentParser:
    """The parser of ``python -m verification`` / ``cdflock verify``."""
    parser = argparse.ArgumentParser(prog=prog,
                                     description="Check the paper's claims and write a report.")
    parser.add_argument("--profile", default="ci", choices=["ci", "thorough"],
                        help="search effort: ci (fast, the default) or thorough")
    parser.add_argument("--out", default="verification-report", help="output directory")
    parser.add_argument("--claim", action="append", default=None, metavar="NAME",
                        help="run only the claim of this name, any case (repeatable; "
                        "--list shows the names)")
    parser.add_argument("--claim-prefix", "--prefix", dest="prefix", action="store_true",
                        help="--claim NAME also runs every claim whose name starts with NAME")
    parser.add_argument("--max-examples", type=_positive_int, default=None, metavar="N",
                        help="search N examples per claim instead of the profile's number")
    parser.add_argument("--seed", type=int, default=None, help="seed of the search")
    parser.add_argument("--list", action="store_true", help="list the claims and exit")
    noise = parser.add_mutually_exclusive_group()
    noise.add_argument("--quiet", action="store_true", help="log warnings only")
    noise.add_argument("--verbose", action="store_true", help="debug log on stderr")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m verification --profile ci|thorough --out DIR [--claim NAME ...]``.

    ``--claim`` matches a claim's name case-insensitively and exactly (``--claim-prefix``:
    as a prefix); ``--max-examples N`` overrides the profile's number of examples. Returns
    0 when every check ran (whatever the verdicts), 1 when a check crashed.
    """
    from .claims import ALL_CLAIMS

    parser = build_parser()
    args = parser.parse_args(None if argv is None else list(argv))
    level = logging.DEBUG if args.verbose else logging.WARNING if args.quiet else logging.INFO
    logging.basicConfig(level=level, format="%(name)s: %(message)s")
    logging.getLogger("verification").setLevel(level)
    claims = list(ALL_CLAIMS)
    if args.list:
        for c in claims:
            print(f"{c.name}: recorded {c.verdict}")
        return 0
    if args.claim:
        try:
            claims = select_claims(claims, args.claim, prefix=args.prefix)
        except ValueError as exc:
            parser.error(str(exc))
    t0 = time.perf_counter()

    def log(r: ClaimResult) -> None:
        flag = "" if r.verdict == r.recorded else f"  (recorded: {r.recorded})"
        print(f"{r.claim:<34} {r.verdict:<15} {r.examples:>5} examples {r.seconds:7.1f} s{flag}",
              flush=True)

    results = run(claims, args.profile, rng_seed=args.seed, log=log,
                  max_examples=args.max_examples)
    seconds = time.perf_counter() - t0
    js, md = write_report(results, args.out, profile=args.profile, seconds=seconds)
    print(f"wrote {js} and {md}")
    return 1 if any(r.verdict == ERROR for r in results) else 0
