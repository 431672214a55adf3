"""What the page needs to draw the game: part sizes, hurdle, track and line positions.

The numbers are the engine's (``totter.game``: the parts' half-extents from the engine,
the rest from ``totter.scene``): world units at 20 px per unit, +y down, the hurdle at
x = 500 (50 m), the finish at x = 1000 (100 m), the start line at x = 4.5 and the
track's top surface at y = 9.14275.
"""

from __future__ import annotations

from typing import Any

from totter.game import (
    FINISH_X,
    GAME_VERSION,
    HURDLE_BOXES,
    HURDLE_X,
    PART_HALF_EXTENTS,
    PARTS,
    PIXELS_PER_UNIT,
    SCREEN,
    START_X,
    TRACK_END_X,
    TRACK_TOP_Y,
    UNITS_PER_METRE,
    UPDATES_PER_SECOND,
    WALL,
)
from totter.render import look


def world_description() -> dict[str, Any]:
    """Everything static the page draws, as JSON-ready data.

    Returns:
        A dict with the parts in ``totter.game.PARTS`` order and their half-extents,
        the hurdle sizes, the track and line positions, the clock and the ``look``:
        what to draw and how (:func:`totter.render.look.describe`, the rules the
        pictures follow too).
    """
    missing = [p for p in PARTS if p not in PART_HALF_EXTENTS]
    if missing:  # pragma: no cover - guards against an engine rename
        raise RuntimeError(f"no half-extents for parts {missing}")
    return {
        "game_version": GAME_VERSION,
        "updates_per_second": UPDATES_PER_SECOND,
        "parts": [
            {"name": name, "hw": PART_HALF_EXTENTS[name][0], "hh": PART_HALF_EXTENTS[name][1]}
            for name in PARTS
        ],
        "hurdle": [{"hw": hw, "hh": hh} for _, _, hw, hh in HURDLE_BOXES],
        "scale": PIXELS_PER_UNIT,
        "units_per_metre": UNITS_PER_METRE,
        "ground_top": TRACK_TOP_Y,
        "start_x": START_X,
        "hurdle_x": HURDLE_X,
        "finish_x": FINISH_X,
        "track_end_x": TRACK_END_X,
        "wall": WALL,
        "screen": SCREEN,
        "look": look.describe(),
    }
