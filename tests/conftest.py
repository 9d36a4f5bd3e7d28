"""Shared pytest setup: a headless matplotlib for tests and for nbval's kernels.

The environment variable is set when this file is imported, before any test imports
matplotlib; the kernels nbval starts for the notebooks inherit it.
"""

from __future__ import annotations

import os
import sys

import pytest

os.environ["MPLBACKEND"] = "Agg"


@pytest.fixture(autouse=True)
def _close_figures():
    """Close every matplotlib figure a test opened."""
    yield
    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None:
        plt.close("all")
