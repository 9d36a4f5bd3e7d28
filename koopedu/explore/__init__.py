"""Explorers: the computations behind the course's interactive widgets.

Each explorer is a library function (tested in pytest) plus a small ipywidgets UI; a
notebook always draws the static figure of the default setting and shows the widget in
addition where a widget frontend is running (:func:`widgets_available`).
"""

from __future__ import annotations

from . import prediction
from ._widgets import widgets_available

__all__ = ["prediction", "widgets_available"]
