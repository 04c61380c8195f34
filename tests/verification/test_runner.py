"""The report runner: JSON schema, markdown table, exit status, crashes reported not raised."""

import json

from hypothesis import strategies as st

from verification.claim import HOLDS, Claim, passed, undecided
from verification.runner import ERROR, main, run_claim, write_report


def _claim(check, verdict=HOLDS, name="Toy"):
    return Claim(name=name, paper="words", statement="statement", check=check,
                 strategy=lambda prof: st.integers(0, 100), verdict=verdict)


def test_crashing_check_is_an_error_not_a_verdict():
    def boom(x):
        raise RuntimeError("broken check")

    res = run_claim(_claim(boom), "ci", max_examples=5)
    assert res.verdict == ERROR and "broken check" in res.error


def test_search_finds_and_shrinks_a_counterexample():
    from verification.claim import failed

    res = run_claim(_claim(lambda x: failed("big", x=x) if x >= 17 else passed()), "ci",
                    max_examples=200)
    assert res.verdict == "counterexample"
    assert res.counterexample["example"] == 17  # shrunk to the boundary
    assert res.found_by == "search"


def test_mostly_undecided_is_inconclusive():
    res = run_claim(_claim(lambda x: undecided("no") if x % 10 else passed()), "ci",
                    max_examples=50)
    assert res.verdict == "inconclusive"
    assert res.undecided > res.examples / 2


def test_report_files(tmp_path):
    res = [run_claim(_claim(lambda x: passed()), "ci", max_examples=3)]
    js, md = write_report(res, tmp_path, profile="ci", seconds=1.0)
    doc = json.loads(js.read_text())
    row = doc["claims"][0]
    for key in ("claim", "statement", "verdict", "examples", "counterexample", "seconds"):
        assert key in row
    assert row["counterexample"] is None and row["verdict"] == HOLDS
    assert "| Toy | **holds** |" in md.read_text()


def test_main_runs_selected_claims_and_exits_zero(tmp_path):
    status = main(["--profile", "ci", "--out", str(tmp_path), "--claim", "theorem 2 (proof",
                   "--claim-prefix"])
    assert status == 0
    doc = json.loads((tmp_path / "report.json").read_text())
    assert [c["claim"] for c in doc["claims"]] == ["Theorem 2 (proof step)"]
    assert doc["claims"][0]["verdict"] == "counterexample"
    assert (tmp_path / "report.md").exists()


def test_main_exits_nonzero_when_a_check_crashes(tmp_path, monkeypatch):
    import verification.claims as claims

    def boom(x):
        raise ValueError("crash")

    monkeypatch.setattr(claims, "ALL_CLAIMS", (_claim(boom, name="Crash"),))
    assert main(["--out", str(tmp_path)]) == 1
    doc = json.loads((tmp_path / "report.json").read_text())
    assert doc["claims"][0]["verdict"] == ERROR
