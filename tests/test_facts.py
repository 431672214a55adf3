"""The facts about the game are read through ``totter.game``: the engine's from the engine,
the clock's from ``totter.units`` and the scene's drawing numbers from ``totter.scene``
(``tests/test_scene.py`` ties those to the engine's world)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from totter import _engine, game, scene, units
from totter.envs.observation import EFFECT_MASKS, effective_mask
from totter.fitness import finish_time_fitness
from totter.ga.config import GAConfig
from totter.gaits import KEY_BITS
from totter.gaits.controller import DEFAULT_HORIZON


def test_game_exports_the_engine_free_facts_as_they_are():
    for module in (units, scene):
        for name in dir(module):
            if name.isupper():
                assert getattr(game, name) is getattr(module, name), name
    assert (game.UPDATES_PER_SECOND, game.DEFAULT_MAX_UPDATES) == (30, 1350)
    assert game.SEEDING_MAX_UPDATES == 600 == GAConfig().seeding_max_updates
    assert DEFAULT_HORIZON == game.DEFAULT_MAX_UPDATES
    assert KEY_BITS is game.KEY_BITS == {"Q": 8, "W": 4, "O": 2, "P": 1}


def test_the_scene_is_where_the_engine_builds_the_world():
    assert game.TRACK_TOP_Y == 9.14275  # the track boxes' top: 10.74275 - 1.6
    assert game.FINISH_X == 1000.0 == game.TRACK_LENGTH_M * game.UNITS_PER_METRE
    assert game.HURDLE_X == 500.0
    # The finish-time fitness's track is the same 100 m.
    assert finish_time_fitness(100.0, 60.0) > 100.0 > finish_time_fitness(99.9, 60.0)


def test_key_priority_comes_from_the_engine():
    engine = np.array(list(_engine.EFFECTIVE_MASKS), np.uint8)
    assert [effective_mask(m) for m in range(16)] == engine.tolist()
    assert EFFECT_MASKS == tuple(game.KEY_EFFECTS.tolist()) == (0, 1, 2, 4, 5, 6, 8, 9, 10)
    # Q beats W and O beats P.
    assert effective_mask(8 | 4) == 8 and effective_mask(2 | 1) == 2


def test_outcome_codes_decode_as_the_engine_numbers_them():
    masks = np.array([[2] * 100, [0] * 100], np.uint8)  # hold O: falls; no keys: stands
    r = game.rollout(masks, 100)
    assert r.status.tolist() == ["fallen", "timeout"]
    assert game.RUN_STATUS.tolist() == ["fallen", "finished", "timeout"]
    c = game.continue_games([game.Game()], masks[:, :60])
    assert c.status.tolist() == ["fallen", "running"]
    assert game.GAME_STATUS.tolist() == ["running", "fallen", "finished"]


def test_the_engine_free_layers_load_no_engine():
    code = (
        "import sys, totter.units, totter.scene, totter.gaits, totter.fitness, totter.ga\n"
        "assert 'totter._engine' not in sys.modules and 'totter.game' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_game_version_is_written_once():
    """Only the engine writes the version (docs/architecture.md, a change of the game):
    no string in the Python package but a docstring names one."""
    import ast
    from pathlib import Path

    import totter.envs

    assert game.GAME_VERSION is _engine.GAME_VERSION
    assert f"totter/{game.GAME_VERSION}" == totter.envs.ENV_ID
    root = Path(game.__file__).parent
    named = []
    for path in root.rglob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        docstrings = {
            id(node.body[0].value)
            for node in ast.walk(tree)
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and node.body
            and isinstance(node.body[0], ast.Expr)
        }
        named += [
            f"{path.name}:{node.lineno}"
            for node in ast.walk(tree)
            if isinstance(node, ast.Constant)
            and isinstance(node.value, str)
            and game.GAME_VERSION in node.value
            and id(node) not in docstrings
        ]
    assert not named, named
