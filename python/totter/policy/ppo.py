"""A reinforcement-learning baseline: PPO (Stable-Baselines3) on the policy's own inputs.

Optional: ``pip install -e '.[rl]'`` (Stable-Baselines3 and PyTorch; not in the default
install). PPO learns in :class:`PerturbedStartsEnv`, an environment whose episodes are
the judged starts (the first click after 0-90 updates, every change of the held keys one
update late with p=0.05), whose observation is what a :class:`~totter.policy.PolicyNet`
sees (:data:`~totter.policy.FEATURES` numbers, from the engine) and whose action is the
four keys (Q, W, O, P) held for ``interval`` updates. Its actor (``tanh`` layers, four
Bernoulli logits, a key held when its logit is above 0 in the deterministic policy) is
then exactly a ``PolicyNet``: :func:`policy_from_layers` writes it as one, so the
baseline is judged natively by the same harness as the learner
(:func:`totter.policy.run_pilots`) and plays everywhere a policy file goes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from totter import _engine
from totter.errors import InputError
from totter.game import Game
from totter.policy.harness import (
    DELAY_PROB,
    MAX_PRE_CLICK,
    judge,
    perturbed_starts,
    run_pilots,
)
from totter.policy.network import FEATURES, OUTPUT_BITS, PolicyNet, _check_shape
from totter.units import UPDATES_PER_SECOND

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - depends on the environment
    raise ImportError("the PPO baseline needs Gymnasium: pip install 'totter[gym]'") from exc


def _is_number(value: object) -> bool:
    """Whether ``value`` is an int or a float (not a bool)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


class PerturbedStartsEnv(gym.Env):
    """QWOP from a perturbed start, seen as a policy sees it (see the module docs).

    Args:
        interval: Updates each action holds its keys for (the policy's decision interval).
        period: The observation clock's period, in updates.
        max_game_seconds: Truncate an episode at this game time.
        max_pre_click: Updates before the first click are drawn from 0 to this.
        delay_prob: The share of key changes applied one update late.
        fall_penalty: Metres taken from the reward of the step the runner falls.

    The reward of a step is the metres the torso moved forward (less the fall penalty);
    ``info`` holds ``distance`` (the game's score), ``status`` and ``game_seconds``.
    """

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (Gymnasium's attribute)

    def __init__(
        self,
        interval: int = 5,
        period: float = 30.0,
        max_game_seconds: float = 60.0,
        max_pre_click: int = MAX_PRE_CLICK,
        delay_prob: float = DELAY_PROB,
        fall_penalty: float = 5.0,
    ) -> None:
        _check_shape((), interval, period)  # as a policy file's are checked
        if not (_is_number(max_game_seconds) and 0 < max_game_seconds <= 3600):
            raise InputError(f"max_game_seconds must be in (0, 3600], got {max_game_seconds!r}")
        if isinstance(max_pre_click, bool) or not isinstance(max_pre_click, int):
            raise InputError(f"max_pre_click must be a whole number, got {max_pre_click!r}")
        if not 0 <= max_pre_click <= 10_000:
            raise InputError(f"max_pre_click must be in 0..10000, got {max_pre_click!r}")
        if not (_is_number(delay_prob) and 0.0 <= delay_prob <= 1.0):
            raise InputError(f"delay_prob must be in [0, 1], got {delay_prob!r}")
        if not (_is_number(fall_penalty) and math.isfinite(fall_penalty)):
            raise InputError(f"fall_penalty must be a finite number, got {fall_penalty!r}")
        self.interval, self.period = int(interval), float(period)
        self.max_updates = round(max_game_seconds * UPDATES_PER_SECOND)
        self.max_pre_click, self.delay_prob = max_pre_click, float(delay_prob)
        self.fall_penalty = float(fall_penalty)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(FEATURES,), dtype=np.float32)
        self.action_space = spaces.MultiBinary(4)
        self._game = Game()
        self._held = 0
        self._delayed = False

    @property
    def game(self) -> Game:
        """The episode's game (read it, do not step it)."""
        return self._game

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """A new start: the first click after a number of updates drawn from ``np_random``."""
        super().reset(seed=seed)
        pre_click = int(self.np_random.integers(0, self.max_pre_click + 1))
        self._game = Game(pre_click)
        self._held, self._delayed = 0, False
        return self._observation(), self._info()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold the action's keys for ``interval`` updates, a change late now and then."""
        bits = np.asarray(action).reshape(-1)
        if bits.shape != (4,) or not np.isin(bits, (0, 1)).all():
            raise InputError(f"an action is four 0/1 keys (Q, W, O, P), got {action!r}")
        want = int((bits.astype(np.uint8) * OUTPUT_BITS).sum())
        g = self._game
        x0 = float(g.bodies[0, 0])
        for _ in range(self.interval):
            if g.ended or g.updates >= self.max_updates:
                break
            # As the judge has it: a change is late with delay_prob, never twice running.
            if want != self._held:
                if not self._delayed and self.np_random.random() < self.delay_prob:
                    self._delayed = True
                else:
                    self._held, self._delayed = want, False
            g.step(self._held)
        reward = (float(g.bodies[0, 0]) - x0) / 10.0
        if g.status == "fallen":
            reward -= self.fall_penalty
        terminated = g.ended
        truncated = not terminated and g.updates >= self.max_updates
        return self._observation(), reward, terminated, truncated, self._info()

    def _observation(self) -> np.ndarray:
        return np.asarray(_engine.learned_features(self._game._native, self.period), np.float32)

    def _info(self) -> dict[str, Any]:
        g = self._game
        return {"distance": g.distance, "status": g.status, "game_seconds": g.game_seconds}


