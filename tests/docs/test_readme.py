"""README.md stays true: its quick-start commands are the ones CI runs, its snippet runs."""

import pathlib
import re

ROOT = pathlib.Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()


def test_readme_starts_with_the_two_commands():
    first = re.search(r"```bash\n(.*?)```", README, re.S).group(1).splitlines()
    assert first[0].startswith('pip install -e ".[plot]" && cdflock simulate --out')
    assert first[1].startswith('pip install -e ".[dev]" && python -m pytest')
    ci = (ROOT / ".ci" / "run").read_text()
    assert "python -m pytest" in ci and '".[dev]"' in ci


def test_readme_python_snippets_run(capsys):
    blocks = re.findall(r"```python\n(.*?)```", README, re.S)
    assert blocks
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {"__name__": "readme"})
    assert "optimal" in capsys.readouterr().out
