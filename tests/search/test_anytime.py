"""The anytime search: the beam alone to its first finish, wider beams, then a polish of the
best run, each faster run written as it is found; --first keeps the stop at the first finish."""

from __future__ import annotations

import itertools
import json
from dataclasses import fields, replace

import numpy as np
import pytest

from totter.gaits import load_gait
from totter.search import BeamConfig, LocalEngine, SearchConfig, make_search, run_search
from totter.search.anytime import AnytimeSearch
from totter.search.base import _text
from totter.search.config import PolishConfig, SearchConfigError
from totter.search.memory import BYTES_PER_KEPT_GAME, check_memory, estimate_bytes
from totter.search.npzfile import read_arrays
from totter.search.objective import state_values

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


def test_the_anytime_settings_are_left_out_of_the_identity_where_they_change_nothing():
    anytime = {"then_widths", "then_race", "race_seconds"}

    def params(config: SearchConfig) -> dict:
        return config.identity()["params"]

    assert anytime <= set(params(SearchConfig()))
    assert params(SearchConfig(params=BeamConfig(then_widths=(64,))))["then_widths"] == [64]
    assert params(SearchConfig(params=BeamConfig(then_race=2)))["then_race"] == 2
    # One racer is the sprint of before the race: its checkpoints resume with then_race=1.
    alone = params(SearchConfig(params=BeamConfig(then_race=1)))
    assert "then_widths" in alone and not {"then_race", "race_seconds"} & set(alone)
    # A --first search, a search told no wider beams, and a portfolio's lanes: as before
    # these settings existed.
    assert not anytime & set(params(SearchConfig(first=True)))
    assert not anytime & set(params(SearchConfig(params=BeamConfig(then_widths=()))))
    lanes = params(SearchConfig(method="portfolio"))["lanes"]
    assert lanes and all(not anytime & set(lane) for lane in lanes)
    # Otherwise every setting is there.
    assert set(params(SearchConfig(first=True))) == {f.name for f in fields(BeamConfig)} - anytime


#: :data:`BEAM` followed by one wider beam raced three ways for 3 steps (from update 1530).
RACE = replace(BEAM, then_widths=(6,), then_race=3, race_seconds=1545 / 30)


def _lone_racers(anytime: AnytimeSearch, k: int = 0) -> list:
    """Each of the ``then_race`` racers of width ``k`` built afresh, stepped alone."""
    return [anytime._wider(k, j) for j in range(anytime.race)]


def _first_phase_done(config: SearchConfig) -> tuple[AnytimeSearch, LocalEngine]:
    anytime, engine = make_search(config), LocalEngine()
    while not anytime.first.done:
        anytime.step(engine)
    return anytime, engine


def test_raced_beams_run_side_by_side_and_the_leader_at_the_race_end_goes_on(near_the_finish):
    anytime, engine = _first_phase_done(near_the_finish(RACE))
    lone = _lone_racers(anytime)
    # Each racer draws from a generator of its own (racer 0: a lone wider beam's).
    streams = [r.rng.bit_generator.state["state"]["state"] for r in lone]
    assert len(set(streams)) == 3
    assert anytime.racers == []
    at_end = False
    while anytime.racer_numbers in ([], [0, 1, 2]) and not at_end:
        for r in lone:
            r.step(engine)
        at_end = min(r.beam[0].updates for r in lone) >= 1545
        anytime.step(engine)
        # Racing changes no racer: each is the beam its generator makes alone.
        for j, r in zip(anytime.racer_numbers, anytime.racers, strict=True):
            assert r.beam[0].keys.tobytes() == lone[j].beam[0].keys.tobytes()
        assert at_end or anytime.racer_numbers == [0, 1, 2]
    assert at_end, "the race ended before its end (no racer could finish yet)"
    game = [r.beam[0].game for r in lone]
    values = state_values(
        np.array([g.status for g in game]),
        np.array([g.updates for g in game]),
        np.stack([g.bodies for g in game]),
    )
    assert len(set(values.tolist())) > 1, "the racers are alike: the race tells nothing"
    assert anytime.racer_numbers == [int(np.argmax(values))]
    # The winner goes on alone, exactly as it would have alone.
    winner = lone[int(np.argmax(values))]
    while not winner.done:
        winner.step(engine)
    while anytime.racers:
        anytime.step(engine)
    if winner.best.finished and winner.best.better_than(anytime.first.best):
        assert anytime.best.keys.tobytes() == winner.best.keys.tobytes()


