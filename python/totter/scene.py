"""Where things are in the game's world, for drawing it: the track, the lines, the hurdle.

World units, +y down. The engine owns these facts (``engine/src/qwop/layout.rs``, exported
as ``totter._engine.SCENE``); this module is their copy for the layers that load no
engine (drawing, the web pages' ``/api/world``), and ``tests/test_scene.py`` ties every
number here to the engine's. Where the game places a thing in pixels, it is written in
pixels and divided by the scale here, once. The runner's part sizes come from the engine
itself (``totter.game.PART_HALF_EXTENTS``). :mod:`totter.game` exports these; the watch
page (``totter.web.world``) and the pictures (``totter.render.draw``) draw from them.
"""

from __future__ import annotations

#: Pixels per world unit (the game's drawing scale).
PIXELS_PER_UNIT = 20.0
#: The game's screen (canvas) in pixels.
SCREEN: dict[str, int] = {"width": 640, "height": 400}
#: Centre y of the track's boxes, and their half-height.
TRACK_Y = 10.74275
TRACK_HALF_HEIGHT = 1.6
#: The track's top surface, where the runner stands.
TRACK_TOP_Y = TRACK_Y - TRACK_HALF_HEIGHT
#: The ground ends here (110.4 m; drawn only, the engine's track moves with the camera).
TRACK_END_X = 1104.0
#: The start line's sprite (at 90 px; drawn only).
START_X = 90 / PIXELS_PER_UNIT
#: The lines the left foot lands past, in pixels as the game tests them: the jump
#: (98.9 m), then the finish (100 m); and the same in world units.
JUMP_LINE_PX = 19780.0
FINISH_LINE_PX = 20000.0
JUMP_X = JUMP_LINE_PX / PIXELS_PER_UNIT
FINISH_X = FINISH_LINE_PX / PIXELS_PER_UNIT
#: The hurdle's base and top at rest: (centre x, centre y, half-width, half-height); the
#: game places the top in pixels (10017.3 px is 500.86499999999995, not 500.865).
HURDLE_BOXES: tuple[tuple[float, float, float, float], ...] = (
    (500.0, 8.775, 1.675, 0.3),
    (10017.3 / PIXELS_PER_UNIT, 101.15 / PIXELS_PER_UNIT, 0.5375, 3.65),
)
#: The hurdle's position (50 m).
HURDLE_X = HURDLE_BOXES[0][0]
#: The back wall ("block"): centre and half-extents.
WALL: dict[str, float] = {"x": -39.99625, "y": 2.10625, "hw": 6.275, "hh": 7.475}
#: The camera follows the torso this far behind it (world units): its x is
#: ``(torso x - CAMERA_LEAD) * PIXELS_PER_UNIT`` pixels while the runner stands.
CAMERA_LEAD = 14.0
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
