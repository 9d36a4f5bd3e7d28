"""The landing animation: frame 0 is an image without a script, the player is small."""

from __future__ import annotations

import json
import re
from types import SimpleNamespace

import numpy as np
import pytest

import koopedu as ke
from koopedu.plotting.landing_player import landing_animation_html, landing_frames


def _planar_run(K=41):
    t = np.linspace(0.0, 20.0, K)
    x = np.vstack([1000 * (1 - np.exp(-t / 5)), 3000 * (1 - t / 20) ** 2,
                   200 * np.exp(-t / 5), -300 * (1 - t / 20), 55e3 - 250 * t])
    u = np.vstack([np.full(K - 1, -2e5), np.linspace(4e5, 1.3e6, K - 1)])
    return SimpleNamespace(t=t, x=x, u=u, target=1000.0)


def test_frames_are_evenly_spaced_and_end_at_touchdown():
    run = _planar_run()
    idx = landing_frames(run, 11)
    assert idx[0] == 0 and idx[-1] == 40 and idx.size == 11
    assert landing_frames(SimpleNamespace(t=np.arange(3)), 30).tolist() == [0, 1, 2]
    with pytest.raises(ValueError, match="n_frames"):
        landing_frames(run, 1)


def test_first_frame_is_the_img_src_and_the_player_is_self_contained():
    html = landing_animation_html(_planar_run(), params=ke.LanderParams(), n_frames=12)
    img = re.search(r'<img id="[^"]+" src="(data:image/png;base64,[^"]+)"', html)
    assert img, "frame 0 must be the <img>'s src"
    frames = json.loads(re.search(r"var f=(\[.*?\]);", html).group(1))
    assert len(frames) == 12 and frames[0] == img.group(1)
    assert "://" not in html and "<script src" not in html   # no CDN, nothing fetched
    assert len(html.encode()) < 1_000_000


def test_vertical_run_and_bad_state_rows():
    K = 21
    t = np.linspace(0, 20, K)
    run = SimpleNamespace(t=t, x=np.vstack([3000 * (1 - t / 20), -150 + 0 * t, 55e3 - 200 * t]),
                          u=np.full((1, K - 1), 8e5), target=None)
    assert "data:image/png" in landing_animation_html(run, n_frames=4)
    with pytest.raises(ValueError, match="rows"):
        landing_animation_html(SimpleNamespace(t=t, x=np.zeros((4, K)), u=np.zeros((1, K - 1))))
