"""The browser interface's parts that need no browser: colours, key timing, OCR parsing."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from PIL import Image, ImageDraw, ImageFont

from totter.browser.detect import TOTTER_PANEL_RGB, ColourSignature
from totter.browser.interface import MIN_KEY_GAP, key_plan
from totter.browser.ocr import parse_result, read_result
from totter.browser.page import KEY_NAMES
from totter.gaits import KeySchedule


def scene(panel: bool) -> Image.Image:
    img = Image.new("RGB", (640, 400), (159, 211, 240))
    d = ImageDraw.Draw(img)
    d.rectangle((0, 343, 640, 400), fill=(180, 83, 61))
    d.rectangle((250, 100, 320, 340), fill=(232, 180, 142))
    if panel:
        d.rectangle((60, 70, 580, 330), fill=TOTTER_PANEL_RGB)
    return img


def test_colour_signature_tells_game_over_from_play():
    sig = ColourSignature()
    assert sig.matches(scene(True)) and not sig.matches(scene(False))
    assert 0.45 < sig.fraction(scene(True)) < 0.6
    assert sig.fraction(scene(False)) == 0.0


def test_signature_learnt_from_a_reference_screenshot():
    sig = ColourSignature.from_reference(scene(True))
    assert np.allclose(sig.colour, TOTTER_PANEL_RGB, atol=8)
    assert sig.matches(scene(True)) and not sig.matches(scene(False))


def test_signature_learnt_against_normal_play():
    # A game-over screen where the sky still dominates: the panel grows the most.
    over = scene(False)
    ImageDraw.Draw(over).rectangle((200, 120, 440, 280), fill=(250, 240, 60))
    sig = ColourSignature.from_reference(over, normal=scene(False))
    assert np.allclose(sig.colour, (250, 240, 60), atol=8)
    assert sig.matches(over) and not sig.matches(scene(False))


def test_signature_validates():
    with pytest.raises(ValueError):
        ColourSignature(colour=(0, 0, 300))
    with pytest.raises(ValueError):
        ColourSignature(min_fraction=0)


def test_key_plan_follows_the_schedule_in_real_time():
    masks = KeySchedule([8] * 5 + [2] * 5).unrolled(30)
    plan = key_plan(masks, 30)
    assert plan == [(0.0, 8), (5 / 30, 2), (10 / 30, 8), (15 / 30, 2), (20 / 30, 8), (25 / 30, 2)]


def test_key_presses_are_at_least_50_ms_apart():
    masks = np.array([8, 4, 2, 1, 0, 8, 8, 8, 8, 8, 4] * 20, dtype=np.uint8)
    plan = key_plan(masks, len(masks))
    times = [t for t, _ in plan]
    assert min(np.diff(times)) >= MIN_KEY_GAP - 1e-12
    # Every change is still played, only later; the last state is the schedule's.
    assert len(plan) > 40 and plan[-1][1] in (4, 8)
    assert all(t >= k / 30 - 1e-12 for (t, _), k in zip(plan, range(len(plan)), strict=False))


def test_key_names_follow_the_mask_bits():
    assert KEY_NAMES == {8: "q", 4: "w", 2: "o", 1: "p"}


@pytest.mark.parametrize(
    ("text", "distance", "seconds"),
    [
        ("YOU FELL\n12.3 metres\n", 12.3, None),
        ("YOU FELL\n-1.3 metres", -1.3, None),
        ("YOU FELL\n\u22120.5 metres", -0.5, None),
        ("FINISHED!\n100.2 metres\nin 38.4 seconds", 100.2, 38.4),
        ("0.7 metres\ntime 5.1 s\n", 0.7, 5.1),
        ("1.1 metres\ntime 2.2 5s\n", 1.1, 2.2),
        ("4,5 meters", 4.5, None),
        ("O metres\n", 0.0, None),  # the real page writes a zero distance as "0"
        ("QWOP metres", None, None),
        ("nothing here", None, None),
    ],
)
def test_parse_result(text, distance, seconds):
    r = parse_result(text)
    assert r.distance == distance and r.seconds == seconds


@pytest.mark.skipif(
    shutil.which("tesseract") is None, reason="no tesseract (apt-get install tesseract-ocr)"
)
@pytest.mark.parametrize("value", ["0.6", "12.3", "-2.1", "57.9"])
def test_ocr_reads_a_rendered_panel(value):
    pytest.importorskip("pytesseract")
    img = Image.new("RGB", (490, 205), TOTTER_PANEL_RGB)
    d = ImageDraw.Draw(img)
    d.text((120, 20), "YOU FELL", fill="white", font=ImageFont.load_default(26))
    d.text((40, 70), f"{value} metres", fill="white", font=ImageFont.load_default(56))
    assert read_result(img).distance == float(value)


def test_browser_evaluator_without_chromium_gives_error_evaluations():
    pytest.importorskip("totter.evaluation")
    pytest.importorskip("starlette")
    from totter.browser.evaluator import BrowserEvaluator

    with BrowserEvaluator(
        "keystroke", max_updates=60, executable_path="/nonexistent/chromium"
    ) as ev:
        out = ev.evaluate([["O"], ["Q"]])
    assert [e.status for e in out] == ["error", "error"]
    assert all("no Chromium" in e.error for e in out) and ev._server is None


def test_missing_requirement_names_a_missing_chromium(monkeypatch, tmp_path):
    from totter.browser.interface import missing_requirement

    monkeypatch.setenv("TOTTER_CHROMIUM", str(tmp_path / "no-such-chromium"))
    reason = missing_requirement()
    assert reason is not None and "no-such-chromium" in reason and "apt-get install" in reason


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"fitness": "speed"}, "unknown fitness 'speed'"),
        ({"max_updates": 0}, "max_updates must be in 1"),
        ({"max_updates": 2.5}, "max_updates must be an integer"),
    ],
)
def test_browser_evaluator_rejects_bad_settings(kwargs, message):
    from totter.browser.evaluator import BrowserEvaluator

    with pytest.raises(ValueError, match=message):
        BrowserEvaluator("bitmask", **kwargs)


@pytest.mark.parametrize(
    ("text", "distance", "seconds"),
    [
        ("-L1 metres", -1.1, None),  # "1." merged into an "L" in small text
        ("23.f metres in 1O.3 seconds", 23.7, 10.3),
        ("FELL 0.5 metres", 0.5, None),
        ("Oh metres", None, None),  # no digit: not a number
    ],
)
def test_parse_result_reads_digit_lookalikes(text, distance, seconds):
    r = parse_result(text)
    assert r.distance == distance and r.seconds == seconds


#: A free font like the real QWOP page's panel font (Debian's fonts-liberation).
LIBERATION_BOLD = "/usr/share/fonts/truetype/liberation/LiberationSans-Bold.ttf"


@pytest.mark.skipif(
    shutil.which("tesseract") is None, reason="no tesseract (apt-get install tesseract-ocr)"
)
@pytest.mark.parametrize("size", [24, 18])
def test_ocr_reads_the_qwop_panel_and_distance_in_their_boxes(size):
    """One line of bold sans text in the real page's result box (218 x 35 px) or distance box."""
    pytest.importorskip("pytesseract")
    import random
    from pathlib import Path

    from totter.browser.detect import QWOP_PANEL_RGB

    if not Path(LIBERATION_BOLD).is_file():
        pytest.skip("no Liberation Sans (apt-get install fonts-liberation)")
    rng = random.Random(size)
    for _ in range(3):
        d, t = round(rng.uniform(-3.4, 110.4), 1), round(rng.uniform(0.5, 150.0), 1)
        for text, box in (
            (f"{d:.1f} metres", (218, 35)),  # the panel on a fall, and the running distance
            (f"{d:.1f} metres", (173, 32)),
            (f"{d:.1f} metres in {t:.1f} seconds", (218, 35)),  # a finish, shrunk to fit
        ):
            img = Image.new("RGB", box, QWOP_PANEL_RGB)
            draw = ImageDraw.Draw(img)
            px = size
            font = ImageFont.truetype(LIBERATION_BOLD, px)
            while draw.textlength(text, font=font) > box[0] - 6 and px > 15:
                px -= 1
                font = ImageFont.truetype(LIBERATION_BOLD, px)
            draw.text((box[0] / 2, box[1] / 2), text, fill=(17, 17, 17), font=font, anchor="mm")
            read = read_result(img)
            assert read.distance == d, (text, px, read.text)
            assert read.seconds == (t if "seconds" in text else None), (text, px, read.text)


