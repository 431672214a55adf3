"""What exact play checks as it goes: that the page follows the engine's path.

A page that has left the engine's path (a key seen one update late, a lost click, a
panel in the way, another game) must never be reported as a result: each check here
either passes, is inconclusive (a reading that could not be made, counted and passed
over), or raises :class:`LostStepError` naming the update and what differed.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from PIL import Image

from totter.browser.detect import MOVE_BANDS, scene_shift
from totter.browser.ocr import ReadResult, prepare_scaled_read, side_by_side
from totter.browser.page import read_hud, read_panel, read_panel_words
from totter.errors import TotterError

#: A play in progress (:class:`totter.browser.exact.Play`) and the engine's prediction
#: (:class:`totter.browser.exact.Prediction`); named here only as ``Any``, since that
#: module uses this one.
Play = Any
Prediction = Any

#: Half-size pixels by which the track's move over one update may differ from the engine's.
TRACK_SLACK = 1.5
#: Correlation below which a track move is not read (the camera moved up, or nothing to see).
TRACK_CORRELATION = 0.8
#: How much better the track must match at another shift than near the engine's to count
#: as having moved there.
TRACK_CORRELATION_GAP = 0.05
#: Updates after the engine's end for which a late panel is looked for (to name it).
LATE_PANEL_UPDATES = 3
#: Words of panels that are not a game-over panel (the intro's, the help's), lower case.
NOT_GAME_OVER_WORDS = ("click to begin", "click to resume", "having trouble", "need a hand")
#: Fake milliseconds the page draws its game-over panel before it is read.
PANEL_SETTLE_MS = 400.0
#: Clock jumps the panel's settling time is run in.
PANEL_SETTLE_JUMPS = 2


class ExactPlayError(TotterError, RuntimeError):
    """The page could not be played exactly; the text says why."""


class LostStepError(ExactPlayError):
    """The page left the engine's path: its game is not the engine's from ``update`` on."""

    def __init__(self, update: int, why: str) -> None:
        super().__init__(f"lost step with the page at update {update}: {why}")
        self.update = update


def _metres(value: float) -> int:
    return round(value * 10)


def check_hud(play: Play, profile: Any, prediction: Prediction, k: int) -> None:
    """The running distance the page shows after update ``k`` is the engine's.

    A misread is not a lost step: the distance is read a second time, larger, and the
    page is only said to differ when both readings agree on another distance.
    """
    play.checks += 1
    image = play.canvas()
    want = float(prediction.score[k])
    first = read_hud(profile, image).distance
    if first is not None and _metres(first) == _metres(want):
        return
    second = prepare_scaled_read(_hud_crop(profile, image), 3).distance
    if second is not None and _metres(second) == _metres(want):
        return
    if first is not None and second is not None and _metres(first) == _metres(second):
        raise LostStepError(k, f"the page shows {first} m, the engine {want} m")
    play.inconclusive += 1


def _hud_crop(profile: Any, image: Image.Image) -> Image.Image:
    from totter.browser.page import crop

    return crop(image, profile.hud_box)


def check_no_panel(play: Play, profile: Any, k: int, end: int, *, final: bool = False) -> None:
    """No panel covers the game after update ``k``, before the engine's end."""
    small = play.canvas(0.25)
    if profile.game_over.matches(small):
        where = "at the time limit" if final else f"before the engine's end at update {end}"
        raise LostStepError(k, f"the page shows a panel {where}, where the engine's game goes on")


def check_track_move(
    play: Play, prediction: Prediction, before: Image.Image, after: Image.Image, k: int
) -> None:
    """The track moved over update ``k + 1`` as the page draws the engine's camera.

    The page draws each update's picture with the camera of the update before (the game
    moves its camera after the physics step; the picture of update ``k + 1`` shows where
    it stood after update ``k``): so the track's move from the picture after ``k``
    updates to the one after ``k + 1`` is the engine's camera move over update ``k``. On
    the real page every one of 97 checks (two runs) matched so, where a third of them
    missed the camera move of update ``k + 1`` itself: a run that brakes hard at a check
    (the camera slowing from 8 to 3 pixels an update) was called a lost step though the
    page went on to the engine's finish. ``k`` >= 1 (the checks start later).
    """
    expected = -float(prediction.camera_px[k] - prediction.camera_px[k - 1]) / 2
    if abs(expected) < 1.0:
        return  # too small a move to tell from none
    play.checks += 1
    verdicts = [_band_move(before, after, expected, band) for band in MOVE_BANDS]
    if any(v is None for v in verdicts):
        return  # seen to move as the engine's camera did
    seen = [v for v in verdicts if v is not _UNSEEN]
    if len(seen) < len(verdicts):
        play.inconclusive += 1  # a band with too little to see: not a verdict
        return
    moved = seen[0]
    raise LostStepError(
        k + 1,
        f"the track moved {-2 * moved:+.0f} px with the camera, the engine's camera "
        f"{-2 * expected:+.0f} px",
    )


