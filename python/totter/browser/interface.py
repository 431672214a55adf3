"""The paper's interface to a QWOP page, with Playwright and Tesseract.

The paper's Totter opened the game's page with Selenium, clicked it to start and
give it focus, played a gait's key presses in real time (presses at least 50 ms
apart), sampled the screen's colours every 0.25 s for the game-over screen, then
read the distance with Tesseract OCR. :class:`BrowserPlayer` does the same with
Playwright driving Debian's Chromium. Its default page is our own ``totter serve``
play page (:meth:`PageProfile.totter`); another page (the real game's) is
described by a :class:`PageProfile` (see docs/browser.md).
"""

from __future__ import annotations

import contextlib
import math
import os
import time
from collections.abc import Iterator, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from totter.browser.page import (
    BrowserRun,
    PageProfile,
    press_keys,
    read_hud,
    read_panel,
    screenshot,
)
from totter.browser.watchdog import Watchdog, kill_marked, marker_switch, new_marker
from totter.closing import Closing
from totter.errors import MissingDependencyError, TotterError
from totter.gaits.base import MIN_PRESS_GAP_MS, KeySchedule
from totter.game import DEFAULT_MAX_UPDATES, UPDATES_PER_SECOND

#: Debian's Chromium (override with the TOTTER_CHROMIUM environment variable).
DEFAULT_CHROMIUM = "/usr/bin/chromium"
#: Flags that let headless Chromium run as root on a machine with a closed network.
CHROMIUM_ARGS: tuple[str, ...] = (
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)
#: The slowest and fastest pace of exact play (times wall speed): below, a play would
#: sleep for ever; above, a pace is no pace.
MIN_PACE, MAX_PACE = 0.01, 1000.0
#: Milliseconds Chromium may take to start.
LAUNCH_TIMEOUT_MS = 60_000
#: Seconds closing a browser may take before it is killed.
CLOSE_TIMEOUT_S = 20.0
#: The paper's sampling period for the game-over screen, in seconds.
SAMPLE_INTERVAL = 0.25
#: The paper's shortest gap between key presses, in seconds.
MIN_KEY_GAP = MIN_PRESS_GAP_MS / 1000


class FrameFiles:
    """A video's frames kept on disk as they come, so a long play's video takes no memory.

    Each frame is written as a PNG in a temporary folder beside the video; the video is
    then written from them one at a time (:class:`totter.render.video.Reel`).
    """

    def __init__(self, video: Path) -> None:
        import tempfile

        self.folder = tempfile.TemporaryDirectory(prefix=".frames-", dir=video.parent or ".")
        self.count = 0

    def add(self, image: Image.Image) -> None:
        """Keep one frame (written at once)."""
        image.save(Path(self.folder.name) / f"{self.count:07d}.png", format="PNG")
        self.count += 1

    def frames(self) -> Iterator[Image.Image]:
        """The frames, read back one at a time."""
        for k in range(self.count):
            with Image.open(Path(self.folder.name) / f"{k:07d}.png") as img:
                yield img.convert("RGB")

    def save(self, path: Path, fps: float) -> None:
        """Write the video (nothing is written for a play that kept no frame)."""
        if not self.count:
            return
        from totter.render.video import Reel, save_video

        save_video(Reel(self.frames, [1.0 / fps] * self.count, fps), path)

    def close(self) -> None:
        """Remove the frames."""
        self.folder.cleanup()


#: Bytes a kept video frame of the 640 x 400 canvas takes on disk (PNG, measured: 120-230 KB).
FRAME_FILE_BYTES = 256 * 1024


def check_video_disk(video: Path, max_updates: int, stride: int) -> None:
    """Refuse, before the play, a video whose kept frames would not fit on the disk.

    Raises:
        ValueError: Naming the estimate, the space there is and what lowers it.
    """
    import shutil

    frames = max_updates // stride + 1
    need = frames * FRAME_FILE_BYTES
    free = shutil.disk_usage(video.parent if str(video.parent) else ".").free
    if need > free:
        raise ValueError(
            f"the video of {max_updates} updates keeps {frames} frames, about "
            f"{need / 2**30:.1f} GiB on disk while it is made, and {video.parent} has "
            f"{free / 2**30:.1f} GiB free: play fewer updates (--seconds) or keep every "
            "k-th frame (video_stride)"
        )


