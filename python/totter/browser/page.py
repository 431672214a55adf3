"""What a QWOP page is and how it is read: its layout, its keys, the run played on it.

:class:`PageProfile` describes a page (where its canvas is, where to click, how its
game-over screen looks, where the distance is written); :func:`read_panel` and
:func:`read_hud` read a canvas image of it by OCR; :class:`BrowserRun` is what a play
on it gave. Both players (real-time, in :mod:`totter.browser.interface`, and exact, in
:mod:`totter.browser.exact`) use them.
"""

from __future__ import annotations

import base64
import io
import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from PIL import Image

from totter.browser.detect import QWOP_PANEL_RGB, ColourSignature
from totter.browser.ocr import ReadResult, ocr_text, read_agreed, read_result, side_by_side
from totter.game import KEY_BITS

#: Wait after loading the real QWOP page before the click (its assets load in 2-3 s).
QWOP_SETTLE_SECONDS = 4.0
#: Playwright key names of the mask bits.
KEY_NAMES: dict[int, str] = {bit: key.lower() for key, bit in KEY_BITS.items()}

Box = tuple[float, float, float, float]


def press_keys(keyboard: Any, held: int, mask: int, *, again: bool = False) -> int:
    """Change the keys held from ``held`` to ``mask``; the key events sent.

    Keys that go are released first, then keys that come are pressed; with ``again``,
    every key of ``mask`` is released and pressed anew (a press the page missed).
    """
    events = 0
    for bit, name in KEY_NAMES.items():
        if held & bit and (not mask & bit or again):
            keyboard.up(name)
            events += 1
    for bit, name in KEY_NAMES.items():
        if mask & bit and (not held & bit or again):
            keyboard.down(name)
            events += 1
    return events


@dataclass(frozen=True)
class PageProfile:
    """How to drive and read one QWOP page.

    Boxes are (left, top, right, bottom) as fractions of the game canvas.

    Attributes:
        url: The page.
        canvas: CSS selector of the game's canvas.
        click: Where to click to start (fractions of the canvas).
        game_over: The colour signature of the game-over screen.
        result_box: Where the game-over screen shows the distance (and time).
        finish_box: Where a finish's panel shows its result, if not in ``result_box``
            (the real page: white on a dark bar, lower down; the bar is found inside).
        hud_box: Where the running distance is shown (read on a time-out).
        panel_box: Where a panel (game over, intro, help) shows its words.
        game_over_words: Words every game-over panel of the page shows (and no other
            panel), in lower case; empty: none are looked for.
        ready: A JavaScript expression that is true once the page can be played, or
            None to wait only for the canvas.
        settle_seconds: Extra wait after the page is ready, before the click.
        ocr_delay: Wait between detecting the game-over screen and reading it (for
            pages that animate the panel in).
    """

    url: str
    canvas: str = "canvas"
    click: tuple[float, float] = (0.5, 0.5)
    game_over: ColourSignature = field(default_factory=ColourSignature)
    result_box: Box = (0.0, 0.0, 1.0, 1.0)
    finish_box: Box | None = None
    hud_box: Box = (0.0, 0.0, 1.0, 0.2)
    panel_box: Box = (0.15, 0.15, 0.85, 0.85)
    game_over_words: tuple[str, ...] = ()
    ready: str | None = None
    settle_seconds: float = 0.0
    ocr_delay: float = 0.0

    @classmethod
    def totter(cls, base_url: str) -> PageProfile:
        """The ``totter serve`` play page at ``base_url`` (e.g. http://127.0.0.1:8000)."""
        from totter.render.look import hud_text_box

        return cls(
            url=base_url.rstrip("/") + "/play",
            canvas="#game",
            click=(0.5, 0.8),
            game_over=ColourSignature(),
            # Inside the panel's white frame (static/draw.js: 60..580 x 70..330 px).
            result_box=(75 / 640, 85 / 400, 565 / 640, 290 / 400),
            hud_box=hud_text_box(),  # the score and clock (static/draw.js, from the look)
            ready="document.body.dataset.drawn !== undefined && "
            "document.body.dataset.session !== undefined",
        )

    @classmethod
    def qwop(cls, url: str) -> PageProfile:
        """The real HTML5 QWOP page's layout, at ``url`` (measured in headless Chromium).

        The game is the first canvas inside ``#gameContent`` (640 x 400); it loads its
        assets for 2-3 s, then a click in its centre starts it. The running distance
        ("N.N metres") is at the top centre. On a fall a light grey panel, RGB (237, 237,
        237), covers about 24 % of the canvas (within a tolerance of 40; about 3 % during
        play), with the result ("N.N metres") in the middle; a finish's panel (NATIONAL
        HERO) shows "<d> metres in <s> seconds" in white on a dark bar at about 0.54-0.63
        of the canvas height and 0.26-0.75 of its width, which a long result overhangs
        (its first and last letters stand on the light panel), ``s`` being the timer
        rounded to a second, over ten. Both end panels say "press space to restart"; the
        intro ("click to begin") and help ("click to resume") panels are light too, and
        say neither. The server's
        ``/qwop-layout`` page draws our game the same way (for tests).
        """
        return cls(
            url=url,
            canvas="#gameContent canvas",
            click=(0.5, 0.5),
            game_over=ColourSignature(colour=QWOP_PANEL_RGB, tolerance=40, min_fraction=0.16),
            result_box=(0.325, 0.46, 0.666, 0.5475),
            finish_box=(0.1, 0.53, 0.9, 0.64),
            hud_box=(0.36, 0.05, 0.63, 0.13),
            panel_box=(0.19, 0.15, 0.83, 0.83),
            game_over_words=("restart",),
            ready=None,
            settle_seconds=QWOP_SETTLE_SECONDS,
        )

    @classmethod
    def totter_at(cls, url: str) -> PageProfile:
        """Our play page's layout at ``url``: a server's base URL gets ``/play`` added."""
        from urllib.parse import urlsplit

        if urlsplit(url).path in ("", "/"):
            return cls.totter(url)
        return cls.totter(url).with_url(url)

    def with_url(self, url: str) -> PageProfile:
        """The same profile for another URL."""
        return replace(self, url=url)