_UNSEEN = object()


def _band_move(before: Image.Image, after: Image.Image, expected: float, band: Any) -> Any:
    """In one band: None if the track moved as expected, else the move seen, or _UNSEEN."""
    anywhere, best = scene_shift(before, after, round(abs(expected)) + 8, band=band)
    near, correlation = scene_shift(before, after, 6, around=round(expected), band=band)
    flat = min(scene_shift(before, after, 1, around=s, band=band)[1] for s in (-40, 40))
    if best < TRACK_CORRELATION or flat > best - TRACK_CORRELATION_GAP:
        return _UNSEEN  # too little to see: the camera moved up, or no marks along it
    # A repeating track matches at other shifts as well as near the engine's.
    moved = anywhere if correlation < best - TRACK_CORRELATION_GAP else near
    return None if abs(moved - expected) <= TRACK_SLACK else moved


def _read_panel_agreed(profile: Any, image: Image.Image) -> tuple[str, ReadResult]:
    return read_panel(profile, image, agreed=True)


def is_game_over_panel(profile: Any, image: Image.Image) -> tuple[bool, str]:
    """Whether the panel on ``image`` is a game-over panel: ``(verdict, its words)``.

    It must say the profile's :attr:`~totter.browser.page.PageProfile.game_over_words`
    (the real page: "press space to restart") and none of the intro's or the help's.
    """
    words = read_panel_words(profile, image)
    low = " ".join(words.lower().split())
    if any(word in low for word in NOT_GAME_OVER_WORDS):
        return False, words
    return all(word in low for word in profile.game_over_words), words


def read_end_panel(
    play: Play, profile: Any, prediction: Prediction, run_updates: Callable[[Play, int], None]
) -> tuple[str, ReadResult, Image.Image]:
    """Read the game-over panel at the engine's end: ``(status, read, canvas)``.

    The panel must show at the engine's end update: the updates before it were looked
    at (:func:`check_no_panel`), so a panel that comes later means the page's game ended
    later, and is a lost step; a panel whose text is the intro's or the help's is too.

    Raises:
        LostStepError: When no game-over panel shows, or not at the engine's update, or
            what it says is not the engine's end.
    """
    end = prediction.updates
    for late in range(LATE_PANEL_UPDATES + 1):
        if profile.game_over.matches(play.canvas(0.25)):
            if late:
                why = f"the page's game ended at update {end + late}, the engine's at {end}"
                raise LostStepError(end + late, why)
            break
        if late == LATE_PANEL_UPDATES:
            why = "the page shows no game-over panel where the engine's game ends"
            raise LostStepError(end, why)
        run_updates(play, 1)
    # The panel's text is read once the page has drawn it for a while.
    # The loop is not followed from here, so the clock jumps (one frame drawn a jump, each
    # under the loop's 0.25 s cap) instead of running every frame on the way.
    for _ in range(PANEL_SETTLE_JUMPS):
        play.jump_to(play.now_ms + PANEL_SETTLE_MS / PANEL_SETTLE_JUMPS)
    image = play.canvas()
    # The panel's words and its result are read side by side (Tesseract processes).
    (over, words), (status, read) = side_by_side(
        [(is_game_over_panel, profile, image), (_read_panel_agreed, profile, image)]
    )
    if not over:
        flat = " ".join(words.split())
        raise LostStepError(end, f"the panel shown is not a game-over panel ({flat!r})")
    if read.distance is None:
        raise ExactPlayError(f"the game-over panel could not be read ({read.text!r})")
    if status != prediction.status:
        raise LostStepError(end, f"the page's game is {status}, the engine's {prediction.status}")
    if read.distance is not None and _metres(read.distance) != _metres(prediction.distance):
        raise LostStepError(
            end, f"the panel shows {read.distance} m, the engine {prediction.distance} m"
        )
    want = prediction.shown_seconds
    if want is not None and read.seconds is not None and read.seconds != want:
        raise LostStepError(end, f"the panel shows {read.seconds} s, the engine {want} s")
    return status, read, image
