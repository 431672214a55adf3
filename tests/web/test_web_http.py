"""The web app over real HTTP: pages, API, replays, and no files outside the static folder."""

from __future__ import annotations

import json
import socket
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from totter.game import PART_HALF_EXTENTS, PARTS, rollout
from totter.web.replay import load_gait_file


def get(url: str, data: bytes | None = None) -> tuple[int, bytes, dict]:
    req = urllib.request.Request(url, data=data, method="POST" if data is not None else "GET")
    try:
        with urllib.request.urlopen(req, timeout=20) as r:
            return r.status, r.read(), dict(r.headers)
    except urllib.error.HTTPError as e:
        return e.code, e.read(), dict(e.headers)


def raw_get(server, target: str, host: str = "127.0.0.1") -> tuple[int, bytes]:
    """A request line sent as is (no client-side path normalisation)."""
    with socket.create_connection((server.host, server.port), timeout=10) as s:
        s.sendall(f"GET {target} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n".encode())
        data = b""
        while chunk := s.recv(65536):
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    return int(head.split()[1]), body


@pytest.mark.parametrize("path", ["/", "/play", "/watch"])
def test_pages(server, path):
    status, body, headers = get(server.url + path)
    assert status == 200 and headers["content-type"].startswith("text/html")
    assert b"<canvas" in body or b"gaits" in body


def test_static_files(server):
    for name in ("draw.js", "play.js", "watch.js", "index.js", "style.css"):
        status, body, _ = get(f"{server.url}/static/{name}")
        assert status == 200 and body


def test_world_matches_the_engine(server):
    status, body, _ = get(server.url + "/api/world")
    assert status == 200
    world = json.loads(body)
    assert [p["name"] for p in world["parts"]] == list(PARTS)
    assert {p["name"]: (p["hw"], p["hh"]) for p in world["parts"]} == PART_HALF_EXTENTS
    assert world["hurdle_x"] == 500 and world["finish_x"] == 1000 and world["scale"] == 20
    assert world["ground_top"] == 9.14275 and world["start_x"] == 4.5
    assert world["hurdle"] == [{"hw": 1.675, "hh": 0.3}, {"hw": 0.5375, "hh": 3.65}]


def test_world_serves_the_look_the_pictures_use(server):
    # One set of drawing rules: the page draws what totter.render.look says, as the
    # pictures and videos do.
    from totter.render import look

    world = json.loads(get(server.url + "/api/world")[1])
    assert world["look"] == json.loads(json.dumps(look.describe()))
    assert {s["part"] for s in world["look"]["runner"]} == set(range(len(PARTS)))


def test_the_page_takes_its_colours_from_the_look():
    # draw.js names no colour of its own but the game-over panel's (which the browser
    # interface samples): every other colour and size comes from the served look.
    import re
    from pathlib import Path

    import totter.web

    js = (Path(totter.web.__file__).parent / "static" / "draw.js").read_text()
    code = "\n".join(line.split("//")[0] for line in js.splitlines())
    assert re.findall(r"#[0-9a-fA-F]{3,8}\b", code) == []
    assert re.findall(r"rgba?\(", code) == ["rgb("]  # PANEL, from PANEL_RGB
    for key in ("look.runner", "look.hurdle", "look.colours", "look.layout", "look.keys"):
        assert key in code, key


def test_gait_listing(server):
    body = json.loads(get(server.url + "/api/gaits")[1])
    names = {g["name"]: g for g in body["gaits"]}
    assert set(names) == {"fall_o.json", "shuffle.json", "broken.json"}
    assert "error" in names["broken.json"]
    assert (
        names["fall_o.json"]["fitness"] == 0.5 and names["fall_o.json"]["id"] == "file:fall_o.json"
    )
    assert body["store"] is None


def test_replay_matches_a_direct_rollout(server, gait_dir):
    body = json.loads(get(server.url + "/api/replay?id=file:shuffle.json")[1])
    gait = load_gait_file(gait_dir / "shuffle.json")
    r = rollout([gait.unrolled(1350)], 1350, loop=False, trace=True)
    o = body["outcome"]
    assert o["status"] == r.status[0] and o["updates"] == r.updates[0]
    assert o["distance"] == r.distance[0] and o["game_seconds"] == r.game_seconds[0]
    frames = np.asarray(body["frames"])
    assert frames.shape == (o["updates"] + 1, 12, 3)
    assert np.allclose(frames, r.trace[0, : o["updates"] + 1, :, :3], atol=1e-4)
    assert len(body["hurdle"]) == len(body["camera"]) == len(body["distance"]) == len(frames)
    assert body["distance"][-1] == o["distance"]
    assert body["fitness"] is None or "paper" in body["fitness"]


def test_replay_upload_and_its_errors(server, gait_dir):
    data = (gait_dir / "fall_o.json").read_bytes()
    status, body, _ = get(server.url + "/api/replay?name=mine.json", data)
    assert status == 200 and json.loads(body)["outcome"]["status"] == "fallen"
    assert get(server.url + "/api/replay", b"{nope")[0] == 400
    assert get(server.url + "/api/replay", b'{"schedule": [1, 2, 99]}')[0] == 400
    assert get(server.url + "/api/replay", b'{"schedule": []}')[0] == 400
    assert get(server.url + "/api/replay", b" " * (3 * 1024 * 1024))[0] == 413
    assert get(server.url + "/api/replay?max_updates=-5", data)[0] == 400
    assert get(server.url + "/api/replay?max_updates=999999", data)[0] == 400
    assert get(server.url + "/api/replay?id=file:broken.json")[0] == 400


@pytest.mark.parametrize(
    "ident",
    [
        "file:../secret.json",
        "file:..%2Fsecret.json",
        "file:/etc/passwd",
        "file:",
        "file:.",
        "file:gaits/../secret.json",
        "trial:1",
        "trial:../../x",
        "nothing",
    ],
)
def test_replay_ids_never_reach_outside_the_gait_folder(server, ident):
    status, body, _ = get(f"{server.url}/api/replay?id={ident}")
    assert status in (400, 404)
    assert b"outside the gait folder" not in body and b"root:" not in body


@pytest.mark.parametrize(
    "target",
    [
        "/static/../app.py",
        "/static/../../game.py",
        "/static/..%2fapp.py",
        "/static/..%2F..%2Fgame.py",
        "/static/%2e%2e/app.py",
        "/static/%2e%2e%2f%2e%2e%2fgame.py",
        "/static/..%5capp.py",
        "/static/....//app.py",
        "/static//etc/passwd",
        "/static/%2fetc%2fpasswd",
        "/static/..%252fapp.py",
        "/static/%c0%ae%c0%ae/app.py",
        "/static/draw.js/../../app.py",
        "/static/./../server.py",
        "/../../../../etc/passwd",
        "/static/../../../../../../etc/passwd",
    ],
)
def test_no_path_traversal(server, target):
    status, body = raw_get(server, target)
    assert status in (400, 404), (target, status)
    assert b"import" not in body and b"root:" not in body


def test_static_folder_holds_only_page_files():
    static = Path(__file__).parents[2] / "python" / "totter" / "web" / "static"
    assert static.is_dir()
    assert {p.suffix for p in static.iterdir()} <= {".html", ".js", ".css"}


def test_other_host_names_are_refused(server):
    assert raw_get(server, "/api/world")[0] == 200
    assert raw_get(server, "/api/world", host="localhost:1234")[0] == 200
    assert raw_get(server, "/api/world", host="evil.example")[0] == 400