@dataclass(frozen=True)
class BrowserRun:
    """One run of a gait on a page, with the same fields as a simulated evaluation.

    Attributes:
        status: ``"fallen"``, ``"finished"``, ``"timeout"`` or ``"error"``.
        distance: Metres read by OCR (NaN if unreadable).
        game_seconds: The time read on the page if shown, else the wall-clock time
            from the click to the detection (the game's timer runs in real time).
        updates: ``round(game_seconds * 30)``.
        started_at: ``time.monotonic()`` of the starting click.
        detected_at: ``time.monotonic()`` of the sample that saw the game-over screen
            (None on a time-out or error).
        key_events: Key state changes sent.
        samples: Colour samples taken.
        ocr_text: What OCR read.
        error: What went wrong, for ``status == "error"``.
        mode: ``"real-time"`` (keys at wall-clock moments, as the paper) or ``"exact"``
            (the page's own loop under a paused clock, keys between updates).
        shown_seconds: The time a finish's panel shows (the timer rounded to a
            second, over ten), if read.
        pre_click_updates: Updates between the runner's appearance and the first click,
            when the mode knows it (exact play: 0).
        wall_seconds: Wall-clock seconds of the play, from the click.
        page_ms: Fake milliseconds the page's clock ran (exact play).
        checks: Checks of the page against the engine's path that passed (exact play).
    """

    status: str
    distance: float
    game_seconds: float
    updates: int
    started_at: float
    detected_at: float | None
    key_events: int
    samples: int
    ocr_text: str = ""
    error: str | None = None
    mode: str = "real-time"
    shown_seconds: float | None = None
    pre_click_updates: int | None = None
    wall_seconds: float | None = None
    page_ms: float | None = None
    checks: int | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready fields (NaN becomes None)."""
        out: dict[str, Any] = {
            "status": self.status,
            "distance": None if math.isnan(self.distance) else self.distance,
            "game_seconds": None if math.isnan(self.game_seconds) else self.game_seconds,
            "updates": self.updates,
            "key_events": self.key_events,
            "samples": self.samples,
            "mode": self.mode,
        }
        for name in (
            "shown_seconds",
            "pre_click_updates",
            "wall_seconds",
            "page_ms",
            "checks",
        ):
            value = getattr(self, name)
            if value is not None:
                out[name] = value
        if self.error:
            out["error"] = self.error
        return out


def crop(image: Image.Image, box: Box) -> Image.Image:
    """The part of ``image`` inside ``box`` (fractions of its size)."""
    w, h = image.size
    return image.crop((round(box[0] * w), round(box[1] * h), round(box[2] * w), round(box[3] * h)))


def screenshot(
    page: Any, box: dict[str, float], scale: float = 1.0, cdp: Any = None
) -> Image.Image:
    """A screenshot of the canvas at ``box``, reduced by ``scale``.

    With a DevTools session (``cdp``), Chromium scales it itself (a reduced one is about
    3x faster than a full-size one); else Playwright's screenshot is resized.
    """
    clip = {k: box[k] for k in ("x", "y", "width", "height")}
    if cdp is not None:
        shot = cdp.send(
            "Page.captureScreenshot", {"format": "png", "clip": {**clip, "scale": scale}}
        )
        return Image.open(io.BytesIO(base64.b64decode(shot["data"]))).convert("RGB")
    png = page.screenshot(clip=clip, type="png", animations="allow", caret="initial")
    image = Image.open(io.BytesIO(png)).convert("RGB")
    if scale != 1.0:
        size = (max(1, round(image.width * scale)), max(1, round(image.height * scale)))
        image = image.resize(size, Image.Resampling.BILINEAR)
    return image


#: Grey level under which a pixel is the finish bar's (or the scene's), not the panel's.
BAR_DARK = 96
#: Grey level from which a pixel is the finish text's white (the panel is 237).
TEXT_WHITE = 250
#: Grey level under which a column beside the bar is no longer the light panel (its
#: frame, or the scene beyond): the text cannot overflow past it.
PANEL_EDGE = 150


def _dark_bar(image: Image.Image) -> Image.Image:
    """The dark bar inside ``image`` with a finish's light text on it, or ``image``.

    The bar is the rows that are mostly dark across the middle of ``image`` and, in
    them, the run of columns through the middle whose top and bottom rows are dark
    (the scene beyond the panel may be dark too, but the light panel separates it from
    the bar). The real page's bar is narrower than a long result ("100.1 metres in 10.6
    seconds"), whose first and last letters then stand out over the panel, white on
    light grey: the columns beside the bar that hold such white are kept, with
    everything in them that is not that white painted the bar's colour, and a margin of
    it added on both sides, so the reading sees the whole text on one dark bar.
    """
    grey = np.asarray(image.convert("L"), dtype=np.int16)
    w = grey.shape[1]
    middle = grey[:, w * 3 // 10 : max(w * 3 // 10 + 1, w * 7 // 10)]
    rows = np.flatnonzero((middle < BAR_DARK).mean(axis=1) > 0.5)
    if rows.size < 8:
        return image
    band = grey[rows[0] : rows[-1] + 1]
    # The text keeps off the bar's top and bottom rows: a column is the bar's where
    # those are dark, through the letters too.
    edges = np.concatenate([band[:3], band[-3:]])
    dark_cols = (edges < BAR_DARK).all(axis=0)
    centre = w // 2
    if not dark_cols[centre]:
        return image
    left, right = centre, centre
    while left > 0 and dark_cols[left - 1]:
        left -= 1
    while right < w - 1 and dark_cols[right + 1]:
        right += 1
    if right - left + 1 < 16:
        return image
    reach = 2 * band.shape[0]  # a letter or two: how far the text may stand out
    first = _overflow(band, range(left - 1, max(-1, left - 1 - reach), -1), left)
    last = _overflow(band, range(right + 1, min(w, right + 1 + reach)), right)
    bar_colour = int(np.median(band[:, left : right + 1][band[:, left : right + 1] < BAR_DARK]))
    out = band[:, first : last + 1].copy()
    outside = np.ones(out.shape[1], dtype=bool)
    outside[left - first : right - first + 1] = False
    out[:, outside] = np.where(out[:, outside] >= TEXT_WHITE, out[:, outside], bar_colour)
    pad = np.full((out.shape[0], band.shape[0] // 2), bar_colour, dtype=out.dtype)
    out = np.concatenate([pad, out, pad], axis=1)
    return Image.fromarray(out.astype(np.uint8)).convert("RGB")


def _overflow(band: np.ndarray, columns: range, edge: int) -> int:
    """The outermost column with the text's white beside the bar, else ``edge``.

    ``columns`` walk outwards from the bar's ``edge`` column; the walk stops where the
    light panel ends (a darker pixel: its frame, or the scene).
    """
    found = edge
    for x in columns:
        column = band[:, x]
        if (column < PANEL_EDGE).any():
            break
        if (column >= TEXT_WHITE).any():
            found = x
    return found


def read_panel(
    profile: PageProfile, image: Image.Image, *, agreed: bool = False
) -> tuple[str, ReadResult]:
    """Read the game-over panel of ``image`` (the canvas): ``(status, what was read)``.

    A finish's panel shows a distance and a time (in :attr:`PageProfile.finish_box`, if
    the page puts it apart, else in the result box); a fall's shows a distance. A result
    box with a time, or 100 m or more, is a finish too. With ``agreed``, each text is
    read until two readings agree (:func:`~totter.browser.ocr.read_agreed`).
    """
    read_text = read_agreed if agreed else read_result
    calls = [(read_text, crop(image, profile.result_box))]
    if profile.finish_box is not None:  # both boxes read side by side
        calls.append((read_text, _dark_bar(crop(image, profile.finish_box))))
    read, *finish = side_by_side(calls)
    if finish and finish[0].distance is not None and finish[0].seconds is not None:
        return "finished", finish[0]
    done = read.seconds is not None or (read.distance or 0.0) >= 100.0
    return ("finished" if done else "fallen"), read


def read_hud(profile: PageProfile, image: Image.Image, *, agreed: bool = False) -> ReadResult:
    """Read the running distance of ``image`` (the canvas), agreed as in :func:`read_panel`."""
    return (read_agreed if agreed else read_result)(crop(image, profile.hud_box))


def read_panel_words(profile: PageProfile, image: Image.Image) -> str:
    """All the text of the panel area of ``image`` (to tell a game-over panel from others)."""
    return ocr_text(crop(image, profile.panel_box))
