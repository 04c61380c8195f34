"""The documentation site builds with Sphinx, warnings (broken cross-references) as errors."""

from __future__ import annotations

import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def test_site_builds_without_warnings(tmp_path):
    pytest.importorskip("sphinx", reason="sphinx is in the docs extra (pip install -e '.[docs]')")
    out = tmp_path / "html"
    proc = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-E", "-q", "-b", "html",
         "-d", str(tmp_path / "doctrees"), str(ROOT / "docs"), str(out)],
        cwd=ROOT, capture_output=True, text=True, timeout=300)
    warnings = [line for line in proc.stderr.splitlines() if "WARNING:" in line or "ERROR:" in line]
    assert proc.returncode == 0 and not warnings, proc.stderr[-4000:]
    for page in ("index", "guide/first_plan", "guide/examples", "api/index", "derivations",
                 "reports", "design",
                 "api/generated/primitives.arcs", "api/generated/planner.hybrid",
                 "api/generated/verification.strategies"):
        assert (out / f"{page}.html").is_file(), page
    # The notebook was executed: its figures and equations are in the page.
    derivations = (out / "derivations.html").read_text()
    assert "cell_output" in derivations
