"""One ranking of runs everywhere (``totter.fitness.race_key``): a finish by its time first.

The function is checked on its own, and each place that ranks runs is checked to use it:
the web index (gait files and a store's trials), the report's best gait per arm and the
files it exports, and ``totter replay``'s summary of a race.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from totter.fitness import paper_fitness, race_key

ROOT = Path(__file__).resolve().parents[1]
RUNS = ROOT / "benchmarks" / "runs"


def test_a_finish_ranks_by_time_ahead_of_any_unfinished_run():
    runs = {
        "slow finish": (True, 100.0, 52.9),
        "fast finish, short torso": (True, 97.8, 42.27),
        "far, unfinished": (False, 99.9, 40.0),
        "near": (False, 10.0, 3.0),
        "near, sooner": (False, 10.0, 2.0),
        "unknown": (False, math.nan, None),
    }
    order = sorted(runs, key=lambda k: race_key(*runs[k]))
    assert order == [
        "fast finish, short torso",
        "slow finish",
        "far, unfinished",
        "near, sooner",
        "near",
        "unknown",
    ]
    # The paper's fitness would put them otherwise: it is not the ranking.
    fast, slow = runs["fast finish, short torso"], runs["slow finish"]
    assert paper_fitness(fast[1], fast[2]) < paper_fitness(100.0, 42.97)
    assert race_key(*fast) < race_key(*slow)


def test_web_index_ranks_gait_files_as_a_race(tmp_path):
    from totter.web.replay import list_gait_files

    # The 42.27 s record of before (benchmarks/runs/polish-42.27.json) as best-run.json.
    shutil.copy(ROOT / "tests" / "data" / "best-run.json", tmp_path / "best-run.json")
    shutil.copy(RUNS / "beam-192.json", tmp_path / "beam-192.json")
    shutil.copy(ROOT / "tests" / "data" / "finishing-run.json", tmp_path / "a-slow-run.json")
    gait = json.loads((ROOT / "tests" / "data" / "best-gait.json").read_text())
    (tmp_path / "aa-gait.json").write_text(json.dumps(gait))
    (tmp_path / "broken.json").write_text("{")
    names = [e["name"] for e in list_gait_files(tmp_path)]
    # best-run (42.27 s) ahead of beam-192 (42.97 s) though its paper fitness is lower.
    assert names == [
        "best-run.json",
        "beam-192.json",
        "a-slow-run.json",
        "aa-gait.json",
        "broken.json",
    ]
    first = list_gait_files(tmp_path)[0]
    assert first["status"] == "finished"
    assert first["finish_seconds"] == pytest.approx(1268 / 30)


def test_web_store_index_ranks_trials_as_a_race(tmp_path):
    from totter.experiments.config import TrialConfig
    from totter.experiments.store import EvaluationRow, Store
    from totter.game import GAME_VERSION
    from totter.web.store import list_best_gaits

    cfg = TrialConfig(representation="keystroke", fitness="distance").to_json()
    store = Store.create(tmp_path, GAME_VERSION, {"name": "t"})
    store.add_trials([(arm, 0, 1, cfg) for arm in ("far", "slow", "fast")], GAME_VERSION)
    ids = {t.arm: t.id for t in store.trials()}
    g = json.dumps(["P"])
    store.add_evaluations(
        ids["far"], [EvaluationRow("budget", 0, g, "timeout", 1350, 99.0, 45.0, 99.0)]
    )
    store.add_evaluations(
        ids["slow"], [EvaluationRow("budget", 0, g, "finished", 1500, 100.0, 50.0, 100.0)]
    )
    store.add_evaluations(
        ids["fast"],
        [
            EvaluationRow("budget", 0, g, "timeout", 1350, 99.5, 45.0, 99.5),  # fitter
            EvaluationRow("budget", 1, g, "finished", 1200, 97.0, 40.0, 97.0),
        ],
    )
    store.close()
    entries = list_best_gaits(tmp_path)
    assert [e["arm"] for e in entries] == ["fast", "slow", "far"]
    assert entries[0]["finish_seconds"] == 40.0 and entries[0]["fitness"] == 97.0
    assert entries[0]["fitness_name"] == "distance" and entries[2]["finish_seconds"] is None


def _summary(fitness, status, distance, seconds, genome):
    return {
        "best_fitness": fitness,
        "mean_fitness": fitness / 2,
        "initial_best_fitness": 1.0,
        "best_genome": json.dumps(genome),
        "best_status": status,
        "best_distance": distance,
        "best_game_seconds": seconds,
        "evaluations": 2,
        "seed_evaluations": 0,
        "extra": {},
    }


def test_report_best_gait_is_the_first_in_a_race(tmp_path):
    from totter.experiments.config import TrialConfig
    from totter.experiments.report import build_report, export_best_gaits
    from totter.experiments.store import Store
    from totter.gaits import load_gait
    from totter.game import GAME_VERSION

    cfg = TrialConfig(representation="keystroke", evaluations=2).to_json()
    store = Store.create(tmp_path, GAME_VERSION, {"name": "t", "experiments": []})
    store.add_trials([("arm", i, i, cfg) for i in range(3)], GAME_VERSION)
    summaries = [
        _summary(240.0, "finished", 100.0, 43.0, ["Q"]),
        _summary(236.0, "finished", 97.8, 42.3, ["W"]),  # the fastest, not the fittest
        _summary(250.0, "timeout", 99.0, 45.0, ["O"]),  # the fittest, unfinished
    ]
    for t, summary in zip(store.trials(), summaries, strict=True):
        store.finish_trial(t.id, [1.0, summary["best_fitness"]], [0.5, 1.0], summary, 0.1)
    store.close()
    out = tmp_path / "out"
    out.mkdir()
    written = export_best_gaits(tmp_path, out)
    best = load_gait(out / written["arm"])
    assert best.genome == ["W"] and best.extra["fitness"] == 236.0
    assert build_report(tmp_path) is not None


def test_report_table_best_gait_columns_follow_the_race(tmp_path):
    from totter.experiments.statistics import arm_numbers

    class Row:
        def __init__(self, i, summary):
            self.id, self.summary = i, summary

    rows = [
        Row(0, _summary(240.0, "finished", 100.0, 43.0, [])),
        Row(1, _summary(236.0, "finished", 97.8, 42.3, [])),
        Row(2, _summary(250.0, "timeout", 99.0, 45.0, [])),
    ]
    numbers = arm_numbers(rows, {i: np.zeros(3) for i in range(3)})
    assert (numbers[4], numbers[5]) == (97.8, 42.3)


def test_replay_summary_lists_a_race_in_race_order():
    from totter.cli import app

    result = CliRunner().invoke(
        app,
        [
            "replay",
            str(RUNS / "beam-192.json"),
            "--ghost",
            str(ROOT / "tests" / "data" / "best-run.json"),
            "--json",
        ],
    )
    assert result.exit_code == 0, result.output
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert (
        lines[0].startswith("1. ghost ") and "best-run.json: finished in 42.27 game s" in lines[0]
    )
    assert lines[1].startswith("2. ") and "beam-192.json: finished in 42.97 game s" in lines[1]
    assert "paper fitness 236.63" in lines[0] and "paper fitness 239.64" in lines[1]
    assert lines[2].endswith("best-run.json finished first, by 0.70 game s")
    out = json.loads(result.stdout.strip().splitlines()[-1])
    assert out["first"] == "ghost" and out["fitness_name"] == "paper"
