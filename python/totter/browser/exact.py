"""Exact play: a QWOP page's own loop, run update by update under a paused browser clock.

The clock is installed and paused before the page loads, so the page's loop runs only
when the player advances it: at 16 ms animation frames, or at one late frame where the
clock jumps, whose updates :class:`~totter.browser.clock.LoopWindow` predicts once one
frame has shown an update (the camera's first move). Nothing
is injected into the game's script or read from its objects; the player only presses
keys, clicks and looks at the canvas, and checks as it goes that the page follows our
engine's path (:mod:`totter.browser.exact_checks`):

1. **The start.** The page's canvas comes only after its clock has run a while, so the
   clock is advanced a frame at a time until it is there. Then the canvas centre is
   clicked after every 1 ms of advanced time (from inside the page, one call a frame),
   and the first keys pressed again every frame, so the first click that counts comes
   before the next game update: no update runs between the runner's appearance and the
   click (0 updates before the first click, as the engine's games). A click changes
   the picture by itself (a panel and its overlay go); the first update is the frame
   whose track has moved sideways by the camera's first jump, which our engine
   computes (about 30 px: the camera jumps from -200 px to follow the torso), measured
   on the track band by a correlation that a change of brightness does not disturb.
2. **The run.** Right after each update, the next update's keys are pressed and
   released; then the clock is run to the frame of that update, in one go where every
   possible start of the loop agrees on the frames, else frame by frame, looking.
3. **The checks.** Every so often the running distance is read and the track's move
   over one update measured, against the engine's; near the predicted end, every update
   is looked at, and the game-over panel must come at the engine's update and no other.
   Where the page leaves the engine's path, play stops with
   ``lost step with the page at update N: ...`` (:class:`LostStepError`).
4. **The end.** The panel (a fall's "<d> metres", a finish's "<d> metres in <s>
   seconds") or, at the time limit, the running distance is read by OCR.
"""

from __future__ import annotations

import base64
import contextlib
import io
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from totter.browser.clock import LoopMismatchError, LoopWindow, next_frame_ms
from totter.browser.detect import moved_as_expected
from totter.browser.exact_checks import (
    ExactPlayError,
    LostStepError,
    check_hud,
    check_no_panel,
    check_track_move,
    read_end_panel,
)
from totter.browser.page import BrowserRun, press_keys, read_hud, screenshot
from totter.units import UPDATES_PER_SECOND

__all__ = [
    "ExactPlayError",
    "LostStepError",
    "Prediction",
    "engine_prediction",
    "play_exact",
    "shown_seconds",
]

#: The update at which the page's camera first moves: the first update steps the world
#: with the camera still where it was before the click, the second jumps it to the torso
#: (our engine's camera jumps at the first; the physics does not depend on it there).
JUMP_UPDATE = 2
#: Updates between two checks of the track's move against the engine's camera.
CHECK_EVERY = 60
#: Updates between two readings of the running distance against the engine's (OCR).
HUD_EVERY = 150
#: Updates before the predicted end from which every update is looked at.
PANEL_WINDOW = 3
#: The fake time the clock is set to before the page loads (2026-01-01, UTC).
CLOCK_EPOCH_MS = 1_767_225_600_000
#: Fake milliseconds the clock advances at a time while the canvas is waited for (nothing
#: can be clicked before it is there, so a frame at a time).
CANVAS_TICK_MS = 16
#: Fake milliseconds the canvas is waited for in one call (a real-time deadline is
#: checked between two).
CANVAS_CHUNK_MS = 800.0
#: Fake milliseconds a page may take to show its canvas.
CANVAS_WAIT_MS = 20_000.0
#: Pixels (full size) by which the first update's move may differ from the engine's.
START_SLACK_PX = 3
#: Correlation the track's move must reach to count as the camera's first jump.
START_CORRELATION = 0.9


