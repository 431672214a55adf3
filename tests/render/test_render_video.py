"""Videos play at game speed and end on the finish, stamped and held."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from totter.game import UPDATES_PER_SECOND
from totter.render import Clip, draw_film, frame_indices, gif_delays, look, render_run, save_gif
from totter.render.draw import END_HOLD_SECONDS, stamp_boxes


def gif_durations(path) -> list[int]:
    with Image.open(path) as gif:
        out = []
        for i in range(gif.n_frames):
            gif.seek(i)
            out.append(gif.info["duration"])
        return out


@pytest.mark.parametrize("stride", [1, 2, 3, 7, 30])
@pytest.mark.parametrize("updates", [1, 59, 1268, 1587])
def test_gif_delays_keep_game_time(stride, updates):
    idx = frame_indices(updates, stride)
    clip_seconds = np.diff(idx) / UPDATES_PER_SECOND
    delays = gif_delays(list(clip_seconds))
    assert all(d % 10 == 0 and d >= 30 for d in delays)  # whole ticks, never a 0 delay
    # Every frame starts within one tick (10 ms) of its update's game time, so the whole
    # plays in updates / 30 seconds.
    starts = np.cumsum([0, *delays])
    assert np.all(np.abs(starts - np.array(idx) * 1000 / UPDATES_PER_SECOND) <= 5 + 1e-6)


def test_a_run_gif_plays_at_game_speed_and_holds_the_finish(films, tmp_path):
    film = films["finishing-run"]
    clip = render_run(film, stride=2, width=96, height=60)
    assert isinstance(clip, Clip) and len(clip) == len(frame_indices(film.updates, 2))
    durations = gif_durations(save_gif(clip, tmp_path / "run.gif"))
    assert len(durations) == len(clip)
    # 60 ms and 70 ms, not 60 ms per two updates (which played 11 % fast).
    assert set(durations[:-2]) == {60, 70} and durations[-2] == 30  # 1587 is odd
    assert abs(sum(durations[:-1]) - film.updates * 1000 / UPDATES_PER_SECOND) <= 10
    assert durations[-1] == END_HOLD_SECONDS * 1000


def _share(img, colour, box) -> float:
    x0, y0, x1, y1 = (round(v) for v in box)
    region = np.asarray(img.convert("RGB"))[y0 + 3 : y1 - 3, x0 + 3 : x1 - 3].astype(int)
    return float(np.all(np.abs(region - colour) <= 8, axis=2).mean())


@pytest.mark.parametrize(
    ("name", "text"), [("finishing-run", "FINISHED 52.90 s"), ("best-run", "FINISHED 42.27 s")]
)
def test_the_last_frame_of_a_finishing_run_shows_the_stamp(
    name, text, films, tmp_path, monkeypatch
):
    film = films[name]
    stamped: list = []
    real = look.stamp_text
    monkeypatch.setattr(
        look, "stamp_text", lambda *a, **k: stamped.append(real(*a, **k)) or stamped[-1]
    )
    path = save_gif(render_run(film, stride=30, width=640, height=400), tmp_path / "run.gif")
    assert stamped == [text]  # drawn once: on the finish's frame, the last
    with Image.open(path) as gif:
        gif.seek(gif.n_frames - 1)
        last = gif.convert("RGB")
        gif.seek(gif.n_frames - 2)
        before = gif.convert("RGB")
    (box,) = stamp_boxes([(text, "finished")], 640)
    gold = np.array(look.rgb(look.COLOURS["stamp"]))
    assert _share(last, gold, box) > 0.4  # the stamp's colour fills its box (text aside)
    assert _share(before, gold, box) < 0.05
    # The frame one update before the finish has no stamp either.
    assert _share(draw_film(film, film.updates - 1), gold, box) < 0.05


def test_an_mp4_repeats_frames_to_keep_game_time(films, tmp_path, monkeypatch):
    # imageio-ffmpeg is optional: a stand-in counts the frames the writer is sent.
    import sys
    import types
    from pathlib import Path

    from totter.render import save_mp4

    seen: dict = {"frames": 0}

    def write_frames(path, size, fps, **kwargs):
        seen.update(fps=fps, size=size)
        Path(path).write_bytes(b"")
        while True:
            data = yield
            if data is not None:
                seen["frames"] += 1

    monkeypatch.setitem(
        sys.modules, "imageio_ffmpeg", types.SimpleNamespace(write_frames=write_frames)
    )
    film = films["finishing-run"]
    clip = render_run(film, stride=2, width=64, height=40)
    save_mp4(clip, tmp_path / "run.mp4")
    assert seen["fps"] == UPDATES_PER_SECOND / 2 and seen["size"] == (64, 40)
    # 15 frames a second for the run's 52.90 game seconds and the 2 s hold.
    assert seen["frames"] == round((film.updates / UPDATES_PER_SECOND + END_HOLD_SECONDS) * 15)
