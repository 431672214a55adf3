"""Tests of the Python face of the engine (``totter.game``): spawn state, input
validation, determinism, looping, Game/rollout agreement and result dtypes.

Determinism golden hash: ``tests/golden/determinism.json`` holds the sha256 of the traces
of a fixed schedule set. It changes whenever physics changes; after an intended physics
change regenerate it with

    python tests/golden/regenerate.py

and commit the new file together with the change.
"""

from __future__ import annotations

import importlib.util
import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from totter.game import (
    DEFAULT_MAX_UPDATES,
    FIELDS,
    GAME_VERSION,
    MAX_UPDATES_LIMIT,
    PARTS,
    Game,
    PrefixCache,
    RolloutResult,
    rollout,
)

GOLDEN_DIR = Path(__file__).resolve().parent / "golden"
REFERENCE_DIR = Path(
    os.environ.get(
        "TOTTER_REFERENCE_DIR", Path(__file__).resolve().parents[2] / "shared" / "reference"
    )
)


def _load_regenerate():
    spec = importlib.util.spec_from_file_location("regenerate", GOLDEN_DIR / "regenerate.py")
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


regen = _load_regenerate()

#: The spawn (x, y, angle) of every part (the engine's layout, ``engine/src/qwop/layout.rs``).
SPAWN = {
    "torso": (2.5111726226000157, -1.8709517533957938, -1.2514497119301329),
    "head": (3.888130278719558, -5.621802929095265, 0.06448415835225099),
    "leftForearm": (5.830008603424893, -2.8733539631159584, -1.2049772618421237),
    "leftThigh": (2.5648987628203876, 1.648090668682522, -2.0177234426823394),
    "leftArm": (4.417861014480877, -2.806563606410589, 0.9040095895272826),
    "leftCalf": (3.12585731974087, 5.525511655361298, -1.5903971528225265),
    "leftFoot": (3.926921842806667, 8.08884032049622, 0.12027524643408766),
    "rightForearm": (0.4078206420797428, -1.0599953233084172, -1.7553358283857299),
    "rightArm": (1.1812303663272852, -3.5000256518601014, -0.5222217404634386),
    "rightCalf": (-0.07253905736790486, 5.347881871063159, -0.7588859967104447),
    "rightFoot": (-1.1254742643908706, 7.567193169625567, 0.5897605418219602),
    "rightThigh": (1.6120186135678773, 2.0615320561881516, 1.4849422964528027),
}


def _expected_spawn() -> np.ndarray:
    out = np.zeros((12, 6))
    for i, name in enumerate(PARTS):
        out[i, :3] = SPAWN[name]
    return out


def _rng_schedules(n: int, length: int, seed: int = 7) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.integers(0, 16, size=length).astype(np.uint8) for _ in range(n)]


# --- constants and spawn -------------------------------------------------------------


def test_constants():
    # The public order: torso, head, then each side's arm to foot, left first.
    limbs = ("Arm", "Forearm", "Thigh", "Calf", "Foot")
    public_order = ("torso", "head", *(side + limb for side in ("left", "right") for limb in limbs))
    assert public_order == PARTS
    assert FIELDS == ("x", "y", "angle", "vx", "vy", "omega")
    assert DEFAULT_MAX_UPDATES == 1350
    assert GAME_VERSION.startswith("QWOP-v")


def test_spawn_state_matches_spec_table():
    g = Game()
    b = g.bodies
    assert b.shape == (12, 6) and b.dtype == np.float64
    np.testing.assert_allclose(b, _expected_spawn(), rtol=0, atol=1e-12)
    assert np.all(b[:, 3:] == 0.0)
    assert g.updates == 0 and not g.fallen and not g.finished and not g.ended
    assert g.status == "running"


def test_rollout_trace_index_zero_is_spawn():
    r = rollout([np.array([8, 2], np.uint8), np.array([0], np.uint8)], 5, trace=True)
    for i in range(2):
        np.testing.assert_allclose(r.trace[i, 0], _expected_spawn(), rtol=0, atol=1e-12)
        assert np.all(r.trace[i, 0, :, 3:] == 0.0)


def test_reset_and_copy():
    g = Game()
    g.step(8, n=10)
    c = g.copy()
    after10 = g.bodies.copy()
    g.step(4, n=5)
    np.testing.assert_array_equal(c.bodies, after10)
    assert c.updates == 10 and g.updates == 15
    g.reset()
    np.testing.assert_array_equal(g.bodies, Game().bodies)
    assert g.updates == 0


# --- updates before the first click -----------------------------------------------------


