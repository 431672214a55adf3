import numpy as np

from totter.game import PARTS, Game, rollout


def test_parts_order():
    assert PARTS[0] == "torso" and PARTS[-1] == "rightFoot" and len(PARTS) == 12


def test_game_steps_and_falls_with_o():
    g = Game()
    b0 = g.bodies.copy()
    g.step(2, n=60)
    assert not np.array_equal(b0, g.bodies)
    assert g.fallen


def test_rollout_shapes():
    r = rollout([np.array([8, 8, 4, 4], dtype=np.uint8)], 30, trace=True)
    assert r.trace.shape == (1, 31, 12, 6)