class BrowserStartError(MissingDependencyError, RuntimeError):
    """Chromium could not be started; the text says why and what to do."""


def chromium_path() -> str:
    """The Chromium executable to launch."""
    return os.environ.get("TOTTER_CHROMIUM", DEFAULT_CHROMIUM)


def missing_requirement() -> str | None:
    """Why a browser run cannot happen on this machine, or None if it can.

    Checks the Python packages (Playwright, pytesseract), Debian's Chromium and
    the Tesseract program, and names the install step for the first one missing.
    """
    try:
        import playwright.sync_api  # noqa: F401
        import pytesseract  # noqa: F401
    except ImportError as exc:
        return f"{exc.name} is not installed (pip install totter[web])"
    if not Path(chromium_path()).exists():
        return f"no Chromium at {chromium_path()} (apt-get install chromium)"
    from totter.browser.ocr import tesseract_available

    if not tesseract_available():
        return "no tesseract (apt-get install tesseract-ocr)"
    return None


def key_plan(
    masks: Sequence[int] | np.ndarray, max_updates: int, min_gap: float = MIN_KEY_GAP
) -> list[tuple[float, int]]:
    """When to change the held keys: ``(seconds after the click, new mask)``.

    Update k of the schedule starts at k / 30 s. A change closer than ``min_gap`` to
    the previous one is delayed to ``min_gap`` after it (the paper's 50 ms rule), and
    later changes keep their own times unless they too would come too soon.

    Args:
        masks: One mask per update (already unrolled to ``max_updates``).
        max_updates: Updates to play.
        min_gap: Shortest time between two key changes.

    Returns:
        The changes, in time order; the first is at 0 s unless the first mask is 0.
    """
    plan: list[tuple[float, int]] = []
    held = 0
    last_t = -math.inf
    for k, m in enumerate(np.asarray(masks[:max_updates], dtype=np.int64)):
        m = int(m)
        if m == held:
            continue
        t = max(k / UPDATES_PER_SECOND, last_t + min_gap)
        if t >= max_updates / UPDATES_PER_SECOND:
            break
        plan.append((t, m))
        held = m
        last_t = t
    return plan


class VideoNotSavedError(TotterError, OSError):
    """The run was played, but its video could not be saved; ``run`` holds the result."""

    def __init__(self, run: BrowserRun, path: os.PathLike[str] | str, cause: BaseException):
        super().__init__(f"the video {path} was not saved: {cause}")
        self.run = run