def test_updates_before_the_click_only_build_up_the_head_torque():
    spawn, late = Game(), Game(pre_click_updates=3)
    np.testing.assert_array_equal(late.bodies, spawn.bodies)
    assert late.updates == 0 and late.game_seconds == 0.0
    # The head does not move before the click: each update adds the same torque.
    angle = spawn.bodies[PARTS.index("head"), 2]
    torque = 0.0
    for _ in range(3):
        torque += -4.0 * (angle + 0.2)
    assert late.head_torque == torque != spawn.head_torque
    late.step(0, n=1)
    spawn.step(0, n=1)
    assert not np.array_equal(late.bodies, spawn.bodies)


def test_a_late_click_is_kept_by_reset_copy_and_pickle():
    g = Game(pre_click_updates=7)
    g.step(8, n=20)
    c = g.copy()
    again = pickle.loads(pickle.dumps(g))
    assert c.pre_click_updates == again.pre_click_updates == 7
    np.testing.assert_array_equal(again.bodies, g.bodies)
    g.reset()
    np.testing.assert_array_equal(g.bodies, Game(pre_click_updates=7).bodies)
    assert g.head_torque == Game(pre_click_updates=7).head_torque and g.updates == 0
    assert Game.from_bytes(c.to_bytes(), pre_click_updates=7).pre_click_updates == 7


def test_rollout_pre_click_one_count_or_one_per_row_equals_stepping():
    rng = np.random.default_rng(3)
    rows = rng.integers(0, 16, size=(4, 90), dtype=np.uint8)
    counts = [0, 1, 5, 60]
    per_row = rollout(rows, 90, trace=True, pre_click_updates=counts)
    for i, n in enumerate(counts):
        g = Game(pre_click_updates=n)
        for u, mask in enumerate(rows[i]):
            if g.ended:
                break
            g.step(int(mask))
            np.testing.assert_array_equal(per_row.trace[i, u + 1], g.bodies)
        one = rollout(rows[i : i + 1], 90, pre_click_updates=n)
        assert one.updates[0] == per_row.updates[i] and one.distance[0] == per_row.distance[i]
    # A cache holds games clicked at once; late rows play without it, with the same result.
    cache = PrefixCache()
    for _ in range(2):
        cached = rollout(rows, 90, cache=cache, pre_click_updates=counts)
        np.testing.assert_array_equal(cached.updates, per_row.updates)
        np.testing.assert_array_equal(cached.distance, per_row.distance)


@pytest.mark.parametrize(
    ("value", "exc", "match"),
    [
        (-1, ValueError, "0.."),
        (300_001, ValueError, "0.."),
        (1.5, TypeError, "integer"),
        (True, TypeError, "integer"),
        ("3", TypeError, "integer"),
        ([1, 2, 3], ValueError, "one entry per schedule"),
        ([1, -2], ValueError, r"pre_click_updates\[1\]"),
    ],
)
def test_bad_pre_click_updates_are_refused(value, exc, match):
    rows = np.zeros((2, 5), np.uint8)
    with pytest.raises(exc, match=match):
        rollout(rows, 5, pre_click_updates=value)
    if not isinstance(value, list):
        with pytest.raises(exc, match=match):
            Game(pre_click_updates=value)


# --- bad input -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("schedules", "exc", "match"),
    [
        ([np.array([0, 16], np.uint8)], ValueError, "0-15"),
        ([np.array([0, 255], np.uint8)], ValueError, "0-15"),
        ([np.array([1, -1])], ValueError, "0-15"),
        ([np.array([1, 99], np.int64)], ValueError, "0-15"),
        (np.full((2, 3), 20, np.uint8), ValueError, "0-15"),
        ([np.array([1.0, 2.0])], TypeError, "dtype"),
        ([np.array([True, False])], TypeError, "dtype"),
        (np.zeros((2, 3), np.float32), TypeError, "dtype"),
        ([np.array(["a", "b"])], TypeError, "dtype"),
        (np.zeros((2, 3, 4), np.uint8), ValueError, "2-D"),
        (np.zeros(5, np.uint8), ValueError, "2-D"),
        ([np.zeros((2, 2), np.uint8)], ValueError, "1-D"),
        ([np.uint8(3)], ValueError, "1-D"),
        ([np.array([], np.uint8)], ValueError, "empty"),
        ([np.array([1], np.uint8), np.array([], np.uint8)], ValueError, "schedule 1 is empty"),
        (np.zeros((3, 0), np.uint8), ValueError, "empty"),
        ([], ValueError, "no schedules"),
        (np.zeros((0, 5), np.uint8), ValueError, "no schedules"),
        ("QWOP", TypeError, "schedules"),
        (None, TypeError, "schedules"),
        (42, TypeError, "schedules"),
    ],
)
def test_rollout_rejects_bad_schedules(schedules, exc, match):
    with pytest.raises(exc, match=match):
        rollout(schedules, 10)


