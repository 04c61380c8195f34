"""Every script in examples/ runs on its small sizes (``--small``) and does what it says."""

from __future__ import annotations

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"

#: script -> (figure it writes or None, text its output must contain)
EXPECTED = {
    "single_plan.py": ("single_plan.png", "status optimal"),
    "head_on.py": ("head_on.png", "collisions 0,"),
    "consensus.py": ("consensus.png", "terminal=centre-velocity"),
    "baselines.py": ("baselines.png", "CBF-QP"),
    "flock_3d.py": (None, "positions (17, 8, 3) (samples, N, d)"),
    "property_test.py": (None, "property held on 5 generated planning cases"),
}


def test_every_example_is_tested():
    scripts = {p.name for p in EXAMPLES.glob("*.py") if not p.name.startswith("_")}
    assert scripts == set(EXPECTED)


@pytest.mark.parametrize("script", sorted(EXPECTED))
def test_example_runs(script, tmp_path):
    figure, text = EXPECTED[script]
    if figure is not None:
        pytest.importorskip("matplotlib", reason="the figures need the plot extra")
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    env = dict(os.environ, PYTHONPATH=path, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(EXAMPLES / script), "--small", "--out",
                           str(tmp_path)], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert text in proc.stdout, proc.stdout
    if figure is not None:
        assert (tmp_path / figure).stat().st_size > 1000