def finish_panel(text: str, overhang: tuple[int, int] = (6, 2)) -> Image.Image:
    """A canvas with the real page's finish panel: ``text`` in white on its dark bar.

    As on the real page, the bar may be narrower than the text, whose first and last
    letters then stand out over the light panel by ``overhang`` pixels (left, right;
    negative: the bar is wider); the scene beyond the panel is dark. The overhang is
    counted from the text's white pixels, not its box, so that it holds for whichever
    font this machine has (a fallback font's edge strokes are grey).
    """
    from totter.browser.detect import QWOP_PANEL_RGB

    img = Image.new("RGB", (640, 400), (30, 36, 60))
    draw = ImageDraw.Draw(img)
    draw.rectangle((127, 100, 512, 300), fill=QWOP_PANEL_RGB)
    if Path(LIBERATION_BOLD).is_file():
        font = ImageFont.truetype(LIBERATION_BOLD, 21)
    else:
        font = ImageFont.load_default(21)
    alone = Image.new("L", img.size, 0)
    ImageDraw.Draw(alone).text((320, 233), text, fill=255, font=font, anchor="mm")
    white = np.flatnonzero((np.asarray(alone) >= 250).any(axis=0))
    left, right = int(white[0]), int(white[-1])
    draw.rectangle((left + overhang[0], 217, right - overhang[1], 250), fill=(42, 42, 42))
    draw.text((320, 233), text, fill=(255, 255, 255), font=font, anchor="mm")
    return img