@dataclass(frozen=True)
class Prediction:
    """What our engine says the page will show for a schedule, update by update.

    Attributes:
        status: ``"fallen"``, ``"finished"`` or ``"timeout"``.
        updates: The update at which the game ends (the limit on a time-out).
        distance: The score at the end, in metres.
        game_seconds: The game's timer at the end.
        first_camera_px: How far the page's camera first moves (at update
            :data:`JUMP_UPDATE`), in pixels (the scene moves the other way on the canvas).
        camera_px: The camera's x after each update (index k: after k updates).
        score: The running distance the page shows after each update.
    """

    status: str
    updates: int
    distance: float
    game_seconds: float
    first_camera_px: float
    camera_px: np.ndarray = field(default_factory=lambda: np.zeros(1), repr=False)
    score: np.ndarray = field(default_factory=lambda: np.zeros(1), repr=False)

    @property
    def shown_seconds(self) -> float | None:
        """The time a finish panel shows (see :func:`shown_seconds`)."""
        return shown_seconds(self.status, self.game_seconds)


def shown_seconds(status: str, game_seconds: float) -> float | None:
    """The time a finish's panel shows: the timer rounded to a second, over ten.

    The game writes ``Math.round(t) / 10``, so 42.97 game seconds show as 4.3 (a shown
    time pins the finish to within 10 s). None for a run that did not finish.
    """
    if status != "finished":
        return None
    return math.floor(game_seconds + 0.5) / 10


def engine_prediction(masks: np.ndarray, limit: int) -> Prediction:
    """Our engine's game for ``masks`` (one per update), clicked before any update.

    Steps one game update by update to its end (or ``limit``), keeping the camera and
    the running distance after each update, and checks it against a batch rollout.
    """
    from totter.game import Game, rollout

    res = rollout([masks[:limit]], limit, loop=False)
    g = Game()
    camera = [g.camera_x]
    score = [g.distance]
    while g.updates < limit and not g.ended:
        g.step(int(masks[g.updates]))
        camera.append(g.camera_x)
        score.append(g.distance)
    if (g.status if g.ended else "timeout", g.updates, g.distance) != (
        str(res.status[0]),
        int(res.updates[0]),
        float(res.distance[0]),
    ):  # pragma: no cover - the engine's own contract
        raise ExactPlayError("the engine's game stepped alone differs from its batch rollout")
    return Prediction(
        status=str(res.status[0]),
        updates=int(res.updates[0]),
        distance=float(res.distance[0]),
        game_seconds=float(res.game_seconds[0]),
        first_camera_px=float(camera[min(JUMP_UPDATE, len(camera) - 1)] - camera[0]),
        camera_px=np.asarray(camera, dtype=np.float64),
        score=np.asarray(score, dtype=np.float64),
    )


