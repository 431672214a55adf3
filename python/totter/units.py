"""Clocks and units: the conventions every layer shares, with no engine import.

One *update* is one game tick (keys read, one 0.04 s physics step); *game seconds* are
updates / 30, the game's own timer; distance is the game's score in metres, world x / 10.
A key schedule holds one 4-bit mask per update: Q = 8, W = 4, O = 2, P = 1.

:mod:`totter.game` exports all of these beside the engine's own facts; the layers that
must not load the engine (``totter.gaits``, ``totter.fitness``, ``totter.ga``) import
them from here.
"""

from __future__ import annotations

#: Key mask bits (one mask per update): Q = 8, W = 4, O = 2, P = 1.
KEY_BITS: dict[str, int] = {"Q": 8, "W": 4, "O": 2, "P": 1}
#: Game updates per game second.
UPDATES_PER_SECOND = 30
#: The paper's evaluation limit: 45 game seconds.
DEFAULT_MAX_UPDATES = 45 * UPDATES_PER_SECOND
#: The paper's seeding evaluation limit: 20 game seconds.
SEEDING_MAX_UPDATES = 20 * UPDATES_PER_SECOND
#: World units per displayed metre (the score is torso x / 10).
UNITS_PER_METRE = 10.0
#: Where the finish line is, in metres.
TRACK_LENGTH_M = 100.0
#: The human world record of the 100 m, in game seconds (what the benchmarks compare with).
HUMAN_RECORD_SECONDS = 45.53