@pytest.mark.parametrize(
    ("max_updates", "exc"),
    [(0, ValueError), (-5, ValueError), (MAX_UPDATES_LIMIT + 1, ValueError), (10**12, ValueError)],
)
def test_rollout_rejects_bad_max_updates(max_updates, exc):
    with pytest.raises(exc, match="max_updates"):
        rollout([np.array([1], np.uint8)], max_updates)


@pytest.mark.parametrize("max_updates", [1.5, "10", None, True])
def test_rollout_rejects_non_integer_max_updates(max_updates):
    with pytest.raises(TypeError, match="max_updates"):
        rollout([np.array([1], np.uint8)], max_updates)


@pytest.mark.parametrize(
    ("threads", "exc"),
    [(0, ValueError), (-1, ValueError), (10**6, ValueError), ("2", TypeError), (1.0, TypeError)],
)
def test_rollout_rejects_bad_threads(threads, exc):
    with pytest.raises(exc, match="threads"):
        rollout([np.array([1], np.uint8)], 10, threads=threads)


@pytest.mark.parametrize("flag", ["loop", "trace"])
@pytest.mark.parametrize("value", ["no", "", 0, 1, None, [False]])
def test_rollout_takes_only_a_bool_for_its_flags(flag, value):
    with pytest.raises(TypeError, match=f"{flag} must be True or False"):
        rollout([np.array([1], np.uint8)], 10, **{flag: value})


def test_rollout_takes_numpy_bools_for_its_flags():
    a = rollout([np.array([8, 1], np.uint8)], 40, loop=np.bool_(False), trace=np.bool_(True))
    b = rollout([np.array([8, 1], np.uint8)], 40, loop=False, trace=True)
    assert a.trace is not None and np.array_equal(a.trace, b.trace)


def test_rollout_refuses_a_trace_that_would_not_fit():
    # 2000 runs x 100001 states x 576 bytes = about 107 GiB: refused before any work.
    schedules = np.zeros((2000, 4), np.uint8)
    with pytest.raises(ValueError, match=r"needs [0-9.]+ GiB") as e:
        rollout(schedules, 100_000, trace=True)
    assert "107.3 GiB" in str(e.value)


def test_rollout_accepts_other_integer_dtypes_and_lists():
    a = rollout([np.array([8, 4, 2], np.int64)], 20)
    b = rollout(np.array([[8, 4, 2]], np.uint8), 20)
    c = rollout([[8, 4, 2]], 20)
    np.testing.assert_array_equal(a.distance, b.distance)
    np.testing.assert_array_equal(a.distance, c.distance)


@pytest.mark.parametrize(
    ("mask", "n", "exc", "match"),
    [
        (16, 1, ValueError, "0-15"),
        (-1, 1, ValueError, "0-15"),
        (1.0, 1, TypeError, "mask"),
        (True, 1, TypeError, "mask"),
        ("Q", 1, TypeError, "mask"),
        (1, -1, ValueError, "n must"),
        (1, MAX_UPDATES_LIMIT + 1, ValueError, "n must"),
        (1, 2.0, TypeError, "n must"),
    ],
)
def test_game_step_rejects_bad_input(mask, n, exc, match):
    g = Game()
    with pytest.raises(exc, match=match):
        g.step(mask, n)
    assert g.updates == 0


# --- results -----------------------------------------------------------------------------


def test_result_dtypes_and_shapes():
    s = _rng_schedules(5, 60)
    r = rollout(s, 120)
    assert isinstance(r, RolloutResult) and len(r) == 5
    assert r.status.shape == (5,) and r.status.dtype.kind == "U"
    assert set(r.status) <= {"fallen", "finished", "timeout"}
    assert r.updates.dtype == np.int32 and r.updates.shape == (5,)
    assert r.distance.dtype == np.float64 and r.distance.shape == (5,)
    assert r.game_seconds.dtype == np.float64 and r.game_seconds.shape == (5,)
    assert r.trace is None
    assert np.all((r.updates >= 1) & (r.updates <= 120))
    assert np.all(r.updates[r.status == "timeout"] == 120)
    t = rollout(s, 120, trace=True)
    assert t.trace.dtype == np.float64 and t.trace.shape == (5, 121, 12, 6)
    np.testing.assert_array_equal(t.updates, r.updates)
    for i in range(5):
        u = int(t.updates[i])
        assert np.all(np.isfinite(t.trace[i, : u + 1]))
        assert np.all(np.isnan(t.trace[i, u + 1 :]))


