"""The run folder's lock: a search refused because another holds it touches nothing."""

from __future__ import annotations

import pytest
from tests.search.test_search_methods import TINY

import totter.search.runner as runner
from totter.locking import exclusive
from totter.search import SearchConfig

CONFIG = SearchConfig(method="beam", seed=1, max_engine_updates=5_000, params=TINY["beam"])


def test_a_refused_search_leaves_the_folder_it_made_to_the_search_that_holds_it(
    tmp_path, monkeypatch
):
    """Two searches started together: the second makes the folder, the first locks it
    and writes there. The refused one must not delete the lock or the folder (it did:
    its cleanup took the lock file and the folder from under the running search)."""
    root = tmp_path / "d"
    root.mkdir()
    monkeypatch.setattr(runner, "make_run_dir", lambda path: True)  # as if it made it
    with exclusive(root / runner.LOCK_FILE, lambda: AssertionError("not held")):
        with pytest.raises(runner.CheckpointError, match="being searched by another process"):
            runner.run_search(CONFIG, root)
        assert (root / runner.LOCK_FILE).exists()
    assert root.is_dir()


def test_a_search_that_made_its_folder_and_cannot_start_leaves_nothing(tmp_path, monkeypatch):
    root = tmp_path / "new"

    def fail(*args, **kwargs):
        raise RuntimeError("stopped before any work")

    monkeypatch.setattr(runner, "_run_locked", fail)
    with pytest.raises(RuntimeError, match="stopped before any work"):
        runner.run_search(CONFIG, root)
    assert not root.exists()


def test_make_run_dir_says_whether_it_made_the_folder(tmp_path):
    assert runner.make_run_dir(tmp_path / "a" / "b") is True
    assert runner.make_run_dir(tmp_path / "a" / "b") is False