@dataclass
class Play:
    """One exact play in progress: its page, clock and counters."""

    page: Any
    box: dict[str, float]
    now_ms: float
    loops: LoopWindow | None = None
    pace: float | None = None
    updates: int = 0
    key_events: int = 0
    samples: int = 0
    checks: int = 0
    inconclusive: int = 0
    held: int = 0
    cdp: Any = None
    page_clock: bool | None = None  # whether the clock can be run from inside the page
    selector: str = "canvas"
    grab: bool | None = None  # whether reduced looks are copied (None: not told yet)
    wall0: float = field(default_factory=time.monotonic)
    fake0: float = 0.0
    deadline: float = math.inf

    def _check_deadline(self) -> None:
        if time.monotonic() > self.deadline and self.loops is None:
            raise ExactPlayError(
                f"the game did not start within {self.deadline - self.wall0:.0f} s of loading "
                "and clicking (no frame showed the track moved as the camera first moves): "
                "is this a QWOP page, and does it load?"
            )
        if time.monotonic() > self.deadline:
            raise ExactPlayError(
                f"the play ran out of time at update {self.updates} (the page is too slow "
                "or stopped answering)"
            )

    def advance_to(self, t_ms: float) -> None:
        """Run the page's clock to ``t_ms`` (firing the frames on the way)."""
        self._check_deadline()
        if t_ms > self.now_ms:
            self.page.clock.run_for(t_ms - self.now_ms)
            self.now_ms = t_ms
        self._keep_pace()

    def _keep_pace(self) -> None:
        if self.pace:
            ahead = (self.now_ms - self.fake0) / 1000 / self.pace - (time.monotonic() - self.wall0)
            if ahead > 0:
                time.sleep(ahead)

    def _in_page_clock(self) -> bool:
        """Whether the clock can be run from inside the page (asked once a play)."""
        if self.page_clock is None:
            self.page_clock = bool(self.page.evaluate(HAS_PAGE_CLOCK_JS))
        return self.page_clock

    def click_until(self, t_ms: float, x: float, y: float) -> None:
        """Click at ``(x, y)`` after every 1 ms of the page's clock, up to ``t_ms``.

        Inside the page where its clock allows: one call for the whole stretch, the
        clicks being mouse events sent to the element at that point (the real page and
        ours start on them as on a real click; keys, though, must be real key
        presses). That saves about 5 ms of real time a fake ms (three DevTools calls).
        Else a Playwright click and a clock step a millisecond.
        """
        if not self._in_page_clock():
            while self.now_ms < t_ms:
                self.page.mouse.click(x, y)
                self.advance_to(min(t_ms, self.now_ms + 1))
            return
        self._check_deadline()
        if t_ms > self.now_ms:
            self.page.evaluate(CLICK_EVERY_MS_JS, [x, y, t_ms - self.now_ms])
            self.now_ms = t_ms
        self._keep_pace()

    def run_until_there(self, selector: str, t_ms: float) -> None:
        """Run the clock a frame at a time until ``selector`` matches, or to ``t_ms``.

        In one call from inside the page where its clock allows (as
        :meth:`click_until`), else a Playwright call a frame.
        """
        if not self._in_page_clock():
            self.advance_to(min(t_ms, self.now_ms + CANVAS_TICK_MS))
            return
        self._check_deadline()
        ran = self.page.evaluate(
            RUN_UNTIL_THERE_JS, [selector, CANVAS_TICK_MS, max(0.0, t_ms - self.now_ms)]
        )
        self.now_ms += float(ran)
        self._keep_pace()

    def jump_to(self, t_ms: float) -> None:
        """Jump the page's clock to ``t_ms``: one frame runs there, none on the way."""
        self._check_deadline()
        self.page.clock.fast_forward(t_ms - self.now_ms)
        self.now_ms = t_ms
        self._keep_pace()

    def set_keys(self, mask: int, *, again: bool = False) -> None:
        """Hold the keys of ``mask``; ``again`` releases and presses the held ones anew."""
        self.key_events += press_keys(self.page.keyboard, self.held, mask, again=again)
        self.held = mask

    def canvas(self, scale: float = 1.0) -> Image.Image:
        """The canvas as shown (reduced by ``scale``).

        A reduced look is copied from the canvas itself once :meth:`check_grab` has
        found the copies true (about 5 ms, against about 30 ms for a screenshot:
        :func:`grab_canvas`); a full-size image, which is read by OCR, is a screenshot.
        Copies and screenshots scale differently, so a play keeps to one kind of look.

        Raises:
            ExactPlayError: When a copy comes out blank once copies were found true.
        """
        self.samples += 1
        if scale < 1.0 and self.grab:
            image = grab_canvas(self.page, self.selector, self._size(scale))
            if image is None:
                raise ExactPlayError(
                    f"the canvas {self.selector!r} could not be copied at update "
                    f"{self.updates} (it could before)"
                )
            return image
        return screenshot(self.page, self.box, scale, self.cdp)

    def _size(self, scale: float) -> tuple[int, int]:
        return (
            max(1, round(self.box["width"] * scale)),
            max(1, round(self.box["height"] * scale)),
        )

    def check_grab(self) -> None:
        """Decide whether the reduced looks are copied from the canvas, if it can be told.

        They are where a full-size copy shows what a screenshot shows: nothing is drawn
        over the canvas, and its picture can be read. While the page shows nothing
        (copy and screenshot both black) it cannot be told yet, and :attr:`grab` stays
        None (looks by screenshot).
        """
        if grab_canvas(self.page, self.selector, self._size(0.25)) is None:
            if np.asarray(screenshot(self.page, self.box, 0.25, self.cdp)).any():
                self.grab = False  # the page shows what a copy does not
            return
        copied = grab_canvas(self.page, self.selector, self._size(1.0))
        if copied is None:
            self.grab = False
            return
        a = np.asarray(copied, dtype=np.int16)
        b = np.asarray(screenshot(self.page, self.box, 1.0, self.cdp), dtype=np.int16)
        self.grab = a.shape == b.shape and int(np.abs(a - b).max()) <= GRAB_TOLERANCE


