"""Helpers shared by the experiment tests."""

import sqlite3
from pathlib import Path

import pytest

from totter.experiments.store import Store


def _grouped_progress(run: Path) -> dict:
    """Per trial (evaluations, best budget fitness) from a GROUP BY over every evaluation.

    This is how schema 1 computed progress; the ``progress`` table must agree with it.
    """
    con = sqlite3.connect(Store.locate(run))
    try:
        return {
            tid: (n, best)
            for tid, n, best in con.execute(
                "SELECT trial_id, count(*), max(CASE WHEN phase = 'budget' THEN fitness END) "
                "FROM evaluations GROUP BY trial_id"
            )
        }
    finally:
        con.close()


@pytest.fixture
def grouped_progress():
    """The GROUP BY progress of a run directory or store file (a function)."""
    return _grouped_progress