class BrowserPlayer(Closing):
    """Plays key schedules on a QWOP page in headless Chromium, one run at a time.

    Example:
        >>> with BrowserPlayer(PageProfile.totter("http://127.0.0.1:8000")) as p:  # doctest: +SKIP
        ...     run = p.play([2], max_updates=300)  # hold O

    Args:
        profile: The page and how to read it.
        headless: Run Chromium without a window.
        executable_path: Chromium to launch (default: :func:`chromium_path`).
        sample_interval: Seconds between colour samples (the paper: 0.25).
        min_key_gap: Shortest time between key changes (the paper: 0.05).
        viewport: Browser viewport (width, height).
        exact: Play the page's own loop under a paused browser clock, each key change
            between two updates (see :mod:`totter.browser.exact`), instead of in real
            time: every run is then the engine's run, clicked before any update.
        pace: With ``exact``, advance the page's clock at this many times wall speed
            (1: watch it as a person would); None: as fast as the page goes.
        start_timeout: Give up on a page that has not loaded and started after this
            many seconds.
        end_timeout: Seconds a play may take past its run (reading the end); past
            ``play_budget`` the browser is stopped (:mod:`totter.browser.watchdog`).
    """

    def __init__(
        self,
        profile: PageProfile,
        *,
        headless: bool = True,
        executable_path: str | None = None,
        sample_interval: float = SAMPLE_INTERVAL,
        min_key_gap: float = MIN_KEY_GAP,
        viewport: tuple[int, int] = (900, 700),
        exact: bool = False,
        pace: float | None = None,
        start_timeout: float = 60.0,
        end_timeout: float = 60.0,
    ) -> None:
        if pace is not None and not (math.isfinite(pace) and MIN_PACE <= pace <= MAX_PACE):
            raise ValueError(f"pace must be a number in {MIN_PACE:g}..{MAX_PACE:g}, got {pace!r}")
        if pace is not None and not exact:
            raise ValueError("pace is for exact play (the real-time mode runs at wall speed)")
        if not (math.isfinite(start_timeout) and start_timeout > 0):
            raise ValueError(f"start_timeout must be a positive number, got {start_timeout!r}")
        self.exact = bool(exact)
        self.pace = pace
        self.start_timeout = float(start_timeout)
        if not (math.isfinite(end_timeout) and end_timeout > 0):
            raise ValueError(f"end_timeout must be a positive number, got {end_timeout!r}")
        self.end_timeout = float(end_timeout)
        self.profile = profile
        self.headless = headless
        self.executable_path = executable_path or chromium_path()
        self.sample_interval = float(sample_interval)
        self.min_key_gap = float(min_key_gap)
        self.viewport = viewport
        self._pw: Any = None
        self._browser: Any = None
        self._page: Any = None
        self._cdp: Any = None
        self._max_updates = DEFAULT_MAX_UPDATES
        self._watchdog = Watchdog(new_marker())
        self._next_page: tuple[str, Any] | None = None  # a page loaded ahead (exact play)

    # ------------------------------------------------------------ lifecycle

    def open(self) -> BrowserPlayer:
        """Launch Chromium (once)."""
        if self._browser is not None:
            return self
        try:
            from playwright.sync_api import sync_playwright
        except ImportError as exc:
            raise RuntimeError(
                "the browser interface needs Playwright: pip install 'totter[web]'"
            ) from exc
        if not Path(self.executable_path).exists():
            raise BrowserStartError(
                f"no Chromium at {self.executable_path} (apt-get install chromium, or set "
                "TOTTER_CHROMIUM); Playwright's own browser download is not used"
            )
        if not self.headless and not (
            os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        ):
            raise BrowserStartError(
                "a browser window (--headed) needs a display, and DISPLAY is not set: play "
                "headless, or run under xvfb-run"
            )
        self._pw = sync_playwright().start()
        try:
            self._browser = self._pw.chromium.launch(
                executable_path=self.executable_path,
                headless=self.headless,
                args=[*CHROMIUM_ARGS, marker_switch(self._watchdog.marker)],
                timeout=LAUNCH_TIMEOUT_MS,
            )
            ctx = self._browser.new_context(
                viewport={"width": self.viewport[0], "height": self.viewport[1]}
            )
            self._page = ctx.new_page()
        except Exception as exc:
            self.close()
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else repr(exc)
            raise BrowserStartError(f"Chromium could not start: {first}") from None
        return self

    def close(self) -> None:
        """Close the browser and Playwright (a browser that went away is let go)."""
        self._next_page = None  # its browser goes with it
        if self._browser is not None:
            try:
                with self._watchdog.armed(CLOSE_TIMEOUT_S):
                    self._browser.close()
            except Exception:  # already gone (killed by the watchdog, or crashed)
                kill_marked(self._watchdog.marker)
            finally:
                self._browser = None
                self._page = None
                self._cdp = None
        if self._pw is not None:
            with contextlib.suppress(Exception):
                self._pw.stop()
            self._pw = None

    def _open(self) -> BrowserPlayer:
        return self.open()

    @property
    def page(self) -> Any:
        """The Playwright page (after :meth:`open`)."""
        if self._page is None:
            raise RuntimeError("the player is not open")
        return self._page

    # ------------------------------------------------------------ one run

    def load(self) -> Any:
        """Load the page fresh and wait until it can be played; return the canvas box."""
        page = self.page
        prof = self.profile
        response = page.goto(prof.url, wait_until="load")
        if response is not None and not response.ok:
            raise RuntimeError(f"{prof.url} answered HTTP {response.status}: not a game page")
        canvas = page.locator(prof.canvas).first  # a page may have more than one canvas
        try:
            canvas.wait_for(state="visible", timeout=30_000)
        except Exception:
            raise RuntimeError(
                f"no canvas matching {prof.canvas!r} on {prof.url} after 30 s: is this a "
                "QWOP page (--canvas selects another)?"
            ) from None
        if prof.ready:
            page.wait_for_function(prof.ready, timeout=30_000)
        if prof.settle_seconds > 0:
            time.sleep(prof.settle_seconds)
        box = canvas.bounding_box()
        if box is None:
            raise RuntimeError(f"the canvas {prof.canvas!r} is not on screen")
        from totter.browser.exact import check_canvas_size

        check_canvas_size(box, prof.canvas)
        return box

    def sample(self, box: dict[str, float]) -> Image.Image:
        """A screenshot of the canvas."""
        return screenshot(self.page, box)

    def sample_small(self, box: dict[str, float], scale: float = 0.25) -> Image.Image:
        """A reduced screenshot of the canvas for colour sampling.

        Uses Chromium's DevTools screenshot with a scale factor (about 3x faster than a
        full-size one, which keeps the detection close to the 0.25 s sampling); falls
        back to :meth:`sample` where that is not available.
        """
        if self._cdp is None:
            try:
                self._cdp = self.page.context.new_cdp_session(self.page)
            except Exception:  # not Chromium
                self._cdp = False
        if self._cdp:
            try:
                return screenshot(self.page, box, scale, self._cdp)
            except Exception:
                self._cdp = False
        return self.sample(box)

    def _set_keys(self, held: int, mask: int) -> None:
        press_keys(self.page.keyboard, held, mask)

    def play(
        self,
        schedule: KeySchedule | Sequence[int] | np.ndarray,
        max_updates: int = DEFAULT_MAX_UPDATES,
        *,
        shot: str | os.PathLike[str] | None = None,
        video: str | os.PathLike[str] | None = None,
        video_stride: int = 1,
    ) -> BrowserRun:
        """Load the page, click, play the schedule (in real time, or exactly), read the result.

        Args:
            schedule: A key schedule (its intro, then its loop repeated, or a run played
                once), or plain key masks, one per update, repeated (Q=8, W=4, O=2, P=1).
            max_updates: The time limit in updates (1350 = 45 s of real time).
            shot: Save the canvas at the end here (PNG).
            video: With ``exact``: save the canvas every ``video_stride`` updates as a
                video here (``.gif``, or ``.mp4`` with imageio-ffmpeg), at 30 updates a
                second.
            video_stride: Updates between two video frames.

        Returns:
            The run's outcome. Problems with the browser or the page come back as
            ``status="error"`` with the reason, never as an exception.

        Raises:
            ValueError: For a bad ``max_updates``, an empty schedule, or a video
                without ``exact``.
        """
        if isinstance(max_updates, bool) or not isinstance(max_updates, (int, np.integer)):
            raise ValueError(f"max_updates must be an integer, got {max_updates!r}")
        if max_updates < 1:
            raise ValueError(f"max_updates must be at least 1, got {max_updates}")
        if video is not None and not self.exact:
            raise ValueError("a video of the run needs exact play")
        if isinstance(video_stride, bool) or not isinstance(video_stride, int) or video_stride < 1:
            raise ValueError(f"video_stride must be a positive integer, got {video_stride!r}")
        if video is not None:
            check_video_disk(Path(video), int(max_updates), video_stride)
        self._max_updates = int(max_updates)
        if not isinstance(schedule, KeySchedule):
            schedule = KeySchedule(np.asarray(schedule))
        masks = schedule.unrolled(int(max_updates))
        budget = self.play_budget(int(max_updates))
        t0 = time.monotonic()
        with self._watchdog.armed(budget) as dog:
            if self.exact:
                run = self._play_exact(masks, int(max_updates), shot, video, video_stride)
            else:
                run = self._play_real_time(masks, int(max_updates), shot)
        if dog.fired:  # the browser was killed: it must start anew for the next play
            self._browser = self._page = self._cdp = None
            self.close()
            mode = "exact" if self.exact else "real-time"
            why = (
                f"the page did not answer within {budget:.0f} s (a play of {max_updates} "
                "updates), so its browser was stopped"
            )
            return BrowserRun("error", math.nan, math.nan, 0, t0, None, 0, 0, "", why, mode)
        return run

    def play_budget(self, max_updates: int) -> float:
        """Real seconds a play of ``max_updates`` may take before its browser is stopped.

        Loading and starting (``start_timeout``), then the run: in real time its game
        time; exactly, at ``pace`` or else a tenth of a second an update (the real page
        plays about 70 a second on a loaded 2-core machine), and ``end_timeout`` for the
        end (the panel read, a screenshot).
        """
        game_seconds = max_updates / UPDATES_PER_SECOND
        if not self.exact:
            return self.start_timeout + game_seconds + self.end_timeout
        run = game_seconds / self.pace if self.pace else max_updates * 0.1
        return self.start_timeout + run + self.end_timeout

    def _play_exact(
        self,
        masks: np.ndarray,
        max_updates: int,
        shot: str | os.PathLike[str] | None,
        video: str | os.PathLike[str] | None,
        video_stride: int,
    ) -> BrowserRun:
        from totter.browser.exact import open_page, play_exact

        frames = FrameFiles(Path(video)) if video is not None else None
        page = self._take_next_page()

        def preload() -> None:  # the next play's page loads while this one plays
            with contextlib.suppress(Exception):
                opened = open_page(
                    self._browser, self.profile, self.viewport, self.start_timeout, until="commit"
                )
                self._next_page = (self.profile.url, opened)

        t0 = time.monotonic()
        try:
            run = play_exact(
                self._browser_or_open(),
                self.profile,
                masks,
                max_updates,
                viewport=self.viewport,
                pace=self.pace,
                start_timeout=self.start_timeout,
                shot=Path(shot) if shot is not None else None,
                on_frame=frames.add if frames is not None else None,
                video_stride=video_stride,
                page=page,
                on_started=preload,
            )
        except Exception as exc:  # the page or the browser failed: an error run, as ever
            if frames is not None:
                frames.close()
            msg = str(exc).splitlines()[0] if str(exc) else repr(exc)
            return BrowserRun("error", math.nan, math.nan, 0, t0, None, 0, 0, "", msg, "exact")
        if frames is not None:
            try:  # a full disk loses the video, never the result
                frames.save(Path(video), fps=UPDATES_PER_SECOND / video_stride)  # type: ignore[arg-type]
            except (OSError, ValueError, RuntimeError) as exc:
                raise VideoNotSavedError(run, video, exc) from exc  # type: ignore[arg-type]
            finally:
                frames.close()
        return run

    def _take_next_page(self) -> Any:
        """The page loaded ahead for this play, if it is of the profile's URL (else None)."""
        url, page = self._next_page or (None, None)
        self._next_page = None
        if page is not None and url != self.profile.url:
            with contextlib.suppress(Exception):
                page.context.close()
            return None
        return page

    def _browser_or_open(self) -> Any:
        if self._browser is None:
            self.open()
        return self._browser

    def _play_real_time(
        self, masks: np.ndarray, max_updates: int, shot: str | os.PathLike[str] | None
    ) -> BrowserRun:
        plan = key_plan(masks, max_updates, self.min_key_gap)
        prof = self.profile
        try:
            box = self.load()
            cx = box["x"] + prof.click[0] * box["width"]
            cy = box["y"] + prof.click[1] * box["height"]
            self.page.mouse.click(cx, cy)
        except Exception as exc:  # the page did not load or has no canvas
            now = time.monotonic()
            msg = str(exc).splitlines()[0] if str(exc) else repr(exc)
            return BrowserRun("error", math.nan, math.nan, 0, now, None, 0, 0, "", msg)
        t0 = time.monotonic()
        held = 0
        events = 0
        samples = 0
        i = 0
        next_sample = t0 + self.sample_interval
        deadline = t0 + max_updates / UPDATES_PER_SECOND
        over: Image.Image | None = None
        detected_at: float | None = None
        try:
            while True:
                now = time.monotonic()
                if i < len(plan) and now >= t0 + plan[i][0]:
                    self._set_keys(held, plan[i][1])
                    held = plan[i][1]
                    events += 1
                    i += 1
                    continue
                if now >= next_sample:
                    img = self.sample_small(box)
                    samples += 1
                    if prof.game_over.matches(img):
                        detected_at = time.monotonic()
                        over = self.sample(box)  # full size, for OCR
                        break
                    next_sample += self.sample_interval
                    if next_sample < time.monotonic():
                        next_sample = time.monotonic() + self.sample_interval
                    continue
                if now >= deadline:
                    break
                wake = min(next_sample, deadline, t0 + plan[i][0] if i < len(plan) else deadline)
                time.sleep(max(0.0, min(wake - time.monotonic(), 0.05)))
        except Exception as exc:  # the browser or page went away mid-run
            msg = str(exc).splitlines()[0] if str(exc) else repr(exc)
            elapsed = time.monotonic() - t0
            return BrowserRun("error", math.nan, elapsed, 0, t0, None, events, samples, "", msg)
        finally:
            with contextlib.suppress(Exception):
                self._set_keys(held, 0)
        elapsed = (detected_at if detected_at is not None else time.monotonic()) - t0
        run = self._result(box, over, t0, detected_at, elapsed, events, samples)
        if shot is not None:
            from totter.browser.exact import save_shot

            save_shot(self.sample(box), Path(shot))
        return replace(run, wall_seconds=elapsed)

    def _result(
        self,
        box: dict[str, float],
        over: Image.Image | None,
        t0: float,
        detected_at: float | None,
        elapsed: float,
        events: int,
        samples: int,
    ) -> BrowserRun:
        prof = self.profile
        try:
            if over is None:  # time-out: read the running distance
                hud = read_hud(prof, self.sample(box))
                status = "timeout"
                read = hud
                seconds = hud.seconds
            else:
                if prof.ocr_delay > 0:
                    time.sleep(prof.ocr_delay)
                    over = self.sample(box)
                status, read = read_panel(prof, over)
                if read.distance is None:  # a frame late? look once more
                    time.sleep(0.1)
                    over = self.sample(box)
                    status, read = read_panel(prof, over)
                seconds = read.seconds
                if status == "finished" and prof.finish_box is not None and seconds is not None:
                    seconds = seconds * 10  # the finish panel shows the timer over ten
                if seconds is None:  # the running timer, if the page shows one
                    seconds = read_hud(prof, over).seconds
                    if seconds is not None and abs(seconds - elapsed) > 1.0:
                        seconds = None  # a misread: the wall clock is within a frame or so
        except Exception as exc:  # a run must never crash its caller
            return BrowserRun(
                "error", math.nan, elapsed, 0, t0, detected_at, events, samples, "", repr(exc)
            )
        if read.distance is None:
            return BrowserRun(
                "error",
                math.nan,
                elapsed,
                0,
                t0,
                detected_at,
                events,
                samples,
                read.text,
                f"OCR found no distance in {read.text!r}",
            )
        secs = float(seconds) if seconds is not None else elapsed
        updates = round(secs * UPDATES_PER_SECOND)
        if over is None:  # a time-out lasts the limit, as in a simulated evaluation
            updates = self._max_updates
            secs = updates / UPDATES_PER_SECOND
        return BrowserRun(
            status=status,
            distance=float(read.distance),
            game_seconds=secs,
            updates=updates,
            started_at=t0,
            detected_at=detected_at,
            key_events=events,
            samples=samples,
            ocr_text=read.text,
        )
