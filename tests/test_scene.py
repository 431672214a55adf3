"""The scene's copies of the engine's world hold: the joints join the parts they name."""

from __future__ import annotations

import numpy as np

from totter.game import PARTS, RUNNER_JOINTS, Game, rollout
from totter.render.look import joint_anchors


def _world(bodies: np.ndarray, part: str, local: tuple[float, float]) -> np.ndarray:
    x, y, a = bodies[PARTS.index(part), :3]
    c, s = np.cos(a), np.sin(a)
    return np.array([x + c * local[0] - s * local[1], y + s * local[0] + c * local[1]])


def test_every_joint_joins_its_two_parts_through_a_whole_run():
    # A run that kicks, falls and tumbles: every joint's point, carried by each of its two
    # parts, stays one point (a wrong part or anchor drifts apart by units).
    rng = np.random.default_rng(3)
    masks = np.repeat(rng.integers(0, 16, 40, dtype=np.uint8), 8)
    res = rollout([masks], masks.size, loop=False, trace=True)
    n = int(res.updates[0])
    trace = res.trace[0, : n + 1]
    anchors = joint_anchors()
    assert len(anchors) == len(RUNNER_JOINTS) == 11
    for name, part, parent, _ in RUNNER_JOINTS:
        local_part, local_parent = anchors[name]
        gaps = [
            np.linalg.norm(_world(b, part, local_part) - _world(b, parent, local_parent))
            for b in trace
        ]
        # The engine's joints are soft: they stretch a little in hard falls, never by
        # a part's size (the smallest half-extent is 0.55).
        assert np.median(gaps) < 0.02 and max(gaps) < 0.5, (name, np.median(gaps), max(gaps))
        # The check sees a wrong point: the one opposite through the centre is far off.
        wrong = (-local_part[0], -local_part[1])
        far = np.linalg.norm(_world(trace[0], part, wrong) - _world(trace[0], parent, local_parent))
        assert far > 0.5, name
    assert n > 30


def test_the_joints_sit_where_the_spawn_pose_puts_them():
    spawn = Game().bodies
    for name, part, parent, point in RUNNER_JOINTS:
        a, b = joint_anchors()[name]
        assert np.allclose(_world(spawn, part, a), point, atol=1e-9), name
        assert np.allclose(_world(spawn, parent, b), point, atol=1e-3), name


def test_the_scenes_copy_is_the_engines():
    """``totter.scene`` loads no engine, so it holds a copy: every number is the engine's."""
    from totter import _engine, scene
    from totter.units import KEY_BITS

    facts = {name: list(values) for name, values in _engine.SCENE}
    ppu = facts["pixels_per_unit"][0]
    assert ppu == scene.PIXELS_PER_UNIT
    assert [scene.SCREEN["width"], scene.SCREEN["height"]] == facts["screen_px"]
    assert facts["track_y"][0] == scene.TRACK_Y
    assert facts["track_half_extents"][1] == scene.TRACK_HALF_HEIGHT
    assert facts["track_segment_width"][0] * ppu == scene.SCREEN["width"]
    assert [scene.WALL[k] for k in ("x", "y", "hw", "hh")] == facts["wall"]
    assert [list(b) for b in scene.HURDLE_BOXES] == [facts["hurdle_base"], facts["hurdle_top"]]
    assert (
        facts["jump_line_px"][0],
        facts["finish_line_px"][0],
    ) == (scene.JUMP_LINE_PX, scene.FINISH_LINE_PX)
    assert (scene.JUMP_X, scene.FINISH_X) == (19780.0 / ppu, 20000.0 / ppu) == (989.0, 1000.0)
    assert facts["camera_lead"][0] == scene.CAMERA_LEAD
    assert [float(KEY_BITS[k]) for k in "QWOP"] == facts["key_bits"]
    # The game's own state at spawn: the hurdle where the scene says, to the bit.
    hurdle = Game().hurdle
    assert [(float(x), float(y)) for x, y in hurdle[:, :2]] == [b[:2] for b in scene.HURDLE_BOXES]


def test_the_pages_copies_are_the_engines():
    """The pages draw from ``/api/world``; what they must know before it (the keys, the
    canvas of the game's screen) is a copy, tied here to the engine's."""
    import re
    from pathlib import Path

    from totter import _engine

    facts = {name: list(values) for name, values in _engine.SCENE}
    static = Path(__file__).resolve().parents[1] / "python" / "totter" / "web" / "static"
    keys = dict(zip("QWOP", (int(b) for b in facts["key_bits"]), strict=True))
    for page in ("play.js", "qwop-layout.js"):
        text = (static / page).read_text(encoding="utf-8")
        found = re.search(r"const KEYS = \{([^}]*)\}", text)
        assert found, page
        pairs = dict(re.findall(r"Key([QWOP]): (\d+)", found.group(1)))
        assert {k: int(v) for k, v in pairs.items()} == keys, page
    width, height = (int(v) for v in facts["screen_px"])
    for page in ("play.html", "watch.html"):
        text = (static / page).read_text(encoding="utf-8")
        assert f'width="{width}" height="{height}"' in text, page
    assert f"let W = {width}, H = {height};" in (static / "qwop-layout.js").read_text()
