"""Play-session logic without a server: message checks, rate limits, the 30 Hz stepping."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest

from totter.game import Game, rollout
from totter.web.session import (
    AFTER_FALL_UPDATES,
    MAX_MESSAGE_CHARS,
    MessageError,
    PlaySession,
    parse_message,
)


def test_parse_accepts_the_three_messages():
    assert parse_message('{"type": "keys", "mask": 10}') == {"type": "keys", "mask": 10}
    assert parse_message('{"type": "start"}') == {"type": "start"}
    assert parse_message('{"type": "reset", "extra": [1, 2]}') == {"type": "reset"}


@pytest.mark.parametrize(
    "raw",
    [
        "",
        "{",
        "not json",
        "[]",
        "null",
        "42",
        '"keys"',
        '{"type": 5}',
        '{"type": "explode"}',
        '{"mask": 3}',
        '{"type": "keys"}',
        '{"type": "keys", "mask": "8"}',
        '{"type": "keys", "mask": true}',
        '{"type": "keys", "mask": 2.0}',
        '{"type": "keys", "mask": 16}',
        '{"type": "keys", "mask": -1}',
        '{"type": "keys", "mask": 1e400}',
        '{"type": "keys", "mask": NaN}',
        '{"type": "keys", "mask": [1]}',
        '{"type": "keys", "mask": 99999999999999999999999}',
        "[" * 3000 + "]" * 3000,
        '{"type": "keys", "mask": ' + "9" * 4000 + "}",
        "x" * (MAX_MESSAGE_CHARS + 1),
        b'{"type": "start"}',
        None,
        12,
    ],
)
def test_parse_rejects_bad_messages(raw):
    with pytest.raises(MessageError):
        parse_message(raw)


def test_session_waits_for_the_click_then_steps():
    s = PlaySession()
    s.tick(5)
    assert s.game.updates == 0 and s.applied == []
    assert s.handle(json.dumps({"type": "keys", "mask": 8})) is None
    assert s.handle('{"type": "start"}') is None
    s.tick(3)
    assert s.game.updates == 3 and s.applied == [8, 8, 8]


def test_session_state_is_the_rollout_of_its_keys():
    s = PlaySession()
    s.handle('{"type": "start"}')
    for mask in (8, 8, 4, 0, 2, 1, 9):
        s.handle(json.dumps({"type": "keys", "mask": mask}))
        s.tick(4)
    r = rollout([np.array(s.applied, np.uint8)], len(s.applied), loop=False, trace=True)
    assert np.array_equal(r.trace[0, -1], s.game.bodies)


def test_catch_up_is_capped():
    s = PlaySession()
    s.handle('{"type": "start"}')
    s.tick(1000)
    assert s.game.updates == 8


def test_fall_is_recorded_and_physics_rests_later():
    s = PlaySession()
    s.handle('{"type": "start"}')
    s.handle('{"type": "keys", "mask": 2}')
    for _ in range(20):
        s.tick(8)
    assert [e.kind for e in s.events] == ["fallen"]
    ev = s.events[0]
    g = Game()
    g.step(2, n=ev.updates)
    assert g.fallen and g.distance == ev.distance
    frame = s.frame()
    assert frame["s"] == "fallen" and frame["end"]["d"] == ev.distance
    for _ in range(AFTER_FALL_UPDATES // 8 + 2):
        s.tick(8)
    assert s.game.updates == ev.updates + AFTER_FALL_UPDATES
    assert not s.stepping


def test_reset_goes_back_to_spawn_and_keeps_running():
    s = PlaySession()
    s.handle('{"type": "start"}')
    s.handle('{"type": "keys", "mask": 2}')
    s.tick(8)
    s.handle('{"type": "reset"}')
    assert s.game.updates == 0 and s.applied == [] and s.end is None
    assert np.array_equal(s.game.bodies, Game().bodies)
    s.tick(1)
    assert s.game.updates == 1


def test_flood_is_rate_limited_and_errors_are_few():
    s = PlaySession()
    now = time.monotonic()
    errors = [s.handle('{"type": "keys", "mask": 1}', now=now) for _ in range(2000)]
    assert s.accepted <= 260 and s.rejected >= 1700
    assert sum(e is not None for e in errors) <= 3
    later = [s.handle("garbage", now=now + 10) for _ in range(5)]
    assert later[0] is not None  # errors are reported again after a pause


def test_frame_only_when_changed():
    s = PlaySession()
    assert s.frame()["u"] == 0
    assert s.frame() is None
    s.handle('{"type": "start"}')
    s.tick(1)
    f = s.frame()
    assert f["u"] == 1 and len(f["b"]) == 12 and len(f["b"][0]) == 3 and f["started"]
