"""Game-over detection by colour sampling, as the paper did (every 0.25 s).

A game-over screen has "a very different distribution of colours" from the game's
normal background. :class:`ColourSignature` describes it by one colour and the share
of the sampled pixels that must be near it; :meth:`ColourSignature.from_reference`
learns the colour from a screenshot of the game-over screen (how to calibrate it for
another QWOP page).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageFilter

from totter.errors import InputError

#: The game-over panel colour of the ``totter serve`` play page (static/draw.js).
TOTTER_PANEL_RGB: tuple[int, int, int] = (28, 52, 104)
#: The most common colour of the real QWOP page's game-over panel (a light grey).
QWOP_PANEL_RGB: tuple[int, int, int] = (237, 237, 237)
#: Sampled images are reduced to at most this many pixels across.
_SAMPLE_WIDTH = 80


def _rgb_array(image: Image.Image | np.ndarray) -> np.ndarray:
    if isinstance(image, np.ndarray):
        arr = image
    else:
        img = image.convert("RGB")
        if img.width > _SAMPLE_WIDTH:
            h = max(1, round(img.height * _SAMPLE_WIDTH / img.width))
            img = img.resize((_SAMPLE_WIDTH, h), Image.Resampling.NEAREST)
        arr = np.asarray(img)
    if arr.ndim != 3 or arr.shape[2] < 3:
        raise InputError(f"expected an RGB image, got an array of shape {arr.shape}")
    return arr[:, :, :3].astype(np.int16)


@dataclass(frozen=True)
class ColourSignature:
    """A screen "matches" when enough of its pixels are close to one colour.

    Attributes:
        colour: The reference RGB colour.
        tolerance: Largest per-channel difference that still counts as that colour.
        min_fraction: Share of pixels (0-1) that must be that colour.
    """

    colour: tuple[int, int, int] = TOTTER_PANEL_RGB
    tolerance: int = 40
    min_fraction: float = 0.30

    def __post_init__(self) -> None:
        if len(self.colour) != 3 or not all(0 <= int(c) <= 255 for c in self.colour):
            raise InputError(f"colour must be three integers 0-255, got {self.colour!r}")
        if not 0 <= self.tolerance <= 255:
            raise InputError(f"tolerance must be in 0-255, got {self.tolerance}")
        if not 0 < self.min_fraction <= 1:
            raise InputError(f"min_fraction must be in (0, 1], got {self.min_fraction}")

    def fraction(self, image: Image.Image | np.ndarray) -> float:
        """Share of the image's (sampled) pixels within ``tolerance`` of ``colour``."""
        arr = _rgb_array(image)
        ref = np.asarray(self.colour, dtype=np.int16)
        near = np.all(np.abs(arr - ref) <= self.tolerance, axis=2)
        return float(near.mean()) if near.size else 0.0

    def matches(self, image: Image.Image | np.ndarray) -> bool:
        """Whether the image looks like the game-over screen."""
        return self.fraction(image) >= self.min_fraction

    @classmethod
    def from_reference(
        cls,
        image: Image.Image | str | Path,
        tolerance: int = 40,
        share: float = 0.6,
        normal: Image.Image | str | Path | None = None,
    ) -> ColourSignature:
        """Learn the signature from a screenshot of the game-over screen.

        The reference colour is the most common colour of the game-over screen (in
        16-level bins) or, given a screenshot of normal play, the colour whose share
        grows the most from normal play to game over. The threshold is ``share`` of
        the way from that colour's coverage in normal play (0 if not given) to its
        coverage on the game-over screen.

        Args:
            image: The game-over screenshot (an image or a PNG path).
            tolerance: Per-channel tolerance of the signature.
            share: Where between the two coverages the threshold goes.
            normal: A screenshot of normal play, to tell the two apart better.

        Returns:
            The signature.
        """
        over = _rgb_array(_open(image))
        bins = (over // 16).reshape(-1, 3)
        keys, counts = np.unique(bins, axis=0, return_counts=True)
        score = counts / bins.shape[0]
        base = None
        if normal is not None:
            base = _rgb_array(_open(normal))
            nbins = (base // 16).reshape(-1, 3)
            nkeys, ncounts = np.unique(nbins, axis=0, return_counts=True)
            lookup = {tuple(k): c / nbins.shape[0] for k, c in zip(nkeys, ncounts, strict=True)}
            score = score - np.array([lookup.get(tuple(k), 0.0) for k in keys])
        top = keys[int(np.argmax(score))]
        inside = np.all(bins == top, axis=1)
        colour = tuple(int(c) for c in np.round(over.reshape(-1, 3)[inside].mean(axis=0)))
        probe = cls(colour=colour, tolerance=tolerance, min_fraction=1.0)  # type: ignore[arg-type]
        covered = probe.fraction(over)
        floor = probe.fraction(base) if base is not None else 0.0
        return cls(
            colour=colour,  # type: ignore[arg-type]
            tolerance=tolerance,
            min_fraction=max(0.01, min(1.0, floor + (covered - floor) * share)),
        )


def _open(image: Image.Image | str | Path) -> Image.Image:
    return Image.open(image) if isinstance(image, (str, Path)) else image


#: The band of the canvas (fractions of its height) where the scene's sideways moves are
#: measured: the textured ground at the very bottom, below the track's lines (which are
#: the same all along) and below the runner's feet, moving with the camera.
TRACK_BAND: tuple[float, float] = (0.96, 1.0)
#: A wider band: the track's lower part and the ground, where the runner's feet may be.
LOWER_BAND: tuple[float, float] = (0.9, 1.0)
#: The bands a move is measured in (each sees what the other may miss).
MOVE_BANDS: tuple[tuple[float, float], ...] = (TRACK_BAND, LOWER_BAND)


def _band(image: Image.Image, band: tuple[float, float]) -> np.ndarray:
    # A slight blur: the page draws the ground's fine texture at fractions of a pixel.
    grey = np.asarray(image.convert("L").filter(ImageFilter.GaussianBlur(1)), dtype=np.float64)
    h = grey.shape[0]
    return grey[round(band[0] * h) : max(round(band[0] * h) + 1, round(band[1] * h))]


def scene_shift(
    before: Image.Image,
    after: Image.Image,
    max_shift: int,
    *,
    band: tuple[float, float] = TRACK_BAND,
    around: int | None = None,
) -> tuple[int, float]:
    """How far the scene moved sideways from ``before`` to ``after``, and how surely.

    Compares a band across the canvas (the track) at every whole-pixel shift up to
    ``max_shift`` either way by normalised cross-correlation, which a change of
    brightness (a dark overlay coming or going, a fade) does not disturb.

    Args:
        before: The canvas at one frame.
        after: The canvas at a later frame (the same size).
        max_shift: The largest move looked for, in pixels of these images.
        band: The rows compared, as fractions of the height.
        around: Only look at shifts within ``max_shift`` of this one (a track with a
            repeating pattern matches itself at other shifts too).

    Returns:
        ``(shift, correlation)``: the move in pixels (positive: the scene moved right,
        so the camera moved left) and its correlation, 0 where either band is flat
        (a blank or loading canvas) and up to 1 for a perfect match.
    """
    a, b = _band(before, band), _band(after, band)
    if a.shape != b.shape:
        return 0, 0.0
    w = a.shape[1]
    best = (0, 0.0)
    centre = around or 0
    for s in range(centre - max_shift, centre + max_shift + 1):
        if abs(s) >= w - 8:
            continue
        x = a[:, : w - s] if s >= 0 else a[:, -s:]
        y = b[:, s:] if s >= 0 else b[:, : w + s]
        x = x - x.mean()
        y = y - y.mean()
        den = math.sqrt(float((x * x).sum()) * float((y * y).sum()))
        r = float((x * y).sum()) / den if den > 1e-6 else 0.0
        if r > best[1]:
            best = (s, r)
    return best


def moved_as_expected(
    before: Image.Image, after: Image.Image, expected: float, slack: float, correlation: float
) -> bool:
    """Whether the scene moved ``expected`` pixels (within ``slack``) in a band.

    Any of the :data:`MOVE_BANDS` will do, with at least ``correlation``.
    """
    for band in MOVE_BANDS:
        moved, r = scene_shift(before, after, round(abs(expected)) + 8, band=band)
        if r >= correlation and abs(moved - expected) <= slack:
            return True
    return False
