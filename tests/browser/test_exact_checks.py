"""The track check of exact play against the camera the page draws (no browser needed)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from PIL import Image

from totter.browser.exact_checks import LostStepError, check_track_move


def _ground(shift: int) -> Image.Image:
    """A half-size picture whose ground (its bottom tenth) is textured, moved right."""
    rng = np.random.default_rng(9)
    img = np.full((200, 320), 150, np.uint8)
    img[176:] = rng.integers(40, 220, size=(24, 320))
    return Image.fromarray(np.roll(img, shift, axis=1)).convert("RGB")


def _play() -> SimpleNamespace:
    return SimpleNamespace(checks=0, inconclusive=0)


def test_the_track_moves_as_the_camera_of_the_update_before():
    """After update 61 the page shows the camera after update 60 (8 px on from 59), not
    after 61 (3 px on): the scene moves 4 half-size pixels left."""
    camera = np.zeros(70)
    camera[59:62] = (100.0, 108.0, 111.0)
    prediction = SimpleNamespace(camera_px=camera)
    play = _play()
    check_track_move(play, prediction, _ground(0), _ground(-4), 60)
    assert play.checks == 1
    # A picture already showing the camera after update 61 is a page a step ahead.
    with pytest.raises(LostStepError, match=r"update 61: the track moved \+2 px"):
        check_track_move(play, prediction, _ground(0), _ground(-1), 60)


def test_a_move_too_small_to_tell_is_not_checked():
    camera = np.zeros(70)
    camera[59:62] = (100.0, 101.0, 120.0)  # 1 px over update 60: half a half-size pixel
    play = _play()
    check_track_move(play, SimpleNamespace(camera_px=camera), _ground(0), _ground(-9), 60)
    assert play.checks == 0