#: Whether Playwright's fake clock can be run from the page's own script (its controller,
#: which ``page.clock`` drives, is on the page's window).
HAS_PAGE_CLOCK_JS = "() => typeof window.__pwClock?.controller?.runFor === 'function'"
#: Click the element at a point after every 1 ms of the fake clock, for ``ms`` ms: the
#: mouse events of a click (pointer and mouse, down and up), then the clock run 1 ms.
CLICK_EVERY_MS_JS = """async ([x, y, ms]) => {
  const clock = window.__pwClock.controller;
  const at = {bubbles: true, cancelable: true, view: window, clientX: x, clientY: y, button: 0};
  const pointer = {...at, pointerId: 1, pointerType: "mouse", isPrimary: true};
  for (let left = ms; left > 0; left -= 1) {
    const target = document.elementFromPoint(x, y) || document.body;
    target.dispatchEvent(new PointerEvent("pointerdown", {...pointer, buttons: 1}));
    target.dispatchEvent(new MouseEvent("mousedown", {...at, buttons: 1}));
    target.dispatchEvent(new PointerEvent("pointerup", pointer));
    target.dispatchEvent(new MouseEvent("mouseup", at));
    target.dispatchEvent(new MouseEvent("click", at));
    await clock.runFor(Math.min(1, left));
  }
}"""

#: Run before the page's own script: a WebGL canvas keeps its picture once it has been
#: shown (``preserveDrawingBuffer``), so that it can be copied between frames, as a
#: screenshot shows it (else a copy made after the browser showed it is blank). The
#: pictures drawn are the same; nothing of the game is touched.
KEEP_PICTURE_JS = """(() => {
  const getContext = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function (kind, attributes) {
    if (kind === "webgl" || kind === "webgl2" || kind === "experimental-webgl") {
      attributes = {...(attributes || {}), preserveDrawingBuffer: true};
    }
    return getContext.call(this, kind, attributes);
  };
})()"""
#: Copy the canvas at ``selector``, scaled to ``width`` x ``height``: its RGBA bytes in
#: base64, or null where it cannot be copied (none there, or drawn from another site).
COPY_CANVAS_JS = """([selector, width, height]) => {
  const canvas = document.querySelector(selector);
  if (!canvas) return null;
  let copy = window.__totterCopy;
  if (!copy || copy.width !== width || copy.height !== height) {
    copy = window.__totterCopy = document.createElement("canvas");
    copy.width = width;
    copy.height = height;
  }
  const context = copy.getContext("2d", {willReadFrequently: true});
  try {
    context.drawImage(canvas, 0, 0, width, height);
    const bytes = context.getImageData(0, 0, width, height).data;
    let text = "";
    for (let i = 0; i < bytes.length; i += 0x8000) {
      text += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
    }
    return btoa(text);
  } catch (error) {
    return null;
  }
}"""
#: Grey levels by which a full-size copy of the canvas may differ from a screenshot.
GRAB_TOLERANCE = 2


