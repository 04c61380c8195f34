"""Shared test configuration: Hypothesis profiles.

``ci`` (the default) keeps the whole suite to a few minutes on two cores; ``thorough`` is for
long verification runs: ``HYPOTHESIS_PROFILE=thorough pytest``.
"""

import os
import pathlib
import sys

from hypothesis import HealthCheck, settings

settings.register_profile(
    "ci", max_examples=40, deadline=None, derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile(
    "thorough", max_examples=1000, deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# ``tests`` is a package (so that test modules in its subpackages may share basenames);
# the flat modules still import their siblings by plain name (``from test_planner import
# ...``), so the folder goes on the path -- last, so that it never shadows the library.
_HERE = str(pathlib.Path(__file__).resolve().parent)
if _HERE not in sys.path:
    sys.path.append(_HERE)
