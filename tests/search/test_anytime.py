"""The anytime search: the beam alone to its first finish, wider beams, then a polish of the
best run, each faster run written as it is found; --first keeps the stop at the first finish."""

from __future__ import annotations

import itertools
import json
from dataclasses import fields, replace

import pytest

from totter.gaits import load_gait
from totter.search import BeamConfig, LocalEngine, SearchConfig, make_search, run_search
from totter.search.anytime import AnytimeSearch
from totter.search.config import PolishConfig, SearchConfigError
from totter.search.memory import BYTES_PER_KEPT_GAME, check_memory, estimate_bytes
from totter.search.npzfile import read_arrays

#: A small beam, started 1.9 s before the finishing run's finish: it finishes in a few
#: steps, and the polish takes over (no wider beams between, but where a test asks).
BEAM = BeamConfig(width=3, lookaheads=2, lookahead_updates=15, periods=(10,), then_widths=())


@pytest.fixture
def near_the_finish(finishing_keys):
    def config(params: BeamConfig = BEAM, **kw) -> SearchConfig:
        start = tuple(finishing_keys[:1530].tolist())
        return SearchConfig(method="beam", seed=1, start_keys=start, params=params, **kw)

    return config


def test_the_first_phase_is_the_beam_alone_and_the_polish_goes_on(near_the_finish):
    alone, engine = make_search(near_the_finish(first=True)), LocalEngine()
    while not alone.done:
        alone.step(engine)
    assert alone.best.finished
    anytime, engine = make_search(near_the_finish()), LocalEngine()
    assert isinstance(anytime, AnytimeSearch)
    for _ in range(alone.steps):
        anytime.step(engine)
    assert anytime.first.done and anytime.polish is None
    assert anytime.best.keys.tobytes() == alone.best.keys.tobytes()
    for _ in range(20):
        anytime.step(engine)
    assert anytime.polish is not None and not anytime.done
    assert anytime.best.updates <= alone.best.updates
    # The start keys are kept: no change touches them.
    assert all(e.start >= 1530 for e in anytime.polish.edits)


def test_each_faster_run_is_written_as_it_is_found(near_the_finish, tmp_path):
    first = run_search(near_the_finish(first=True, max_engine_updates=400_000), tmp_path / "a")
    assert first.complete and len(first.improvements) == 1
    result = run_search(near_the_finish(max_engine_updates=400_000), tmp_path / "b")
    assert not result.complete and result.engine_updates >= 400_000
    found = result.improvements
    assert found[0]["updates"] == first.run.updates
    assert found[0]["engine_updates"] == first.engine_updates
    assert len(found) > 1, "the polish found nothing faster in its budget"
    assert [i["updates"] for i in found] == sorted({i["updates"] for i in found}, reverse=True)
    assert all(a["engine_updates"] < b["engine_updates"] for a, b in itertools.pairwise(found))
    assert result.run.updates == found[-1]["updates"]
    line = json.loads(json.dumps(result.to_dict()))
    assert [i["finish_seconds"] for i in line["improvements"]] == [u["updates"] / 30 for u in found]
    written = load_gait(result.out)
    assert len(written.schedule) == result.run.updates
    assert written.extra["improvements"] == list(found)


def test_an_anytime_search_stopped_and_resumed_ends_with_the_same_run(near_the_finish, tmp_path):
    whole = run_search(near_the_finish(max_engine_updates=150_000), tmp_path / "whole")
    run_search(near_the_finish(max_engine_updates=60_000), tmp_path / "split")
    rest = run_search(near_the_finish(max_engine_updates=150_000), tmp_path / "split")
    assert rest.resumed
    assert rest.run.keys.tobytes() == whole.run.keys.tobytes()
    assert (rest.engine_updates, rest.steps) == (whole.engine_updates, whole.steps)
    assert [i["updates"] for i in rest.improvements] == [i["updates"] for i in whole.improvements]


def test_a_checkpoint_of_first_is_not_resumed_without_it(near_the_finish, tmp_path):
    run_search(near_the_finish(first=True, max_engine_updates=5_000), tmp_path / "f")
    with pytest.raises(ValueError, match="first True there, False here"):
        run_search(near_the_finish(max_engine_updates=5_000), tmp_path / "f")


#: :data:`BEAM` followed by two wider beams.
LADDER = replace(BEAM, then_widths=(6, 9))


