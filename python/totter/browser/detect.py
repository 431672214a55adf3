"""Game-over detection by colour sampling, as the paper did (every 0.25 s).

A game-over screen has "a very different distribution of colours" from the game's
normal background. :class:`ColourSignature` describes it by one colour and the share
of the sampled pixels that must be near it; :meth:`ColourSignature.from_reference`
learns the colour from a screenshot of the game-over screen (how to calibrate it for
another QWOP page).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

#: The game-over panel colour of the ``totter serve`` play page (static/draw.js).
TOTTER_PANEL_RGB: tuple[int, int, int] = (28, 52, 104)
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
        raise ValueError(f"expected an RGB image, got an array of shape {arr.shape}")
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
            raise ValueError(f"colour must be three integers 0-255, got {self.colour!r}")
        if not 0 <= self.tolerance <= 255:
            raise ValueError(f"tolerance must be in 0-255, got {self.tolerance}")
        if not 0 < self.min_fraction <= 1:
            raise ValueError(f"min_fraction must be in (0, 1], got {self.min_fraction}")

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
    ) -> ColourSignature:
        """Learn the signature from a screenshot of the game-over screen.

        The reference colour is the most common colour (in 16-level bins); the
        threshold is ``share`` of that colour's share in the reference.

        Args:
            image: The screenshot (an image or a PNG path).
            tolerance: Per-channel tolerance of the signature.
            share: Fraction of the reference's coverage that must be seen to match.

        Returns:
            The signature.
        """
        img = Image.open(image) if isinstance(image, (str, Path)) else image
        arr = _rgb_array(img)
        bins = (arr // 16).reshape(-1, 3)
        keys, counts = np.unique(bins, axis=0, return_counts=True)
        top = keys[int(np.argmax(counts))]
        inside = np.all(bins == top, axis=1)
        colour = tuple(int(c) for c in np.round(arr.reshape(-1, 3)[inside].mean(axis=0)))
        probe = cls(colour=colour, tolerance=tolerance, min_fraction=1.0)  # type: ignore[arg-type]
        covered = probe.fraction(arr)
        return cls(
            colour=colour,  # type: ignore[arg-type]
            tolerance=tolerance,
            min_fraction=max(0.01, min(1.0, covered * share)),
        )