def grab_canvas(page: Any, selector: str, size: tuple[int, int]) -> Image.Image | None:
    """A copy of the canvas at ``selector``, ``size`` (width, height) pixels; None if none.

    A copy that is all black is taken for a blank one (a WebGL canvas whose picture
    went once shown) and is None too.
    """
    text = page.evaluate(COPY_CANVAS_JS, [selector, size[0], size[1]])
    if not text:
        return None
    rgba = np.frombuffer(base64.b64decode(text), dtype=np.uint8)
    if rgba.size != size[0] * size[1] * 4:
        return None
    rgb = rgba.reshape(size[1], size[0], 4)[:, :, :3]
    if not rgb.any():
        return None
    return Image.fromarray(np.ascontiguousarray(rgb), "RGB")


#: Run the clock ``step`` ms at a time, for at most ``ms``, until an element matches
#: ``selector``; the milliseconds run.
RUN_UNTIL_THERE_JS = """async ([selector, step, ms]) => {
  const clock = window.__pwClock.controller;
  let ran = 0;
  while (ran < ms && !document.querySelector(selector)) {
    const dt = Math.min(step, ms - ran);
    await clock.runFor(dt);
    ran += dt;
  }
  return ran;
}"""

#: Most updates run in one jump of the clock (one rendered frame); the loop's 0.25 s cap
#: allows 7.
MAX_JUMP_UPDATES = 6


#: The loop is followed frame by frame, looking, until its window is this narrow
#: (seconds); then the clock can jump (:meth:`LoopWindow.jump_for_updates` always finds
#: a time for a window this narrow).
JUMP_WINDOW = 0.010


def run_updates(play: Play, n: int) -> None:
    """Run the page until ``n`` more updates have run with the keys held now.

    The page takes in a key as it is pressed, so keys pressed right after the frame of
    an update are the next update's. While the page's loop is known only roughly
    (:class:`~totter.browser.clock.LoopWindow`), the page is run frame by frame and the
    canvas looked at where the window does not say whether a frame runs an update (an
    update changes the picture, and nothing else does); that narrows the window. Once
    it is narrow, the clock jumps (``fast_forward``) to a time at which one frame runs
    the updates, as many as :data:`MAX_JUMP_UPDATES` at a time: the page draws one frame
    for them, not about two an update.

    Raises:
        LostStepError: When what the page shows fits no state of QWOP's loop.
    """
    window = play.loops
    assert window is not None, "the game has not started"
    target = play.updates + n
    try:
        if window.width > JUMP_WINDOW:
            _run_frames(play, window, target)
        while play.updates < target:
            step = min(target - play.updates, MAX_JUMP_UPDATES)
            t = window.jump_for_updates(step)
            if t is None:  # pragma: no cover - a narrow window always has a time
                raise LostStepError(play.updates, f"no time runs {step} updates in one frame")
            play.jump_to(t)
            window.frame(t)
            play.updates += step
    except LoopMismatchError as exc:
        raise LostStepError(play.updates, str(exc)) from None


def _run_frames(play: Play, window: LoopWindow, target: int) -> None:
    """Run frame by frame, looking where needed, until ``target`` or a narrow window."""
    before = play.canvas(0.5)
    while play.updates < target and window.width > JUMP_WINDOW:
        t = window.next_frame()
        predicted = window.updates_at(t)
        play.advance_to(t)
        after = play.canvas(0.5)
        if predicted is None:
            seen = int(changed(before, after))
            window.observe(t, seen)
            play.updates += seen
        else:
            window.frame(t)
            play.updates += predicted
        before = after


def changed(before: Image.Image, after: Image.Image) -> bool:
    """Whether two canvas images differ at all.

    The page draws every frame from the game's state, so a frame that ran no update
    draws the same picture.
    """
    a = np.asarray(before, dtype=np.int16)
    b = np.asarray(after, dtype=np.int16)
    return a.shape != b.shape or bool(np.any(a != b))