def test_hold_o_falls_and_a_schedule_of_nothing_times_out():
    r = rollout([np.array([2], np.uint8), np.array([0], np.uint8)], 200)
    assert list(r.status) == ["fallen", "timeout"]
    assert r.updates[0] < 200 and r.updates[1] == 200
    np.testing.assert_allclose(r.game_seconds[1], 200 / 30, rtol=1e-12)


def test_loop_equals_an_explicitly_repeated_schedule():
    base = _rng_schedules(3, 37, seed=11)
    n = 250
    looped = rollout(base, n, loop=True, trace=True)
    explicit = rollout([np.tile(s, -(-n // len(s)))[:n] for s in base], n, loop=False, trace=True)
    np.testing.assert_array_equal(looped.trace, explicit.trace)
    np.testing.assert_array_equal(looped.status, explicit.status)
    np.testing.assert_array_equal(looped.updates, explicit.updates)
    np.testing.assert_array_equal(looped.distance, explicit.distance)


def test_no_loop_holds_no_keys_after_the_schedule():
    base = np.array([8] * 20 + [4] * 10, np.uint8)
    a = rollout([base], 100, loop=False, trace=True)
    b = rollout([np.concatenate([base, np.zeros(70, np.uint8)])], 100, loop=False, trace=True)
    np.testing.assert_array_equal(a.trace, b.trace)


def test_game_step_sequence_equals_rollout_trace():
    sched = _rng_schedules(1, 150, seed=3)[0]
    r = rollout([sched], 150, trace=True)
    g = Game()
    end = int(r.updates[0])
    for k in range(end):
        g.step(int(sched[k]))
        np.testing.assert_array_equal(g.bodies, r.trace[0, k + 1], err_msg=f"update {k + 1}")
    assert g.updates == end
    assert g.distance == r.distance[0]
    assert g.game_seconds == r.game_seconds[0]
    expected = {"fallen": "fallen", "finished": "finished", "timeout": "running"}
    assert g.status == expected[str(r.status[0])]


def test_game_step_n_equals_single_steps():
    a, b = Game(), Game()
    a.step(9, n=25)
    for _ in range(25):
        b.step(9)
    np.testing.assert_array_equal(a.bodies, b.bodies)
    assert a.head_torque == b.head_torque


# --- determinism -------------------------------------------------------------------------


def _golden() -> dict:
    return json.loads((GOLDEN_DIR / "determinism.json").read_text())


def test_golden_schedules_rebuild_the_dev_hand_made_ones():
    dev = REFERENCE_DIR / "dev" / "dev.npz"
    if not dev.is_file():
        pytest.skip(f"shared reference set not found at {dev}")
    with np.load(dev) as d:
        names, masks = list(d["names"]), d["masks"]
    for i, (name, m) in enumerate(regen.hand_made_schedules(masks.shape[1]).items()):
        assert names[i] == name
        np.testing.assert_array_equal(m, masks[i], err_msg=name)


def test_determinism_across_threads_and_processes():
    """Same trace bits on 1 and 2 threads, in a fresh process, and as the golden hash.

    If physics changed on purpose, regenerate the golden with
    ``python tests/golden/regenerate.py`` and commit it.
    """
    h1 = regen.trace_hash(threads=1)
    h2 = regen.trace_hash(threads=2)
    assert h1 == h2, "trace differs between 1 and 2 threads"
    assert regen.trace_hash(threads=1) == h1, "trace differs between two runs"
    proc = subprocess.run(
        [sys.executable, str(GOLDEN_DIR / "regenerate.py"), "--print", "--threads", "2"],
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    )
    assert proc.stdout.strip() == h1, "trace differs in a fresh process"
    golden = _golden()
    assert h1 == golden["trace_sha256"], (
        "trace hash differs from tests/golden/determinism.json "
        f"(now {h1}, golden {golden['trace_sha256']}). If physics changed on purpose, "
        f"run `{golden['regenerate']}` and commit the new file; otherwise this is a "
        "determinism regression."
    )


def test_serialised_states_match_the_golden_hash():
    """``Game.to_bytes()`` along the golden schedules: same bytes as when the hash was made.

    Guards the serialised form (the search's stored states, Dask's payloads) as well as
    every bit of the state it holds (contacts, broad phase, joints, sleep).
    """
    golden = _golden()
    assert golden["state_every"] == regen.STATE_EVERY
    now = regen.state_bytes_hash()
    assert now == golden["state_bytes_sha256"], (
        f"to_bytes() hash differs from tests/golden/determinism.json (now {now}). If the "
        f"state or its layout changed on purpose, run `{golden['regenerate']}` and commit."
    )


def test_golden_file_documents_its_command():
    g = _golden()
    assert g["regenerate"] == "python tests/golden/regenerate.py"
    assert g["n_schedules"] == len(regen.schedules()) == 12
    assert g["max_updates"] == regen.MAX_UPDATES
