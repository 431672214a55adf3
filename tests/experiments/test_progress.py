"""The one progress module: the Rich set-up, rates, and a stored run's counts."""

import io

from rich.console import Console

from totter.experiments.progress import (
    RunProgress,
    expected_evaluations,
    make_progress,
    rate_text,
    speed_text,
)
from totter.experiments.store import EvaluationRow, Store


def test_rates_and_speed():
    assert rate_text(3000, 2.0) == "1,500 eval/s"
    assert rate_text(1, 4.0) == "4.0 s/eval"
    assert rate_text(0, 0.0) == "0 eval/s"
    assert rate_text(1, 2.0, "/s", " s each") == "2.0 s each"
    assert speed_text(10, 1.0, float("-inf")) == "10 eval/s  best so far -"
    assert speed_text(10, 1.0, 3.14159) == "10 eval/s  best so far 3.14"


def test_make_progress_columns():
    console = Console(file=io.StringIO(), width=120, force_terminal=True)
    full = make_progress(console)
    bare = make_progress(console, label="sprint", counts=False, elapsed=False, transient=True)
    assert len(full.columns) == 5 and len(bare.columns) == 3
    assert make_progress(console, enabled=False).disable


def test_run_progress_counts_a_stored_run(tmp_path):
    config = {"evaluations": 10, "pool": 5, "init": "seeded"}
    assert expected_evaluations(config) == 15
    assert expected_evaluations({**config, "init": "random"}) == 10
    study = {"name": "s", "title": "s", "trials": 2, "seed": 1, "arms": {}, "experiments": []}
    with Store.create(tmp_path / "run", "v", study) as store:
        store.add_trials([("a", 0, 1, '{"evaluations": 10, "pool": 5, "init": "seeded"}')], "v")
        store.add_trials([("a", 1, 2, '{"evaluations": 10, "pool": 5, "init": "random"}')], "v")
        tid = store.trials()[0].id
        store.add_evaluations(tid, [EvaluationRow("seed", 0, "[]", "fallen", 3, 0.5, 0.1, 0.5)])
        console = Console(file=io.StringIO())
        tracker = RunProgress(tmp_path / "run", store, console, enabled=False)
        assert (tracker.total, tracker.done, tracker.total_evaluations) == (2, 0, 25)
        assert tracker.evaluations0 == 1
        store.add_evaluations(tid, [EvaluationRow("seed", 1, "[1]", "fallen", 3, 0.7, 0.1, 0.7)])
        tracker.show_store(store, force=True)
        out = tracker.outcome(store, interrupted=True)
    assert (out.done, out.total, out.evaluations, out.interrupted) == (0, 2, 1, True)