def wait_for_canvas(page: Any, selector: str, play: Play) -> None:
    """Advance the clock a frame at a time until the page shows its canvas.

    A page may draw its canvas only once its clock has run (the real page: after about
    200 fake ms), so waiting with the clock paused would wait for ever.
    """
    locator = page.locator(selector)
    limit = play.now_ms + CANVAS_WAIT_MS
    while locator.count() == 0:
        if play.now_ms >= limit:
            raise ExactPlayError(
                f"no canvas matching {selector!r} after {CANVAS_WAIT_MS / 1000:g} s of the "
                "page's time: is this a QWOP page (--canvas selects another)?"
            )
        play.run_until_there(selector, min(limit, play.now_ms + CANVAS_CHUNK_MS))


def start(
    play: Play,
    first_mask: int,
    prediction: Prediction,
    click: tuple[float, float],
) -> Image.Image:
    """Click until the game starts; on return its update :data:`JUMP_UPDATE` has run.

    The canvas centre is clicked after every 1 ms of advanced time, and the first
    update's keys pressed again at every animation frame (a key pressed before the page
    listened is lost); at every frame the track band is compared with the frame before.
    The frame where it moved as the page's camera first moves ran update
    :data:`JUMP_UPDATE`, and pins the page's loop down
    (:meth:`LoopWindow.after_update_frame`).

    Returns:
        The canvas (half size) after that update.

    Raises:
        ExactPlayError: When the play runs out of time before the game starts.
    """
    cx = play.box["x"] + click[0] * play.box["width"]
    cy = play.box["y"] + click[1] * play.box["height"]
    expected = -prediction.first_camera_px / 2  # the scene moves against the camera
    before: Image.Image | None = None
    play.set_keys(first_mask)
    while True:
        t_frame = next_frame_ms(play.now_ms)
        if first_mask:
            play.set_keys(first_mask, again=True)
        play.click_until(t_frame, cx, cy)
        kind = play.grab
        if kind is None:
            play.check_grab()
        after = play.canvas(0.5)
        if play.grab != kind:
            before = None  # a copy and a screenshot scale differently: not compared
        if before is not None and moved_as_expected(
            before, after, expected, START_SLACK_PX / 2, START_CORRELATION
        ):
            play.loops = LoopWindow.after_update_frame(t_frame)
            play.updates = JUMP_UPDATE
            return after
        before = after


def check_points(prediction: Prediction, limit: int) -> tuple[set[int], set[int]]:
    """The updates after which the page is checked: ``(path checks, end window)``."""
    end = prediction.updates
    window = set(range(max(1, end - PANEL_WINDOW), end + 1))
    path = {
        k
        for k in range(CHECK_EVERY, min(end - PANEL_WINDOW, limit))
        if k % CHECK_EVERY == 0 or k % HUD_EVERY == 0
    }
    return path, window


#: The largest canvas side the player looks at, in pixels (QWOP's is 640 x 400).
MAX_CANVAS_PX = 4096


def check_canvas_size(box: dict[str, float], selector: str) -> None:
    """Refuse a canvas too large to look at (every screenshot of it is held in memory).

    Raises:
        ExactPlayError: When a side is over :data:`MAX_CANVAS_PX`.
    """
    w, h = box["width"], box["height"]
    if max(w, h) > MAX_CANVAS_PX:
        raise ExactPlayError(
            f"the canvas {selector!r} is {w:.0f} x {h:.0f} px: the player looks at canvases "
            f"of at most {MAX_CANVAS_PX} px a side (QWOP's is 640 x 400; its screenshots "
            f"would take {w * h * 3 / 2**20:.0f} MiB each)"
        )


def save_shot(image: Image.Image, path: Path) -> Path:
    """Write a PNG of the canvas atomically."""
    from totter.atomic import atomic_path

    with atomic_path(path) as tmp:
        image.save(tmp, format="PNG")
    return path


