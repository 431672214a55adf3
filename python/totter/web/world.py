"""What the page needs to draw the game: part sizes, hurdle, track and line positions.

The numbers are the game's (the game spec, shared/spec/qwop.md, sections 2, 4 and 6):
box half-extents in world units (20 px per unit, +y down), the hurdle at x = 500 (50 m),
the finish at x = 1000 (100 m), the start line at x = 4.5 and the track's top surface at
y = 9.14275.
"""

from __future__ import annotations

from typing import Any

from totter.game import GAME_VERSION, PART_HALF_EXTENTS, PARTS, UPDATES_PER_SECOND

#: Box half-extents (width / 2, height / 2) in world units, per part (game spec section 4).
HALF_EXTENTS: dict[str, tuple[float, float]] = PART_HALF_EXTENTS

#: Hurdle base and top half-extents (game spec section 6).
HURDLE_HALF_EXTENTS: tuple[tuple[float, float], tuple[float, float]] = (
    (1.675, 0.3),
    (0.5375, 3.65),
)

#: Pixels per world unit.
WORLD_SCALE = 20.0
#: World units per displayed metre.
UNITS_PER_METRE = 10.0
#: The track's top surface (y grows downwards).
GROUND_TOP = 9.14275
#: Visual start line (game spec section 6: a sprite at 90 px).
START_X = 4.5
#: Hurdle position (50 m).
HURDLE_X = 500.0
#: Finish line / sand pit (100 m).
FINISH_X = 1000.0
#: The ground ends here (110.4 m).
TRACK_END_X = 1104.0
#: Back wall ("block") centre and half-extents.
WALL = {"x": -39.99625, "y": 2.10625, "hw": 6.275, "hh": 7.475}
#: The canvas size of the game.
SCREEN = {"width": 640, "height": 400}


def world_description() -> dict[str, Any]:
    """Everything static the page draws, as JSON-ready data.

    Returns:
        A dict with the parts in ``totter.game.PARTS`` order and their half-extents,
        the hurdle sizes, the track and line positions and the clock.
    """
    missing = [p for p in PARTS if p not in HALF_EXTENTS]
    if missing:  # pragma: no cover - guards against an engine rename
        raise RuntimeError(f"no half-extents for parts {missing}")
    return {
        "game_version": GAME_VERSION,
        "updates_per_second": UPDATES_PER_SECOND,
        "parts": [
            {"name": name, "hw": HALF_EXTENTS[name][0], "hh": HALF_EXTENTS[name][1]}
            for name in PARTS
        ],
        "hurdle": [{"hw": hw, "hh": hh} for hw, hh in HURDLE_HALF_EXTENTS],
        "scale": WORLD_SCALE,
        "units_per_metre": UNITS_PER_METRE,
        "ground_top": GROUND_TOP,
        "start_x": START_X,
        "hurdle_x": HURDLE_X,
        "finish_x": FINISH_X,
        "track_end_x": TRACK_END_X,
        "wall": WALL,
        "screen": SCREEN,
    }
