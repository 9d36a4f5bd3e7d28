"""The cart-pendulum animation as a learner sees it in JupyterLab and in the book.

JupyterLab 4 renders a notebook in windows and may insert an output's HTML before (or
without) running its script, so the player must show its first frame from the HTML
alone: the ``<img>`` carries frame 0 as its ``src``, and the whole output stays small
(every notebook that embeds one should remain well under 1 MB).
"""

from __future__ import annotations

import re

import numpy as np
import pytest

pytest.importorskip("IPython")

import koopedu as ke  # noqa: E402


def _html(n_frames=25):
    pend = ke.CartPendulum()
    X = pend.simulate([0.0, 0.0, 0.3, 0.0], np.zeros((1, 250)), 0.01)
    return ke.plotting.cart_pendulum_animation(X, 0.01, length=pend.params.l,
                                               n_frames=n_frames).data


def test_first_frame_is_in_the_img_tag_without_javascript():
    html = _html()
    img = re.search(r"<img id=\"_anim_img(\w+)\"([^>]*)>", html)
    assert img is not None, "no player image in the HTML"
    src = re.search(r"src=\"(data:image/png;base64,[^\"]+)\"", img.group(2))
    assert src is not None, "the player's <img> has no src: 0 px high until Play is clicked"
    first = re.search(r"frames\[0\] = \"(data:image/png;base64,[^\"]+)\"", html)
    assert first is not None and first.group(1) == src.group(1)


def test_player_output_is_small():
    html = _html()
    assert len(html.encode()) < 1_000_000
    assert html.count("frames[") >= 25


def test_player_loads_nothing_from_the_network():
    """Offline classrooms: no stylesheet or script from a CDN (matplotlib links Font
    Awesome from one for its buttons); the buttons are plain text symbols instead."""
    html = _html()
    assert re.search(r"(href|src)=\"(https?:)?//", html) is None
    assert "fa fa-" not in html
    assert html.count("<button") == 9
