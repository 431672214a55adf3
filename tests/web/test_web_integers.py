"""Every integer a request carries goes through one parser: anything but ASCII digits in
range is HTTP 400 with the reason, never a 500 (``str.isdigit`` takes ``²`` and ``①``,
which ``int`` refuses; ``int`` takes signs, spaces and other scripts' digits)."""

from __future__ import annotations

import json
import urllib.parse
from pathlib import Path

import pytest
from tests.web.test_web_http import get

RUN = Path(__file__).parents[1] / "data" / "finishing-run.json"

#: Not a whole number of ASCII digits, each of them.
NOT_DIGITS = ["²", "①", "٣", "１２", "1²", "+5", "-5", " 5", "5 ", "5_0", "0x10", "1e3", "5.0",
              "\u00a05", "⁵", "Ⅻ", "𝟓", "∞", "nan"]  # fmt: skip


def _q(text: str) -> str:
    return urllib.parse.quote(text, safe="")


@pytest.mark.parametrize("text", [*NOT_DIGITS, "999999999999999999999999", "0"])
def test_max_updates_of_a_replay(server, text):
    for status, body, _ in (
        get(f"{server.url}/api/replay?id=file:shuffle.json&max_updates={_q(text)}"),
        get(f"{server.url}/api/replay?max_updates={_q(text)}", RUN.read_bytes()),
    ):
        assert status == 400, body
        assert "max_updates must be a whole number in 1..18000" in json.loads(body)["error"]


@pytest.mark.parametrize("text", [*NOT_DIGITS, "60001", "99999999999999999999"])
def test_load_of_a_layout_session(server, text):
    status, body, _ = get(f"{server.url}/api/layout?load={_q(text)}", b"")
    assert status == 400, body
    assert "load must be a whole number in 0..60000" in json.loads(body)["error"]


@pytest.mark.parametrize("text", [*NOT_DIGITS, "", "99999999999999999999"])
def test_trial_id_of_a_replay(server, text):
    status, body, _ = get(f"{server.url}/api/replay?id=trial:{_q(text)}")
    assert status == 400, body
    assert "trial id" in json.loads(body)["error"]


def test_good_integers_still_pass(server):
    status, body, _ = get(f"{server.url}/api/replay?id=file:shuffle.json&max_updates=30")
    assert status == 200 and json.loads(body)["outcome"]["updates"] <= 30
    assert get(f"{server.url}/api/layout?load=0", b"")[0] == 200
    assert get(f"{server.url}/api/layout?load=", b"")[0] == 200  # empty: not given
    assert get(f"{server.url}/api/replay?id=trial:1")[0] == 404  # no store


@pytest.mark.parametrize("value", [400_000, 1e12, 10**7, "45"])
def test_a_gait_files_bad_max_updates_is_400(server, value):
    obj = json.loads(RUN.read_text())
    obj["max_updates"] = value
    status, body, _ = get(f"{server.url}/api/replay", json.dumps(obj).encode())
    assert status == 400, body
    assert "field max_updates" in json.loads(body)["error"]
