"""A run carries its start (``pre_click_updates``): verify, polish, resume and the Dask
chunk read it from the run or the search, never a default of 0."""

from __future__ import annotations

import numpy as np
import pytest
from tests.search.test_search_methods import TINY

from totter.game import Game, rollout
from totter.search import METHODS, Run, SearchConfig, make_search, run_search
from totter.search.base import Node, Search

#: A start other than the default: the runner waited four updates before the click.
LATE = 4


def _games(obj: object, seen: set[int] | None = None) -> list[Game]:
    """Every game a search holds, walked through its attributes, lists and tables."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return []
    seen.add(id(obj))
    if isinstance(obj, Game):
        return [obj]
    if isinstance(obj, Node):
        return [obj.game]
    if isinstance(obj, (list, tuple)):
        return [g for item in obj for g in _games(item, seen)]
    if isinstance(obj, dict):
        return [g for item in obj.values() for g in _games(item, seen)]
    if isinstance(obj, Search):
        return [g for item in vars(obj).values() for g in _games(item, seen)]
    return []


def _late_config(method: str) -> SearchConfig:
    return SearchConfig(
        method=method,
        seed=3,
        max_engine_updates=15_000,
        params=TINY[method],
        pre_click_updates=LATE,
    )


@pytest.mark.parametrize("method", sorted(set(METHODS) - {"polish"}))
def test_a_resumed_search_reports_its_true_start(method):
    from totter.search import LocalEngine

    search = make_search(_late_config(method))
    engine = LocalEngine(1)
    search.step(engine)
    resumed = make_search(_late_config(method))
    resumed.load_state_arrays(search.state_arrays())
    games = _games(resumed)
    assert games, "the resumed search holds no game"
    assert {g.pre_click_updates for g in games} == {LATE}
    assert resumed.best is not None and resumed.best.pre_click_updates == LATE
    # The resumed search goes on exactly as the uninterrupted one.
    search.step(engine)
    resumed.step(engine)
    assert np.array_equal(search.best.keys, resumed.best.keys)
    assert search.best.pre_click_updates == resumed.best.pre_click_updates == LATE


def test_a_polish_plays_its_run_from_the_searchs_start(finishing_keys):
    from totter.search.polish import UnfinishedRunError

    run = tuple(finishing_keys.tolist())
    assert make_search(SearchConfig(method="polish", start_run=run)).start.finished
    # The same keys four updates later fall: the polish judges them from that start.
    with pytest.raises(UnfinishedRunError, match="does not finish"):
        make_search(SearchConfig(method="polish", start_run=run, pre_click_updates=LATE))


def test_a_run_verifies_from_its_own_start(finishing_keys):
    early = Run.played(finishing_keys)
    late = Run.played(finishing_keys, LATE)
    assert early.pre_click_updates == 0 and late.pre_click_updates == LATE
    want = rollout(finishing_keys[None, :], len(finishing_keys), loop=False, pre_click_updates=LATE)
    assert (late.updates, late.distance) == (int(want.updates[0]), float(want.distance[0]))
    assert np.array_equal(late.verify().keys, late.keys)
    assert late.verify().pre_click_updates == LATE
    assert (early.updates, early.distance) != (late.updates, late.distance)


def test_the_run_file_records_the_runs_start(tmp_path):
    from totter.gaits import load_gait

    result = run_search(_late_config("beam"), tmp_path / "late")
    assert result.run.pre_click_updates == LATE
    assert load_gait(tmp_path / "late" / "run.json").pre_click_updates == LATE


def test_games_on_a_dask_task_keep_their_start():
    from totter.distributed.search_engine import _continue_chunk

    game = Game(pre_click_updates=LATE)
    keys = np.full((2, 10), 8, np.uint8)
    *_, kept, _ = _continue_chunk(
        [(game.to_bytes(), LATE)], keys, np.zeros(2, np.int64), np.full(2, 10), True, False
    )
    assert [pre for _, pre in kept] == [LATE, LATE]
    again = Game.from_bytes(kept[0][0], kept[0][1])
    assert again.pre_click_updates == LATE and again.updates == 10
