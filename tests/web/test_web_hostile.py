"""Odd files and idle sockets against ``totter serve``: the listing lists what it can and
names what it cannot, replays refuse non-numbers with a 400, idle play sessions are
closed, and one address cannot take every session."""

from __future__ import annotations

import contextlib
import json
import os
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest
from tests.web.conftest import request_json, stop_process, write_gait

from totter.web.server import ServerThread

_request = request_json


@pytest.fixture(scope="module")
def odd_server(tmp_path_factory):
    d = tmp_path_factory.mktemp("odd")
    write_gait(d / "good.json", "keystroke", ["Q", "O"], fitness=1.5)
    with open(os.path.join(os.fsencode(d), b"caf\xe9.json"), "w") as f:  # Latin-1, not UTF-8
        f.write((d / "good.json").read_text())
    obj = json.loads((d / "good.json").read_text())
    (d / "nan.json").write_text(json.dumps(dict(obj, fitness=float("nan"))))
    (d / "inf.json").write_text(json.dumps(dict(obj, distance=float("inf"))))
    srv = ServerThread(gaits=d).start()
    yield srv
    srv.stop()


def test_the_listing_lists_every_file_and_names_what_is_wrong(odd_server):
    status, body = _request(odd_server.url + "/api/gaits")
    assert status == 200, body
    by_name = {g["name"]: g for g in body["gaits"]}
    assert by_name["good.json"]["fitness"] == 1.5 and "error" not in by_name["good.json"]
    odd = by_name["caf\ufffd.json"]
    assert "not UTF-8" in odd["error"]
    assert "fitness is nan" in by_name["nan.json"]["error"]
    assert "fitness" not in by_name["nan.json"]
    assert "distance is inf" in by_name["inf.json"]["error"]
    # A file with a non-finite score still replays (the score is not needed); the
    # file whose name is not UTF-8 cannot be asked for.
    for name in ("good.json", "nan.json", "inf.json"):
        status, replay = _request(odd_server.url + f"/api/replay?id=file:{name}")
        assert status == 200, (name, replay)
        assert replay["stored"].get("fitness", 1.5) in (1.5, None)


@pytest.mark.parametrize(
    ("number", "reason"),
    [("NaN", "NaN is not a number"), ("Infinity", "Infinity"), ("-1e400", "too large")],
)
def test_a_replay_of_a_non_number_is_a_400_with_the_reason(odd_server, number, reason):
    body = f'{{"representation": "keystroke", "genome": ["Q", {number}], "schedule": [8]}}'
    status, answer = _request(odd_server.url + "/api/replay", body.encode())
    assert status == 400, answer
    assert reason in answer["error"]


def test_a_replayed_genome_with_a_non_finite_number_is_sent_as_null(odd_server, tmp_path):
    from totter.web.replay import GaitData, compute_replay, gait_from_json

    gait = gait_from_json({"schedule": [8, 8, 2], "genome": [1.0, float("nan")]}, "x")
    assert isinstance(gait, GaitData)
    assert compute_replay(gait, 30)["genome"] == [1.0, None]


def _ws(host: str, port: int, source: str = "127.0.0.1"):
    """A play connection to ``host:port`` from the loopback address ``source``."""
    from websockets.sync.client import connect

    sock = socket.create_connection((host, port), timeout=10, source_address=(source, 0))
    return connect(f"ws://{host}:{port}/ws/play", sock=sock, open_timeout=10)


def _closed(ws, timeout: float) -> tuple[int, str]:
    """The close code and reason ``ws`` receives within ``timeout`` seconds."""
    from websockets.exceptions import ConnectionClosed

    end = time.monotonic() + timeout
    with pytest.raises(ConnectionClosed) as info:
        while time.monotonic() < end:
            ws.recv(timeout=max(0.01, end - time.monotonic()))
    assert info.value.rcvd is not None, "closed without a close frame"
    return info.value.rcvd.code, info.value.rcvd.reason


