"""The Python snippets of the user guide run (in a scratch directory, in page order)."""

from __future__ import annotations

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
PAGES = sorted((ROOT / "docs" / "guide").glob("*.md"))


def test_guide_pages_exist():
    names = {p.stem for p in PAGES}
    assert {"install", "first_plan", "first_flock", "mathematics", "verification",
            "baselines", "performance"} <= names


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.stem)
def test_guide_snippets_run(page, tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", page.read_text(), re.S)
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": f"guide_{page.stem}"}
    for block in blocks:
        exec(compile(block, str(page), "exec"), namespace)
