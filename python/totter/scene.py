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
#: The runner's 11 joints as the engine builds them (``engine/src/qwop/layout.rs``): the
#: joint's name, the part it holds, the part that holds it, and where it sits at spawn
#: (world units). A joint's point in each part's frame follows from the spawn poses
#: (``totter.game.Game().bodies``); ``tests/test_scene.py`` checks the points stay joined.
RUNNER_JOINTS: tuple[tuple[str, str, str, tuple[float, float]], ...] = (
    ("neck", "head", "torso", (3.5885141908253755, -4.526224223627244)),
    ("rightShoulder", "rightArm", "torso", (2.228476821818547, -4.086468732185028)),
    ("leftShoulder", "leftArm", "torso", (3.6241979856895377, -3.5334881618011442)),
    ("leftHip", "leftThigh", "torso", (2.0030339754142847, 0.23737160622781284)),
    ("rightHip", "rightThigh", "torso", (1.2475900729227194, -0.011046642863645761)),
    ("leftElbow", "leftForearm", "leftArm", (5.525375332758792, -1.63856204930891)),
    ("rightElbow", "rightForearm", "rightArm", (-0.006090859076100963, -2.8004758838752157)),
    ("leftKnee", "leftCalf", "leftThigh", (3.384323411985692, 3.5168931240916876)),
    ("rightKnee", "rightCalf", "rightThigh", (1.4982369235492752, 4.175600306005656)),
    ("leftAnkle", "leftFoot", "leftCalf", (3.312322507818897, 7.947704853895541)),
    ("rightAnkle", "rightFoot", "rightCalf", (-1.6562855402197227, 6.961551452557676)),
)
