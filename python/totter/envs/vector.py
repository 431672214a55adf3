"""The vector form of ``totter/QWOP-v1``: many games stepped by one native, threaded call.

Every sub-environment behaves exactly as a :class:`~totter.envs.qwop.QWOPEnv` with the same
options (same observations, rewards, terminations and truncations, bit for bit), and the
results do not depend on the number of threads. Sub-environments reset themselves on the
step after their episode ends (Gymnasium's ``NEXT_STEP`` autoreset): that step ignores the
action and returns the spawn observation, reward 0 and neither terminated nor truncated.

Example:
    >>> import gymnasium, totter.envs
    >>> envs = gymnasium.make_vec("totter/QWOP-v1", num_envs=4,
    ...                           vectorization_mode="vector_entry_point")
    >>> obs, infos = envs.reset(seed=0)
    >>> obs.shape
    (4, 85)
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from totter import _engine
from totter.envs.qwop import EnvOptions, draw, set_rendering
from totter.errors import InputError
from totter.game import GAME_STATUS, MAX_THREADS, UPDATES_PER_SECOND


class QWOPVectorEnv(VectorEnv):
    """``num_envs`` QWOP games stepped together in native threads.

    Args:
        num_envs: Number of sub-environments.
        threads: Native threads per step (default: all cores); results are the same for
            any value.
        render_mode: ``None`` or ``"rgb_array"`` (one frame per sub-environment).
        **kwargs: The options of :class:`~totter.envs.qwop.QWOPEnv` (``frame_skip``,
            ``max_game_seconds``, ``reward``, ``fall_penalty``, ``action_set``,
            ``clock_period``, ``render_size``).

    ``infos`` holds arrays ``distance``, ``game_seconds``, ``updates`` and ``status``.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"],
        "render_fps": UPDATES_PER_SECOND,
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(
        self,
        num_envs: int = 8,
        threads: int | None = None,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (640, 400),
        **kwargs: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)):
            raise InputError(f"num_envs must be a positive integer, got {num_envs!r}")
        if not 1 <= num_envs <= 100_000:
            raise InputError(f"num_envs must be in 1..100000, got {num_envs}")
        if threads is not None and (
            isinstance(threads, bool)
            or not isinstance(threads, int)
            or not 1 <= threads <= MAX_THREADS
        ):
            raise InputError(
                f"threads must be an integer in 1..{MAX_THREADS} or None, got {threads!r}"
            )
        self.options = EnvOptions(**kwargs)
        self.num_envs = int(num_envs)
        self.threads = threads
        set_rendering(self, render_mode, render_size)
        self.single_action_space = self.options.action_space()
        self.single_observation_space = self.options.observation_space()
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._masks = self.options.masks
        self._period = self.options.clock_period * UPDATES_PER_SECOND
        self._games = _engine.NativeVecGame(self.num_envs)
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        # Sub-environments reset at least once: all of them before the first step.
        self._was_reset = np.zeros(self.num_envs, dtype=bool)

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every sub-environment (or those in ``options["reset_mask"]``).

        Args:
            seed: Seeds :attr:`np_random` and the action spaces (the game is deterministic).
            options: ``{"reset_mask": bool array}`` resets only those sub-environments.

        Returns:
            ``(observations, infos)``.
        """
        if isinstance(seed, list):
            seed = next((s for s in seed if s is not None), None)
        super().reset(seed=seed)
        if seed is not None:
            self.action_space.seed(seed)
            self.single_action_space.seed(seed)
        which = np.ones(self.num_envs, dtype=bool)
        if options and "reset_mask" in options:
            which = np.asarray(options["reset_mask"], dtype=bool)
            if which.shape != (self.num_envs,):
                raise InputError(f"reset_mask must have shape ({self.num_envs},)")
        self._games.reset(np.ascontiguousarray(which))
        self._autoreset[which] = False
        self._was_reset |= which
        return self._observations(), self._infos()

    def step(
        self, actions: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        """Step every sub-environment with its action (autoresetting finished ones).

        Returns:
            ``(observations, rewards, terminations, truncations, infos)``.

        Raises:
            gymnasium.error.ResetNeeded: While a sub-environment was never reset.
            ValueError: For actions of the wrong shape or outside the action space.
        """
        if not self._was_reset.all():
            raise ResetNeeded("call reset() before step()")
        acts = np.asarray(actions)
        if acts.shape != (self.num_envs,) or not np.issubdtype(acts.dtype, np.integer):
            raise InputError(f"actions must be {self.num_envs} integers, got {acts!r}")
        if acts.min() < 0 or acts.max() >= self.single_action_space.n:
            raise InputError(f"actions must be in 0..{self.single_action_space.n - 1}")
        g = self._games
        resetting = self._autoreset.copy()
        if resetting.any():
            g.reset(resetting)
        masks = np.ascontiguousarray(self._masks[acts], dtype=np.uint8)
        x0, s0, st0 = g.torso_x(), g.score(), g.status()
        counts = np.minimum(self.options.frame_skip, self.options.max_updates - g.updates())
        counts = np.where(resetting, 0, np.maximum(counts.astype(np.int64), 0)).astype(np.uint32)
        g.step(masks, np.ascontiguousarray(counts), self.threads)
        x1, s1, st1 = g.torso_x(), g.score(), g.status()
        fell = (st1 == 1) & (st0 != 1)
        rewards = self.options.reward_of(x0, x1, s0, s1, fell)
        rewards = np.where(resetting, 0.0, rewards)
        terminated = (st1 != 0) & ~resetting
        truncated = ~terminated & ~resetting & (g.updates() >= self.options.max_updates)
        self._autoreset = terminated | truncated
        return self._observations(), rewards, terminated, truncated, self._infos()

    def render(self) -> tuple[np.ndarray, ...] | None:
        """One (height, width, 3) uint8 frame per sub-environment (``"rgb_array"`` mode)."""
        if self.render_mode is None:
            return None
        score, secs = self._games.score(), self._games.game_seconds()
        return tuple(
            draw(self._games.bodies(i), float(score[i]), float(secs[i]), self.render_size)
            for i in range(self.num_envs)
        )

    def _observations(self) -> np.ndarray:
        return self._games.observe(self._period).astype(np.float32)

    def _infos(self) -> dict[str, Any]:
        g = self._games
        return {
            "distance": g.score(),
            "game_seconds": g.game_seconds(),
            "updates": g.updates().astype(np.int64),
            "status": GAME_STATUS[g.status()],
        }