def policy_from_layers(
    weights: Sequence[np.ndarray],
    biases: Sequence[np.ndarray],
    *,
    interval: int,
    period: float,
    training: dict[str, Any] | None = None,
) -> PolicyNet:
    """The :class:`PolicyNet` of an MLP's layers (``tanh`` between them, 4 logits out).

    The inputs are taken as they are (offset 0, scale 1).

    Args:
        weights: Per layer, its (out, in) weights; the first reads FEATURES inputs.
        biases: Per layer, its (out,) biases.
        interval: Updates each decision holds.
        period: The observation clock's period, in updates.
        training: What made it (stored in the file).

    Raises:
        InputError: For layers that do not chain from FEATURES inputs to 4 outputs.
    """
    if not weights or len(weights) != len(biases):
        raise InputError("need one bias vector per weight matrix, and at least one layer")
    n_in = FEATURES
    parts = [np.zeros(FEATURES), np.ones(FEATURES)]
    for i, (w, b) in enumerate(zip(weights, biases, strict=True)):
        w, b = np.asarray(w, np.float64), np.asarray(b, np.float64)
        if w.ndim != 2 or w.shape[1] != n_in or b.shape != (w.shape[0],):
            raise InputError(
                f"layer {i}: weights {w.shape} and biases {b.shape} do not take {n_in} inputs"
            )
        parts += [w.ravel(), b]
        n_in = w.shape[0]
    if n_in != 4:
        raise InputError(f"the last layer must give 4 logits (Q, W, O, P), got {n_in}")
    hidden = tuple(int(np.asarray(w).shape[0]) for w in weights[:-1])
    return PolicyNet(hidden, int(interval), float(period), np.concatenate(parts), training or {})


