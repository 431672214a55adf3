import builtins
import math

import numpy as np
import pytest
from PIL import Image

from totter.game import PART_HALF_EXTENTS as HALF_EXTENTS
from totter.game import PARTS, Game, rollout
from totter.render import (
    draw_frame,
    frame_indices,
    look,
    render_frames,
    save_gif,
    save_mp4,
    save_video,
)

SKIN = np.array(look.rgb(look.KIT["skin"]))


def test_every_part_has_its_box():
    assert set(HALF_EXTENTS) == set(PARTS)
    assert HALF_EXTENTS["torso"] == (3.275, 1.425)
    assert HALF_EXTENTS["rightFoot"] == (1.35, 0.725)


def _alone(part: str, angle: float) -> np.ndarray:
    """Where a part drawn alone (in mid-air, turned by ``angle``) differs from the scene."""
    torso = Game().bodies[PARTS.index("torso")]
    empty = np.full((len(PARTS), 6), np.nan)
    empty[PARTS.index("torso"), :2] = torso[:2]  # the camera's place; no angle: not drawn
    only = empty.copy()
    only[PARTS.index(part), :3] = (torso[0], -3.0, angle)
    scene = np.asarray(draw_frame(empty, width=1280, height=800)).astype(int)
    drawn = np.asarray(draw_frame(only, width=1280, height=800)).astype(int)
    return np.abs(drawn - scene).sum(axis=2) > 30


@pytest.mark.parametrize(
    "part", ["torso", "head", "leftThigh", "rightCalf", "leftArm", "rightForearm", "leftFoot"]
)
def test_each_part_is_drawn_in_its_bodys_size_and_turn(part):
    # Drawn alone at 40 px per unit (1280 px wide), the part covers its box: 2 hx by 2 hy
    # units level, 2 hy by 2 hx turned a quarter (clockwise on screen: +x to +y).
    hx, hy = HALF_EXTENTS[part]
    for angle, (w, h) in ((0.0, (hx, hy)), (math.pi / 2, (hy, hx))):
        mask = _alone(part, angle)
        cols, rows = np.nonzero(mask.any(axis=0))[0], np.nonzero(mask.any(axis=1))[0]
        width, height = (cols.max() - cols.min()) / 40, (rows.max() - rows.min()) / 40
        assert 2 * w * 0.85 <= width <= 2 * w * 1.3, (angle, width, w)
        assert 2 * h * 0.85 <= height <= 2 * h * 1.3, (angle, height, h)


def test_draw_frame_at_spawn():
    img = draw_frame(Game().bodies)
    assert img.size == (640, 400) and img.mode == "RGB"
    px = np.asarray(img)
    assert len(np.unique(px.reshape(-1, 3), axis=0)) > 20
    assert (px == SKIN).all(axis=2).sum() > 500  # the runner's skin
    small = draw_frame(Game().bodies, width=320, height=200)
    assert small.size == (320, 200)


def test_camera_follows_the_torso():
    g = Game()
    b = g.bodies.copy()
    far = b.copy()
    far[:, 0] += 500.0  # the same pose at the hurdle
    a, c = np.asarray(draw_frame(b)), np.asarray(draw_frame(far))
    # The runner stays in view (same pixel count of its skin colour), the scene changes.
    assert (a == SKIN).all(axis=2).sum() == pytest.approx((c == SKIN).all(axis=2).sum(), rel=0.05)
    assert not np.array_equal(a, c)


def test_bad_bodies():
    with pytest.raises(ValueError, match=r"\(12, 6\)"):
        draw_frame(np.zeros((11, 6)))


def test_frame_indices():
    assert frame_indices(10, 3) == [0, 3, 6, 9, 10]
    assert frame_indices(9, 3) == [0, 3, 6, 9]
    assert frame_indices(0) == [0]
    with pytest.raises(ValueError):
        frame_indices(5, 0)


def test_gif_has_the_expected_frames(tmp_path):
    res = rollout([np.array([8] * 9 + [1] * 9, dtype=np.uint8)], 60, trace=True)
    n = int(res.updates[0])
    frames = render_frames(res.trace[0], n, stride=4, width=160, height=100)
    assert len(frames) == len(frame_indices(n, 4))
    path = save_gif(frames, tmp_path / "run.gif", fps=7.5)
    with Image.open(path) as gif:
        assert gif.n_frames == len(frames)
        assert gif.size == (160, 100)
    # NaN states after the end are not drawn: the default end is the last finite state.
    assert len(render_frames(res.trace[0], stride=4, width=160, height=100)) == len(frames)


def test_mp4_without_imageio_names_the_extra(monkeypatch, tmp_path):
    real_import = builtins.__import__

    def fake_import(name, *args, **kwargs):
        if name == "imageio_ffmpeg":
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake_import)
    frame = draw_frame(Game().bodies, width=64, height=40)
    with pytest.raises(RuntimeError, match=r"totter\[video\]"):
        save_mp4([frame], tmp_path / "x.mp4")
    with pytest.raises(ValueError, match="unknown video format"):
        save_video([frame], tmp_path / "x.avi")


def test_a_ghost_is_drawn_faded_behind_the_runner():
    spawn = Game().bodies
    alone = np.asarray(draw_frame(spawn))
    beside = spawn.copy()
    beside[:, 0] += 6.0  # the same pose a little ahead
    raced = np.asarray(draw_frame(spawn, ghost=beside))
    # The runner's own colours are all still there; the ghost adds pixels that are
    # neither the scene's nor the runner's solid colours (blended toward the sky).
    assert (raced == SKIN).all(axis=2).sum() >= 0.8 * (alone == SKIN).all(axis=2).sum()
    changed = np.any(raced != alone, axis=2)
    assert changed.sum() > 500
    assert not (raced[changed] == SKIN).all(axis=1).any()


@pytest.mark.parametrize("mask", [0b1000, 0b0110, 0b0001, 0])
def test_the_hud_lights_the_keys_held(mask):
    img = np.asarray(draw_frame(Game().bodies, mask=mask)).astype(int)
    k = look.LAYOUT["keys"]
    on, off = (np.array(look.rgb(look.COLOURS[c])) for c in ("key_on", "key_off"))
    for i, (_, bit) in enumerate(look.HUD_KEYS):
        x = round(k["x"] + i * (k["size"] + k["gap"]) + 4)
        y = round(k["y"] + 4)
        corner = img[y : y + 4, x : x + 4]  # inside the cap, clear of its letter
        assert np.all(corner == (on if mask & bit else off)), (mask, bit)