def as_image(png: bytes) -> Image.Image:
    """PNG bytes as an RGB image."""
    return Image.open(io.BytesIO(png)).convert("RGB")


def open_page(
    browser: Any, profile: Any, viewport: tuple[int, int], timeout: float, *, until: str = "load"
) -> Any:
    """A new page, in a context (a window) of its own, under a paused clock, loaded.

    A page of its own context stays in front while another loads (a game page sent to
    the back pauses itself and shows a panel); it is closed with its context. With
    ``until="commit"`` it returns once the page's answer has come, and the page goes on
    loading by itself (:func:`play_exact` waits for the rest).
    """
    context = browser.new_context(viewport={"width": viewport[0], "height": viewport[1]})
    page = context.new_page()
    page.set_default_timeout(timeout * 1000)
    page.set_viewport_size({"width": viewport[0], "height": viewport[1]})
    context.add_init_script(KEEP_PICTURE_JS)
    page.clock.install(time=CLOCK_EPOCH_MS / 1000)
    page.clock.pause_at(CLOCK_EPOCH_MS / 1000 + 1)
    response = page.goto(profile.url, wait_until=until)
    if response is not None and not response.ok:
        context.close()
        raise ExactPlayError(f"{profile.url} answered HTTP {response.status}: not a game page")
    return page


def play_exact(
    browser: Any,
    profile: Any,
    masks: np.ndarray,
    limit: int,
    *,
    viewport: tuple[int, int],
    pace: float | None = None,
    start_timeout: float = 60.0,
    shot: Path | None = None,
    on_frame: Callable[[Image.Image], None] | None = None,
    video_stride: int = 1,
    page: Any = None,
    on_started: Callable[[], None] | None = None,
) -> BrowserRun:
    """Play ``masks`` (one per update, at least ``limit``) exactly on a fresh page.

    Args:
        browser: A Playwright browser.
        profile: The page's :class:`~totter.browser.interface.PageProfile`.
        masks: The keys of each update.
        limit: Updates to play at most (the time limit).
        viewport: The browser viewport.
        pace: Advance the page's clock at this many times wall speed (None: as fast as
            the page goes).
        start_timeout: Real seconds allowed for loading and starting the game; the
            whole play may take this plus one real second per 10 updates.
        shot: Save the final canvas here (PNG).
        on_frame: Called with the canvas every ``video_stride`` updates (a video).
        video_stride: Updates between two video frames.
        page: A page already opened by :func:`open_page` (its clock paused, no frame
            run yet; loaded, or loading) to play on, instead of a new one.
        on_started: Called once the game has started (the next play's page can load
            then, while this one plays).

    Returns:
        The :class:`~totter.browser.interface.BrowserRun`, ``mode="exact"``.

    Raises:
        ExactPlayError: When the page cannot be played exactly (it does not load or
            start, or not as QWOP's loop does, or takes too long).
        LostStepError: When the page leaves the engine's path: the page's game is not
            the engine's, and no result is given for it.
    """
    if limit > 1 and int(masks[0]) != int(masks[1]):
        raise ExactPlayError(
            "the run's first two updates have different keys: the page's first update "
            "cannot be seen on its canvas (its camera first moves at the second), so the "
            "second update's keys cannot be placed"
        )
    prediction = engine_prediction(masks, limit)
    wall0 = time.monotonic()
    budget = start_timeout + limit / 10 / (pace or 10.0) * 10
    if page is None:
        page = open_page(browser, profile, viewport, start_timeout)
    try:
        page.wait_for_load_state("load")  # a page opened ahead may be loading still
        loaded = float(page.evaluate("performance.now()"))
        play = Play(page, {}, loaded, pace=pace, fake0=loaded, wall0=wall0)
        play.deadline = wall0 + start_timeout
        wait_for_canvas(page, profile.canvas, play)
        box = page.locator(profile.canvas).first.bounding_box()
        if box is None or box["width"] < 16 or box["height"] < 16:
            raise ExactPlayError(f"the canvas {profile.canvas!r} is not on screen")
        check_canvas_size(box, profile.canvas)
        play.box = box
        play.selector = profile.canvas
        with contextlib.suppress(Exception):  # not Chromium: Playwright's screenshots
            play.cdp = page.context.new_cdp_session(page)
        first = start(play, int(masks[0]), prediction, profile.click)
        if play.grab is None:
            play.check_grab()
        if on_started is not None:
            on_started()
        play.deadline = wall0 + budget
        started = time.monotonic()
        return _play_from_start(
            play, profile, masks, limit, prediction, first, shot, on_frame, video_stride, started
        )
    except LoopMismatchError as exc:
        raise LostStepError(0, str(exc)) from None
    finally:
        close_quietly(page.context)


