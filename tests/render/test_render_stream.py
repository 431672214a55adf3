"""A reel draws each frame as the writer takes it, and writes what the kept clip writes."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from totter.render import (
    Reel,
    draw,
    race_frames,
    render_race,
    render_run,
    save_gif,
    stream_race,
    stream_run,
)

CARD = ["best-run: finished in 42.27 s", "finishing-run: finished in 52.90 s"]


def _gif(path) -> list[tuple[int, np.ndarray]]:
    with Image.open(path) as gif:
        out = []
        for i in range(gif.n_frames):
            gif.seek(i)
            out.append((gif.info["duration"], np.asarray(gif.convert("RGB"))))
        return out


def _same_gif(a, b) -> None:
    got, want = _gif(a), _gif(b)
    assert [d for d, _ in got] == [d for d, _ in want]
    assert all(np.array_equal(x, y) for (_, x), (_, y) in zip(got, want, strict=True))


def test_a_run_reel_draws_one_frame_at_a_time(films, monkeypatch):
    film = films["finishing-run"]
    drawn: list[int] = []
    real = draw.draw_film

    def counted(f, k, **kw):
        drawn.append(k)
        return real(f, k, **kw)

    monkeypatch.setattr(draw, "draw_film", counted)
    reel = stream_run(film, stride=30, width=96, height=60)
    assert isinstance(reel, Reel) and drawn == []  # its length and timing need no drawing
    frames = iter(reel)
    next(frames)
    next(frames)
    assert drawn == [0, 30]


def test_a_run_reel_writes_the_clips_gif_with_its_timing_and_hold(films, tmp_path):
    film = films["finishing-run"]
    clip = render_run(film, stride=30, width=96, height=60)
    reel = stream_run(film, stride=30, width=96, height=60)
    assert reel.durations == clip.durations and len(reel) == len(clip)
    _same_gif(save_gif(reel, tmp_path / "reel.gif"), save_gif(clip, tmp_path / "clip.gif"))


def test_a_race_reel_ends_on_the_card_as_the_clip_does(films, tmp_path):
    fast, slow = films["best-run"], films["finishing-run"]
    kw = {"card": CARD, "stride": 60, "width": 96, "height": 60, "card_seconds": 2.5}
    clip, reel = render_race(fast, slow, **kw), stream_race(fast, slow, **kw)
    assert len(reel) == len(clip) == race_frames(fast.updates, slow.updates, 60)
    assert reel.durations == clip.durations
    _same_gif(save_gif(reel, tmp_path / "reel.gif"), save_gif(clip, tmp_path / "clip.gif"))


def test_a_reel_that_draws_the_wrong_number_of_frames_is_an_error(films):
    frame = render_run(films["finishing-run"], stride=1000, width=32, height=20).frames[0]
    with pytest.raises(ValueError, match="1 frames drawn but 2 durations"):
        list(Reel(lambda: [frame], [0.1, 0.1], 30.0))
    with pytest.raises(ValueError, match="more frames drawn than the 2 durations"):
        list(Reel(lambda: [frame] * 5, [0.1, 0.1], 30.0))
    with pytest.raises(ValueError, match="no frames"):
        Reel(lambda: [], [], 30.0)
