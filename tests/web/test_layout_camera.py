"""The ``/qwop-layout`` test page draws each update with the camera of the update before,
as the real page does (no browser needed: the session's frames say what is drawn)."""

from __future__ import annotations

from totter.game import Game
from totter.web.layout import LayoutSession


def test_each_frame_shows_the_camera_of_the_update_before():
    session = LayoutSession()
    for _ in range(3):  # updates before the first click: the camera stays put
        assert session.update(9, False)["cam"] == Game().camera_x
    alone = Game(pre_click_updates=3)
    cameras = [alone.camera_x]
    frames = []
    for k in range(80):
        mask = (9, 6, 8, 10)[k // 10 % 4]
        frames.append(session.update(mask, True))
        alone.step(mask)
        cameras.append(alone.camera_x)
    assert [f["u"] for f in frames] == list(range(1, 81))
    assert [f["cam"] for f in frames] == cameras[:-1]  # the picture after k+1: camera after k
    assert cameras[1] != cameras[0] and len(set(cameras)) > 40  # the camera does move


def test_a_restart_draws_the_fresh_games_camera():
    session = LayoutSession()
    for _ in range(60):
        session.update(8, True)
    session.reset()
    assert session.layout_frame()["cam"] == Game().camera_x