@dataclass(frozen=True)
class PPOConfig:
    """A PPO baseline's training (Stable-Baselines3's PPO, its defaults elsewhere).

    Attributes:
        steps: Environment steps (decisions) to train for.
        seed: Seeds PPO, its network and every environment.
        envs: Environments stepped together.
        interval: Updates each decision holds its keys for.
        period: The observation clock's period, in updates.
        hidden: The actor's and the critic's hidden layers (``tanh``).
        max_game_seconds: An episode's length at most.
        fall_penalty: Metres taken from the reward of a fall.
        rollout_steps: Steps per environment between PPO updates.
        batch: PPO's minibatch.
        learning_rate: Adam's step.
        gamma: The discount per decision (0.99, Stable-Baselines3's: over 5 updates, a
            horizon of about 17 game seconds; 0.995 ran no faster in a first trial).
        entropy: The entropy bonus's weight (Stable-Baselines3's ``ent_coef``; 0 = its
            default).
        check_every: Steps between judgements of the policy so far (the curve).
        check_starts: Perturbed starts of each judgement (seed ``check_seed``).
        check_seed: Seed of those starts.
    """

    steps: int = 1_000_000
    seed: int = 1
    envs: int = 8
    interval: int = 5
    period: float = 30.0
    hidden: tuple[int, ...] = (64, 64)
    max_game_seconds: float = 60.0
    fall_penalty: float = 5.0
    rollout_steps: int = 256
    batch: int = 256
    learning_rate: float = 3e-4
    gamma: float = 0.99
    entropy: float = 0.0
    check_every: int = 100_000
    check_starts: int = 16
    check_seed: int = 99

    def __post_init__(self) -> None:
        for name in ("steps", "envs", "rollout_steps", "batch", "check_every", "check_starts"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise InputError(f"{name} must be a whole number >= 1, got {v!r}")
        e = self.entropy
        if not _is_number(e) or not 0 <= e < 1:
            raise InputError(f"entropy must be a number in [0, 1), got {e!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise InputError(f"seed must be a whole number >= 0, got {self.seed!r}")
        if not self.hidden or not all(isinstance(h, int) and 1 <= h <= 4096 for h in self.hidden):
            raise InputError(f"hidden must be layer sizes in 1..4096, got {self.hidden!r}")
        for name in ("learning_rate", "gamma"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, float) or not 0 < v < 1:
                raise InputError(f"{name} must be a number in (0, 1), got {v!r}")


@dataclass(frozen=True)
class CurvePoint:
    """One judgement of the policy during training: the steps so far and its figures.

    ``median_finish_seconds`` is ``inf`` when half the starts or more do not finish.
    """

    steps: int
    mean_distance: float
    success_rate: float
    median_finish_seconds: float


def _finite_or_none(row: dict[str, Any]) -> dict[str, Any]:
    """``row`` with infinite numbers as None (JSON has no infinity)."""
    return {k: None if isinstance(v, float) and not math.isfinite(v) else v for k, v in row.items()}


def _stable_baselines() -> tuple[Any, Any]:
    try:
        import torch
        from stable_baselines3 import PPO
    except ImportError:
        raise InputError(
            "the PPO baseline needs Stable-Baselines3: pip install -e '.[rl]'"
        ) from None
    return PPO, torch


def actor_policy(model: Any, config: PPOConfig, training: dict[str, Any]) -> PolicyNet:
    """The deterministic actor of a Stable-Baselines3 PPO model as a :class:`PolicyNet`."""
    state = {k: v.detach().cpu().numpy() for k, v in model.policy.state_dict().items()}
    names = sorted(
        {k.rsplit(".", 1)[0] for k in state if k.startswith("mlp_extractor.policy_net.")},
        key=lambda k: int(k.rsplit(".", 1)[1]),
    )
    names.append("action_net")
    return policy_from_layers(
        [state[f"{n}.weight"] for n in names],
        [state[f"{n}.bias"] for n in names],
        interval=config.interval,
        period=config.period,
        training=training,
    )


def train_ppo(
    config: PPOConfig,
    on_check: Callable[[CurvePoint], None] | None = None,
    threads: int | None = None,
) -> tuple[PolicyNet, list[CurvePoint], Any]:
    """Train PPO (see :class:`PPOConfig`); the policy, its curve and the model.

    Every ``check_every`` steps (and at the end) the actor is judged natively on the same
    ``check_starts`` perturbed starts: the curve of mean metres and finishes against steps.
    The same config gives the same policy (PyTorch on one thread, every generator seeded).

    Raises:
        InputError: Without Stable-Baselines3, or for bad settings.
    """
    ppo_cls, torch = _stable_baselines()
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv

    torch.set_num_threads(1)  # the same bits on any machine's thread count
    envs = DummyVecEnv(
        [
            lambda: PerturbedStartsEnv(
                config.interval,
                config.period,
                config.max_game_seconds,
                fall_penalty=config.fall_penalty,
            )
        ]
        * config.envs
    )
    envs.seed(config.seed)
    model = ppo_cls(
        "MlpPolicy",
        envs,
        learning_rate=config.learning_rate,
        n_steps=config.rollout_steps,
        batch_size=config.batch,
        gamma=config.gamma,
        ent_coef=config.entropy,
        policy_kwargs={
            "net_arch": {"pi": list(config.hidden), "vf": list(config.hidden)},
            "activation_fn": torch.nn.Tanh,
        },
        seed=config.seed,
        device="cpu",
        verbose=0,
    )
    checks = perturbed_starts(config.check_seed, config.check_starts)
    curve: list[CurvePoint] = []
    t0 = time.monotonic()

    def check(steps: int) -> None:
        policy = actor_policy(model, config, {})
        j = judge(run_pilots(checks, policies=[policy], threads=threads))
        point = CurvePoint(steps, j.mean_distance, j.success_rate, j.median_finish_seconds)
        curve.append(point)
        if on_check is not None:
            on_check(point)

    class Checks(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.next = config.check_every

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next:
                check(self.num_timesteps)
                self.next += config.check_every
            return True

    model.learn(total_timesteps=config.steps, callback=Checks())
    if not curve or curve[-1].steps != model.num_timesteps:
        check(model.num_timesteps)
    training = {
        "recipe": "ppo (stable-baselines3)",
        "config": {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(config).items()},
        "steps": int(model.num_timesteps),
        "wall_seconds": round(time.monotonic() - t0, 1),
        "curve": [_finite_or_none(asdict(p)) for p in curve],
    }
    return actor_policy(model, config, training), curve, model
