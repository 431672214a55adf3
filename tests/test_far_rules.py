"""The game's rules along the real-game runs past the hurdle, update by update.

``far/far.npz`` records the real game's score and flags (fallen, jumped, landed, ended)
after every update of 3 whole runs that pass the hurdle and fall between 62 and 80 m.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from totter.game import Game

REFERENCE = Path(
    os.environ.get(
        "TOTTER_REFERENCE_DIR", Path(__file__).resolve().parents[2] / "shared" / "reference"
    )
)
FAR = REFERENCE / "far" / "far.npz"

pytestmark = pytest.mark.skipif(not FAR.is_file(), reason=f"far reference not found at {FAR}")


def _flags(game: Game) -> int:
    native = game._native
    return (
        int(native.fallen)
        | int(native.jumped) << 1
        | int(native.finished) << 2
        | int(native.ended) << 3
    )


@pytest.mark.parametrize("run", range(3))
def test_score_and_flags_follow_the_real_game_past_the_hurdle(run):
    with np.load(FAR) as d:
        masks, score, flags = d["masks"][run], d["score"][run], d["flags"][run]
        end = int(d["end_update"][run])
    game = Game()
    assert flags[0] == 0  # (the recorded score at k = 0 is the display's 0 before any update)
    for k in range(1, end + 1):
        game.step(int(masks[k - 1]))
        assert game.distance == score[k], (run, k)
        assert _flags(game) == flags[k], (run, k)
    assert game.fallen and game.ended and not game.finished
