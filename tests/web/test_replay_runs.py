"""Run files (``"loop": false``) on the web side: read, unrolled once, replayed to the end."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from totter.gaits.files import save_run
from totter.web.replay import GaitError, compute_replay, gait_from_json, load_gait_file

FINISHING = Path(__file__).resolve().parents[1] / "data" / "finishing-run.json"


def test_a_run_is_played_once_then_no_keys(tmp_path):
    run = np.array([8] * 6 + [2] * 4, np.uint8)
    g = load_gait_file(save_run(tmp_path / "r.json", run))
    assert not g.loop
    np.testing.assert_array_equal(g.unrolled(14), np.concatenate([run, np.zeros(4, np.uint8)]))
    np.testing.assert_array_equal(g.unrolled(4), run[:4])


def test_the_watch_page_replays_a_finishing_run_to_its_finish():
    g = load_gait_file(FINISHING)
    replay = compute_replay(g)
    assert replay["loop"] is False
    assert replay["outcome"]["status"] == "finished"
    assert replay["outcome"]["updates"] == len(g.schedule) == 1587
    assert len(replay["frames"]) == 1588


def test_a_bad_loop_flag_is_a_clear_error():
    with pytest.raises(GaitError, match="'loop' must be true or false"):
        gait_from_json({"schedule": [1, 2], "loop": "no"}, "x")
    assert gait_from_json({"schedule": [1, 2], "loop": False}, "x").loop is False
