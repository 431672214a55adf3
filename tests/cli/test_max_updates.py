"""A gait or run file's length: one bound (one game hour) for the file's ``max_updates``,
a run's own length and every player's option, each refusal one line naming the file and
the field, before any heavy work."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pytest
from tests.cli.invoking import invoke, one_error

from totter.gaits import load_gait
from totter.gaits.files import save_run

RUN = Path(__file__).parents[1] / "data" / "finishing-run.json"


def _with_max_updates(tmp_path: Path, value: object) -> Path:
    obj = json.loads(RUN.read_text())
    obj["max_updates"] = value
    path = tmp_path / "g.json"
    path.write_text(json.dumps(obj))
    return path


#: One game hour of updates.
HOUR = 108_000


def test_every_bound_of_a_play_is_one_game_hour():
    from totter.cli.play_in_browser import MAX_BROWSER_UPDATES
    from totter.cli.replay import MAX_REPLAY_SECONDS
    from totter.experiments.config import MAX_GAME_SECONDS
    from totter.gaits.files import MAX_FILE_UPDATES
    from totter.units import UPDATES_PER_SECOND

    assert MAX_FILE_UPDATES == 108_000 == MAX_BROWSER_UPDATES
    assert MAX_REPLAY_SECONDS * UPDATES_PER_SECOND == MAX_FILE_UPDATES
    assert MAX_GAME_SECONDS * UPDATES_PER_SECOND == MAX_FILE_UPDATES


@pytest.mark.parametrize("value", [10**7, 400_000, 250_000, 108_001, 1e12, 0, -5, True, "45"])
def test_a_bad_stored_max_updates_is_one_line_naming_file_and_field(tmp_path, value):
    path = _with_max_updates(tmp_path, value)
    start = time.monotonic()
    one_error(invoke("replay", path), "g.json", "field max_updates", "1..108000")
    with pytest.raises(ValueError, match=r"g\.json: field max_updates"):
        load_gait(path)
    assert time.monotonic() - start < 10  # refused, never played


def test_a_run_longer_than_a_player_plays_names_its_schedule_and_the_option(tmp_path):
    path = save_run(tmp_path / "long.json", np.full(HOUR + 1, 2, np.uint8))
    one_error(invoke("replay", path), "long.json", "field schedule", "--seconds")
    done = invoke("replay", path, "--seconds", "1")
    assert done.exit_code == 0, done.output


def test_a_good_stored_max_updates_is_played(tmp_path):
    path = _with_max_updates(tmp_path, 90)
    result = invoke("replay", path, "--json")
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout.strip().splitlines()[-1])["updates"] == 90


def test_a_polish_of_a_run_longer_than_a_player_plays_names_the_file_and_field(tmp_path):
    path = save_run(tmp_path / "long.json", np.full(HOUR + 1, 2, np.uint8))
    result = invoke("sprint", "--dir", tmp_path / "d", "--method", "polish", "--start-from",
                    path, "--no-progress")  # fmt: skip
    one_error(result, "long.json", "field schedule", "108000")
    assert not (tmp_path / "d").exists()