def test_a_finish_ends_the_race(near_the_finish):
    endless = replace(RACE, race_seconds=1e4)
    anytime, engine = _first_phase_done(near_the_finish(endless))
    lone = _lone_racers(anytime)
    for r in lone:
        r.step(engine)
    anytime.step(engine)
    while anytime.racers:
        for r in lone:
            r.step(engine)
        finished_now = any(r.best is not None and r.best.finished for r in lone)
        anytime.step(engine)
        if finished_now:
            assert anytime.racers == []
        else:  # racers that cannot finish sooner than the best (done) drop out
            assert anytime.racer_numbers == [j for j, r in enumerate(lone) if not r.done]
    finishes = [r.best for r in lone if r.best is not None and r.best.finished]
    assert finishes, "no racer finished: the race ran out instead"
    # Every racer stood at the same update, so the first finish is the best of them.
    assert len({r.beam[0].updates for r in lone if not r.done}) <= 1
    fastest = min(finishes, key=lambda run: run.updates)
    assert anytime.best.updates == min(fastest.updates, anytime.first.best.updates)


def test_one_racer_is_the_lone_wider_beam_of_before(near_the_finish):
    anytime, engine = _first_phase_done(near_the_finish(replace(RACE, then_race=1)))
    lone = anytime._wider(0)
    assert lone.rng.bit_generator.state == np.random.default_rng([1, 0]).bit_generator.state
    while True:
        lone.step(engine)
        anytime.step(engine)
        if not anytime.racers:
            break
        assert anytime.racer_numbers == [0]
        assert anytime.wider.beam[0].keys.tobytes() == lone.beam[0].keys.tobytes()
    assert lone.done


def test_a_search_stopped_mid_race_resumes_to_the_same_run(near_the_finish, tmp_path):
    first = run_search(near_the_finish(RACE, first=True), tmp_path / "first")
    budget = first.engine_updates + 2_000  # one race step past the first finish
    run_search(near_the_finish(RACE, max_engine_updates=budget), tmp_path / "split")
    arrays = read_arrays(tmp_path / "split" / "checkpoint.npz")
    search = make_search(near_the_finish(RACE))
    search.load_state_arrays(arrays)
    assert search.racer_numbers == [0, 1, 2] and search.begun == 1
    whole = run_search(near_the_finish(RACE, max_engine_updates=200_000), tmp_path / "whole")
    rest = run_search(near_the_finish(RACE, max_engine_updates=200_000), tmp_path / "split")
    assert rest.resumed
    assert rest.run.keys.tobytes() == whole.run.keys.tobytes()
    assert (rest.engine_updates, rest.steps) == (whole.engine_updates, whole.steps)


@pytest.mark.parametrize(
    ("racers", "match"),
    [
        ([0, 0, 1], "distinct numbers"),
        ([3], "distinct numbers"),
        ([1, 0], "distinct numbers"),
        ("0", "distinct numbers"),
        ([0, 1], "does not list"),
    ],
)
def test_a_checkpoint_whose_racers_disagree_is_refused(near_the_finish, tmp_path, racers, match):
    first = run_search(near_the_finish(RACE, first=True), tmp_path / "first")
    budget = first.engine_updates + 2_000
    run_search(near_the_finish(RACE, max_engine_updates=budget), tmp_path / "split")
    arrays = read_arrays(tmp_path / "split" / "checkpoint.npz")
    arrays["anytime_meta"] = _text(json.dumps({"begun": 1, "racers": racers}))
    with pytest.raises(ValueError, match=match):
        make_search(near_the_finish(RACE)).load_state_arrays(arrays)


@pytest.mark.parametrize(
    ("field", "bad"),
    [
        ("then_race", 0),
        ("then_race", 65),
        ("then_race", True),
        ("then_race", 1.5),
        ("race_seconds", -1.0),
        ("race_seconds", float("nan")),
        ("race_seconds", "10"),
    ],
)
def test_race_settings_are_checked(field, bad):
    with pytest.raises(SearchConfigError, match=field):
        replace(BeamConfig(), **{field: bad}).validate()


def test_the_memory_estimate_counts_the_racers_side_by_side():
    def need(race: int) -> int:
        wide = BeamConfig(then_widths=(4096,), then_race=race)
        return estimate_bytes(SearchConfig(params=wide))

    assert need(1) < need(3) < 3 * need(1)
    with pytest.raises(SearchConfigError, match="then_race"):
        check_memory(SearchConfig(params=BeamConfig(then_widths=(6000,), then_race=64)))
