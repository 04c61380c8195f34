"""``python -m verification`` / ``cdflock verify``: claim names, prefixes, --max-examples."""

import json

import pytest

from verification.claims import ALL_CLAIMS
from verification.runner import main, select_claims


@pytest.fixture(autouse=True)
def _restore_logging():
    """The commands configure logging; leave it as it was for the other tests."""
    import logging

    saved = {name: (logging.getLogger(name).level, list(logging.getLogger(name).handlers))
             for name in ("verification",)}
    yield
    for name, (level, handlers) in saved.items():
        logger = logging.getLogger(name)
        logger.setLevel(level)
        logger.handlers[:] = handlers


def test_claim_names_match_exactly_in_any_case():
    picked = select_claims(ALL_CLAIMS, ["theorem 1"])
    assert [c.name for c in picked] == ["Theorem 1"]  # not "Theorem 1 (symbolic reduction)"
    assert [c.name for c in select_claims(ALL_CLAIMS, ["  LEMMA   2 "])] == ["Lemma 2"]


def test_claim_prefix_matches_every_claim_that_starts_so():
    picked = select_claims(ALL_CLAIMS, ["theorem 1"], prefix=True)
    assert [c.name for c in picked] == ["Theorem 1 (symbolic reduction)", "Theorem 1"]


def test_unknown_claim_is_an_error_listing_close_names(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--claim", "Theorm 1"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "no claim is 'Theorm 1'" in err and "'Theorem 1'" in err
    with pytest.raises(ValueError, match="close names: .*'Theorem 2'"):
        select_claims(ALL_CLAIMS, ["theorem"])  # a prefix, but exact matching is the default


@pytest.mark.parametrize("flag", ["--claim-prefix", "--prefix"])
def test_prefix_flag_and_max_examples_reach_the_run(tmp_path, flag):
    status = main(["--out", str(tmp_path), "--claim", "lemma 2 (CORR", flag,
                   "--max-examples", "2", "--quiet"])
    assert status == 0
    doc = json.loads((tmp_path / "report.json").read_text())
    assert [c["claim"] for c in doc["claims"]] == ["Lemma 2 (corrected step)"]
    assert doc["claims"][0]["examples"] == 2  # the ci profile searches 40


def test_max_examples_must_be_a_positive_integer(capsys):
    with pytest.raises(SystemExit):
        main(["--max-examples", "0"])
    assert "--max-examples: expected a positive integer, got '0'" in capsys.readouterr().err
