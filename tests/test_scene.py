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