def test_idle_sockets_cannot_lock_players_out():
    pytest.importorskip("websockets")
    with contextlib.ExitStack() as stack:
        srv = stack.enter_context(ServerThread(idle_seconds=1.5, sessions_per_address=3))
        idle = [stack.enter_context(_ws(srv.host, srv.port)) for _ in range(3)]
        for ws in idle:
            assert json.loads(ws.recv(timeout=10))["type"] == "hello"
        # A fourth from the same address is refused; another address still gets in.
        extra = stack.enter_context(_ws(srv.host, srv.port))
        code, reason = _closed(extra, 5)
        assert code == 1013 and "from your address" in reason
        player = stack.enter_context(_ws(srv.host, srv.port, source="127.0.0.2"))
        assert json.loads(player.recv(timeout=10))["type"] == "hello"
        # Sessions that send nothing are closed after the idle time; one that plays stays.
        for _ in range(8):
            player.send(json.dumps({"type": "keys", "mask": 8}))
            time.sleep(0.3)
        for ws in idle:
            code, reason = _closed(ws, 5)
            assert code == 1001 and "idle for 1.5 s" in reason
        assert len(srv.app.state.sessions) == 1
        player.send(json.dumps({"type": "keys", "mask": 0}))
        assert srv.app.state.addresses == {"127.0.0.2": 1}
        # The closed sessions' places are free again.
        again = stack.enter_context(_ws(srv.host, srv.port))
        assert json.loads(again.recv(timeout=10))["type"] == "hello"


def test_totter_serve_applies_its_session_limits():
    pytest.importorskip("websockets")
    from tests.web.test_web_cli import free_port, serve_command

    port = free_port()
    cmd = [*serve_command(), "--port", str(port), "--idle-timeout", "1", "--sessions-per-address"]
    proc = subprocess.Popen(
        [*cmd, "1"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                first = _ws("127.0.0.1", port)
                break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    pytest.fail(f"totter serve did not start: {proc.stdout.read()}")
                time.sleep(0.1)
        with first:
            assert json.loads(first.recv(timeout=10))["type"] == "hello"
            with _ws("127.0.0.1", port) as second:
                assert _closed(second, 5)[0] == 1013
            code, reason = _closed(first, 5)
            assert code == 1001 and "idle for 1 s" in reason
    finally:
        stop_process(proc)


def test_the_limits_are_documented():
    from totter.cli import serve as cli
    from totter.web.app import IDLE_SECONDS, MAX_SESSIONS_PER_ADDRESS

    assert cli.DEFAULT_IDLE_SECONDS == IDLE_SECONDS
    assert cli.DEFAULT_SESSIONS_PER_ADDRESS == MAX_SESSIONS_PER_ADDRESS
    doc = (Path(__file__).resolve().parents[2] / "docs" / "web.md").read_text()
    assert f"{IDLE_SECONDS:g} s (`--idle-timeout" in doc
    assert f"at most {MAX_SESSIONS_PER_ADDRESS} per address (`--sessions-per-address" in doc
    res = subprocess.run(
        [sys.executable, "-m", "totter.cli", "serve", "--help"],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
        env={**os.environ, "COLUMNS": "200", "NO_COLOR": "1", "TERM": "dumb"},
    )
    assert res.returncode == 0, res.stderr
    assert "--idle-timeout" in res.stdout and "--sessions-per-address" in res.stdout


def test_serve_on_ipv6_prints_a_url_in_brackets():
    from tests.web.test_web_cli import serve_command

    with socket.socket(socket.AF_INET6) as s:
        try:
            s.bind(("::1", 0))
        except OSError:
            pytest.skip("no IPv6 loopback")
        port = s.getsockname()[1]
    cmd = [*serve_command(), "--host", "::1", "--port", str(port)]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stderr.readline()  # human text, as every command's, is on stderr
        assert f"http://[::1]:{port}/" in line, line
        url = line.split()[1]
        deadline = time.monotonic() + 30
        while True:
            try:
                with urllib.request.urlopen(url + "api/world", timeout=2) as r:
                    assert r.status == 200
                break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    pytest.fail(f"totter serve did not start: {proc.stderr.read()}")
                time.sleep(0.1)
    finally:
        stop_process(proc)
