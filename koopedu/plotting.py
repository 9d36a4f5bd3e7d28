"""The figures the notebooks show. Each function returns a matplotlib ``Figure``.

States are rows and time is columns, as everywhere in koopedu.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np


# --- units 00-02: the operator, linear predictors ---

# --- unit 03: pendulum prediction ---

# --- units 04-06: MPC ---

# --- unit 07: lander ---
