"""Continuing games from states, and game states as bytes: the search primitives."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from totter.game import Game, continue_games, rollout


def _keys(rng: np.random.Generator, rows: int, n: int) -> np.ndarray:
    return np.repeat(rng.integers(0, 16, size=(rows, -(-n // 5)), dtype=np.uint8), 5, axis=1)[:, :n]


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_continuing_equals_stepping_from_spawn(threads):
    rng = np.random.default_rng(3)
    # Two starts that are still running after 60 updates.
    head = np.stack([np.zeros(60, np.uint8), np.repeat(np.array([8, 0] * 3, np.uint8), 10)])
    tails = _keys(rng, 12, 90)
    starts = []
    for row in head:
        g = Game()
        for m in row:
            g.step(int(m))
        assert not g.ended
        starts.append(g)
    which = np.arange(12) % 2
    r = continue_games(starts, tails, starts=which, threads=threads, states=True, features=True)
    whole = np.concatenate([head[which], tails], axis=1)
    ref = rollout(whole, whole.shape[1], loop=False, trace=True)
    for i in range(12):
        end = int(ref.updates[i])
        assert r.updates[i] == end
        np.testing.assert_array_equal(r.features[i], ref.trace[i, end])
        np.testing.assert_array_equal(r.games[i].bodies, ref.trace[i, end])
        assert r.distance[i] == ref.distance[i]
        expected = {"timeout": "running"}.get(str(ref.status[i]), str(ref.status[i]))
        assert r.status[i] == expected


def test_the_given_games_are_not_changed_and_lengths_are_per_row():
    g = Game()
    before = g.bodies.copy()
    keys = np.full((3, 30), 8, np.uint8)
    r = continue_games([g], keys, lengths=[0, 10, 30])
    assert list(r.updates) == [0, 10, 30]
    np.testing.assert_array_equal(g.bodies, before)


def test_a_game_that_ends_stops_its_row():
    r = continue_games([Game()], np.full((1, 200), 2, np.uint8))  # hold O: falls at 48
    assert r.status[0] == "fallen" and r.updates[0] == 48


def test_bad_arguments_are_clear_errors():
    g = Game()
    with pytest.raises(ValueError, match="2-D"):
        continue_games([g], np.zeros(5, np.uint8))
    with pytest.raises(ValueError, match="0-15"):
        continue_games([g], np.full((1, 5), 16))
    with pytest.raises(ValueError, match="starts must index"):
        continue_games([g, g], np.zeros((2, 5), np.uint8), starts=[0, 2])
    with pytest.raises(ValueError, match=r"lengths must be in 0\.\.5"):
        continue_games([g], np.zeros((1, 5), np.uint8), lengths=[6])
    with pytest.raises(ValueError, match="give starts"):
        continue_games([g, g, g], np.zeros((2, 5), np.uint8))
    with pytest.raises(TypeError, match="sequence of Game"):
        continue_games(["x"], np.zeros((1, 5), np.uint8))


def test_states_round_trip_through_bytes_and_pickle():
    g = Game()
    g.step(6, 40)
    g.step(9, 25)
    for copy in (Game.from_bytes(g.to_bytes()), pickle.loads(pickle.dumps(g))):
        np.testing.assert_array_equal(copy.bodies, g.bodies)
        for mask in (12, 3, 0, 10):
            copy.step(mask, 15)
        g2 = g.copy()
        for mask in (12, 3, 0, 10):
            g2.step(mask, 15)
        assert copy.bodies.tobytes() == g2.bodies.tobytes()
        assert copy.distance == g2.distance and copy.updates == g2.updates


def test_damaged_states_are_refused_with_a_reason():
    data = Game().to_bytes()
    with pytest.raises(ValueError, match="not a Totter game state"):
        Game.from_bytes(b"junk" * 10)
    with pytest.raises(ValueError, match="truncated"):
        Game.from_bytes(data[:-5])
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 1
    with pytest.raises(ValueError, match="checksum"):
        Game.from_bytes(bytes(flipped))
    with pytest.raises(TypeError, match="must be bytes"):
        Game.from_bytes("text")  # type: ignore[arg-type]


def test_large_batches_cost_linearly():
    """40 000 one-update rows: the quadratic borrow cost is gone (a correctness check of
    the batch path; speed itself is measured in benchmarks/engine.py)."""
    keys = np.zeros((40_000, 1), np.uint8)
    r = continue_games([Game()], keys)
    assert len(r) == 40_000 and (r.updates == 1).all()
    res = rollout(np.zeros((40_000, 2), np.uint8), 1)
    assert (res.updates == 1).all()
