"""Explorers: small library functions behind the course's interactive widgets.

Each explorer's computation is a plain function tested in pytest; the widget around it
(ipywidgets, imported only when a widget is built) redraws on a change of its controls, and
the notebook cell also shows a static figure of the default setting, for a rendered book or
a run without a kernel. ``koopedu.explore.control``: Koopman MPC's horizon, weights and bounds
against closed-loop tracking and time per step (units 05-06).
"""

from . import control

__all__ = ["control"]