def _play_from_start(
    play: Play,
    profile: Any,
    masks: np.ndarray,
    limit: int,
    prediction: Prediction,
    first: Image.Image,
    shot: Path | None,
    on_frame: Callable[[Image.Image], None] | None,
    video_stride: int,
    started: float,
) -> BrowserRun:
    end = prediction.updates
    path_checks, window = check_points(prediction, limit)
    ended = prediction.status != "timeout"
    stops = sorted(path_checks | window | {end})
    while True:
        k = play.updates
        if on_frame is not None and k % video_stride == 0:
            on_frame(play.canvas())
        if k in path_checks:
            if k % HUD_EVERY == 0:
                check_hud(play, profile, prediction, k)
            check_no_panel(play, profile, k, end)
            before = play.canvas(0.5)
            play.set_keys(int(masks[k]))
            run_updates(play, 1)
            check_track_move(play, prediction, before, play.canvas(0.5), k)
            continue
        if k in window and k < end:
            check_no_panel(play, profile, k, end)
        if k >= end:
            break
        play.set_keys(int(masks[k]))
        nxt = min(s for s in stops if s > k)
        if on_frame is not None:
            nxt = min(nxt, (k // video_stride + 1) * video_stride)
        n = next_change(masks, k, nxt)
        run_updates(play, n - k)
    play.set_keys(0)
    if ended:
        status, read, image = read_end_panel(play, profile, prediction, run_updates)
    else:
        image = play.canvas()
        check_no_panel(play, profile, end, end, final=True)
        read = read_hud(profile, image, agreed=True)
        status = "timeout"
        if read.distance is not None and round(read.distance * 10) != round(
            prediction.distance * 10
        ):
            raise LostStepError(
                end,
                f"the page shows {read.distance} m at the time limit, the engine "
                f"{prediction.distance} m",
            )
    if shot is not None:
        save_shot(image, shot)
    if read.distance is None:
        return BrowserRun(
            "error",
            math.nan,
            math.nan,
            0,
            started,
            None,
            play.key_events,
            play.samples,
            read.text,
            f"OCR found no distance in {read.text!r}",
            "exact",
        )
    return BrowserRun(
        status=status,
        distance=float(read.distance),
        game_seconds=end / UPDATES_PER_SECOND,
        updates=end,
        started_at=started,
        detected_at=None,
        key_events=play.key_events,
        samples=play.samples,
        ocr_text=read.text,
        mode="exact",
        shown_seconds=read.seconds,
        pre_click_updates=0,
        wall_seconds=time.monotonic() - started,
        page_ms=play.now_ms - play.fake0,
        checks=play.checks - play.inconclusive,
    )


def next_change(masks: np.ndarray, k: int, stop: int) -> int:
    """The first update index after ``k`` (at most ``stop``) whose keys differ from ``k``'s."""
    seg = masks[k + 1 : stop]
    diff = np.flatnonzero(seg != masks[k])
    return k + 1 + int(diff[0]) if diff.size else stop


def close_quietly(obj: Any) -> None:
    """Close a Playwright object, ignoring a browser that already went away."""
    with contextlib.suppress(Exception):
        obj.close()
