"""What the example scripts share: the command line (``--small``, ``--out``) and matplotlib."""

from __future__ import annotations

import argparse
import pathlib

__all__ = ["arguments", "pyplot"]


def arguments(description: str) -> argparse.Namespace:
    """Parse ``--small`` (a quick run, as the tests do) and ``--out DIR`` (figures)."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--small", action="store_true",
                        help="fewer boids and a shorter run (a few seconds)")
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out"),
                        help="directory for the figures (default: out)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    return args


def pyplot():
    """matplotlib.pyplot with a non-interactive backend (``pip install -e ".[plot]"``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
