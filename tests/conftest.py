"""Shared pytest setup for the tests and for the kernels nbval starts for the notebooks.

The environment is set when this file is imported, before any test imports numpy or
matplotlib; the kernels inherit it:

- ``MPLBACKEND=Agg``: headless plotting;
- one BLAS thread per process (unless already set): under ``pytest -n 2`` two workers
  already fill two cores, and OpenBLAS's extra threads only spin (measured: the kernel
  CPU time of a notebook halves).
"""

from __future__ import annotations

import os
import sys

import pytest

os.environ["MPLBACKEND"] = "Agg"
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


@pytest.fixture(autouse=True)
def _close_figures():
    """Close every matplotlib figure a test opened."""
    yield
    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None:
        plt.close("all")
