"""Batches played in lock-step lanes: the same bits as every game played alone."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from totter.gaits import load_gait
from totter.game import (
    LANE_WIDTHS,
    Game,
    PrefixCache,
    continue_games,
    default_lanes,
    rollout,
)

FINISHING_RUN = Path(__file__).parent / "data" / "finishing-run.json"


def _schedules() -> np.ndarray:
    """The finishing run (hurdle, finish), variants of it that fall at or after the
    hurdle, random Bitmask gaits that fall early, a standing gait and no keys."""
    fin = np.asarray(load_gait(FINISHING_RUN).schedule.masks, np.uint8)
    n = len(fin)
    rng = np.random.default_rng(22)
    rows = [fin]
    for cut in (700, 900, 1100, 1300):
        v = fin.copy()
        v[cut:] = np.repeat(rng.integers(0, 16, size=-(-(n - cut) // 5)), 5)[: n - cut]
        rows.append(v)
    for _ in range(14):
        letters = rng.integers(0, 16, size=int(rng.integers(20, 41)))
        rows.append(letters[(2 * np.arange(n) // 9) % len(letters)].astype(np.uint8))
    rows.append(np.where((np.arange(n) // 6) % 2 == 0, 9, 6).astype(np.uint8))
    rows.append(np.zeros(n, np.uint8))
    return np.stack(rows)


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def _same_rollout(a, b) -> None:
    assert list(a.status) == list(b.status)
    np.testing.assert_array_equal(a.updates, b.updates)
    np.testing.assert_array_equal(_bits(a.distance), _bits(b.distance))
    np.testing.assert_array_equal(_bits(a.game_seconds), _bits(b.game_seconds))


def test_the_default_lane_width_is_one_of_the_widths():
    assert 1 in LANE_WIDTHS and default_lanes() in LANE_WIDTHS


def _python(code: str, **env: str | None) -> str:
    """The output of ``code`` run by a fresh interpreter, with ``env`` set over this
    process's environment (a value of None unsets the variable)."""
    full = {**os.environ, **env}
    full = {k: v for k, v in full.items() if v is not None}
    return subprocess.run(
        [sys.executable, "-c", code], env=full, capture_output=True, text=True, check=True
    ).stdout


@pytest.mark.parametrize(("value", "expected"), [("1", 1), ("8", 8), ("3", None), ("x", None)])
def test_totter_lanes_sets_the_default_width(value, expected):
    code = "from totter.game import default_lanes; print(default_lanes())"
    got = int(_python(code, TOTTER_LANES=value).strip())
    if expected is None:  # ignored: the processor's choice
        expected = int(_python(code, TOTTER_LANES=None).strip())
    assert got == expected


@pytest.mark.parametrize("lanes", LANE_WIDTHS)
def test_rollout_in_lanes_equals_each_run_alone(lanes):
    s = _schedules()
    limit = s.shape[1] + 20
    alone = rollout(s, limit, loop=False, trace=True, threads=1, lanes=1)
    # The workload covers what it claims: a finish, falls, and runs of many lengths.
    assert "finished" in set(alone.status) and "fallen" in set(alone.status)
    assert len(set(alone.updates.tolist())) > 10
    for threads in (1, 2):
        got = rollout(s, limit, loop=False, trace=True, threads=threads, lanes=lanes)
        _same_rollout(alone, got)
        np.testing.assert_array_equal(_bits(alone.trace), _bits(got.trace))
        pre = np.arange(len(s)) % 3
        late = rollout(s, 600, threads=threads, lanes=lanes, pre_click_updates=pre)
        _same_rollout(rollout(s, 600, threads=1, lanes=1, pre_click_updates=pre), late)
        cache = PrefixCache()
        for _ in range(2):  # the second time from the cache's snapshots and outcomes
            cached = rollout(s, limit, loop=False, threads=threads, cache=cache, lanes=lanes)
            _same_rollout(alone, cached)


def _digest(r) -> str:
    """One hash of a traced rollout's every result, bit for bit."""
    h = hashlib.sha256()
    for a in (r.updates, r.distance, r.game_seconds, r.trace):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


_UNITS_RUN = """
import sys
sys.path.insert(0, {tests!r})
from test_game_lanes import _digest, _schedules
from totter.game import LANE_WIDTHS, default_lanes, lane_solver_units, rollout
s = _schedules()
print(lane_solver_units(), default_lanes())
for lanes in LANE_WIDTHS:
    r = rollout(s, s.shape[1] + 20, loop=False, trace=True, threads=2, lanes=lanes)
    print(lanes, _digest(r))
"""


