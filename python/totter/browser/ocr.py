"""Read the distance (and time) from a screenshot with Tesseract OCR.

Tesseract is Debian's ``tesseract-ocr`` program, called through ``pytesseract``.
"""

from __future__ import annotations

import itertools
import os
import re
import shutil
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

from PIL import Image, ImageOps

from totter.errors import MissingDependencyError

_DASHES = str.maketrans({"\u2212": "-", "\u2013": "-", "\u2014": "-", "~": "-"})
_DISTANCE = re.compile(r"(-?\s?\d{1,4}(?:[.,]\d{1,2})?)\s*(?:metres|meters|metre|meter|m\b)", re.I)
_SECONDS = re.compile(
    r"(?<![\d.,])(\d{1,5}(?:[.,]\d{1,2})?)\s*(?:seconds|second|secs|sec|s\b)", re.I
)
# Letters, digits and the signs a result text uses; no "$" or "§" for an "8" to become.
_WHITELIST = (
    "-c tessedit_char_whitelist="
    "0123456789.,:!-abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ\\ "
)
# Letters Tesseract gives for digits in small text, and the digit each stands for.
_LOOKALIKES = str.maketrans("LlI|iOoDSBfTZg", "11110005877229")
# A word of digits, signs and such letters just before "metres"/"seconds".
_BEFORE_UNIT = re.compile(
    r"(?<![A-Za-z])([-\d.,LlI|iOoDSBfTZg]{1,8})(\s*(?:metres|meters|metre|meter|seconds|second))",
    re.I,
)
#: Text boxes shorter than this (pixels) are enlarged twice before OCR.
SMALL_BOX_HEIGHT = 60
_TIME_LABEL = re.compile(r"time\s*(\d{1,5}(?:[.,]\d{1,2})?)", re.I)


class OcrUnavailableError(MissingDependencyError, RuntimeError):
    """Tesseract or pytesseract is missing; the message says what to install."""


@dataclass(frozen=True)
class ReadResult:
    """What OCR read from a result text.

    Attributes:
        text: The raw OCR text.
        distance: Metres, if a "<number> metres" was found.
        seconds: Seconds, if a "<number> seconds" (or "time <number>") was found.
    """

    text: str
    distance: float | None
    seconds: float | None


def tesseract_available() -> bool:
    """Whether the ``tesseract`` program is on the PATH."""
    return shutil.which("tesseract") is not None


def prepare(image: Image.Image, scale: int | None = None) -> Image.Image:
    """Greyscale, dark text on a light background, enlarged and thresholded.

    Args:
        image: The text's box.
        scale: Enlargement; by default 2 for a box under :data:`SMALL_BOX_HEIGHT` pixels
            tall (one line of 14-24 px text, as on the real QWOP page), else 1.
    """
    if scale is None:
        scale = 2 if image.height < SMALL_BOX_HEIGHT else 1
    grey = ImageOps.grayscale(image)
    hist = grey.histogram()
    mean = sum(i * n for i, n in enumerate(hist)) / max(1, sum(hist))
    if mean < 128:  # light text on a dark panel
        grey = ImageOps.invert(grey)
    if scale > 1:
        grey = grey.resize((grey.width * scale, grey.height * scale), Image.Resampling.LANCZOS)
    return grey.point(lambda v: 255 if v > 150 else 0)


def ocr_text(image: Image.Image, psm: int = 6, scale: int | None = None) -> str:
    """Run Tesseract on an image (after :func:`prepare`).

    Raises:
        OcrUnavailableError: When pytesseract or the tesseract program is missing.
    """
    try:
        import pytesseract
    except ImportError as exc:
        raise OcrUnavailableError(
            "reading the distance needs pytesseract: pip install 'totter[web]'"
        ) from exc
    if not tesseract_available():
        raise OcrUnavailableError(
            "reading the distance needs Tesseract: apt-get install tesseract-ocr"
        )
    # Tesseract's OpenMP threads cost more than they give on a line of text (a reading
    # takes ~40 % longer with them here), and readings run side by side (read_agreed).
    os.environ.setdefault("OMP_THREAD_LIMIT", "1")
    return pytesseract.image_to_string(prepare(image, scale), config=f"--psm {psm} {_WHITELIST}")


def _number(raw: str) -> float:
    return float(raw.replace(" ", "").replace(",", "."))


def _fix_digits(match: re.Match[str]) -> str:
    word = match.group(1)
    if word in ("O", "o", "D"):  # the page writes a zero distance as a bare "0"
        return "0" + match.group(2)
    if not any(c.isdigit() for c in word):
        return match.group(0)
    if "." not in word and "," not in word:
        # "1." in small text can merge into an "L"; every distance and time has a point.
        word = word.replace("L", "1.", 1)
    return word.translate(_LOOKALIKES) + match.group(2)


def parse_result(text: str) -> ReadResult:
    """Find "<number> metres" and "time <number>" (or "<number> seconds") in OCR text.

    A letter that looks like a digit ("L1", "23.f") is read as that digit inside the
    word just before a unit, when the word has a digit too.
    """
    clean = _BEFORE_UNIT.sub(_fix_digits, text.translate(_DASHES))
    d = _DISTANCE.search(clean)
    s = _TIME_LABEL.search(clean) or _SECONDS.search(clean)
    return ReadResult(
        text=text,
        distance=_number(d.group(1)) if d else None,
        seconds=_number(s.group(1)) if s else None,
    )


def read_result(image: Image.Image) -> ReadResult:
    """OCR an image and parse its distance and time."""
    return parse_result(ocr_text(image))


def prepare_scaled_read(image: Image.Image, scale: int) -> ReadResult:
    """OCR an image enlarged ``scale`` times (a second, independent reading)."""
    return parse_result(ocr_text(image, scale=scale))


#: Enlargements of the readings that must agree (:func:`read_agreed`).
AGREE_SCALES = (1, 2, 3)


def read_agreed(image: Image.Image) -> ReadResult:
    """Read an image at several enlargements; the result most of them agree on.

    A single reading of small text can take one digit for another ("0.6" as "0.5");
    readings at :data:`AGREE_SCALES` are made until two agree on the distance and the
    time. Where no two agree, the distance and time are None (unreadable, never a guess).
    The first two readings are made side by side (each is a Tesseract process).
    """
    first, second, *more = AGREE_SCALES
    pair = side_by_side([(prepare_scaled_read, image, first), (prepare_scaled_read, image, second)])
    seen: list[ReadResult] = []
    later = (prepare_scaled_read(image, scale) for scale in more)  # only where needed
    for read in itertools.chain(pair, later):
        for other in seen:
            if (read.distance, read.seconds) == (other.distance, other.seconds):
                return read
        seen.append(read)
    return ReadResult(text=" | ".join(r.text.strip() for r in seen), distance=None, seconds=None)


def side_by_side(calls: list[tuple]) -> list:
    """Run each ``(function, *args)`` of ``calls`` in a thread of its own; their results.

    For OCR readings: each one waits on a Tesseract process, so they overlap.
    """
    if len(calls) == 1:
        fn, *args = calls[0]
        return [fn(*args)]
    with ThreadPoolExecutor(max_workers=len(calls)) as pool:
        futures = [pool.submit(fn, *args) for fn, *args in calls]
        return [f.result() for f in futures]
