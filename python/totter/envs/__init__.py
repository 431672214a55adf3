"""Gymnasium environments on the native QWOP engine (needs the ``gym`` extra).

Importing this package registers ``totter/QWOP-v1``::

    import gymnasium
    import totter.envs  # registers the environment

    env = gymnasium.make("totter/QWOP-v1", frame_skip=2, reward="velocity")
    envs = gymnasium.make_vec("totter/QWOP-v1", num_envs=64,
                              vectorization_mode="vector_entry_point")

:class:`QWOPEnv` is the single environment and :class:`QWOPVectorEnv` the vector form (one
native, threaded call steps every game). :mod:`totter.envs.observation` documents the
observation, which the native feedback controllers (:mod:`totter.gaits.controller`) share.
"""

from __future__ import annotations

from totter.envs.observation import (
    ACTION_SETS,
    EFFECT_MASKS,
    KEY_MASKS,
    OBS_CLIP,
    OBS_DIM,
    OBSERVATION_NAMES,
    effective_mask,
    observe,
)
from totter.envs.qwop import REWARDS, EnvOptions, QWOPEnv
from totter.envs.vector import QWOPVectorEnv
from totter.game import GAME_VERSION

#: The registered environment id: its version is the game's (``totter/QWOP-v1``).
ENV_ID = f"totter/{GAME_VERSION}"


def register() -> None:
    """Register ``totter/QWOP-v1`` with Gymnasium (done on import; safe to repeat)."""
    import gymnasium

    if ENV_ID not in gymnasium.registry:
        gymnasium.register(
            id=ENV_ID,
            entry_point="totter.envs.qwop:QWOPEnv",
            vector_entry_point="totter.envs.vector:QWOPVectorEnv",
        )


register()

__all__ = [
    "ACTION_SETS",
    "EFFECT_MASKS",
    "ENV_ID",
    "KEY_MASKS",
    "OBSERVATION_NAMES",
    "OBS_CLIP",
    "OBS_DIM",
    "REWARDS",
    "EnvOptions",
    "QWOPEnv",
    "QWOPVectorEnv",
    "effective_mask",
    "observe",
    "register",
]
