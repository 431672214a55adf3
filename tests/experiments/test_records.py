"""The one converter between Evaluation, EvaluationRow and MemoEntry; the TOML line finder."""

import math

from totter.evaluation import Evaluation
from totter.experiments import records
from totter.experiments.store import EvaluationRow, MemoEntry
from totter.experiments.tomllines import Located, key_lines


def test_an_evaluation_goes_to_a_row_and_back_unchanged():
    ev = Evaluation(fitness=12.5, distance=-0.0, game_seconds=3.2, status="fallen", updates=96)
    row = records.to_row(ev, "budget", 4, "[1,2]")
    assert row == EvaluationRow("budget", 4, "[1,2]", "fallen", 96, -0.0, 3.2, 12.5, None)
    back = records.to_evaluation(row)
    assert back == ev and math.copysign(1.0, back.distance) < 0
    assert records.row_from_tuple(records.row_to_tuple(row)) == row


def test_an_error_keeps_its_text_and_nans():
    ev = Evaluation(math.nan, math.nan, math.nan, "error", 0, error="lost worker")
    back = records.to_evaluation(records.to_row(ev, "seed", 0, "[]"))
    assert back.error == "lost worker" and back.status == "error" and math.isnan(back.fitness)


def test_a_memo_entry_holds_the_result_without_the_error():
    ev = Evaluation(fitness=2.0, distance=1.5, game_seconds=20.0, status="timeout", updates=600)
    memo = records.to_memo(ev, b"k")
    assert memo == MemoEntry(b"k", "timeout", 600, 1.5, 20.0, 2.0)
    assert records.to_evaluation(memo) == ev


def test_key_lines_finds_tables_keys_and_inline_keys():
    text = (
        '[study]\nname = "x"\n\n[arms."a b"]\npool = 5\n'
        '[experiments.1]\narms = { "L" = "a b", M = "c" }\n'
    )
    lines = key_lines(text)
    assert lines[("study", "name")] == 2
    assert lines[("arms", "a b", "pool")] == 5
    assert lines[("experiments", "1", "arms", "L")] == 7
    assert lines[("experiments", "1", "arms", "M")] == 7
    err = Located("s.toml", text).error(("arms", "a b", "missing"), "bad")
    assert str(err) == "s.toml:4: bad"
