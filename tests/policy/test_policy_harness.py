"""The perturbed-start harness: starts drawn from a seed, late keys really late, runs the
same in any batch, thread count or lane width, and the judgement's figures."""

from __future__ import annotations

import numpy as np
import pytest

from totter.errors import InputError
from totter.gaits.files import load_gait
from totter.game import Game, continue_games
from totter.policy import (
    PolicyNet,
    Starts,
    judge,
    perturbed_starts,
    reference_starts,
    run_pilots,
)
from totter.policy.harness import PilotRuns


def _record_masks() -> np.ndarray:
    masks = load_gait("tests/data/best-run.json").masks_for(1300)
    return np.concatenate([masks, np.zeros(1300 - len(masks), np.uint8)])


def test_starts_come_from_the_seed_and_stay_in_range():
    a, b = perturbed_starts(5, 300), perturbed_starts(5, 300)
    np.testing.assert_array_equal(a.pre_click, b.pre_click)
    np.testing.assert_array_equal(a.delay_seeds, b.delay_seeds)
    assert a.pre_click.min() == 0 and a.pre_click.max() == 90
    assert len(set(a.pre_click.tolist())) > 60
    assert not np.array_equal(perturbed_starts(6, 300).pre_click, a.pre_click)
    assert a.delay_prob == 0.05


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((1, -1), "whole number"),
        ((-1, 3), "seed"),
        ((1, 3, -2), "max_pre_click"),
        ((1, 3, 90, 1.5), "delay_prob"),
    ],
)
def test_bad_start_settings_are_refused(args, message):
    with pytest.raises(InputError, match=message):
        perturbed_starts(*args)


def test_the_reference_start_replays_the_record_exactly():
    masks = _record_masks()
    runs = run_pilots(reference_starts(), schedules=[masks])
    assert runs.status[0] == "finished" and runs.updates[0] == 1268
    j = judge(runs)
    assert j.success_rate == 1.0 and j.median_finish_seconds == j.best_finish_seconds
    assert j.best_finish_seconds == pytest.approx(1268 / 30, abs=0.01)


def test_a_pre_click_start_is_the_game_clicked_late():
    masks = _record_masks()[:400]
    starts = Starts(np.array([0, 1, 37]), np.zeros(3, np.uint64), 0.0)
    runs = run_pilots(starts, schedules=[masks], max_updates=400)
    for i, n in enumerate(starts.pre_click):
        alone = continue_games([Game(int(n))], masks[None, :])
        assert runs.updates[i] == alone.updates[0]
        assert runs.distance[i] == alone.distance[0]
    assert runs.distance[0] != runs.distance[2]


def test_late_keys_hold_the_old_keys_for_one_update():
    masks = _record_masks()[:600]
    always = Starts(np.zeros(1, np.int64), np.array([9], np.uint64), 1.0)
    runs = run_pilots(always, schedules=[masks], record=True, max_updates=600)
    assert runs.courses is not None
    held = runs.courses[0].masks
    changes = np.flatnonzero(masks[1 : len(held)] != masks[: len(held) - 1]) + 1
    assert len(changes) > 10
    # With p = 1 every change is one update late (none of the record's keys last one update).
    for u in changes:
        assert held[u] == masks[u - 1] and (u + 1 >= len(held) or held[u + 1] == masks[u + 1])
    # The late keys are what the game played: replaying them gives the same run.
    alone = continue_games([Game()], held[None, :])
    assert alone.distance[0] == runs.distance[0] and alone.updates[0] == runs.updates[0]


def test_the_share_of_late_keys_follows_the_probability():
    masks = _record_masks()[:1200]
    starts = Starts(np.zeros(40, np.int64), np.arange(40, dtype=np.uint64), 0.05)
    runs = run_pilots(starts, schedules=[masks], record=True, max_updates=1200)
    assert runs.courses is not None
    late = changes = 0
    for c in runs.courses:
        n = len(c.masks)
        want = masks[:n]
        changes += int(np.sum(want[1:] != want[:-1]))
        late += int(np.sum(c.masks != want))
    assert changes > 400
    assert 0.025 < late / changes < 0.08


def test_runs_are_their_own_in_any_batch_thread_count_or_lane_width():
    p = PolicyNet.random((10,), np.random.default_rng(4), interval=2)
    starts = perturbed_starts(11, 20)
    base = run_pilots(starts, policies=[p], record=True, max_updates=500, threads=1, lanes=1)
    for threads, lanes in [(2, 8), (2, 4), (1, 2)]:
        other = run_pilots(
            starts, policies=[p], record=True, max_updates=500, threads=threads, lanes=lanes
        )
        np.testing.assert_array_equal(base.updates, other.updates)
        np.testing.assert_array_equal(base.distance, other.distance)
        for a, b in zip(base.courses or [], other.courses or [], strict=True):
            np.testing.assert_array_equal(a.masks, b.masks)
    # A run played alone is the same as in the batch.
    one = run_pilots(starts.subset([7]), policies=[p], max_updates=500)
    assert one.distance[0] == base.distance[7] and one.updates[0] == base.updates[7]


def test_evolved_controllers_run_as_in_their_own_evaluator():
    from totter.gaits import get_representation

    rep = get_representation("controller-mlp")
    genomes = [rep.random(np.random.default_rng(i)) for i in range(3)]
    _status, updates, distance, _, _ = rep.run(genomes, 500, threads=1)
    runs = run_pilots(
        Starts(np.zeros(3, np.int64), np.zeros(3, np.uint64), 0.0),
        controller=rep,
        controller_genomes=genomes,
        pilot_index=[0, 1, 2],
        max_updates=500,
    )
    np.testing.assert_array_equal(runs.updates, updates)
    np.testing.assert_array_equal(runs.distance, distance)


def test_judgement_counts_non_finishers_as_slower():
    runs = PilotRuns(
        status=np.array(["finished", "fallen", "finished", "timeout"]),
        updates=np.array([1500, 200, 1350, 2700]),
        distance=np.array([98.0, 5.0, 98.0, 40.0]),
        game_seconds=np.array([50.0, 6.6, 45.0, 90.0]),
    )
    j = judge(runs)
    assert j.success_rate == 0.5
    assert j.median_finish_seconds == np.inf  # (50 + inf) / 2
    assert j.best_finish_seconds == 45.0
    assert j.as_json()["median_finish_seconds"] is None
    three = PilotRuns(runs.status[:3], runs.updates[:3], runs.distance[:3], runs.game_seconds[:3])
    assert judge(three).median_finish_seconds == 50.0


def test_bad_batches_are_refused():
    with pytest.raises(InputError, match="needs a policy"):
        run_pilots(reference_starts())
    p = PolicyNet.random((4,), np.random.default_rng(0))
    q = PolicyNet.random((5,), np.random.default_rng(0))
    with pytest.raises(InputError, match="one shape"):
        run_pilots(reference_starts(2), policies=[p, q], pilot_index=[0, 1])
    with pytest.raises(InputError, match="out of range"):
        run_pilots(reference_starts(2), policies=[p], pilot_index=[0, 1])