def test_wider_beams_follow_the_first_finish_each_only_to_a_faster_one(near_the_finish):
    alone, engine = make_search(near_the_finish(first=True)), LocalEngine()
    while not alone.done:
        alone.step(engine)
    anytime = make_search(near_the_finish(LADDER))
    for _ in range(alone.steps):
        anytime.step(engine)
    assert anytime.best.keys.tobytes() == alone.best.keys.tobytes()
    widths, bars = [], []
    while anytime.polish is None:
        before = anytime.best.updates
        best_before_polish = anytime.best.keys.tobytes()
        anytime.step(engine)
        if anytime.wider is not None and anytime.wider.params.width not in widths:
            wider = anytime.wider
            widths.append(wider.params.width)
            # Fresh from the same start, stopped where the best run so far finishes.
            assert wider.params.early_width == wider.params.width
            assert wider.params.then_widths == ()
            assert wider.config.start_keys == anytime.config.start_keys
            assert wider.config.max_updates == before - 1
            bars.append(before)
        assert anytime.best.finished and anytime.best.updates <= before
    assert widths == [6, 9]
    assert anytime.begun == 2 and anytime.wider is None
    # The polish starts from the best of all, with re-searches as wide as the widest beam.
    assert anytime.polish_from.keys.tobytes() == best_before_polish
    assert anytime.polish.params == PolishConfig()
    assert min(bars) >= anytime.polish_from.updates


def test_a_search_stopped_in_a_wider_beam_resumes_to_the_same_run(near_the_finish, tmp_path):
    first = run_search(near_the_finish(LADDER, first=True), tmp_path / "first")
    budget = first.engine_updates + 15_000  # past the first finish: in the wider beam
    split = run_search(near_the_finish(LADDER, max_engine_updates=budget), tmp_path / "split")
    search = make_search(near_the_finish(LADDER))
    search.load_state_arrays(read_arrays(tmp_path / "split" / "checkpoint.npz"))
    assert search.wider is not None and search.begun == 1
    whole = run_search(near_the_finish(LADDER, max_engine_updates=300_000), tmp_path / "whole")
    rest = run_search(near_the_finish(LADDER, max_engine_updates=300_000), tmp_path / "split")
    assert split.engine_updates < 300_000 and rest.resumed
    assert rest.run.keys.tobytes() == whole.run.keys.tobytes()
    assert (rest.engine_updates, rest.steps) == (whole.engine_updates, whole.steps)

    def found(result):
        return [(i["updates"], i["engine_updates"], i["steps"]) for i in result.improvements]

    assert found(rest) == found(whole)


def test_a_checkpoint_polishing_before_the_wider_beams_is_refused(near_the_finish, tmp_path):
    run_search(near_the_finish(max_engine_updates=200_000), tmp_path / "p")
    arrays = read_arrays(tmp_path / "p" / "checkpoint.npz")
    assert any(n.startswith("then_") for n in arrays)
    with pytest.raises(ValueError, match="before the wider beams are done"):
        make_search(near_the_finish(LADDER)).load_state_arrays(arrays)


def test_then_widths_must_be_a_list_of_widths():
    for bad in (256, (0,), (1.5,), "256"):
        with pytest.raises(SearchConfigError, match="then_widths"):
            BeamConfig(then_widths=bad).validate()


def test_the_memory_estimate_counts_the_wider_beams():
    narrow = estimate_bytes(SearchConfig(params=BeamConfig(then_widths=())))
    wide = estimate_bytes(SearchConfig(params=BeamConfig(then_widths=(4096,))))
    assert wide > narrow + 4096 * BYTES_PER_KEPT_GAME // 2
    with pytest.raises(SearchConfigError, match="GiB"):
        check_memory(SearchConfig(params=BeamConfig(then_widths=(40_000,))))
    # With --first there are no wider beams to hold.
    assert estimate_bytes(SearchConfig(params=BeamConfig(then_widths=(4096,)), first=True)) < wide


def test_then_widths_is_left_out_of_the_identity_where_it_changes_nothing():
    def params(config: SearchConfig) -> dict:
        return config.identity()["params"]

    assert "then_widths" in params(SearchConfig())
    assert params(SearchConfig(params=BeamConfig(then_widths=(64,))))["then_widths"] == [64]
    # A --first search, a search told none, and a portfolio's lanes: as before it existed.
    assert "then_widths" not in params(SearchConfig(first=True))
    assert "then_widths" not in params(SearchConfig(params=BeamConfig(then_widths=())))
    lanes = params(SearchConfig(method="portfolio"))["lanes"]
    assert lanes and all("then_widths" not in lane for lane in lanes)
    # Otherwise every setting is there.
    assert set(params(SearchConfig(first=True))) == {f.name for f in fields(BeamConfig)} - {
        "then_widths"
    }
