"""Films of the two finishing runs the repository keeps, recorded once per test session."""

from __future__ import annotations

from pathlib import Path

import pytest

from totter.gaits import load_gait
from totter.gaits.files import replay_updates
from totter.render import Film, play_film

ROOT = Path(__file__).resolve().parents[2]
#: A run that lands past the line (100.0 m in 52.90 s) and the record run of before
#: (``benchmarks/runs/polish-42.27.json``, kept here under its old name), whose runner
#: falls after the jump rule, short of the line (97.8 m in 42.27 s): both finish.
RUNS = {
    "finishing-run": ROOT / "tests" / "data" / "finishing-run.json",
    "best-run": ROOT / "tests" / "data" / "best-run.json",
}


def film_of(name: str) -> Film:
    g = load_gait(RUNS[name])
    n = replay_updates(g.schedule, g.extra)
    return play_film(g.schedule.unrolled(n), n, pre_click_updates=g.pre_click_updates, label=name)


@pytest.fixture(scope="session")
def films() -> dict[str, Film]:
    """Each run's film, by name (also the film's label)."""
    return {name: film_of(name) for name in RUNS}


@pytest.fixture(scope="session")
def runs() -> dict[str, Path]:
    """The runs' files, by name."""
    return dict(RUNS)