def test_finish_bar_keeps_the_letters_that_stand_out_of_it():
    """The crop read on a finish holds the text beyond the bar's ends, on the bar's colour."""
    from totter.browser.page import PageProfile, _dark_bar, crop

    profile = PageProfile.qwop("http://127.0.0.1/")
    img = finish_panel("100.1 metres in 10.6 seconds")
    grey = np.asarray(img.convert("L"))
    bar_cols = 127 + np.flatnonzero(grey[218, 127:513] < 96)
    white_cols = np.flatnonzero((grey[217:251] >= 250).any(axis=0))
    assert white_cols[0] < bar_cols[0] and white_cols[-1] > bar_cols[-1]  # it stands out
    bar = np.asarray(_dark_bar(crop(img, profile.finish_box)).convert("L"))
    assert bar.shape[0] == 34  # the bar's rows, not the panel's
    # Every white pixel of the text is in the crop, and nothing light but the text.
    assert (bar >= 250).sum() == (grey[217:251] >= 250).sum()
    stand_out = (17 + bar_cols[0] - white_cols[0], 17 + white_cols[-1] - bar_cols[-1])
    outside = np.concatenate([bar[:, : stand_out[0]], bar[:, bar.shape[1] - stand_out[1] :]], 1)
    assert not ((outside > 96) & (outside < 250)).any()
    assert (bar[:, :3] <= 96).all() and (bar[:, -3:] <= 96).all()  # a dark margin
    # A text that fits the bar is cropped to the bar and its margin alone.
    fits = finish_panel("5.2 metres in 0.6 seconds", overhang=(-20, -20))
    width = int((np.asarray(fits.convert("L"))[218, 127:513] < 96).sum())
    short = _dark_bar(crop(fits, profile.finish_box))
    assert short.width == width + 2 * (34 // 2)


@pytest.mark.skipif(
    shutil.which("tesseract") is None, reason="no tesseract (apt-get install tesseract-ocr)"
)
@pytest.mark.parametrize(("distance", "seconds"), [(100.1, 10.6), (100.9, 15.9), (101.4, 9.8)])
def test_a_finish_that_stands_out_of_its_bar_is_read_whole(distance, seconds):
    """The real page's "100.1 metres in 10.6 seconds" was read as 0.1 m: its 1 overhangs."""
    pytest.importorskip("pytesseract")
    from totter.browser.page import PageProfile, read_panel

    img = finish_panel(f"{distance} metres in {seconds} seconds")
    status, read = read_panel(PageProfile.qwop("http://127.0.0.1/"), img, agreed=True)
    assert (status, read.distance, read.seconds) == ("finished", distance, seconds), read.text


class _TimedPlayer:
    """Plays a one-key schedule in 5 ms per unit of its mask (no browser)."""

    def __init__(self, played: list[int]) -> None:
        self.played = played

    def open(self) -> None:
        pass

    def close(self) -> None:
        pass

    def play(self, schedule, max_updates):
        import time

        from totter.browser.page import BrowserRun

        mask = int(schedule.unrolled(1)[0])
        time.sleep(mask * 0.005)
        self.played.append(mask)
        now = time.monotonic()
        return BrowserRun("fallen", float(mask), 1.0, 30, now, now, 1, 1, "", "", "exact")


@pytest.mark.parametrize("pages", [1, 3])
def test_each_evaluation_is_reported_in_genome_order_once_it_and_all_before_are_played(
    monkeypatch, pages
):
    pytest.importorskip("totter.evaluation")
    from totter.browser.evaluator import BrowserEvaluator

    played: list[int] = []
    reported: list[tuple[int, float, list[int]]] = []
    progress: list[float] = []
    ev = BrowserEvaluator("bitmask", max_updates=30, url="http://127.0.0.1:1", pages=pages)
    monkeypatch.setattr(ev, "_new_player", lambda: _TimedPlayer(played))
    ev.on_evaluation = lambda e: progress.append(e.distance)
    # One-update bitmask genomes of distinct masks; on 3 pages the quick ones end first.
    genomes = [[letter] for letter in "APBOCE"]
    masks = [int(ev.representation.decode(g).unrolled(1)[0]) for g in genomes]
    assert len(set(masks)) == len(masks)
    with ev:
        out = ev.evaluate(genomes, on_each=lambda i, e: reported.append((i, e.distance, played[:])))
    assert [e.distance for e in out] == [float(m) for m in masks]
    assert [i for i, _, _ in reported] == list(range(len(masks)))
    assert [d for _, d, _ in reported] == [e.distance for e in out] == progress
    for i, _, done in reported:  # it and every one before it were played by then
        assert set(masks[: i + 1]) <= set(done)
    if pages > 1:  # the pages did finish out of genome order
        assert played != masks
    if pages == 1:  # reported before the next genome starts
        assert [len(done) for _, _, done in reported] == list(range(1, len(masks) + 1))


def test_side_by_side_gives_results_in_call_order_and_raises_a_callers_error():
    import threading

    from totter.browser.ocr import side_by_side

    together = threading.Barrier(3, timeout=10)  # broken unless all three run at once

    def meet(value):
        together.wait()
        return value

    assert side_by_side([(meet, "a"), (meet, "b"), (meet, "c")]) == ["a", "b", "c"]
    assert side_by_side([(str.upper, "x")]) == ["X"]

    def fails():
        raise ValueError("unreadable")

    with pytest.raises(ValueError, match="unreadable"):
        side_by_side([(str.upper, "a"), (fails,)])


def test_read_agreed_reads_a_third_time_only_where_the_first_two_differ(monkeypatch):
    import totter.browser.ocr as ocr

    readings = {
        1: ocr.ReadResult("0.6 metres", 0.6, None),
        2: ocr.ReadResult("0.5 metres", 0.5, None),
        3: ocr.ReadResult("0.6 metres", 0.6, None),
    }
    asked: list[int] = []

    def fake(image, scale):
        asked.append(scale)
        return readings[scale]

    monkeypatch.setattr(ocr, "prepare_scaled_read", fake)
    image = Image.new("RGB", (10, 10))
    assert ocr.read_agreed(image).distance == 0.6
    assert sorted(asked) == [1, 2, 3]
    asked.clear()
    readings[2] = ocr.ReadResult("0.6 metres", 0.6, None)
    assert ocr.read_agreed(image).distance == 0.6
    assert sorted(asked) == [1, 2]  # agreed: no third reading
    asked.clear()
    readings[2], readings[3] = (ocr.ReadResult("x", 0.5, None), ocr.ReadResult("y", 0.7, None))
    assert ocr.read_agreed(image).distance is None  # no two agree: unreadable, not a guess
