"""``totter/QWOP-v1``: QWOP on the native engine as a Gymnasium environment.

One step holds the chosen keys for ``frame_skip`` game updates (stopping early if the game
ends). Episodes start from the game's spawn state, which is deterministic; ``reset(seed=...)``
only seeds :attr:`np_random` (and the action space), so two runs with the same actions give
the same observations bit for bit.

Rewards (option ``reward``), with ``dt = frame_skip / 30`` game seconds per step:

- ``"velocity"`` (default): forward progress per game second, ``(torso_x' - torso_x) / 10 /
  dt`` metres per game second. A return times ``dt`` is the distance the torso travelled.
- ``"progress"``: forward progress in metres per step, ``(torso_x' - torso_x) / 10``; the
  return is the distance travelled.
- ``"score"``: change of the game's displayed score (metres, 0.1 m steps; it freezes where
  the runner fell and at the finish).

``fall_penalty`` (default 0) is subtracted on the step the runner falls. Episodes are
*terminated* when the game ends (fall or finish) and *truncated* at ``max_game_seconds``
(default 45, the paper's limit): the last step is shortened so no episode runs past it.

Example:
    >>> import gymnasium, totter.envs
    >>> env = gymnasium.make("totter/QWOP-v1", frame_skip=2)
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, obs.dtype
    ((85,), dtype('float32'))
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from totter.envs.observation import ACTION_SETS, OBS_CLIP, OBS_DIM, observe
from totter.errors import InputError
from totter.game import UPDATES_PER_SECOND, Game

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - depends on the environment
    raise ImportError(
        "totter.envs needs Gymnasium: pip install 'totter[gym]' (or pip install gymnasium)"
    ) from exc

#: Reward modes.
REWARDS: tuple[str, ...] = ("velocity", "progress", "score")
#: Longest allowed episode, in game seconds (about 2.6 game hours).
MAX_GAME_SECONDS_LIMIT = 10_000.0
#: Smallest and largest rendered frame side, in pixels.
RENDER_SIDE_RANGE = (16, 4096)


def set_rendering(env: Any, render_mode: str | None, render_size: object) -> None:
    """Check and set an environment's ``render_mode``, ``render_size`` and ``metadata``.

    ``env`` has its ``options`` already (the frame rate follows its frame skip).

    Raises:
        InputError: For a render mode or size it does not have.
    """
    if render_mode is not None and render_mode not in type(env).metadata["render_modes"]:
        raise InputError(f"unknown render_mode {render_mode!r} (valid: 'rgb_array' or None)")
    env.render_mode = render_mode
    env.render_size = check_render_size(render_size)
    env.metadata = {
        **type(env).metadata,
        "render_fps": UPDATES_PER_SECOND / env.options.frame_skip,
    }


def check_render_size(size: object) -> tuple[int, int]:
    """``size`` as a (width, height) pair of ints within :data:`RENDER_SIDE_RANGE`.

    Raises:
        ValueError: For anything else (checked when the environment is made, not at the
            first ``render()``).
    """
    low, high = RENDER_SIDE_RANGE
    try:
        width, height = size  # type: ignore[misc]
    except (TypeError, ValueError):
        raise InputError(f"render_size must be a (width, height) pair, got {size!r}") from None
    for side in (width, height):
        if isinstance(side, bool) or not isinstance(side, (int, np.integer)):
            raise InputError(f"render_size must hold two integers, got {size!r}")
        if not low <= side <= high:
            raise InputError(
                f"render_size sides must be in {low}..{high} pixels, got {tuple(size)!r}"  # type: ignore[arg-type]
            )
    return int(width), int(height)


@dataclass(frozen=True)
class EnvOptions:
    """The options shared by the single and the vector environment (validated).

    Attributes:
        frame_skip: Game updates per step (1 = one decision per game tick).
        max_game_seconds: Truncate episodes at this game time.
        reward: One of :data:`REWARDS`.
        fall_penalty: Subtracted from the reward of the step the runner falls.
        action_set: ``"keys"`` (``Discrete(16)``: the action is the key mask Q=8, W=4,
            O=2, P=1) or ``"effects"`` (``Discrete(9)``: the distinct effects, see
            :data:`~totter.envs.observation.EFFECT_MASKS`).
        clock_period: Period of the observation's clock, in game seconds.
    """

    frame_skip: int = 1
    max_game_seconds: float = 45.0
    reward: str = "velocity"
    fall_penalty: float = 0.0
    action_set: str = "keys"
    clock_period: float = 1.0

    def __post_init__(self) -> None:
        fs = self.frame_skip
        if isinstance(fs, bool) or not isinstance(fs, (int, np.integer)) or not 1 <= fs <= 1000:
            raise InputError(f"frame_skip must be an integer in 1..1000, got {fs!r}")
        object.__setattr__(self, "frame_skip", int(fs))
        for name, low in (("max_game_seconds", 0.0), ("clock_period", 0.0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise InputError(f"{name} must be a finite number, got {v!r}")
            if not v > low:
                raise InputError(f"{name} must be positive, got {v!r}")
        if self.max_game_seconds > MAX_GAME_SECONDS_LIMIT:
            raise InputError(
                f"max_game_seconds must be at most {MAX_GAME_SECONDS_LIMIT:g}, "
                f"got {self.max_game_seconds!r}"
            )
        if self.reward not in REWARDS:
            raise InputError(f"unknown reward {self.reward!r} (valid: {', '.join(REWARDS)})")
        fp = self.fall_penalty
        if isinstance(fp, bool) or not isinstance(fp, (int, float)) or not math.isfinite(fp):
            raise InputError(f"fall_penalty must be a finite number, got {fp!r}")
        if self.action_set not in ACTION_SETS:
            raise InputError(
                f"unknown action_set {self.action_set!r} (valid: {', '.join(ACTION_SETS)})"
            )

    @property
    def max_updates(self) -> int:
        """The truncation limit in updates."""
        return max(1, round(self.max_game_seconds * UPDATES_PER_SECOND))

    @property
    def masks(self) -> np.ndarray:
        """uint8 key mask of each action."""
        return np.array(ACTION_SETS[self.action_set], dtype=np.uint8)

    def action_space(self) -> spaces.Discrete:
        """The action space of one environment."""
        return spaces.Discrete(len(ACTION_SETS[self.action_set]))

    def observation_space(self) -> spaces.Box:
        """The observation space of one environment."""
        return spaces.Box(-OBS_CLIP, OBS_CLIP, shape=(OBS_DIM,), dtype=np.float32)

    def reward_of(
        self,
        torso_x_before: np.ndarray,
        torso_x_after: np.ndarray,
        score_before: np.ndarray,
        score_after: np.ndarray,
        fell: np.ndarray,
    ) -> np.ndarray:
        """The reward of a step (elementwise; used by both environments)."""
        if self.reward == "score":
            r = np.asarray(score_after, np.float64) - np.asarray(score_before, np.float64)
        else:
            dx = np.asarray(torso_x_after, np.float64) - np.asarray(torso_x_before, np.float64)
            r = dx / 10.0
            if self.reward == "velocity":
                r = r / (self.frame_skip / UPDATES_PER_SECOND)
        return r - np.where(fell, float(self.fall_penalty), 0.0)


class QWOPEnv(gym.Env):
    """QWOP on the native engine (``totter/QWOP-v1``).

    Args:
        render_mode: ``None`` or ``"rgb_array"`` (frames drawn by :mod:`totter.render`).
        frame_skip: Game updates per step.
        max_game_seconds: Truncate episodes at this game time (45).
        reward: ``"velocity"`` (default), ``"progress"`` or ``"score"`` (module docs).
        fall_penalty: Subtracted on the step the runner falls (0).
        action_set: ``"keys"`` (``Discrete(16)``) or ``"effects"`` (``Discrete(9)``).
        clock_period: The observation clock's period, game seconds (1.0).
        render_size: (width, height) of rendered frames.

    Observations are float32 vectors of 85 entries in [-10, 10]
    (:mod:`totter.envs.observation` documents them). ``info`` holds ``distance`` (the
    game's score, metres), ``game_seconds``, ``updates``, ``status`` (``"running"``,
    ``"fallen"``, ``"finished"``) and ``mask`` (the keys held in the last step).
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": UPDATES_PER_SECOND,
    }

    def __init__(
        self,
        render_mode: str | None = None,
        frame_skip: int = 1,
        max_game_seconds: float = 45.0,
        reward: str = "velocity",
        fall_penalty: float = 0.0,
        action_set: str = "keys",
        clock_period: float = 1.0,
        render_size: tuple[int, int] = (640, 400),
    ) -> None:
        self.options = EnvOptions(
            frame_skip=frame_skip,
            max_game_seconds=max_game_seconds,
            reward=reward,
            fall_penalty=fall_penalty,
            action_set=action_set,
            clock_period=clock_period,
        )
        set_rendering(self, render_mode, render_size)
        self.action_space = self.options.action_space()
        self.observation_space = self.options.observation_space()
        self._masks = self.options.masks
        self._game = Game()
        self._mask = 0
        self._needs_reset = True

    # ------------------------------------------------------------------ API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode at the spawn state.

        Args:
            seed: Seeds :attr:`np_random` and the action space (the game itself is
                deterministic).
            options: Not used (accepted for the Gymnasium API).

        Returns:
            ``(observation, info)``.
        """
        super().reset(seed=seed)
        if seed is not None:
            self.action_space.seed(seed)
        self._game.reset()
        self._mask = 0
        self._needs_reset = False
        return self._observation(), self._info()

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold the action's keys for ``frame_skip`` updates (fewer at the end).

        Returns:
            ``(observation, reward, terminated, truncated, info)``.

        Raises:
            gymnasium.error.ResetNeeded: Before the first ``reset()``.
            ValueError: For an action outside the action space.
        """
        if self._needs_reset:
            raise gym.error.ResetNeeded("call reset() before step()")
        if not self.action_space.contains(action):
            raise InputError(f"action {action!r} is not in {self.action_space}")
        g = self._game
        mask = int(self._masks[int(action)])
        x0, s0 = float(g.bodies[0, 0]), g.distance
        n = min(self.options.frame_skip, self.options.max_updates - g.updates)
        for _ in range(max(n, 0)):
            if g.ended:
                break
            g.step(mask)
        self._mask = mask
        reward = self.options.reward_of(
            x0, float(g.bodies[0, 0]), s0, g.distance, g.status == "fallen"
        )
        terminated = g.ended
        truncated = not terminated and g.updates >= self.options.max_updates
        return self._observation(), float(reward), terminated, truncated, self._info()

    def render(self) -> np.ndarray | None:
        """An (height, width, 3) uint8 frame of the current state (``"rgb_array"`` mode)."""
        if self.render_mode is None:
            return None
        return draw(
            self._game.bodies, self._game.distance, self._game.game_seconds, self.render_size
        )

    # --------------------------------------------------------------- helpers
    @property
    def game(self) -> Game:
        """The underlying game (read it, do not step it)."""
        return self._game

    def _observation(self) -> np.ndarray:
        g = self._game
        return observe(g.bodies, g.updates, self.options.clock_period).astype(np.float32)

    def _info(self) -> dict[str, Any]:
        g = self._game
        return {
            "distance": g.distance,
            "game_seconds": g.game_seconds,
            "updates": g.updates,
            "status": g.status,
            "mask": self._mask,
        }


def draw(
    bodies: np.ndarray, distance: float, game_seconds: float, size: tuple[int, int]
) -> np.ndarray:
    """A frame drawn by :func:`totter.render.draw_frame`, as a uint8 array."""
    from totter.render import draw_frame

    img = draw_frame(
        bodies, distance=distance, game_seconds=game_seconds, width=size[0], height=size[1]
    )
    return np.asarray(img, dtype=np.uint8)
