"""`totter replay` plays a run file from the start it was made for (updates before the click)."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from totter.cli import app
from totter.gaits import load_gait
from totter.gaits.files import save_run
from totter.game import rollout

#: The 42.27 s record of before (benchmarks/runs/polish-42.27.json).
BEST_RUN = Path(__file__).resolve().parents[2] / "tests" / "data" / "best-run.json"


def test_a_late_click_run_replays_as_the_late_game(tmp_path):
    keys = load_gait(BEST_RUN).schedule.masks  # finishes when clicked at once
    late = rollout([keys], len(keys), loop=False, pre_click_updates=1)
    assert str(late.status[0]) == "fallen"  # clicked one update late, the record falls
    path = save_run(tmp_path / "late.json", keys, pre_click_updates=1)
    res = CliRunner().invoke(app, ["replay", str(path), "--json"])
    assert res.exit_code == 0, res.output
    assert "starts 1 updates before the first click" in res.stderr
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert (out["status"], out["distance"], out["updates"]) == (
        "fallen",
        float(late.distance[0]),
        int(late.updates[0]),
    )
