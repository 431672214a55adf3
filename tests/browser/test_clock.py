"""The loop rule that places a QWOP page's updates on a paused browser clock, and the
sideways move of the track that tells the camera's first move (no browser needed)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from PIL import Image

from totter.browser.clock import (
    FRAME_MS,
    MAX_FRAME_TIME,
    UPDATE_TIME,
    FixedStepLoop,
    UpdateTimes,
    next_frame_ms,
)


def test_frames_come_at_whole_multiples_of_16_ms():
    assert next_frame_ms(0) == 16 and next_frame_ms(5) == 16 and next_frame_ms(15.5) == 16
    assert next_frame_ms(16) == 32 and next_frame_ms(31) == 32
    times = [t for t, _ in itertools.islice(UpdateTimes(11).frames(), 5)]
    assert times == [16, 32, 48, 64, 80]


def _reference_updates(loop_start_ms: float, frames: int) -> list[int]:
    """The loop's algorithm written out step by step, as the page's script runs it."""
    last = loop_start_ms / 1000
    overflow = 0.0
    t = loop_start_ms
    out = []
    for _ in range(frames):
        t = t + (16 - t % 16)
        now = t / 1000
        elapsed = now - last
        last = now
        elapsed = min(elapsed, 0.25)
        overflow = overflow + elapsed
        n = 0
        while overflow >= 1 / 30:
            overflow = overflow - 1 / 30
            n += 1
        out.append(n)
    return out


@pytest.mark.parametrize("loop_start_ms", [0, 3, 11, 16, 305, 409, 1000.5])
def test_update_times_follow_the_loop_algorithm(loop_start_ms):
    predicted = [n for _, n in itertools.islice(UpdateTimes(loop_start_ms).frames(), 5000)]
    assert predicted == _reference_updates(loop_start_ms, 5000)
    # 16 ms frames and 1/30 s updates: never two updates in a frame, one every 2 or 3
    # frames, 12 updates in every 25 frames.
    assert max(predicted) == 1
    gaps = np.diff(np.flatnonzero(predicted))
    assert set(gaps.tolist()) <= {2, 3}
    assert abs(sum(predicted[:2500]) - 2500 * FRAME_MS / 1000 / UPDATE_TIME) <= 1


def test_a_long_gap_runs_at_most_a_quarter_second_of_updates():
    loop = FixedStepLoop.started_at(0)
    assert loop.frame(16) == 0
    assert loop.frame(5016) == int(MAX_FRAME_TIME / UPDATE_TIME)  # 7 updates, not 150
    assert 0 <= loop.overflow < UPDATE_TIME


def _hidden_page(loop_begins_ms: float | None, load_ms: float, first_frame: int, frames: int):
    """A page's loop seen from outside: the update count of each frame after ``load_ms``.

    ``loop_begins_ms`` None: the loop reads its clock as the page loads; else at the first
    frame at or after that time (and runs no update before).
    """
    loop = None if loop_begins_ms is not None else FixedStepLoop.started_at(load_ms)
    t, out = load_ms, []
    for _ in range(first_frame + frames):
        t = next_frame_ms(t)
        if loop is None and t >= loop_begins_ms:
            loop = FixedStepLoop.started_at(t)
        out.append(0 if loop is None else loop.frame(t))
    return out


@pytest.mark.parametrize(
    ("loop_begins_ms", "load_ms"),
    [(None, 1000.0), (None, 1003.5), (1100.0, 1000.0), (1233.0, 1000.0), (1500.0, 1007.0)],
)
def test_the_loop_window_follows_a_hidden_loop_through_frames_and_jumps(loop_begins_ms, load_ms):
    """Told only one frame that ran an update, and where it cannot say whether a frame
    runs one, what that frame did, the window predicts every later frame, and every jump
    it chooses runs the updates asked for."""
    import random

    from totter.browser.clock import LoopWindow

    truth = FixedStepLoop.started_at(load_ms)
    t = load_ms
    while True:  # the hidden page runs until its first update after a while
        t = next_frame_ms(t)
        if loop_begins_ms is not None and t < loop_begins_ms:
            truth = FixedStepLoop.started_at(t)
            continue
        if truth.frame(t) and t > load_ms + 600:
            break
    window = LoopWindow.after_update_frame(t)
    looked = 0
    while window.width > 0.010:
        t = window.next_frame()
        seen = truth.frame(t)
        if window.updates_at(t) is None:
            looked += 1
            window.observe(t, seen)
        else:
            assert window.frame(t) == seen
    assert looked <= 12
    rng = random.Random(load_ms)
    for _ in range(300):
        n = rng.choice([1, 2, 3, 4, 5, 6])
        jump = window.jump_for_updates(n)
        assert jump is not None and jump == int(jump)
        assert window.frame(jump) == n == truth.frame(jump)


def test_a_frame_no_loop_explains_is_refused():
    from totter.browser.clock import LoopMismatchError, LoopWindow

    window = LoopWindow.after_update_frame(1008.0)
    with pytest.raises(LoopMismatchError, match="no state of QWOP's loop"):
        window.observe(1024.0, 1)  # 16 ms after an update frame: never another update
    window = LoopWindow.after_update_frame(1008.0)
    assert window.updates_at(1024.0) == 0 and window.updates_at(1040.0) is None
    with pytest.raises(LoopMismatchError, match="one update or another"):
        window.frame(1040.0)


def test_one_jump_runs_at_most_the_loops_cap():
    from totter.browser.clock import LoopWindow

    window = LoopWindow(now_ms=1008.0, low=0.004, high=0.006)
    assert window.jump_for_updates(7) is not None
    assert window.jump_for_updates(8) is None  # 0.25 s of catch-up at most


# --- the first update, seen on the canvas ----------------------------------------------


def _scene(shift: int = 0, seed: int = 4) -> Image.Image:
    """A textured scene (sky band, runner-like blocks, a track with marks), moved right."""
    rng = np.random.default_rng(seed)
    img = np.full((200, 320), 180, np.uint8)
    img[:40] = np.linspace(120, 200, 40, dtype=np.uint8)[:, None]  # a smooth sky
    for _ in range(25):
        x, y = rng.integers(0, 300), rng.integers(40, 160)
        img[y : y + 30, x : x + 12] = rng.integers(0, 120)
    img[170:] = 90
    img[170:, ::37] = 250
    img = np.roll(img, shift, axis=1)
    return Image.fromarray(img).convert("RGB")


def test_the_scene_shift_is_measured_and_nothing_else_is():
    from totter.browser.detect import scene_shift

    before = _scene()
    assert scene_shift(before, _scene(15), 20) == (15, pytest.approx(1.0, abs=0.02))
    assert scene_shift(before, _scene(-7), 20)[0] == -7
    assert scene_shift(before, before, 20) == (0, pytest.approx(1.0))  # nothing moved
    blank = Image.new("RGB", before.size)
    assert scene_shift(blank, before, 20)[1] == 0.0  # the scene appears: nothing to match
    # A panel and a dark overlay going away as the scene moves: still the move.
    with_panel = np.asarray(before, dtype=np.float64) * 0.5
    with_panel[60:140, 40:280] = 230
    moved, correlation = scene_shift(Image.fromarray(with_panel.astype(np.uint8)), _scene(15), 20)
    assert moved == 15 and correlation > 0.95
