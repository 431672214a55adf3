"""Tiny search settings shared by the search tests."""

from __future__ import annotations

from totter.search import ArchiveConfig, BeamConfig, HorizonConfig

#: Method -> settings small enough that a search step costs a few thousand updates.
TINY = {
    "beam": BeamConfig(width=4, lookaheads=2, lookahead_updates=15, periods=(10,)),
    "archive": ArchiveConfig(batch=6, explore_segments=2),
    "horizon": HorizonConfig(
        horizon_segments=4, population=12, elite=3, iterations=1, commit_segments=1,
        lookahead_updates=10,
    ),
}  # fmt: skip
