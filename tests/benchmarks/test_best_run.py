"""``benchmarks/runs/best-run.json`` is what it says: a run that finishes 100 m at its time."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from totter.gaits import load_gait
from totter.game import rollout

BEST = Path(__file__).resolve().parents[2] / "benchmarks" / "runs" / "best-run.json"


@pytest.mark.parametrize("threads", [1, 2])
def test_the_best_run_finishes_at_its_stated_time(threads):
    gait = load_gait(BEST)
    assert not gait.loop
    r = rollout(
        [gait.masks_for(len(gait.schedule))], len(gait.schedule), loop=False, threads=threads
    )
    assert r.status[0] == "finished"
    assert r.updates[0] == len(gait.schedule)
    assert math.isclose(gait.extra["finish_seconds"], r.updates[0] / 30)
    # The score freezes at the jump (98.9 m rule), with the torso behind the landing foot,
    # so a finish may show under 100 m; it must show what the file says.
    assert math.isclose(gait.extra["distance"], float(r.distance[0]), abs_tol=0.05)