@pytest.mark.parametrize(("units", "width"), [("avx2", 8), ("none", 1)])
def test_every_vector_path_gives_the_same_bits(units, width):
    """TOTTER_VECTOR_UNITS narrows the lane solver's units: each narrower path plays
    every width to the same bits as this process's own games played alone."""
    from totter.game import lane_solver_units

    mine = lane_solver_units()
    if mine == "none" or (mine == "avx2" and units == "avx2"):
        pytest.skip(f"this processor's lane solver already uses {mine}: nothing narrower")
    s = _schedules()
    alone = rollout(s, s.shape[1] + 20, loop=False, trace=True, threads=1, lanes=1)
    code = _UNITS_RUN.format(tests=str(Path(__file__).parent))
    out = _python(code, TOTTER_VECTOR_UNITS=units).split("\n")
    assert out[0].split() == [units, str(width)]
    lines = dict(line.split() for line in out[1:] if line)
    assert lines == {str(w): _digest(alone) for w in LANE_WIDTHS}
    assert set(LANE_WIDTHS) >= {1, 2, 4, 8, 16}


def test_an_unknown_vector_units_value_leaves_the_processor_s_choice():
    code = "from totter.game import lane_solver_units as u, default_lanes as d; print(u(), d())"
    got = _python(code, TOTTER_VECTOR_UNITS="avx1024").split()
    assert got == _python(code, TOTTER_VECTOR_UNITS=None).split()


@pytest.mark.parametrize("lanes", LANE_WIDTHS)
def test_continue_games_in_lanes_equals_each_game_alone(lanes):
    s = _schedules()
    starts = []
    for i, row in enumerate(s[:6]):
        g = Game(pre_click_updates=i % 2)
        for m in row[: 150 * i]:
            g.step(int(m))
        starts.append(g)
    rng = np.random.default_rng(5)
    keys = np.repeat(rng.integers(0, 16, size=(40, 80), dtype=np.uint8), 5, axis=1)
    which = np.arange(40) % len(starts)
    lengths = (np.arange(40) * 37) % 401
    kw = {"starts": which, "lengths": lengths, "states": True, "features": True}
    alone = continue_games(starts, keys, threads=1, lanes=1, **kw)
    for threads in (1, 2):
        got = continue_games(starts, keys, threads=threads, lanes=lanes, **kw)
        assert list(alone.status) == list(got.status)
        np.testing.assert_array_equal(alone.updates, got.updates)
        np.testing.assert_array_equal(_bits(alone.features), _bits(got.features))
        for a, b in zip(alone.games, got.games, strict=True):
            assert a.to_bytes() == b.to_bytes()


@pytest.mark.parametrize("bad", [0, 3, 32, -4])
def test_a_lane_width_not_compiled_is_refused(bad):
    s = _schedules()[:2, :10]
    with pytest.raises(ValueError, match="lanes must be one of"):
        rollout(s, 10, lanes=bad)
    with pytest.raises(ValueError, match="lanes must be one of"):
        continue_games([Game()], s, lanes=bad)


@pytest.mark.parametrize("bad", [True, 2.0, "4"])
def test_a_lane_width_that_is_no_integer_is_refused(bad):
    with pytest.raises(TypeError, match="lanes must be an integer"):
        rollout(_schedules()[:1, :10], 10, lanes=bad)


def test_lane_counters_count_the_games_each_lock_step_update_holds():
    from totter.game import LaneCounters, lane_counters

    keys = np.full((10, 300), 8, np.uint8)  # ten runs that stand for all 300 updates
    before = lane_counters()
    rollout(keys, 300, threads=1, lanes=8)
    got = lane_counters() - before
    # Eight lanes for 300 updates, then the last two runs narrowed to two lanes.
    assert got == LaneCounters(steps=600, games=3000, lanes=3000)
    assert got.games_per_step == 5.0 and got.occupancy == 1.0
    before = lane_counters()
    rollout(keys[:3], 300, threads=1, lanes=4)  # three runs in four lanes: one place idle
    got = lane_counters() - before
    assert got == LaneCounters(steps=300, games=900, lanes=1200)
    assert got.occupancy == 0.75
    assert np.isnan(LaneCounters().games_per_step)
