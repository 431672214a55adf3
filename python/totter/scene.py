"""Where things are in the game's world, for drawing it: the track, the lines, the hurdle.

World units, +y down, as the engine builds the world (``engine/src/qwop/layout.rs``);
the runner's part sizes come from the engine itself (``totter.game.PART_HALF_EXTENTS``).
:mod:`totter.game` exports these; the watch page (``totter.web.world``) and the
pictures (``totter.render.draw``) draw from them.
"""

from __future__ import annotations

from totter.units import TRACK_LENGTH_M, UNITS_PER_METRE

#: Pixels per world unit (the game's drawing scale).
PIXELS_PER_UNIT = 20.0
#: The game's screen (canvas) in pixels.
SCREEN: dict[str, int] = {"width": 640, "height": 400}
#: Centre y of the track's boxes, and their half-height.
TRACK_Y = 10.74275
TRACK_HALF_HEIGHT = 1.6
#: The track's top surface, where the runner stands.
TRACK_TOP_Y = TRACK_Y - TRACK_HALF_HEIGHT
#: The ground ends here (110.4 m).
TRACK_END_X = 1104.0
#: The start line's sprite (at 90 px).
START_X = 4.5
#: The finish line (100 m).
FINISH_X = TRACK_LENGTH_M * UNITS_PER_METRE
#: The hurdle's base and top at rest: (centre x, centre y, half-width, half-height).
HURDLE_BOXES: tuple[tuple[float, float, float, float], ...] = (
    (500.0, 8.775, 1.675, 0.3),
    (500.865, 5.0575, 0.5375, 3.65),
)
#: The hurdle's position (50 m).
HURDLE_X = HURDLE_BOXES[0][0]
#: The back wall ("block"): centre and half-extents.
WALL: dict[str, float] = {"x": -39.99625, "y": 2.10625, "hw": 6.275, "hh": 7.475}
