"""``play-in-browser``'s option checks (no browser needed): an MP4 without its writer is
refused before the play, a video that cannot be saved never hides the result, --pace is
bounded, and a gait file's ``max_updates`` is checked against the option's bound."""

from __future__ import annotations

import errno
import json
import sys
from pathlib import Path

import pytest
from PIL import Image

pytest.importorskip("playwright")

from tests.cli.invoking import invoke, one_error

from totter.browser import interface

RUN = Path(__file__).parents[1] / "data" / "finishing-run.json"
EXACT = ("--page", "qwop", "--url", "http://127.0.0.1:9/qwop-layout", "--exact")


@pytest.fixture
def no_browser(monkeypatch):
    """Any attempt to start a player fails the test."""

    def refuse(*args, **kwargs):
        raise AssertionError("a browser was started")

    monkeypatch.setattr(interface.BrowserPlayer, "__init__", refuse)


def test_an_mp4_without_imageio_ffmpeg_is_refused_before_the_play(
    tmp_path, monkeypatch, no_browser
):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import fails
    video = tmp_path / "x.mp4"
    one_error(invoke("play-in-browser", RUN, *EXACT, "--video", video), "imageio-ffmpeg")
    assert not video.exists()


@pytest.mark.parametrize("pace", ["1e-300", "1e-9", "0.001", "1001", "nan"])
def test_pace_is_bounded(pace, no_browser):
    one_error(invoke("play-in-browser", RUN, *EXACT, "--pace", pace), "--pace", "[0.01, 1000]")


def test_a_video_that_cannot_be_saved_never_hides_the_result(tmp_path, monkeypatch):
    """The play ends, the result is printed, then the video's error (exit 2)."""
    from totter.browser import exact
    from totter.browser.page import BrowserRun

    def played(browser, profile, masks, max_updates, *, on_frame=None, **kwargs):
        on_frame(Image.new("RGB", (64, 40)))  # one frame (kept on disk; the save fails)
        return BrowserRun("finished", 100.0, 52.9, 1587, 0.0, None, 10, 0, "", None, "exact")

    def full_disk(frames, path, fps=None):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    import totter.render.video

    monkeypatch.setattr(exact, "play_exact", played)
    # No browser is started: the player is entered without one (so this runs where no
    # Chromium is installed) and the play is the stand-in above.
    monkeypatch.setattr(interface.BrowserPlayer, "_open", lambda self: self)
    monkeypatch.setattr(interface.BrowserPlayer, "_browser_or_open", lambda self: None)
    monkeypatch.setattr(totter.render.video, "save_video", full_disk)
    video = tmp_path / "v.gif"
    for extra in ((), ("--json",)):
        result = invoke("play-in-browser", RUN, *EXACT, "--video", video, "--force", *extra)
        assert result.exit_code == 2, result.output
        # The result first (human text on stderr, the JSON line on stdout), then the error.
        last = result.stderr.strip().splitlines()[-1]
        assert last.startswith("error: ") and "v.gif was not saved" in last, result.stderr
        assert "No space left on device" in last
        if extra:
            line = json.loads(result.stdout.strip().splitlines()[-1])
            assert (line["status"], line["distance"], line["updates"]) == ("finished", 100.0, 1587)
        else:
            assert "outcome:       finished" in result.stderr
            assert "distance:      100.0 m" in result.stderr


@pytest.mark.parametrize("stored", [400_000, 250_000, 108_001, 1e12, 0, "45"])
def test_a_gait_files_max_updates_is_one_error_naming_file_and_field(tmp_path, stored, no_browser):
    gait = tmp_path / "g.json"
    obj = json.loads(RUN.read_text())
    obj["max_updates"] = stored
    gait.write_text(json.dumps(obj))
    one_error(invoke("play-in-browser", gait, *EXACT), "g.json", "max_updates")


def test_the_option_and_the_file_share_one_bound(no_browser):
    from totter.cli.play_in_browser import MAX_BROWSER_UPDATES
    from totter.gaits.files import MAX_FILE_UPDATES

    assert MAX_BROWSER_UPDATES == MAX_FILE_UPDATES
    one_error(invoke("play-in-browser", RUN, *EXACT, "--max-updates", "108001"), "--max-updates")
